"""Measures (behavioural characteristics) of a scenario and their archive ranges.

Paper frame, metres. The rationality measure (BC3) lives in :mod:`sa_qd_worker.sim.rationality`.

==========================  ==============  =====  =========================================
name                        range           bins   definition
==========================  ==============  =====  =========================================
goal_distance (BC1)         [0, 0.32]       25     ``|g_H - g_N|``, g_N the nearest other goal
human_variation (BC2)       [0, 0.112]      100    ``sqrt(sum_i d_i^2)`` (max sqrt(5) * 0.05)
rationality (BC3)           [0, 1000]       101    MAP beta; grid 0, 10, ..., 1000
objects_x_distance          [0, 0.2]        10     ``|g_H.x - obstacle.x|`` (obstacle study)
collision                   [0, 1]          2      1 if the end effector hit the obstacle
min_obstacle_clearance      [0, 0.3]        30     least distance of the end effector to an
                                                   obstacle's surface over the episode [m]
ee_path_length              [0, 1]          50     length of the end effector's path [m]
belief_time                 [0, 15]         30     time until the belief on the user's goal
                                                   first exceeds 0.5 [s] (never: time limit)
goal_changes                [0, 30]         30     changes of the most probable goal
==========================  ==============  =====  =========================================

The last four are functions of the episode's per-tick trace (:data:`EPISODE_TRACE_MEASURES`);
a study picks any of them by name (``sa_qd_worker.sim.study``), the paper's spaces use the
first five. :data:`MEASURE_NEEDS` says which need two goals or an obstacle.

``objects_x_distance`` is computed by :func:`objects_lateral_distance` (the measure name is
the one the search spaces and the episode use). The paper gives no range for it; the
authors' ``BC_obstacle_new.tml`` uses [0, 0.2] in 10 bins (2 cm), which we follow, so the
paper's coverage (of all 10 x 100 x 2 = 2,000 cells, 1,000 per collision layer) compares. Larger gaps (the
obstacle's x reaches [-0.1, 0.35]) go to the last cell when the run's space clips them.

With 101 uniform bins over [0, 1000] each rationality grid value 10 k falls in bin k
(``floor(10 k * 101 / 1000) = k`` for k <= 99, and 1000 sits on the upper edge).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sa_qd_assist.core.scenario import Scenario

__all__ = [
    "EPISODE_TRACE_MEASURES",
    "MEASURE_NEEDS",
    "MEASURE_SPECS",
    "MeasureSpec",
    "belief_time",
    "clip_measures",
    "collision",
    "ee_path_length",
    "goal_changes",
    "goal_distance",
    "human_variation",
    "measure_specs",
    "min_obstacle_clearance",
    "objects_lateral_distance",
]


@dataclass(frozen=True)
class MeasureSpec:
    """Archive range and resolution of one measure (one archive axis).

    The one table of defaults is :data:`MEASURE_SPECS`; a run's behaviour space
    (``sa_qd_master.search.spaces``) builds its axes from it, with the run's overrides.

    Attributes:
        name (str): measure name.
        low (float), high (float): inclusive range, finite, low < high.
        bins (int): number of uniform archive cells along this measure, an integer >= 1.

    Raises:
        ValueError: a bad range or bin count; the message starts with ``"<name>: "`` (the run
            config turns it into ``measures.<name>.range`` / ``.bins``).
    """

    name: str
    low: float
    high: float
    bins: int

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high)) or self.low >= self.high:
            raise ValueError(
                f"{self.name}: expected a finite range low < high, got "
                f"[{self.low}, {self.high}]"
            )
        if isinstance(self.bins, bool) or not isinstance(self.bins, (int, np.integer)):
            raise ValueError(f"{self.name}: expected an integer number of bins, got {self.bins!r}")
        if self.bins < 1:
            raise ValueError(f"{self.name}: expected bins >= 1, got {self.bins}")


MEASURE_SPECS: dict[str, MeasureSpec] = {
    s.name: s
    for s in (
        MeasureSpec("goal_distance", 0.0, 0.32, 25),
        MeasureSpec("human_variation", 0.0, 0.112, 100),
        MeasureSpec("rationality", 0.0, 1000.0, 101),
        MeasureSpec("objects_x_distance", 0.0, 0.2, 10),
        MeasureSpec("collision", 0.0, 1.0, 2),
        MeasureSpec("min_obstacle_clearance", 0.0, 0.3, 30),
        MeasureSpec("ee_path_length", 0.0, 1.0, 50),
        MeasureSpec("belief_time", 0.0, 15.0, 30),
        MeasureSpec("goal_changes", 0.0, 30.0, 30),
    )
}

#: The measures computed from the episode's per-tick trace (end-effector path, beliefs).
EPISODE_TRACE_MEASURES: tuple[str, ...] = ("min_obstacle_clearance", "ee_path_length", "belief_time",
                                           "goal_changes")
#: What a measure needs of the scenario: ``"goals>=2"`` or ``"obstacle"`` (others: nothing).
MEASURE_NEEDS: dict[str, str] = {"goal_distance": "goals>=2", "objects_x_distance": "obstacle",
                                 "min_obstacle_clearance": "obstacle"}


def measure_specs(names: Sequence[str]) -> tuple[MeasureSpec, ...]:
    """The specs of the named measures, in order.

    Raises:
        ValueError: an unknown name (the message lists the known ones).
    """
    unknown = [n for n in names if n not in MEASURE_SPECS]
    if unknown:
        raise ValueError(f"unknown measure(s) {unknown}; expected one of {sorted(MEASURE_SPECS)}")
    return tuple(MEASURE_SPECS[n] for n in names)


def goal_distance(scenario: Scenario) -> float:
    """BC1: distance from the human goal to the nearest other goal [m], paper frame.

    Raises:
        ValueError: the scenario has a single goal (the measure is undefined there and
            is not used by the one-goal obstacle study).
    """
    if scenario.n_goals < 2:
        raise ValueError(
            f"goal_distance: expected a scenario with >= 2 goals, got {scenario.n_goals}"
        )
    gx, gy = scenario.goals[scenario.human_goal]
    return min(
        math.hypot(x - gx, y - gy)
        for i, (x, y) in enumerate(scenario.goals)
        if i != scenario.human_goal
    )


def human_variation(scenario: Scenario) -> float:
    """BC2: root sum of squares of the 5 disturbances [m]; 0 for a straight user."""
    return math.sqrt(sum(d * d for d in scenario.disturbances))


def objects_lateral_distance(scenario: Scenario) -> float:
    """Measure ``objects_x_distance``: ``|x of human goal - x of obstacle|`` [m], paper frame.

    Raises:
        ValueError: the scenario has no obstacle.
    """
    if scenario.obstacle is None:
        raise ValueError("objects_lateral_distance: expected a scenario with an obstacle, got none")
    return abs(scenario.goals[scenario.human_goal][0] - scenario.obstacle.x)


def collision(result: Any) -> float:
    """Collision BC: 1.0 if the episode's end effector touched the obstacle, else 0.0.

    Args:
        result: a bool (or numpy bool), or an episode result with a boolean
            ``collision`` attribute.
    Raises:
        ValueError: neither a bool nor an object with a boolean ``collision``.
    """
    value = getattr(result, "collision", result)
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(
            f"collision: expected a bool or a result with a bool .collision, got {value!r}"
        )
    return 1.0 if value else 0.0


def min_obstacle_clearance(ee_path: np.ndarray, centres: np.ndarray, radii: Sequence[float]) -> float:
    """Least distance [m] of the end effector to any obstacle's surface over the episode.

    Args:
        ee_path: (T, 3) end-effector positions [m] (any one frame, that of ``centres``).
        centres: (k, 3) sphere centres [m]. radii: (k,) sphere radii [m].
    Returns:
        ``min_t min_j |p_t - c_j| - r_j`` (negative inside a sphere).
    Raises:
        ValueError: no positions or no obstacle, or mismatched shapes.
    """
    p = np.asarray(ee_path, dtype=np.float64).reshape(-1, 3)
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    r = np.asarray(radii, dtype=np.float64).reshape(-1)
    if p.shape[0] == 0 or c.shape[0] == 0 or r.shape[0] != c.shape[0]:
        raise ValueError(f"min_obstacle_clearance: expected (T>0,3) positions and (k>0,3) centres with k radii, "
                         f"got {p.shape}, {c.shape}, {r.shape}")
    d = np.linalg.norm(p[:, None, :] - c[None, :, :], axis=2) - r[None, :]
    return float(d.min())


def ee_path_length(ee_path: np.ndarray) -> float:
    """Length [m] of the polyline through the (T, 3) end-effector positions (0 for T <= 1)."""
    p = np.asarray(ee_path, dtype=np.float64).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if p.shape[0] > 1 else 0.0


def belief_time(beliefs: np.ndarray, times: Sequence[float], goal: int, never: float,
                threshold: float = 0.5) -> float:
    """Time [s] of the first tick whose belief on ``goal`` exceeds ``threshold``; ``never``
    (the time limit) when none does.

    Args:
        beliefs: (T, n_goals) belief per tick. times: (T,) sim time of each tick [s].
    Raises:
        ValueError: mismatched lengths or ``goal`` outside the beliefs' columns.
    """
    b = np.asarray(beliefs, dtype=np.float64)
    t = np.asarray(times, dtype=np.float64).reshape(-1)
    if b.ndim != 2 or b.shape[0] != t.shape[0] or not 0 <= goal < max(b.shape[1], 1):
        raise ValueError(f"belief_time: expected (T, n) beliefs, (T,) times and a goal < n, got "
                         f"{b.shape}, {t.shape}, goal {goal}")
    above = np.flatnonzero(b[:, goal] > threshold)
    return float(t[above[0]]) if above.size else float(never)


def goal_changes(beliefs: np.ndarray) -> float:
    """Number of ticks at which the most probable goal (argmax, ties to the lowest index)
    differs from the previous tick's; 0 for fewer than two ticks. ``beliefs``: (T, n_goals)."""
    b = np.asarray(beliefs, dtype=np.float64)
    if b.ndim != 2:
        raise ValueError(f"goal_changes: expected (T, n) beliefs, got shape {b.shape}")
    if b.shape[0] < 2:
        return 0.0
    top = np.argmax(b, axis=1)
    return float(np.count_nonzero(top[1:] != top[:-1]))


def clip_measures(
    values: Sequence[float] | np.ndarray, specs: Sequence[MeasureSpec]
) -> tuple[np.ndarray, list[str]]:
    """Clip measure values into their specs' ranges.

    Args:
        values (array-like): (m,) measure values, one per spec.
        specs: (m,) specs, in the same order.
    Returns:
        ``(clipped, names)``: (m,) float64 values inside ``[low, high]``, and the names of
        the measures that had to be clipped (empty when all were in range).
    Raises:
        ValueError: length mismatch, or a NaN value (it cannot be placed in a cell).
    """
    arr = np.array(values, dtype=np.float64).reshape(-1)
    if arr.shape[0] != len(specs):
        raise ValueError(f"values: expected {len(specs)} values (one per spec), got {arr.shape[0]}")
    bad = [s.name for s, v in zip(specs, arr, strict=True) if math.isnan(v)]
    if bad:
        raise ValueError(f"values: NaN for measure(s) {bad}")
    low = np.array([s.low for s in specs])
    high = np.array([s.high for s in specs])
    clipped = np.clip(arr, low, high)
    names = [s.name for s, v, c in zip(specs, arr, clipped, strict=True) if v != c]
    return clipped, names
