"""An external assistance node written only from docs/topics.md (no sa-qd imports):
pure teleoperation (robot Twist = the human's Twist, gain ``--gain``) and a uniform belief.

    python external_assist.py --ns /sa_qd/workers/ext [--ros-args -r cmd_vel:=...]
"""

from __future__ import annotations

import argparse
import sys
from collections import deque

import rclpy
from geometry_msgs.msg import PoseStamped, Twist
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from sa_qd_msgs.msg import Belief, Scene

LOCKSTEP = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main() -> None:
    argv = rclpy.utilities.remove_ros_args(sys.argv)
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", required=True)
    ap.add_argument("--gain", type=float, default=1.0)
    ap.add_argument("--stop-after", type=int, default=-1, help="go silent after this many ticks")
    a = ap.parse_args(argv[1:])
    rclpy.init()
    node = rclpy.create_node("external_assist", namespace=a.ns)
    cmd_pub = node.create_publisher(Twist, "cmd_vel", LOCKSTEP)
    belief_pub = node.create_publisher(Belief, "belief", LOCKSTEP)
    st = {"episode": None, "n": 0, "ticks": 0}
    poses: deque = deque()
    users: deque = deque()

    def belief(stamp) -> Belief:
        b = Belief()
        b.header.stamp = stamp
        b.episode = st["episode"]
        b.probabilities = [1.0 / st["n"]] * st["n"]
        b.confidence = 0.0 if st["n"] > 1 else 1.0
        b.blend_alpha = 0.0
        return b

    def on_scene(msg: Scene) -> None:
        if msg.episode == st["episode"]:
            return
        st["episode"], st["n"] = msg.episode, len(msg.goals)
        poses.clear()
        users.clear()
        belief_pub.publish(belief(msg.header.stamp))  # ready

    def drain() -> None:
        while poses and users:
            if 0 <= a.stop_after <= st["ticks"]:
                return  # a silent node
            st["ticks"] += 1
            pose, user = poses.popleft(), users.popleft()
            out = Twist()
            out.linear.x, out.linear.y, out.linear.z = (a.gain * user.linear.x, a.gain * user.linear.y,
                                                         a.gain * user.linear.z)
            cmd_pub.publish(out)
            belief_pub.publish(belief(pose.header.stamp))

    def on_pose(msg: PoseStamped) -> None:
        if st["episode"] is not None:
            poses.append(msg)
            drain()

    def on_user(msg: Twist) -> None:
        if st["episode"] is not None:
            users.append(msg)
            drain()

    node.create_subscription(Scene, "scene", on_scene, LATCHED)
    node.create_subscription(PoseStamped, "ee_pose", on_pose, LOCKSTEP)
    node.create_subscription(Twist, "human/cmd_vel", on_user, LOCKSTEP)
    print("external assist ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
