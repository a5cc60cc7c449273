"""One evaluation: a scenario, an arm, a simulated human and an assistance policy.

:class:`Episode` is the stepper shared by the in-process loop (:func:`run_episode`) and the
ROS arm node: ``observe()`` gives what the arm publishes at a tick, ``advance(robot_twist)``
applies the assistance command for one control period and checks termination. The human
and the policy are called by whoever drives the stepper with the observation's float64
values, so an evaluation over ROS topics makes exactly the same calls in the same order.

Termination (reference thresholds): the end effector within ``REACH_DISTANCE`` and
``REACH_ANGLE`` of any target pose of the human's goal; a contact with the obstacle; or the
time limit (``TIME_LIMIT_S``, ``TIME_LIMIT_OBSTACLE_S`` with an obstacle).

Assessment: time to completion [s] = sim time of the tick at which the goal was reached;
the time limit when it was not reached (time-out or collision: the task was not completed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from sa_qd_assist.core import measures as measures_mod
from sa_qd_assist.core.quaternion import quat_angle_of_dot
from sa_qd_assist.core.scenario import Scenario, build_scene
from sa_qd_assist.core.scene import Scene
from sa_qd_assist.policies.registry import make_policy
from sa_qd_worker.sim.human_model import ADVANCE_RULES, DEFAULT_ADVANCE_RULE
from sa_qd_worker.sim.rationality import rationality
from sa_qd_worker.sim.robots import RobotSpec, resolve_robot
from sa_qd_worker.sim.sim_modes import SIM_MODES

#: Default control rate [Hz] (see docs/rate.md for the measurement that chose it).
DEFAULT_RATE_HZ: float = 40.0
#: Control rates a worker accepts [Hz] (inclusive); RunConfig checks the same limits.
RATE_LIMITS_HZ: tuple[float, float] = (1.0, 1000.0)
#: Episode time limits [s].
TIME_LIMIT_S: float = 10.0
TIME_LIMIT_OBSTACLE_S: float = 15.0
#: Goal reached: within this distance [m] and angle [rad] of a target pose of the goal.
REACH_DISTANCE: float = 0.01
REACH_ANGLE: float = math.pi / 48
#: A time-out whose final user command is below this speed [m/s] is classed as a stall.
STALL_USER_SPEED: float = 0.005
#: A time-out whose final command to the arm is below this speed [m/s] while the user still
#: pushes is a deadlock: the assistance cancels the user's command (belief right or wrong).
DEADLOCK_SPEED: float = 0.001

#: Without a belief (an external node that publishes none), a time-out counts as
#: timeout-wrong-goal when the end effector ends within this distance [m] of another goal's
#: grasp target and nearer to it than to every target of the user's goal.
WRONG_GOAL_DISTANCE: float = 0.05

#: Outcome classes of an episode (``EpisodeResult.outcome``):
#: reached; collision; timeout-wrong-goal (the belief ends on another goal; without a
#: belief, the end effector ends at another goal: :data:`WRONG_GOAL_DISTANCE`);
#: timeout-stall (the simulated user stopped commanding: an artefact of the user model,
#: not a finding); timeout-deadlock (the assistance cancels a user who still pushes);
#: timeout (still moving when time ran out).
OUTCOMES: tuple[str, ...] = ("reached", "collision", "timeout-wrong-goal", "timeout-stall",
                             "timeout-deadlock", "timeout")

#: Collision = the end effector's grasp point inside the obstacle sphere (the paper's
#: "the robot's end-effector has collided"; its potential field acts on that point too).
#: The whole-arm check would count the open JACO fingers, which reach 0.10 m sideways
#: and made every layout with the sphere on the straight path a collision.
COLLISION_EE_ONLY: bool = True


class Observation(NamedTuple):
    """What the arm publishes at one control tick (a named tuple: built once per tick).

    Attributes:
        tick: control tick index, from 0. t: sim time [s] = tick * dt.
        ee_pos: (3,) end-effector position [m], base frame. ee_quat: (4,) xyzw.
        q: (n,) joint angles [rad]. qd: (n,) joint velocities [rad/s] (JACO2 n = 6, Panda 7).
    """

    tick: int
    t: float
    ee_pos: np.ndarray
    ee_quat: np.ndarray
    q: np.ndarray
    qd: np.ndarray


@dataclass
class EpisodeResult:
    """The outcome of one episode (all plain values; ``to_dict`` is JSON-ready).

    ``measures`` are the raw values of :func:`scenario_measures`, not clipped: the run's
    behaviour space clips them into its own ranges
    (``sa_qd_master.search.spaces.BehaviourSpace.clip``).
    """

    assessment: float
    reached: bool
    collided: bool
    ticks: int
    outcome: str
    measures: dict[str, float]
    final_belief: list[float]
    rate_hz: float
    sim: str
    #: the simulated user's waypoint-advance rule that ran (``human_model.ADVANCE_RULES``)
    advance_rule: str = DEFAULT_ADVANCE_RULE
    trace: dict[str, list] | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        d = {
            "assessment": self.assessment,
            "reached": self.reached,
            "collided": self.collided,
            "ticks": self.ticks,
            "outcome": self.outcome,
            "measures": dict(self.measures),
            "final_belief": list(self.final_belief),
            "rate_hz": self.rate_hz,
            "sim": self.sim,
            "advance_rule": self.advance_rule,
        }
        return d


def scenario_measures(scenario: Scenario, scene: Scene, collided: bool, *,
                      advance_rule: str = DEFAULT_ADVANCE_RULE) -> dict[str, float]:
    """Every measure defined for ``scenario`` (unclipped): goal_distance (>= 2 goals),
    human_variation, rationality, collision, objects_x_distance (with an obstacle)."""
    out: dict[str, float] = {}
    if scenario.n_goals >= 2:
        out["goal_distance"] = measures_mod.goal_distance(scenario)
    out["human_variation"] = measures_mod.human_variation(scenario)
    out["rationality"] = rationality(scenario, scene, advance_rule=advance_rule)
    out["collision"] = measures_mod.collision(bool(collided))
    if scenario.obstacle is not None:
        out["objects_x_distance"] = measures_mod.objects_lateral_distance(scenario)
    return out


class Episode:
    """The stepper of one evaluation.

    Args:
        scenario: the scenario (paper frame).
        arm: a :class:`sa_qd_worker.sim.arm.JacoArm` (any robot); reset here for this scenario.
        rate_hz: control rate [Hz], > 0; dt = 1 / rate_hz.
        trace: keep a per-tick trace (positions, commands, beliefs).
        advance_rule: the simulated user's waypoint-advance rule, recorded in the result
            (the caller builds the user with it; :data:`human_model.ADVANCE_RULES`).
        scene: the base-frame scene; default ``build_scene(scenario)`` (an experiment may
            pass its own, e.g. the 3-D replica study's raised obstacle).
    """

    def __init__(self, scenario: Scenario, *, arm: Any, rate_hz: float = DEFAULT_RATE_HZ,
                 trace: bool = False, advance_rule: str = DEFAULT_ADVANCE_RULE, scene: Scene | None = None,
                 extra_measures: tuple[str, ...] = ()) -> None:
        bad = [m for m in extra_measures if m not in measures_mod.EPISODE_TRACE_MEASURES]
        if bad:
            raise ValueError(f"measures: {bad[0]!r} is not an episode-trace measure "
                             f"({', '.join(measures_mod.EPISODE_TRACE_MEASURES)})")
        if "min_obstacle_clearance" in extra_measures and scenario.obstacle is None:
            raise ValueError("measures: 'min_obstacle_clearance' needs a scenario with an obstacle")
        #: the trace measures this episode reports besides :func:`scenario_measures` (a study's)
        self.extra_measures = tuple(dict.fromkeys(extra_measures))
        if advance_rule not in ADVANCE_RULES:
            raise ValueError(f"advance_rule: expected one of {', '.join(ADVANCE_RULES)}, got {advance_rule!r}")
        self.advance_rule = advance_rule
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and 1.0 <= rate_hz <= 1000.0):
            raise ValueError(f"rate_hz: expected a number in [1, 1000] Hz, got {rate_hz!r}")
        self.scenario = scenario
        self.scene = build_scene(scenario) if scene is None else scene
        self.arm = arm
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.time_limit_s = TIME_LIMIT_OBSTACLE_S if scenario.obstacle is not None else TIME_LIMIT_S
        self.max_ticks = round(self.time_limit_s * self.rate_hz)
        self.tick = 0
        self.done = False
        self.reached = False
        self.collided = False
        self._belief: np.ndarray | None = None
        self._last_user: np.ndarray | None = None
        self._last_robot: np.ndarray | None = None
        self._goal = self.scene.goals[scenario.human_goal]
        #: the human goal's target positions as 3-tuples [m]
        self._targets: list[tuple[float, float, float]] = [tuple(t) for t in self._goal.targets.tolist()]
        self._trace: dict[str, list] | None = None
        if trace:
            self._trace = {k: [] for k in ("t", "ee_pos", "user_twist", "robot_twist", "belief")}
        arm.reset(self.scene)
        #: with extra measures: the end effector after every tick (and at the start) [m], base
        #: frame, and the belief and sim time of every tick that had one
        self._track: dict[str, list] | None = None
        if self.extra_measures:
            self._track = {"pos": [list(arm.ee_pose_floats()[0])], "belief": [], "t": []}
        self._check_reached()

    def observe(self) -> Observation:
        """The arm's state at the current tick."""
        pos, quat = self.arm.ee_pose()
        q, qd = self.arm.joint_state()
        return Observation(self.tick, self.tick * self.dt, pos, quat, q, qd)

    def _check_reached(self) -> None:
        # distance as numpy's norm(targets - pos, axis=1) sums it: ((dx^2 + dy^2) + dz^2)
        (px, py, pz), quat = self.arm.ee_pose_floats()
        for k, (tx, ty, tz) in enumerate(self._targets):
            dx, dy, dz = tx - px, ty - py, tz - pz
            if math.sqrt(dx * dx + dy * dy + dz * dz) <= REACH_DISTANCE and \
                    quat_angle_of_dot(np.array(quat), self._goal.target_quats[k]) <= REACH_ANGLE:
                self.reached = True
                self.done = True
                return

    def advance(self, robot_twist: np.ndarray, *, belief: np.ndarray | None = None,
                user_twist: np.ndarray | None = None) -> bool:
        """Apply ``robot_twist`` (6,) [m/s, rad/s] for one control period; returns ``done``.

        Args:
            belief: (n_goals,) the policy's belief at this tick (kept for the result).
            user_twist: (6,) the human's command at this tick (kept for stall detection).
        Raises:
            RuntimeError: called after the episode ended.
            ValueError: ``robot_twist`` not a finite (6,) array.
        """
        if self.done:
            raise RuntimeError("advance() called after the episode ended")
        twist = np.asarray(robot_twist, dtype=np.float64)
        if twist.shape != (6,) or not all(map(math.isfinite, twist.tolist())):
            raise ValueError(f"robot_twist: expected a finite (6,) array, got {twist!r}")
        if belief is not None:
            self._belief = np.array(belief, dtype=np.float64)
            if self._track is not None:
                self.note_belief(self._belief)
        if user_twist is not None:
            self._last_user = np.array(user_twist, dtype=np.float64)
        self._last_robot = twist
        if self._trace is not None:
            pos, _ = self.arm.ee_pose()
            self._trace["t"].append(self.tick * self.dt)
            self._trace["ee_pos"].append(pos.tolist())
            self._trace["user_twist"].append(None if user_twist is None else self._last_user.tolist())
            self._trace["robot_twist"].append(twist.tolist())
            self._trace["belief"].append(None if belief is None else self._belief.tolist())
        self.arm.step(twist, self.dt)
        return self._ticked()

    def advance_floats(self, robot_twist: list[float]) -> bool:
        """:meth:`advance` for a twist of 6 Python floats, recording nothing (the in-process
        loop records the last belief and commands once, :meth:`record_last`); no trace.

        Raises:
            RuntimeError: called after the episode ended.
            ValueError: ``robot_twist`` not finite.
        """
        if self.done:
            raise RuntimeError("advance() called after the episode ended")
        if not all(map(math.isfinite, robot_twist)):
            raise ValueError(f"robot_twist: expected a finite (6,) array, got {np.array(robot_twist)!r}")
        self.arm.step_floats(robot_twist, self.dt)
        return self._ticked()

    def note_belief(self, belief: Any) -> None:
        """Keep this tick's (n_goals,) belief for the belief measures (before ``advance*``)."""
        if self._track is not None:
            self._track["belief"].append([float(b) for b in belief])
            self._track["t"].append(self.tick * self.dt)

    def record_last(self, robot_twist: Any, belief: Any, user_twist: Any) -> None:
        """Keep what :meth:`advance` keeps of its last call: (6,), (n_goals,), (6,) values."""
        self._last_robot = np.array(robot_twist, dtype=np.float64)
        self._belief = np.array(belief, dtype=np.float64)
        self._last_user = np.array(user_twist, dtype=np.float64)

    def _ticked(self) -> bool:
        """After the arm moved one period: count the tick, check contact, reach and time."""
        self.tick += 1
        if self._track is not None:
            self._track["pos"].append(list(self.arm.ee_pose_floats()[0]))
        if self.arm.obstacle_contact(ee_only=COLLISION_EE_ONLY):
            self.collided = True
            self.done = True
        else:
            self._check_reached()
        if self.tick >= self.max_ticks:
            self.done = True
        return self.done

    def _outcome(self) -> str:
        if self.reached:
            return "reached"
        if self.collided:
            return "collision"
        if self._belief is not None and self.scenario.n_goals > 1 and \
                int(np.argmax(self._belief)) != self.scenario.human_goal:
            return "timeout-wrong-goal"
        if self._belief is None and self.scenario.n_goals > 1 and self._ends_at_other_goal():
            return "timeout-wrong-goal"
        if self._last_user is not None and float(np.linalg.norm(self._last_user[:3])) < STALL_USER_SPEED:
            return "timeout-stall"
        if self._last_robot is not None and float(np.linalg.norm(self._last_robot[:3])) < DEADLOCK_SPEED:
            return "timeout-deadlock"
        return "timeout"

    def _trace_measures(self) -> dict[str, float]:
        """The requested episode-trace measures (``core/measures.py``) of the tracked path and beliefs."""
        tr, out = self._track, {}
        assert tr is not None
        pos = np.asarray(tr["pos"], dtype=np.float64)
        n = self.scene.n_goals
        beliefs = np.asarray(tr["belief"], dtype=np.float64).reshape(-1, n)
        for name in self.extra_measures:
            if name == "min_obstacle_clearance":
                out[name] = measures_mod.min_obstacle_clearance(
                    pos, np.asarray(self.scene.obstacle_center).reshape(1, 3), [self.scene.obstacle_radius])
            elif name == "ee_path_length":
                out[name] = measures_mod.ee_path_length(pos)
            elif name == "belief_time":
                out[name] = measures_mod.belief_time(beliefs, tr["t"], self.scenario.human_goal,
                                                     never=self.time_limit_s)
            elif name == "goal_changes":
                out[name] = measures_mod.goal_changes(beliefs)
        return out

    def _ends_at_other_goal(self) -> bool:
        """The end effector is within :data:`WRONG_GOAL_DISTANCE` of a grasp target of a goal
        other than the user's, and nearer to it than to any target of the user's goal."""
        pos = np.asarray(self.arm.ee_pose_floats()[0], dtype=np.float64)
        dist = [float(np.min(np.linalg.norm(g.targets - pos, axis=1))) for g in self.scene.goals]
        nearest = int(np.argmin(dist))
        return nearest != self.scenario.human_goal and dist[nearest] <= WRONG_GOAL_DISTANCE

    def result(self) -> EpisodeResult:
        """The assessment and measures; call once ``done``."""
        if not self.done:
            raise RuntimeError("result() called before the episode ended")
        assessment = self.tick * self.dt if self.reached else self.time_limit_s
        measures = {n: float(v) for n, v in scenario_measures(self.scenario, self.scene, self.collided,
                                                                    advance_rule=self.advance_rule).items()}
        if self._track is not None:
            measures.update(self._trace_measures())
        if self._belief is None:
            belief = [1.0 / self.scene.n_goals] * self.scene.n_goals
        else:
            belief = self._belief.tolist()
        if self._trace is not None:
            pos, _ = self.arm.ee_pose()
            self._trace["final_ee_pos"] = [pos.tolist()]
        return EpisodeResult(
            assessment=float(assessment), reached=self.reached, collided=self.collided,
            ticks=self.tick, outcome=self._outcome(), measures=measures,
            final_belief=belief, rate_hz=self.rate_hz,
            sim=getattr(self.arm, "mode", "kinematic"), advance_rule=self.advance_rule,
            trace=self._trace,
        )


_ARMS: dict[tuple[str, RobotSpec], Any] = {}


def shared_arm(sim: str = "kinematic", robot: RobotSpec | str | None = None) -> Any:
    """One :class:`JacoArm` per simulation mode and robot per process (a PyBullet connection
    each); ``robot``: a spec or a name of :data:`~sa_qd_worker.sim.robots.ROBOTS` (default jaco2)."""
    if sim not in SIM_MODES:
        raise ValueError(f"sim: expected one of {', '.join(SIM_MODES)}, got {sim!r}")
    spec = resolve_robot(robot)
    if (sim, spec) not in _ARMS:
        from sa_qd_worker.sim.arm import JacoArm

        _ARMS[(sim, spec)] = JacoArm(mode=sim, robot=spec)
    return _ARMS[(sim, spec)]


def _loop_floats(ep: Episode, human: Any, policy: Any) -> None:
    """The loop of :func:`run_episode` on Python floats: the same calls as observe ->
    ``human.act`` -> ``policy.act`` -> ``advance``, through their float entries
    (``SimulatedHuman.command``, ``act_floats``, ``advance_floats``), without the (6,) arrays
    and checks in between; the last belief and commands are recorded once, at the end.
    ``act_floats`` is part of the policy interface (:class:`~sa_qd_assist.policies.base.PolicyBase`
    derives it from ``act`` for a policy that implements only that)."""
    from sa_qd_assist.policies.inputs import unit_quat

    arm, isfinite, dt = ep.arm, math.isfinite, ep.dt
    track = bool(ep.extra_measures)
    r = u = None
    while not ep.done:
        pos, quat = arm.ee_pose_floats()
        if not all(map(isfinite, pos + quat)):  # as SimulatedHuman.act / policy.act check
            raise ValueError(f"ee pose: expected finite values, got {pos} {quat}")
        u = human.command(pos[0], pos[1])
        r = policy.act_floats(pos, unit_quat(quat), u, dt)
        if track:
            ep.note_belief(policy.belief)
        ep.advance_floats(r)
    if r is not None:
        ep.record_last(r, policy.belief, u)


def run_episode(scenario: Scenario, policy_name: str, *, sim: str = "kinematic",
                rate_hz: float = DEFAULT_RATE_HZ, arm: Any = None, trace: bool = False,
                human: Any = None, advance_rule: str = DEFAULT_ADVANCE_RULE,
                robot: RobotSpec | str | None = None, scene: Scene | None = None,
                start: np.ndarray | None = None,
                extra_measures: tuple[str, ...] = (), user_noise: float = 0.0, user_seed: int = 0) -> EpisodeResult:
    """Run one episode in this process (the in-process transport).

    Args:
        scenario: the scenario. policy_name: see :data:`sa_qd_assist.policies.registry.POLICY_NAMES`.
        sim: 'kinematic' or 'dynamic' (ignored when ``arm`` is given).
        robot: a :class:`~sa_qd_worker.sim.robots.RobotSpec` or a robot name (default jaco2;
            ignored when ``arm`` is given).
        rate_hz: control rate [Hz]. arm: an existing arm to reuse. trace: keep a trace.
        human: an object with ``act(ee_pos) -> (6,)``; the simulated human by default.
        advance_rule: the simulated human's waypoint-advance rule (ignored when ``human``
            is given, except that it is recorded in the result).
        scene: the base-frame scene (default ``build_scene(scenario)``, see :class:`Episode`).
        start: (3,) [m, base frame] where the simulated human's path starts (default
            ``frame.start_position()``); ``arm`` must start there too
            (``JacoArm(start_position=start)``), so it is refused without one.
        extra_measures: episode-trace measures to report too (a study's; ``measures.EPISODE_TRACE_MEASURES``).
        user_noise, user_seed: the simulated user's per-tick noise std [m/s] and its seed (a
            stochastic study's; 0: the paper's deterministic user).
    Raises:
        ValueError: ``start`` without ``arm``, or a bad option.
    """
    from sa_qd_worker.sim.human_model import SimulatedHuman

    if start is not None and arm is None:
        raise ValueError("start: expected an arm built at that start (JacoArm(start_position=...)), got arm=None")
    policy = make_policy(policy_name)
    ep = Episode(scenario, arm=arm if arm is not None else shared_arm(sim, robot), rate_hz=rate_hz,
                 trace=trace, advance_rule=advance_rule, scene=scene, extra_measures=tuple(extra_measures))
    user = human if human is not None else SimulatedHuman(scenario, ep.scene, advance_rule=advance_rule, start=start,
                                                          noise_std=user_noise, seed=user_seed)
    policy.reset(ep.scene)
    if human is None and not trace and hasattr(ep.arm, "step_floats"):
        _loop_floats(ep, user, policy)
    else:
        while not ep.done:
            obs = ep.observe()
            u = user.act(obs.ee_pos)
            r = policy.act(obs.ee_pos, obs.ee_quat, u, ep.dt)
            ep.advance(r, belief=policy.belief, user_twist=u)
    res = ep.result()
    if trace and res.trace is not None and hasattr(user, "waypoints"):
        res.trace["waypoints"] = np.asarray(user.waypoints).tolist()
    return res


def evaluate_scenario(scenario_dict: dict[str, Any], options: dict[str, Any] | None = None) -> dict[str, Any]:
    """Picklable entry point for process pools: scenario dict + options -> result dict.

    Options: ``policy`` (default 'ho'), ``sim`` ('kinematic'), ``rate_hz`` (default rate),
    ``advance_rule`` (the simulated user's, default 'reference'; see
    :mod:`sa_qd_worker.sim.human_model`), ``robot`` (a name of
    :data:`~sa_qd_worker.sim.robots.ROBOTS`, default jaco2), ``measures`` (episode-trace
    measures to report too), ``stochastic`` (a noisy user, K repeats:
    :func:`sa_qd_worker.sim.stochastic.evaluate_repeated`).
    Raises:
        ScenarioError / ValueError: bad scenario or options.
    """
    opts = dict(options or {})
    unknown = set(opts) - {"policy", "sim", "rate_hz", "record", "advance_rule", "robot", "measures", "stochastic"}
    if unknown:
        raise ValueError(f"options: unknown key(s) {sorted(unknown)}; expected policy, sim, rate_hz, "
                         "advance_rule, robot, measures, stochastic")
    scenario = Scenario.from_dict(scenario_dict)
    rate = opts.get("rate_hz") or DEFAULT_RATE_HZ
    robot = resolve_robot(opts.get("robot") or None)

    def run_one(noise: float = 0.0, seed: int = 0) -> dict[str, Any]:
        return run_episode(scenario, opts.get("policy") or "ho", sim=opts.get("sim") or "kinematic",
                           rate_hz=float(rate), advance_rule=opts.get("advance_rule") or DEFAULT_ADVANCE_RULE,
                           robot=robot, extra_measures=tuple(opts.get("measures") or ()), user_noise=noise,
                           user_seed=seed).to_dict()

    if opts.get("stochastic"):
        from sa_qd_worker.sim.stochastic import evaluate_repeated

        return evaluate_repeated(opts["stochastic"], run_one)
    return run_one()
