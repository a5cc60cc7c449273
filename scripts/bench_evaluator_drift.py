#!/usr/bin/env python3
"""Does one long-lived evaluator process slow down? (benchmark, prints figures)

Evaluates the same N random 2-goal scenarios (seed 0, hindsight optimization, 40 Hz,
kinematic arm) BLOCKS times in one process and prints each block's wall time and the sum of
its assessments (which must be the same in every block: determinism).

Usage: scripts/bench_evaluator_drift.py [--n 300] [--blocks 20]    (~7 s per block of 300 here)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sa_qd_assist.core.scenario import Scenario
from sa_qd_worker.sim.episode import evaluate_scenario


def scenarios(n: int) -> list[dict]:
    rng = np.random.default_rng(0)
    out = []
    for _ in range(n):
        g = rng.uniform(0.0, 0.2, (2, 2))
        d = tuple(float(v) for v in rng.uniform(-0.05, 0.05, 5))
        out.append(Scenario(goals=(tuple(map(float, g[0])), tuple(map(float, g[1]))), human_goal=0,
                            disturbances=d).to_dict())
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=300, help="scenarios per block (default 300)")
    p.add_argument("--blocks", type=int, default=20, help="blocks (default 20)")
    args = p.parse_args()
    if args.n < 1 or args.blocks < 1:
        p.error("--n and --blocks must be >= 1")
    block = scenarios(args.n)
    times, sums = [], []
    for k in range(args.blocks):
        t0 = time.perf_counter()
        total = sum(float(evaluate_scenario(sc, {"policy": "ho", "rate_hz": 40})["assessment"]) for sc in block)
        times.append(time.perf_counter() - t0)
        sums.append(total)
        print(f"block {k:2d}: {times[-1]:6.2f} s ({args.n / times[-1]:5.1f} eval/s), sum of assessments {total:.3f}",
              flush=True)
    half = max(1, args.blocks // 2)
    print(f"last/first half mean time: {np.mean(times[half:] or times) / np.mean(times[:half]):.3f}; "
          f"sums identical: {len(set(sums)) == 1}")


if __name__ == "__main__":
    main()
