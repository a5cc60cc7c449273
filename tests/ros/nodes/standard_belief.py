"""A standard-contract node that also publishes the optional sa_qd_msgs/Belief: on a sim-time
timer, the user's twist unchanged and a fixed belief ``--belief p0 p1 ...``.

    python standard_belief.py --belief 0.2 0.8 --ros-args -r __ns:=/sa_qd/workers/w1 \\
        -p use_sim_time:=true -r /clock:=/sa_qd/workers/w1/clock
"""

from __future__ import annotations

import argparse
import sys

import rclpy
from geometry_msgs.msg import Twist
from rclpy.executors import ExternalShutdownException

from sa_qd_msgs.msg import Belief


def main() -> None:
    argv = rclpy.utilities.remove_ros_args(sys.argv)
    ap = argparse.ArgumentParser()
    ap.add_argument("--belief", type=float, nargs="+", required=True)
    a = ap.parse_args(argv[1:])
    rclpy.init()
    node = rclpy.create_node("standard_belief")
    cmd = node.create_publisher(Twist, "cmd_vel", 10)
    bel = node.create_publisher(Belief, "belief", 10)
    user = {"msg": Twist()}
    node.create_subscription(Twist, "human/cmd_vel", lambda m: user.__setitem__("msg", m), 10)

    def tick() -> None:
        b = Belief()
        b.header.stamp = node.get_clock().now().to_msg()
        b.probabilities = a.belief
        bel.publish(b)
        cmd.publish(user["msg"])

    node.create_timer(1.0 / 40.0, tick)
    print("standard belief ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
