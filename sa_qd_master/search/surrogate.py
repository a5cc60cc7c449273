"""Surrogate-assisted QD search: a model of the episode picks the scenarios worth running.

After the lab's method (Bhatt et al., CoRL 2023; icaros-usc/dsas ``qd/src/manager.py``,
``qd/config/shared_autonomy/surr_base.gin``): uniformly random scenarios first, then rounds
of (train a model on every real evaluation so far; run CMA-MAE on the model only; send
a subset of the model's archive to real evaluation). Only real results enter
:attr:`archive` (the one the QD metrics are computed on). Where this differs:

- **Exact measures.** Measures that are functions of the parameters (goal distance, human
  variation, objects' x distance: :mod:`~sa_qd_master.search.exact_measures`) are computed,
  not predicted; the model (:class:`~sa_qd_master.search.surrogate_model.TreeEnsemble`)
  learns only the assessment and the measures that need an episode (rationality, collision).
- **Selection by what a scenario can still add**, not one random elite per 5 x 5 block:
  every elite of the model's archive is scored by its expected gain for the real archive,
  ``E[max(Y - c, 0)]`` with ``Y ~ N(mean, std)`` of the ensemble and ``c`` the real elite's
  assessment in that cell (0 when the cell is empty, so an empty cell is worth its whole
  predicted assessment); the ``round_size`` best are evaluated. The model's archive is
  seeded with the real evaluations, and its search maximises ``mean + kappa * std``.
- **Workers never wait for training** (``pipeline=True``): round ``r``'s scenarios come from
  a model trained on the evaluations of rounds ``0 .. r-2`` (round 1's from round 0), so
  round ``r`` is computed in a background thread while round ``r-1`` runs; the cells round
  ``r-1`` targets count as filled at its predicted values. What each model sees is fixed
  by the round structure, never by timing, so a seed gives the same scenarios on any
  transport and on replay (``settle()`` waits for a round when the caller has nothing
  else to do). ``pipeline=False``: round ``r`` from rounds ``0 .. r-1`` (the lab's order;
  the workers wait while each model trains).

Rounds: round 0 has ``n_init`` uniform scenarios, every later one ``round_size`` (the last
one what is left of the budget). Resume rebuilds everything from the log: replaying the
tells re-trains each round's model on the same rows with the same seed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from ribs.emitters import EvolutionStrategyEmitter
from ribs.schedulers import Scheduler
from scipy.special import ndtr

from sa_qd_master.search.archive import make_archive
from sa_qd_master.search.base import SearchBase
from sa_qd_master.search.exact_measures import exact_measure_functions, model_features
from sa_qd_master.search.spaces import BehaviourSpace
from sa_qd_master.search.surrogate_model import TreeEnsemble

__all__ = ["RoundInputs", "RoundTimes", "SurrogateSearch", "expected_gain", "propose_round"]


#: Objective penalty of the model search per metre a solution lies outside the box [s/m]:
#: its emitters are unbounded (pyribs' resampling at the bounds cost 4x the model's own
#: time here); a solution is clipped into the box and scored less for the distance, as the
#: lab's ``clip_one_ws`` does (whose penalty, 1 s per square metre, is too small to matter).
OUT_OF_BOX_PENALTY = 100.0


@dataclass(frozen=True)
class SurrogateSettings:
    """The knobs of :class:`SurrogateSearch` (see its docstring)."""

    n_init: int = 100
    round_size: int = 200
    inner_iterations: int = 200
    n_emitters: int = 8
    batch_size: int = 37
    sigma0: float = 0.01
    learning_rate: float = 0.1
    n_trees: int = 64
    kappa: float = 1.0
    pipeline: bool = True


@dataclass(frozen=True)
class RoundInputs:
    """Everything one round's proposal depends on (so it is a pure function of these).

    Attributes:
        params: (n, dim) real evaluations the model trains on, in id order.
        objective: (n,) their assessments [s].
        measures: (n, k) their measures (the space's axes, clipped).
        pending_params: (p, dim) scenarios issued but not in the training rows (the
            previous round under the pipeline), expected to fill their cells.
        n_out: How many scenarios to propose.
        seed: Entropy of this round's RNGs.
    """

    params: np.ndarray
    objective: np.ndarray
    measures: np.ndarray
    pending_params: np.ndarray
    n_out: int
    seed: tuple[int, int]


@dataclass(frozen=True)
class RoundTimes:
    """Wall-clock cost of one round's proposal [s]: fitting the model on ``rows`` real
    evaluations, the model search (``predict_s`` of it in the model's predictions, of
    ``queries`` scenarios), and the selection."""

    round: int
    rows: int
    train_s: float
    search_s: float
    select_s: float
    predict_s: float = 0.0
    queries: int = 0


def expected_gain(mean: np.ndarray, std: np.ndarray, current: np.ndarray) -> np.ndarray:
    """``E[max(Y - current, 0)]`` for ``Y ~ N(mean, std)``, elementwise ((n,) arrays)."""
    mean, std, current = (np.asarray(a, dtype=float) for a in (mean, std, current))
    diff = mean - current
    out = np.maximum(diff, 0.0)
    pos = std > 1e-12
    z = diff[pos] / std[pos]
    pdf = np.exp(-0.5 * z * z) / math.sqrt(2 * math.pi)
    out[pos] = diff[pos] * ndtr(z) + std[pos] * pdf
    return out


def propose_round(space: BehaviourSpace, inputs: RoundInputs, settings: SurrogateSettings
                  ) -> tuple[np.ndarray, RoundTimes]:
    """One round: train the model, search it with CMA-MAE, pick ``n_out`` scenarios.

    Returns:
        ``(params (n_out, dim), times)``; the params are inside the encoding's box.
    """
    seq = np.random.SeedSequence(entropy=inputs.seed[0], spawn_key=(inputs.seed[1],))
    model_seq, archive_seq, result_seq, emitter_seq, rng_seq = seq.spawn(5)
    rng = np.random.default_rng(rng_seq)
    enc = space.encoding
    exact = exact_measure_functions(space)
    predicted_axes = [a for a in range(len(space.measures)) if a not in exact]

    t0 = time.perf_counter()
    targets = np.column_stack([inputs.objective, inputs.measures[:, predicted_axes]])
    model = TreeEnsemble(n_trees=settings.n_trees, seed=int(model_seq.generate_state(1)[0] >> 1))
    model.fit(model_features(space, inputs.params), targets)
    t1 = time.perf_counter()

    spent = {"predict_s": 0.0, "queries": 0}

    def evaluate(sols: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = time.perf_counter()
        mean, std = model.predict(model_features(space, sols))
        spent["predict_s"] += time.perf_counter() - t
        spent["queries"] += len(sols)
        meas = np.empty((len(sols), len(space.measures)))
        for axis, fn in exact.items():
            meas[:, axis] = fn(sols)
        for j, axis in enumerate(predicted_axes):
            meas[:, axis] = mean[:, 1 + j]
        return mean[:, 0], std[:, 0], meas

    main = make_archive(space, seed=archive_seq, learning_rate=settings.learning_rate,
                        threshold_min=0.0)
    result = make_archive(space, seed=result_seq)
    main.add(solution=inputs.params, objective=inputs.objective, measures=inputs.measures,
             eval_id=np.full(len(inputs.params), -1))
    starts = inputs.params[rng.integers(0, len(inputs.params), settings.n_emitters)]
    emitters = [
        EvolutionStrategyEmitter(main, x0=x0, sigma0=settings.sigma0, ranker="imp",
                                 selection_rule="mu", restart_rule="basic", bounds=None,
                                 batch_size=settings.batch_size, seed=s)
        for x0, s in zip(starts, emitter_seq.spawn(settings.n_emitters), strict=True)
    ]
    scheduler = Scheduler(main, emitters, result_archive=result)
    for _ in range(settings.inner_iterations):
        raw = scheduler.ask()
        sols = np.clip(raw, enc.lower, enc.upper)
        mean, std, meas = evaluate(sols)
        outside = np.linalg.norm(raw - sols, axis=1)
        scheduler.tell(mean + settings.kappa * std - OUT_OF_BOX_PENALTY * outside, meas,
                       eval_id=np.full(len(sols), -1))
    t2 = time.perf_counter()

    cand = result.data()
    sols = np.clip(np.asarray(cand["solution"], dtype=float), enc.lower, enc.upper)
    chosen = np.empty((0, enc.dim))
    if len(sols):
        mean, std, meas = evaluate(sols)
        cells = result.index_of(meas)
        current = np.zeros(result.cells)
        real_cells = result.index_of(inputs.measures)
        np.maximum.at(current, real_cells, inputs.objective)
        if len(inputs.pending_params):
            p_mean, _, p_meas = evaluate(inputs.pending_params)
            np.maximum.at(current, result.index_of(p_meas), p_mean)
        gain = expected_gain(mean, std, current[cells])
        order = np.argsort(-gain, kind="stable")[: inputs.n_out]
        chosen = sols[order]
    if len(chosen) < inputs.n_out:  # a model archive smaller than a round: fill uniformly
        extra = rng.uniform(enc.lower, enc.upper, size=(inputs.n_out - len(chosen), enc.dim))
        chosen = np.vstack([chosen, extra])
    t3 = time.perf_counter()
    return chosen, RoundTimes(round=inputs.seed[1], rows=len(inputs.params), train_s=t1 - t0,
                              search_s=t2 - t1, select_s=t3 - t2, predict_s=spent["predict_s"],
                              queries=int(spent["queries"]))


class _Background:
    """The one worker thread computing rounds; not copied with the search's state."""

    def __init__(self) -> None:
        self.executor: ThreadPoolExecutor | None = None
        self.futures: dict[int, Future] = {}

    def submit(self, r: int, fn: Any, *args: Any) -> None:
        if self.executor is None:
            self.executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="surrogate")
        self.futures[r] = self.executor.submit(fn, *args)

    def __deepcopy__(self, memo: dict) -> _Background:
        return _Background()

    def __getstate__(self) -> dict:
        return {}

    def __setstate__(self, state: dict) -> None:
        self.__init__()


class SurrogateSearch(SearchBase):
    """Surrogate-assisted search (see the module docstring).

    Args:
        space: Behaviour space.
        budget: Total real evaluations.
        seed: Seed (>= 0).
        n_init: Uniform scenarios of round 0 (>= 2).
        round_size: Real evaluations per later round (>= 1).
        inner_iterations: CMA-MAE iterations on the model per round (>= 1).
        n_emitters, batch_size, sigma0: The model search's emitters (lab: 8 x 37, 0.01 m).
        learning_rate: The model search's CMA-MAE archive learning rate (lab: 0.1).
        n_trees: Trees of the ensemble (>= 2).
        kappa: Weight of the ensemble's spread in the model search's objective (>= 0).
        pipeline: Train and search the model while the previous round runs (see above).
        background: Compute rounds in a thread (False: inline, for tests; same results).

    Raises:
        ValueError: Invalid argument.
    """

    name = "surrogate"

    def __init__(self, *, space: BehaviourSpace, budget: int, seed: int, n_init: int = 100,
                 round_size: int = 200, inner_iterations: int = 200, n_emitters: int = 8,
                 batch_size: int = 37, sigma0: float = 0.01, learning_rate: float = 0.1,
                 n_trees: int = 64, kappa: float = 1.0, pipeline: bool = True,
                 background: bool = True) -> None:
        checks = [("n_init", n_init >= 2, ">= 2"), ("round_size", round_size >= 1, ">= 1"),
                  ("inner_iterations", inner_iterations >= 1, ">= 1"),
                  ("n_emitters", n_emitters >= 1, ">= 1"), ("batch_size", batch_size >= 2, ">= 2"),
                  ("sigma0", sigma0 > 0, "> 0"), ("learning_rate", 0 < learning_rate <= 1, "in (0, 1]"),
                  ("n_trees", n_trees >= 2, ">= 2"), ("kappa", kappa >= 0, ">= 0")]
        for key, ok, expected in checks:
            if not ok:
                raise ValueError(f"{key}: expected {expected}, got {locals()[key]!r}")
        super().__init__(space=space, budget=budget, seed=seed)
        self.settings = SurrogateSettings(
            n_init=n_init, round_size=round_size, inner_iterations=inner_iterations,
            n_emitters=n_emitters, batch_size=batch_size, sigma0=sigma0,
            learning_rate=learning_rate, n_trees=n_trees, kappa=kappa, pipeline=pipeline)
        self.background = bool(background)
        archive_seq, init_seq = self._seed_seq.spawn(2)
        self.archive = make_archive(space, seed=archive_seq)
        n0 = min(n_init, self.budget)
        rng = np.random.default_rng(init_seq)
        self._rounds: dict[int, np.ndarray] = {
            0: rng.uniform(space.encoding.lower, space.encoding.upper, size=(n0, space.encoding.dim))
        }
        self.round_times: list[RoundTimes] = []
        self._cur_round = -1
        self._cur_taken = 0
        self._told: dict[int, tuple[np.ndarray, float, np.ndarray]] = {}
        self._bg = _Background()

    # --- round structure ---------------------------------------------------------------

    def round_start(self, r: int) -> int:
        """First id of round ``r``."""
        n0 = min(self.settings.n_init, self.budget)
        return 0 if r == 0 else n0 + (r - 1) * self.settings.round_size

    def round_len(self, r: int) -> int:
        """Number of evaluations of round ``r`` (0 past the budget)."""
        size = min(self.settings.n_init, self.budget) if r == 0 else self.settings.round_size
        return max(0, min(size, self.budget - self.round_start(r)))

    def train_rounds(self, r: int) -> int:
        """The last round whose evaluations train round ``r``'s model (r >= 1)."""
        return max(0, r - 2) if self.settings.pipeline else r - 1

    def _told_through(self, k: int) -> bool:
        end = self.round_start(k) + self.round_len(k)
        return all(i in self._told for i in range(self.round_start(k), end))

    def _inputs(self, r: int) -> RoundInputs:
        k = self.train_rounds(r)
        ids = range(0, self.round_start(k) + self.round_len(k))
        rows = [self._told[i] for i in ids]
        pending = (self._rounds[r - 1] if self.settings.pipeline and r - 1 > k
                   else np.empty((0, self.space.encoding.dim)))
        return RoundInputs(params=np.array([p for p, _, _ in rows]),
                           objective=np.array([f for _, f, _ in rows]),
                           measures=np.array([m for _, _, m in rows]),
                           pending_params=np.array(pending, dtype=float), n_out=self.round_len(r),
                           seed=(self.seed, r))

    def _collect(self) -> None:
        for r, fut in list(self._bg.futures.items()):
            if fut.done():
                del self._bg.futures[r]
                params, times = fut.result()
                self._rounds[r] = params
                self.round_times.append(times)

    def _launch_ready(self) -> None:
        """Start (or, without a thread, compute) the next round whose inputs are all known."""
        self._collect()
        while True:
            r = max(self._rounds) + 1
            if self.round_len(r) == 0 or r in self._bg.futures:
                return
            k = self.train_rounds(r)
            if not self._told_through(k):
                return
            if self.settings.pipeline and r - 1 > k and r - 1 not in self._rounds:
                return  # pragma: no cover - the previous round is always computed first
            inputs = self._inputs(r)
            if self.background:
                self._bg.submit(r, propose_round, self.space, inputs, self.settings)
                return
            params, times = propose_round(self.space, inputs, self.settings)
            self._rounds[r] = params
            self.round_times.append(times)

    def settle(self) -> None:
        """Block until every round whose inputs are known is computed."""
        while True:
            self._launch_ready()
            if not self._bg.futures:
                return
            for fut in list(self._bg.futures.values()):
                fut.result()
            self._collect()

    # --- SearchBase hooks ----------------------------------------------------------------

    def _propose(self, n: int, first_id: int) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        self._launch_ready()
        while len(out) < n:
            r = self._cur_round
            if r >= 0 and self._cur_taken < len(self._rounds[r]):
                take = min(n - len(out), len(self._rounds[r]) - self._cur_taken)
                out.extend(self._rounds[r][self._cur_taken:self._cur_taken + take])
                self._cur_taken += take
                continue
            if self.round_len(r + 1) == 0:
                break
            self._collect()
            if r + 1 not in self._rounds:
                break  # being computed: the caller polls, or settle()s when idle
            self._cur_round, self._cur_taken = r + 1, 0
        return out

    def _observe(self, eval_id: int, params: np.ndarray, objective: float,
                 measures: np.ndarray) -> None:
        self._told[eval_id] = (np.asarray(params, dtype=float), float(objective),
                               np.asarray(measures, dtype=float))
        self._add_in_order(eval_id, params, objective, measures)
        self._launch_ready()

    def stats(self) -> dict[str, Any]:
        """Time per round [s]: training, model search, selection (rounds computed in this
        process, a resumed run's replayed ones included)."""
        return {"algorithm": self.name, "settings": dataclasses.asdict(self.settings),
                "rounds": [dataclasses.asdict(t) for t in sorted(self.round_times, key=lambda t: t.round)]}

    def state_dict(self) -> dict[str, Any]:
        self.settle()
        return super().state_dict()
