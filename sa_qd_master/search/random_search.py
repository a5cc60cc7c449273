"""Random search (Monte-Carlo simulation): uniform scenarios in the parameter box.

Identical to MAP-Elites' initial population (paper, "Algorithm Tuning"). Proposals never
depend on results, so ``ask`` always returns ``max_n`` (up to the budget). Results fill
a pseudo-archive in id order, so the archive is the same whatever order results arrive
in.
"""

from __future__ import annotations

import numpy as np

from sa_qd_master.search.archive import make_archive
from sa_qd_master.search.base import SearchBase
from sa_qd_master.search.spaces import BehaviourSpace

__all__ = ["RandomSearch"]


class RandomSearch(SearchBase):
    """Uniform sampling of ``params`` in the encoding's box.

    Args:
        space: Behaviour space.
        budget: Total evaluations.
        seed: Seed (>= 0).
    """

    name = "random"

    def __init__(self, *, space: BehaviourSpace, budget: int, seed: int) -> None:
        super().__init__(space=space, budget=budget, seed=seed)
        rng_seed, archive_seed = self._seed_seq.spawn(2)
        self._rng = np.random.default_rng(rng_seed)
        self.archive = make_archive(space, seed=archive_seed)

    def _propose(self, n: int, first_id: int) -> list[np.ndarray]:
        return [self._uniform(self._rng) for _ in range(n)]

    def _observe(self, eval_id: int, params: np.ndarray, objective: float,
                 measures: np.ndarray) -> None:
        self._add_in_order(eval_id, params, objective, measures)
