"""Arm node: the PyBullet JACO2 arm behind the teleop topics (docs/topics.md).

Owns a :class:`sa_qd_worker.sim.episode.Episode` per episode. Publishes ``clock`` (sim time),
``joint_states``, ``ee_pose``, the latched ``scene`` and ``episode_start``; subscribes the
robot's ``cmd_vel``, the human's ``human/cmd_vel``, the assistance ``belief`` and the human's
``episode_ack``.

Episode protocol: publish ``episode_start`` + ``scene`` (latched), wait for the human's
``EpisodeAck`` and the assistance node's first ``Belief`` of the episode (each optional,
``ready_timeout_s``), then

* lockstep: publish tick k's observation, wait for the k-th human twist, robot twist and
  belief (``tick_timeout_s``; a silent node fails the evaluation with a message naming what
  is missing), ``Episode.advance``, publish tick k+1's observation, ...
* live: every ``1 / rate_hz`` s of wall-clock time, advance with the latest robot twist
  (sample-and-hold; zero before the first) and publish the next observation.

Standard contract (parameter ``contract:=standard``, docs/topics.md "Plugging in your own
node"): the assistance node sees standard messages only. The arm also publishes the latched
``goals`` (PoseArray, one pose per goal), ``grasp_poses`` (PoseArray, every grasp target)
and ``objects`` (MarkerArray) instead of ``scene``, live ``tf`` /
``tf_static`` (when the ``tf2_msgs`` interfaces are installed), and relays the simulated
user's twist (``sim_user/cmd_vel``) on ``human/cmd_vel`` (Twist, or TwistStamped with
``user_stamped``); it takes the robot command on ``cmd_vel`` (Twist, or TwistStamped with
``robot_stamped``); a ``belief`` is optional. Sim time runs on across episodes (never
backwards). Lockstep on sim time: tick k's observation and user twist, then ``clock``
advances one period, then the arm waits for that period's command; wall-clock: as live.

Every message it publishes or receives during an episode goes to the episode's bag
(the recorder is given by the worker): it sees every topic of the contract, so no extra
recording subscriptions are needed. Run alone::

    sa-qd-arm-node --ros-args -p scenario:=scenario.json -p lockstep:=false

(or ``python -m sa_qd_worker.ros.arm_node ...``).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseArray, PoseStamped, Twist, TwistStamped
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from sa_qd_assist.core.scenario import Scenario
from sa_qd_assist.ros import conversions as cv
from sa_qd_assist.ros.ros_common import (
    LATCHED_QOS,
    LOCKSTEP_QOS,
    publisher,
    spin_until_shutdown,
    steady_clock,
    subscription,
)
from sa_qd_msgs.msg import Belief, EpisodeAck, EpisodeStart, Scene
from sa_qd_worker.ros.bag import joint_state_cdr, msgtype_name
from sa_qd_worker.ros.request_options import CONTRACTS
from sa_qd_worker.ros.stepping_record import SteppingRecord, tick_ranges
from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, SIM_MODES, Episode, shared_arm
from sa_qd_worker.sim.human_model import DEFAULT_ADVANCE_RULE
from sa_qd_worker.sim.lockstep import TickInputs

__all__ = ["ArmNode", "EpisodeConfig", "main"]

#: (key in TOPICS, message class, latched) of everything the arm node publishes.
_PUBLISHED = (
    ("clock", Clock, False), ("joint_states", JointState, False), ("ee_pose", PoseStamped, False),
    ("scene", Scene, True), ("episode_start", EpisodeStart, True),
)
#: ... and subscribes.
_SUBSCRIBED = (
    ("robot_cmd", Twist), ("user_cmd", Twist), ("belief", Belief), ("episode_ack", EpisodeAck),
)
#: Subscriptions under the one-commander rule (docs/topics.md): the robot's command and the
#: user's (``human/cmd_vel``; ``sim_user/cmd_vel`` on the standard contract). Checked on the
#: graph (matched publisher counts): rclpy 7.1 gives no publisher GID per message, and its
#: EventsExecutor fails on callbacks that take the message info (SystemError).
_COMMANDERS = ("robot_cmd", "user_cmd", "user_sim")
#: The node name rmw gives an endpoint whose node's name has not reached the graph yet
#: (a publisher is matched a little before ``ros_discovery_info`` names its node).
_UNNAMED = "_NODE_NAME_UNKNOWN_"
#: A second commander seen before its node's name: the episode is held (no tick) this long
#: [s] at most, so the error can name it.
NAME_WAIT_S = 1.0
#: Standard contract: the graph (endpoint GIDs and matched counts) must look the same for
#: this long [s] (wall) before an episode starts on a changed graph, so a node that just
#: joined has all its subscriptions matched (volatile topics lose what is published before a
#: match; rclpy's clock subscription is best effort: it never gets a lost clock again).
SETTLE_S = 0.5


def _tf_message_type() -> type | None:
    """``tf2_msgs/msg/TFMessage`` if its interfaces are installed (scripts/setup.sh builds them)."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


class EpisodeConfig:
    """Options of one episode on the arm node.

    Args:
        rate_hz: control rate [Hz].
        lockstep: lockstep (search) or wall-clock pace (live).
        wait_human: wait for the human's EpisodeAck before tick 0 (and, in lockstep, need
            one human twist per tick).
        wait_assist: wait for the assistance node's first Belief before tick 0.
        need_belief: lockstep needs one Belief per tick (else the result's final belief is
            uniform).
        tick_timeout_s: lockstep: max wall time [s] waiting for one tick's inputs.
        ready_timeout_s: max wall time [s] waiting for the peers and their ready signals.
        sim: 'kinematic' or 'dynamic' (None: the node's ``sim`` parameter).
        record_viz: with a recorder, also write the visualization topics (``/tf``,
            ``/tf_static``, ``/robot_description``, ``/scene_markers``; see
            :mod:`sa_qd_worker.ros.viz`). Never changes the episode.
        extra_measures: episode-trace measures the result reports too (a study's).
    """

    def __init__(self, *, rate_hz: float = DEFAULT_RATE_HZ, lockstep: bool = True,
                 sim: str | None = None,
                 wait_human: bool = True, wait_assist: bool = True, need_belief: bool = True,
                 tick_timeout_s: float = 5.0, ready_timeout_s: float = 10.0,
                 advance_rule: str = DEFAULT_ADVANCE_RULE, record_viz: bool = True,
                 extra_measures: tuple[str, ...] = ()) -> None:
        for name, v in (("tick_timeout_s", tick_timeout_s), ("ready_timeout_s", ready_timeout_s)):
            if not (isinstance(v, (int, float)) and v > 0):
                raise ValueError(f"{name}: expected a number > 0 [s], got {v!r}")
        if sim is not None and sim not in SIM_MODES:
            raise ValueError(f"sim: expected one of {', '.join(SIM_MODES)}, got {sim!r}")
        self.sim = sim
        self.rate_hz = float(rate_hz)
        self.lockstep = bool(lockstep)
        self.wait_human = bool(wait_human)
        self.wait_assist = bool(wait_assist)
        self.need_belief = bool(need_belief)
        self.tick_timeout_s = float(tick_timeout_s)
        self.ready_timeout_s = float(ready_timeout_s)
        self.advance_rule = str(advance_rule)
        self.record_viz = bool(record_viz)
        self.extra_measures = tuple(extra_measures)  # a study's episode-trace measures (sim/episode.py)


class ArmNode(Node):
    """The arm. See the module docstring.

    Args:
        node_name, namespace, cli_args, parameter_overrides: passed to ``Node``.
    """

    def __init__(self, node_name: str = "arm", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        self.sim = self.declare_parameter("sim", "kinematic").value
        self.frame_id = self.declare_parameter("frame_id", cv.BASE_FRAME).value
        if self.sim not in SIM_MODES:
            raise ValueError(f"parameter sim: expected one of {', '.join(SIM_MODES)}, got {self.sim!r}")
        self.contract = self.declare_parameter("contract", "sa_qd").value
        self.user_stamped = bool(self.declare_parameter("user_stamped", False).value)
        self.robot_stamped = bool(self.declare_parameter("robot_stamped", False).value)
        if self.contract not in CONTRACTS:
            raise ValueError(f"parameter contract: expected one of {', '.join(CONTRACTS)}, got {self.contract!r}")
        self.standard = self.contract == "standard"
        self.arm = shared_arm(self.sim)
        self.joint_names = tuple(getattr(self.arm, "joint_names", ()))
        published, subscribed = list(_PUBLISHED), list(_SUBSCRIBED)
        self._robot_cls = TwistStamped if self.standard and self.robot_stamped else Twist
        self._user_cls = TwistStamped if self.standard and self.user_stamped else Twist
        self._tf_cls = None
        if self.standard:
            from visualization_msgs.msg import MarkerArray

            self._tf_cls = _tf_message_type()
            published = [row for row in published if row[0] != "scene"]  # the node gets standard messages only
            published += [("goals", PoseArray, True), ("grasp_poses", PoseArray, True), ("objects", MarkerArray, True),
                          ("user_cmd", self._user_cls, False)]
            subscribed = [("robot_cmd", self._robot_cls), ("user_sim", Twist), ("belief", Belief),
                          ("episode_ack", EpisodeAck)]
            if self._tf_cls is None:
                self.get_logger().warning("tf2_msgs is not installed (scripts/setup.sh builds it): no live tf")
        self._pub = {}
        self._topic = {}
        for key, cls, latched in published:
            pub = publisher(self, cls, key, LATCHED_QOS if latched else LOCKSTEP_QOS)
            self._pub[key] = pub
            self._topic[key] = (pub.topic_name, msgtype_name(cls), latched)
        self._live_tf: dict[str, Any] = {}
        if self._tf_cls is not None:  # relative: <ns>/tf, the namespaced-robot convention; not recorded
            self._live_tf = {"tf": self.create_publisher(self._tf_cls, "tf", LOCKSTEP_QOS),
                             "tf_static": self.create_publisher(self._tf_cls, "tf_static", LATCHED_QOS)}
        handlers = {"robot_cmd": self._on_robot, "user_cmd": self._on_user, "user_sim": self._on_user,
                    "belief": self._on_belief, "episode_ack": self._on_ack}
        self._subs = {}
        for key, cls in subscribed:
            sub = subscription(self, cls, key, handlers[key], LOCKSTEP_QOS, raw=True)
            self._subs[key] = sub
            self._topic[key] = (sub.topic_name, msgtype_name(cls), False)
        # Standard contract: sim time never goes backwards (rclpy timers and tf buffers
        # misbehave on a jump back, measured: docs/topics.md); each episode starts at the
        # last clock published. Stamps are t0 + tick time, bag log times the tick time.
        self._t0_ns = 0
        self._clock_ns = 0
        self._period_ns = 0
        self._graph_sig: tuple = ()
        self._graph_sig_t = 0.0
        self._started_sig: tuple = ()
        self._last_belief: np.ndarray | None = None
        self.stepping = SteppingRecord()
        self._stepping_error = ""
        self._held_since = 0.0
        self._held_extra: list[str] = []
        # Episode ids start from the wall clock so a restarted arm never reuses one.
        self._episode_id = time.time_ns() // 1000
        self._ep: Episode | None = None
        self._cfg: EpisodeConfig | None = None
        self._inputs: TickInputs | None = None
        self._rec: Any = None
        self._viz: Any = None
        self._on_done: Callable[[dict | None, str], None] | None = None
        self._state = "idle"  # idle | connecting | handshake | running | held (see _check_commanders)
        self._scenario: Scenario | None = None
        self._acked = self._ready = False
        self._t_state = 0.0
        self._t_progress = 0.0
        self._now_ns = 0
        self._live_timer = None
        self.tick_latencies: list[float] = []
        self._t_published = 0.0
        self._steady = steady_clock()
        self.create_timer(0.05, self._check_timeouts, clock=self._steady)

    # --- public API ------------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        """An episode is in progress."""
        return self._state != "idle"

    @property
    def episode_id(self) -> int:
        """Id of the current (or last) episode (``Scene.episode``)."""
        return self._episode_id

    @property
    def now_ns(self) -> int:
        """Sim time of the current tick [ns] (0 before tick 0)."""
        return self._now_ns

    def topics(self) -> dict[str, tuple[str, str, bool]]:
        """key -> (resolved topic name, message type, latched) of every topic it touches."""
        return dict(self._topic)

    def start_episode(self, scenario: Scenario, config: EpisodeConfig, *,
                      on_done: Callable[[dict | None, str], None], recorder: Any = None) -> int:
        """Reset the arm for ``scenario`` and run one episode over the topics.

        ``on_done(result, error)`` is called from an executor callback when it ends:
        ``(EpisodeResult.to_dict(), "")`` or ``(None, reason)``.

        Returns:
            the episode id.
        Raises:
            RuntimeError: an episode is already running.
            ValueError: bad options.
        """
        if self.busy:
            raise RuntimeError("start_episode() while an episode is running")
        arm = self.arm if config.sim in (None, self.sim) else shared_arm(config.sim)
        self._ep = Episode(scenario, arm=arm, rate_hz=config.rate_hz, advance_rule=config.advance_rule,
                           extra_measures=config.extra_measures)
        self._cfg = config
        self._inputs = TickInputs(lockstep=config.lockstep,
                                  need_user=config.wait_human and config.lockstep,
                                  need_belief=config.need_belief and not self.standard)
        self._rec = recorder
        self._on_done = on_done
        self._episode_id += 1
        self._acked = not config.wait_human
        self._ready = not config.wait_assist or self.standard
        self._now_ns = 0
        self._t0_ns = self._clock_ns if self.standard else 0
        self._period_ns = cv.standard_period_ns(config.rate_hz)
        self._last_belief = None
        self.tick_latencies = []
        self.stepping = SteppingRecord()
        self._stepping_error = ""
        if recorder is not None:
            for name, mtype, latched in self._topic.values():
                recorder.add_topic(name, mtype, latched=latched)
            if config.record_viz:
                self._viz = self._make_viz(recorder, scenario, config)
        self._scenario = scenario
        self._set_state("connecting")
        self._maybe_connect()
        return self._episode_id

    def _make_viz(self, recorder: Any, scenario: Scenario, config: EpisodeConfig) -> Any:
        from sa_qd_worker.ros.viz import VIZ_TOPICS, VizRecorder
        from sa_qd_worker.sim.human_model import SimulatedHuman

        waypoints = SimulatedHuman(scenario, self._ep.scene, advance_rule=config.advance_rule).waypoints
        topics = {k: self.resolve_topic_name(name) for k, (name, _, _) in VIZ_TOPICS.items()}
        return VizRecorder(recorder, self._ep.arm, self._ep.scene, waypoints=waypoints,
                           human_goal=scenario.human_goal, topics=topics, frame_id=self.frame_id,
                           stamp_offset_ns=self._t0_ns)

    def peers_missing(self, config: EpisodeConfig | None = None, *, assist: bool = True) -> list[str]:
        """What the episode still waits for on the graph: matched subscribers of ``ee_pose``
        (the human and the assistance node), matched publishers of ``cmd_vel`` / ``belief`` /
        ``human/cmd_vel`` / ``episode_ack``. Empty when everything is connected.
        ``assist=False`` leaves the assistance node out (a worker starting before it)."""
        cfg = config or self._cfg
        if self.standard:
            return self._standard_peers_missing(cfg, assist)
        missing = []
        n_pose = int(cfg.wait_human) + int(cfg.wait_assist and assist)
        if self._pub["ee_pose"].get_subscription_count() < n_pose:
            missing.append(f"{n_pose} subscriber(s) of {self._topic['ee_pose'][0]}")
        need = [("robot_cmd", assist), ("belief", assist and (cfg.need_belief or cfg.wait_assist)),
                ("user_cmd", cfg.wait_human), ("episode_ack", cfg.wait_human)]
        for key, needed in need:
            if needed and self._subs[key].get_publisher_count() < 1:
                missing.append(f"a publisher of {self._topic[key][0]}{self._type_hint(key)}")
        return missing + self._extra_publishers()

    def publisher_nodes(self, topic: str) -> list[str]:
        """``<namespace>/<name> (<type>)`` of every publisher of ``topic`` on the graph."""
        out = []
        for info in self.get_publishers_info_by_topic(topic):
            if info.node_name == _UNNAMED:
                out.append(f"a node the graph does not name ({info.topic_type})")
                continue
            ns = info.node_namespace.rstrip("/")
            out.append(f"{ns}/{info.node_name} ({info.topic_type})")
        return out

    def _commanders_unnamed(self) -> bool:
        """A command topic with more than one publisher has one whose node is not named yet."""
        topics = {self._topic[key][0] for key in _COMMANDERS if key in self._subs}
        if self.standard:
            topics.add(self._topic["user_cmd"][0])
        return any(info.node_name == _UNNAMED for topic in topics
                   for info in self.get_publishers_info_by_topic(topic))

    def _type_hint(self, key: str) -> str:
        """``": found only ..."`` when the graph has publishers of the topic of another type."""
        topic, mtype, _ = self._topic[key]
        others = [n for n in self.publisher_nodes(topic) if not n.endswith(f"({mtype})")]
        if not others:
            return ""
        hint = f" ({mtype}); found only {', '.join(others)}: a publisher of another type never matches"
        if key == "robot_cmd" and self.standard:
            hint += " (TwistStamped commands need the worker's --robot-stamped, Twist ones its absence)"
        return hint

    def _extra_publishers(self) -> list[str]:
        """The one-commander rule: one publisher per command topic (the standard contract's
        ``human/cmd_vel`` only the arm itself). Entries say which topic has more and whose."""
        out = []
        checks = [(key, self._subs[key].get_publisher_count()) for key in _COMMANDERS if key in self._subs]
        if self.standard:
            checks.append(("user_cmd", self.count_publishers(self._topic["user_cmd"][0])))
        for key, n in checks:
            if n > 1:
                topic = self._topic[key][0]
                out.append(f"one publisher of {topic} (found {n}: {', '.join(self.publisher_nodes(topic))}; "
                           f"one commander per episode: stop the others)")
        return out

    def _standard_peers_missing(self, cfg: EpisodeConfig, assist: bool) -> list[str]:
        missing = []
        if cfg.wait_human:
            if self._pub["ee_pose"].get_subscription_count() < 1:
                missing.append(f"a subscriber of {self._topic['ee_pose'][0]} (human node)")
            for key in ("user_sim", "episode_ack"):
                if self._subs[key].get_publisher_count() < 1:
                    missing.append(f"a publisher of {self._topic[key][0]} (human node)")
        if assist:
            if self._subs["robot_cmd"].get_publisher_count() < 1:
                kind = "TwistStamped" if self.robot_stamped else "Twist"
                missing.append(f"a publisher of {self._topic['robot_cmd'][0]} ({kind}, reliable: your node's command)"
                               + self._type_hint("robot_cmd"))
            if cfg.lockstep and self._pub["clock"].get_subscription_count() < 1:
                clock = self._topic["clock"][0]
                missing.append(f"a subscriber of {clock} (start your node with use_sim_time:=true and "
                               f"-r /clock:={clock}; a node that ignores sim time needs --stepping wall-clock)")
        return missing + self._extra_publishers()

    def _graph_signature(self) -> tuple:
        """The other side of every topic the arm touches: per topic the endpoint GIDs on the
        graph (subscribers of what it publishes, publishers of what it subscribes) and the
        matched count. A restarted node has new GIDs even where the counts are the old ones."""
        sig: list = []
        for pub in (*self._pub.values(), *self._live_tf.values()):
            infos = self.get_subscriptions_info_by_topic(pub.topic_name)
            sig += [tuple(sorted(tuple(i.endpoint_gid) for i in infos)), pub.get_subscription_count()]
        for sub in self._subs.values():
            infos = self.get_publishers_info_by_topic(sub.topic_name)
            sig += [tuple(sorted(tuple(i.endpoint_gid) for i in infos)), sub.get_publisher_count()]
        return tuple(sig)

    def _graph_settled(self) -> bool:
        """Standard contract: the endpoints of every topic (GIDs and matched counts,
        :meth:`_graph_signature`) have not changed for :data:`SETTLE_S` (or are those of the
        last episode's start)."""
        sig = self._graph_signature()
        now = time.monotonic()
        if sig != self._graph_sig:
            self._graph_sig, self._graph_sig_t = sig, now
        if sig == self._started_sig or now - self._graph_sig_t >= SETTLE_S:
            self._started_sig = sig
            return True
        return False

    def _maybe_connect(self) -> None:
        if self._state != "connecting" or self.peers_missing():
            return
        if self.standard and not self._graph_settled():
            return
        config = self._cfg
        start = EpisodeStart()
        start.header.stamp = cv.ns_to_time(self._t0_ns)
        start.header.frame_id = self.frame_id
        start.episode = self._episode_id
        start.scenario = cv.scenario_msg(self._scenario)
        start.rate_hz = config.rate_hz
        start.lockstep = config.lockstep
        start.advance_rule = config.advance_rule
        self._publish("episode_start", start)
        if self.standard:
            from sa_qd_worker.ros.viz import objects_cdr, tf_static_cdr

            self._publish("goals", cv.goals_pose_array(self._ep.scene, self._t0_ns, self.frame_id))
            self._publish("grasp_poses", cv.grasp_poses_array(self._ep.scene, self._t0_ns, self.frame_id))
            self._publish_raw("objects", objects_cdr(self._ep.scene, self._t0_ns, self.frame_id))
            if self._live_tf:
                self._live_tf["tf_static"].publish(tf_static_cdr(self._ep.arm, self._t0_ns, self.frame_id))
        else:
            self._publish("scene", cv.scene_msg(self._ep.scene, episode=self._episode_id, dt=self._ep.dt,
                                                frame_id=self.frame_id))
        if self._viz is not None:
            self._viz.start(self._now_ns)
        self._state = "handshake"
        self._maybe_start()

    def abort(self, reason: str) -> None:
        """End the running episode with ``reason`` as the error (no-op when idle)."""
        if self.busy:
            self._finish(None, reason)

    # --- internals -------------------------------------------------------------------------
    def _set_state(self, state: str) -> None:
        self._state = state
        self._t_state = self._t_progress = time.monotonic()

    def _publish(self, key: str, msg: Any, bag_data: bytes | None = None) -> None:
        data = serialize_message(msg)
        self._pub[key].publish(data)
        if self._rec is not None:
            self._rec.write(self._topic[key][0], self._now_ns, data if bag_data is None else bag_data)

    def _publish_raw(self, key: str, data: bytes) -> None:
        self._pub[key].publish(data)
        if self._rec is not None:
            self._rec.write(self._topic[key][0], self._now_ns, data)

    def _publish_clock(self, stamp_ns: int) -> None:
        self._clock_ns = stamp_ns
        self._publish("clock", cv.clock_msg(stamp_ns))

    def _record(self, key: str, data: bytes) -> None:
        if self._rec is not None:
            self._rec.write(self._topic[key][0], self._now_ns, data)

    def _maybe_start(self) -> None:
        if self._state != "handshake" or not (self._acked and self._ready):
            return
        self._inputs.clear()
        self._set_state("running")
        self._publish_observation()
        if not self._cfg.lockstep:
            self._live_timer = self.create_timer(self._ep.dt, self._live_step, clock=self._steady)

    def _publish_observation(self) -> None:
        if self.standard:
            self._publish_standard_observation()
            return
        obs = self._ep.observe()
        self._now_ns = ns = cv.tick_ns(obs.tick, self._ep.dt)
        self._publish_clock(ns)
        self._publish_joint_states(obs, ns)
        if self._viz is not None:
            self._viz.tick(ns)
        self._publish("ee_pose", cv.pose_msg(obs.ee_pos, obs.ee_quat, ns, self.frame_id))
        self._t_progress = self._t_published = time.monotonic()

    def _publish_joint_states(self, obs: Any, stamp_ns: int) -> None:
        """``joint_states`` of observation ``obs`` stamped ``stamp_ns`` (bag: rosbags' CDR)."""
        if not self.joint_names:
            return
        msg = cv.joint_state_msg(self.joint_names, obs.q, obs.qd, stamp_ns, self.frame_id)
        bag = None if self._rec is None else joint_state_cdr(self.joint_names, obs.q, obs.qd, stamp_ns, self.frame_id)
        self._publish("joint_states", msg, bag)

    def _publish_standard_observation(self) -> None:
        """Tick k at sim time t0 + k * period: joint_states, tf, ee_pose (and, in wall-clock
        stepping, the clock at that time). In sim-time stepping the clock advances to the end
        of the period only once the user's twist is relayed (:meth:`_on_user`)."""
        obs = self._ep.observe()
        self._now_ns = rel = obs.tick * self._period_ns
        stamp = self._t0_ns + rel
        if not self._cfg.lockstep:
            self._publish_clock(stamp)
        self._publish_joint_states(obs, stamp)
        if self._viz is not None:
            self._viz.tick(rel)
        if self._live_tf:
            from sa_qd_worker.ros.viz import tf_cdr

            self._live_tf["tf"].publish(tf_cdr(self._ep.arm, stamp, self.frame_id))
        self._publish("ee_pose", cv.pose_msg(obs.ee_pos, obs.ee_quat, stamp, self.frame_id))
        self._t_progress = self._t_published = time.monotonic()

    def _advance(self, robot: np.ndarray, belief: np.ndarray | None, user: np.ndarray | None) -> None:
        self.stepping.step()
        try:
            done = self._ep.advance(robot, belief=belief, user_twist=user)
        except ValueError as exc:
            self._finish(None, f"tick {self._ep.tick}: bad robot command: {exc}")
            return
        if done:
            self._finish(self._ep.result().to_dict(), "")
        else:
            self._publish_observation()

    def _try_step(self) -> None:
        inputs = self._inputs
        while self._state == "running" and inputs.ready():
            sample = inputs.pop()
            if sample.belief_ns is not None and sample.belief_ns != self._now_ns:
                self._finish(None, f"tick {self._ep.tick}: belief stamped {sample.belief_ns} ns, expected "
                                   f"{self._now_ns} ns (the assistance node answered out of step)")
                return
            self.tick_latencies.append(time.monotonic() - self._t_published)
            belief = self._last_belief if self.standard else sample.belief
            self._advance(sample.robot_twist, belief, sample.user_twist)

    def _live_step(self) -> None:
        if self._state != "running":
            return
        sample = self._inputs.latest()
        self._advance(sample.robot_twist, self._last_belief if self.standard else sample.belief, sample.user_twist)

    def _finish(self, result: dict | None, error: str) -> None:
        if self._live_timer is not None:
            self.destroy_timer(self._live_timer)
            self._live_timer = None
        self._state = "idle"
        cb, self._on_done = self._on_done, None
        self._rec = self._viz = None
        if cb is not None:
            cb(result, error)

    def _check_timeouts(self) -> None:
        if self._state == "idle":
            return
        now = time.monotonic()
        cfg = self._cfg
        if self._state == "connecting":
            self._maybe_connect()
            if self._state == "connecting" and now - self._t_state > cfg.ready_timeout_s:
                self._finish(None, f"episode {self._episode_id}: peers not connected within "
                                   f"{cfg.ready_timeout_s:g} s: waiting for {' and '.join(self.peers_missing())}")
        elif self._state == "handshake" and now - self._t_state > cfg.ready_timeout_s:
            waiting = []
            if not self._acked:
                waiting.append(f"an EpisodeAck on {self._topic['episode_ack'][0]} (human node)")
            if not self._ready:
                waiting.append(f"a Belief on {self._topic['belief'][0]} (assistance node)")
            self._finish(None, f"episode {self._episode_id}: no ready signal within "
                               f"{cfg.ready_timeout_s:g} s: waiting for {' and '.join(waiting)}")
        elif self._state == "held":
            self._check_held(now)
        elif self._state == "running" and self._check_commanders():
            return
        elif self._state == "running" and cfg.lockstep and now - self._t_progress > cfg.tick_timeout_s:
            names = {"user": f"a human Twist on {self._topic['user_cmd'][0]}",
                     "robot": f"a robot Twist on {self._topic['robot_cmd'][0]}",
                     "belief": f"a Belief on {self._topic['belief'][0]}"}
            if self.standard:
                clock = self._topic["clock"][0]
                names["user"] = f"the simulated user's Twist on {self._topic['user_sim'][0]} (human node)"
                names["robot"] = (
                    f"your node's command on {self._topic['robot_cmd'][0]} "
                    f"({'TwistStamped' if self.robot_stamped else 'Twist'}) for the period ending at sim time "
                    f"{(self._t0_ns + self._now_ns + self._period_ns) * 1e-9:.3f} s on {clock}; is it running with "
                    f"use_sim_time:=true, -r /clock:={clock}, and a timer at {cfg.rate_hz:g} Hz or faster? "
                    f"A slower timer skips periods (rate mismatch); a node that ignores sim time needs "
                    f"--stepping wall-clock")
            missing = self._inputs.missing()
            why = f"{self._silence_diagnosis()}: " if "robot" in missing else ""
            self._finish(None, f"tick {self._ep.tick}: no input within {cfg.tick_timeout_s:g} s: {why}"
                               f"waiting for {' and '.join(names[m] for m in missing)}")

    def _silence_diagnosis(self) -> str:
        """What the assistance node did before it went silent (for the tick time-out error)."""
        rec = self.stepping
        topic = self._topic["robot_cmd"][0]
        if rec.commands == 0:
            return (f"no command ever arrived on {topic} in this episode (is your node on sim time, "
                    f"use_sim_time:=true with -r /clock:={self._topic['clock'][0]}? do its remaps put its command "
                    f"on {topic}?)")
        left = self._subs["robot_cmd"].get_publisher_count() == 0
        return (f"your node answered ticks {tick_ranges(0, rec.last_command_tick)}, then stopped publishing ("
                + ("its publisher left the graph: did it crash or exit?)" if left else
                   "its publisher is still on the graph: is it blocked in a callback, did its timer stop, or did "
                   "its process die without leaving the graph? DDS drops a dead one after its lease, ~20 s)"))

    def _check_commanders(self) -> bool:
        """While running: the graph still has one publisher per command topic; else end the
        episode naming the others (True when it ended, or is held until the graph names them)."""
        self.stepping.saw_publishers(self._subs["robot_cmd"].get_publisher_count())
        extra = self._extra_publishers()
        if not extra:
            return False
        self._held_extra = extra
        if self._commanders_unnamed():  # hold the episode (no tick) until the graph names it
            self._state, self._held_since = "held", time.monotonic()
            return True
        self._fail_commanders()
        return True

    def _check_held(self, now: float) -> None:
        """Held for a commander not named yet: fail once it is named (or after NAME_WAIT_S)."""
        extra = self._extra_publishers()
        if extra:
            self._held_extra = extra
        if not self._commanders_unnamed() or now - self._held_since > NAME_WAIT_S:
            self._fail_commanders()

    def _fail_commanders(self) -> None:
        self._fail_stepping(f"tick {self._ep.tick}: more than one commander: expected {'; '.join(self._held_extra)}")

    def _fail_stepping(self, error: str) -> None:
        self._stepping_error = error
        self._finish(None, error)

    @property
    def stepping_error(self) -> str:
        """Why the last episode broke the stepping rules ("" when it did not)."""
        return self._stepping_error

    def _on_robot(self, data: bytes) -> None:
        if self._state != "running":
            return
        self._record("robot_cmd", data)
        msg = deserialize_message(data, self._robot_cls)
        lockstep = self._cfg.lockstep
        queued = lockstep and "robot" not in self._inputs.missing()  # a 2nd one this period: for a later tick
        off_tick = self._robot_cls is TwistStamped and self._off_tick(cv.stamp_ns(msg))
        self.stepping.command(self._ep.tick, late=off_tick, extra=queued)
        if off_tick and lockstep:
            tick = self._t0_ns + self._now_ns
            self._fail_stepping(
                f"tick {self._ep.tick}: your node's command on {self._topic['robot_cmd'][0]} is stamped "
                f"{cv.stamp_ns(msg) * 1e-9:.3f} s, not on the tick it answers: expected "
                f"{(tick + self._period_ns) * 1e-9:.3f} s (the sim time its timer fires at, get_clock().now()) "
                f"or {tick * 1e-9:.3f} s (the tick's ee_pose stamp); is it on sim time (use_sim_time:=true, "
                f"-r /clock:={self._topic['clock'][0]})?")
            return
        self._inputs.push_robot(cv.twist_from_msg(msg.twist if self._robot_cls is TwistStamped else msg))
        if lockstep:
            self._try_step()

    def _off_tick(self, stamp_ns: int) -> bool:
        """A TwistStamped command is not stamped on the tick it answers: in sim-time stepping
        its stamp is neither the period's end (the clock when its timer fired) nor the tick's
        pose stamp; in wall-clock stepping it is older than the current tick."""
        tick = self._t0_ns + self._now_ns
        if self._cfg.lockstep:
            return stamp_ns not in (tick, tick + self._period_ns)
        return stamp_ns < tick

    def _on_user(self, data: bytes) -> None:
        if self._state == "idle":
            return
        if self.standard:
            self._on_user_sim(data)
            return
        self._record("user_cmd", data)
        twist = cv.twist_from_msg(deserialize_message(data, Twist))
        if self._state == "running" or not self._cfg.lockstep:
            self._inputs.push_user(twist)
            if self._cfg.lockstep:
                self._try_step()

    def _on_user_sim(self, data: bytes) -> None:
        """Standard contract: the simulated user's twist of this tick. Relay it on
        ``human/cmd_vel`` (the arm is the one publisher of every input of a tick, so the
        node has it before the clock moves), then advance the clock one period (sim-time)."""
        if self._state != "running":
            return
        self._record("user_sim", data)
        twist = cv.twist_from_msg(deserialize_message(data, Twist))
        stamp = self._t0_ns + self._now_ns
        self._publish("user_cmd", cv.twist_stamped_msg(twist, stamp, self.frame_id) if self.user_stamped
                      else cv.twist_msg(twist))
        self._inputs.push_user(twist)
        if self._cfg.lockstep:
            self._publish_clock(stamp + self._period_ns)
            self._try_step()

    def _on_belief(self, data: bytes) -> None:
        if self._state == "idle":
            return
        if self.standard:  # optional: recorded, the latest one is the result's belief
            if self._state == "running":
                self._record("belief", data)
                self._last_belief, _ = cv.belief_from_msg(deserialize_message(data, Belief))
                if self._viz is not None:
                    self._viz.belief(self._now_ns, self._last_belief)
            return
        msg = deserialize_message(data, Belief)
        if msg.episode != self._episode_id:
            return  # a stale belief of an earlier episode
        self._record("belief", data)
        probs, _ = cv.belief_from_msg(msg)
        if self._viz is not None:
            self._viz.belief(self._now_ns, probs)
        if self._state == "handshake":
            if not self._ready:  # the first Belief of the episode: the ready signal
                self._ready = True
                self._maybe_start()
            return
        self._inputs.push_belief(probs, cv.stamp_ns(msg))
        if self._cfg.lockstep:
            self._try_step()

    def _on_ack(self, data: bytes) -> None:
        if self._state != "handshake":
            return
        msg = deserialize_message(data, EpisodeAck)
        if msg.episode != self._episode_id:
            return
        self._record("episode_ack", data)
        self._acked = True
        self._maybe_start()


def main(args: list[str] | None = None) -> int:
    """Standalone: run the episode of parameter ``scenario`` (a JSON file), print the result
    as JSON and exit. Parameters: ``scenario``, ``lockstep`` (default false: wall-clock pace),
    ``rate_hz``, ``wait_human``, ``wait_assist``, ``sim``, ``frame_id``."""
    from sa_qd_assist.core.scenario import load_scenario

    rclpy.init(args=args)
    node = ArmNode()
    path = node.declare_parameter("scenario", "").value
    lockstep = node.declare_parameter("lockstep", False).value
    rate = node.declare_parameter("rate_hz", DEFAULT_RATE_HZ).value
    wait_human = node.declare_parameter("wait_human", lockstep).value
    wait_assist = node.declare_parameter("wait_assist", True).value
    if not path:
        node.get_logger().error("parameter scenario (a scenario JSON file) is required")
        node.destroy_node()
        rclpy.try_shutdown()
        return 2
    out: dict[str, Any] = {}

    def done(result: dict | None, error: str) -> None:
        out.update(result or {"error": error})
        node.context.try_shutdown()

    node.start_episode(load_scenario(path), EpisodeConfig(rate_hz=rate, lockstep=lockstep,
                                                           wait_human=wait_human, wait_assist=wait_assist),
                       on_done=done)
    spin_until_shutdown([node])
    print(json.dumps(out))
    return 0 if "error" not in out else 1


if __name__ == "__main__":
    sys.exit(main())
