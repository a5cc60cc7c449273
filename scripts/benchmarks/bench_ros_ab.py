#!/usr/bin/env python3
"""Two code versions of the ROS worker side by side: per-tick overhead, as multiples of the floor.

Starts one ``sa-qd worker`` (``--nodes inprocess``, events executor, bags in a temporary
folder) from each of two checkouts (``--base``, ``--new``: each worker runs that tree's code,
``PYTHONPATH`` and working directory set to it; the shared interpreter is this one) in one
isolated ROS domain. Then, for ``--rounds`` rounds: one run of the floor
(scripts/benchmarks/bench_ros_floor.py, 2,000 ticks), and ``--n`` scenarios of bench_ros.py, each
evaluated in-process, then by both workers without bags, then with bags (the order of the
two workers alternating), so both versions see the same machine load. Prints JSON: ms per
tick of each, the overhead (ROS minus in-process) per tick, as a multiple of the floor
(median of the rounds), new over base, and the results that differ from the in-process
ones (must be 0).

Usage: scripts/benchmarks/bench_ros_ab.py --base DIR [--new DIR] [--n 6] [--rounds 2]
(a second checkout: ``git worktree add --detach DIR COMMIT``; it can share this .venv.)
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="checkout of the base version")
    ap.add_argument("--new", default=str(ROOT), help="checkout of the new version (default: this one)")
    ap.add_argument("--n", type=int, default=6, help="scenarios per round (default 6)")
    ap.add_argument("--rounds", type=int, default=2, help="rounds (default 2)")
    args = ap.parse_args(argv)
    trees = {"base": Path(args.base).resolve(), "new": Path(args.new).resolve()}
    for name, tree in trees.items():
        if not (tree / "sa_qd_worker").is_dir():
            print(f"bench_ros_ab.py: --{name} {tree}: not an sa-qd checkout", file=sys.stderr)
            return 2
    if args.n < 1 or args.rounds < 1:
        print("bench_ros_ab.py: --n and --rounds must be >= 1", file=sys.stderr)
        return 2
    from bench_ros import SCENARIOS, _wait_ready  # the sibling benchmark (its folder is first on sys.path)

    from sa_qd_worker.ros.processes import RosProcessGroup
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    tmp = Path(tempfile.mkdtemp(prefix="sa-qd-bench-ab-"))
    keys = [f"{w}-{b}" for w in trees for b in ("nobags", "bags")]
    wall = dict.fromkeys([*keys, "inprocess"], 0.0)
    ticks = dict.fromkeys(wall, 0)
    mismatches = dict.fromkeys(keys, 0)
    floor: list[float] = []
    with RosProcessGroup(log_dir=tmp / "log") as group:
        for w, tree in trees.items():
            log = tmp / f"worker-{w}.log"
            proc = group.python("-m", "sa_qd_master.cli.main", "worker", "--id", w, "--bag-dir", str(tmp / f"bags-{w}"),
                                name=w, stdout=log.open("wb"), cwd=str(tree), env={"PYTHONPATH": str(tree)})
            _wait_ready(log, proc)
        group.apply_to_current_process()
        clients = {w: WorkerClient(worker_id=w, discover_timeout_s=30) for w in trees}
        try:
            for client in clients.values():  # warm-up, both kinds
                client.evaluate(SCENARIOS[0], options={"record": False}, timeout_s=120)
                client.evaluate(SCENARIOS[0], options={}, timeout_s=120)
            evaluate_scenario(SCENARIOS[0], {"policy": "ho"})
            for r in range(args.rounds):
                log = tmp / f"floor-{r}.log"
                floor_script = ROOT / "scripts" / "benchmarks" / "bench_ros_floor.py"
                proc = group.python(str(floor_script), "--ticks", "2000", "--runs", "1",
                                    name="floor", stdout=log.open("wb"))
                if proc.wait(timeout=600) != 0:
                    raise RuntimeError(f"bench_ros_floor.py failed:\n{log.read_text(errors='replace')}")
                floor.append(json.loads(log.read_text().strip().splitlines()[-1])["ms_per_tick"])
                for i in range(args.n):
                    sc = SCENARIOS[i % len(SCENARIOS)]
                    t0 = time.perf_counter()
                    ref = evaluate_scenario(sc, {"policy": "ho"})
                    wall["inprocess"] += time.perf_counter() - t0
                    ticks["inprocess"] += ref["ticks"]
                    order = list(trees) if (i + r) % 2 == 0 else list(trees)[::-1]
                    for bags in ("nobags", "bags"):
                        for w in order:
                            t0 = time.perf_counter()
                            res = clients[w].evaluate(sc, options={"record": bags == "bags"}, timeout_s=120,
                                                      run_id=f"ab{r}", evaluation_id=i)
                            wall[f"{w}-{bags}"] += time.perf_counter() - t0
                            ticks[f"{w}-{bags}"] += res["ticks"]
                            mismatches[f"{w}-{bags}"] += any(res[k] != ref[k] for k in ref if k != "wall_time")
        finally:
            for client in clients.values():
                client.close()
    ms = {k: 1e3 * wall[k] / ticks[k] for k in wall}
    floor_ms = statistics.median(floor)
    overhead = {k: ms[k] - ms["inprocess"] for k in keys}
    out = {
        "evaluations_each": args.n * args.rounds, "ms_per_tick": {k: round(v, 3) for k, v in ms.items()},
        "floor_ms_per_tick": round(floor_ms, 3), "floor_runs_ms_per_tick": floor,
        "overhead_ms_per_tick": {k: round(v, 3) for k, v in overhead.items()},
        "overhead_x_floor": {k: round(v / floor_ms, 2) for k, v in overhead.items()},
        "overhead_new_over_base": {b: round(overhead[f"new-{b}"] / overhead[f"base-{b}"], 3)
                                   for b in ("nobags", "bags")},
        "mismatches": mismatches,
    }
    print(json.dumps(out, indent=2))
    return 0 if not any(mismatches.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
