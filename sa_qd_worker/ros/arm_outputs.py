"""What the arm node publishes, each message also written to the episode's bag.

:class:`ArmOutputs` owns the arm's publishers (the recorded topics of its contract and the
standard contract's unrecorded live ``tf`` / ``tf_static``) and the episode's recorder: every
message published, and every one the arm receives (:meth:`ArmOutputs.record`), goes to the
bag at the current tick's sim time (:attr:`ArmOutputs.now_ns`), so the arm sees every topic
of the contract and no extra recording subscriptions are needed.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from rclpy.serialization import serialize_message

from sa_qd_assist.ros import cdr
from sa_qd_assist.ros import conversions as cv
from sa_qd_assist.ros.ros_common import LATCHED_QOS, LOCKSTEP_QOS, publisher
from sa_qd_msgs.msg import EpisodeStart
from sa_qd_worker.ros.bag import msgtype_name

__all__ = ["ArmOutputs"]


class ArmOutputs:
    """The arm's publishers and the episode's recording of what goes over its topics.

    Args:
        node: the arm node (creates the publishers).
        published: ``(key, message class, latched)`` of every recorded topic it publishes.
        topics: key -> (resolved name, message type, latched); filled here for ``published``
            (the node adds what it subscribes: :meth:`record` writes those too).
        frame_id: frame of every stamped message.
        joint_names: the arm's joints (none: no ``joint_states``).
        tf_cls: ``tf2_msgs/TFMessage`` for the live ``tf`` / ``tf_static`` (None: none).

    Attributes:
        rec: the episode's :class:`~sa_qd_worker.ros.bag.BagRecorder` (None: no bag).
        now_ns: sim time of the current tick [ns]: the bag's log time of every message.
        clock_ns: the last ``clock`` published [ns].
    """

    def __init__(self, node: Node, published: list[tuple[str, type, bool]], topics: dict[str, tuple[str, str, bool]],
                 *, frame_id: str, joint_names: tuple[str, ...], tf_cls: type | None) -> None:
        self.frame_id = frame_id
        self.joint_names = joint_names
        self.topics = topics
        self.pubs: dict[str, Any] = {}
        for key, cls, latched in published:
            pub = publisher(node, cls, key, LATCHED_QOS if latched else LOCKSTEP_QOS)
            self.pubs[key] = pub
            topics[key] = (pub.topic_name, msgtype_name(cls), latched)
        self.live_tf: dict[str, Any] = {}
        if tf_cls is not None:  # relative: <ns>/tf, the namespaced-robot convention; not recorded
            self.live_tf = {"tf": node.create_publisher(tf_cls, "tf", LOCKSTEP_QOS),
                            "tf_static": node.create_publisher(tf_cls, "tf_static", LATCHED_QOS)}
        self.rec: Any = None
        self.now_ns = 0
        self.clock_ns = 0

    def publish(self, key: str, msg: Any, bag_data: bytes | None = None) -> None:
        """Publish ``msg`` on topic ``key``; the bag gets its CDR (or ``bag_data``)."""
        data = serialize_message(msg)
        self.pubs[key].publish(data)
        if self.rec is not None:
            self.rec.write(self.topics[key][0], self.now_ns, data if bag_data is None else bag_data)

    def publish_raw(self, key: str, data: bytes) -> None:
        """Publish (and record) already serialized CDR bytes on topic ``key``."""
        self.pubs[key].publish(data)
        if self.rec is not None:
            self.rec.write(self.topics[key][0], self.now_ns, data)

    def record(self, key: str, data: bytes) -> None:
        """Write a message the arm received on topic ``key`` (raw CDR) to the bag."""
        if self.rec is not None:
            self.rec.write(self.topics[key][0], self.now_ns, data)

    def clock(self, stamp_ns: int) -> None:
        """Publish ``clock`` at sim time ``stamp_ns`` [ns]."""
        self.clock_ns = stamp_ns
        self.publish_raw("clock", cdr.clock(stamp_ns))

    def joint_states(self, obs: Any, stamp_ns: int) -> None:
        """``joint_states`` of observation ``obs`` stamped ``stamp_ns`` (the bag gets the form
        rosbags reads: :func:`sa_qd_assist.ros.cdr.joint_state`)."""
        if not self.joint_names:
            return
        wire, bag = cdr.joint_state(self.joint_names, obs.q.tolist(), obs.qd.tolist(), stamp_ns, self.frame_id)
        self.pubs["joint_states"].publish(wire)
        if self.rec is not None:
            self.rec.write(self.topics["joint_states"][0], self.now_ns, bag)

    def observation(self, obs: Any, now_ns: int, stamp_ns: int, *, with_clock: bool, viz: Any, arm: Any) -> None:
        """One tick's observation ``obs`` at sim time ``now_ns`` (bag), stamped ``stamp_ns``:
        [``clock``], ``joint_states``, the bag's ``/tf`` (``viz``), the live ``tf``, ``ee_pose``."""
        self.now_ns = now_ns
        if with_clock:
            self.clock(stamp_ns)
        self.joint_states(obs, stamp_ns)
        if viz is not None:
            viz.tick(now_ns)
        if self.live_tf:
            from sa_qd_worker.ros.viz import tf_cdr

            self.live_tf["tf"].publish(tf_cdr(arm, stamp_ns, self.frame_id))
        self.publish_raw("ee_pose", cdr.pose_stamped(obs.ee_pos.tolist(), obs.ee_quat.tolist(), stamp_ns,
                                                     self.frame_id))

    def announce(self, episode_id: int, scenario: Any, config: Any, ep: Any, t0_ns: int, *, standard: bool) -> None:
        """The latched start of an episode: ``episode_start``, then the sa-qd contract's
        ``scene`` or the standard contract's ``goals``, ``grasp_poses``, ``objects`` and live
        ``tf_static``, all stamped ``t0_ns``."""
        start = EpisodeStart()
        start.header.stamp = cv.ns_to_time(t0_ns)
        start.header.frame_id = self.frame_id
        start.episode = episode_id
        start.scenario = cv.scenario_msg(scenario)
        start.rate_hz = config.rate_hz
        start.lockstep = config.lockstep
        start.advance_rule = config.advance_rule
        self.publish("episode_start", start)
        if standard:
            from sa_qd_worker.ros.viz import objects_cdr, tf_static_cdr

            self.publish("goals", cv.goals_pose_array(ep.scene, t0_ns, self.frame_id))
            self.publish("grasp_poses", cv.grasp_poses_array(ep.scene, t0_ns, self.frame_id))
            self.publish_raw("objects", objects_cdr(ep.scene, t0_ns, self.frame_id))
            if self.live_tf:
                self.live_tf["tf_static"].publish(tf_static_cdr(ep.arm, t0_ns, self.frame_id))
        else:
            self.publish("scene", cv.scene_msg(ep.scene, episode=episode_id, dt=ep.dt, frame_id=self.frame_id))
