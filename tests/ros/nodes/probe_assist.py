"""A standard-contract assistance node with the faults a lab's node may have, for the harness
tests (docs/topics.md, "Plugging in your own node"): on a timer it publishes the user's twist
unchanged on ``cmd_vel``.

    python probe_assist.py [--stamped] [--stamp-offset-ms MS] [--sleep-ms MS] [--exit-after N]
        [--rate HZ] --ros-args -r __ns:=/sa_qd/workers/w1 -p use_sim_time:=true -r /clock:=...

``--stamped``: TwistStamped commands stamped with the node's clock (plus ``--stamp-offset-ms``);
``--sleep-ms``: sleep that long in every timer callback (a slow node); ``--exit-after N``:
shut down once its N-th command is acknowledged (a node that ends or raises: it leaves the graph). It prints ``goals <n>
grasp_poses <m>`` for every ``goals`` / ``grasp_poses`` pair it has, counting poses as a node
that takes the docs at their word would.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from geometry_msgs.msg import PoseArray, Twist, TwistStamped
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main() -> None:
    argv = rclpy.utilities.remove_ros_args(sys.argv)
    ap = argparse.ArgumentParser()
    ap.add_argument("--stamped", action="store_true")
    ap.add_argument("--stamp-offset-ms", type=float, default=0.0)
    ap.add_argument("--sleep-ms", type=float, default=0.0)
    ap.add_argument("--exit-after", type=int, default=0)
    ap.add_argument("--rate", type=float, default=40.0)
    a = ap.parse_args(argv[1:])
    rclpy.init()
    node = rclpy.create_node("probe_assist")
    cmd = node.create_publisher(TwistStamped if a.stamped else Twist, "cmd_vel", 10)
    user = {"msg": Twist()}
    counts: dict[str, int] = {}
    sent = [0]
    node.create_subscription(Twist, "human/cmd_vel", lambda m: user.__setitem__("msg", m), 10)

    def on_poses(name: str, msg: PoseArray) -> None:
        counts[name] = len(msg.poses)
        if len(counts) == 2:
            print(f"goals {counts['goals']} grasp_poses {counts['grasp_poses']}", flush=True)

    for name in ("goals", "grasp_poses"):
        node.create_subscription(PoseArray, name, lambda m, k=name: on_poses(k, m), LATCHED)

    def tick() -> None:
        if a.sleep_ms:
            time.sleep(a.sleep_ms * 1e-3)
        if a.stamped:
            out = TwistStamped()
            stamp = node.get_clock().now().nanoseconds + int(a.stamp_offset_ms * 1e6)
            out.header.stamp.sec, out.header.stamp.nanosec = divmod(stamp, 10**9)
            out.header.frame_id = "base_link"
            out.twist = user["msg"]
            cmd.publish(out)
        else:
            cmd.publish(user["msg"])
        sent[0] += 1
        if a.exit_after and sent[0] >= a.exit_after:
            # A node that ends after its N-th command has sent it: leaving the graph at once can
            # take the last sample with it (the worker's reader drops what arrives after the
            # writer is gone), so wait until the worker has acknowledged it (reliable QoS).
            acked = cmd.wait_for_all_acked(Duration(seconds=5))
            print(f"exiting after {sent[0]} commands (all acknowledged: {acked})", flush=True)
            rclpy.try_shutdown()  # leaves the graph, as a node that ends (or raises) does

    node.create_timer(1.0 / a.rate, tick)
    print("probe ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
