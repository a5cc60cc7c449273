#!/usr/bin/env python3
"""Random search's coverage of BC1 & BC2 (2 goals) in sa-qd's goal region and in the lab's,
without episodes: the anchor of issue 21 item 4 for coverage.

In this space both measures (goal distance, human variation) are functions of the scenario
parameters, so the cells random search fills depend on its samples only, not on any episode:
sa-qd's :class:`~sa_qd_master.search.random_search.RandomSearch` is driven with the exact
measures (``sa_qd_master.search.exact_measures``) and a constant objective (1.0 s; coverage
does not read it, the QD-score printed is meaningless and not printed). With seeds 0-4 in
sa-qd's region this must give exactly the coverage of the committed 10,000-evaluation random
trials (``results/paper-budget/table1/distance-variation-2g/random``), which ran episodes:
the script checks that and fails otherwise. In the lab's region (x [0.52, 0.68], y [-0.08,
0.18], ``BC_collab.tml``) it gives what sa-qd's random search would cover there, to set
beside the lab's published random (22.3 / 30.9 / 40.9 / 47.9 % at 1k / 2k / 5k / 10k).

Usage: scripts/studies/random_coverage_anchor.py [--trials N] [--evaluations N]   (about a minute)
"""

from __future__ import annotations

import argparse
import csv
import statistics
from pathlib import Path

import numpy as np

from sa_qd_master.search.archive import coverage
from sa_qd_master.search.exact_measures import exact_measure_functions
from sa_qd_master.search.lab_region import lab_space
from sa_qd_master.search.random_search import RandomSearch
from sa_qd_master.search.spaces import BehaviourSpace, make_space

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "results/paper-budget/table1/distance-variation-2g/random"
CHECKPOINTS = (1000, 2000, 5000, 10000)
LAB_RANDOM = {1000: 22.3, 2000: 30.9, 5000: 40.9, 10000: 47.9}  # shared/notes/surrogate-search.md


def random_coverage(space: BehaviourSpace, *, seed: int, evaluations: int,
                    checkpoints: tuple[int, ...]) -> dict[int, float]:
    """Coverage [0, 1] of a seeded random search at each checkpoint <= ``evaluations``."""
    fns = exact_measure_functions(space)
    if len(fns) != len(space.measures):
        raise SystemExit(f"space {space.name}: a measure needs an episode")
    search = RandomSearch(space=space, budget=evaluations, seed=seed)
    out: dict[int, float] = {}
    told = 0
    while not search.done():
        batch = search.ask(100)
        params = np.stack([p for _, p in batch])
        measures = np.stack([fns[a](params) for a in range(len(space.measures))], axis=1)
        for (eval_id, _), m in zip(batch, measures, strict=True):
            search.tell(eval_id, 1.0, m)
            told += 1
            if told in checkpoints:
                out[told] = coverage(search.archive)
    return out


def committed_coverage(trial: int) -> dict[int, float]:
    """Coverage at the checkpoints from a committed random trial's progress.csv."""
    with open(COMMITTED / f"trial-{trial}" / "progress.csv", newline="") as f:
        rows = {int(r["evaluations"]): float(r["coverage"]) for r in csv.DictReader(f)}
    return {c: rows[c] for c in CHECKPOINTS if c in rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=10, help="seeds 0..N-1 per region (default 10)")
    ap.add_argument("--evaluations", type=int, default=10000, help="samples per trial (default 10000)")
    args = ap.parse_args()
    if not 1 <= args.trials <= 100 or not 100 <= args.evaluations <= 100000:
        ap.error("--trials in [1, 100], --evaluations in [100, 100000]")
    checks = tuple(c for c in CHECKPOINTS if c <= args.evaluations)
    regions = (("sa-qd region", make_space("distance-variation", goals=2)), ("lab region", lab_space()))
    for title, space in regions:
        runs = [random_coverage(space, seed=s, evaluations=args.evaluations, checkpoints=checks)
                for s in range(args.trials)]
        cells = " | ".join(f"{c:,}: {100 * statistics.mean(r[c] for r in runs):.1f} %" for c in checks)
        print(f"{title}, random, {args.trials} seeds: {cells}")
        if title == "sa-qd region":
            for s in range(min(args.trials, 5)):
                want = {c: v for c, v in committed_coverage(s).items() if c in checks}
                got = {c: runs[s][c] for c in want}
                if any(abs(got[c] - want[c]) > 1e-12 for c in want):
                    raise SystemExit(f"seed {s}: {got} differs from the committed trial's {want}")
            print(f"  seeds 0-{min(args.trials, 5) - 1}: equal to the committed episode trials' coverage "
                  f"at every checkpoint up to {checks[-1]:,} ({COMMITTED.relative_to(ROOT)})")
    print("lab's published random (icaros-usc/dsas figure_data.json, 10 runs): "
          + " | ".join(f"{c:,}: {LAB_RANDOM[c]:.1f} %" for c in checks))


if __name__ == "__main__":
    main()
