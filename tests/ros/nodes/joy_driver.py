"""Test stand-in for a person with a gamepad: publishes sensor_msgs/Joy steering the end
effector towards a goal target, read from the latched Scene, with the dead-man button held.

    python joy_driver.py --joy /joy --ns /sa_qd/live --goal 0 [--rate 50]
"""

from __future__ import annotations

import argparse

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Joy

from sa_qd_msgs.msg import Scene


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--joy", default="/joy")
    ap.add_argument("--ns", default="/sa_qd/live")
    ap.add_argument("--goal", type=int, default=0)
    ap.add_argument("--rate", type=float, default=50.0)
    ap.add_argument("--gain", type=float, default=20.0, help="stick deflection per metre of error")
    a = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("joy_driver")
    pub = node.create_publisher(Joy, a.joy, 10)
    state = {"target": None, "ee": None, "sent": 0}
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

    def on_scene(msg: Scene) -> None:
        p = msg.goals[a.goal].target_poses[0].position
        state["target"] = (p.x, p.y)

    def on_pose(msg: PoseStamped) -> None:
        state["ee"] = (msg.pose.position.x, msg.pose.position.y)

    node.create_subscription(Scene, f"{a.ns}/scene", on_scene, latched)
    node.create_subscription(PoseStamped, f"{a.ns}/ee_pose", on_pose, 100)

    def tick() -> None:
        joy = Joy()
        joy.header.stamp = node.get_clock().now().to_msg()
        axes = [0.0] * 6
        if state["target"] is not None and state["ee"] is not None:
            ex = state["target"][0] - state["ee"][0]
            ey = state["target"][1] - state["ee"][1]
            axes[1] = max(-1.0, min(1.0, a.gain * ex))  # left stick vertical -> base X
            axes[0] = max(-1.0, min(1.0, a.gain * ey))  # left stick horizontal -> base Y
        joy.axes = axes
        joy.buttons = [0, 0, 0, 0, 1, 0, 0, 0]  # LB held: the dead-man switch
        pub.publish(joy)
        state["sent"] += 1

    node.create_timer(1.0 / a.rate, tick)
    print("joy driver ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
