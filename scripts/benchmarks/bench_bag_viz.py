#!/usr/bin/env python3
"""Cost of the visualization topics of an evaluation bag (``/tf``, ``/tf_static``,
``/robot_description``, ``/scene_markers``; ``options_json`` ``record_viz``), in one run.

Starts one ``sa-qd worker`` in an isolated ROS domain, warms it up, then evaluates each
scenario N times with ``record_viz: true`` and N times with ``record_viz: false``,
interleaved (so both see the same machine load), and prints as JSON, per setting: wall
time per evaluation [ms] and per tick [ms], bag size [KB] and messages per bag, and the
differences. Every pair of results must be identical (recording never changes the
episode), else exit 1. ``--keep DIR`` copies one bag with the visualization topics of
each scenario there (e.g. for ``sa-qd replay BAG --video``).

Usage: scripts/benchmarks/bench_bag_viz.py [--n 12] [--policy ho] [--scenario FILE.json ...] [--json OUT] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

# the sibling benchmark's scenarios and wait (Python puts this folder first on sys.path)
from bench_ros import SCENARIOS, _wait_ready

ROOT = Path(__file__).resolve().parents[2]


def _bag(path: Path) -> tuple[int, int]:
    """(bytes on disk, messages) of a bag folder."""
    import yaml

    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()), int(meta["message_count"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=12, help="evaluations per setting")
    ap.add_argument("--policy", default="ho")
    ap.add_argument("--scenario", action="append", default=[], help="scenario JSON (default: bench_ros's three)")
    ap.add_argument("--json", help="also write the report here")
    ap.add_argument("--keep", help="copy one viz bag per scenario into this folder")
    args = ap.parse_args()

    from sa_qd_worker.ros.processes import RosProcessGroup
    from sa_qd_worker.ros.ros_client import WorkerClient

    scenarios = [json.loads(Path(p).read_text()) for p in args.scenario] or SCENARIOS
    tmp = Path(tempfile.mkdtemp(prefix="sa-qd-bench-viz-"))
    data = {True: {"s": [], "ticks": 0, "bytes": [], "msgs": []}, False: {"s": [], "ticks": 0, "bytes": [], "msgs": []}}
    mismatches, kept = 0, []
    with RosProcessGroup(log_dir=tmp / "log") as group:
        log = tmp / "worker.log"
        proc = group.python("-m", "sa_qd_master.cli.main", "worker", "--id", "bviz", "--bag-dir", str(tmp / "bags"),
                            "--policy", args.policy, name="worker", stdout=log.open("wb"), cwd=str(ROOT))
        _wait_ready(log, proc)
        group.apply_to_current_process()
        with WorkerClient(worker_id="bviz", discover_timeout_s=30) as client:
            for viz in (True, False):  # warm-up, both paths
                client.evaluate(scenarios[0], options={"record_viz": viz}, timeout_s=120)
            for i in range(args.n):
                sc = scenarios[i % len(scenarios)]
                pair = {}
                for viz in ((True, False) if i % 2 == 0 else (False, True)):
                    t0 = time.perf_counter()
                    r = client.evaluate(sc, options={"record_viz": viz}, timeout_s=120,
                                        run_id=f"viz-{viz}", evaluation_id=i)
                    d = data[viz]
                    d["s"].append(time.perf_counter() - t0)
                    d["ticks"] += r["ticks"]
                    size, msgs = _bag(Path(r["bag_path"]))
                    d["bytes"].append(size)
                    d["msgs"].append(msgs)
                    pair[viz] = r
                    if viz and args.keep and i < len(scenarios):
                        dest = Path(args.keep) / f"scenario{i}"
                        shutil.rmtree(dest, ignore_errors=True)
                        shutil.copytree(r["bag_path"], dest)
                        kept.append(str(dest))
                same = {k for k in pair[True] if k not in ("wall_time", "bag_path") and pair[True][k] != pair[False][k]}
                mismatches += bool(same)
        worker_exit = RosProcessGroup.end(proc)

    def summary(d: dict) -> dict:
        return {"ms_per_eval": 1e3 * statistics.mean(d["s"]), "ms_per_tick": 1e3 * sum(d["s"]) / d["ticks"],
                "bag_kb": statistics.mean(d["bytes"]) / 1024, "messages_per_bag": statistics.mean(d["msgs"])}

    on, off = summary(data[True]), summary(data[False])
    report = {"n": args.n, "policy": args.policy, "ticks_per_eval": data[True]["ticks"] / args.n,
              "record_viz_true": on, "record_viz_false": off,
              "extra": {"ms_per_eval": on["ms_per_eval"] - off["ms_per_eval"],
                        "ms_per_tick": on["ms_per_tick"] - off["ms_per_tick"],
                        "time_pct": 100 * (on["ms_per_eval"] / off["ms_per_eval"] - 1),
                        "bag_kb": on["bag_kb"] - off["bag_kb"],
                        "size_pct": 100 * (on["bag_kb"] / off["bag_kb"] - 1)},
              "mismatches": mismatches, "worker_exit": worker_exit, "kept": kept}
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text)
    shutil.rmtree(tmp, ignore_errors=True)
    return 0 if mismatches == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
