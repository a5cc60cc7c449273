"""The assistance-policy interface and the factory of the named policies."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from sa_qd_assist.policies.blending import BlendingPolicy
from sa_qd_assist.policies.hindsight import HindsightPolicy

if TYPE_CHECKING:  # pragma: no cover
    from sa_qd_assist.core.scene import Scene

__all__ = ["POLICY_NAMES", "AssistancePolicy", "make_policy"]

#: Names accepted by :func:`make_policy`.
POLICY_NAMES: tuple[str, ...] = ("ho", "ho-nolinear", "blend-timid", "blend-aggressive", "ho-wrap",
                                 "blend-timid-paper", "blend-timid-direct")


@runtime_checkable
class AssistancePolicy(Protocol):
    """Shared-autonomy policy: ``reset(scene)`` once per episode, ``act`` once per control tick."""

    name: str

    def reset(self, scene: Scene) -> None:
        """Start an episode in ``scene`` (base frame)."""
        ...

    def act(
        self, ee_pos: np.ndarray, ee_quat: np.ndarray, user_twist: np.ndarray, dt: float
    ) -> np.ndarray:
        """ee_pos (3,) [m], ee_quat (4,) xyzw, user_twist (6,) [m/s, rad/s], dt [s]
        -> robot twist (6,) [m/s, rad/s], base frame."""
        ...

    @property
    def belief(self) -> np.ndarray:
        """(n_goals,) goal probabilities."""
        ...

    @property
    def alpha(self) -> float:
        """Blending arbitration weight of the robot; nan for hindsight optimization."""
        ...


def make_policy(name: str) -> AssistancePolicy:
    """A fresh policy by name, reference constants.

    Args:
        name: one of :data:`POLICY_NAMES`: ``'ho'`` (hindsight optimization), ``'ho-nolinear'``
            (without the near-goal linear cost zone), ``'blend-timid'``, ``'blend-aggressive'``
            (the authors' blending and obstacle policy); the other readings kept by name:
            ``'ho-wrap'`` (hindsight optimization going round an obstacle on the shortest
            wrapping path, with the potential-field push: sa-qd before issue 11),
            ``'blend-timid-paper'`` (the paper's text: ``alpha * robot + (1 - alpha) * user`` in
            all six dimensions, wrapping path and push: sa-qd's blend-timid before issue 11),
            ``'blend-timid-direct'`` (as blend-timid-paper, but the autonomous command ignores
            the obstacle: straight at the most probable goal, no wrapping, no push).
    Raises:
        ValueError: unknown name (the message lists the valid ones).
    """
    if name == "ho":
        return HindsightPolicy(linear=True)
    if name == "ho-nolinear":
        return HindsightPolicy(linear=False)
    if name == "blend-timid":
        return BlendingPolicy(mode="timid")
    if name == "blend-aggressive":
        return BlendingPolicy(mode="aggressive")
    if name == "ho-wrap":
        return HindsightPolicy(linear=True, obstacle_model="wrap", name="ho-wrap")
    if name == "blend-timid-paper":
        return BlendingPolicy(mode="timid", obstacle_model="wrap", semantics="paper-text", name="blend-timid-paper")
    if name == "blend-timid-direct":
        return BlendingPolicy(mode="timid", obstacle_aware=False, semantics="paper-text", name="blend-timid-direct")
    raise ValueError(f"policy name: expected one of {', '.join(POLICY_NAMES)}, got {name!r}")
