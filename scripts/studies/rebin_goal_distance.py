"""Re-bin logged 3-goal evaluations under the other reading of BC1 (goal distance).

Usage (from the checkout)::

    python scripts/studies/rebin_goal_distance.py TRIAL_DIR [TRIAL_DIR ...]

Each TRIAL_DIR is a finished run of the ``distance-variation`` space with 3 goals holding
its full ``evaluations.jsonl`` (e.g. ``runs/paper/table1/distance-variation-3g/random/trial-*``
after ``PARTS=table1 scripts/paper_budget.sh``; the committed summaries do not hold every
evaluation). Every logged evaluation is put into a fresh 25 x 100 archive (the space's
ranges and bins, the highest time per cell) twice: by sa-qd's BC1, the paper's text
(distance from the human's goal to the nearest other goal), and by the reading of the
authors' vendored code (``bc_calculate.calc_distance_between_objects``: the minimum over
all goal pairs); BC2 is the logged human variation either way. Prints coverage, QD-score,
mean time per elite and the share of time-outs per reading, as means over the trials.

For random search the re-binned archive is exactly the one that search would have built
under the other BC1 (its samples do not depend on the archive); for the other algorithms
it is only indicative (their samples were steered by sa-qd's archive).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

from sa_qd_master.search.archive import archive_add, coverage, make_archive, qd_score
from sa_qd_master.search.spaces import make_space


def _archive(b1: np.ndarray, b2: np.ndarray, f: np.ndarray, space) -> tuple[float, float, float, float]:
    """(coverage, QD-score [s], mean time per elite [s], share of elites at >= 10 s) of a
    fresh archive of ``space`` holding evaluations with measures ``(b1, b2)`` and times ``f``."""
    archive = make_archive(space, seed=0)
    names = space.measure_names  # ("goal_distance", "human_variation")
    for i, (d, var, v) in enumerate(zip(b1, b2, f, strict=True)):
        clipped, _ = space.clip({names[0]: float(d), names[1]: float(var)})
        archive_add(archive, i, np.zeros(space.solution_dim), float(v),
                    np.array([clipped[n] for n in names]))
    vals = archive.data("objective")
    return coverage(archive), qd_score(archive), float(vals.mean()), float((vals >= 10.0).mean())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("trials", nargs="+", type=Path, metavar="TRIAL_DIR")
    args = p.parse_args(argv)
    space = make_space("distance-variation", goals=3)
    rows: dict[str, list[tuple[float, float, float, float]]] = {"human-nearest": [], "min-pair": []}
    for trial in args.trials:
        path = trial / "evaluations.jsonl"
        try:
            recs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        except (OSError, ValueError) as e:
            print(f"error: {path}: {e}", file=sys.stderr)
            return 2
        try:
            goals = [np.asarray(r["scenario"]["goals"], float) for r in recs]
            human = [int(r["scenario"]["human_goal"]) for r in recs]
            f = np.array([float(r["assessment"]) for r in recs])
            b2 = np.array([float(r["measures"]["human_variation"]) for r in recs])
            logged = np.array([float(r["measures"]["goal_distance"]) for r in recs])
        except (KeyError, TypeError, ValueError) as e:
            print(f"error: {path}: not a log of the distance-variation space ({e!r})", file=sys.stderr)
            return 2
        if any(g.shape != (3, 2) for g in goals):
            print(f"error: {path}: not a 3-goal run", file=sys.stderr)
            return 2
        nearest = np.array([min(np.linalg.norm(g[h] - g[k]) for k in range(3) if k != h)
                            for g, h in zip(goals, human, strict=True)])
        if not np.allclose(nearest, logged):
            print(f"error: {path}: logged goal_distance is not the human-nearest distance", file=sys.stderr)
            return 2
        min_pair = np.array([min(np.linalg.norm(a - b) for a, b in itertools.combinations(g, 2))
                             for g in goals])
        rows["human-nearest"].append(_archive(nearest, b2, f, space))
        rows["min-pair"].append(_archive(min_pair, b2, f, space))
    print(f"{len(args.trials)} trial(s), {space.cells} cells")
    print(f"{'BC1 reading':14s} {'coverage':>9s} {'QD-score':>9s} {'time/elite':>11s} {'time-outs':>10s}")
    for name, vals in rows.items():
        v = np.asarray(vals)
        print(f"{name:14s} {100 * v[:, 0].mean():8.2f}% {v[:, 1].mean():9.0f} {v[:, 2].mean():10.2f}s "
              f"{100 * v[:, 3].mean():9.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
