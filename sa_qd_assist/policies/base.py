"""The assistance-policy interface and the base class every policy derives from.

One interface, two entries: ``act`` takes numpy arrays (what the ROS assistance node and
the traced episode loop call), ``act_floats`` takes already validated Python floats (what the
untraced in-process episode loop calls, :func:`sa_qd_worker.sim.episode.run_episode`). A
policy implements one of them and :class:`PolicyBase` derives the other: a new policy
written with ``act`` only runs on both paths; the reference policies implement
``act_floats`` (their scalar per-tick path) and get ``act`` from it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from sa_qd_assist.policies.inputs import Quat, Twist, Vec3, act_inputs

if TYPE_CHECKING:  # pragma: no cover
    from sa_qd_assist.core.scene import Scene

__all__ = ["AssistancePolicy", "PolicyBase"]


@runtime_checkable
class AssistancePolicy(Protocol):
    """Shared-autonomy policy: ``reset(scene)`` once per episode, ``act`` (or its float entry
    ``act_floats``) once per control tick."""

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

    def act_floats(self, p: Vec3, q: Quat, u: Twist, dt: float) -> Sequence[float]:
        """:meth:`act` on validated Python floats: ``p`` (3,) [m], ``q`` (4,) unit xyzw,
        ``u`` (6,) [m/s, rad/s], ``dt`` > 0 [s] -> twist (6,) floats."""
        ...

    @property
    def belief(self) -> np.ndarray:
        """(n_goals,) goal probabilities."""
        ...

    @property
    def alpha(self) -> float:
        """Blending arbitration weight of the robot; nan for hindsight optimization."""
        ...


class PolicyBase:
    """The lifecycle of :class:`AssistancePolicy` a policy shares.

    A subclass sets :attr:`default_name`, implements ``reset`` and ``belief`` and at least one
    of ``act`` (numpy arrays) and ``act_floats`` (Python floats); the base derives the other
    one (a subclass implementing neither fails at class creation). ``alpha`` is nan unless
    the subclass says otherwise.

    Args:
        name: policy name; default :attr:`default_name`.
    """

    #: name of the policy when none is given
    default_name: str = "policy"

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if cls.act is PolicyBase.act and cls.act_floats is PolicyBase.act_floats:
            raise TypeError(f"{cls.__name__}: implement act() or act_floats() (PolicyBase derives the other)")

    def __init__(self, *, name: str | None = None) -> None:
        self.name = name if name is not None else self.default_name

    def reset(self, scene: Scene) -> None:
        """Start an episode in ``scene`` (base frame)."""
        raise NotImplementedError

    def _check_reset(self) -> None:
        """Raise RuntimeError when ``act`` is called before ``reset`` (no check by default)."""

    def act(
        self, ee_pos: np.ndarray, ee_quat: np.ndarray, user_twist: np.ndarray, dt: float
    ) -> np.ndarray:
        """One control tick: :meth:`act_floats` on the validated inputs.

        Args:
            ee_pos: (3,) end-effector position [m], base frame.
            ee_quat: (4,) end-effector orientation, xyzw, base frame.
            user_twist: (6,) user command [m/s, rad/s], base frame.
            dt: control period [s] (> 0).
        Returns:
            (6,) float64 robot twist [m/s, rad/s], base frame.
        Raises:
            RuntimeError: called before ``reset``.
            ValueError: badly shaped or non-finite inputs, a zero quaternion, dt <= 0.
        """
        self._check_reset()
        p, q, u = act_inputs(ee_pos, ee_quat, user_twist, dt)
        return np.array(self.act_floats(p, q, u, dt), dtype=np.float64)

    def act_floats(self, p: Vec3, q: Quat, u: Twist, dt: float) -> Sequence[float]:
        """:meth:`act` on validated Python floats (see :func:`~sa_qd_assist.policies.inputs.act_inputs`):
        ``p`` (3,) [m], ``q`` (4,) unit xyzw, ``u`` (6,) [m/s, rad/s], ``dt`` [s] -> (6,) floats.
        By default :meth:`act` on float64 arrays of them."""
        twist = self.act(np.array(p, dtype=np.float64), np.array(q, dtype=np.float64),
                         np.array(u, dtype=np.float64), dt)
        return np.asarray(twist, dtype=np.float64).tolist()

    @property
    def belief(self) -> np.ndarray:
        """(n_goals,) goal probabilities."""
        raise NotImplementedError

    @property
    def alpha(self) -> float:
        """Blending arbitration weight of the robot; nan when the policy does not blend."""
        return float("nan")
