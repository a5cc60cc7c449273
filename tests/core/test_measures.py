"""Tests for sa_qd_assist.core.measures."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sa_qd_assist.core.measures import (
    MEASURE_SPECS,
    MeasureSpec,
    clip_measures,
    collision,
    goal_distance,
    human_variation,
    measure_specs,
    objects_lateral_distance,
)
from sa_qd_assist.core.scenario import Obstacle, Scenario
from sa_qd_worker.sim.rationality import BETA_GRID

ZERO = (0.0,) * 5


def _sc(goals, human_goal=0, disturbances=ZERO, obstacle=None) -> Scenario:
    return Scenario(
        goals=goals, human_goal=human_goal, disturbances=disturbances, obstacle=obstacle
    )


# ---------------------------------------------------------------- BC1


def test_goal_distance_nearest_other_goal():
    goals = ((0.0, 0.0), (0.03, 0.04), (0.25, 0.2))
    # human goal 0: to goal 1 sqrt(0.03^2 + 0.04^2) = 0.05; to goal 2 0.320156 -> 0.05
    assert goal_distance(_sc(goals, 0)) == pytest.approx(0.05, abs=1e-15)
    # human goal 2: to goal 0 sqrt(0.0625 + 0.04) = 0.320156; to goal 1 sqrt(0.22^2 + 0.16^2)
    # = sqrt(0.074) = 0.272029 -> 0.272029
    assert goal_distance(_sc(goals, 2)) == pytest.approx(math.sqrt(0.074), abs=1e-15)


def test_goal_distance_two_goals_extremes():
    # opposite corners: sqrt(0.25^2 + 0.2^2) = 0.320156 (the paper's 0.32 upper bound)
    assert goal_distance(_sc(((0.0, 0.0), (0.25, 0.2)), 1)) == pytest.approx(0.3201562, abs=1e-7)
    assert goal_distance(_sc(((0.1, 0.1), (0.1, 0.1)), 0)) == 0.0


def test_goal_distance_one_goal_refused():
    with pytest.raises(
        ValueError, match=r"goal_distance: expected a scenario with >= 2 goals, got 1"
    ):
        goal_distance(_sc(((0.1, 0.1),)))


# ---------------------------------------------------------------- BC2


@pytest.mark.parametrize(
    "disturbances, expected",
    [
        (ZERO, 0.0),
        ((0.03, 0.04, 0.0, 0.0, 0.0), 0.05),  # sqrt(0.0009 + 0.0016) = 0.05
        ((0.05, -0.05, 0.05, -0.05, 0.05), math.sqrt(5) * 0.05),  # 0.111803 < 0.112
        ((-0.01, 0.02, -0.02, 0.04, 0.0), 0.05),  # sqrt(1 + 4 + 4 + 16) cm = 5 cm
    ],
    ids=["zero", "3-4-5", "max", "mixed-signs"],
)
def test_human_variation(disturbances, expected):
    assert human_variation(_sc(((0.1, 0.1),), disturbances=disturbances)) == pytest.approx(
        expected, abs=1e-15
    )
    assert (
        human_variation(_sc(((0.1, 0.1),), disturbances=disturbances))
        <= MEASURE_SPECS["human_variation"].high
    )


# ---------------------------------------------------------------- obstacle study


def test_objects_lateral_distance():
    # |0.2 - 0.05| = 0.15 ; |0.0 - 0.3| = 0.3 (beyond the archive's 0.25)
    assert objects_lateral_distance(
        _sc(((0.2, 0.15),), obstacle=Obstacle(0.05, 0.0, 0.05))
    ) == pytest.approx(0.15)
    assert objects_lateral_distance(
        _sc(((0.0, 0.15),), obstacle=Obstacle(0.3, 0.0, 0.05))
    ) == pytest.approx(0.3)


def test_objects_lateral_distance_uses_human_goal():
    sc = _sc(((0.0, 0.1), (0.2, 0.1)), human_goal=1, obstacle=Obstacle(0.1, 0.0, 0.05))
    assert objects_lateral_distance(sc) == pytest.approx(0.1)  # |0.2 - 0.1|


def test_objects_lateral_distance_needs_obstacle():
    with pytest.raises(ValueError, match="expected a scenario with an obstacle"):
        objects_lateral_distance(_sc(((0.1, 0.1),)))


@pytest.mark.parametrize(
    "result, expected",
    [
        (True, 1.0),
        (False, 0.0),
        (np.bool_(True), 1.0),
        (SimpleNamespace(collision=True), 1.0),
        (SimpleNamespace(collision=False), 0.0),
    ],
    ids=["true", "false", "numpy-bool", "result-true", "result-false"],
)
def test_collision(result, expected):
    assert collision(result) == expected


@pytest.mark.parametrize(
    "bad", [1, "yes", None, SimpleNamespace(collision=0)], ids=["int", "str", "none", "int-attr"]
)
def test_collision_refuses_non_bool(bad):
    with pytest.raises(ValueError, match="collision: expected a bool"):
        collision(bad)


# ---------------------------------------------------------------- specs and clipping


def test_specs_from_the_paper():
    expected = {
        "goal_distance": (0.0, 0.32, 25),
        "human_variation": (0.0, 0.112, 100),
        "rationality": (0.0, 1000.0, 101),
        "objects_x_distance": (0.0, 0.2, 10),
        "collision": (0.0, 1.0, 2),
    }
    assert {n: (s.low, s.high, s.bins) for n, s in MEASURE_SPECS.items() if n in expected} == expected
    extra = {"min_obstacle_clearance": (0.0, 0.3, 30), "ee_path_length": (0.0, 1.0, 50),
             "belief_time": (0.0, 15.0, 30), "goal_changes": (0.0, 30.0, 30)}
    assert {n: (s.low, s.high, s.bins) for n, s in MEASURE_SPECS.items() if n not in expected} == extra
    assert all(s.name == n for n, s in MEASURE_SPECS.items())


def test_rationality_grid_values_fall_in_distinct_cells():
    spec = MEASURE_SPECS["rationality"]
    width = (spec.high - spec.low) / spec.bins
    cells = np.minimum(((BETA_GRID - spec.low) // width).astype(int), spec.bins - 1)
    assert len(set(cells.tolist())) == 101


def test_measure_specs_lookup():
    specs = measure_specs(["goal_distance", "rationality"])
    assert [s.name for s in specs] == ["goal_distance", "rationality"]
    with pytest.raises(ValueError, match=r"unknown measure\(s\) \['bc9'\]"):
        measure_specs(["bc9"])


@pytest.mark.parametrize(
    "args, message",
    [
        (("x", 1.0, 1.0, 2), r"^x: expected a finite range low < high, got \[1.0, 1.0\]"),
        (("x", 0.0, 1.0, 0), r"^x: expected bins >= 1, got 0"),
        (("x", 0.0, math.inf, 2), r"^x: expected a finite range low < high"),
        (("x", 0.0, 1.0, 2.5), r"^x: expected an integer number of bins, got 2.5"),
    ],
    ids=["empty-range", "zero-bins", "inf-high", "fractional-bins"],
)
def test_measure_spec_validation(args, message):
    with pytest.raises(ValueError, match=message):
        MeasureSpec(*args)


def test_clip_measures_in_range_unchanged():
    specs = measure_specs(["goal_distance", "human_variation"])
    values, clipped = clip_measures([0.1, 0.112], specs)
    np.testing.assert_array_equal(values, [0.1, 0.112])
    assert clipped == []


def test_clip_measures_reports_clipped_names():
    specs = measure_specs(["goal_distance", "objects_x_distance", "rationality"])
    values, clipped = clip_measures(np.array([0.3201562, 0.3, -1.0]), specs)
    np.testing.assert_allclose(values, [0.32, 0.2, 0.0])
    assert clipped == ["goal_distance", "objects_x_distance", "rationality"]


def test_clip_measures_bad_input():
    specs = measure_specs(["goal_distance", "human_variation"])
    with pytest.raises(ValueError, match=r"values: expected 2 values \(one per spec\), got 3"):
        clip_measures([0.1, 0.1, 0.1], specs)
    with pytest.raises(ValueError, match=r"NaN for measure\(s\) \['human_variation'\]"):
        clip_measures([0.1, float("nan")], specs)


# ---------------------------------------------------------------- the episode-trace measures


def test_min_obstacle_clearance():
    from sa_qd_assist.core.measures import min_obstacle_clearance

    path = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]])
    # two spheres: 0.05 from the path's middle point (radius 0.02), 0.3 away (radius 0.1)
    centres = np.array([[0.1, 0.05, 0.0], [0.2, 0.3, 0.0]])
    assert min_obstacle_clearance(path, centres, [0.02, 0.1]) == pytest.approx(0.03)
    assert min_obstacle_clearance(path, centres[:1], [0.08]) == pytest.approx(-0.03)  # inside
    with pytest.raises(ValueError):
        min_obstacle_clearance(path, np.zeros((0, 3)), [])


def test_ee_path_length():
    from sa_qd_assist.core.measures import ee_path_length

    assert ee_path_length(np.array([[0.0, 0, 0], [0.3, 0.4, 0], [0.3, 0.4, 1.0]])) == pytest.approx(1.5)
    assert ee_path_length(np.array([[0.1, 0.2, 0.3]])) == 0.0


def test_belief_time_and_goal_changes():
    from sa_qd_assist.core.measures import belief_time, goal_changes

    b = np.array([[0.5, 0.5], [0.6, 0.4], [0.4, 0.6], [0.3, 0.7], [0.55, 0.45]])
    t = np.arange(5) * 0.025
    assert belief_time(b, t, 1, never=10.0) == pytest.approx(0.05)
    assert belief_time(b, t, 0, never=10.0) == pytest.approx(0.025)
    assert belief_time(b[:1], t[:1], 0, never=10.0) == 10.0  # 0.5 does not exceed 0.5
    # argmax: 0 (tie -> lowest), 0, 1, 1, 0 -> two changes
    assert goal_changes(b) == 2.0
    assert goal_changes(b[:1]) == 0.0
    with pytest.raises(ValueError):
        belief_time(b, t[:3], 0, never=1.0)
