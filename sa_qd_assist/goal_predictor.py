"""Goal prediction of the hindsight-optimization reference (Boltzmann likelihood, beta = 1)."""

from __future__ import annotations

import numpy as np

#: Reference cap on any goal's probability.
MAX_PROB_ANY_GOAL: float = 0.99


def _logsumexp(x: np.ndarray) -> float:
    m = float(np.max(x))
    return m + float(np.log(np.sum(np.exp(x - m))))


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
        self._log_p = np.empty(self._n, dtype=np.float64)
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
        self._log_p[:] = -np.log(self._n)

    @property
    def log_probabilities(self) -> np.ndarray:
        """(n_goals,) log probabilities (a copy)."""
        return self._log_p.copy()

    @property
    def probabilities(self) -> np.ndarray:
        """(n_goals,) probabilities summing to 1 (a copy)."""
        return np.exp(self._log_p)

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
        log_p = self._log_p - (q - v)
        log_p -= _logsumexp(log_p)
        self._log_p = self._clip(log_p)
        return self.probabilities

    def _clip(self, log_p: np.ndarray) -> np.ndarray:
        if self._n == 1:
            return np.zeros(1)
        i = int(np.argmax(log_p))
        log_max = np.log(self._max_prob)
        if log_p[i] <= log_max:
            return log_p
        excess = float(np.exp(log_p[i])) - self._max_prob
        out = np.logaddexp(log_p, np.log(excess / (self._n - 1)))
        out[i] = log_max
        return out
