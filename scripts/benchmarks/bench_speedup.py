#!/usr/bin/env python3
"""Side-by-side speed of the in-process evaluation: a base checkout against this one.

Two long-lived worker processes, one importing the code of ``BASE`` (a checkout of an
older commit), one this checkout's, run the same fixed scenarios
(:func:`sa_qd_worker.episode.run_episode`, explicit seed) in alternating blocks (base, new,
base, new, ...; one worker busy at a time), so slow phases of a shared machine hit both
alike. Per configuration it prints, for each version, the median over blocks of the time
per control tick [us] and the evaluations per second (reset, loop and measures included),
and the ratio base / new of the time per tick (wall time, or with ``--clock cpu`` the workers' CPU time,
less sensitive to other load on the machine). Each worker also checks that every block
gives the same assessments, and the two versions' sums of assessments are compared.

Usage: PYTHONPATH=. python scripts/benchmarks/bench_speedup.py /path/to/base-checkout
           [--n 20] [--blocks 5] [--policies ho blend-timid] [--kinds 2goal obstacle]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _layout(new: str, old: str):
    """Module ``new`` (the layered layout) or, for a checkout before it, ``old``."""
    import importlib

    try:
        return importlib.import_module(new)
    except ModuleNotFoundError:
        return importlib.import_module(old)

def _scenarios(kind: str, n: int, seed: int) -> list:
    """``n`` scenarios: '2goal' (as ``sa-qd bench eval``), '3goal' or 'obstacle'."""
    import numpy as np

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
        obstacle = None
        if kind == "obstacle":  # roughly between the start (0.125, -0.15) and the goals
            obstacle = Obstacle(float(rng.uniform(0.05, 0.2)), float(rng.uniform(-0.08, 0.05)),
                                float(rng.uniform(0.02, 0.06)))
        out.append(Scenario(goals=goals, human_goal=0, disturbances=dist, obstacle=obstacle))
    return out


def worker() -> int:
    """Serve blocks: read a JSON request per line, run it, answer a JSON line."""
    import sa_qd_worker
    run_episode = _layout("sa_qd_worker.sim.episode", "sa_qd_worker.episode").run_episode

    print(json.dumps({"ready": str(Path(sa_qd_worker.__file__).resolve().parent.parent)}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        scs = _scenarios(req["kind"], req["n"], req["seed"])
        for sc in scs[:2]:  # warm-up
            run_episode(sc, req["policy"], sim=req["sim"], rate_hz=req["rate"])
        t0, c0 = time.perf_counter(), time.process_time()
        results = [run_episode(sc, req["policy"], sim=req["sim"], rate_hz=req["rate"]) for sc in scs]
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(json.dumps({"seconds": seconds, "cpu": cpu, "ticks": sum(r.ticks for r in results),
                          "assessments": [r.assessment for r in results]}), flush=True)
    return 0


class _Worker:
    def __init__(self, checkout: str) -> None:
        env = dict(os.environ, PYTHONPATH=checkout)
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker"], env=env, text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.path = self._read()["ready"]

    def _read(self) -> dict:
        """The next JSON line (skipping what else is printed, e.g. pybullet's banner)."""
        while True:
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError("worker exited")
            if line.startswith("{"):
                return json.loads(line)

    def run(self, req: dict) -> dict:
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("base", nargs="?", help="checkout of the base commit (its root, put on PYTHONPATH)")
    p.add_argument("--new", default=str(Path(__file__).resolve().parents[2]),
                   help="checkout of the new code (default: this one)")
    p.add_argument("--n", type=int, default=20, help="scenarios per block")
    p.add_argument("--blocks", type=int, default=5, help="blocks per version and configuration")
    p.add_argument("--policies", nargs="+", default=["ho", "blend-timid"])
    p.add_argument("--kinds", nargs="+", default=["2goal", "obstacle"], choices=("2goal", "3goal", "obstacle"))
    p.add_argument("--sim", default="kinematic")
    p.add_argument("--rate", type=float, default=40.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--clock", choices=("seconds", "cpu"), default="seconds",
                   help="wall time (default) or the worker's CPU time (less sensitive to a loaded machine)")
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.worker:
        return worker()
    if not args.base:
        p.error("the base checkout is required")
    workers = {"base": _Worker(os.path.abspath(args.base)), "new": _Worker(os.path.abspath(args.new))}
    for name, w in workers.items():
        print(f"{name}: {w.path}")
    print(f"{args.sim}, {args.rate:g} Hz, {args.n} scenarios x {args.blocks} blocks per version, interleaved; "
          f"{'wall' if args.clock == 'seconds' else 'CPU'} time, median over blocks")
    print(f"{'policy':>18} {'kind':>8} | {'base us/tick':>12} {'eval/s':>7} | {'new us/tick':>11} {'eval/s':>7} "
          f"| {'speed-up':>8} | same results")
    try:
        for policy in args.policies:
            for kind in args.kinds:
                req = {"policy": policy, "kind": kind, "n": args.n, "seed": args.seed, "sim": args.sim,
                       "rate": args.rate}
                runs: dict[str, list[dict]] = {"base": [], "new": []}
                for b in range(args.blocks):
                    for name in (("base", "new") if b % 2 == 0 else ("new", "base")):
                        runs[name].append(workers[name].run(req))
                us = {k: statistics.median(r[args.clock] / r["ticks"] * 1e6 for r in v) for k, v in runs.items()}
                eps = {k: statistics.median(args.n / r[args.clock] for r in v) for k, v in runs.items()}
                same = all(r["assessments"] == runs["base"][0]["assessments"] for v in runs.values() for r in v)
                print(f"{policy:>18} {kind:>8} | {us['base']:12.1f} {eps['base']:7.1f} | {us['new']:11.1f} "
                      f"{eps['new']:7.1f} | {us['base'] / us['new']:7.2f}x | {same}", flush=True)
    finally:
        for w in workers.values():
            w.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
