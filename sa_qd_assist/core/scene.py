"""Geometry an assistance policy sees: goals with their grasp targets, and an obstacle.

Everything here is in the robot **base frame** (see :mod:`sa_qd_assist.core.frame`), metres,
quaternions as ``(x, y, z, w)``. Arrays are copied on construction and made read-only,
so a :class:`Scene` can be shared between the human model, the policy and the arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Goal", "Scene"]

#: Accepted deviation of a target quaternion's norm from 1.
_QUAT_NORM_TOL = 1e-6


def _frozen_array(value: object, shape: tuple[int | None, ...], name: str) -> np.ndarray:
    """Return a read-only float64 copy of ``value`` with the given shape (None = any size >= 1).

    Raises:
        ValueError: wrong shape or non-finite entries (message names ``name``).
    """
    arr = np.array(value, dtype=np.float64, copy=True)
    ok = arr.ndim == len(shape) and all(
        (want is None and got >= 1) or want == got
        for want, got in zip(shape, arr.shape, strict=False)
    )
    if not ok:
        want_txt = str(tuple("k" if s is None else s for s in shape)).replace("'", "")
        raise ValueError(f"{name}: expected shape {want_txt}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite values, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Goal:
    """One goal object (a bottle) and its grasp targets, base frame.

    Attributes:
        position (np.ndarray): (3,) bottle base position on the table [m].
        targets (np.ndarray): (k,3) end-effector target positions for grasping it [m], k >= 1.
        target_quats (np.ndarray): (k,4) end-effector target orientations, unit (x, y, z, w)
            quaternions, one per target.

    Raises:
        ValueError: wrong shapes, non-finite values, ``targets`` and ``target_quats``
            with different k, or a quaternion whose norm is not 1 (within 1e-6).
    """

    position: np.ndarray
    targets: np.ndarray
    target_quats: np.ndarray

    def __post_init__(self) -> None:
        position = _frozen_array(self.position, (3,), "Goal.position")
        targets = _frozen_array(self.targets, (None, 3), "Goal.targets")
        quats = _frozen_array(self.target_quats, (None, 4), "Goal.target_quats")
        if quats.shape[0] != targets.shape[0]:
            raise ValueError(
                f"Goal.target_quats: expected {targets.shape[0]} quaternions (one per target), "
                f"got {quats.shape[0]}"
            )
        norms = np.linalg.norm(quats, axis=1)
        if np.any(np.abs(norms - 1.0) > _QUAT_NORM_TOL):
            raise ValueError(
                f"Goal.target_quats: expected unit quaternions, got norms {norms.tolist()}"
            )
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "targets", targets)
        object.__setattr__(self, "target_quats", quats)

    @property
    def n_targets(self) -> int:
        """Number of grasp targets k."""
        return int(self.targets.shape[0])


@dataclass(frozen=True, eq=False)
class Scene:
    """Goals and an optional spherical obstacle, base frame.

    Attributes:
        goals (tuple[Goal, ...]): at least one goal; index i is goal i of the scenario.
        obstacle_center (np.ndarray | None): (3,) sphere centre [m], or None without obstacle.
        obstacle_radius (float): sphere radius [m]; > 0 with an obstacle, 0.0 without.

    Raises:
        ValueError: no goals, a non-Goal entry, a bad centre shape, or a radius that does
            not match the presence of the obstacle.
    """

    goals: tuple[Goal, ...]
    obstacle_center: np.ndarray | None = None
    obstacle_radius: float = 0.0

    def __post_init__(self) -> None:
        goals = tuple(self.goals)
        if len(goals) < 1:
            raise ValueError("Scene.goals: expected at least 1 goal, got 0")
        for i, goal in enumerate(goals):
            if not isinstance(goal, Goal):
                raise ValueError(f"Scene.goals[{i}]: expected a Goal, got {type(goal).__name__}")
        radius = float(self.obstacle_radius)
        if self.obstacle_center is None:
            if radius != 0.0:
                raise ValueError(
                    f"Scene.obstacle_radius: expected 0.0 without an obstacle, got {radius}"
                )
            center = None
        else:
            center = _frozen_array(self.obstacle_center, (3,), "Scene.obstacle_center")
            if not (np.isfinite(radius) and radius > 0.0):
                raise ValueError(
                    f"Scene.obstacle_radius: expected a finite value > 0, got {radius}"
                )
        object.__setattr__(self, "goals", goals)
        object.__setattr__(self, "obstacle_center", center)
        object.__setattr__(self, "obstacle_radius", radius)

    @property
    def n_goals(self) -> int:
        """Number of goals."""
        return len(self.goals)

    @property
    def has_obstacle(self) -> bool:
        """True when the scene holds a spherical obstacle."""
        return self.obstacle_center is not None
