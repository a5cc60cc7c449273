#!/usr/bin/env python3
"""Benchmark of the ROS 2 worker against the in-process evaluation, in the same run.

For each node layout (``inprocess``: human and assistance nodes in the worker's executor;
``processes``: each in its own process) and rclpy executor (``events``: the C++
EventsExecutor; ``single``: the SingleThreadedExecutor) it starts ``sa-qd worker`` in an
isolated ROS domain,
warms it up, then times N evaluations without bags and N with bags (zstd, then none), and
N in-process evaluations (``evaluate_scenario``) in this process. Between these phases
(while the worker is idle) it runs the floor, scripts/benchmarks/bench_ros_floor.py (a bare rclpy
exchange of the same six messages per tick, same QoS and executor, no sa-qd code), three
times. It checks every ROS result against the in-process one (bit-identical) and prints,
as JSON:

* evaluations per second over ROS and in-process, and their ratio (the figure);
* ms per control tick over ROS (without bags, and with zstd bags, the default) and
  in-process, the ROS overhead per tick (ROS minus in-process), the floor's ms per tick
  (median of its runs) and the overhead as a multiple of the floor (``overhead_x_floor``,
  ``overhead_bags_x_floor``), and the arm's
  per-tick latency (observation published -> every input of the tick back; median, p95,
  max over the bags' ``sa_qd.tick_latency_ms`` metadata);
* bag cost per evaluation: size on disk [KB] (zstd and none) and, offline, the time [ms]
  to write a recorded evaluation's messages through the same recorder.

Usage: scripts/benchmarks/bench_ros.py [--n 12] [--policy ho] [--layouts inprocess,processes]
                            [--executors events,single] [--floor-ticks 2000] [--json OUT]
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

SCENARIOS = [
    {"goals": [[0.05, 0.1], [0.2, 0.15]], "human_goal": 0, "disturbances": [0.01, -0.02, 0.03, 0.0, 0.01],
     "obstacle": None},
    {"goals": [[0.0, 0.2], [0.125, 0.1], [0.25, 0.05]], "human_goal": 2,
     "disturbances": [-0.05, 0.05, -0.05, 0.05, -0.05], "obstacle": None},
    {"goals": [[0.15, 0.15]], "human_goal": 0, "disturbances": [0.0, 0.02, 0.0, -0.02, 0.0],
     "obstacle": {"x": 0.13, "y": 0.02, "radius": 0.04}},
]


def _wait_ready(log: Path, proc, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if log.exists() and '{"event": "ready"' in log.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            raise RuntimeError(f"worker exited:\n{log.read_text(errors='replace')}")
        time.sleep(0.05)
    raise TimeoutError("worker not ready")


def _bag_info(path: Path) -> tuple[float, dict]:
    """(size on disk [bytes], tick latency stats [ms]) of a bag folder."""
    import yaml

    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    stats = json.loads((meta.get("custom_data") or {}).get("sa_qd.tick_latency_ms", "{}"))
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()), stats


def run_floor(group, executor: str, ticks: int, log: Path) -> float:
    """One run of scripts/bench_ros_floor.py in ``group``'s ROS domain: ms per tick."""
    floor = ROOT / "scripts" / "benchmarks" / "bench_ros_floor.py"
    proc = group.python(str(floor), "--ticks", str(ticks), "--runs", "1",
                        "--executor", executor, name="floor", stdout=log.open("wb"))
    if proc.wait(timeout=600) != 0:
        raise RuntimeError(f"bench_ros_floor.py failed:\n{log.read_text(errors='replace')}")
    return json.loads(log.read_text().strip().splitlines()[-1])["ms_per_tick"]


def bench_layout(layout: str, executor: str, n: int, policy: str, tmp: Path, floor_ticks: int = 2000) -> dict:
    """One worker configuration. ROS and in-process evaluations are interleaved (one of
    each per scenario), so both see the same machine load; the floor runs between the
    phases."""
    from sa_qd_worker.ros.processes import RosProcessGroup
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    tag = f"{layout}-{executor}"
    t_ros = t_in = 0.0
    ticks = mismatches = 0
    t_bags = 0.0
    ticks_bags = 0
    floor: list[float] = []
    sizes: dict[str, list[float]] = {"zstd": [], "none": []}
    lat: list[dict] = []
    with RosProcessGroup(log_dir=tmp / f"log-{tag}") as group:
        log = tmp / f"worker-{tag}.log"
        proc = group.python("-m", "sa_qd_master.cli.main", "worker", "--id", "bench", "--nodes", layout,
                            "--executor", executor, "--bag-dir", str(tmp / f"bags-{tag}"), "--policy", policy,
                            name="worker", stdout=log.open("wb"), cwd=str(ROOT))
        _wait_ready(log, proc)
        group.apply_to_current_process()
        with WorkerClient(worker_id="bench", discover_timeout_s=30) as client:
            client.evaluate(SCENARIOS[0], options={"record": False}, timeout_s=120)  # warm-up
            evaluate_scenario(SCENARIOS[0], {"policy": policy})
            floor.append(run_floor(group, executor, floor_ticks, tmp / f"floor-{tag}-0.log"))
            for i in range(n):
                sc = SCENARIOS[i % len(SCENARIOS)]
                t0 = time.perf_counter()
                r = client.evaluate(sc, options={"record": False}, timeout_s=120)
                t1 = time.perf_counter()
                ref = evaluate_scenario(sc, {"policy": policy})
                t_in += time.perf_counter() - t1
                t_ros += t1 - t0
                ticks += r["ticks"]
                mismatches += any(r[k] != ref[k] for k in ref if k != "wall_time")
            floor.append(run_floor(group, executor, floor_ticks, tmp / f"floor-{tag}-1.log"))
            for comp in ("zstd", "none"):
                for i in range(n):
                    t0 = time.perf_counter()
                    r = client.evaluate(SCENARIOS[i % len(SCENARIOS)], options={"compression": comp},
                                        timeout_s=120, run_id=f"bench-{comp}", evaluation_id=i)
                    if comp == "zstd":
                        t_bags += time.perf_counter() - t0
                        ticks_bags += r["ticks"]
                    size, stats = _bag_info(Path(r["bag_path"]))
                    sizes[comp].append(size)
                    lat.append(stats)
            floor.append(run_floor(group, executor, floor_ticks, tmp / f"floor-{tag}-2.log"))
        ros_ended = RosProcessGroup.end(proc)
    in_ms = 1e3 * t_in / ticks
    floor_ms = statistics.median(floor)
    overhead = 1e3 * (t_ros - t_in) / ticks
    overhead_bags = 1e3 * t_bags / ticks_bags - in_ms
    return {
        "layout": layout, "executor": executor, "n": n, "policy": policy, "ticks_per_eval": ticks / n,
        "ros_evals_per_s": n / t_ros, "inprocess_evals_per_s": n / t_in,
        "ratio_ros_over_inprocess": t_in / t_ros,
        "ros_ms_per_tick": 1e3 * t_ros / ticks, "inprocess_ms_per_tick": 1e3 * t_in / ticks,
        "ros_overhead_ms_per_tick": overhead,
        "ros_bags_ms_per_tick": 1e3 * t_bags / ticks_bags, "ros_overhead_bags_ms_per_tick": overhead_bags,
        "floor_ms_per_tick": floor_ms, "floor_runs_ms_per_tick": floor,
        "overhead_x_floor": overhead / floor_ms, "overhead_bags_x_floor": overhead_bags / floor_ms,
        "tick_latency_ms": {"median": statistics.median(x["median"] for x in lat),
                            "p95": statistics.median(x["p95"] for x in lat),
                            "max": max(x["max"] for x in lat)},
        "bag_kb_per_eval": {m: statistics.mean(v) / 1024 for m, v in sizes.items()},
        "mismatches": mismatches, "worker_exit": ros_ended,
    }


def bench_bag_writer(bench_dir: Path, reps: int = 20) -> dict:
    """Offline: re-write a recorded evaluation's messages with each compression [ms, KB]."""
    from sa_qd_worker.ros.bag import BagRecorder, read_messages

    src = next(iter(sorted(bench_dir.glob("bags-*/bench-zstd/*"))), None)
    if src is None:
        return {}
    tmp = bench_dir / "rewrite"
    msgs = list(read_messages(src, deserialize=False))
    out = {}
    for comp in ("zstd", "none"):
        times, size = [], 0
        for i in range(reps):
            t0 = time.perf_counter()
            rec = BagRecorder(tmp / f"{comp}-{i}", start_wall_ns=0, compression=comp)
            for topic, mt, _, _ in msgs:
                rec.add_topic(topic, mt)
            for topic, _, t, raw in msgs:
                rec.write(topic, t, raw)
            rec.close()
            times.append(time.perf_counter() - t0)
            size = rec.size_bytes
        out[comp] = {"ms": 1e3 * statistics.median(times), "kb": size / 1024, "messages": len(msgs)}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=12, help="evaluations per configuration")
    ap.add_argument("--policy", default="ho")
    ap.add_argument("--layouts", default="inprocess,processes")
    ap.add_argument("--executors", default="events,single")
    ap.add_argument("--floor-ticks", type=int, default=2000, help="ticks per run of the floor (default 2000)")
    ap.add_argument("--json", help="also write the report here")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="sa-qd-bench-"))
    report = {"layouts": [bench_layout(lay, ex, args.n, args.policy, tmp, args.floor_ticks)
                          for lay in args.layouts.split(",") for ex in args.executors.split(",")]}
    report["bag_writer_offline"] = bench_bag_writer(tmp)
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text)
    return 0 if all(lay["mismatches"] == 0 for lay in report["layouts"]) else 1


if __name__ == "__main__":
    sys.exit(main())
