#!/usr/bin/env python3
"""How much does the control rate move the assessment, against the reference 40 Hz?

Runs a fixed set of uniform random scenarios (explicit seed) at several control rates and
prints, per rate: mean |assessment - assessment at 40 Hz| [s], the share of scenarios whose
outcome (reached / time-out / collision) differs from 40 Hz, the share of time-outs, and the
in-process cost per evaluation [ms]. Usage:
    scripts/studies/rate_study.py [--n 200] [--goals 2] [--policy ho] [--rates 10 20 40] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sa_qd_assist.core.scenario import Scenario
from sa_qd_master.search.spaces import GoalsEncoding
from sa_qd_worker.sim.episode import run_episode, shared_arm


def random_scenarios(rng: np.random.Generator, n_goals: int, n: int) -> list[Scenario]:
    """``n`` scenarios as random search draws them: uniform in the parameter box of the goal
    encoding (the scenario ranges of sa_qd_assist.core.scenario), the human's goal goal 0."""
    enc = GoalsEncoding(n_goals=n_goals)
    return [enc.to_scenario(rng.uniform(enc.lower, enc.upper)) for _ in range(n)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--goals", type=int, default=2)
    ap.add_argument("--policy", default="ho")
    ap.add_argument("--rates", type=float, nargs="+", default=[10.0, 20.0, 40.0])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    scenarios = random_scenarios(rng, args.goals, args.n)
    shared_arm()
    rates = sorted(set(args.rates) | {40.0})
    res: dict[float, list] = {}
    cost: dict[float, float] = {}
    for rate in rates:
        t0 = time.perf_counter()
        res[rate] = [run_episode(s, args.policy, rate_hz=rate) for s in scenarios]
        cost[rate] = (time.perf_counter() - t0) / len(scenarios) * 1e3
    ref = res[40.0]
    print(f"{args.n} scenarios, {args.goals} goals, policy {args.policy}, seed {args.seed}")
    print(f"{'rate [Hz]':>9} {'mean |dA| [s]':>14} {'outcome differs':>16} {'time-outs':>10} {'ms/eval':>8}")
    for rate in rates:
        d = [abs(a.assessment - b.assessment) for a, b in zip(res[rate], ref, strict=True)]
        diff = np.mean([a.reached != b.reached or a.collided != b.collided
                        for a, b in zip(res[rate], ref, strict=True)])
        timeouts = np.mean([not a.reached for a in res[rate]])
        print(f"{rate:9.0f} {np.mean(d):14.3f} {diff:16.1%} {timeouts:10.1%} {cost[rate]:8.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
