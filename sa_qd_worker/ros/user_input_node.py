"""User input node: a real user's ``geometry_msgs/Twist`` or ``TwistStamped`` on
``human/cmd_vel_in`` -> a ``Twist`` on ``human/cmd_vel``, clipped to the simulated user's
limits (translation norm <= ``max_speed``, default 0.05 m/s; rotation zeroed; see
:func:`sa_qd_worker.sim.joy_mapping.clip_user_twist`). ``sa-qd live`` puts it between any
teleop (``teleop_twist_keyboard`` sends 0.5 m/s by default, ten times what the arm is
driven with in the search) or its joy teleop node and the arm.

Parameters: ``stamped`` (false: Twist; true: TwistStamped), ``max_speed`` [m/s].
The input is subscribed best effort (matches reliable and best-effort publishers).
Run: ``python -m sa_qd_worker.ros.user_input_node --ros-args -r human/cmd_vel_in:=/cmd_vel
-p stamped:=true``.
"""

from __future__ import annotations

import sys
from typing import Any

import rclpy
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from sa_qd_assist.ros import conversions as cv
from sa_qd_assist.ros.ros_common import LOCKSTEP_QOS, publisher, spin_until_shutdown, watch_parent
from sa_qd_worker.sim.joy_mapping import USER_MAX_SPEED, clip_user_twist

__all__ = ["INPUT_TOPIC", "UserInputNode", "main"]

#: The raw input (relative name; remap it to the teleop's topic).
INPUT_TOPIC = "human/cmd_vel_in"
INPUT_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT)


class UserInputNode(Node):
    """See the module docstring."""

    def __init__(self, node_name: str = "user_input", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        self.stamped = bool(self.declare_parameter("stamped", False).value)
        self.max_speed = float(self.declare_parameter("max_speed", USER_MAX_SPEED).value)
        clip_user_twist([0.0] * 6, self.max_speed)  # validates max_speed
        self._pub = publisher(self, Twist, "user_cmd", LOCKSTEP_QOS)
        self.create_subscription(TwistStamped if self.stamped else Twist, INPUT_TOPIC, self._on_input, INPUT_QOS)
        self.received = 0

    def _on_input(self, msg: Any) -> None:
        twist = msg.twist if self.stamped else msg
        self.received += 1
        self._pub.publish(cv.twist_msg(clip_user_twist(cv.twist_from_msg(twist), self.max_speed)))

    def stop(self) -> None:
        """Publish one zero twist."""
        self._pub.publish(Twist())


def main(args: list[str] | None = None) -> int:
    """Console entry: spin a :class:`UserInputNode`."""
    rclpy.init(args=args)
    node = UserInputNode()
    watch_parent(node)
    spin_until_shutdown([node])
    return 0


if __name__ == "__main__":
    sys.exit(main())
