"""Steady-state (asynchronous) MAP-Elites for scenario generation.

Paper, Algorithm 1 and "Algorithm Tuning": the first ``n_init`` scenarios are uniform in
the parameter box; afterwards an elite is selected uniformly at random from the archive
and perturbed with Gaussian noise, ``sigma_goals`` (0.01 m) on environment coordinates
(goal, and obstacle x) and ``sigma_disturbances`` (0.005 m) on the human disturbances.
Out-of-bounds samples are resampled until inside the box.

Resampling is per coordinate: only the coordinates that fell outside are redrawn. The
noise is independent per coordinate, so this gives exactly the same distribution as
redrawing the whole vector until it is inside the box (the conditional of a product
distribution on a box is the product of the per-coordinate conditionals), with fewer
draws. The elite is drawn with the search's own ``np.random.Generator`` from
``archive.data()``, so selection does not share pyribs' archive RNG.

Asynchronous: ``ask`` returns ``max_n`` new scenarios whenever possible; it returns fewer
only when the ``n_init`` uniform scenarios are issued but none has been told yet (the
archive is still empty, there is nothing to mutate).
"""

from __future__ import annotations

import warnings

import numpy as np

from sa_qd_master.search.archive import archive_add, make_archive
from sa_qd_master.search.base import SearchBase
from sa_qd_master.search.spaces import BehaviourSpace

__all__ = ["MapElites"]


class MapElites(SearchBase):
    """MAP-Elites with uniform initialisation and Gaussian mutation.

    Args:
        space: Behaviour space.
        budget: Total evaluations.
        seed: Seed (>= 0).
        n_init: Number of uniform initial scenarios (>= 1).
        sigma_goals: Mutation std of environment coordinates [m] (> 0).
        sigma_disturbances: Mutation std of disturbances [m] (> 0).
        max_resamples: Redraw rounds before clipping into the box (never reached in
            practice: the parent is inside, so each redraw succeeds with p >= ~0.5).

    Raises:
        ValueError: Invalid argument.
    """

    name = "map-elites"

    def __init__(self, *, space: BehaviourSpace, budget: int, seed: int, n_init: int = 100,
                 sigma_goals: float = 0.01, sigma_disturbances: float = 0.005,
                 max_resamples: int = 1000) -> None:
        if n_init < 1:
            raise ValueError(f"n_init: expected >= 1, got {n_init}")
        if not (sigma_goals > 0 and sigma_disturbances > 0):
            raise ValueError(
                f"sigma_goals, sigma_disturbances: expected > 0, got {sigma_goals}, {sigma_disturbances}"
            )
        super().__init__(space=space, budget=budget, seed=seed)
        self.n_init = int(n_init)
        self.sigma = space.encoding.per_kind(sigma_goals, sigma_disturbances)
        self.max_resamples = int(max_resamples)
        rng_seed, archive_seed = self._seed_seq.spawn(2)
        self._rng = np.random.default_rng(rng_seed)
        self.archive = make_archive(space, seed=archive_seed)

    def _mutate(self, parent: np.ndarray) -> np.ndarray:
        enc = self.space.encoding
        x = parent + self._rng.normal(0.0, self.sigma)
        for _ in range(self.max_resamples):
            bad = (x < enc.lower) | (x > enc.upper)
            if not bad.any():
                return x
            x[bad] = parent[bad] + self._rng.normal(0.0, self.sigma[bad])
        warnings.warn("MAP-Elites mutation: resampling limit reached, clipping", stacklevel=3)
        return np.clip(x, enc.lower, enc.upper)

    def _propose(self, n: int, first_id: int) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        elites = None
        for k in range(n):
            if first_id + k < self.n_init:
                out.append(self._uniform(self._rng))
                continue
            if elites is None:
                elites = self.archive.data("solution")
            if len(elites) == 0:
                break  # nothing told yet: wait
            parent = elites[self._rng.integers(len(elites))]
            out.append(self._mutate(np.array(parent, dtype=float)))
        return out

    def _observe(self, eval_id: int, params: np.ndarray, objective: float,
                 measures: np.ndarray) -> None:
        archive_add(self.archive, eval_id, params, objective, measures)
