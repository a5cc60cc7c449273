#!/usr/bin/env python3
"""Where the ROS worker's per-tick time goes: its nodes driven in this process, timed, then profiled.

Builds the worker's node stack as ``sa-qd worker --nodes inprocess`` does (arm, human and
assistance nodes, lean, on rclpy's EventsExecutor; :class:`sa_qd_worker.cli.worker.WorkerStack`)
in an isolated ROS domain, and runs bench_ros.py's scenarios straight through the arm node
(``ArmNode.start_episode``; with bags: an :class:`EvaluationBag` opened and finished as the
worker service does), without the service and client around it. Then:

1. timing (no profiler): ms per tick over the nodes, with bags and without, and of the
   in-process evaluation of the same scenarios, interleaved; the difference is the ROS path;
2. cProfile (only around the episodes): the profiled time per tick by where it is spent
   (own time of the functions, grouped: rclpy, message classes, conversions, the bag, the
   visualization topics, the lockstep store, the nodes' own code, simulation, policy, ...),
   then the top functions by own time. cProfile slows small Python calls down more than C
   calls: read the shares, and measure speed with bench_ros.py.

Usage: scripts/benchmarks/profile_ros.py [--n 12] [--policy ho] [--top 25] [--out PROF_PREFIX]
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: (group, substring of the file path or C function name), first match wins.
GROUPS = [
    ("bag (rosbags writer, BagRecorder)", ("rosbags/", "sa_qd_worker/ros/bag.py")),
    ("visualization topics (viz.py, link poses)", ("sa_qd_worker/ros/viz.py", "arm_model.py")),
    ("conversions (conversions.py, cdr.py)", ("sa_qd_assist/ros/conversions.py", "sa_qd_assist/ros/cdr.py")),
    ("message classes (rclpy generated __init__/setters)", ("_msgs/msg/", "builtin_interfaces/msg/",
                                                             "sa_qd_msgs/msg/")),
    ("rclpy serialize/deserialize", ("rclpy_serialize", "rclpy_deserialize", "rclpy/serialization.py")),
    ("rclpy publish", ("rclpy/publisher.py", "pybind11.publish")),
    ("rclpy executor (spin, dispatch)", ("spin_once", "rclpy/executors.py", "rclpy/experimental/",
                                          "rclpy/node.py", "rclpy/context.py", "rclpy/timer.py",
                                          "rclpy/subscription.py", "rclpy/", "_rclpy_pybind11")),
    ("lockstep store (lockstep.py)", ("sa_qd_worker/sim/lockstep.py",)),
    ("stepping record", ("stepping_record.py",)),
    ("arm node (arm_node.py, arm_outputs.py, graph_watch.py)", ("sa_qd_worker/ros/arm_node.py",
                                                               "sa_qd_worker/ros/arm_outputs.py",
                                                               "sa_qd_worker/ros/graph_watch.py")),
    ("human node", ("sa_qd_worker/ros/human_node.py",)),
    ("assistance node", ("sa_qd_assist/ros/assistance_node.py",)),
    ("simulation (episode, arm, PyBullet, human model)", ("sa_qd_worker/sim/", "pybullet")),
    ("policy (sa_qd_assist.policies)", ("sa_qd_assist/policies/", "sa_qd_assist/core/")),
    ("numpy", ("numpy",)),
]


def _group(file: str, func: str) -> str:
    key = f"{file}:{func}"
    for name, subs in GROUPS:
        if any(s in key for s in subs):
            return name
    return "other (Python built-ins, struct, time, ...)"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=12, help="evaluations per configuration (default 12)")
    ap.add_argument("--policy", default="ho", help="assistance policy (default ho)")
    ap.add_argument("--top", type=int, default=25, help="functions listed by own time (default 25)")
    ap.add_argument("--out", help="keep the cProfile files as OUT-bags.prof / OUT-nobags.prof")
    args = ap.parse_args(argv)
    if args.n < 1:
        print("profile_ros.py: --n must be >= 1", file=sys.stderr)
        return 2
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
    tmp = Path(tempfile.mkdtemp(prefix="sa-qd-profile-"))
    os.environ.setdefault("ROS_LOG_DIR", str(tmp / "roslog"))
    from bench_ros import SCENARIOS  # the sibling benchmark (a script's folder is first on sys.path)

    from sa_qd_assist.core.scenario import Scenario
    from sa_qd_assist.ros import conversions as cv
    from sa_qd_worker.cli.worker import WorkerStack
    from sa_qd_worker.ros.arm_node import EpisodeConfig
    from sa_qd_worker.ros.bag import EvaluationBag
    from sa_qd_worker.sim.episode import evaluate_scenario

    stack = WorkerStack(worker_id="prof", assist=args.policy, nodes="inprocess", executor="events", bag_dir=tmp)
    stack.start(timeout_s=60)
    arm, executor = stack.nodes[0], stack.executor
    counter = iter(range(10**9))

    def episode(sc: dict, record: bool) -> int:
        scenario = Scenario.from_dict(sc)
        bag = None
        if record:
            bag = EvaluationBag(tmp / "bags", run_id="prof", evaluation_id=next(counter), worker_id="prof",
                                scenario=scenario, scenario_topic="/sa_qd/prof/scenario",
                                result_topic="/sa_qd/prof/result")
        out: dict = {}
        arm.start_episode(scenario, EpisodeConfig(), recorder=bag.recorder if bag else None,
                          on_done=lambda result, error: out.update(result=result, error=error))
        while not out:
            executor.spin_once(timeout_sec=1.0)
        if out["error"]:
            raise RuntimeError(out["error"])
        if bag is not None:
            bag.finish(cv.result_msg(out["result"], ok=True, error="", run_id="prof", evaluation_id=0,
                                     worker_id="prof", policy=args.policy, sim="kinematic", rate_hz=30.0,
                                     stepping=arm.stepping.to_dict()), arm.now_ns)
        return out["result"]["ticks"]

    try:
        for sc in SCENARIOS:  # warm-up
            episode(sc, True)
            evaluate_scenario(sc, {"policy": args.policy})
        wall = {"bags": 0.0, "nobags": 0.0, "inprocess": 0.0}
        ticks = {"bags": 0, "nobags": 0, "inprocess": 0}
        for i in range(args.n):
            sc = SCENARIOS[i % len(SCENARIOS)]
            for key in ("bags", "nobags", "inprocess"):
                t0 = time.perf_counter()
                if key == "inprocess":
                    ticks[key] += evaluate_scenario(sc, {"policy": args.policy})["ticks"]
                else:
                    ticks[key] += episode(sc, key == "bags")
                wall[key] += time.perf_counter() - t0
        ms = {k: 1e3 * wall[k] / ticks[k] for k in wall}
        print(f"timing, {args.n} evaluations each (interleaved), ms per tick: "
              + ", ".join(f"{k} {v:.3f}" for k, v in ms.items())
              + f"; ROS path: bags {ms['bags'] - ms['inprocess']:.3f}, no bags {ms['nobags'] - ms['inprocess']:.3f}")
        for key in ("bags", "nobags"):
            prof = cProfile.Profile()
            n_ticks = 0
            prof.enable()
            for i in range(args.n):
                n_ticks += episode(SCENARIOS[i % len(SCENARIOS)], key == "bags")
            prof.disable()
            if args.out:
                prof.dump_stats(f"{args.out}-{key}.prof")
            stats = pstats.Stats(prof)
            total = sum(v[2] for v in stats.stats.values())
            groups: dict[str, float] = {}
            for (file, _, func), (_, _, tt, _, _) in stats.stats.items():
                g = _group(file, func)
                groups[g] = groups.get(g, 0.0) + tt
            print(f"\ncProfile, {key}: {1e6 * total / n_ticks:.0f} us per tick profiled; own time by group "
                  f"[us per tick, share]:")
            for g, t in sorted(groups.items(), key=lambda kv: -kv[1]):
                print(f"  {1e6 * t / n_ticks:8.1f}  {100 * t / total:5.1f} %  {g}")
            print(f"\ntop {args.top} by own time ({key}):")
            stats.sort_stats("tottime").print_stats(args.top)
    finally:
        stack.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
