"""Behaviour spaces: measures, grid resolution and the scenario parameter encoding.

A :class:`BehaviourSpace` couples the archive's measure axes (names matching the
worker's measure names, ranges, bins) with a :class:`ParamEncoding` that maps a flat
search vector ``params (dim,)`` to a ``sa_qd_assist.core.scenario.Scenario``. Which measures
a space has is chosen here; their default range and bins are the one table,
``sa_qd_assist.core.measures.MEASURE_SPECS``, and the parameter bounds are the scenario
ranges of ``sa_qd_assist.core.scenario``. The worker reports raw measures;
:meth:`BehaviourSpace.clip` puts them into the run's ranges.

Spaces (paper, Sec. "Behavioral Characteristics" and the obstacle experiment):

- ``distance-rationality``: goal_distance [0, 0.32] m x 25 bins, rationality [0, 1000]
  x 101 bins; 2 or 3 goals.
- ``distance-variation``: goal_distance [0, 0.32] m x 25 bins, human_variation
  [0, 0.112] m x 100 bins; 2 or 3 goals.
- ``obstacle``: objects_x_distance [0, 0.2] m x 10 bins, human_variation [0, 0.112] m
  x 100 bins, collision [0, 1] x 2 bins; 1 goal and a sphere obstacle.

Goal encoding (``distance-*``): ``params = (g1x, g1y, ..., gnx, gny, d1, ..., d5)`` in the
paper frame [m]; the human's goal is always goal 0 (the goals are exchangeable, so
fixing the index loses nothing). Bounds: x in [0, 0.25], y in [0, 0.2], d in
[-0.05, 0.05].

Obstacle encoding: ``params = (g_x, o_x, d1, ..., d5)``; the goal's y, the obstacle's y
(between the robot and the goal) and its radius are fixed options of the space.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sa_qd_assist.core.measures import MEASURE_SPECS, MeasureSpec, clip_measures
from sa_qd_assist.core.scenario import (
    DISTURBANCE_RANGE,
    GOAL_X_RANGE,
    GOAL_Y_RANGE,
    N_DISTURBANCES,
    Obstacle,
    Scenario,
)

__all__ = [
    "DISTURBANCE_RANGE",
    "GOAL_X_RANGE",
    "GOAL_Y_RANGE",
    "N_DISTURBANCES",
    "SPACE_NAMES",
    "BehaviourSpace",
    "GoalsEncoding",
    "MeasureSpec",
    "ObstacleEncoding",
    "ParamEncoding",
    "allowed_goals",
    "default_goals",
    "default_measures",
    "make_space",
]

#: The obstacle study's geometry (paper frame [m]), after the authors' ``BC_obstacle_new.tml``:
#: sphere radius 0.07 (with the policies' and the user's 2 cm padding), its centre 12 cm in
#: front of the start and 12 cm before the grasp target (the target is 6 cm in front of the
#: goal object), as the reference's 3-D distances (start 0.12 from the centre, the target
#: 0.12); here start, centre and targets share one height, so the study is planar.
OBSTACLE_GOAL_Y: float = 0.15
OBSTACLE_Y: float = -0.03
OBSTACLE_RADIUS: float = 0.07

SPACE_NAMES = ("distance-rationality", "distance-variation", "obstacle")

#: Most archive cells a space may have (pyribs allocates every cell up front).
MAX_CELLS = 10**7

# Measure axes of each space, in axis order; their default (low, high, bins) are the
# one table's, sa_qd_assist.core.measures.MEASURE_SPECS.
_SPACE_MEASURES: dict[str, tuple[str, ...]] = {
    "distance-rationality": ("goal_distance", "rationality"),
    "distance-variation": ("goal_distance", "human_variation"),
    "obstacle": ("objects_x_distance", "human_variation", "collision"),
}
_ALLOWED_GOALS = {
    "distance-rationality": (2, 3),
    "distance-variation": (2, 3),
    "obstacle": (1,),
}


def allowed_goals(space: str) -> tuple[int, ...]:
    """Numbers of goals a space supports.

    Raises:
        ValueError: Unknown space name.
    """
    _check_space_name(space)
    return _ALLOWED_GOALS[space]


def default_goals(space: str) -> int:
    """Default number of goals of a space (2 for ``distance-*``, 1 for ``obstacle``)."""
    return allowed_goals(space)[0]


def default_measures(space: str) -> tuple[MeasureSpec, ...]:
    """The paper's measure axes of a space (entries of :data:`MEASURE_SPECS`)."""
    _check_space_name(space)
    return tuple(MEASURE_SPECS[n] for n in _SPACE_MEASURES[space])


def _check_space_name(space: str) -> None:
    if space not in SPACE_NAMES:
        raise ValueError(f"space: expected one of {', '.join(SPACE_NAMES)}, got {space!r}")


class ParamEncoding:
    """Maps a flat parameter vector to a scenario, with box bounds.

    Attributes:
        names: (dim,) parameter names, e.g. ``("g1x", "g1y", ..., "d5")``.
        lower, upper: (dim,) box bounds [m].
        env_mask: (dim,) bool, True for environment parameters (goal / obstacle
            coordinates, the paper's phi), False for human disturbances (theta).
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    env_mask: np.ndarray

    @property
    def dim(self) -> int:
        """Number of search parameters."""
        return len(self.names)

    @property
    def bounds(self) -> np.ndarray:
        """(dim, 2) array of [low, high] per parameter [m]."""
        return np.stack([self.lower, self.upper], axis=1)

    def per_kind(self, env_value: float, disturbance_value: float) -> np.ndarray:
        """(dim,) array holding ``env_value`` on environment and ``disturbance_value``
        on disturbance coordinates (used for mutation sigmas and CMA stds)."""
        return np.where(self.env_mask, float(env_value), float(disturbance_value))

    def in_bounds(self, params: np.ndarray) -> bool:
        """Whether ``params (dim,)`` lies inside the (closed) box."""
        params = np.asarray(params, dtype=float)
        return bool(np.all((params >= self.lower) & (params <= self.upper)))

    def check(self, params: np.ndarray) -> np.ndarray:
        """Validate shape and bounds, return ``params`` as a float (dim,) array.

        Raises:
            ValueError: Wrong shape, non-finite value or a value outside the bounds.
        """
        params = np.asarray(params, dtype=float)
        if params.shape != (self.dim,):
            raise ValueError(f"params: expected shape ({self.dim},), got {params.shape}")
        if not np.all(np.isfinite(params)):
            raise ValueError(f"params: expected finite values, got {params.tolist()}")
        bad = np.flatnonzero((params < self.lower) | (params > self.upper))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"params[{i}] ({self.names[i]}): {params[i]} outside "
                f"[{self.lower[i]}, {self.upper[i]}]"
            )
        return params

    def to_scenario(self, params: np.ndarray) -> Scenario:  # pragma: no cover - abstract
        """Build the ``Scenario`` of ``params (dim,)``."""
        raise NotImplementedError

    def to_scenario_dict(self, params: np.ndarray) -> dict[str, Any]:
        """``to_scenario(params).to_dict()``."""
        return self.to_scenario(params).to_dict()


class GoalsEncoding(ParamEncoding):
    """``params = (g1x, g1y, ..., gnx, gny, d1..d5)``; the human's goal is goal 0.

    Args:
        n_goals: Number of goals (>= 1).
    """

    def __init__(self, *, n_goals: int) -> None:
        if isinstance(n_goals, bool) or not isinstance(n_goals, (int, np.integer)) or n_goals < 1:
            raise ValueError(f"n_goals: expected an integer >= 1, got {n_goals!r}")
        self.n_goals = int(n_goals)
        names: list[str] = []
        lower: list[float] = []
        upper: list[float] = []
        for i in range(1, self.n_goals + 1):
            names += [f"g{i}x", f"g{i}y"]
            lower += [GOAL_X_RANGE[0], GOAL_Y_RANGE[0]]
            upper += [GOAL_X_RANGE[1], GOAL_Y_RANGE[1]]
        names += [f"d{i}" for i in range(1, N_DISTURBANCES + 1)]
        lower += [DISTURBANCE_RANGE[0]] * N_DISTURBANCES
        upper += [DISTURBANCE_RANGE[1]] * N_DISTURBANCES
        self.names = tuple(names)
        self.lower = np.array(lower)
        self.upper = np.array(upper)
        self.env_mask = np.arange(len(names)) < 2 * self.n_goals

    def to_scenario(self, params: np.ndarray) -> Scenario:
        p = self.check(params)
        goals = tuple((float(p[2 * i]), float(p[2 * i + 1])) for i in range(self.n_goals))
        dist = tuple(float(d) for d in p[2 * self.n_goals :])
        return Scenario(goals=goals, human_goal=0, disturbances=dist, obstacle=None)

    def __repr__(self) -> str:
        return f"GoalsEncoding(n_goals={self.n_goals})"


class ObstacleEncoding(ParamEncoding):
    """``params = (g_x, o_x, d1..d5)``: one goal and a sphere obstacle at fixed depths.

    Args:
        goal_y: Depth of the goal [m] (within the goal y range).
        obstacle_y: Depth of the obstacle centre [m]; below ``goal_y`` so the obstacle
            is between the robot and the goal.
        obstacle_radius: Sphere radius [m], in (0, 0.1].
    """

    def __init__(self, *, goal_y: float = OBSTACLE_GOAL_Y, obstacle_y: float = OBSTACLE_Y,
                 obstacle_radius: float = OBSTACLE_RADIUS) -> None:
        if not GOAL_Y_RANGE[0] <= goal_y <= GOAL_Y_RANGE[1]:
            raise ValueError(f"goal_y: expected a value in {list(GOAL_Y_RANGE)}, got {goal_y}")
        if not (np.isfinite(obstacle_y) and obstacle_y < goal_y):
            raise ValueError(
                f"obstacle_y: expected a value below goal_y={goal_y} (obstacle between "
                f"robot and goal), got {obstacle_y}"
            )
        if not 0.0 < obstacle_radius <= 0.1:
            raise ValueError(f"obstacle_radius: expected a value in (0, 0.1], got {obstacle_radius}")
        self.goal_y = float(goal_y)
        self.obstacle_y = float(obstacle_y)
        self.obstacle_radius = float(obstacle_radius)
        self.names = ("g_x", "o_x", *(f"d{i}" for i in range(1, N_DISTURBANCES + 1)))
        self.lower = np.array([GOAL_X_RANGE[0]] * 2 + [DISTURBANCE_RANGE[0]] * N_DISTURBANCES)
        self.upper = np.array([GOAL_X_RANGE[1]] * 2 + [DISTURBANCE_RANGE[1]] * N_DISTURBANCES)
        self.env_mask = np.arange(len(self.names)) < 2
        self.n_goals = 1

    def to_scenario(self, params: np.ndarray) -> Scenario:
        p = self.check(params)
        return Scenario(
            goals=((float(p[0]), self.goal_y),),
            human_goal=0,
            disturbances=tuple(float(d) for d in p[2:]),
            obstacle=Obstacle(x=float(p[1]), y=self.obstacle_y, radius=self.obstacle_radius),
        )

    def __repr__(self) -> str:
        return (
            f"ObstacleEncoding(goal_y={self.goal_y}, obstacle_y={self.obstacle_y}, "
            f"obstacle_radius={self.obstacle_radius})"
        )


@dataclass(frozen=True)
class BehaviourSpace:
    """A named behaviour space: archive axes plus the parameter encoding."""

    name: str
    measures: tuple[MeasureSpec, ...]
    n_goals: int
    encoding: ParamEncoding = field(repr=True, compare=False)
    #: the assessment: "time" (the episode's time to completion, the paper's), or a measure's name
    assessment: str = "time"
    #: assessment value -> archive objective (maximised); None: the value itself (the paper's)
    objective_of: Any = field(default=None, repr=False, compare=False)

    def assessment_value(self, time_s: float, measures: Mapping[str, float]) -> float:
        """The assessment of an evaluation: its time [s], or its raw value of :attr:`assessment`."""
        return float(time_s) if self.assessment == "time" else float(measures[self.assessment])

    def objective(self, value: float) -> float:
        """The archive's objective of an assessment value (identity unless a study says otherwise)."""
        return float(value) if self.objective_of is None else float(self.objective_of(value))

    @property
    def measure_names(self) -> tuple[str, ...]:
        """Measure names in archive axis order."""
        return tuple(m.name for m in self.measures)

    @property
    def ranges(self) -> list[tuple[float, float]]:
        """[(low, high), ...] per axis, as pyribs' ``GridArchive(ranges=...)``."""
        return [(m.low, m.high) for m in self.measures]

    @property
    def dims(self) -> list[int]:
        """Bins per axis, as pyribs' ``GridArchive(dims=...)``."""
        return [m.bins for m in self.measures]

    @property
    def cells(self) -> int:
        """Total number of archive cells."""
        return int(np.prod(self.dims))

    @property
    def solution_dim(self) -> int:
        """Dimension of the parameter vector."""
        return self.encoding.dim

    def measures_array(self, measures: Mapping[str, float]) -> np.ndarray:
        """(measure_dim,) array in axis order from a ``{name: value}`` mapping.

        Raises:
            ValueError: A measure of this space is missing or not finite.
        """
        missing = [n for n in self.measure_names if n not in measures]
        if missing:
            raise ValueError(
                f"measures: expected keys {list(self.measure_names)}, missing {missing} "
                f"(got {sorted(measures)})"
            )
        arr = np.array([float(measures[n]) for n in self.measure_names])
        if not np.all(np.isfinite(arr)):
            got = dict(zip(self.measure_names, arr.tolist(), strict=True))
            raise ValueError(f"measures: expected finite values, got {got}")
        return arr

    def clip(self, measures: Mapping[str, float]) -> tuple[dict[str, float], list[str]]:
        """Clip an evaluation's raw measures into the archive's ranges.

        Each of this space's axis measures is clipped into the axis range (the run's
        ``[measures.*]`` overrides included); every other measure of the one table
        (:data:`~sa_qd_assist.core.measures.MEASURE_SPECS`) into the table's default range; a
        name the table does not know passes unchanged. Values in range come back unchanged
        (as float).

        Args:
            measures: ``{name: raw value}``, e.g. an episode result's ``measures``.
        Returns:
            ``(values, clipped)``: ``{name: float}`` with every key of ``measures``, in its
            order, and the names (axis or not) whose value had to be clipped, in that order.
        Raises:
            ValueError: a NaN value of a known measure.
        """
        axes = {m.name: m for m in self.measures}
        names = list(measures)
        known = [n for n in names if n in axes or n in MEASURE_SPECS]
        specs = [axes.get(n) or MEASURE_SPECS[n] for n in known]
        values, clipped = clip_measures([measures[n] for n in known], specs)
        out = {n: float(measures[n]) for n in names}
        out.update({n: float(v) for n, v in zip(known, values, strict=True)})
        return out, clipped

    def to_scenario(self, params: np.ndarray) -> Scenario:
        """``encoding.to_scenario(params)``."""
        return self.encoding.to_scenario(params)


def make_space(
    name: str,
    *,
    goals: int | None = None,
    ranges: Mapping[str, tuple[float, float]] | None = None,
    bins: Mapping[str, int] | None = None,
    goal_y: float = OBSTACLE_GOAL_Y,
    obstacle_y: float = OBSTACLE_Y,
    obstacle_radius: float = OBSTACLE_RADIUS,
) -> BehaviourSpace:
    """Build a behaviour space by name.

    Args:
        name: One of :data:`SPACE_NAMES`.
        goals: Number of goals (2 or 3 for ``distance-*``, 1 for ``obstacle``); None for
            the space's default.
        ranges: Optional ``{measure: (low, high)}`` overrides.
        bins: Optional ``{measure: bins}`` overrides.
        goal_y, obstacle_y, obstacle_radius: Obstacle space geometry [m].

    Raises:
        ValueError: Unknown space, unsupported goals count, override of a measure that
            is not in the space, or an invalid range / bin count.
    """
    _check_space_name(name)
    n_goals = default_goals(name) if goals is None else goals
    if n_goals not in _ALLOWED_GOALS[name]:
        raise ValueError(
            f"goals: expected one of {list(_ALLOWED_GOALS[name])} for space {name!r}, got {goals!r}"
        )
    ranges = dict(ranges or {})
    bins = dict(bins or {})
    names = _SPACE_MEASURES[name]
    for key in list(ranges) + list(bins):
        if key not in names:
            raise ValueError(f"measures.{key}: not a measure of space {name!r} (measures: {', '.join(names)})")
    measures = []
    for m_name in names:
        default = MEASURE_SPECS[m_name]
        lo, hi, b = default.low, default.high, default.bins
        if m_name in ranges:
            r = ranges[m_name]
            if len(r) != 2:
                raise ValueError(f"measures.{m_name}.range: expected [low, high], got {r!r}")
            lo, hi = float(r[0]), float(r[1])
        b = bins.get(m_name, b)
        measures.append(MeasureSpec(m_name, lo, hi, b))
    cells = math.prod(m.bins for m in measures)
    if cells > MAX_CELLS:
        raise ValueError(f"measures.*.bins: {' x '.join(str(m.bins) for m in measures)} = {cells} archive cells "
                         f"(at most {MAX_CELLS:.0e}; lower some measures.<name>.bins)")
    if name == "obstacle":
        encoding: ParamEncoding = ObstacleEncoding(
            goal_y=goal_y, obstacle_y=obstacle_y, obstacle_radius=obstacle_radius
        )
    else:
        encoding = GoalsEncoding(n_goals=n_goals)
    return BehaviourSpace(name=name, measures=tuple(measures), n_goals=n_goals, encoding=encoding)
