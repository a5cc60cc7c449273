"""The surrogate of the surrogate-assisted search: a tree ensemble with its own spread.

scikit-learn's ``ExtraTreesRegressor`` (CPU only, already in the environment as a
dependency of pyribs; no GPU libraries), multi-output: the assessment [s] and every
measure that needs an episode (rationality, collision), each column scaled to unit range
before fitting so no target dominates the splits. The ensemble's own spread gives the
uncertainty: ``std`` is the standard deviation of the trees' predictions.

Chosen by measurement (3,000 random scenarios of distance-variation with 2 goals, HO;
train on the first n, test on the last 1,000): with the relative-goal features of
:func:`~sa_qd_master.search.exact_measures.model_features`, R^2 0.70 from 200 training
scenarios, against 0.58 on the raw parameters; a random forest 0.68, histogram gradient
boosting 0.71 at 70x the fitting time.

Deterministic: ``random_state`` fixed, ``n_jobs=1``, the training rows in evaluation-id order.
"""

from __future__ import annotations

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor

__all__ = ["TreeEnsemble"]


class TreeEnsemble:
    """Extremely randomised trees over ``features (n, f)`` -> ``targets (n, k)``.

    Args:
        n_trees: Number of trees (>= 2, for a spread).
        seed: ``random_state`` of the ensemble.
        min_samples_leaf: Smallest leaf (1 = every training point is fit exactly).
    """

    def __init__(self, *, n_trees: int = 64, seed: int = 0, min_samples_leaf: int = 1) -> None:
        if n_trees < 2:
            raise ValueError(f"n_trees: expected >= 2, got {n_trees}")
        self._forest = ExtraTreesRegressor(n_estimators=n_trees, min_samples_leaf=min_samples_leaf,
                                           random_state=seed, n_jobs=1)
        self._lo: np.ndarray | None = None
        self._scale: np.ndarray | None = None

    def fit(self, features: np.ndarray, targets: np.ndarray) -> TreeEnsemble:
        """Fit on ``features (n, f)`` and ``targets (n, k)`` (n >= 2)."""
        features = np.asarray(features, dtype=float)
        targets = np.asarray(targets, dtype=float).reshape(len(features), -1)
        if len(features) < 2:
            raise ValueError(f"fit: expected >= 2 rows, got {len(features)}")
        self._lo = targets.min(axis=0)
        span = targets.max(axis=0) - self._lo
        self._scale = np.where(span > 0, span, 1.0)
        scaled = (targets - self._lo) / self._scale
        self._forest.fit(features, scaled[:, 0] if scaled.shape[1] == 1 else scaled)
        return self

    def predict(self, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(mean (n, k), std (n, k))`` in the targets' units."""
        if self._lo is None or self._scale is None:
            raise RuntimeError("predict: the ensemble is not fitted")
        # The trees' own Cython predict on float32 rows, as DecisionTreeRegressor.predict
        # calls it after its input checks (those checks were 3/4 of the model search's time).
        rows = np.ascontiguousarray(features, dtype=np.float32)
        per_tree = np.stack([t.tree_.predict(rows) for t in self._forest.estimators_])
        per_tree = per_tree.reshape(per_tree.shape[0], len(rows), -1)
        mean = per_tree.mean(axis=0) * self._scale + self._lo
        std = per_tree.std(axis=0) * self._scale
        return mean, std
