"""Reference cost / value / gradient of sa_qd_assist.policies.costs."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.policies import costs

# translation: LIN = 2.25, DELTA = 0.07, ADD = 0.2, quadratic multiplier 2.25 / 0.07 = 32.142857...
QUAD = 2.25 / 0.07


@pytest.mark.parametrize(
    ("d", "expected"),
    [
        (0.0, 0.02),  # 0.1 * (0 + 0.2)
        (0.035, 0.1325),  # 0.1 * (32.142857 * 0.035 + 0.2) = 0.1 * (1.125 + 0.2)
        (0.07, 0.245),  # 0.1 * (2.25 + 0.2): the two branches meet
        (0.1, 0.245),  # far: 0.1 * (2.25 + 0.2)
        (0.5, 0.245),
    ],
    ids=["at-target", "near", "switch", "far", "very-far"],
)
def test_translation_cost_reference(d, expected):
    assert costs.translation_cost(d) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    ("d", "expected"),
    [
        (0.0, 0.0),
        (0.035, 0.0266875),  # 0.5 * 32.142857 * 0.035^2 + 0.2 * 0.035 = 0.0196875 + 0.007
        (0.07, 0.09275),  # 0.5 * 32.142857 * 0.0049 + 0.014 = 0.07875 + 0.014
        (0.2, 0.41125),  # far: 2.45 * 0.2 - 2.25 * 0.07 * 0.5 = 0.49 - 0.07875
        (0.3, 0.65625),  # 2.45 * 0.3 - 0.07875 = 0.735 - 0.07875
    ],
    ids=["at-target", "near", "switch", "far", "far-2"],
)
def test_translation_value_reference(d, expected):
    assert costs.translation_value(d) == pytest.approx(expected, abs=1e-12)


def test_translation_value_far_formula_is_2_45_d_minus_offset():
    d = np.linspace(0.0701, 0.4, 50)
    np.testing.assert_allclose(costs.translation_value(d), 2.45 * d - 2.25 * 0.07 * 0.5, atol=1e-12)


def test_translation_value_and_cost_continuous_at_switch():
    eps = 1e-9
    lo, hi = 0.07 - eps, 0.07 + eps
    # value: 0.09275 from both sides (near 0.07875 + 0.014, far 0.1715 - 0.07875)
    assert costs.translation_value(lo) == pytest.approx(costs.translation_value(hi), abs=1e-8)
    # slope: 2.25 / 0.07 * 0.07 + 0.2 = 2.45 = far slope
    assert costs.translation_value_slope(lo) == pytest.approx(2.45, abs=1e-7)
    assert costs.translation_value_slope(hi) == pytest.approx(2.45, abs=1e-12)
    assert costs.translation_cost(lo) == pytest.approx(costs.translation_cost(hi), abs=1e-8)


@pytest.mark.parametrize(
    ("d", "cost", "value"),
    [
        (0.0, 0.245, 0.0),
        (0.035, 0.245, 0.08575),  # 2.45 * 0.035
        (0.2, 0.245, 0.49),  # 2.45 * 0.2
    ],
    ids=["at-target", "near", "far"],
)
def test_translation_nolinear_is_constant_cost_linear_value(d, cost, value):
    assert costs.translation_cost(d, linear=False) == pytest.approx(cost, abs=1e-12)
    assert costs.translation_value(d, linear=False) == pytest.approx(value, abs=1e-12)
    assert costs.translation_value_slope(d, linear=False) == pytest.approx(2.45, abs=1e-12)


def test_translation_vectorised_keeps_shape():
    d = np.array([[0.0, 0.035], [0.07, 0.2]])
    out = costs.translation_value(d)
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out, [[0.0, 0.0266875], [0.09275, 0.41125]], atol=1e-12)


def test_negative_distance_raises():
    with pytest.raises(ValueError, match="d: expected >= 0"):
        costs.translation_value(-0.1)


@pytest.mark.parametrize("linear", [True, False], ids=["linear", "nolinear"])
def test_translation_gradient_matches_finite_differences(linear):
    rng = np.random.default_rng(0)
    target = np.array([0.6, 0.05, 0.1])
    h = 1e-7
    # distances from 5 mm to 0.3 m: near and far zone
    for _ in range(40):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        pos = target + rng.uniform(0.005, 0.3) * direction
        grad = costs.translation_value_gradient(pos, target, linear=linear)
        fd = np.empty(3)
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            vp = costs.translation_value(np.linalg.norm(pos + e - target), linear=linear)
            vm = costs.translation_value(np.linalg.norm(pos - e - target), linear=linear)
            fd[i] = (vp - vm) / (2 * h)
        np.testing.assert_allclose(grad, fd, atol=1e-6)


def test_translation_gradient_zero_at_target_and_batched():
    target = np.array([0.6, 0.0, 0.1])
    np.testing.assert_array_equal(costs.translation_value_gradient(target, target), np.zeros(3))
    pos = np.array([[0.7, 0.0, 0.1], [0.63, 0.0, 0.1]])
    g = costs.translation_value_gradient(pos, target)
    # far: 2.45 along +x; near d = 0.03: 32.142857 * 0.03 + 0.2 = 1.164286 along +x
    np.testing.assert_allclose(g, [[2.45, 0, 0], [QUAD * 0.03 + 0.2, 0, 0]], atol=1e-12)


# rotation: LIN = 0.2, DELTA = pi/32, ADD = 0.01, all * 0.07
R_QUAD = 0.2 / (np.pi / 32)


@pytest.mark.parametrize(
    ("theta", "cost", "value"),
    [
        (0.0, 0.1 * 0.07 * 0.01, 0.0),
        (
            np.pi / 64,  # near
            0.1 * 0.07 * (R_QUAD * np.pi / 64 + 0.01),
            0.07 * (0.5 * R_QUAD * (np.pi / 64) ** 2 + 0.01 * np.pi / 64),
        ),
        (
            np.pi / 4,  # far: cost 0.1 * 0.07 * 0.21 = 0.00147
            0.00147,
            0.07 * (0.2 * np.pi / 4 - 0.2 * np.pi / 32 * 0.5 + 0.01 * np.pi / 4),
        ),
    ],
    ids=["aligned", "near", "far"],
)
def test_rotation_reference(theta, cost, value):
    assert costs.rotation_cost(theta) == pytest.approx(cost, abs=1e-12)
    assert costs.rotation_value(theta) == pytest.approx(value, abs=1e-12)


def test_rotation_value_continuous_at_switch():
    s = np.pi / 32
    assert costs.rotation_value(s - 1e-9) == pytest.approx(costs.rotation_value(s + 1e-9), abs=1e-9)
    # no-linear: 0.07 * 0.21 * theta
    assert costs.rotation_value(0.5, linear=False) == pytest.approx(0.07 * 0.21 * 0.5, abs=1e-12)


def _quat_z(angle: float) -> np.ndarray:
    return np.array([0.0, 0.0, np.sin(angle / 2), np.cos(angle / 2)])


def test_quaternion_angle():
    assert costs.quaternion_angle(_quat_z(0.0), _quat_z(0.3)) == pytest.approx(0.3, abs=1e-12)
    q = np.array([0.1, -0.3, 0.5, 0.8])
    q /= np.linalg.norm(q)
    assert costs.quaternion_angle(q, -q) == pytest.approx(0.0, abs=1e-7)  # same rotation
    # 350 degrees one way = 10 degrees the other
    assert costs.quaternion_angle(_quat_z(0.0), _quat_z(np.radians(350))) == pytest.approx(
        np.radians(10), abs=1e-12
    )


def test_rotate_quat_reaches_target_along_rotation_vector():
    q0 = np.array([0.0, 0.7071067811865476, 0.0, 0.7071067811865476])
    q1 = costs.quat_multiply(_quat_z(0.4), q0)
    r = costs.rotation_vector_between(q0, q1)
    np.testing.assert_allclose(r, [0, 0, 0.4], atol=1e-12)
    q = costs.rotate_quat(q0, r, 1.0)
    assert costs.quaternion_angle(q, q1) == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("linear", [True, False], ids=["linear", "nolinear"])
def test_rotation_gradient_matches_finite_differences(linear):
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(20):
        target = rng.normal(size=4)
        target /= np.linalg.norm(target)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        quat = costs.rotate_quat(target, axis, rng.uniform(0.02, 2.5))  # angle 0.02..2.5 rad
        grad = costs.rotation_value_gradient(quat, target, linear=linear)
        fd = np.empty(3)
        for i in range(3):
            e = np.zeros(3)
            e[i] = 1.0
            vp = costs.rotation_value(
                costs.quaternion_angle(costs.rotate_quat(quat, e, h), target), linear=linear
            )
            vm = costs.rotation_value(
                costs.quaternion_angle(costs.rotate_quat(quat, e, -h), target), linear=linear
            )
            fd[i] = (vp - vm) / (2 * h)
        np.testing.assert_allclose(grad, fd, atol=1e-6)


def test_damping_factor():
    np.testing.assert_allclose(costs.damping_factor([0.0, 0.01, 0.02, 0.5], 0.02), [0, 0.5, 1, 1])
