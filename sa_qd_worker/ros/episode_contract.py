"""The arm node's episode contracts: the topics of each, the options of an episode, and what
the arm says when a peer breaks the contract (docs/topics.md).

* ``sa_qd`` (the default): the arm publishes ``clock`` (sim time), ``joint_states``,
  ``ee_pose``, the latched ``scene`` and ``episode_start``; it subscribes the robot's
  ``cmd_vel``, the human's ``human/cmd_vel``, the assistance ``belief`` and the human's
  ``episode_ack``.
* ``standard`` ("Plugging in your own node"): the assistance node sees standard messages
  only. Instead of ``scene`` the arm publishes the latched ``goals`` (PoseArray, one pose per
  goal), ``grasp_poses`` (PoseArray, every grasp target) and ``objects`` (MarkerArray), live
  ``tf`` / ``tf_static`` (when the ``tf2_msgs`` interfaces are installed), and relays the
  simulated user's twist (``sim_user/cmd_vel``) on ``human/cmd_vel`` (Twist, or TwistStamped
  with ``user_stamped``); it takes the robot command on ``cmd_vel`` (Twist, or TwistStamped
  with ``robot_stamped``); a ``belief`` is optional.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import PoseArray, PoseStamped, Twist
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from sa_qd_msgs.msg import Belief, EpisodeAck, EpisodeStart, Scene
from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, SIM_MODES
from sa_qd_worker.sim.human_model import DEFAULT_ADVANCE_RULE

__all__ = ["EpisodeConfig", "contract_topics", "handshake_timeout_error", "off_tick", "off_tick_error",
           "silence_diagnosis", "tf_message_type", "tick_timeout_error"]

#: (key in TOPICS, message class, latched) of everything the arm node publishes (sa-qd contract).
PUBLISHED = (
    ("clock", Clock, False), ("joint_states", JointState, False), ("ee_pose", PoseStamped, False),
    ("scene", Scene, True), ("episode_start", EpisodeStart, True),
)
#: ... and subscribes.
SUBSCRIBED = (
    ("robot_cmd", Twist), ("user_cmd", Twist), ("belief", Belief), ("episode_ack", EpisodeAck),
)


def tf_message_type() -> type | None:
    """``tf2_msgs/msg/TFMessage`` if its interfaces are installed (scripts/setup.sh builds them)."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


def contract_topics(standard: bool, *, user_cls: type = Twist, robot_cls: type = Twist
                    ) -> tuple[list[tuple[str, type, bool]], list[tuple[str, type]]]:
    """(published ``(key, class, latched)``, subscribed ``(key, class)``) of a contract;
    ``user_cls`` / ``robot_cls``: the standard contract's Twist or TwistStamped."""
    published, subscribed = list(PUBLISHED), list(SUBSCRIBED)
    if standard:
        from visualization_msgs.msg import MarkerArray

        published = [row for row in published if row[0] != "scene"]  # the node gets standard messages only
        published += [("goals", PoseArray, True), ("grasp_poses", PoseArray, True), ("objects", MarkerArray, True),
                      ("user_cmd", user_cls, False)]
        subscribed = [("robot_cmd", robot_cls), ("user_sim", Twist), ("belief", Belief),
                      ("episode_ack", EpisodeAck)]
    return published, subscribed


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


def handshake_timeout_error(episode_id: int, cfg: EpisodeConfig, topics: dict[str, tuple[str, str, bool]], *,
                            acked: bool, ready: bool) -> str:
    """The error of an episode whose peers gave no ready signal within ``cfg.ready_timeout_s``."""
    waiting = []
    if not acked:
        waiting.append(f"an EpisodeAck on {topics['episode_ack'][0]} (human node)")
    if not ready:
        waiting.append(f"a Belief on {topics['belief'][0]} (assistance node)")
    return (f"episode {episode_id}: no ready signal within "
            f"{cfg.ready_timeout_s:g} s: waiting for {' and '.join(waiting)}")


def tick_timeout_error(tick: int, cfg: EpisodeConfig, topics: dict[str, tuple[str, str, bool]], *,
                       missing: list[str], standard: bool, robot_stamped: bool, period_end_ns: int,
                       diagnosis: str) -> str:
    """The error of a lockstep tick whose inputs ``missing`` (names of
    :class:`~sa_qd_worker.sim.lockstep.TickInputs`) did not come within ``cfg.tick_timeout_s``;
    ``period_end_ns``: the sim time [ns] the standard contract's command answers;
    ``diagnosis``: :func:`silence_diagnosis` (used when the robot command is missing)."""
    names = {"user": f"a human Twist on {topics['user_cmd'][0]}",
             "robot": f"a robot Twist on {topics['robot_cmd'][0]}",
             "belief": f"a Belief on {topics['belief'][0]}"}
    if standard:
        clock = topics["clock"][0]
        names["user"] = f"the simulated user's Twist on {topics['user_sim'][0]} (human node)"
        names["robot"] = (
            f"your node's command on {topics['robot_cmd'][0]} "
            f"({'TwistStamped' if robot_stamped else 'Twist'}) for the period ending at sim time "
            f"{period_end_ns * 1e-9:.3f} s on {clock}; is it running with "
            f"use_sim_time:=true, -r /clock:={clock}, and a timer at {cfg.rate_hz:g} Hz or faster? "
            f"A slower timer skips periods (rate mismatch); a node that ignores sim time needs "
            f"--stepping wall-clock")
    why = f"{diagnosis}: " if "robot" in missing else ""
    return (f"tick {tick}: no input within {cfg.tick_timeout_s:g} s: {why}"
            f"waiting for {' and '.join(names[m] for m in missing)}")


def silence_diagnosis(record: Any, topics: dict[str, tuple[str, str, bool]], *, publisher_left: bool) -> str:
    """What the assistance node did before it went silent (for the tick time-out error):
    ``record`` the episode's :class:`~sa_qd_worker.ros.stepping_record.SteppingRecord`,
    ``publisher_left`` whether the command topic has no publisher any more."""
    from sa_qd_worker.ros.stepping_record import tick_ranges

    topic = topics["robot_cmd"][0]
    if record.commands == 0:
        return (f"no command ever arrived on {topic} in this episode (is your node on sim time, "
                f"use_sim_time:=true with -r /clock:={topics['clock'][0]}? do its remaps put its command "
                f"on {topic}?)")
    return (f"your node answered ticks {tick_ranges(0, record.last_command_tick)}, then stopped publishing ("
            + ("its publisher left the graph: did it crash or exit?)" if publisher_left else
               "its publisher is still on the graph: is it blocked in a callback, did its timer stop, or did "
               "its process die without leaving the graph? DDS drops a dead one after its lease, ~20 s)"))


def off_tick(stamp_ns: int, tick_ns: int, period_ns: int, lockstep: bool) -> bool:
    """A TwistStamped command stamped ``stamp_ns`` is not stamped on the tick it answers
    (the tick's stamp ``tick_ns``, all [ns]): in sim-time stepping its stamp is neither the
    period's end (the clock when its timer fired) nor the tick's pose stamp; in wall-clock
    stepping it is older than the current tick."""
    if lockstep:
        return stamp_ns not in (tick_ns, tick_ns + period_ns)
    return stamp_ns < tick_ns


def off_tick_error(tick: int, stamp_ns: int, tick_ns: int, period_ns: int,
                   topics: dict[str, tuple[str, str, bool]]) -> str:
    """The error of a sim-time command that is :func:`off_tick`."""
    return (f"tick {tick}: your node's command on {topics['robot_cmd'][0]} is stamped "
            f"{stamp_ns * 1e-9:.3f} s, not on the tick it answers: expected "
            f"{(tick_ns + period_ns) * 1e-9:.3f} s (the sim time its timer fires at, get_clock().now()) "
            f"or {tick_ns * 1e-9:.3f} s (the tick's ee_pose stamp); is it on sim time (use_sim_time:=true, "
            f"-r /clock:={topics['clock'][0]})?")
