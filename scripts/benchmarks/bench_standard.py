#!/usr/bin/env python3
"""Cost of the standard-message contract against the sa-qd contract, side by side in one run.

Two workers with ``--policy external`` in one isolated ROS domain, each driving an external
node in its own process that commands exactly what the user commands (pure teleoperation,
so both run the same trajectories, tick for tick):

* ``sa_qd``: the sa-qd contract and tests/ros/nodes/external_assist.py (Scene, k-th pose
  paired with k-th twist, a Belief per tick);
* ``standard``: ``--contract standard`` (sim-time stepping) and
  examples/third_party_assist_node.py with ``max_alpha:=0`` (timer on sim time, standard
  messages only).

Evaluations alternate between the two workers (the three scenarios of the tests, no bags),
after one warm-up each. Prints JSON: evaluations/s, ms per tick, the arm's per-tick latency
(median / p95 [ms], from publishing a tick's observation to holding its inputs, read from
bags of one extra evaluation each) and whether both gave the same results.

``--wall K``: afterwards, a third worker with ``--stepping wall-clock`` and the example node
on wall time (its assisting default, ``max_alpha`` 0.7) evaluates each scenario K times;
prints, per scenario, how many distinct results (all keys but timings) and the range of
ticks and assessment [s] (wall-clock stepping is not bit-identical: this says how much).

Usage: scripts/benchmarks/bench_standard.py [--n 12] [--wall K] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

# the same three scenarios as the sibling bench_ros.py (Python puts this folder first on sys.path)
from bench_ros import SCENARIOS

ROOT = Path(__file__).resolve().parents[2]

IGNORED = ("wall_time", "bag_path", "worker_id", "final_belief", "outcome")


def _wait_line(log: Path, proc, text: str, timeout_s: float = 90.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if log.exists() and text in log.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            raise RuntimeError(f"process exited:\n{log.read_text(errors='replace')}")
        time.sleep(0.05)
    raise TimeoutError(f"no {text!r} in {log}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=12, help="timed evaluations per contract (default 12)")
    ap.add_argument("--wall", type=int, default=0, metavar="K",
                    help="also evaluate each scenario K times with --stepping wall-clock (default 0: no)")
    ap.add_argument("--json", help="also write the JSON here")
    args = ap.parse_args(argv)

    import yaml

    from sa_qd_worker.ros.processes import RosProcessGroup

    tmp = Path(tempfile.mkdtemp(prefix="sa-qd-bench-standard-"))
    group = RosProcessGroup(log_dir=tmp / "roslog")
    try:
        nodes = {
            "sa_qd": ([], [str(ROOT / "tests/ros/nodes/external_assist.py"), "--ns", "/sa_qd/workers/sa_qd"]),
            "standard": (["--contract", "standard"], [
                str(ROOT / "examples/third_party_assist_node.py"), "--ros-args", "-r", "__ns:=/sa_qd/workers/standard",
                "-p", "use_sim_time:=true", "-r", "/clock:=/sa_qd/workers/standard/clock",
                "-r", "teleop/cmd_vel:=human/cmd_vel", "-r", "assist/cmd_vel:=cmd_vel", "-p", "max_alpha:=0.0"]),
        }
        for wid, (flags, node) in nodes.items():
            log = tmp / f"worker-{wid}.log"
            proc = group.python("-m", "sa_qd_master.cli.main", "worker", "--id", wid, "--policy", "external",
                                "--bag-dir", str(tmp / "bags"), *flags, name=f"worker-{wid}", stdout=log.open("wb"),
                                cwd=str(ROOT))
            _wait_line(log, proc, '{"event": "ready"')
            group.python(*node, name=f"node-{wid}", stdout=(tmp / f"node-{wid}.log").open("wb"))
        group.apply_to_current_process()
        from sa_qd_worker.ros.ros_client import WorkerClient

        clients = {wid: WorkerClient(worker_id=wid, discover_timeout_s=30) for wid in nodes}
        opts = {"record": False, "tick_timeout_s": 30, "ready_timeout_s": 60}
        wall = {wid: 0.0 for wid in nodes}
        ticks = {wid: 0 for wid in nodes}
        results: dict[str, list[dict]] = {wid: [] for wid in nodes}
        latency = {}
        try:
            for wid, client in clients.items():  # warm-up, and one bag for the tick latency
                res = client.evaluate(SCENARIOS[0], options={**opts, "record": True}, timeout_s=300)
                meta = yaml.safe_load((Path(res["bag_path"]) / "metadata.yaml").read_text())
                latency[wid] = json.loads(meta["rosbag2_bagfile_information"]["custom_data"]["sa_qd.tick_latency_ms"])
            for i in range(args.n):
                for wid, client in clients.items():
                    t0 = time.perf_counter()
                    res = client.evaluate(SCENARIOS[i % len(SCENARIOS)], options=opts, timeout_s=300)
                    wall[wid] += time.perf_counter() - t0
                    ticks[wid] += res["ticks"]
                    results[wid].append({k: v for k, v in res.items() if k not in IGNORED})
        finally:
            for client in clients.values():
                client.close()
        out = {
            "n": args.n, "mean_ticks": statistics.mean(r["ticks"] for r in results["sa_qd"]),
            "same_results": results["sa_qd"] == results["standard"],
            **{wid: {"evals_per_s": round(args.n / wall[wid], 3), "ms_per_tick": round(1e3 * wall[wid] / ticks[wid], 3),
                     "tick_latency_ms": {k: round(v, 3) for k, v in latency[wid].items()}} for wid in nodes},
        }
        out["standard_vs_sa_qd"] = round(out["standard"]["evals_per_s"] / out["sa_qd"]["evals_per_s"], 3)
        if args.wall:
            out["wall_clock"] = _wall_clock(group, tmp, args.wall)
        text = json.dumps(out, indent=2)
        print(text)
        if args.json:
            Path(args.json).write_text(text + "\n")
        return 0
    finally:
        group.stop()


def _wall_clock(group, tmp: Path, k: int) -> list[dict]:
    """Each scenario ``k`` times through a ``--stepping wall-clock`` worker (see --wall)."""
    from sa_qd_worker.ros.ros_client import WorkerClient

    wid = "wall"
    log = tmp / "worker-wall.log"
    proc = group.python("-m", "sa_qd_master.cli.main", "worker", "--id", wid, "--policy", "external",
                        "--no-bags", "--contract", "standard", "--stepping", "wall-clock", name="worker-wall",
                        stdout=log.open("wb"), cwd=str(ROOT))
    _wait_line(log, proc, '{"event": "ready"')
    group.python(str(ROOT / "examples/third_party_assist_node.py"), "--ros-args", "-r", f"__ns:=/sa_qd/workers/{wid}",
                 "-r", "teleop/cmd_vel:=human/cmd_vel", "-r", "assist/cmd_vel:=cmd_vel", name="node-wall",
                 stdout=(tmp / "node-wall.log").open("wb"))
    rows = []
    with WorkerClient(worker_id=wid, discover_timeout_s=30) as client:
        for i, scenario in enumerate(SCENARIOS):
            res = [client.evaluate(scenario, options={"ready_timeout_s": 60}, timeout_s=300) for _ in range(k)]
            keyed = [json.dumps({key: v for key, v in r.items() if key not in ("wall_time", "bag_path", "worker_id")},
                                sort_keys=True) for r in res]
            rows.append({"scenario": i, "runs": k, "distinct_results": len(set(keyed)),
                         "ticks": [min(r["ticks"] for r in res), max(r["ticks"] for r in res)],
                         "assessment_s": [min(r["assessment"] for r in res), max(r["assessment"] for r in res)],
                         "outcomes": sorted({r["outcome"] for r in res})})
    return rows


if __name__ == "__main__":
    sys.exit(main())
