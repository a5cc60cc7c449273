#!/usr/bin/env python3
"""Compare the evaluations of two run directories (or two folders of run directories).

What must not change across a refactor: per evaluation id, the scenario, the assessment,
the measures (incl. the other measures), reached / collided, the outcome class, and the
parameters. Timings, workers, bag paths, stepping records and run ids are ignored. Prints
one line per run and exits 1 on any difference.

Usage: scripts/checks/compare_runs.py A B      (A, B: run directories, or folders of them)

Two run directories are compared with each other whatever their names; two folders of runs
are paired by the names of the runs inside.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

KEYS = ("params", "scenario", "assessment", "measures", "other_measures", "clipped", "reached", "collided",
        "outcome")


def evaluations(run: Path) -> dict[int, dict]:
    out = {}
    for line in (run / "evaluations.jsonl").read_text().splitlines():
        if line.strip():
            rec = json.loads(line)
            out[int(rec["id"])] = {k: rec.get(k) for k in KEYS}
    return out


def _same(a: dict | None, b: dict | None) -> bool:
    """Equal records; ``outcome`` only when both logs have it (older logs lack it)."""
    if a is None or b is None:
        return a is b
    if a.get("outcome") is None or b.get("outcome") is None:
        a, b = {**a, "outcome": None}, {**b, "outcome": None}
    return a == b


def runs_of(path: Path) -> dict[str, Path]:
    if (path / "evaluations.jsonl").is_file():
        return {path.name: path}
    return {p.parent.name: p.parent for p in sorted(path.glob("*/evaluations.jsonl"))}


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = runs_of(Path(argv[0])), runs_of(Path(argv[1]))
    if len(a) == len(b) == 1 and all((Path(p) / "evaluations.jsonl").is_file() for p in argv):
        a, b = {f"{argv[0]} vs {argv[1]}": next(iter(a.values()))}, {f"{argv[0]} vs {argv[1]}": next(iter(b.values()))}
    if sorted(a) != sorted(b) or not a:
        print(f"different runs: {sorted(a)} vs {sorted(b)}")
        return 1
    bad = 0
    for name in sorted(a):
        ea, eb = evaluations(a[name]), evaluations(b[name])
        diff = [i for i in sorted(set(ea) | set(eb)) if not _same(ea.get(i), eb.get(i))]
        print(f"{name}: {len(ea)} vs {len(eb)} evaluations, {len(diff)} differ"
              + (f" (first: id {diff[0]})" if diff else ""))
        bad += bool(diff)
    print("identical" if not bad else f"{bad} run(s) differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
