"""Per-tick input bookkeeping of the arm node (pure, no ROS).

In lockstep the arm advances tick ``k`` only when the k-th human twist, the k-th robot twist
and the k-th belief have all arrived (FIFO per topic: reliable topics deliver in order);
in live mode it samples the latest of each at its own pace (sample-and-hold).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

__all__ = ["TickInputs", "TickSample"]


@dataclass(frozen=True)
class TickSample:
    """The inputs of one control tick.

    Attributes:
        user_twist (np.ndarray | None): (6,) human command [m/s, rad/s].
        robot_twist (np.ndarray): (6,) assistance command [m/s, rad/s].
        belief (np.ndarray | None): (n_goals,) assistance belief.
        belief_ns (int | None): stamp of that belief [ns] (= the tick's pose stamp).
    """

    user_twist: np.ndarray | None
    robot_twist: np.ndarray
    belief: np.ndarray | None
    belief_ns: int | None


class TickInputs:
    """FIFO (lockstep) or latest-value (live) store of the three per-tick inputs.

    Args:
        lockstep: FIFO pairing (True) or sample-and-hold (False).
        need_user: a human twist is required per tick (lockstep with a simulated human).
        need_belief: a belief is required per tick.
    """

    NAMES = ("user", "robot", "belief")

    def __init__(self, *, lockstep: bool, need_user: bool = True, need_belief: bool = True) -> None:
        self.lockstep = lockstep
        self.need_user = need_user
        self.need_belief = need_belief
        self._user: deque[np.ndarray] = deque()
        self._robot: deque[np.ndarray] = deque()
        self._belief: deque[tuple[np.ndarray, int]] = deque()
        self._last_user: np.ndarray | None = None
        self._last_robot: np.ndarray | None = None
        self._last_belief: tuple[np.ndarray, int] | None = None

    def clear(self) -> None:
        """Forget everything queued (start of an episode)."""
        self._user.clear()
        self._robot.clear()
        self._belief.clear()

    def push_user(self, twist: np.ndarray) -> None:
        """A human twist (6,) arrived."""
        self._last_user = twist
        if self.lockstep:
            self._user.append(twist)

    def push_robot(self, twist: np.ndarray) -> None:
        """A robot twist (6,) arrived."""
        self._last_robot = twist
        if self.lockstep:
            self._robot.append(twist)

    def push_belief(self, probabilities: np.ndarray, ns: int) -> None:
        """A belief (n,) stamped ``ns`` [ns] arrived (already filtered to this episode)."""
        self._last_belief = (probabilities, ns)
        if self.lockstep:
            self._belief.append((probabilities, ns))

    def missing(self) -> list[str]:
        """Names of the inputs the current lockstep tick still waits for."""
        out = []
        if self.need_user and not self._user:
            out.append("user")
        if not self._robot:
            out.append("robot")
        if self.need_belief and not self._belief:
            out.append("belief")
        return out

    def ready(self) -> bool:
        """Lockstep: every required input of the next tick is queued."""
        return not self.missing()

    def pop(self) -> TickSample:
        """Lockstep: take the oldest input of each queue.

        Raises:
            RuntimeError: not :meth:`ready`, or not in lockstep mode.
        """
        if not self.lockstep:
            raise RuntimeError("pop() is for lockstep; use latest() in live mode")
        if not self.ready():
            raise RuntimeError(f"pop() before ready(): waiting for {', '.join(self.missing())}")
        user = self._user.popleft() if self._user else None
        robot = self._robot.popleft()
        belief, ns = self._belief.popleft() if self._belief else (None, None)
        return TickSample(user, robot, belief, ns)

    def latest(self) -> TickSample:
        """Live: the latest input of each kind (zero twists before the first one)."""
        robot = self._last_robot if self._last_robot is not None else np.zeros(6)
        belief, ns = self._last_belief if self._last_belief is not None else (None, None)
        return TickSample(self._last_user, robot, belief, ns)
