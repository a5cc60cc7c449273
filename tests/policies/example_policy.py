"""A small policy added exactly as docs/design.md's "Add a policy" says (used by the tests).

``act`` only (numpy arrays): :class:`~sa_qd_assist.policies.base.PolicyBase` derives the float
entry ``act_floats`` that the in-process episode loop calls. Plain Python, no rclpy: a worker
process can register it before it starts (:func:`register`).
"""

from __future__ import annotations

import numpy as np

from sa_qd_assist.core.scene import Scene
from sa_qd_assist.policies.base import PolicyBase
from sa_qd_assist.policies.registry import PolicyRow, register_policy

#: Its name in the policy table.
NAME = "test-damped-teleop"
#: Share of the user's translation passed on [-].
GAIN = 0.8


class DampedTeleop(PolicyBase):
    """No assistance: the user's twist scaled by :data:`GAIN` (translation), rotation as it
    is; the belief stays uniform. Counts its ``act`` calls (:attr:`ticks`)."""

    default_name = NAME

    def __init__(self, *, name: str | None = None) -> None:
        super().__init__(name=name)
        self._belief = np.zeros(0)
        self.ticks = 0

    def reset(self, scene: Scene) -> None:
        self._belief = np.full(scene.n_goals, 1.0 / scene.n_goals)
        self.ticks = 0

    def act(self, ee_pos: np.ndarray, ee_quat: np.ndarray, user_twist: np.ndarray, dt: float) -> np.ndarray:
        self.ticks += 1
        out = np.asarray(user_twist, dtype=np.float64).copy()
        out[:3] *= GAIN
        return out

    @property
    def belief(self) -> np.ndarray:
        return self._belief


#: Its row (what the in-tree registry.py would hold).
ROW = PolicyRow(DampedTeleop, "the user's twist, translation scaled by 0.8, no assistance (a test policy)")


def register() -> None:
    """Add the row to the policy table (for a process that is not a test, e.g. a worker)."""
    register_policy(NAME, ROW)
