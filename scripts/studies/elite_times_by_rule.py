#!/usr/bin/env python3
"""Re-run an archive's elites under each waypoint-advance rule of the simulated user.

Which part of a QD-score gap is the simulated user's speed? Each elite of a finished run
(a run directory or a committed summary) is re-evaluated in-process with the run's policy,
simulation mode and rate, once per rule; printed per rule: the mean time to completion,
the share at the time limit and their sum over the elites (the QD-score those same cells
would have; not a new search). The run's own rule reproduces the logged times exactly
(checked, and printed as "logged = re-run").

Usage: python scripts/studies/elite_times_by_rule.py RUN_DIR [--rules reference-near reference proximity] [--max N]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from sa_qd_assist.core.scenario import Scenario
from sa_qd_master.report.discovery import discover, time_limit
from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, run_episode
from sa_qd_worker.sim.human_model import ADVANCE_RULES


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir")
    p.add_argument("--rules", nargs="+", default=list(ADVANCE_RULES), choices=ADVANCE_RULES)
    p.add_argument("--max", type=int, default=0, help="at most N elites, evenly spread over their ids (0: all)")
    args = p.parse_args()
    runs, _ = discover([args.run_dir])
    runs = [r for r in runs if r.finished]
    if len(runs) != 1:
        print(f"{args.run_dir}: expected one finished run, found {len(runs)}", file=sys.stderr)
        return 2
    run = runs[0]
    c = run.config
    recs = [run.records()[i] for i in sorted(run.records())]
    if args.max and len(recs) > args.max:
        recs = [recs[int(k)] for k in np.linspace(0, len(recs) - 1, args.max).round()]
    limit = time_limit(c)
    logged = np.array([r.assessment for r in recs])
    print(f"{args.run_dir}: {len(recs)} elites, policy {c.policy}, run's rule {c.advance_rule}; logged: mean "
          f"{logged.mean():.3f} s, at the limit {np.mean(logged >= limit - 1e-9):.1%}, sum {logged.sum():.1f} s")
    for rule in args.rules:
        t = np.array([run_episode(Scenario.from_dict(r.scenario), c.policy, sim=c.sim,
                                  rate_hz=c.rate_hz or DEFAULT_RATE_HZ, advance_rule=rule).assessment for r in recs])
        same = int(np.sum(t == logged))
        print(f"  {rule:15s} mean {t.mean():.3f} s, at the limit {np.mean(t >= limit - 1e-9):.1%}, "
              f"sum {t.sum():.1f} s; logged = re-run for {same} of {len(recs)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
