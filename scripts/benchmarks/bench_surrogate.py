#!/usr/bin/env python3
"""Cost of one round of the surrogate search, on the real evaluations of a run directory.

For each training-set size, takes the first N evaluations (id order) of RUN's
``evaluations.jsonl`` and times one round exactly as the search computes it
(``sa_qd_master.search.surrogate.propose_round``, the run's ``[surrogate]`` settings):
fitting the tree ensemble, the model search and, inside it, the model's predictions
(queries per second), and the selection. The first round of a process also pays pyribs'
numba compilation; a warm-up round is run first and not reported.

Usage: scripts/benchmarks/bench_surrogate.py RUN [--rows 1000 5000 10000]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from sa_qd_master.runs.run_dir import RunDir
from sa_qd_master.search.surrogate import RoundInputs, SurrogateSettings, propose_round


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="a run directory with evaluations.jsonl")
    p.add_argument("--rows", type=int, nargs="+", default=[1000, 5000, 10000],
                   help="training-set sizes to time (default 1000 5000 10000)")
    args = p.parse_args(argv)
    rd = RunDir(args.run)
    config = rd.load_config()
    space = config.make_space()
    records = sorted({r.id: r for r in rd.read_evaluations()}.values(), key=lambda r: r.id)
    if not records:
        sys.exit(f"bench_surrogate: {args.run}: no evaluations")
    x = np.array([r.params for r in records])
    y = np.array([r.assessment for r in records])
    m = np.array([space.measures_array(r.measures) for r in records])
    s = config.surrogate.to_dict()
    settings = SurrogateSettings(**{k: v for k, v in s.items() if k != "background"})
    n_out = settings.round_size
    propose_round(space, RoundInputs(x[:100], y[:100], m[:100], np.empty((0, x.shape[1])), n_out, (0, 1)),
                  settings)  # warm-up (numba)
    print(f"{args.run}: {len(records)} evaluations; round of {n_out}, {settings.inner_iterations} model-search "
          f"iterations of {settings.n_emitters} x {settings.batch_size}, {settings.n_trees} trees")
    print("rows    train_s  search_s  predict_s  queries  queries/s  select_s  total_s")
    for n in args.rows:
        n = min(n, len(records))
        _, t = propose_round(space, RoundInputs(x[:n], y[:n], m[:n], np.empty((0, x.shape[1])), n_out, (0, 2)),
                             settings)
        total = t.train_s + t.search_s + t.select_s
        print(f"{n:<7d} {t.train_s:7.3f}  {t.search_s:8.3f}  {t.predict_s:9.3f}  {t.queries:7d}  "
              f"{t.queries / max(t.predict_s, 1e-9):9.0f}  {t.select_s:8.3f}  {total:7.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
