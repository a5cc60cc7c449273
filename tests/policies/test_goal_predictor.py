"""GoalPredictor: Boltzmann updates, normalisation, 0.99 clipping."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scene import Goal, Scene
from sa_qd_assist.policies.goal_predictor import GoalPredictor
from sa_qd_assist.policies.hindsight import HindsightPolicy

EE_QUAT = np.array(frame.EE_QUAT_XYZW)


def test_uniform_prior_and_reset():
    p = GoalPredictor(4)
    np.testing.assert_allclose(p.probabilities, [0.25] * 4)
    p.update(np.array([1.0, 0, 0, 0]), np.zeros(4))
    assert p.probabilities[0] < 0.25
    p.reset()
    np.testing.assert_allclose(p.probabilities, [0.25] * 4)


def test_update_is_boltzmann_with_beta_one():
    p = GoalPredictor(2)
    out = p.update(np.array([0.3, 1.3]), np.array([0.3, 0.3]))  # Q - V = [0, 1]
    # log p = log 0.5 - [0, 1] -> p = [1, e^-1] / (1 + e^-1) = [0.7311, 0.2689]
    e = np.exp(-1.0)
    np.testing.assert_allclose(out, [1 / (1 + e), e / (1 + e)], atol=1e-12)
    assert out.sum() == pytest.approx(1.0)


def test_clipping_spreads_excess_evenly():
    p = GoalPredictor(3)
    raw = np.array([0.997, 0.002, 0.001])
    # from the uniform prior, Q - V = -log(raw) gives the normalised raw distribution
    out = p.update(-np.log(raw), np.zeros(3))
    # excess 0.997 - 0.99 = 0.007, 0.0035 to each other goal
    np.testing.assert_allclose(out, [0.99, 0.0055, 0.0045], atol=1e-12)
    assert out.sum() == pytest.approx(1.0, abs=1e-12)


def test_clipping_holds_under_repeated_evidence():
    p = GoalPredictor(2)
    for _ in range(500):
        out = p.update(np.array([0.0, 1.0]), np.zeros(2))
    np.testing.assert_allclose(out, [0.99, 0.01], atol=1e-12)
    assert np.all(np.isfinite(p.log_probabilities))


def test_single_goal_is_always_certain():
    p = GoalPredictor(1)
    np.testing.assert_array_equal(p.probabilities, [1.0])
    p.update(np.array([5.0]), np.array([0.0]))
    np.testing.assert_array_equal(p.probabilities, [1.0])


def test_no_clipping_below_cap():
    p = GoalPredictor(2, max_prob=0.99)
    out = p.update(np.array([0.0, 2.0]), np.zeros(2))  # p0 = 1 / (1 + e^-2) = 0.8808
    assert out[0] == pytest.approx(1 / (1 + np.exp(-2.0)), abs=1e-12)


@pytest.mark.parametrize(
    ("q", "v", "match"),
    [
        (np.zeros(3), np.zeros(2), r"q_values: expected shape \(2,\), got \(3,\)"),
        (np.zeros(2), np.zeros((2, 1)), r"v_values: expected shape \(2,\)"),
        (np.array([np.nan, 0.0]), np.zeros(2), "q_values: expected finite"),
    ],
    ids=["q-length", "v-shape", "nan"],
)
def test_update_bad_inputs(q, v, match):
    with pytest.raises(ValueError, match=match):
        GoalPredictor(2).update(q, v)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"n_goals": 0}, "n_goals"), ({"n_goals": 2, "max_prob": 1.5}, "max_prob")],
    ids=["no-goals", "max-prob"],
)
def test_constructor_bad_inputs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GoalPredictor(**kwargs)


def _human_twist(ee: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Simple simulated user: 10 * (goal - ee), z = 0, norm clipped to 0.25, then * 0.2."""
    u = 10.0 * (goal - ee)
    u[2] = 0.0
    n = np.linalg.norm(u)
    if n > 0.25:
        u *= 0.25 / n
    return np.concatenate([0.2 * u, np.zeros(3)])


def test_belief_moves_to_the_goal_the_user_heads_for():
    """Point mass at 40 Hz between two goals 0.2 m apart, user heading to B: p(B) > 0.9 by 2 s.

    Measured: p(B) = 0.86 at 1.0 s, 0.95 at 1.2 s, 0.99 (capped) from 1.6 s.
    """
    xy = [(0.025, 0.1), (0.225, 0.1)]
    goals = tuple(
        Goal(
            frame.paper_to_base(x, y),
            frame.paper_to_base(x, y, frame.TARGET_Z)[None],
            EE_QUAT[None],
        )
        for x, y in xy
    )
    policy = HindsightPolicy()
    policy.reset(Scene(goals))
    ee = frame.paper_to_base(0.125, 0.1, frame.TARGET_Z)
    goal_b = goals[1].targets[0]
    dt = 1.0 / 40.0
    t_over = None
    for i in range(80):  # 2 s
        twist = policy.act(ee, EE_QUAT, _human_twist(ee, goal_b), dt)
        ee = ee + twist[:3] * dt
        if t_over is None and policy.belief[1] > 0.9:
            t_over = (i + 1) * dt
    assert t_over is not None and t_over <= 2.0
    assert policy.belief[1] > 0.9
