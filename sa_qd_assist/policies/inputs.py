"""Checks of a policy's inputs: the per-tick ``act`` arguments and the shared constructor parameters.

The per-tick path works on Python floats and tuples (:data:`Vec3`, :data:`Quat`, :data:`Twist`):
:func:`act_inputs` validates the numpy arguments of ``act`` once into them.
"""

from __future__ import annotations

import math

import numpy as np

from sa_qd_assist.policies import obstacle_path

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Twist = tuple[float, float, float, float, float, float]


def as_vec(name: str, x: np.ndarray, n: int) -> np.ndarray:
    """``x`` as a float64 (n,) array; ValueError naming ``name`` for a bad shape or non-finite values."""
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite values, got {a}")
    return a


def _as_floats(name: str, x: np.ndarray, n: int) -> tuple[float, ...]:
    """``x`` as a tuple of ``n`` finite Python floats (the checks of :func:`as_vec`)."""
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {a.shape}")
    out = tuple(a.tolist())
    if not all(map(math.isfinite, out)):
        raise ValueError(f"{name}: expected finite values, got {a}")
    return out


def act_inputs(ee_pos, ee_quat, user_twist, dt) -> tuple[Vec3, Quat, Twist]:
    """Validate ``act`` arguments, as :func:`check_act_inputs`, into tuples of Python floats.

    Returns:
        ee_pos (3,), ee_quat (4,) normalised, user_twist (6,).
    Raises:
        ValueError: bad shape, non-finite values, a zero quaternion or dt <= 0.
    """
    p = _as_floats("ee_pos", ee_pos, 3)
    q = unit_quat(_as_floats("ee_quat", ee_quat, 4))
    u = _as_floats("user_twist", user_twist, 6)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: expected a finite value > 0 [s], got {dt!r}")
    return p, q, u


def unit_quat(q: tuple[float, ...]) -> Quat:
    """A finite xyzw 4-tuple of floats normalised (as ``act`` does); ValueError if it is zero."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n == 0.0:
        raise ValueError("ee_quat: expected a non-zero quaternion, got norm 0")
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def check_act_inputs(ee_pos, ee_quat, user_twist, dt) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate ``act`` arguments.

    Returns:
        float64 copies of ee_pos (3,), ee_quat (4,) normalised, user_twist (6,).
    Raises:
        ValueError: bad shape, non-finite values, a zero quaternion or dt <= 0.
    """
    p, q, u = act_inputs(ee_pos, ee_quat, user_twist, dt)
    return np.array(p), np.array(q), np.array(u)


def check_policy_params(
    action_apply_time: float,
    obstacle_margin: float,
    obstacle_push_speed: float,
    path_margin: float = obstacle_path.DEFAULT_MARGIN,
) -> None:
    """Validate shared policy parameters; raises ValueError naming the bad one."""
    if not action_apply_time > 0:
        raise ValueError(f"action_apply_time: expected > 0 [s], got {action_apply_time!r}")
    if not obstacle_margin >= 0:
        raise ValueError(f"obstacle_margin: expected >= 0 [m], got {obstacle_margin!r}")
    if not obstacle_push_speed >= 0:
        raise ValueError(f"obstacle_push_speed: expected >= 0 [m/s], got {obstacle_push_speed!r}")
    if not (math.isfinite(path_margin) and path_margin >= 0):
        raise ValueError(f"path_margin: expected a finite value >= 0 [m], got {path_margin!r}")
