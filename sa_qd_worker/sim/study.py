"""A study file: the scene, the simulated user, the measures and the assessment of a search.

(Over 500 lines on purpose: every key of the file, its bound and its one-line error in one
place; the parameter vector is :mod:`.study_params`.)

A study is a strict TOML file (the run config's schema machinery,
:mod:`sa_qd_assist.core.config_schema`): an unknown key, a wrong type or a value out of range
raises :class:`StudyError`, one line starting with the key (``goals[1].x: ...``). A
coordinate is *fixed* when it is a number and *searched* when it is ``[low, high]``; the
search's parameter vector is every searched coordinate, in file order (goals, obstacles,
then the user's disturbances), so it and its bounds follow from the file
(:mod:`sa_qd_worker.sim.study_params`). Layout (units: metres, seconds, Hz)::

    name = "distance-variation"      # [A-Za-z0-9._-], 1-64 characters
    description = "..."              # optional, <= 2000 characters
    policy = "ho"                    # a policy of sa_qd_assist.policies.registry, or "external"
    rate_hz = 40.0                   # optional: omitted = the worker's default
    time_limit_s = 10.0              # optional: omitted = 10 s, 15 s with an obstacle (today's)
    [robot]      name = "jaco2"      # optional; jaco2 | panda | iiwa
    [[goals]]    x = [0.0, 0.25]     # 1-6 goals; x, y, z each a number or [low, high]
                 y = [0.0, 0.2]
                 z = 0.0             # height of the object's base over the table, [0, 0.3]
                 shape = "bottle"    # bottle | box
                 size = [0.03, 0.2]  # [radius or half-width, height], optional (bottle: frame's)
    [[obstacles]] x = ..  y = ..  radius = ..   # 0-3 spheres; radius in (0, 0.1]
    [user]       goal = 0            # index of the user's goal
                 waypoints = 5       # = number of disturbances, 1-10
                 disturbances = [-0.05, 0.05]   # lateral shift of each waypoint, |.| <= 0.1
                 advance_rule = "reference-near"
                 gain = 10.0         # proportional gain of the command [1/s], (0, 100]
    [user.stochastic]                # optional
                 noise = 0.005       # per-tick std of the command [m/s], [0, 0.05]
                 repeats = 5         # K episodes per scenario, 1-20 (seeds from the evaluation's)
                 aggregate = "mean"  # mean | worst | quantile
                 quantile = 0.9      # with aggregate = "quantile", in [0, 1]
    [[measures]] name = "goal_distance"   # 1-4 archive axes from the measure library
                 range = [0.0, 0.32]      # optional (the library's); bins optional, 1-1000
    [assessment] name = "time"            # "time" or a measure of the library
                 direction = "minimise"   # minimise (find the worst performance) | maximise | match
                 target = 5.0             # with direction = "match"

:func:`load_study` reads a file (at most :data:`MAX_STUDY_BYTES`), :func:`study_from_dict` a
parsed table; :meth:`Study.canonical` is the resolved study (every default filled in) as a
plain dict and :meth:`Study.digest` its SHA-256, which a master sends with each request and a
worker started under a study checks. :meth:`Study.unsupported` lists what the file declares
that the episode cannot simulate yet (see docs/studies.md).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike
from typing import Any

from sa_qd_assist.core import frame, measures
from sa_qd_assist.core.config_schema import ConfigError, coerce
from sa_qd_assist.policies.registry import POLICY_NAMES
from sa_qd_worker.sim.human_model import ADVANCE_RULES, DEFAULT_ADVANCE_RULE, HUMAN_GAIN, N_INTERMEDIATE

__all__ = [
    "AGGREGATES",
    "DIRECTIONS",
    "MAX_STUDY_BYTES",
    "ROBOT_NAMES",
    "Coordinate",
    "GoalDecl",
    "ObstacleDecl",
    "Study",
    "StudyError",
    "load_study",
    "study_from_dict",
]

MAX_STUDY_BYTES = 64 * 1024
ROBOT_NAMES = ("jaco2", "panda", "iiwa")
SHAPES = ("bottle", "box")
AGGREGATES = ("mean", "worst", "quantile")
DIRECTIONS = ("minimise", "maximise", "match")
POLICIES = (*POLICY_NAMES, "external")
#: Bounds of a study (the issue's sizes): goals, obstacles, waypoints, archive axes, repeats.
N_GOALS = (1, 6)
N_OBSTACLES = (0, 3)
N_WAYPOINTS = (1, 10)
N_MEASURES = (1, 4)
N_REPEATS = (1, 20)
MAX_BINS = 1000
MAX_CELLS = 10**7
#: Where a coordinate may lie [m] (paper frame): goals on the table region, obstacles around it.
GOAL_BOUNDS = {"x": frame.X_RANGE, "y": frame.Y_RANGE, "z": (0.0, 0.3)}
OBSTACLE_BOUNDS = {"x": (-0.1, 0.35), "y": (-0.15, 0.3), "radius": (0.0, 0.1)}
DISTURBANCE_BOUND = 0.1
TIME_LIMIT_BOUNDS = (0.5, 120.0)
RATE_BOUNDS = (1.0, 1000.0)
#: Today's defaults (the paper's studies).
DEFAULT_TIME_LIMIT_S = 10.0
DEFAULT_TIME_LIMIT_OBSTACLE_S = 15.0
DEFAULT_DISTURBANCES = (-0.05, 0.05)
_NAME_RE = re.compile(r"^[A-Za-z0-9._-]{1,64}$")


class StudyError(ConfigError):
    """An invalid study file; the one-line message starts with the key."""


def _require(ok: bool, key: str, expected: str, value: Any) -> None:
    if not ok:
        raise StudyError(f"{key}: expected {expected}, got {value!r}")


def _table(data: Any, key: str, known: tuple[str, ...]) -> Mapping[str, Any]:
    _require(isinstance(data, Mapping), key, "a table", data)
    for k in data:
        if k not in known:
            raise StudyError(f"{key + '.' if key else ''}{k}: unknown key (known: {', '.join(known)})")
    return data


def _get(data: Mapping[str, Any], table: str, key: str, kind: str, default: Any) -> Any:
    full = f"{table}.{key}" if table else key
    if key not in data:
        return default
    try:
        return coerce(full, data[key], kind)
    except ConfigError as exc:
        raise StudyError(str(exc)) from None


def _finite(value: float, key: str) -> float:
    _require(math.isfinite(value), key, "a finite number", value)
    return value


@dataclass(frozen=True)
class Coordinate:
    """A fixed value or a searched range [m]: ``low == high`` and ``searched`` False when fixed."""

    low: float
    high: float
    searched: bool

    @classmethod
    def parse(cls, value: Any, key: str, bounds: tuple[float, float], *, lo_open: bool = False) -> Coordinate:
        lo_b, hi_b = bounds
        where = f"{'(' if lo_open else '['}{lo_b:g}, {hi_b:g}]"

        def number(v: Any, k: str) -> float:
            _require(not isinstance(v, bool) and isinstance(v, (int, float)), k,
                     f"a number in {where} or [low, high]", v)
            x = _finite(float(v), k)
            _require(lo_b < x <= hi_b if lo_open else lo_b <= x <= hi_b, k, f"a value in {where}", v)
            return x

        if isinstance(value, list):
            _require(len(value) == 2, key, "[low, high]", value)
            lo, hi = number(value[0], key), number(value[1], key)
            _require(lo < hi, key, "[low, high] with low < high", value)
            return cls(lo, hi, True)
        x = number(value, key)
        return cls(x, x, False)

    def to_canonical(self) -> float | list[float]:
        return [self.low, self.high] if self.searched else self.low


@dataclass(frozen=True)
class GoalDecl:
    """One goal object: position coordinates [m] (paper frame, z over the table), shape, size."""

    x: Coordinate
    y: Coordinate
    z: Coordinate
    shape: str
    size: tuple[float, float]


@dataclass(frozen=True)
class ObstacleDecl:
    """One sphere obstacle [m], paper frame (its centre at the grasp height, as today)."""

    x: Coordinate
    y: Coordinate
    radius: Coordinate


@dataclass(frozen=True)
class UserDecl:
    """The simulated user: goal index, waypoints, disturbance range, advance rule, gain, noise."""

    goal: int
    waypoints: int
    disturbances: Coordinate
    advance_rule: str
    gain: float
    noise: float
    repeats: int
    aggregate: str
    quantile: float

    @property
    def stochastic(self) -> bool:
        """Whether the user is noisy or repeated (then a scenario runs ``repeats`` episodes)."""
        return self.noise > 0.0 or self.repeats > 1


@dataclass(frozen=True)
class AssessmentDecl:
    """What a scenario is scored by, and which way the search pushes it."""

    name: str
    direction: str
    target: float | None


@dataclass(frozen=True)
class Study:
    """A resolved study (every default filled in); see the module doc for the fields."""

    name: str
    description: str
    policy: str
    rate_hz: float | None
    time_limit_s: float
    robot: str
    goals: tuple[GoalDecl, ...]
    obstacles: tuple[ObstacleDecl, ...]
    user: UserDecl
    measures: tuple[measures.MeasureSpec, ...]
    assessment: AssessmentDecl

    def canonical(self) -> dict[str, Any]:
        """The resolved study as a plain, JSON-ready dict (what :meth:`digest` hashes)."""
        return {
            "name": self.name, "description": self.description, "policy": self.policy,
            "rate_hz": self.rate_hz, "time_limit_s": self.time_limit_s, "robot": {"name": self.robot},
            "goals": [{"x": g.x.to_canonical(), "y": g.y.to_canonical(), "z": g.z.to_canonical(),
                       "shape": g.shape, "size": list(g.size)} for g in self.goals],
            "obstacles": [{"x": o.x.to_canonical(), "y": o.y.to_canonical(),
                           "radius": o.radius.to_canonical()} for o in self.obstacles],
            "user": {"goal": self.user.goal, "waypoints": self.user.waypoints,
                     "disturbances": self.user.disturbances.to_canonical(),
                     "advance_rule": self.user.advance_rule, "gain": self.user.gain,
                     "stochastic": {"noise": self.user.noise, "repeats": self.user.repeats,
                                    "aggregate": self.user.aggregate, "quantile": self.user.quantile}},
            "measures": [{"name": m.name, "range": [m.low, m.high], "bins": m.bins} for m in self.measures],
            "assessment": {"name": self.assessment.name, "direction": self.assessment.direction,
                           "target": self.assessment.target},
        }

    def canonical_json(self) -> str:
        """:meth:`canonical` as compact JSON with sorted keys (floats round-trip exactly)."""
        return json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))

    def digest(self) -> str:
        """SHA-256 (hex) of :meth:`canonical_json`: equal for two files that resolve alike."""
        return hashlib.sha256(self.canonical_json().encode()).hexdigest()

    @property
    def cells(self) -> int:
        """Archive cells: the product of the measures' bins."""
        return math.prod(m.bins for m in self.measures)

    def trace_measures(self) -> tuple[str, ...]:
        """The episode-trace measures the axes and the assessment need (sent to the workers)."""
        names = [m.name for m in self.measures] + [self.assessment.name]
        return tuple(dict.fromkeys(n for n in names if n in measures.EPISODE_TRACE_MEASURES))

    def assessment_range(self) -> tuple[float, float]:
        """``(low, high)`` of the assessment: [0, time limit] s for time, else the library's range."""
        if self.assessment.name == "time":
            return 0.0, self.time_limit_s
        spec = measures.MEASURE_SPECS[self.assessment.name]
        return spec.low, spec.high

    def objective(self, value: float) -> float:
        """The archive's objective (maximised) of an assessment ``value``, >= 0 inside the range.

        With ``(lo, hi)`` = :meth:`assessment_range` and ``v`` the value clipped into it:
        ``minimise`` (search for the worst performance) gives ``v - lo`` for an assessment
        where lower is better (time: the objective is the time itself, as the paper's) and
        ``hi - v`` where higher is better (:data:`HIGHER_IS_BETTER`: the smallest clearance
        scores highest); ``maximise`` the reverse; ``match`` gives ``(hi - lo) - |v - target|``.
        """
        lo, hi = self.assessment_range()
        v = min(max(float(value), lo), hi)
        direction = self.assessment.direction
        if direction == "match":
            return (hi - lo) - abs(v - float(self.assessment.target))  # type: ignore[arg-type]
        worst = direction == "minimise"
        lower_better = self.assessment.name not in HIGHER_IS_BETTER
        return v - lo if worst == lower_better else hi - v

    def stochastic_options(self, seed: int) -> dict[str, Any] | None:
        """The ``stochastic`` episode option of an evaluation with ``seed`` (None: a deterministic user)."""
        u = self.user
        if not u.stochastic:
            return None
        return {"noise": u.noise, "repeats": u.repeats, "aggregate": u.aggregate, "quantile": u.quantile,
                "seed": int(seed), "assessment": self.assessment.name,
                "higher_is_better": self.assessment.name in HIGHER_IS_BETTER}

    def unsupported(self, transport: str = "local") -> list[str]:
        """What this study declares that the episode cannot simulate yet, one line each
        naming the key (empty: the study runs); ``transport`` ``ros``: also what ROS workers
        cannot run yet. Checked by every command that runs it."""
        out = []
        if self.robot != "jaco2":
            out.append(f"robot.name: robot {self.robot!r} from a study is not wired to the episode yet "
                       "(sa-qd worker / evaluate --robot panda runs the Panda without a study)")
        if len(self.goals) > 3:
            out.append(f"goals: {len(self.goals)} goals; the episode simulates 1 to 3 today")
        for i, g in enumerate(self.goals):
            if g.z.searched or g.z.low != 0.0:
                out.append(f"goals[{i}].z: objects above the table are not simulated yet (z = 0 only)")
            if g.shape != "bottle" or g.size != _BOTTLE_SIZE:
                out.append(f"goals[{i}].shape: only the default bottle {list(_BOTTLE_SIZE)} is simulated yet")
        if len(self.obstacles) > 1:
            out.append(f"obstacles: {len(self.obstacles)} obstacles; the episode simulates at most 1 today")
        default_limit = DEFAULT_TIME_LIMIT_OBSTACLE_S if self.obstacles else DEFAULT_TIME_LIMIT_S
        if self.time_limit_s != default_limit:
            out.append(f"time_limit_s: {self.time_limit_s:g} s; the episode's limit is {default_limit:g} s "
                       f"({'with' if self.obstacles else 'without'} an obstacle) today")
        d = self.user.disturbances
        if max(abs(d.low), abs(d.high)) > DEFAULT_DISTURBANCES[1]:
            out.append(f"user.disturbances: beyond +-{DEFAULT_DISTURBANCES[1]:g} m is not simulated yet")
        if self.user.waypoints != N_INTERMEDIATE:
            out.append(f"user.waypoints: {self.user.waypoints}; the simulated user has {N_INTERMEDIATE} today")
        if self.user.gain != HUMAN_GAIN:
            out.append(f"user.gain: {self.user.gain:g}; only {HUMAN_GAIN:g} is simulated yet")
        if self.user.stochastic and transport == "ros":
            out.append("user.stochastic: a stochastic user runs in-process only yet (--transport local)")
        need = measures.MEASURE_NEEDS.get(self.assessment.name)
        if (need == "obstacle" and not self.obstacles) or (need == "goals>=2" and len(self.goals) < 2):
            out.append(f"assessment.name: {self.assessment.name!r} needs "
                       f"{'an obstacle' if need == 'obstacle' else 'at least 2 goals'}")
        return out

    def check_runnable(self, transport: str = "local") -> None:
        """Raise :class:`StudyError` with the first line of :meth:`unsupported`, if any."""
        problems = self.unsupported(transport)
        if problems:
            raise StudyError(problems[0])


_BOTTLE_SIZE = (frame.BOTTLE_RADIUS, frame.BOTTLE_HEIGHT)
#: Assessments where a higher value is a better performance (the others: lower is better).
HIGHER_IS_BETTER: tuple[str, ...] = ("min_obstacle_clearance",)
_TOP = ("name", "description", "policy", "rate_hz", "time_limit_s", "robot", "goals", "obstacles",
        "user", "measures", "assessment")


def _goal(data: Any, i: int) -> GoalDecl:
    key = f"goals[{i}]"
    d = _table(data, key, ("x", "y", "z", "shape", "size"))
    for k in ("x", "y"):
        if k not in d:
            raise StudyError(f"{key}.{k}: missing (a number or [low, high])")
    coords = {k: Coordinate.parse(d.get(k, 0.0), f"{key}.{k}", GOAL_BOUNDS[k]) for k in ("x", "y", "z")}
    shape = _get(d, key, "shape", "str", "bottle")
    _require(shape in SHAPES, f"{key}.shape", f"one of {list(SHAPES)}", shape)
    size = d.get("size", list(_BOTTLE_SIZE))
    _require(isinstance(size, list) and len(size) == 2
             and all(not isinstance(v, bool) and isinstance(v, (int, float)) for v in size)
             and 0.005 <= size[0] <= 0.1 and 0.01 <= size[1] <= 0.4,
             f"{key}.size", "[radius in [0.005, 0.1], height in [0.01, 0.4]] [m]", size)
    return GoalDecl(shape=shape, size=(float(size[0]), float(size[1])), **coords)


def _obstacle(data: Any, i: int) -> ObstacleDecl:
    key = f"obstacles[{i}]"
    d = _table(data, key, ("x", "y", "radius"))
    for k in ("x", "y", "radius"):
        if k not in d:
            raise StudyError(f"{key}.{k}: missing (a number or [low, high])")
    return ObstacleDecl(**{k: Coordinate.parse(d[k], f"{key}.{k}", OBSTACLE_BOUNDS[k], lo_open=k == "radius")
                           for k in ("x", "y", "radius")})


def _user(data: Any, n_goals: int) -> UserDecl:
    d = _table(data, "user", ("goal", "waypoints", "disturbances", "advance_rule", "gain", "stochastic"))
    goal = _get(d, "user", "goal", "int", 0)
    _require(0 <= goal < n_goals, "user.goal", f"an index in [0, {n_goals - 1}] (into the goals)", goal)
    waypoints = _get(d, "user", "waypoints", "int", N_INTERMEDIATE)
    _require(N_WAYPOINTS[0] <= waypoints <= N_WAYPOINTS[1], "user.waypoints",
             f"int in [{N_WAYPOINTS[0]}, {N_WAYPOINTS[1]}]", waypoints)
    dist = Coordinate.parse(d.get("disturbances", list(DEFAULT_DISTURBANCES)), "user.disturbances",
                            (-DISTURBANCE_BOUND, DISTURBANCE_BOUND))
    rule = _get(d, "user", "advance_rule", "str", DEFAULT_ADVANCE_RULE)
    _require(rule in ADVANCE_RULES, "user.advance_rule", f"one of {list(ADVANCE_RULES)}", rule)
    gain = _finite(_get(d, "user", "gain", "float", HUMAN_GAIN), "user.gain")
    _require(0.0 < gain <= 100.0, "user.gain", "float in (0, 100] [1/s]", gain)
    s = _table(d.get("stochastic", {}), "user.stochastic", ("noise", "repeats", "aggregate", "quantile"))
    noise = _finite(_get(s, "user.stochastic", "noise", "float", 0.0), "user.stochastic.noise")
    _require(0.0 <= noise <= 0.05, "user.stochastic.noise", "float in [0, 0.05] [m/s]", noise)
    repeats = _get(s, "user.stochastic", "repeats", "int", 1)
    _require(N_REPEATS[0] <= repeats <= N_REPEATS[1], "user.stochastic.repeats",
             f"int in [{N_REPEATS[0]}, {N_REPEATS[1]}]", repeats)
    aggregate = _get(s, "user.stochastic", "aggregate", "str", "mean")
    _require(aggregate in AGGREGATES, "user.stochastic.aggregate", f"one of {list(AGGREGATES)}", aggregate)
    q = _finite(_get(s, "user.stochastic", "quantile", "float", 0.5), "user.stochastic.quantile")
    _require(0.0 <= q <= 1.0, "user.stochastic.quantile", "float in [0, 1]", q)
    if "quantile" in s and aggregate != "quantile":
        raise StudyError(f"user.stochastic.quantile: given, but aggregate is {aggregate!r} (not 'quantile')")
    return UserDecl(goal=goal, waypoints=waypoints, disturbances=dist, advance_rule=rule, gain=gain,
                    noise=noise, repeats=repeats, aggregate=aggregate, quantile=q)


def _measure(data: Any, i: int) -> measures.MeasureSpec:
    key = f"measures[{i}]"
    d = _table(data, key, ("name", "range", "bins"))
    name = _get(d, key, "name", "str", None)
    _require(name in measures.MEASURE_SPECS, f"{key}.name", f"one of {sorted(measures.MEASURE_SPECS)}", name)
    spec = measures.MEASURE_SPECS[name]
    rng = d.get("range", [spec.low, spec.high])
    _require(isinstance(rng, list) and len(rng) == 2
             and all(not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) for v in rng)
             and rng[0] < rng[1], f"{key}.range", "[low, high], finite, low < high", rng)
    bins = _get(d, key, "bins", "int", spec.bins)
    _require(1 <= bins <= MAX_BINS, f"{key}.bins", f"int in [1, {MAX_BINS}]", bins)
    return measures.MeasureSpec(name, float(rng[0]), float(rng[1]), bins)


def _assessment(data: Any) -> AssessmentDecl:
    d = _table(data, "assessment", ("name", "direction", "target"))
    name = _get(d, "assessment", "name", "str", "time")
    known = ("time", *sorted(measures.MEASURE_SPECS))
    _require(name in known, "assessment.name", f"one of {list(known)}", name)
    direction = _get(d, "assessment", "direction", "str", "minimise")
    _require(direction in DIRECTIONS, "assessment.direction", f"one of {list(DIRECTIONS)}", direction)
    target = _get(d, "assessment", "target", "float?", None)
    if direction == "match":
        _require(target is not None and math.isfinite(target), "assessment.target",
                 "a finite number (direction = 'match')", target)
    elif target is not None:
        raise StudyError(f"assessment.target: given, but direction is {direction!r} (not 'match')")
    return AssessmentDecl(name=name, direction=direction, target=target)


def _array(data: Mapping[str, Any], key: str, bounds: tuple[int, int]) -> list[Any]:
    value = data.get(key, [])
    _require(isinstance(value, list), key, f"an array of tables ([[{key}]])", value)
    _require(bounds[0] <= len(value) <= bounds[1], key, f"{bounds[0]} to {bounds[1]} [[{key}]] tables",
             f"{len(value)} tables")
    return value


def study_from_dict(data: Mapping[str, Any]) -> Study:
    """Validate a parsed study table and resolve its defaults.

    Raises:
        StudyError: the first problem, one line starting with the key.
    """
    d = _table(data, "", _TOP)
    if "name" not in d:
        raise StudyError("name: missing (the study's name, [A-Za-z0-9._-], 1-64 characters)")
    name = _get(d, "", "name", "str", None)
    _require(bool(_NAME_RE.match(name)), "name", "1-64 characters of [A-Za-z0-9._-]", name)
    description = _get(d, "", "description", "str", "")
    _require(len(description) <= 2000, "description", "at most 2000 characters", f"{len(description)} characters")
    policy = _get(d, "", "policy", "str", "ho")
    _require(policy in POLICIES, "policy", f"one of {list(POLICIES)}", policy)
    rate = _get(d, "", "rate_hz", "float?", None)
    _require(rate is None or (math.isfinite(rate) and RATE_BOUNDS[0] <= rate <= RATE_BOUNDS[1]), "rate_hz",
             f"a rate in [{RATE_BOUNDS[0]:g}, {RATE_BOUNDS[1]:g}] Hz or omitted", rate)
    robot = _get(_table(d.get("robot", {}), "robot", ("name",)), "robot", "name", "str", "jaco2")
    _require(robot in ROBOT_NAMES, "robot.name", f"one of {list(ROBOT_NAMES)}", robot)
    if "goals" not in d:
        raise StudyError("goals: missing (1 to 6 [[goals]] tables)")
    goals = tuple(_goal(g, i) for i, g in enumerate(_array(d, "goals", N_GOALS)))
    obstacles = tuple(_obstacle(o, i) for i, o in enumerate(_array(d, "obstacles", N_OBSTACLES)))
    default_limit = DEFAULT_TIME_LIMIT_OBSTACLE_S if obstacles else DEFAULT_TIME_LIMIT_S
    limit = _finite(_get(d, "", "time_limit_s", "float", default_limit), "time_limit_s")
    _require(TIME_LIMIT_BOUNDS[0] <= limit <= TIME_LIMIT_BOUNDS[1], "time_limit_s",
             f"float in [{TIME_LIMIT_BOUNDS[0]:g}, {TIME_LIMIT_BOUNDS[1]:g}] [s]", limit)
    user = _user(d.get("user", {}), len(goals))
    if "measures" not in d:
        raise StudyError("measures: missing (1 to 4 [[measures]] tables, the archive's axes)")
    specs = tuple(_measure(m, i) for i, m in enumerate(_array(d, "measures", N_MEASURES)))
    names = [m.name for m in specs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise StudyError(f"measures: {dup[0]!r} given twice (each axis once)")
    cells = math.prod(m.bins for m in specs)
    _require(cells <= MAX_CELLS, "measures", f"at most {MAX_CELLS:.0e} archive cells (product of bins)", cells)
    for m in specs:
        need = measures.MEASURE_NEEDS.get(m.name)
        if need == "goals>=2" and len(goals) < 2:
            raise StudyError(f"measures: {m.name!r} needs at least 2 goals")
        if need == "obstacle" and not obstacles:
            raise StudyError(f"measures: {m.name!r} needs an obstacle")
    assessment = _assessment(d.get("assessment", {}))
    return Study(name=name, description=description, policy=policy, rate_hz=rate, time_limit_s=limit,
                 robot=robot, goals=goals, obstacles=obstacles, user=user, measures=specs,
                 assessment=assessment)


def parse_study(text: str, *, source: str = "study") -> Study:
    """A study from TOML text (at most :data:`MAX_STUDY_BYTES`).

    Raises:
        StudyError: too large, invalid TOML, or an invalid study.
    """
    if len(text.encode()) > MAX_STUDY_BYTES:
        raise StudyError(f"{source}: larger than {MAX_STUDY_BYTES} bytes")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{source}: invalid TOML: {exc}") from None
    return study_from_dict(data)


def load_study(path: str | PathLike[str]) -> Study:
    """Read and resolve a study file.

    Raises:
        StudyError: unreadable, too large, invalid TOML or an invalid study; the message is
            ``<path>: <key>: <problem>``.
    """
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_STUDY_BYTES + 1)
    except OSError as exc:
        raise StudyError(f"{path}: cannot read study file: {exc.strerror or exc}") from None
    try:
        text = raw.decode()
    except UnicodeDecodeError:
        raise StudyError(f"{path}: not UTF-8 text") from None
    try:
        return parse_study(text, source=str(path))
    except StudyError as exc:
        msg = str(exc)
        raise StudyError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None
