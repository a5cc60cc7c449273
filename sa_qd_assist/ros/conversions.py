"""Message <-> numpy / core-type conversions of the teleop topic contract (docs/topics.md).

Pure functions over message objects: no ``rclpy`` import, no node. Every float64 crosses a
message unchanged (no unit change, no float32 on the way), which is what makes an
evaluation over ROS bit-identical to the in-process one.

Conventions: twists are (6,) ``[vx, vy, vz, wx, wy, wz]`` [m/s, rad/s]; positions (3,) [m];
quaternions (4,) ``(x, y, z, w)``; sim time stamps are ``tick * dt`` [s] rounded to ns.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, Quaternion, Twist, TwistStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from sa_qd_assist.core.scenario import Scenario, ScenarioError
from sa_qd_assist.core.scene import Goal, Scene
from sa_qd_msgs import msg as sa_msg

__all__ = [
    "BASE_FRAME",
    "RESULT_KEYS",
    "belief_fields",
    "belief_from_msg",
    "belief_msg",
    "clock_msg",
    "joint_state_msg",
    "measures_msg",
    "ns_to_time",
    "pose_from_msg",
    "pose_msg",
    "request_field",
    "result_dict_from_msg",
    "result_msg",
    "scenario_dict_from_msg",
    "scenario_msg",
    "scene_from_msg",
    "scene_msg",
    "stamp_ns",
    "tick_ns",
    "time_ns",
    "twist_from_msg",
    "twist_msg",
    "twist_values",
]

#: Default frame_id of every stamped message (the robot base frame).
BASE_FRAME = "base_link"

#: Keys of the result dict shared by the in-process and the ROS transport, in order
#: (``EpisodeResult.to_dict()`` plus ``policy`` and ``wall_time``); ``measures`` are raw.
RESULT_KEYS: tuple[str, ...] = (
    "assessment", "reached", "collided", "ticks", "outcome", "measures",
    "final_belief", "rate_hz", "sim", "advance_rule", "policy", "wall_time",
)


# --- time -----------------------------------------------------------------------------------
def tick_ns(tick: int, dt: float) -> int:
    """Sim time of control tick ``tick`` [ns]: ``round(tick * dt * 1e9)``, dt [s]."""
    return round(tick * dt * 1e9)


def ns_to_time(ns: int) -> Time:
    """A ``builtin_interfaces/Time`` from an integer time [ns] >= 0."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def time_ns(t: Time) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def stamp_ns(msg: Any) -> int:
    """``msg.header.stamp`` in ns."""
    return time_ns(msg.header.stamp)


def clock_msg(ns: int) -> Clock:
    """``rosgraph_msgs/Clock`` at sim time ``ns``."""
    return Clock(clock=ns_to_time(ns))


# --- twist / pose / joints ------------------------------------------------------------------
def twist_values(twist: np.ndarray) -> list[float]:
    """(6,) twist [m/s, rad/s] -> its 6 Python floats, checked.

    Raises:
        ValueError: not a finite (6,) array.
    """
    v = np.asarray(twist, dtype=np.float64)
    if v.shape != (6,) or not np.all(np.isfinite(v)):
        raise ValueError(f"twist: expected a finite (6,) array, got {v.tolist()}")
    return v.tolist()


def twist_msg(twist: np.ndarray) -> Twist:
    """(6,) twist [m/s, rad/s] -> ``geometry_msgs/Twist``.

    Raises:
        ValueError: not a finite (6,) array.
    """
    v = twist_values(twist)
    m = Twist()
    m.linear.x, m.linear.y, m.linear.z = float(v[0]), float(v[1]), float(v[2])
    m.angular.x, m.angular.y, m.angular.z = float(v[3]), float(v[4]), float(v[5])
    return m


def twist_from_msg(m: Twist) -> np.ndarray:
    """``geometry_msgs/Twist`` -> (6,) float64 ``[vx, vy, vz, wx, wy, wz]``."""
    return np.array([m.linear.x, m.linear.y, m.linear.z, m.angular.x, m.angular.y, m.angular.z],
                    dtype=np.float64)


def twist_stamped_msg(twist: np.ndarray, ns: int, frame_id: str = BASE_FRAME) -> TwistStamped:
    """(6,) twist [m/s, rad/s], stamp ``ns`` -> ``geometry_msgs/TwistStamped``.

    Raises:
        ValueError: not a finite (6,) array.
    """
    m = TwistStamped()
    m.header.stamp = ns_to_time(ns)
    m.header.frame_id = frame_id
    m.twist = twist_msg(twist)
    return m


def standard_period_ns(rate_hz: float) -> int:
    """The standard contract's clock step [ns] at ``rate_hz`` [Hz]: ``int(1 / rate_hz * 1e9)``,
    the period rclpy gives a timer created with ``1.0 / rate_hz`` s (so such a timer on sim
    time fires once per step)."""
    return int(float(1.0 / rate_hz) * 1e9)


def goals_pose_array(scene: Scene, ns: int, frame_id: str = BASE_FRAME) -> PoseArray:
    """``geometry_msgs/PoseArray`` with one pose per goal, in scenario order (pose i is goal
    i): the goal's first grasp target (position and orientation), stamp ``ns``. Every grasp
    target is in :func:`grasp_poses_array`."""
    m = PoseArray()
    m.header.stamp = ns_to_time(ns)
    m.header.frame_id = frame_id
    for goal in scene.goals:
        m.poses.append(_pose(goal.targets[0], goal.target_quats[0]))
    return m


def grasp_poses_array(scene: Scene, ns: int, frame_id: str = BASE_FRAME) -> PoseArray:
    """``geometry_msgs/PoseArray`` of every goal's grasp targets, goal by goal in scenario
    order: goal i's are poses ``[i * K, (i + 1) * K)``, ``K = len(poses) // len(goals)`` (one
    position, K orientations; K = 1, or 3 in the obstacle space), stamp ``ns``.

    Raises:
        ValueError: the goals do not all have the same number of grasp targets.
    """
    counts = {len(goal.targets) for goal in scene.goals}
    if len(counts) > 1:
        raise ValueError(f"grasp_poses: every goal needs the same number of grasp targets, got {sorted(counts)}")
    m = PoseArray()
    m.header.stamp = ns_to_time(ns)
    m.header.frame_id = frame_id
    for goal in scene.goals:
        for target, quat in zip(goal.targets, goal.target_quats, strict=True):
            m.poses.append(_pose(target, quat))
    return m


def _pose(target: np.ndarray, quat: np.ndarray) -> Pose:
    return Pose(position=Point(x=float(target[0]), y=float(target[1]), z=float(target[2])),
                orientation=Quaternion(x=float(quat[0]), y=float(quat[1]), z=float(quat[2]), w=float(quat[3])))


def pose_msg(pos: np.ndarray, quat: np.ndarray, ns: int, frame_id: str = BASE_FRAME) -> PoseStamped:
    """End-effector pose: pos (3,) [m], quat (4,) xyzw, stamp ``ns`` -> ``PoseStamped``."""
    m = PoseStamped()
    m.header.stamp = ns_to_time(ns)
    m.header.frame_id = frame_id
    p, q = m.pose.position, m.pose.orientation
    p.x, p.y, p.z = float(pos[0]), float(pos[1]), float(pos[2])
    q.x, q.y, q.z, q.w = float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])
    return m


def pose_from_msg(m: PoseStamped) -> tuple[np.ndarray, np.ndarray]:
    """``PoseStamped`` -> (pos (3,) [m], quat (4,) xyzw), float64."""
    p, q = m.pose.position, m.pose.orientation
    return (np.array([p.x, p.y, p.z], dtype=np.float64),
            np.array([q.x, q.y, q.z, q.w], dtype=np.float64))


def joint_state_msg(names: Sequence[str], q: np.ndarray, qd: np.ndarray, ns: int,
                    frame_id: str = BASE_FRAME) -> JointState:
    """``sensor_msgs/JointState``: names (n,), q (n,) [rad], qd (n,) [rad/s], stamp ``ns``."""
    m = JointState()
    m.header.stamp = ns_to_time(ns)
    m.header.frame_id = frame_id
    m.name = list(names)
    m.position = np.asarray(q, dtype=np.float64).tolist()
    m.velocity = np.asarray(qd, dtype=np.float64).tolist()
    return m


# --- belief ---------------------------------------------------------------------------------
def belief_msg(probabilities: np.ndarray, alpha: float, *, episode: int, ns: int,
               frame_id: str = BASE_FRAME) -> sa_msg.Belief:
    """``sa_qd_msgs/Belief`` from a policy's belief (n,) and blending alpha (nan for HO).

    ``confidence`` = top probability minus the second one (1 with a single goal).
    """
    m = sa_msg.Belief()
    m.header.stamp = ns_to_time(ns)
    m.header.frame_id = frame_id
    m.episode = int(episode)
    m.probabilities, m.confidence, m.blend_alpha = belief_fields(probabilities, alpha)
    return m


def belief_fields(probabilities: np.ndarray, alpha: float | None) -> tuple[list[float], float, float]:
    """A ``Belief``'s (probabilities, confidence, blend_alpha) from a policy's belief (n,) and
    blending alpha (None or nan for HO): confidence = top probability minus the second one
    (1 with a single goal)."""
    p = np.asarray(probabilities, dtype=np.float64).reshape(-1)
    if p.size >= 2:
        top = np.sort(p)[::-1]
        confidence = float(top[0] - top[1])
    else:
        confidence = 1.0
    return p.tolist(), confidence, float(alpha) if alpha is not None else math.nan


def belief_from_msg(m: sa_msg.Belief) -> tuple[np.ndarray, float]:
    """``Belief`` -> (probabilities (n,) float64, blend_alpha)."""
    return np.array(m.probabilities, dtype=np.float64), float(m.blend_alpha)


# --- scenario -------------------------------------------------------------------------------
def scenario_msg(scenario: Scenario | Mapping[str, Any]) -> sa_msg.Scenario:
    """A :class:`Scenario` (or its JSON-contract dict, validated) -> ``sa_qd_msgs/Scenario``.

    Raises:
        ScenarioError: an invalid dict.
    """
    sc = scenario if isinstance(scenario, Scenario) else Scenario.from_dict(scenario)
    m = sa_msg.Scenario()
    m.goal_x = [float(x) for x, _ in sc.goals]
    m.goal_y = [float(y) for _, y in sc.goals]
    m.human_goal = int(sc.human_goal)
    m.disturbances = [float(d) for d in sc.disturbances]
    if sc.obstacle is not None:
        m.obstacle.present = True
        m.obstacle.x, m.obstacle.y = float(sc.obstacle.x), float(sc.obstacle.y)
        m.obstacle.radius = float(sc.obstacle.radius)
    return m


def scenario_dict_from_msg(m: sa_msg.Scenario) -> dict[str, Any]:
    """``sa_qd_msgs/Scenario`` -> the scenario's JSON-contract dict (not yet validated).

    Raises:
        ScenarioError: ``goal_x`` and ``goal_y`` of different lengths.
    """
    gx, gy = list(m.goal_x), list(m.goal_y)
    if len(gx) != len(gy):
        raise ScenarioError(f"scenario.goal_y: expected {len(gx)} entries (as goal_x), got {len(gy)}")
    obstacle = None
    if m.obstacle.present:
        obstacle = {"x": float(m.obstacle.x), "y": float(m.obstacle.y), "radius": float(m.obstacle.radius)}
    return {
        "goals": [[float(x), float(y)] for x, y in zip(gx, gy, strict=True)],
        "human_goal": int(m.human_goal),
        "disturbances": [float(d) for d in m.disturbances],
        "obstacle": obstacle,
    }


_FIELD_MAP = (
    (re.compile(r"\bgoals\[(\d+)\]\[0\]"), r"scenario.goal_x[\1]"),
    (re.compile(r"\bgoals\[(\d+)\]\[1\]"), r"scenario.goal_y[\1]"),
    (re.compile(r"^goals\b"), "scenario.goal_x"),
    (re.compile(r"^(human_goal|disturbances|obstacle)\b"), r"scenario.\1"),
)


def request_field(error: str) -> str:
    """Rewrite a :class:`ScenarioError` message in the request's field names.

    ``goals[1][0]: 0.31 outside [0, 0.25]`` -> ``scenario.goal_x[1]: 0.31 outside [0, 0.25]``.
    """
    out = str(error)
    for pattern, repl in _FIELD_MAP:
        out = pattern.sub(repl, out)
    return out


# --- scene ----------------------------------------------------------------------------------
def scene_msg(scene: Scene, *, episode: int, dt: float, ns: int = 0,
              frame_id: str = BASE_FRAME) -> sa_msg.Scene:
    """Base-frame :class:`Scene` -> ``sa_qd_msgs/Scene`` (dt [s] = control period)."""
    m = sa_msg.Scene()
    m.header.stamp = ns_to_time(ns)
    m.header.frame_id = frame_id
    m.episode = int(episode)
    m.dt = float(dt)
    goals = []
    for g in scene.goals:
        gm = sa_msg.Goal()
        gm.position = Point(x=float(g.position[0]), y=float(g.position[1]), z=float(g.position[2]))
        poses = []
        for t, q in zip(g.targets, g.target_quats, strict=True):
            poses.append(Pose(
                position=Point(x=float(t[0]), y=float(t[1]), z=float(t[2])),
                orientation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])),
            ))
        gm.target_poses = poses
        goals.append(gm)
    m.goals = goals
    m.has_obstacle = scene.obstacle_center is not None
    if m.has_obstacle:
        c = scene.obstacle_center
        m.obstacle_center = Point(x=float(c[0]), y=float(c[1]), z=float(c[2]))
        m.obstacle_radius = float(scene.obstacle_radius)
    return m


def scene_from_msg(m: sa_msg.Scene) -> Scene:
    """``sa_qd_msgs/Scene`` -> :class:`Scene` (float64, exact).

    Raises:
        ValueError: an invalid scene (no goals, a goal without targets, bad quaternions).
    """
    goals = []
    for i, gm in enumerate(m.goals):
        if len(gm.target_poses) == 0:
            raise ValueError(f"Scene.goals[{i}].target_poses: expected at least 1 pose, got 0")
        targets = [[p.position.x, p.position.y, p.position.z] for p in gm.target_poses]
        quats = [[p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
                 for p in gm.target_poses]
        goals.append(Goal(position=[gm.position.x, gm.position.y, gm.position.z],
                          targets=targets, target_quats=quats))
    if m.has_obstacle:
        c = m.obstacle_center
        return Scene(goals=tuple(goals), obstacle_center=[c.x, c.y, c.z],
                     obstacle_radius=float(m.obstacle_radius))
    return Scene(goals=tuple(goals))


# --- results --------------------------------------------------------------------------------
def measures_msg(result: Mapping[str, Any]) -> sa_msg.Measures:
    """``Measures`` (names, raw values) from a result dict's ``measures``."""
    measures = result.get("measures", {})
    return sa_msg.Measures(names=list(measures), values=[float(v) for v in measures.values()])


def result_msg(result: Mapping[str, Any] | None, *, ok: bool, error: str = "", run_id: str = "",
               evaluation_id: int = 0, bag_path: str = "", worker_id: str = "",
               policy: str = "", sim: str = "", rate_hz: float = 0.0,
               stepping: Mapping[str, int] | None = None) -> sa_msg.EvaluationResult:
    """An ``EvaluationResult`` (the bag's last message; ``EvaluateScenario.Response.result``)
    from a result dict (keys :data:`RESULT_KEYS`; None when it failed). ``policy``, ``sim`` and
    ``rate_hz`` are the fallbacks for a failed evaluation (a result dict's own values win);
    ``stepping`` the episode's stepping record (``SteppingRecord`` fields), failed or not."""
    m = sa_msg.EvaluationResult()
    m.ok = bool(ok)
    m.error = str(error)
    m.run_id = str(run_id)
    m.evaluation_id = int(evaluation_id)
    m.bag_path = str(bag_path)
    m.worker_id = str(worker_id)
    m.policy, m.sim, m.rate_hz = str(policy), str(sim), float(rate_hz)
    if result is not None:
        m.assessment = float(result["assessment"])
        m.measures = measures_msg(result)
        m.reached = bool(result["reached"])
        m.collided = bool(result["collided"])
        m.ticks = int(result["ticks"])
        m.outcome = str(result.get("outcome", ""))
        m.final_belief = [float(v) for v in result["final_belief"]]
        m.wall_time = float(result.get("wall_time", 0.0))
        m.policy = str(result.get("policy", ""))
        m.sim = str(result.get("sim", ""))
        m.rate_hz = float(result.get("rate_hz", 0.0))
        m.advance_rule = str(result.get("advance_rule", ""))
    for key, value in dict(stepping or {}).items():
        setattr(m.stepping, key, int(value))
    return m


def result_dict_from_msg(m: Any) -> dict[str, Any]:
    """``EvaluationResult`` (or an ``EvaluateScenario.Response``: its ``result``) -> the result
    dict (:data:`RESULT_KEYS`, then ``bag_path`` and ``worker_id``)."""
    if hasattr(m, "result") and not hasattr(m, "measures"):
        m = m.result
    names = list(m.measures.names)
    values = [float(v) for v in m.measures.values]
    out: dict[str, Any] = {
        "assessment": float(m.assessment),
        "reached": bool(m.reached),
        "collided": bool(m.collided),
        "ticks": int(m.ticks),
        "outcome": str(m.outcome),
        "measures": dict(zip(names, values, strict=True)),
        "final_belief": [float(v) for v in m.final_belief],
        "rate_hz": float(m.rate_hz),
        "sim": str(m.sim),
        "advance_rule": str(m.advance_rule),
        "policy": str(m.policy),
        "wall_time": float(m.wall_time),
        "bag_path": str(m.bag_path),
        "worker_id": str(m.worker_id),
        "stepping": stepping_dict(m.stepping),
    }
    return out


def stepping_dict(m: Any) -> dict[str, int]:
    """``sa_qd_msgs/SteppingRecord`` -> ``{field: int}`` (field order of the message)."""
    return {k: int(getattr(m, k)) for k in m.get_fields_and_field_types()}
