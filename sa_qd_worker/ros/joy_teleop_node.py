"""Joystick teleop node: ``sensor_msgs/Joy`` on ``joy`` -> ``geometry_msgs/Twist`` on
``human/cmd_vel``, mapped like ``teleop_twist_joy`` (see :mod:`sa_qd_worker.sim.joy_mapping`).

Parameters (defaults and a comment on each in ``sa_qd_worker/config/joy_teleop.yaml``):
``require_enable_button``, ``enable_button``, ``enable_turbo_button``, ``deadzone``,
``axis_linear.{x,y,z}``, ``scale_linear.{x,y,z}``, ``scale_linear_turbo.{x,y,z}``,
``axis_angular.{roll,pitch,yaw}``, ``scale_angular.{...}``, ``scale_angular_turbo.{...}``.

Run: ``python -m sa_qd_worker.ros.joy_teleop_node --ros-args --params-file
sa_qd_worker/config/joy_teleop.yaml -r joy:=/joy``.
"""

from __future__ import annotations

import sys
from typing import Any

import rclpy
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import Joy

from sa_qd_assist.ros import conversions as cv
from sa_qd_assist.ros.ros_common import LOCKSTEP_QOS, publisher, spin_until_shutdown, subscription, watch_parent
from sa_qd_worker.sim.joy_mapping import JoyMapping, JoyTeleop

__all__ = ["JoyTeleopNode", "main"]


class JoyTeleopNode(Node):
    """See the module docstring."""

    def __init__(self, node_name: str = "joy_teleop", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        defaults = JoyMapping().to_params()
        # dynamic typing: a YAML "scale_linear.x: 1" (an int) is as good as 1.0; JoyMapping
        # validates the values and names the bad one.
        anytype = ParameterDescriptor(dynamic_typing=True)
        values = {name: self.declare_parameter(name, value, anytype).value for name, value in defaults.items()}
        self.mapping = JoyMapping.from_params(values)
        self._teleop = JoyTeleop(self.mapping)
        self._pub = publisher(self, Twist, "user_cmd", LOCKSTEP_QOS)
        subscription(self, Joy, "joy", self._on_joy, 10)

    def _on_joy(self, msg: Joy) -> None:
        twist = self._teleop.update(list(msg.axes), list(msg.buttons))
        if twist is not None:
            self._pub.publish(cv.twist_msg(twist))

    def stop(self) -> None:
        """Publish one zero twist (as teleop nodes do on exit)."""
        self._pub.publish(Twist())


def main(args: list[str] | None = None) -> int:
    """Console entry: spin a :class:`JoyTeleopNode`; a zero twist is sent on exit."""
    rclpy.init(args=args)
    node = JoyTeleopNode()
    watch_parent(node)

    def on_exit() -> None:
        if rclpy.ok():
            node.stop()

    return spin_until_shutdown([node], on_exit=on_exit)


if __name__ == "__main__":
    sys.exit(main())
