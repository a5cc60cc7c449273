"""Human node: the simulated user at the joystick (docs/topics.md).

On a new latched ``episode_start`` it builds the :class:`SimulatedHuman` of the scenario
and answers ``episode_ack``; then for every ``ee_pose`` it publishes the user's
``human/cmd_vel`` Twist, as a joystick teleop would. Poses of an earlier episode are
dropped: the first pose of an episode must carry the ``EpisodeStart`` stamp (0 in the sa-qd
contract; the standard contract's sim time runs on across episodes) and stamps must increase.
Parameter ``relayed`` (default false): publish on ``sim_user/cmd_vel`` instead, for the
standard contract, where the arm relays the user's command to the assistance node.

Run alone: ``python -m sa_qd_worker.ros.human_node --ros-args -r __ns:=/sa_qd/workers/w1``.
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Twist
from rclpy.node import Node

from sa_qd_assist.core.scenario import Scenario, ScenarioError, build_scene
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
from sa_qd_msgs.msg import EpisodeAck, EpisodeStart
from sa_qd_worker.sim.human_model import DEFAULT_ADVANCE_RULE, SimulatedHuman

__all__ = ["HumanNode", "main"]


class HumanNode(Node):
    """The simulated user. Parameter ``relayed`` (bool): publish on ``sim_user/cmd_vel``."""

    def __init__(self, node_name: str = "human", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        relayed = bool(self.declare_parameter("relayed", False).value)
        self._cmd_pub = publisher(self, Twist, "user_sim" if relayed else "user_cmd", LOCKSTEP_QOS)
        self._ack_pub = publisher(self, EpisodeAck, "episode_ack", LOCKSTEP_QOS)
        subscription(self, EpisodeStart, "episode_start", self._on_start, LATCHED_QOS)
        subscription(self, PoseStamped, "ee_pose", self._on_pose, LOCKSTEP_QOS, raw=True)
        self._human: SimulatedHuman | None = None
        self._episode: int | None = None
        self._last_ns = -1
        self._start_ns = 0

    def _on_start(self, msg: EpisodeStart) -> None:
        if msg.episode == self._episode:
            return
        try:
            scenario = Scenario.from_dict(cv.scenario_dict_from_msg(msg.scenario))
            self._human = SimulatedHuman(scenario, build_scene(scenario),
                                         advance_rule=msg.advance_rule or DEFAULT_ADVANCE_RULE)
        except (ScenarioError, ValueError) as exc:
            self.get_logger().error(f"episode {msg.episode}: invalid scenario: {exc}")
            self._human = None
            return
        self._episode = msg.episode
        self._last_ns = -1
        self._start_ns = cv.stamp_ns(msg)
        ack = EpisodeAck(header=msg.header, episode=msg.episode, node=self.get_fully_qualified_name())
        self._ack_pub.publish(ack)

    def _on_pose(self, data: bytes) -> None:
        """A pose (CDR bytes): publish the user's twist for it (packed, :mod:`~sa_qd_assist.ros.cdr`)."""
        if self._human is None:
            return
        ns, pos, _ = raw.pose_stamped(data)
        if (self._last_ns < 0 and ns != self._start_ns) or (self._last_ns >= 0 and ns <= self._last_ns):
            return  # a pose of an earlier episode
        self._last_ns = ns
        if all(map(math.isfinite, pos)):  # SimulatedHuman.act's check, then what it computes
            twist = self._human.command(pos[0], pos[1])
        else:
            twist = self._human.act(np.array(pos))  # raises its error
        self._cmd_pub.publish(cdr.twist(twist))


def main(args: list[str] | None = None) -> int:
    """Console entry: spin a :class:`HumanNode` until SIGINT/SIGTERM."""
    rclpy.init(args=args)
    node = HumanNode()
    watch_parent(node)
    return spin_until_shutdown([node])


if __name__ == "__main__":
    sys.exit(main())
