"""Goal prediction of the hindsight-optimization reference (Boltzmann likelihood, beta = 1).

The state is a handful of log probabilities (one per goal, at most 3 in sa-qd), updated every
control tick, so it is kept as a list of Python floats and updated with :mod:`math` (numpy's
per-call overhead dominates at this size); the public properties return numpy arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: Reference cap on any goal's probability.
MAX_PROB_ANY_GOAL: float = 0.99

_LOG2: float = math.log(2.0)


def _logsumexp(x: Sequence[float]) -> float:
    m = max(x)
    return m + math.log(sum([math.exp(v - m) for v in x]))


def _logaddexp(x: float, y: float) -> float:
    """``log(exp(x) + exp(y))``, evaluated as ``numpy.logaddexp`` does."""
    if x == y:
        return x + _LOG2
    d = x - y
    if d > 0.0:
        return x + math.log1p(math.exp(-d))
    return y + math.log1p(math.exp(d))


class GoalPredictor:
    """Distribution over ``n_goals`` goals updated from Q and V values each control tick.

    ``update`` does ``log p(g) -= Q_g - V_g``, normalises with logsumexp, then clips: a
    probability above ``max_prob`` is capped at it and the excess is spread evenly over the
    other goals (in probability space, so the result sums to 1). With one goal the
    probability is always ``[1.0]``: there is nothing to spread the excess to, so no clipping.

    Args:
        n_goals: number of goals, >= 1.
        max_prob: cap on any goal's probability, in [0.5, 1] (the cap is applied once, to
            the most probable goal; from 0.5 up no other goal can then exceed it).
    Raises:
        ValueError: n_goals < 1 or max_prob outside [0.5, 1].
    """

    def __init__(self, n_goals: int, *, max_prob: float = MAX_PROB_ANY_GOAL) -> None:
        if int(n_goals) != n_goals or n_goals < 1:
            raise ValueError(f"n_goals: expected an integer >= 1, got {n_goals!r}")
        if not 0.5 <= max_prob <= 1.0:
            raise ValueError(f"max_prob: expected in [0.5, 1], got {max_prob!r}")
        self._n = int(n_goals)
        self._max_prob = float(max_prob)
        self._log_max = float(np.log(self._max_prob))
        self._log_p: list[float] = []  # (n_goals,) log probabilities
        self._p: list[float] = []  # (n_goals,) their exp
        self.reset()

    @property
    def n_goals(self) -> int:
        """Number of goals."""
        return self._n

    @property
    def max_prob(self) -> float:
        """Cap on any goal's probability."""
        return self._max_prob

    def reset(self) -> None:
        """Back to the uniform prior, log p = log(1 / n_goals)."""
        self._set([-float(np.log(self._n))] * self._n)

    def _set(self, log_p: list[float]) -> None:
        self._log_p = log_p
        self._p = [math.exp(v) for v in log_p]

    @property
    def log_probabilities(self) -> np.ndarray:
        """(n_goals,) log probabilities (a copy)."""
        return np.array(self._log_p)

    @property
    def probabilities(self) -> np.ndarray:
        """(n_goals,) probabilities summing to 1 (a copy)."""
        return np.array(self._p)

    @property
    def probability_list(self) -> list[float]:
        """(n_goals,) probabilities as a list of floats (a copy; same values as ``probabilities``)."""
        return list(self._p)

    def update(self, q_values: np.ndarray, v_values: np.ndarray) -> np.ndarray:
        """One Bayesian update.

        Args:
            q_values: (n_goals,) Q of each goal for the user's action.
            v_values: (n_goals,) V of each goal at the current state.
        Returns:
            (n_goals,) updated probabilities.
        Raises:
            ValueError: wrong shapes or non-finite values.
        """
        q = np.asarray(q_values, dtype=np.float64)
        v = np.asarray(v_values, dtype=np.float64)
        for name, a in (("q_values", q), ("v_values", v)):
            if a.shape != (self._n,):
                raise ValueError(f"{name}: expected shape ({self._n},), got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name}: expected finite values, got {a}")
        self._update(q.tolist(), v.tolist())
        return self.probabilities

    def update_lists(self, q_values: Sequence[float], v_values: Sequence[float]) -> list[float]:
        """:meth:`update` for per-tick callers: (n_goals,) sequences of floats, shapes not checked.

        Returns:
            (n_goals,) updated probabilities as a list of floats.
        Raises:
            ValueError: non-finite values.
        """
        if not all(map(math.isfinite, q_values)):
            raise ValueError(f"q_values: expected finite values, got {np.asarray(q_values)}")
        if not all(map(math.isfinite, v_values)):
            raise ValueError(f"v_values: expected finite values, got {np.asarray(v_values)}")
        self._update(q_values, v_values)
        return list(self._p)

    def _update(self, q_values: Sequence[float], v_values: Sequence[float]) -> None:
        """``log p -= Q - V``, logsumexp-normalised, then :meth:`_clip` (one pass, inlined)."""
        log_p = [lp - (q - v) for lp, q, v in zip(self._log_p, q_values, v_values, strict=True)]
        m = max(log_p)
        norm = m + math.log(sum([math.exp(v - m) for v in log_p]))  # _logsumexp(log_p)
        log_p = self._clip([lp - norm for lp in log_p])
        self._log_p = log_p  # as _set(log_p)
        self._p = [math.exp(v) for v in log_p]

    def _clip(self, log_p: list[float]) -> list[float]:
        if self._n == 1:
            return [0.0]
        top = max(log_p)
        if top <= self._log_max:
            return log_p
        i = log_p.index(top)  # first maximum, as numpy.argmax
        log_share = math.log((math.exp(top) - self._max_prob) / (self._n - 1))
        out = [_logaddexp(lp, log_share) for lp in log_p]
        out[i] = self._log_max
        return out
