"""Outcome classes of the same random scenarios under each waypoint-advance rule.

Usage (from the checkout)::

    python scripts/studies/outcome_classes.py [--n 300] [--goals 2] [--policy ho] [--seed 0]
                                              [--rules reference proximity] [--json OUT.json]

Scenarios: goals uniform in the paper's region (x in [0, 0.25], y in [0, 0.2]), the human's
goal 0, disturbances uniform in [-0.05, 0.05] (the random-search distribution), drawn from
``numpy.random.default_rng(seed)``. Every scenario is run once per rule, in process,
kinematic arm, default rate. Prints a table of outcome counts per rule, the scenarios whose
class changed, and (with ``--json``) every scenario with its outcome per rule.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time

import numpy as np

from sa_qd_assist.core.scenario import Scenario
from sa_qd_master.search.spaces import GoalsEncoding
from sa_qd_worker.sim.episode import OUTCOMES, run_episode
from sa_qd_worker.sim.human_model import ADVANCE_RULES


def random_scenarios(n: int, goals: int, seed: int) -> list[Scenario]:
    """``n`` scenarios as random search draws them from ``default_rng(seed)``: uniform in the
    parameter box of the goal encoding (the scenario ranges of sa_qd_assist.core.scenario)."""
    rng = np.random.default_rng(seed)
    enc = GoalsEncoding(n_goals=goals)
    return [enc.to_scenario(rng.uniform(enc.lower, enc.upper)) for _ in range(n)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=300)
    p.add_argument("--goals", type=int, default=2, choices=(2, 3))
    p.add_argument("--policy", default="ho")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rules", nargs="+", default=list(ADVANCE_RULES), choices=ADVANCE_RULES)
    p.add_argument("--json", metavar="OUT.json")
    args = p.parse_args(argv)
    scenarios = random_scenarios(args.n, args.goals, args.seed)
    rows = []
    t0 = time.perf_counter()
    for sc in scenarios:
        row = {"scenario": sc.to_dict()}
        for rule in args.rules:
            r = run_episode(sc, args.policy, advance_rule=rule)
            row[rule] = {"outcome": r.outcome, "assessment": r.assessment}
        rows.append(row)
    wall = time.perf_counter() - t0
    counts = {rule: collections.Counter(r[rule]["outcome"] for r in rows) for rule in args.rules}
    print(f"{args.n} random {args.goals}-goal scenarios, seed {args.seed}, policy {args.policy}, "
          f"{wall:.0f} s")
    print(f"{'outcome':<20}" + "".join(f"{rule:>12}" for rule in args.rules))
    for o in OUTCOMES:
        print(f"{o:<20}" + "".join(f"{counts[rule][o]:>12}" for rule in args.rules))
    if len(args.rules) == 2:
        a, b = args.rules
        moved = collections.Counter((r[a]["outcome"], r[b]["outcome"]) for r in rows
                                    if r[a]["outcome"] != r[b]["outcome"])
        print(f"changed class ({a} -> {b}):")
        for (x, y), k in moved.most_common():
            print(f"  {x:<20} {y:<20} {k}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "counts": {k: dict(v) for k, v in counts.items()},
                       "rows": rows}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
