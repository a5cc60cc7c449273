"""Quaternion math (xyzw, Hamilton product), the one place of it.

Two forms of the same formulas: vectorised numpy functions on (..., 4) arrays (tests, analysis,
the array paths) and scalar functions on 4-tuples of Python floats (``*_tuple``: the per-tick
paths of the policies and the arm, where numpy's per-call overhead dominates). The scalar ones
evaluate the same formulas in the same order, with no input checks.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Quat", "normalized_quats", "quat_angle_of_dot", "quat_conjugate", "quat_error_tuple", "quat_exp_tuple",
           "quat_multiply", "quat_multiply_tuple", "quat_normalized_tuple", "quaternion_angle", "rotate_quat",
           "rotate_quat_tuple", "rotation_vector_between", "rotation_vector_tuple"]


# --------------------------------------------------------------------------- numpy, (..., 4)
def normalized_quats(name: str, q) -> np.ndarray:
    """(..., 4) xyzw quaternions ``q`` as float64, each divided by its norm.

    Raises:
        ValueError: the last axis is not 4 long, or a quaternion is zero (names ``name``).
    """
    q = np.asarray(q, dtype=np.float64)
    if q.shape[-1:] != (4,):
        raise ValueError(f"{name}: expected shape (..., 4) xyzw, got {q.shape}")
    n = np.sqrt(np.sum(q * q, axis=-1, keepdims=True))
    if np.any(n == 0.0):
        raise ValueError(f"{name}: expected a non-zero quaternion, got norm 0")
    return q / n


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of (..., 4) xyzw quaternions -> (..., 4)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion) of (..., 4) xyzw -> (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def rotation_vector_between(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """Base-frame rotation vector ``r`` (axis * angle [rad], angle in [0, pi]) with
    ``exp(r) * q_from = q_to``; (..., 4) xyzw inputs -> (..., 3)."""
    rel = quat_multiply(normalized_quats("q_to", q_to), quat_conjugate(normalized_quats("q_from", q_from)))
    rel = np.where(rel[..., 3:] < 0.0, -rel, rel)  # shortest way round
    s = np.sqrt(np.sum(rel[..., :3] ** 2, axis=-1))
    angle = 2.0 * np.arctan2(s, rel[..., 3])
    safe = np.where(s > 0.0, s, 1.0)
    return np.where((s > 0.0)[..., None], rel[..., :3] * (angle / safe)[..., None], 0.0)


def quaternion_angle(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Angle [rad] in [0, pi] of the relative rotation between (..., 4) xyzw quaternions."""
    r = rotation_vector_between(q1, q2)
    return np.sqrt(np.sum(r * r, axis=-1))


def rotate_quat(q: np.ndarray, omega: np.ndarray, duration: float) -> np.ndarray:
    """Apply a base-frame angular velocity ``omega`` (3,) [rad/s] for ``duration`` [s] to
    ``q`` (4,) xyzw: ``exp(omega * duration) * q`` -> (4,)."""
    r = np.asarray(omega, dtype=np.float64) * float(duration)
    angle = float(np.linalg.norm(r))
    if angle == 0.0:
        return np.asarray(q, dtype=np.float64).copy()
    axis = r / angle
    dq = np.concatenate([axis * np.sin(angle / 2.0), [np.cos(angle / 2.0)]])
    out = quat_multiply(dq, q)
    return out / np.linalg.norm(out)


def quat_angle_of_dot(q1: np.ndarray, q2: np.ndarray) -> float:
    """Angle [rad] of the rotation between two unit (4,) xyzw quaternions, ``2 acos |q1 . q2|``."""
    dot = abs(float(np.dot(q1, q2)))
    return 2.0 * math.acos(min(1.0, dot))


# --------------------------------------------------------------------------- scalar, 4-tuples
Quat = tuple[float, float, float, float]


def quat_multiply_tuple(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a * b`` of xyzw quaternions given as 4-tuples of floats."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def rotate_quat_tuple(q: Quat, omega: tuple[float, float, float], duration: float) -> Quat:
    """Scalar :func:`rotate_quat`: ``exp(omega * duration) * q`` for a unit xyzw 4-tuple ``q``
    and a base-frame angular velocity ``omega`` [rad/s] (3-tuple), ``duration`` [s]."""
    rx, ry, rz = omega[0] * duration, omega[1] * duration, omega[2] * duration
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle == 0.0:
        return q
    s = math.sin(angle / 2.0)
    dq = ((rx / angle) * s, (ry / angle) * s, (rz / angle) * s, math.cos(angle / 2.0))
    x, y, z, w = quat_multiply_tuple(dq, q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / n, y / n, z / n, w / n)


def rotation_vector_tuple(q_to: Quat, q_from_conj: Quat) -> tuple[float, float, float, float]:
    """Scalar :func:`rotation_vector_between` and :func:`quaternion_angle`.

    Args:
        q_to: unit target orientation, xyzw 4-tuple.
        q_from_conj: conjugate ``(-x, -y, -z, w)`` of the unit start orientation.
    Returns:
        ``(rx, ry, rz, theta)``: the base-frame rotation vector (axis * angle [rad]) taking the
        start to ``q_to`` and its norm ``theta`` in [0, pi].
    """
    x, y, z, w = quat_multiply_tuple(q_to, q_from_conj)
    if w < 0.0:  # shortest way round
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if not s > 0.0:
        return 0.0, 0.0, 0.0, 0.0
    f = 2.0 * math.atan2(s, w) / s
    rx, ry, rz = x * f, y * f, z * f
    return rx, ry, rz, math.sqrt(rx * rx + ry * ry + rz * rz)


def quat_error_tuple(
    target: tuple[float, ...], current: tuple[float, ...]
) -> tuple[float, float, float]:
    """Rotation vector [rad] (base frame) of target * conj(current): rotates current onto target."""
    x, y, z, w = quat_multiply_tuple(target, (-current[0], -current[1], -current[2], current[3]))
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    k = 2.0 * math.atan2(s, w) / s
    return (k * x, k * y, k * z)


def quat_exp_tuple(wx: float, wy: float, wz: float) -> tuple[float, float, float, float]:
    """Unit quaternion of the rotation vector (wx, wy, wz) [rad]."""
    angle = math.sqrt(wx * wx + wy * wy + wz * wz)
    if angle < 1e-12:
        return (0.5 * wx, 0.5 * wy, 0.5 * wz, 1.0)
    s = math.sin(0.5 * angle) / angle
    return (s * wx, s * wy, s * wz, math.cos(0.5 * angle))


def quat_normalized_tuple(q: tuple[float, ...]) -> tuple[float, float, float, float]:
    """A non-zero xyzw 4-tuple divided by its norm (no check)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
