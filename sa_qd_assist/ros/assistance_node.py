"""Assistance node: a shared-autonomy policy behind the teleop topics (docs/topics.md).

Subscribes the human's ``human/cmd_vel`` Twist, the end effector's ``ee_pose`` and the
latched ``scene``; publishes the robot's ``cmd_vel`` Twist and its ``belief`` over goals.

* On a Scene with a new ``episode`` it makes a fresh policy (parameter ``policy``), resets it
  on the scene, and publishes a Belief stamped like the Scene: the ready signal.
* ``mode:=lockstep`` (search): the k-th pose of the episode is paired with the k-th human
  twist (FIFO), so every tick uses exactly the command the human gave for that pose.
* ``mode:=live``: each pose is paired with the latest human twist (sample-and-hold, zero
  before the first), as on a real robot.

One robot Twist and one Belief (stamped with the pose's stamp) per pose.

Parameters: ``policy`` (ho | ho-nolinear | blend-timid | blend-aggressive; a change takes
effect at the next episode), ``mode`` (lockstep | live), ``frame_id``.
"""

from __future__ import annotations

import sys
from collections import deque
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Twist
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node

from sa_qd_assist.policies.registry import POLICY_NAMES, AssistancePolicy, make_policy
from sa_qd_assist.ros import cdr
from sa_qd_assist.ros import conversions as cv
from sa_qd_assist.ros import raw_messages as raw
from sa_qd_assist.ros.ros_common import (
    LATCHED_QOS,
    LOCKSTEP_QOS,
    publisher,
    spin_until_shutdown,
    subscription,
    watch_parent,
)
from sa_qd_msgs.msg import Belief, Scene

__all__ = ["MODES", "AssistanceNode", "main"]

MODES: tuple[str, ...] = ("lockstep", "live")


class AssistanceNode(Node):
    """See the module docstring."""

    def __init__(self, node_name: str = "assistance", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        self.policy_name = self.declare_parameter("policy", "ho").value
        self.mode = self.declare_parameter("mode", "lockstep").value
        self.frame_id = self.declare_parameter("frame_id", cv.BASE_FRAME).value
        if self.policy_name not in POLICY_NAMES:
            raise ValueError(f"parameter policy: expected one of {', '.join(POLICY_NAMES)}, got {self.policy_name!r}")
        if self.mode not in MODES:
            raise ValueError(f"parameter mode: expected one of {', '.join(MODES)}, got {self.mode!r}")
        self.add_on_set_parameters_callback(self._on_params)
        self._cmd_pub = publisher(self, Twist, "robot_cmd", LOCKSTEP_QOS)
        self._belief_pub = publisher(self, Belief, "belief", LOCKSTEP_QOS)
        subscription(self, Scene, "scene", self._on_scene, LATCHED_QOS)
        # Raw: the per-tick messages are read and written as CDR bytes (sa_qd_assist.ros.cdr).
        subscription(self, PoseStamped, "ee_pose", self._on_pose, LOCKSTEP_QOS, raw=True)
        subscription(self, Twist, "user_cmd", self._on_user, LOCKSTEP_QOS, raw=True)
        self._policy: AssistancePolicy | None = None
        self._episode: int | None = None
        self._dt = 0.0
        self._poses: deque[tuple[int, tuple[float, ...], tuple[float, ...]]] = deque()  # (stamp [ns], pos, quat)
        self._users: deque[np.ndarray] = deque()
        self._last_user = np.zeros(6)
        self._last_ns = -1

    def _on_params(self, params: list) -> SetParametersResult:
        for p in params:
            if p.name == "policy" and p.value not in POLICY_NAMES:
                return SetParametersResult(successful=False,
                                           reason=f"policy: expected one of {', '.join(POLICY_NAMES)}, got {p.value!r}")
            if p.name == "mode" and p.value not in MODES:
                return SetParametersResult(successful=False,
                                           reason=f"mode: expected one of {', '.join(MODES)}, got {p.value!r}")
        for p in params:
            if p.name == "policy":
                self.policy_name = p.value
            elif p.name == "mode":
                self.mode = p.value
        return SetParametersResult(successful=True)

    def _on_scene(self, msg: Scene) -> None:
        if msg.episode == self._episode:
            return
        try:
            scene = cv.scene_from_msg(msg)
            policy = make_policy(self.policy_name)
            policy.reset(scene)
        except ValueError as exc:
            self.get_logger().error(f"episode {msg.episode}: cannot start: {exc}")
            self._policy = None
            return
        self._policy, self._episode, self._dt = policy, msg.episode, float(msg.dt)
        self._poses.clear()
        self._users.clear()
        self._last_user = np.zeros(6)
        self._last_ns = -1
        self._belief_pub.publish(cv.belief_msg(policy.belief, policy.alpha, episode=msg.episode,
                                               ns=cv.stamp_ns(msg), frame_id=self.frame_id))

    def _on_pose(self, data: bytes) -> None:
        if self._policy is None:
            return
        pose = raw.pose_stamped(data)
        ns = pose[0]
        if (self._last_ns < 0 and ns != 0) or (self._last_ns >= 0 and ns <= self._last_ns):
            return  # a pose of an earlier episode
        self._last_ns = ns
        if self.mode == "live":
            self._act(pose, self._last_user)
        else:
            self._poses.append(pose)
            self._drain()

    def _on_user(self, data: bytes) -> None:
        twist = raw.twist(data)
        self._last_user = twist
        if self.mode == "lockstep" and self._policy is not None:
            self._users.append(twist)
            self._drain()

    def _drain(self) -> None:
        while self._poses and self._users:
            self._act(self._poses.popleft(), self._users.popleft())

    def _act(self, pose: tuple[int, tuple[float, ...], tuple[float, ...]], user: np.ndarray) -> None:
        """Answer pose ``(stamp [ns], pos, quat)``: the robot twist and the belief (packed CDR)."""
        ns, pos, quat = pose
        try:
            robot = self._policy.act(np.array(pos), np.array(quat), user, self._dt)
            cmd = cdr.twist(cv.twist_values(robot))
        except ValueError as exc:
            self.get_logger().error(f"episode {self._episode}: policy failed: {exc}")
            return
        self._cmd_pub.publish(cmd)
        probs, confidence, alpha = cv.belief_fields(self._policy.belief, self._policy.alpha)
        self._belief_pub.publish(cdr.belief(probs, confidence, alpha, episode=self._episode, ns=ns,
                                            frame_id=self.frame_id))


def main(args: list[str] | None = None) -> int:
    """Console entry: spin an :class:`AssistanceNode` until SIGINT/SIGTERM."""
    rclpy.init(args=args)
    node = AssistanceNode()
    watch_parent(node)
    return spin_until_shutdown([node])


if __name__ == "__main__":
    sys.exit(main())
