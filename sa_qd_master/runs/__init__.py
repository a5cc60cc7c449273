"""Layer 4, runs: configuration, the evaluator seam, the evaluation record, the search loop,
run directories, experiments."""
