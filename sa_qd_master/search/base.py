"""The ask/tell search interface shared by all algorithms and its base class.

The algorithms are registered in :mod:`sa_qd_master.search.registry`.

Contract (like pyribs' emitters/scheduler, but per evaluation and asynchronous):

- ``ask(max_n)`` issues up to ``max_n`` new ``(eval_id, params (dim,))`` pairs. Ids are
  consecutive ints from 0 and every id is issued exactly once; the search never
  re-issues (a lost evaluation is re-dispatched by the caller with the same id and
  params). ``ask`` may return fewer, or none while a synchronous algorithm waits for the
  tells of its current generation / batch, and none once the budget is issued.
- ``tell(eval_id, objective, measures)`` reports one result in any order; objective is
  the assessment [s] (higher = worse assistance = better scenario), measures a
  ``(measure_dim,)`` array in the space's axis order.
- ``done()``: the budget is issued and every issued id told.
- ``settle()``: block until background work the next ``ask`` depends on is done (the
  surrogate search trains its model in a thread; every other algorithm: a no-op). Whether
  ``ask`` waits for it never changes what it issues, only when.
- ``archive``: the GridArchive (a pseudo-archive for CMA-ES and random search) that
  holds every told evaluation.

Determinism: all randomness comes from ``np.random.SeedSequence(seed)``; the same seed and
the same sequence of ask/tell calls give the same archive. ``ask`` is split-invariant:
with no tell in between, ``ask(a)`` then ``ask(b)`` issues the same params as
``ask(a + b)``, so a run can be replayed exactly from a log of tells that records how
many ids had been issued at each tell (see ``run_dir`` / ``search_loop``).

State: search objects are picklable (archive, optimiser, RNG state, pending ids);
``state_dict()`` / ``load_state_dict()`` wrap that for callers that prefer dicts.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from sa_qd_master.search.archive import archive_add
from sa_qd_master.search.spaces import BehaviourSpace

if TYPE_CHECKING:  # pragma: no cover
    from ribs.archives import GridArchive

__all__ = ["Search", "SearchBase"]


@runtime_checkable
class Search(Protocol):
    """What the search loop needs from an algorithm."""

    name: str
    space: BehaviourSpace
    budget: int
    archive: GridArchive

    def ask(self, max_n: int) -> list[tuple[int, np.ndarray]]:
        """Issue up to ``max_n`` new (eval_id, params (dim,)) pairs."""
        ...

    def tell(self, eval_id: int, objective: float, measures: np.ndarray) -> None:
        """Report the objective [s] and measures (measure_dim,) of an issued id."""
        ...

    def done(self) -> bool:
        """Budget issued and all issued ids told."""
        ...

    def settle(self) -> None:
        """Block until background work the next ``ask`` waits for is finished."""
        ...

    @property
    def n_issued(self) -> int: ...

    @property
    def n_told(self) -> int: ...

    @property
    def pending(self) -> Mapping[int, np.ndarray]: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: Mapping[str, Any]) -> None: ...


class SearchBase:
    """Id bookkeeping, validation and budget for the algorithms.

    Subclasses implement ``_propose(n, first_id) -> list[np.ndarray]`` (at most ``n``
    in-bounds params; the i-th gets id ``first_id + i``) and
    ``_observe(eval_id, params, objective, measures)``.

    Args:
        space: Behaviour space (encoding bounds, archive axes).
        budget: Total number of evaluations to issue (>= 1).
        seed: Non-negative int seeding every RNG of the search.

    Raises:
        ValueError: Invalid budget or seed.
    """

    name = "base"

    def __init__(self, *, space: BehaviourSpace, budget: int, seed: int) -> None:
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
            raise ValueError(f"budget: expected an int >= 1, got {budget!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed: expected an int >= 0, got {seed!r}")
        self.space = space
        self.budget = int(budget)
        self.seed = int(seed)
        self._seed_seq = np.random.SeedSequence(self.seed)
        self._n_issued = 0
        self._n_told = 0
        self._pending: dict[int, np.ndarray] = {}
        # In-id-order archive commit buffer (see _add_in_order).
        self._next_commit = 0
        self._commit_buffer: dict[int, tuple[np.ndarray, float, np.ndarray]] = {}

    # --- public interface ------------------------------------------------------------

    @property
    def n_issued(self) -> int:
        """Number of ids issued so far (the next id)."""
        return self._n_issued

    @property
    def n_told(self) -> int:
        """Number of ids told so far."""
        return self._n_told

    @property
    def pending(self) -> dict[int, np.ndarray]:
        """Issued but not yet told ids and their params (a copy)."""
        return dict(self._pending)

    def ask(self, max_n: int) -> list[tuple[int, np.ndarray]]:
        """Issue up to ``max_n`` new evaluations.

        Returns:
            List of ``(eval_id, params)`` with ``params`` a read-only (dim,) array [m].

        Raises:
            ValueError: ``max_n`` negative.
        """
        if max_n < 0:
            raise ValueError(f"max_n: expected >= 0, got {max_n}")
        n = min(int(max_n), self.budget - self._n_issued)
        if n <= 0:
            return []
        proposed = self._propose(n, self._n_issued)
        if len(proposed) > n:  # pragma: no cover - subclass bug
            raise AssertionError(f"_propose returned {len(proposed)} > {n}")
        out = []
        for params in proposed:
            p = np.array(params, dtype=float)
            p.setflags(write=False)
            eval_id = self._n_issued
            self._n_issued += 1
            self._pending[eval_id] = p
            out.append((eval_id, p))
        return out

    def tell(self, eval_id: int, objective: float, measures: np.ndarray) -> None:
        """Report one result.

        Args:
            eval_id: An issued, not yet told id.
            objective: Assessment, time to completion [s].
            measures: (measure_dim,) array in the space's axis order.

        Raises:
            RuntimeError: ``eval_id`` was never issued or was already told.
            ValueError: Non-finite objective, measures of the wrong shape or not finite.
        """
        eval_id = int(eval_id)
        if eval_id not in self._pending:
            state = "already told" if 0 <= eval_id < self._n_issued else "never issued"
            raise RuntimeError(f"tell({eval_id}): id {state} (issued so far: {self._n_issued})")
        objective = float(objective)
        if not math.isfinite(objective):
            raise ValueError(f"objective: expected a finite value, got {objective}")
        measures = np.asarray(measures, dtype=float)
        k = len(self.space.measures)
        if measures.shape != (k,):
            raise ValueError(f"measures: expected shape ({k},), got {measures.shape}")
        if not np.all(np.isfinite(measures)):
            raise ValueError(f"measures: expected finite values, got {measures.tolist()}")
        params = self._pending.pop(eval_id)
        self._n_told += 1
        self._observe(eval_id, params, objective, measures)

    def done(self) -> bool:
        """Budget issued and all issued ids told."""
        return self._n_issued >= self.budget and not self._pending

    def settle(self) -> None:
        """Block until any background work the next ``ask`` depends on is finished (a
        no-op for algorithms without any; the search loop calls it when nothing is in
        flight and ``ask`` issued nothing, replay when ``ask`` issued too few)."""

    def stats(self) -> dict[str, Any]:
        """JSON-able figures the algorithm reports of itself ({} for none)."""
        return {}

    def state_dict(self) -> dict[str, Any]:
        """Deep copy of the full state (archive, optimiser, RNGs, pending ids)."""
        return {"class": type(self).__qualname__, "state": copy.deepcopy(self.__dict__)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore a :meth:`state_dict` of the same class.

        Raises:
            ValueError: The state is of another class.
        """
        if state.get("class") != type(self).__qualname__:
            raise ValueError(
                f"state: expected class {type(self).__qualname__}, got {state.get('class')!r}"
            )
        self.__dict__.clear()
        self.__dict__.update(copy.deepcopy(dict(state["state"])))

    # --- helpers for subclasses ------------------------------------------------------

    def _uniform(self, rng: np.random.Generator) -> np.ndarray:
        """(dim,) uniform sample in the encoding's box [m]."""
        enc = self.space.encoding
        return rng.uniform(enc.lower, enc.upper)

    def _add_in_order(self, eval_id: int, params: np.ndarray, objective: float,
                      measures: np.ndarray) -> None:
        """Add to ``self.archive`` in id order, so the archive does not depend on the
        order in which results arrive (used by algorithms whose proposals ignore the
        archive: random search, CMA-ES)."""
        self._commit_buffer[eval_id] = (params, objective, measures)
        while self._next_commit in self._commit_buffer:
            p, f, m = self._commit_buffer.pop(self._next_commit)
            archive_add(self.archive, self._next_commit, p, f, m)
            self._next_commit += 1

    def _propose(self, n: int, first_id: int) -> list[np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def _observe(self, eval_id: int, params: np.ndarray, objective: float,
                 measures: np.ndarray) -> None:  # pragma: no cover
        raise NotImplementedError

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(space={self.space.name!r}, budget={self.budget}, "
                f"seed={self.seed}, issued={self._n_issued}, told={self._n_told})")
