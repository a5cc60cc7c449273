"""Worker-side commands: evaluate, worker, live, replay, bench."""
