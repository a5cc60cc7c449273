"""Tests for sa_qd_worker.sim.human_model."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import Obstacle, Scenario, build_scene
from sa_qd_assist.policies import obstacle_path
from sa_qd_worker.sim.human_model import (
    ADVANCE_RADIUS,
    ADVANCE_RULES,
    REFERENCE_ADVANCE_SPEED,
    SimulatedHuman,
    select_target,
)

ZIGZAG = (0.05, -0.05, 0.05, -0.05, 0.05)
MIXED = (0.01, -0.03, 0.02, 0.05, -0.04)


def _human(goals=((0.125, 0.2), (0.0, 0.0)), human_goal=0, disturbances=(0.0,) * 5, obstacle=None,
           advance_rule="reference"):
    sc = Scenario(goals=goals, human_goal=human_goal, disturbances=disturbances, obstacle=obstacle)
    scene = build_scene(sc)
    return SimulatedHuman(sc, scene, advance_rule=advance_rule), sc, scene


def _drive(human: SimulatedHuman, dt: float = 0.025, t_max: float = 20.0, tol: float = 0.01):
    """Integrate a point-mass end effector driven by the human alone -> (time, trace, indices)."""
    ee = human.waypoints[0].copy()
    trace, indices, t = [ee.copy()], [human.waypoint_index], 0.0
    while t < t_max:
        ee = ee + human.act(ee)[:3] * dt
        t += dt
        trace.append(ee.copy())
        indices.append(human.waypoint_index)
        if human.waypoint_index == 6 and np.linalg.norm(ee - human.goal_target) < tol:
            break
    return t, np.array(trace), np.array(indices)


# ---------------------------------------------------------------- waypoints


def test_waypoints_start_and_goal_target():
    human, _, scene = _human(disturbances=MIXED)
    w = human.waypoints
    assert w.shape == (7, 3)
    np.testing.assert_array_equal(w[0], frame.start_position())
    np.testing.assert_array_equal(w[-1], scene.goals[0].targets[0])
    np.testing.assert_allclose(w[:, 2], frame.TARGET_Z)  # all at the same height
    assert human.waypoint_index == 1
    np.testing.assert_array_equal(human.current_target, w[1])


def test_nominal_waypoints_equidistant_on_the_line():
    human, _, _ = _human(goals=((0.03, 0.17),), disturbances=MIXED)
    n = human.nominal_waypoints
    steps = np.linalg.norm(np.diff(n, axis=0), axis=1)
    np.testing.assert_allclose(steps, np.linalg.norm(n[-1] - n[0]) / 6.0, rtol=1e-12)
    # collinear: every point on the start-target line
    u = (n[-1] - n[0]) / np.linalg.norm(n[-1] - n[0])
    off = (n - n[0]) - ((n - n[0]) @ u)[:, None] * u
    np.testing.assert_allclose(off, 0.0, atol=1e-15)


@pytest.mark.parametrize(
    "disturbances", [MIXED, ZIGZAG, (0.0,) * 5], ids=["mixed", "zigzag", "zero"]
)
def test_waypoints_disturbed_laterally_by_exactly_d(disturbances):
    human, _, _ = _human(goals=((0.2, 0.05), (0.1, 0.1)), disturbances=disturbances)
    w, n = human.waypoints, human.nominal_waypoints
    # paper frame: +d on x (lateral), depth unchanged
    shift = frame.base_to_paper(w[1:6]) - frame.base_to_paper(n[1:6])
    np.testing.assert_allclose(shift[:, 0], disturbances, atol=1e-15)
    np.testing.assert_allclose(shift[:, 1], 0.0, atol=1e-15)
    # base frame: -d on Y
    np.testing.assert_allclose(
        w[1:6] - n[1:6], np.c_[np.zeros(5), -np.asarray(disturbances), np.zeros(5)], atol=1e-15
    )
    np.testing.assert_array_equal(w[[0, 6]], n[[0, 6]])


def test_obstacle_waypoints_equidistant_by_arc_length_and_outside():
    ob = Obstacle(0.125, 0.0, 0.06)  # right on the straight line from the start
    human, _, scene = _human(goals=((0.13, 0.18),), disturbances=MIXED, obstacle=ob, advance_rule="proximity")
    n, c, r = human.nominal_waypoints, scene.obstacle_center, scene.obstacle_radius
    total = obstacle_path.shortest_path_length(n[0], n[-1], c, r)
    assert total > np.linalg.norm(n[-1] - n[0]) + 1e-3  # the path really wraps
    pieces = [obstacle_path.shortest_path_length(p, q, c, r) for p, q in itertools.pairwise(n)]
    np.testing.assert_allclose(pieces, total / 6.0, rtol=1e-9)
    assert np.all(np.linalg.norm(n - c, axis=1) >= r - 1e-12)
    np.testing.assert_allclose(human.waypoints[1:6, 1] - n[1:6, 1], -np.asarray(MIXED), atol=1e-15)


def test_three_targets_pick_shortest_path():
    # the reference's three grasp poses share one position: the user heads for it
    sc = Scenario(goals=((0.25, 0.0),), human_goal=0, disturbances=(0.0,) * 5)
    scene = build_scene(sc, targets_per_goal=3)
    human = SimulatedHuman(sc, scene)
    start = frame.start_position()
    np.testing.assert_array_equal(human.goal_target, scene.goals[0].targets[0])
    np.testing.assert_array_equal(human.waypoints[-1], human.goal_target)
    # with an obstacle the obstacle-aware length decides (ties: the first target)
    sc = Scenario(
        goals=((0.125, 0.2),),
        human_goal=0,
        disturbances=(0.0,) * 5,
        obstacle=Obstacle(0.1, 0.12, 0.05),
    )
    scene = build_scene(sc)
    c, r = scene.obstacle_center, scene.obstacle_radius
    lengths = [obstacle_path.shortest_path_length(start, t, c, r) for t in scene.goals[0].targets]
    np.testing.assert_array_equal(
        select_target(start, scene, 0), scene.goals[0].targets[int(np.argmin(lengths))]
    )


def test_scene_mismatch_refused():
    sc = Scenario(goals=((0.1, 0.1), (0.2, 0.1)), human_goal=1, disturbances=(0.0,) * 5)
    other = build_scene(Scenario(goals=((0.1, 0.1),), human_goal=0, disturbances=(0.0,) * 5))
    with pytest.raises(ValueError, match="scene: expected 2 goals"):
        SimulatedHuman(sc, other)


# ---------------------------------------------------------------- command


def test_command_saturates_at_five_cm_per_s():
    human, _, _ = _human(disturbances=MIXED)
    ee = human.waypoints[0]
    twist = human.act(ee)
    assert twist.shape == (6,)
    d = human.waypoints[1] - ee
    # |10 * d| > 0.25 -> clipped to 0.25, then * 0.2 = 0.05 m/s towards w1
    np.testing.assert_allclose(twist[:3], 0.05 * d / np.linalg.norm(d), atol=1e-15)
    np.testing.assert_array_equal(twist[3:], 0.0)


def test_command_proportional_and_vertical_zeroed():
    human, _, _ = _human(disturbances=MIXED)
    w1 = human.waypoints[1]
    t = (w1 - human.waypoints[0]) * np.array([1.0, 1.0, 0.0])
    t /= np.linalg.norm(t)
    # 2.2 cm before w1 along the path and 5 cm higher: not near (> 2 cm), not past
    ee = w1 - 0.022 * t + np.array([0.0, 0.0, 0.05])
    twist = human.act(ee)
    assert human.waypoint_index == 1
    # 10 * 0.022 = 0.22 < 0.25 (no clip) -> 0.2 * 10 * error = 2 * 0.022 = 0.044 m/s
    np.testing.assert_allclose(twist[:3], 2.0 * 0.022 * t, atol=1e-15)
    assert twist[2] == 0.0
    np.testing.assert_array_equal(twist[3:], 0.0)


def test_command_never_exceeds_limit():
    human, _, _ = _human(disturbances=ZIGZAG)
    rng = np.random.default_rng(0)
    for ee in rng.uniform([0.3, -0.3, 0.0], [0.8, 0.3, 0.3], size=(200, 3)):
        assert np.linalg.norm(human.act(ee)[:3]) <= 0.05 + 1e-15


def test_act_bad_input():
    human, _, _ = _human()
    with pytest.raises(ValueError, match=r"ee_pos: expected a finite \(3,\) array"):
        human.act(np.zeros(2))
    with pytest.raises(ValueError, match=r"ee_pos"):
        human.act(np.array([0.0, np.nan, 0.0]))


# ---------------------------------------------------------------- advance rule


# --- the reference rule (default): command first, then advance by at most one


def test_rules_are_named_and_the_default_is_reference_near():
    _, sc, scene = _human()
    assert SimulatedHuman(sc, scene).advance_rule == "reference-near" == ADVANCE_RULES[0]
    assert set(ADVANCE_RULES) == {"reference-near", "reference", "proximity"}
    with pytest.raises(ValueError, match=r"advance_rule"):
        _human(advance_rule="nearest")


def test_reference_commands_towards_current_then_advances_when_past_in_depth():
    human, _, _ = _human(disturbances=ZIGZAG)
    w1, w2 = human.waypoints[1], human.waypoints[2]
    ee = w1 + np.array([0.001, 0.04, 0.0])  # 1 mm past w1 in depth (base X), 4 cm aside
    twist = human.act(ee)
    # this tick's command still points at w1 (back in X, towards w1 in Y) ...
    u = np.clip(10.0 * (w1 - ee)[:2], -np.inf, np.inf)
    u = u * min(1.0, 0.25 / np.linalg.norm(u)) * 0.2
    np.testing.assert_allclose(twist[:2], u)
    assert human.waypoint_index == 2  # ... and the next tick heads for w2
    assert human.act(w2 - np.array([0.03, 0.0, 0.0]))[0] > 0.0


def test_reference_advances_at_most_one_per_tick_and_not_when_near_but_behind():
    human, _, _ = _human(goals=((0.125, 0.2),))
    human.act(human.waypoints[-1] + np.array([0.05, 0.0, 0.0]))  # past every waypoint
    assert human.waypoint_index == 2
    human2, _, _ = _human(disturbances=ZIGZAG)
    w1 = human2.waypoints[1]
    human2.act(w1 - np.array([0.01, 0.0, 0.0]))  # 1 cm behind: the proximity rule would advance
    assert human2.waypoint_index == 1


def test_reference_near_also_advances_within_two_cm_after_commanding():
    human, _, _ = _human(disturbances=ZIGZAG, advance_rule="reference-near")
    w1 = human.waypoints[1]
    twist = human.act(w1 - np.array([0.019, 0.0, 0.0]))  # 1.9 cm behind, in line
    assert twist[0] > 0.0 and human.waypoint_index == 2  # commanded towards w1, then advanced
    human2, _, _ = _human(disturbances=ZIGZAG, advance_rule="reference-near")
    human2.act(human2.waypoints[1] - np.array([0.021, 0.0, 0.0]))  # 2.1 cm behind: not yet
    assert human2.waypoint_index == 1


def test_reference_advances_when_unscaled_command_is_tiny():
    human, _, _ = _human(disturbances=ZIGZAG)
    w1 = human.waypoints[1]
    d = 0.9 * REFERENCE_ADVANCE_SPEED / 10.0  # unscaled command 10 * d < 0.005
    human.act(w1 - np.array([d, 0.0, 0.0]))
    assert human.waypoint_index == 2
    human.reset()
    human.act(w1 - np.array([2 * d, 0.0, 0.0]))  # unscaled 0.009: behind, not tiny
    assert human.waypoint_index == 1


def test_reference_never_past_goal():
    human, _, _ = _human(goals=((0.125, 0.2),))
    beyond = human.waypoints[-1] + np.array([0.05, 0.0, 0.0])
    for _ in range(10):
        twist = human.act(beyond)
    assert human.waypoint_index == 6 and twist[0] < 0.0  # steers back to the goal target


# --- the proximity rule (sa-qd's before issue 11)


def test_advance_within_two_cm_horizontally():
    human, _, _ = _human(disturbances=ZIGZAG, advance_rule="proximity")
    w1 = human.waypoints[1]
    human.act(w1 + np.array([0.0, 0.021, 0.0]))  # 2.1 cm aside: not yet
    assert human.waypoint_index == 1
    human.act(
        w1 + np.array([0.0, ADVANCE_RADIUS * 0.99, 0.08])
    )  # within 2 cm horizontally, 8 cm higher
    assert human.waypoint_index == 2


def test_advance_when_past_the_waypoint_depth():
    # the prototype's stall: the robot holds the end effector ~2.7 cm past the waypoint
    human, _, _ = _human(goals=((0.125, 0.2),), advance_rule="proximity")
    w1 = human.waypoints[1]
    human.act(w1 + np.array([0.027, 0.0, 0.0]))  # base +X = along the straight path
    assert human.waypoint_index == 2


def test_advance_several_but_never_past_goal():
    human, _, _ = _human(goals=((0.125, 0.2),), advance_rule="proximity")
    twist = human.act(human.waypoints[-1] + np.array([0.05, 0.0, 0.0]))  # beyond the goal target
    assert human.waypoint_index == 6
    np.testing.assert_allclose(human.current_target, human.waypoints[-1])
    assert twist[0] < 0.0  # steers back to the goal target
    human.act(human.waypoints[-1])
    assert human.waypoint_index == 6
    human.reset()
    assert human.waypoint_index == 1


def test_deterministic():
    h1, _, _ = _human(disturbances=MIXED)
    h2, _, _ = _human(disturbances=MIXED)
    rng = np.random.default_rng(5)
    for ee in rng.uniform([0.35, -0.2, 0.05], [0.8, 0.2, 0.15], size=(50, 3)):
        np.testing.assert_array_equal(h1.act(ee), h2.act(ee))
        assert h1.waypoint_index == h2.waypoint_index


# ---------------------------------------------------------------- closed loop


@pytest.mark.parametrize(
    "goals, human_goal, disturbances",
    [
        (((0.125, 0.2), (0.0, 0.0)), 0, (0.0,) * 5),
        (((0.125, 0.2), (0.0, 0.0)), 1, ZIGZAG),
        (((0.25, 0.2),), 0, MIXED),
        (((0.0, 0.0), (0.25, 0.0), (0.1, 0.2)), 2, (-0.05,) * 5),
    ],
    ids=["straight-far", "zigzag-near-corner", "mixed-far-corner", "three-goals-offset"],
)
def test_point_mass_driven_by_human_reaches_goal(goals, human_goal, disturbances):
    # the proximity rule: with the reference rule a user alone (no robot push) creeps up
    # to each waypoint (it advances within 0.5 mm or once past in depth), ~2 s a waypoint
    human, _, _ = _human(goals=goals, human_goal=human_goal, disturbances=disturbances,
                         advance_rule="proximity")
    t, trace, indices = _drive(human)
    assert np.linalg.norm(trace[-1] - human.goal_target) < 0.01
    assert t < 15.0
    assert np.all(np.diff(indices) >= 0) and indices[-1] == 6
    # every intermediate waypoint was approached within the advance radius (no skipping)
    for w in human.waypoints[1:6]:
        assert np.min(np.linalg.norm((trace - w)[:, :2], axis=1)) <= ADVANCE_RADIUS + 0.05 * 0.025


@pytest.mark.parametrize(
    "obstacle",
    [Obstacle(0.125, 0.0, 0.06), Obstacle(0.1, 0.04, 0.08), Obstacle(0.2, -0.05, 0.04)],
    ids=["on-line", "large-near-goal", "small-near-start"],
)
def test_point_mass_optimal_human_avoids_obstacle(obstacle):
    human, _, scene = _human(goals=((0.13, 0.2),), disturbances=(0.0,) * 5, obstacle=obstacle)
    _, trace, _ = _drive(human)
    assert np.linalg.norm(trace[-1] - human.goal_target) < 0.01
    clearance = np.linalg.norm(trace - scene.obstacle_center, axis=1) - scene.obstacle_radius
    assert clearance.min() > 0.0
