"""Tests for sa_qd_worker.sim.rationality (BC3)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import spearmanr

from sa_qd_assist.core.measures import human_variation
from sa_qd_assist.core.scenario import Obstacle, Scenario, build_scene
from sa_qd_worker.sim.human_model import SimulatedHuman
from sa_qd_worker.sim.rationality import (
    BETA_GRID,
    N_DIRECTIONS,
    _logsumexp,
    beta_log_posterior,
    candidate_actions,
    map_beta,
    rationality,
)

GOALS = ((0.125, 0.2), (0.0, 0.0))


def _beta(disturbances, goals=GOALS, human_goal=0, obstacle=None) -> float:
    sc = Scenario(
        goals=goals, human_goal=human_goal, disturbances=tuple(disturbances), obstacle=obstacle
    )
    return rationality(sc, build_scene(sc))


def test_grid_is_101_values_step_10():
    assert BETA_GRID.shape == (101,)
    np.testing.assert_array_equal(BETA_GRID, np.arange(0, 1001, 10))
    assert N_DIRECTIONS == 72


def test_candidate_actions_ring():
    u = np.array([0.03, 0.04, 0.0])
    cand = candidate_actions(u)
    assert cand.shape == (72, 3)
    np.testing.assert_array_equal(cand[0], u)  # the actual action, exactly once
    np.testing.assert_allclose(np.linalg.norm(cand, axis=1), 0.05)
    ang = np.degrees(np.arctan2(cand[:, 1], cand[:, 0]) - np.arctan2(u[1], u[0])) % 360.0
    np.testing.assert_allclose(np.sort(ang), np.arange(0, 360, 5), atol=1e-9)


@pytest.mark.parametrize(
    "goals, human_goal",
    [(GOALS, 0), (GOALS, 1), (((0.25, 0.2),), 0), (((0.0, 0.1), (0.2, 0.0)), 0)],
    ids=["far-centre", "near-corner", "far-corner", "left-side"],
)
def test_straight_human_is_most_rational(goals, human_goal):
    assert _beta((0.0,) * 5, goals, human_goal) == 1000.0


def test_zigzag_human_is_irrational():
    assert _beta((0.05, -0.05, 0.05, -0.05, 0.05)) <= 30.0


def test_beta_decreases_with_variation_along_a_pattern():
    pattern = np.array([0.05, -0.03, 0.04, -0.05, 0.02])
    betas = [_beta(s * pattern) for s in np.linspace(0.0, 1.0, 11)]
    assert betas[0] == 1000.0
    assert all(b1 >= b2 for b1, b2 in itertools.pairwise(betas))  # non-increasing
    assert betas[-1] < 50.0


def test_beta_anticorrelated_with_variation_on_random_scenarios():
    rng = np.random.default_rng(0)
    beta, var = [], []
    for _ in range(200):
        goals = tuple(tuple(rng.uniform([0, 0], [0.25, 0.2])) for _ in range(2))
        sc = Scenario(
            goals=goals,
            human_goal=int(rng.integers(2)),
            disturbances=tuple(rng.uniform(-0.05, 0.05, 5)),
        )
        beta.append(rationality(sc, build_scene(sc)))
        var.append(human_variation(sc))
    rho = spearmanr(var, beta).statistic
    assert rho < -0.5
    assert set(beta) <= set(BETA_GRID.tolist())
    assert len(set(beta)) >= 15  # not degenerate: many distinct cells of the 101


def test_log_posterior_normalised_and_stable():
    sc = Scenario(goals=GOALS, human_goal=0, disturbances=(0.05, -0.05, 0.05, -0.05, 0.05))
    human = SimulatedHuman(sc, build_scene(sc))
    lp = beta_log_posterior(human.waypoints, human.goal_target)
    assert lp.shape == (101,) and np.all(np.isfinite(lp))
    assert np.exp(lp).sum() == pytest.approx(1.0)


def test_log_posterior_matches_direct_probabilities():
    # small grid, direct exp / sum: P(u | x, g, beta) = exp(beta Q(u)) / sum_u' exp(beta Q(u'))
    sc = Scenario(goals=GOALS, human_goal=1, disturbances=(0.02, -0.01, 0.03, 0.0, -0.02))
    w = SimulatedHuman(sc, build_scene(sc)).waypoints
    g = w[-1]
    betas = np.array([0.0, 5.0, 20.0, 60.0])
    log_like = np.zeros(len(betas))
    for i in range(6):
        u = w[i + 1] - w[i]
        q = np.array(
            [-np.linalg.norm(c) - np.linalg.norm(w[i] + c - g) for c in candidate_actions(u)]
        )
        p = np.exp(betas[:, None] * q[None, :])
        log_like += np.log(p[:, 0] / p.sum(axis=1))
    expected = log_like - np.log(np.exp(log_like).sum())
    np.testing.assert_allclose(beta_log_posterior(w, g, betas=betas), expected, rtol=1e-10)


def test_goal_directed_action_more_likely_when_rational():
    # one update, action straight at the goal: its likelihood grows with beta (sign of Q)
    w = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]])
    g = np.array([0.3, 0.0, 0.0])
    lp = beta_log_posterior(w, g)
    assert np.all(np.diff(lp) > 0)
    # an action straight away from the goal: most likely at beta = 0
    assert map_beta(beta_log_posterior(w, np.array([-0.3, 0.0, 0.0]))) == 0.0


def test_logsumexp_bit_identical_to_scipy():
    # the lean copy of scipy's algorithm must give the same bits, maxima ties included
    rng = np.random.default_rng(7)
    for i in range(300):
        q = -rng.uniform(0.0, 0.5, int(rng.integers(1, 80))) * 10.0 ** rng.uniform(-3, 1)
        if i % 3 == 0:
            q[rng.integers(q.size)] = q.max()
        logits = BETA_GRID[:, None] * q[None, :]  # row 0: all equal
        assert _logsumexp(logits, axis=1).tobytes() == logsumexp(logits, axis=1).tobytes()
        lp = rng.normal(size=101) * 10.0 ** rng.uniform(-2, 3)
        assert np.asarray(_logsumexp(lp, axis=0)).tobytes() == np.asarray(logsumexp(lp)).tobytes()


def test_map_ties_go_to_smallest_beta():
    assert map_beta(np.zeros(101)) == 0.0
    lp = np.full(101, -10.0)
    lp[[30, 70]] = -1.0
    assert map_beta(lp) == 300.0


def test_obstacle_uses_obstacle_aware_value():
    # the optimal human goes round the sphere; with the obstacle-aware V it is rational
    ob = Obstacle(0.125, 0.05, 0.05)
    sc = Scenario(goals=((0.125, 0.2),), human_goal=0, disturbances=(0.0,) * 5, obstacle=ob)
    scene = build_scene(sc)
    human = SimulatedHuman(sc, scene, advance_rule="proximity")  # the old user: the wrapping path
    assert rationality(sc, scene, advance_rule="proximity") == 1000.0
    euclid = map_beta(beta_log_posterior(human.waypoints, human.goal_target))
    assert euclid < 1000.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (
            {"waypoints": np.zeros((1, 3))},
            r"waypoints: expected shape \(n,3\) with n >= 2, got \(1, 3\)",
        ),
        ({"goal": np.zeros(2)}, r"goal: expected shape \(3,\), got \(2,\)"),
        ({"betas": np.array([-1.0, 0.0])}, r"betas: expected a non-empty"),
        ({"n_directions": 1}, r"n_directions: expected an integer >= 2"),
        ({"length_unit": 0.0}, r"length_unit: expected a finite value > 0"),
    ],
    ids=["one-waypoint", "goal-shape", "negative-beta", "one-direction", "zero-unit"],
)
def test_bad_input(kwargs, message):
    args = {
        "waypoints": np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]]),
        "goal": np.array([0.3, 0.0, 0.0]),
    }
    args.update(kwargs)
    w, g = args.pop("waypoints"), args.pop("goal")
    with pytest.raises(ValueError, match=message):
        beta_log_posterior(w, g, **args)


def test_map_beta_length_mismatch():
    with pytest.raises(ValueError, match=r"log_posterior: expected shape \(101,\)"):
        map_beta(np.zeros(5))
