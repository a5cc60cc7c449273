"""Reference per-target cost, value (cost-to-go) and value gradient.

Constants and formulas follow the public hindsight-optimization reference
(the authors' ada_assistance_policy code, repository icaros-usc/dsas). The translation term is a Huber-like
function of the distance ``d`` [m] to a target position:

    cost per step  c(d) = T * (LIN + ADD)                    d >  DELTA
                   c(d) = T * (LIN / DELTA * d + ADD)        d <= DELTA
    value          V(d) = LIN * d - LIN * DELTA / 2 + ADD * d    d >  DELTA
                   V(d) = (LIN / DELTA) / 2 * d**2 + ADD * d     d <= DELTA

with ``LIN = 2.25``, ``DELTA = 0.07`` m, ``ADD = 0.2`` and the apply time ``T = 0.1`` s, so the
far value is ``2.45 * d - 0.07875``. Continuity at ``d = DELTA`` (checked in the tests):
near ``0.5 * 32.142857 * 0.0049 + 0.2 * 0.07 = 0.07875 + 0.014 = 0.09275``, far
``2.45 * 0.07 - 0.07875 = 0.09275``: the reference's value is exactly continuous (and so is
its slope, ``2.45`` on both sides, and the per-step cost, ``0.245``). The rotation term has the
same shape in the angle ``theta`` [rad] with ``LIN = 0.20``, ``DELTA = pi/32``, ``ADD = 0.01``,
all scaled by ``ROTATION_MULTIPLIER = 0.07``.

``linear=False`` ("ho-nolinear", the paper's "removing the linear term"): the near-goal zone
whose per-step cost falls linearly with the distance is removed, so the far (constant
per-step cost) branch holds everywhere: ``c(d) = T * (LIN + ADD)`` and ``V(d) = (LIN + ADD) * d``
(slope ``2.45`` for translation, ``0.07 * 0.21`` for rotation, down to ``d = 0``). The
reference's constant offset ``-LIN * DELTA / 2`` is dropped so that ``V(0) = 0``; a constant
shift changes neither ``Q - V``, nor the gradient, nor which target has the lowest value.
The switch applies to the translation and the rotation terms alike.

All public functions are vectorised: distances and angles broadcast, positions and quaternions
carry their coordinates on the last axis. Quaternions are ``(x, y, z, w)``.

The per-tick code of the policies uses the scalar fast paths at the end of this module
(:class:`HuberTerm`, :func:`rotate_quat_tuple`, :func:`rotation_vector_tuple`): plain Python
floats and tuples, no input checks (the policies validate their inputs once, in ``act``), the
same formulas evaluated in the same order as the vectorised functions, so the results agree
with them to the last bit or two (numpy's SIMD ``arctan2`` / ``sin`` / ``cos`` may differ from
:mod:`math`'s by an ulp).
"""

from __future__ import annotations

import numpy as np

from sa_qd_assist.core.quaternion import (  # noqa: F401  (re-exported: the costs' quaternion helpers)
    Quat,
    quat_conjugate,
    quat_multiply,
    quat_multiply_tuple,
    quaternion_angle,
    rotate_quat,
    rotate_quat_tuple,
    rotation_vector_between,
    rotation_vector_tuple,
)

#: Time for which the user's action is applied to predict the next state [s]; also the
#: factor of the per-step cost.
ACTION_APPLY_TIME: float = 0.1

TRANSLATION_LINEAR_MULTIPLIER: float = 2.25
TRANSLATION_DELTA_SWITCH: float = 0.07  # [m]
TRANSLATION_CONSTANT_ADD: float = 0.2
TRANSLATION_QUADRATIC_MULTIPLIER: float = TRANSLATION_LINEAR_MULTIPLIER / TRANSLATION_DELTA_SWITCH
TRANSLATION_LINEAR_COST_SUBTRACT: float = (
    TRANSLATION_LINEAR_MULTIPLIER * TRANSLATION_DELTA_SWITCH * 0.5
)

ROTATION_LINEAR_MULTIPLIER: float = 0.20
ROTATION_DELTA_SWITCH: float = np.pi / 32.0  # [rad]
ROTATION_CONSTANT_ADD: float = 0.01
ROTATION_MULTIPLIER: float = 0.07
ROTATION_QUADRATIC_MULTIPLIER: float = ROTATION_LINEAR_MULTIPLIER / ROTATION_DELTA_SWITCH
ROTATION_LINEAR_COST_SUBTRACT: float = ROTATION_LINEAR_MULTIPLIER * ROTATION_DELTA_SWITCH * 0.5

#: Divisors turning a value gradient into a robot action (translation [m/s], rotation [rad/s]).
ROBOT_TRANSLATION_COST_MULTIPLIER: float = 40.0
ROBOT_ROTATION_COST_MULTIPLIER: float = 0.05

#: Inside these the action is scaled down linearly to zero at the target.
TRANSLATION_DAMPING_DISTANCE: float = 0.02  # [m]
ROTATION_DAMPING_ANGLE: float = np.pi / 12.0  # [rad]


# --------------------------------------------------------------------------- generic Huber


def _huber_cost(x, lin: float, delta: float, add: float, linear: bool, apply_time: float):
    x = np.asarray(x, dtype=np.float64)
    far = apply_time * (lin + add)
    if not linear:
        return np.full_like(x, far)
    return np.where(x > delta, far, apply_time * (lin / delta * x + add))


def _huber_value(x, lin: float, delta: float, add: float, linear: bool):
    x = np.asarray(x, dtype=np.float64)
    if not linear:
        return (lin + add) * x
    near = (lin / delta) / 2.0 * x**2 + add * x
    far = lin * x - lin * delta * 0.5 + add * x
    return np.where(x <= delta, near, far)


def _huber_slope(x, lin: float, delta: float, add: float, linear: bool):
    x = np.asarray(x, dtype=np.float64)
    if not linear:
        return np.full_like(x, lin + add)
    return np.where(x <= delta, lin / delta * x + add, lin + add)


def _check_nonnegative(name: str, x) -> None:
    if np.any(np.asarray(x) < 0):
        raise ValueError(f"{name}: expected >= 0, got min {np.min(x)}")


# --------------------------------------------------------------------------- translation


def translation_cost(
    d, *, linear: bool = True, apply_time: float = ACTION_APPLY_TIME
) -> np.ndarray:
    """Per-step translation cost at distance ``d`` [m] (array-like, any shape) -> same shape."""
    _check_nonnegative("d", d)
    return _huber_cost(
        d,
        TRANSLATION_LINEAR_MULTIPLIER,
        TRANSLATION_DELTA_SWITCH,
        TRANSLATION_CONSTANT_ADD,
        linear,
        apply_time,
    )


def translation_value(d, *, linear: bool = True) -> np.ndarray:
    """Translation cost-to-go at distance ``d`` [m] (array-like, any shape) -> same shape."""
    _check_nonnegative("d", d)
    return _huber_value(
        d, TRANSLATION_LINEAR_MULTIPLIER, TRANSLATION_DELTA_SWITCH, TRANSLATION_CONSTANT_ADD, linear
    )


def translation_value_slope(d, *, linear: bool = True) -> np.ndarray:
    """dV/dd of the translation value [1/m] at distance ``d`` [m] -> same shape as ``d``."""
    _check_nonnegative("d", d)
    return _huber_slope(
        d, TRANSLATION_LINEAR_MULTIPLIER, TRANSLATION_DELTA_SWITCH, TRANSLATION_CONSTANT_ADD, linear
    )


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    safe = np.where(n > 0.0, n, 1.0)
    return np.where(n > 0.0, v / safe, 0.0), n[..., 0]


def translation_value_gradient(
    pos: np.ndarray, target: np.ndarray, *, linear: bool = True
) -> np.ndarray:
    """Gradient of the Euclidean translation value wrt the position.

    Args:
        pos: (..., 3) end-effector position(s) [m].
        target: (..., 3) target position(s) [m] (broadcast against ``pos``).
        linear: keep the near-goal linear zone (reference) or not.
    Returns:
        (..., 3) gradient dV/dpos; zero at the target itself.
    """
    diff = np.asarray(pos, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    if diff.shape[-1] != 3:
        raise ValueError(f"pos/target: expected last axis 3, got shape {diff.shape}")
    u, d = _unit(diff)
    return translation_value_slope(d, linear=linear)[..., None] * u


# --------------------------------------------------------------------------- rotation


def rotation_cost(
    theta, *, linear: bool = True, apply_time: float = ACTION_APPLY_TIME
) -> np.ndarray:
    """Per-step rotation cost at angle ``theta`` [rad] (array-like) -> same shape."""
    _check_nonnegative("theta", theta)
    return ROTATION_MULTIPLIER * _huber_cost(
        theta,
        ROTATION_LINEAR_MULTIPLIER,
        ROTATION_DELTA_SWITCH,
        ROTATION_CONSTANT_ADD,
        linear,
        apply_time,
    )


def rotation_value(theta, *, linear: bool = True) -> np.ndarray:
    """Rotation cost-to-go at angle ``theta`` [rad] (array-like) -> same shape."""
    _check_nonnegative("theta", theta)
    return ROTATION_MULTIPLIER * _huber_value(
        theta, ROTATION_LINEAR_MULTIPLIER, ROTATION_DELTA_SWITCH, ROTATION_CONSTANT_ADD, linear
    )


def rotation_value_slope(theta, *, linear: bool = True) -> np.ndarray:
    """dV/dtheta of the rotation value [1/rad] at angle ``theta`` [rad] -> same shape."""
    _check_nonnegative("theta", theta)
    return ROTATION_MULTIPLIER * _huber_slope(
        theta, ROTATION_LINEAR_MULTIPLIER, ROTATION_DELTA_SWITCH, ROTATION_CONSTANT_ADD, linear
    )


def rotation_value_gradient(
    quat: np.ndarray, target_quat: np.ndarray, *, linear: bool = True
) -> np.ndarray:
    """Gradient of the rotation value wrt a small base-frame rotation applied to ``quat``.

    Moving along the rotation vector towards the target lowers the angle at unit rate, so the
    gradient is ``-V'(theta) * axis``.

    Args:
        quat: (..., 4) current orientation(s), xyzw.
        target_quat: (..., 4) target orientation(s), xyzw.
    Returns:
        (..., 3) gradient [1/rad]; zero when aligned.
    """
    r = rotation_vector_between(quat, target_quat)
    axis, theta = _unit(r)
    return -rotation_value_slope(theta, linear=linear)[..., None] * axis


def damping_factor(x, limit: float) -> np.ndarray:
    """Action scale ``min(1, x / limit)`` for a distance or angle ``x`` (array-like)."""
    x = np.asarray(x, dtype=np.float64)
    return np.minimum(1.0, x / limit)


# --------------------------------------------------------------------------- scalar fast paths
# Used once per target and control tick by the policies: Python floats and tuples (much faster
# than numpy on 3- and 4-vectors), no input checks. Same formulas, same evaluation order as the
# vectorised functions above.


class HuberTerm:
    """Scalar per-step cost, value and slope of one term (translation or rotation).

    Args:
        lin, delta, add: the term's constants (``*_LINEAR_MULTIPLIER``, ``*_DELTA_SWITCH``,
            ``*_CONSTANT_ADD``).
        scale: overall factor (1 for translation, ``ROTATION_MULTIPLIER`` for rotation).
        linear: keep the near-goal linear zone.
        apply_time: factor of the per-step cost [s].
    """

    __slots__ = ("_add", "_delta", "_far_cost", "_far_slope", "_half_quad", "_lin", "_linear", "_quad",
                 "_scale", "_sub", "_time")

    def __init__(self, lin: float, delta: float, add: float, scale: float, *, linear: bool,
                 apply_time: float) -> None:
        self._lin, self._delta, self._add, self._scale = lin, delta, add, scale
        self._linear = bool(linear)
        self._time = apply_time
        self._quad = lin / delta
        self._half_quad = (lin / delta) / 2.0
        self._sub = lin * delta * 0.5
        self._far_cost = scale * (apply_time * (lin + add))
        self._far_slope = scale * (lin + add)

    def value(self, x: float) -> float:
        """Cost-to-go at ``x`` >= 0 (distance [m] or angle [rad])."""
        if not self._linear:
            return self._scale * ((self._lin + self._add) * x)
        if x <= self._delta:
            return self._scale * (self._half_quad * (x * x) + self._add * x)
        return self._scale * (self._lin * x - self._sub + self._add * x)

    def cost(self, x: float) -> float:
        """Per-step cost at ``x`` >= 0."""
        if not self._linear or x > self._delta:
            return self._far_cost
        return self._scale * (self._time * (self._quad * x + self._add))

    def slope(self, x: float) -> float:
        """dV/dx at ``x`` >= 0."""
        if not self._linear or x > self._delta:
            return self._far_slope
        return self._scale * (self._quad * x + self._add)


def translation_term(*, linear: bool = True, apply_time: float = ACTION_APPLY_TIME) -> HuberTerm:
    """Scalar version of :func:`translation_cost` / ``_value`` / ``_value_slope``."""
    return HuberTerm(TRANSLATION_LINEAR_MULTIPLIER, TRANSLATION_DELTA_SWITCH, TRANSLATION_CONSTANT_ADD, 1.0,
                     linear=linear, apply_time=apply_time)


def rotation_term(*, linear: bool = True, apply_time: float = ACTION_APPLY_TIME) -> HuberTerm:
    """Scalar version of :func:`rotation_cost` / ``_value`` / ``_value_slope``."""
    return HuberTerm(ROTATION_LINEAR_MULTIPLIER, ROTATION_DELTA_SWITCH, ROTATION_CONSTANT_ADD,
                     ROTATION_MULTIPLIER, linear=linear, apply_time=apply_time)
