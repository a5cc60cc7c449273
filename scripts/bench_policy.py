#!/usr/bin/env python3
"""Benchmark the assistance policies: CPU time [µs] of one ``act`` call (one control tick).

For each scene (2 goals: ``examples/scenarios/column.json``; 3 goals: the same column plus a side
goal; obstacle: ``examples/scenarios/obstacle.json``, 1 goal with 3 targets) and each policy, one
episode is run with the kinematic arm and the simulated human to record the per-tick inputs
``(ee_pos, ee_quat, user_twist, dt)``; then ``reset`` + the recorded ``act`` calls are replayed
and timed (the policy is deterministic, so the replay visits the same states). The time per tick
is the best of ``--repeats`` replays divided by the number of ticks (arm and human excluded). It
is process CPU time (``time.process_time``), less sensitive to other load than wall time.

``--baseline DIR``: also time the ``sa_qd_assist`` package found in ``DIR`` (e.g. a copy of the
previous version) on the same recorded inputs, in a subprocess, alternating rounds with the
current one, and print both side by side.

Usage: ``.venv/bin/python scripts/bench_policy.py [--repeats 5] [--baseline /tmp/old]``.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sa_qd_assist.policies.registry import POLICY_NAMES

ROOT = Path(__file__).resolve().parents[1]
POLICIES = POLICY_NAMES
SCENES = ("2 goals", "3 goals", "obstacle")


def _scenarios() -> dict:
    from sa_qd_assist.core.scenario import Scenario, load_scenario

    return {
        "2 goals": load_scenario(ROOT / "examples" / "scenarios" / "column.json"),
        "3 goals": Scenario([[0.125, 0.03], [0.125, 0.18], [0.2, 0.1]], 1, [0.0] * 5),
        "obstacle": load_scenario(ROOT / "examples" / "scenarios" / "obstacle.json"),
    }


def record_inputs() -> dict:
    """{(scene, policy): (scene object, [(ee_pos, ee_quat, user_twist, dt), ...])} of one episode each."""
    from sa_qd_assist.policies.registry import make_policy
    from sa_qd_worker.sim.episode import Episode, shared_arm
    from sa_qd_worker.sim.human_model import SimulatedHuman

    out = {}
    for label, scenario in _scenarios().items():
        for name in POLICIES:
            policy = make_policy(name)
            ep = Episode(scenario, arm=shared_arm("kinematic"))
            user = SimulatedHuman(scenario, ep.scene)
            policy.reset(ep.scene)
            calls = []
            while not ep.done:
                obs = ep.observe()
                u = user.act(obs.ee_pos)
                calls.append((obs.ee_pos.copy(), obs.ee_quat.copy(), u.copy(), ep.dt))
                ep.advance(policy.act(obs.ee_pos, obs.ee_quat, u, ep.dt), belief=policy.belief, user_twist=u)
            out[(label, name)] = (ep.scene, calls)
    return out


def time_policies(recorded: dict, repeats: int) -> dict:
    """{"scene|policy": µs per act call} with the sa_qd_assist importable now."""
    from sa_qd_assist.policies.registry import make_policy

    out = {}
    for (label, name), (scene, calls) in recorded.items():
        policy = make_policy(name)
        best = float("inf")
        for _ in range(repeats):
            t0 = time.process_time()
            policy.reset(scene)
            for pos, quat, u, dt in calls:
                policy.act(pos, quat, u, dt)
            best = min(best, time.process_time() - t0)
        out[f"{label}|{name}"] = 1e6 * best / len(calls)
    return out


def _keep_best(columns: dict[str, dict], name: str, times: dict[str, float]) -> None:
    old = columns.setdefault(name, {})
    for k, v in times.items():
        old[k] = min(v, old.get(k, float("inf")))


def _table(columns: dict[str, dict]) -> str:
    heads = list(columns)
    lines = [f"{'policy':<18}" + "".join(f"{s:>{12 * len(heads)}}" for s in SCENES)]
    lines.append(" " * 18 + "".join("".join(f"{h:>12}" for h in heads) for _ in SCENES))
    for name in POLICIES:
        row = f"{name:<18}"
        for s in SCENES:
            row += "".join(f"{columns[h][f'{s}|{name}']:>12.1f}" for h in heads)
        lines.append(row)
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="replays per policy and scene (best is kept)")
    ap.add_argument("--rounds", type=int, default=3, help="with --baseline: alternating rounds of --repeats each")
    ap.add_argument("--baseline", help="directory holding another sa_qd_assist package to time side by side")
    ap.add_argument("--_replay", help=argparse.SUPPRESS)  # internal: time a pickled recording, print JSON
    args = ap.parse_args()

    if args._replay:
        with open(args._replay, "rb") as fh:
            recorded = pickle.load(fh)
        print(json.dumps(time_policies(recorded, args.repeats)))
        return

    sys.path.insert(0, str(ROOT))
    recorded = record_inputs()
    ticks = {s: len(recorded[(s, "ho")][1]) for s in SCENES}
    columns: dict[str, dict] = {}
    if args.baseline:
        with tempfile.NamedTemporaryFile(suffix=".pkl", delete=False) as fh:
            pickle.dump(recorded, fh)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(args.baseline).resolve()), str(ROOT)]))
        cmd = [sys.executable, __file__, "--_replay", fh.name, "--repeats", str(args.repeats)]
        try:
            for _ in range(max(1, args.rounds)):
                res = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
                _keep_best(columns, "baseline", json.loads(res.stdout.strip().splitlines()[-1]))
                _keep_best(columns, "current", time_policies(recorded, args.repeats))
        finally:
            os.unlink(fh.name)
    else:
        columns["current"] = time_policies(recorded, args.repeats)
    print(f"CPU µs per act() call (best of {args.repeats} replays); ticks per episode ('ho'): {ticks}")
    print(_table(columns))
    if args.baseline:
        print("speed-up (baseline / current): " + ", ".join(
            f"{k}: {columns['baseline'][k] / columns['current'][k]:.1f}x" for k in columns["current"]))


if __name__ == "__main__":
    main()
