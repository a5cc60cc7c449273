"""CMA-ME and CMA-MAE through pyribs' EvolutionStrategyEmitter and Scheduler.

- CMA-ME (Fontaine 2020): a plain elitist GridArchive; emitters with the two-stage
  improvement ranker ("2imp"), ``selection_rule="filter"``, ``restart_rule=
  "no_improvement"``. (pyribs' docs say the single-stage "imp" ranker must not be used
  with CMA-ME; "imp" is CMA-MAE's ranker.)
- CMA-MAE (Fontaine & Nikolaidis 2023): a soft archive with ``learning_rate`` (0.01) and
  ``threshold_min`` (0 s; every assessment is a positive time) plus an elitist result
  archive; emitters with the improvement ranker ("imp"), ``selection_rule="mu"``,
  ``restart_rule="basic"`` (pyribs' CMA-MAE tutorial settings).

``archive`` is the archive QD metrics are computed on: the scheduler's archive for
CMA-ME, the result archive for CMA-MAE. Every emitter starts at a uniformly random x0 in
the box (``x0="random"``, the default) or at its centre (``x0="centre"``, as the lab's
``cma_mae.gin`` does: "halfway between bounds"); pyribs' CMA-ES resamples out-of-bounds
solutions (the lab's code instead clips them and subtracts the squared clipping distance
from the objective the emitter sees; not reproduced). Parameters are in metres and
sigma0 is isotropic (pyribs' CMA-ES has no per-coordinate scaling).

Batches: each ``scheduler.ask()`` batch (n_emitters x batch_size solutions) is released as
soon as it is asked for; ``scheduler.tell`` runs, in ask order, once the whole batch is
back; the next batch is asked after that. If the budget ends inside a batch, only its
first solutions are issued and they are added straight to the archive(s) in id order,
without telling the emitters.
"""

from __future__ import annotations

import numpy as np
from ribs.emitters import EvolutionStrategyEmitter
from ribs.schedulers import Scheduler

from sa_qd_master.search.archive import EVAL_ID_FIELD, make_archive
from sa_qd_master.search.base import SearchBase
from sa_qd_master.search.spaces import BehaviourSpace

__all__ = ["X0_RULES", "EmitterSearch"]

#: Where the emitters start: a uniform draw per emitter, or the box's centre.
X0_RULES = ("random", "centre")

_VARIANTS = {
    # variant: (default ranker, selection_rule, restart_rule)
    "cma-me": ("2imp", "filter", "no_improvement"),
    "cma-mae": ("imp", "mu", "basic"),
}


class EmitterSearch(SearchBase):
    """pyribs scheduler-driven CMA-ME / CMA-MAE.

    Args:
        space: Behaviour space.
        budget: Total evaluations.
        seed: Seed (>= 0).
        variant: "cma-me" or "cma-mae".
        n_emitters: Number of EvolutionStrategyEmitters (>= 1).
        batch_size: Solutions per emitter per batch (>= 2).
        sigma0: Initial step size [m] (> 0).
        ranker: pyribs ranker name; None = the variant's standard ranker.
        learning_rate, threshold_min: CMA-MAE archive settings (ignored for CMA-ME).
        x0: Where every emitter starts: "random" (uniform in the box, one draw per
            emitter) or "centre" (the box's centre).

    Raises:
        ValueError: Invalid argument.
    """

    def __init__(self, *, space: BehaviourSpace, budget: int, seed: int, variant: str = "cma-me",
                 n_emitters: int = 5, batch_size: int = 12, sigma0: float = 0.02,
                 ranker: str | None = None, learning_rate: float = 0.01,
                 threshold_min: float = 0.0, x0: str = "random") -> None:
        if variant not in _VARIANTS:
            raise ValueError(f"variant: expected one of {list(_VARIANTS)}, got {variant!r}")
        if n_emitters < 1:
            raise ValueError(f"n_emitters: expected >= 1, got {n_emitters}")
        if batch_size < 2:
            raise ValueError(f"batch_size: expected >= 2, got {batch_size}")
        if not sigma0 > 0:
            raise ValueError(f"sigma0: expected > 0, got {sigma0}")
        if x0 not in X0_RULES:
            raise ValueError(f"x0: expected one of {list(X0_RULES)}, got {x0!r}")
        if variant == "cma-mae" and not 0 < learning_rate <= 1:
            raise ValueError(f"learning_rate: expected a value in (0, 1], got {learning_rate}")
        super().__init__(space=space, budget=budget, seed=seed)
        self.name = variant
        default_ranker, selection_rule, restart_rule = _VARIANTS[variant]
        self.ranker = ranker or default_ranker
        rng_seed, archive_seed, result_seed, emitters_seed = self._seed_seq.spawn(4)
        self._rng = np.random.default_rng(rng_seed)
        if variant == "cma-mae":
            self._main_archive = make_archive(space, seed=archive_seed,
                                              learning_rate=learning_rate,
                                              threshold_min=threshold_min)
            self.archive = make_archive(space, seed=result_seed)
            result_archive = self.archive
        else:
            self._main_archive = make_archive(space, seed=archive_seed)
            self.archive = self._main_archive
            result_archive = None
        enc = space.encoding
        bounds = list(zip(enc.lower.tolist(), enc.upper.tolist(), strict=True))
        centre = (enc.lower + enc.upper) / 2.0
        emitters = [
            EvolutionStrategyEmitter(
                self._main_archive,
                x0=self._uniform(self._rng) if x0 == "random" else centre,
                sigma0=sigma0,
                ranker=self.ranker,
                selection_rule=selection_rule,
                restart_rule=restart_rule,
                bounds=bounds,
                batch_size=batch_size,
                seed=s,
            )
            for s in emitters_seed.spawn(n_emitters)
        ]
        self.scheduler = Scheduler(self._main_archive, emitters, result_archive=result_archive)
        self.batch_len = n_emitters * batch_size
        self._batch: np.ndarray | None = None
        self._batch_first_id = 0
        self._batch_issued = 0
        self._batch_results: dict[int, tuple[float, np.ndarray]] = {}

    def _propose(self, n: int, first_id: int) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        while len(out) < n:
            if self._batch is None:
                self._batch = np.array(self.scheduler.ask(), dtype=float)
                self._batch_first_id = first_id + len(out)
                self._batch_issued = 0
                self._batch_results = {}
            remaining = len(self._batch) - self._batch_issued
            if remaining == 0:
                break  # wait for the whole batch
            take = min(n - len(out), remaining)
            out.extend(self._batch[self._batch_issued:self._batch_issued + take])
            self._batch_issued += take
        return out

    def _observe(self, eval_id: int, params: np.ndarray, objective: float,
                 measures: np.ndarray) -> None:
        assert self._batch is not None
        slot = eval_id - self._batch_first_id
        assert 0 <= slot < len(self._batch), (eval_id, self._batch_first_id)
        self._batch_results[slot] = (objective, measures)
        if len(self._batch_results) == len(self._batch):
            order = range(len(self._batch))
            self.scheduler.tell(
                np.array([self._batch_results[i][0] for i in order]),
                np.array([self._batch_results[i][1] for i in order]),
                **{EVAL_ID_FIELD: np.arange(self._batch_first_id,
                                            self._batch_first_id + len(self._batch))},
            )
            self._batch = None
        elif self._n_issued >= self.budget and len(self._batch_results) == self._batch_issued:
            # Budget ended inside this batch: archive what was evaluated, skip the emitters.
            order = range(self._batch_issued)
            data = {
                "solution": self._batch[: self._batch_issued],
                "objective": np.array([self._batch_results[i][0] for i in order]),
                "measures": np.array([self._batch_results[i][1] for i in order]),
                EVAL_ID_FIELD: np.arange(self._batch_first_id,
                                         self._batch_first_id + self._batch_issued),
            }
            self._main_archive.add(**data)
            if self.archive is not self._main_archive:
                self.archive.add(**data)
            self._batch = None
