"""Arm node: the PyBullet arm behind the teleop topics (docs/topics.md); parameter ``robot``
(a name of :data:`sa_qd_worker.sim.robots.ROBOTS`, default ``jaco2``) picks the robot.

Owns a :class:`sa_qd_worker.sim.episode.Episode` per episode; its topics on each contract:
:mod:`sa_qd_worker.ros.episode_contract`.

Episode protocol: publish ``episode_start`` + ``scene`` (latched), wait for the human's
``EpisodeAck`` and the assistance node's first ``Belief`` of the episode (each optional,
``ready_timeout_s``), then

* lockstep: publish tick k's observation, wait for the k-th human twist, robot twist and
  belief (``tick_timeout_s``; a silent node fails the evaluation with a message naming what
  is missing), ``Episode.advance``, publish tick k+1's observation, ...
* live: every ``1 / rate_hz`` s of wall-clock time, advance with the latest robot twist
  (sample-and-hold; zero before the first) and publish the next observation.

Standard contract (parameter ``contract:=standard``, docs/topics.md "Plugging in your own
node"; its topics: :mod:`sa_qd_worker.ros.episode_contract`): sim time runs on across episodes
(never backwards). Lockstep on sim time: tick k's observation and user twist, then ``clock``
advances one period, then the arm waits for that period's command; wall-clock: as live.
Graph checks (peers connected, one commander): :mod:`sa_qd_worker.ros.graph_watch`.

Every message it publishes or receives during an episode goes to the episode's bag
(the recorder is given by the worker; :mod:`sa_qd_worker.ros.arm_outputs`). Run alone::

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
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from sa_qd_assist.core.scenario import Scenario
from sa_qd_assist.ros import cdr
from sa_qd_assist.ros import conversions as cv
from sa_qd_assist.ros import raw_messages as raw
from sa_qd_assist.ros.ros_common import (
    LOCKSTEP_QOS,
    spin_until_shutdown,
    steady_clock,
    subscription,
)
from sa_qd_msgs.msg import EpisodeAck
from sa_qd_worker.ros.arm_outputs import ArmOutputs
from sa_qd_worker.ros.bag import msgtype_name
from sa_qd_worker.ros.episode_contract import (
    EpisodeConfig,
    contract_topics,
    handshake_timeout_error,
    off_tick,
    off_tick_error,
    silence_diagnosis,
    tf_message_type,
    tick_timeout_error,
)
from sa_qd_worker.ros.graph_watch import NAME_WAIT_S, SETTLE_S, GraphWatch
from sa_qd_worker.ros.request_options import CONTRACTS
from sa_qd_worker.ros.stepping_record import SteppingRecord
from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, SIM_MODES, Episode, shared_arm
from sa_qd_worker.sim.lockstep import TickInputs
from sa_qd_worker.sim.robots import DEFAULT_ROBOT, ROBOTS

__all__ = ["NAME_WAIT_S", "SETTLE_S", "ArmNode", "EpisodeConfig", "main"]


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
        self.robot = self.declare_parameter("robot", DEFAULT_ROBOT).value  # a name of sim.robots.ROBOTS
        if self.robot not in ROBOTS:
            raise ValueError(f"parameter robot: expected one of {', '.join(ROBOTS)}, got {self.robot!r}")
        self.arm = shared_arm(self.sim, self.robot)
        self.joint_names = tuple(getattr(self.arm, "joint_names", ()))
        self._robot_cls = TwistStamped if self.standard and self.robot_stamped else Twist
        self._user_cls = TwistStamped if self.standard and self.user_stamped else Twist
        published, subscribed = contract_topics(self.standard, user_cls=self._user_cls, robot_cls=self._robot_cls)
        self._tf_cls = None
        if self.standard:
            self._tf_cls = tf_message_type()
            if self._tf_cls is None:
                self.get_logger().warning("tf2_msgs is not installed (scripts/setup.sh builds it): no live tf")
        self._topic: dict[str, tuple[str, str, bool]] = {}
        self.out = ArmOutputs(self, published, self._topic, frame_id=self.frame_id, joint_names=self.joint_names,
                              tf_cls=self._tf_cls)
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
        self._period_ns = 0
        self.graph = GraphWatch(self, pubs=self.out.pubs, subs=self._subs, topics=self._topic, standard=self.standard,
                                robot_stamped=self.robot_stamped, live_tf=self.out.live_tf)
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
        self._viz: Any = None
        self._on_done: Callable[[dict | None, str], None] | None = None
        self._state = "idle"  # idle | connecting | handshake | running | held (see _check_commanders)
        self._scenario: Scenario | None = None
        self._acked = self._ready = False
        self._t_state = 0.0
        self._t_progress = 0.0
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
        return self.out.now_ns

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
        arm = self.arm if config.sim in (None, self.sim) else shared_arm(config.sim, self.robot)
        self._ep = Episode(scenario, arm=arm, rate_hz=config.rate_hz, advance_rule=config.advance_rule,
                           extra_measures=config.extra_measures)
        self._cfg = config
        self._inputs = TickInputs(lockstep=config.lockstep,
                                  need_user=config.wait_human and config.lockstep,
                                  need_belief=config.need_belief and not self.standard)
        self.out.rec = recorder
        self._on_done = on_done
        self._episode_id += 1
        self._acked = not config.wait_human
        self._ready = not config.wait_assist or self.standard
        self.out.now_ns = 0
        self._t0_ns = self.out.clock_ns if self.standard else 0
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
        """What the episode (or one of ``config``) still waits for on the graph
        (:meth:`GraphWatch.peers_missing`); empty when everything is connected.
        ``assist=False`` leaves the assistance node out (a worker starting before it)."""
        return self.graph.peers_missing(config or self._cfg, assist)

    def publisher_nodes(self, topic: str) -> list[str]:
        """``<namespace>/<name> (<type>)`` of every publisher of ``topic`` on the graph."""
        return self.graph.publisher_nodes(topic)

    def _maybe_connect(self) -> None:
        if self._state != "connecting" or self.peers_missing():
            return
        if self.standard and not self.graph.settled():
            return
        self.out.announce(self._episode_id, self._scenario, self._cfg, self._ep, self._t0_ns, standard=self.standard)
        if self._viz is not None:
            self._viz.start(self.out.now_ns)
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

    def _maybe_start(self) -> None:
        if self._state != "handshake" or not (self._acked and self._ready):
            return
        self._inputs.clear()
        self._set_state("running")
        self._publish_observation()
        if not self._cfg.lockstep:
            self._live_timer = self.create_timer(self._ep.dt, self._live_step, clock=self._steady)

    def _publish_observation(self) -> None:
        """Tick k's observation. sa-qd contract: at sim time k * dt, with the clock. Standard:
        at t0 + k * period (bag log time k * period), with the clock only in wall-clock
        stepping; in sim-time stepping the clock advances to the end of the period only once
        the user's twist is relayed (:meth:`_on_user_sim`)."""
        obs = self._ep.observe()
        if self.standard:
            rel = obs.tick * self._period_ns
            stamp, with_clock = self._t0_ns + rel, not self._cfg.lockstep
        else:
            rel = stamp = cv.tick_ns(obs.tick, self._ep.dt)
            with_clock = True
        self.out.observation(obs, rel, stamp, with_clock=with_clock, viz=self._viz, arm=self._ep.arm)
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
            if sample.belief_ns is not None and sample.belief_ns != self.out.now_ns:
                self._finish(None, f"tick {self._ep.tick}: belief stamped {sample.belief_ns} ns, expected "
                                   f"{self.out.now_ns} ns (the assistance node answered out of step)")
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
        self.out.rec = self._viz = None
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
            self._finish(None, handshake_timeout_error(self._episode_id, cfg, self._topic, acked=self._acked,
                                                       ready=self._ready))
        elif self._state == "held":
            self._check_held(now)
        elif self._state == "running" and self._check_commanders():
            return
        elif self._state == "running" and cfg.lockstep and now - self._t_progress > cfg.tick_timeout_s:
            missing = self._inputs.missing()
            diagnosis = self._silence_diagnosis() if "robot" in missing else ""
            self._finish(None, tick_timeout_error(
                self._ep.tick, cfg, self._topic, missing=missing, standard=self.standard,
                robot_stamped=self.robot_stamped, period_end_ns=self._t0_ns + self.out.now_ns + self._period_ns,
                diagnosis=diagnosis))

    def _silence_diagnosis(self) -> str:
        """What the assistance node did before it went silent (for the tick time-out error)."""
        rec = self.stepping
        left = rec.commands != 0 and self.graph.robot_publisher_count() == 0
        return silence_diagnosis(rec, self._topic, publisher_left=left)

    def _check_commanders(self) -> bool:
        """While running: the graph still has one publisher per command topic; else end the
        episode naming the others (True when it ended, or is held until the graph names them)."""
        self.stepping.saw_publishers(self.graph.robot_publisher_count())
        extra = self.graph.extra_publishers()
        if not extra:
            return False
        self._held_extra = extra
        if self.graph.commanders_unnamed():  # hold the episode (no tick) until the graph names it
            self._state, self._held_since = "held", time.monotonic()
            return True
        self._fail_commanders()
        return True

    def _check_held(self, now: float) -> None:
        """Held for a commander not named yet: fail once it is named (or after NAME_WAIT_S)."""
        extra = self.graph.extra_publishers()
        if extra:
            self._held_extra = extra
        if not self.graph.commanders_unnamed() or now - self._held_since > NAME_WAIT_S:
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
        self.out.record("robot_cmd", data)
        stamp, twist = raw.twist_stamped(data) if self._robot_cls is TwistStamped else (None, raw.twist(data))
        lockstep = self._cfg.lockstep
        queued = lockstep and "robot" not in self._inputs.missing()  # a 2nd one this period: for a later tick
        tick_ns = self._t0_ns + self.out.now_ns
        off = stamp is not None and off_tick(stamp, tick_ns, self._period_ns, lockstep)
        self.stepping.command(self._ep.tick, late=off, extra=queued)
        if off and lockstep:
            self._fail_stepping(off_tick_error(self._ep.tick, stamp, tick_ns, self._period_ns, self._topic))
            return
        self._inputs.push_robot(twist)
        if lockstep:
            self._try_step()

    def _on_user(self, data: bytes) -> None:
        if self._state == "idle":
            return
        if self.standard:
            self._on_user_sim(data)
            return
        self.out.record("user_cmd", data)
        twist = raw.twist(data)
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
        self.out.record("user_sim", data)
        twist = raw.twist(data)
        stamp = self._t0_ns + self.out.now_ns
        values = cv.twist_values(twist)
        self.out.publish_raw("user_cmd", cdr.twist_stamped(values, stamp, self.frame_id) if self.user_stamped
                             else cdr.twist(values))
        self._inputs.push_user(twist)
        if self._cfg.lockstep:
            self.out.clock(stamp + self._period_ns)
            self._try_step()

    def _on_belief(self, data: bytes) -> None:
        if self._state == "idle":
            return
        if self.standard:  # optional: recorded, the latest one is the result's belief
            if self._state == "running":
                self.out.record("belief", data)
                self._last_belief = raw.belief(data)[2]
                if self._viz is not None:
                    self._viz.belief(self.out.now_ns, self._last_belief)
            return
        stamp, episode, probs = raw.belief(data)
        if episode != self._episode_id:
            return  # a stale belief of an earlier episode
        self.out.record("belief", data)
        if self._viz is not None:
            self._viz.belief(self.out.now_ns, probs)
        if self._state == "handshake":
            if not self._ready:  # the first Belief of the episode: the ready signal
                self._ready = True
                self._maybe_start()
            return
        self._inputs.push_belief(probs, stamp)
        if self._cfg.lockstep:
            self._try_step()

    def _on_ack(self, data: bytes) -> None:
        if self._state != "handshake":
            return
        msg = deserialize_message(data, EpisodeAck)
        if msg.episode != self._episode_id:
            return
        self.out.record("episode_ack", data)
        self._acked = True
        self._maybe_start()


def main(args: list[str] | None = None) -> int:
    """Standalone: run the episode of parameter ``scenario`` (a JSON file), print the result
    as JSON and exit. Parameters: ``scenario``, ``lockstep`` (default false: wall-clock pace),
    ``rate_hz``, ``wait_human``, ``wait_assist``, ``sim``, ``frame_id``, ``robot``."""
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
