#!/usr/bin/env python3
"""Bit-identity check of the in-process evaluation: every result field of a fixed scenario set.

Runs fixed scenarios (explicit seeds) through :func:`sa_qd_worker.episode.run_episode` with
every policy of :data:`sa_qd_assist.policies.POLICY_NAMES`: 2-goal, 3-goal and obstacle
scenarios in kinematic mode at 40 Hz, a few at 10 and 20 Hz, a few in dynamic mode, and some
with a per-tick trace. Writes a JSON of every result field, the final arm state (pose,
reference pose, joint state) and a SHA-256 of each trace, all floats as ``float.hex``, so the
output of two code versions can be compared exactly (``cmp`` or ``--compare``).

Usage (run with the code version under test on PYTHONPATH):
    PYTHONPATH=. python scripts/checks/check_identical.py out.json
    python scripts/checks/check_identical.py --compare base.json new.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from typing import Any

import numpy as np


def _layout(new: str, old: str):
    """Module ``new`` (the layered layout) or, for a checkout before it, ``old``."""
    import importlib

    try:
        return importlib.import_module(new)
    except ModuleNotFoundError:
        return importlib.import_module(old)

def _hex(x: Any) -> Any:
    """JSON-ready copy of ``x`` with every float (numpy included) as ``float.hex``."""
    if isinstance(x, (bool, np.bool_)) or x is None or isinstance(x, str):
        return bool(x) if isinstance(x, np.bool_) else x
    if isinstance(x, (float, np.floating)):
        return float(x).hex()
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, np.ndarray):
        return _hex(x.tolist())
    if isinstance(x, dict):
        return {str(k): _hex(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_hex(v) for v in x]
    raise TypeError(f"cannot encode {type(x).__name__}")


def scenarios(kind: str, n: int, seed: int) -> list:
    """``n`` scenarios of ``kind`` ('2goal', '3goal', 'obstacle') from ``seed``."""
    sc = _layout("sa_qd_assist.core.scenario", "sa_qd_worker.scenario")
    Obstacle, Scenario = sc.Obstacle, sc.Scenario

    # The ranges are written here on purpose, not read from the code under test: two code
    # versions must get the same scenarios, and an older checkout lacks today's constants.
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        n_goals = 3 if kind == "3goal" else 2
        goals = tuple((float(rng.uniform(0, 0.25)), float(rng.uniform(0, 0.2))) for _ in range(n_goals))
        dist = tuple(float(v) for v in rng.uniform(-0.05, 0.05, 5))
        human = int(rng.integers(n_goals))
        obstacle = None
        if kind == "obstacle":  # roughly between the start (0.125, -0.15) and the goals
            obstacle = Obstacle(float(rng.uniform(0.05, 0.2)), float(rng.uniform(-0.08, 0.05)),
                                float(rng.uniform(0.02, 0.06)))
        out.append(Scenario(goals=goals, human_goal=human, disturbances=dist, obstacle=obstacle))
    return out


def _trace_digest(trace: dict[str, list]) -> str:
    return hashlib.sha256(json.dumps(_hex(trace), sort_keys=True).encode()).hexdigest()


def run_case(sc: Any, policy: str, sim: str, rate: float, trace: bool) -> dict[str, Any]:
    ep = _layout("sa_qd_worker.sim.episode", "sa_qd_worker.episode")
    run_episode, shared_arm = ep.run_episode, ep.shared_arm

    res = run_episode(sc, policy, sim=sim, rate_hz=rate, trace=trace)
    arm = shared_arm(sim)
    d = res.to_dict()
    d["final_pose"] = [arm.ee_pose()[0], arm.ee_pose()[1]]
    d["final_reference"] = list(arm.reference_pose())
    d["final_joints"] = list(arm.joint_state())
    if trace:
        d["trace_sha256"] = _trace_digest(res.trace)
        d["trace_ticks"] = len(res.trace["t"])
    return {"scenario": sc.to_dict(), "policy": policy, "sim": sim, "rate_hz": rate,
            "trace": trace, "result": d}


def cases() -> list[tuple[Any, str, str, float, bool]]:
    """(scenario, policy, sim, rate_hz, trace) of the fixed set."""
    POLICY_NAMES = _layout("sa_qd_assist.policies.registry", "sa_qd_assist.policies").POLICY_NAMES

    sets = {"2goal": scenarios("2goal", 8, 101), "3goal": scenarios("3goal", 6, 202),
            "obstacle": scenarios("obstacle", 8, 303)}
    out = []
    for policy in POLICY_NAMES:
        for kind in ("2goal", "3goal", "obstacle"):
            for i, sc in enumerate(sets[kind]):
                out.append((sc, policy, "kinematic", 40.0, i == 0))
            out.append((sets[kind][1], policy, "kinematic", 10.0, False))
            out.append((sets[kind][2], policy, "kinematic", 20.0, kind == "obstacle"))
            out.append((sets[kind][3], policy, "dynamic", 40.0, kind == "2goal"))
    return out


def evaluate_dict_cases(first: int | None = None) -> list[dict[str, Any]]:
    """A few :func:`evaluate_scenario` calls (the process-pool entry); only the ``first`` ones if given."""
    evaluate_scenario = _layout("sa_qd_worker.sim.episode", "sa_qd_worker.episode").evaluate_scenario

    out = []
    for sc in scenarios("obstacle", 2, 404) + scenarios("2goal", 2, 505):
        for opts in ({}, {"policy": "blend-aggressive", "rate_hz": 20}):
            if first is not None and len(out) >= first:
                return out
            out.append({"scenario": sc.to_dict(), "options": opts, "result": evaluate_scenario(sc.to_dict(), opts)})
    return out


def compare(a_path: str, b_path: str) -> int:
    with open(a_path) as fa, open(b_path) as fb:
        a, b = json.load(fa), json.load(fb)
    if a == b:
        print(f"identical: {len(a['cases'])} episodes + {len(a['evaluate'])} evaluate_scenario calls")
        return 0
    bad = [i for i, (x, y) in enumerate(zip(a["cases"], b["cases"], strict=True)) if x != y]
    print(f"DIFFERENT: {len(bad)} of {len(a['cases'])} episodes differ, first {bad[:10]}")
    for i in bad[:3]:
        ra, rb = a["cases"][i]["result"], b["cases"][i]["result"]
        print(f"  case {i} ({a['cases'][i]['policy']}, {a['cases'][i]['sim']}, {a['cases'][i]['rate_hz']} Hz):",
              {k: (ra[k], rb.get(k)) for k in ra if ra[k] != rb.get(k)})
    if a["evaluate"] != b["evaluate"]:
        print("  evaluate_scenario results differ")
    return 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", help="JSON file to write")
    p.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two written files")
    p.add_argument("--first", type=int, default=None, metavar="N",
                   help="only the first N episodes and N evaluate_scenario calls (a smoke test; default all)")
    args = p.parse_args()
    if args.compare:
        return compare(*args.compare)
    if not args.out:
        p.error("give an output file or --compare A B")
    if args.first is not None and args.first < 1:
        p.error(f"--first: expected N >= 1, got {args.first}")
    data = {"cases": [_hex(run_case(*c)) for c in cases()[:args.first]],
            "evaluate": _hex(evaluate_dict_cases(args.first))}
    outcomes: dict[str, int] = {}
    for c in data["cases"]:
        outcomes[c["result"]["outcome"]] = outcomes.get(c["result"]["outcome"], 0) + 1
    with open(args.out, "w") as fh:
        json.dump(data, fh, indent=1, sort_keys=True)
    print(f"wrote {args.out}: {len(data['cases'])} episodes, outcomes {outcomes}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
