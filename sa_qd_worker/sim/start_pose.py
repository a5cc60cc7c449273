"""The arm's start pose: joint angles putting the grasp point at ``frame.start_position()``
with the orientation ``frame.EE_QUAT_XYZW``, solved once per arm by damped Newton steps from
the robot's home joints (:attr:`~.robots.RobotSpec.home_joints`)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_assist.core.quaternion import quat_error_tuple
from sa_qd_worker.sim.robots import JACO2

#: JACO2 seed of the start-pose IK (``robots.JACO2.home_joints``): the elbow-up branch (upper
#: arm forward at shoulder height, forearm folded back down, hand forward; fingers closing
#: horizontally). Refined at construction to ``frame.start_position()`` / ``frame.EE_QUAT_XYZW``.
START_SEED: tuple[float, ...] = JACO2.home_joints


def solve_start_pose(set_joint_state: Callable[[list[float], list[float]], None],
                     ee_link_pose: Callable[[], tuple[np.ndarray, tuple[float, float, float, float]]],
                     jacobian: Callable[[list[float]], np.ndarray],
                     limited: np.ndarray, lower: np.ndarray, upper: np.ndarray, *,
                     seed: tuple[float, ...] = START_SEED,
                     start_position: np.ndarray | None = None) -> np.ndarray:
    """Joint angles (n,) [rad] putting the grasp point at the start pose, from ``seed`` (n,):
    at ``start_position`` (3,) [m, base frame], default ``frame.start_position()``.

    Damped Newton iterations on the pose error (position and rotation vector), steps
    limited to 0.2 rad; revolute joints wrapped into their limits by 2 pi.
    """
    target_p = frame.start_position() if start_position is None else np.asarray(start_position, dtype=np.float64)
    target_q = tuple(float(v) for v in frame.EE_QUAT_XYZW)
    q = np.array(seed, dtype=np.float64)
    zeros = [0.0] * len(q)
    err = math.inf
    for _ in range(500):
        set_joint_state(q.tolist(), zeros)
        pos, quat = ee_link_pose()
        e = np.concatenate([target_p - pos, quat_error_tuple(target_q, quat)])
        err = float(np.linalg.norm(e))
        if err < 1e-12:
            break
        jac = jacobian(q.tolist())
        dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-8 * np.eye(6), e)
        q = q + dq * min(1.0, 0.2 / float(np.max(np.abs(dq))))
    q = np.where(limited & (q < lower), q + 2 * np.pi, q)
    q = np.where(limited & (q > upper), q - 2 * np.pi, q)
    q = np.where(limited, q, np.remainder(q + np.pi, 2 * np.pi) - np.pi)
    set_joint_state(q.tolist(), zeros)
    pos, quat = ee_link_pose()
    perr = float(np.linalg.norm(pos - target_p))
    aerr = float(np.linalg.norm(quat_error_tuple(target_q, quat)))
    if perr > 1e-6 or aerr > 1e-6 or np.any(q < lower) or np.any(q > upper):
        raise RuntimeError(
            "start pose: expected an IK solution within 1e-6 m/rad and joint limits, got "
            f"position error {perr:.3g} m, angle error {aerr:.3g} rad, q = {q.tolist()}"
        )
    return q
