#!/usr/bin/env python3
"""Benchmark of the ROS 2 worker against the in-process evaluation, in the same run.

For each node layout (``inprocess``: human and assistance nodes in the worker's executor;
``processes``: each in its own process) it starts ``sa-qd worker`` in an isolated ROS domain,
warms it up, then times N evaluations without bags and N with bags (zstd, then none), and
N in-process evaluations (``evaluate_scenario``) in this process. It checks every ROS
result against the in-process one (bit-identical) and prints, as JSON:

* evaluations per second over ROS and in-process, and their ratio (the figure);
* ms per control tick over ROS (worker wall time / ticks) and the ROS overhead per tick
  ((ROS - in-process) / ticks);
* bag cost per evaluation: extra worker wall time [ms] and size on disk [KB], zstd and none.

Usage: scripts/bench_ros.py [--n 10] [--policy ho] [--layouts inprocess,processes] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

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


def bench_layout(layout: str, n: int, policy: str, tmp: Path) -> dict:
    from sa_qd_worker.episode import evaluate_scenario
    from sa_qd_worker.processes import RosProcessGroup
    from sa_qd_worker.ros_client import WorkerClient

    with RosProcessGroup(log_dir=tmp / f"log-{layout}") as group:
        log = tmp / f"worker-{layout}.log"
        proc = group.python("-m", "sa_qd_master.cli", "worker", "--id", "bench", "--nodes", layout,
                            "--bag-dir", str(tmp / f"bags-{layout}"), "--assist", policy,
                            name="worker", stdout=log.open("wb"), cwd=str(ROOT))
        _wait_ready(log, proc)
        group.apply_to_current_process()
        with WorkerClient(worker_id="bench", discover_timeout_s=30) as client:
            client.evaluate(SCENARIOS[0], options={"record": False}, timeout_s=120)  # warm-up
            runs: dict[str, list[dict]] = {"nobag": [], "zstd": [], "none": []}
            mismatches = 0
            refs = [evaluate_scenario(s, {"policy": policy}) for s in SCENARIOS]
            t_ros = {}
            for mode in runs:
                opts = {"record": False} if mode == "nobag" else {"compression": mode}
                t0 = time.perf_counter()
                for i in range(n):
                    k = i % len(SCENARIOS)
                    r = client.evaluate(SCENARIOS[k], options=opts, timeout_s=120, run_id=f"bench-{mode}",
                                        evaluation_id=i)
                    runs[mode].append(r)
                    if any(r[key] != refs[k][key] for key in refs[k] if key != "wall_time"):
                        mismatches += 1
                t_ros[mode] = time.perf_counter() - t0
        ros_ended = RosProcessGroup.end(proc)
    t0 = time.perf_counter()
    inproc_ticks = 0
    for i in range(n):
        inproc_ticks += evaluate_scenario(SCENARIOS[i % len(SCENARIOS)], {"policy": policy})["ticks"]
    t_in = time.perf_counter() - t0
    ticks = sum(r["ticks"] for r in runs["nobag"])
    wall = {m: statistics.mean(r["wall_time"] for r in rs) for m, rs in runs.items()}
    sizes = {m: statistics.mean(sum(f.stat().st_size for f in Path(r["bag_path"]).rglob("*") if f.is_file())
                                for r in runs[m]) for m in ("zstd", "none")}
    return {
        "layout": layout, "n": n, "policy": policy, "ticks_per_eval": ticks / n,
        "ros_evals_per_s": n / t_ros["nobag"], "inprocess_evals_per_s": n / t_in,
        "ratio_ros_over_inprocess": (n / t_ros["nobag"]) / (n / t_in),
        "ros_ms_per_tick": 1e3 * sum(r["wall_time"] for r in runs["nobag"]) / ticks,
        "inprocess_ms_per_tick": 1e3 * t_in / inproc_ticks,
        "ros_overhead_ms_per_tick": 1e3 * (t_ros["nobag"] - t_in) / ticks,
        "bag_ms_per_eval": {m: 1e3 * (wall[m] - wall["nobag"]) for m in ("zstd", "none")},
        "bag_kb_per_eval": {m: sizes[m] / 1024 for m in ("zstd", "none")},
        "mismatches": mismatches, "worker_exit": ros_ended,
    }


def bench_bag_writer(bench_dir: Path, reps: int = 20) -> dict:
    """Offline: re-write a recorded evaluation's messages with each compression [ms, KB]."""
    from sa_qd_worker.bag import BagRecorder, read_messages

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
    ap.add_argument("--json", help="also write the report here")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="sa-qd-bench-"))
    report = {"layouts": [bench_layout(lay, args.n, args.policy, tmp) for lay in args.layouts.split(",")]}
    report["bag_writer_offline"] = bench_bag_writer(tmp)
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text)
    return 0 if all(lay["mismatches"] == 0 for lay in report["layouts"]) else 1


if __name__ == "__main__":
    sys.exit(main())
