#!/usr/bin/env python3
"""How an rclpy timer node on sim time follows a stepped /clock (docs/topics.md, "Plugging in
your own node"): the measurement behind the standard contract's stepping rule.

A "lab" node in its own process (``use_sim_time``, a timer of ``1 / rate`` s, commanding a
TwistStamped stamped with the latest observation it holds) is driven step by step: observation
k (PoseStamped at t_k), optionally ``wait_for_all_acked``, clock -> t_k + P, wait for one command.
Episode starts:

* ``reset``: clock back to 0, then immediately the first step;
* ``reset_gap``: clock back to 0, 50 ms of wall time, then the first step;
* ``mono``: sim time runs on from the last clock (never backwards).

Per variant it counts commands computed from the step's own observation (``ok``), from an
older one (``stale``), steps without a command within 1 s (``timeout``) and extra commands
(``extra``), and the time one ``wait_for_all_acked`` took. Prints one JSON line per variant.

Usage: scripts/studies/sim_time_study.py [--episodes 20] [--steps 40] [--rate 40] [--ack]
"""

from __future__ import annotations

import argparse
import collections
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def lab(rate_hz: float) -> None:
    import rclpy
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from rclpy.executors import ExternalShutdownException
    from rclpy.parameter import Parameter

    rclpy.init()
    node = rclpy.create_node("lab", parameter_overrides=[Parameter("use_sim_time", value=True)])
    pub = node.create_publisher(TwistStamped, "cmd", 10)
    last = {"pose": None}
    node.create_subscription(PoseStamped, "pose", lambda m: last.__setitem__("pose", m), 10)

    def tick() -> None:
        out = TwistStamped()
        if last["pose"] is not None:
            out.header.stamp = last["pose"].header.stamp
        pub.publish(out)

    node.create_timer(1.0 / rate_hz, tick)
    print("ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def drive(mode: str, ack: bool, episodes: int, steps: int, rate_hz: float) -> dict:
    import rclpy
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    period = int(float(1.0 / rate_hz) * 1e9)
    rclpy.init()
    n = rclpy.create_node("drive")
    rel = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    clock_pub = n.create_publisher(Clock, "/clock", rel)
    pose_pub = n.create_publisher(PoseStamped, "pose", rel)
    q: collections.deque = collections.deque()
    n.create_subscription(TwistStamped, "cmd", lambda m: q.append(m), rel)
    ex = SingleThreadedExecutor()
    ex.add_node(n)
    while pose_pub.get_subscription_count() < 1 or clock_pub.get_subscription_count() < 1 or \
            n.count_publishers("cmd") < 1:
        ex.spin_once(timeout_sec=0.05)
    t_end = time.monotonic() + 0.5
    while time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.05)

    def clock(ns: int) -> None:
        m = Clock()
        m.clock.sec, m.clock.nanosec = divmod(ns, 10**9)
        clock_pub.publish(m)

    stats: collections.Counter = collections.Counter()
    ack_ms: list[float] = []
    epoch = 0
    for _ in range(episodes):
        if mode.startswith("reset"):
            epoch = 0
            clock(0)
            if mode == "reset_gap":
                time.sleep(0.05)
        for k in range(steps):
            p = PoseStamped()
            ns = epoch + k * period
            p.header.stamp.sec, p.header.stamp.nanosec = divmod(ns, 10**9)
            pose_pub.publish(p)
            if ack:
                t0 = time.perf_counter()
                pose_pub.wait_for_all_acked(Duration(seconds=1))
                ack_ms.append(1e3 * (time.perf_counter() - t0))
            clock(ns + period)
            t0 = time.monotonic()
            while not q and time.monotonic() - t0 < 1.0:
                ex.spin_once(timeout_sec=0.01)
            if not q:
                stats["timeout"] += 1
                break
            c = q.popleft()
            stats["ok" if c.header.stamp.sec * 10**9 + c.header.stamp.nanosec == ns else "stale"] += 1
        if mode == "mono":
            epoch += steps * period
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.1:
            ex.spin_once(timeout_sec=0.01)
        stats["extra"] += len(q)
        q.clear()
    n.destroy_node()
    rclpy.try_shutdown()
    out = {"mode": mode, "ack": ack, **{k: stats.get(k, 0) for k in ("ok", "stale", "timeout", "extra")}}
    if ack_ms:
        out["ack_ms_median"] = round(sorted(ack_ms)[len(ack_ms) // 2], 1)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--rate", type=float, default=40.0)
    ap.add_argument("--ack", action="store_true", help="also the variants with wait_for_all_acked (slow)")
    ap.add_argument("--lab", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--drive", nargs=2, metavar=("MODE", "ACK"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.lab:
        lab(a.rate)
        return 0
    if a.drive:
        print(json.dumps(drive(a.drive[0], a.drive[1] == "ack", a.episodes, a.steps, a.rate)), flush=True)
        return 0
    import tempfile

    from sa_qd_worker.ros.processes import RosProcessGroup

    tmp = Path(tempfile.mkdtemp(prefix="sa-qd-sim-time-"))
    for mode in ("reset", "reset_gap", "mono"):
        for ack in ((False, True) if a.ack else (False,)):
            group = RosProcessGroup(log_dir=tmp / "roslog")
            try:
                log = tmp / f"lab-{mode}-{ack}.log"
                proc = group.python(__file__, "--lab", "--rate", str(a.rate), name="lab", stdout=log.open("wb"))
                while "ready" not in log.read_text() and proc.poll() is None:
                    time.sleep(0.05)
                out = group.python(__file__, "--drive", mode, "ack" if ack else "noack", "--episodes",
                                   str(a.episodes), "--steps", str(a.steps), "--rate", str(a.rate),
                                   name="drive", stdout=subprocess.PIPE)
                text, _ = out.communicate(timeout=3600)
                print(text.decode().strip(), flush=True)
            finally:
                group.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
