"""CMA-ES (pycma) with bi-population restarts, synchronous per generation.

Paper, "Algorithm Tuning": lambda = 12, sigma = 0.05, diagonal initial covariance with
1.0 for goal coordinates and 0.5 for disturbances, BIPOP restarts (the large population
doubles at each restart), resampling until in bounds; synchronised before each update.

Decisions:

- Units: parameters are searched in the paper frame [m], not normalised. sigma0 = 0.05
  and ``CMA_stds`` = (1.0 on environment coordinates, 0.5 on disturbances) give initial
  standard deviations of 0.05 m and 0.025 m: "large" relative to the boxes (0.25 / 0.2 m
  and 0.1 m), and the same 2:1 ratio as MAP-Elites' 0.01 / 0.005 m. The paper's "c_ii"
  are used as pycma ``CMA_stds`` multipliers (standard deviations); reading them as
  variances would mean stds 1.0 / 0.707, settable through ``stds_disturbances``.
- Restarts: pycma implements BIPOP only inside ``cma.fmin`` / ``fmin2`` (a closed loop
  around an objective function), not for ask/tell. This class drives
  ``cma.CMAEvolutionStrategy`` itself and mirrors ``cma.fmin``'s BIPOP rules exactly: run
  0 uses lambda and sigma0 and counts as a small-population run; afterwards, while the
  evaluations spent on small runs are below those spent on large runs, a small run
  starts with sigma = sigma0 * 0.01**U1, lambda = int(lambda0 * m**(U2**2)) where
  m = 2**(number of large runs so far), and maxiter = min(maxiter0, 0.5 * large evals /
  lambda); otherwise a large run with lambda = lambda0 * 2**(number of large runs). A run
  ends when ``es.stop()`` is true. ``restarts="ipop"`` doubles lambda at every restart.
  Each run starts at a uniformly random x0 in the box (pycma's advice for restarts).
  U1, U2 and x0 come from the search's own RNG.
- ``restarts="reference"``: the authors' own CMA-ES (icaros-usc/dsas,
  ``simple_environment/search/algorithms.py``, ``CMA_ES_Algorithm``), which differs from
  the paper's text: the first run starts at the centre of the box, every restart from the
  best solution found so far (the first evaluation with the highest objective: a strict
  ``>`` in evaluation order), lambda doubles at every restart, and a run ends only by the
  reference's three rules, checked after each generation: flat parent fitness (the best
  and the mu-th best objective of the generation, mu = lambda // 2, within 1e-12),
  condition number of C above 1e14, or sigma * sqrt(largest eigenvalue of C) below 1e-11
  (pycma's own ``stop()`` is not consulted).
- Bounds: each sampled solution outside the box is replaced by a fresh ``es.ask(1)``
  sample until it is inside (pycma's own rejection scheme in ``ask_and_eval``), up to
  ``max_resamples`` draws, then clipped with a warning.
- pycma draws its normals through the ``randn`` option from a seeded, picklable
  generator (pycma's global ``np.random`` is never used), so runs are reproducible and
  the optimiser is checkpointable.
- The generation in which the budget runs out is issued only partly and never told to
  pycma; all evaluations still go into the pseudo-archive (in id order).
"""

from __future__ import annotations

import warnings
from typing import Any

import cma
import numpy as np

from sa_qd_master.search.archive import make_archive
from sa_qd_master.search.base import SearchBase
from sa_qd_master.search.spaces import BehaviourSpace

__all__ = ["CMAES"]


class _Randn:
    """Picklable N(0, 1) source for pycma's ``randn`` option: ``randn(n, dim)``."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


class CMAES(SearchBase):
    """pycma CMA-ES with BIPOP (or IPOP) restarts; objective maximised.

    Args:
        space: Behaviour space (archive is a pseudo-archive).
        budget: Total evaluations.
        seed: Seed (>= 0).
        popsize: Initial population lambda (>= 2).
        sigma0: Initial step size [m] (> 0).
        stds_goals, stds_disturbances: pycma ``CMA_stds`` per coordinate kind (> 0).
        restarts: "bipop", "ipop" or "reference" (see the module doc).
        max_resamples: Rejection-sampling draws per solution before clipping.

    Raises:
        ValueError: Invalid argument.
    """

    name = "cma-es"

    def __init__(self, *, space: BehaviourSpace, budget: int, seed: int, popsize: int = 12,
                 sigma0: float = 0.05, stds_goals: float = 1.0, stds_disturbances: float = 0.5,
                 restarts: str = "bipop", max_resamples: int = 1000) -> None:
        if popsize < 2:
            raise ValueError(f"popsize: expected >= 2, got {popsize}")
        if not sigma0 > 0:
            raise ValueError(f"sigma0: expected > 0, got {sigma0}")
        if not (stds_goals > 0 and stds_disturbances > 0):
            raise ValueError(
                f"stds_goals, stds_disturbances: expected > 0, got {stds_goals}, {stds_disturbances}"
            )
        if restarts not in ("bipop", "ipop", "reference"):
            raise ValueError(f"restarts: expected 'bipop', 'ipop' or 'reference', got {restarts!r}")
        if max_resamples < 1:
            raise ValueError(f"max_resamples: expected >= 1, got {max_resamples}")
        super().__init__(space=space, budget=budget, seed=seed)
        self.popsize0 = int(popsize)
        self.sigma0 = float(sigma0)
        self.stds = space.encoding.per_kind(stds_goals, stds_disturbances)
        self.restarts = restarts
        self.max_resamples = int(max_resamples)
        rng_seed, es_seed, archive_seed = self._seed_seq.spawn(3)
        self._rng = np.random.default_rng(rng_seed)
        self._randn = _Randn(np.random.default_rng(es_seed))
        self.archive = make_archive(space, seed=archive_seed)
        # Restart bookkeeping (names follow cma.fmin).
        self._es: cma.CMAEvolutionStrategy | None = None
        self._irun = 0
        self._runs_with_small = 0
        self._small_evals: list[int] = []
        self._large_evals: list[int] = []
        self._maxiter0: float | None = None
        self._regime = "small"
        self._run_evals = 0
        #: One dict per finished run: run, regime, popsize, sigma0, evaluations, stop.
        self.runs: list[dict[str, Any]] = []
        self._run_info: dict[str, Any] = {}
        #: restarts="reference": the best (params, objective) so far, first found on ties.
        self._first_best: tuple[np.ndarray, float] | None = None
        # Current generation.
        self._gen_X: list[np.ndarray] | None = None
        self._gen_first_id = 0
        self._gen_issued = 0
        self._gen_f: dict[int, float] = {}

    # --- restarts --------------------------------------------------------------------

    def _start_run(self) -> None:
        popsize, sigma, maxiter = self.popsize0, self.sigma0, None
        x0: np.ndarray | None = None
        if self.restarts in ("ipop", "reference"):
            popsize = self.popsize0 * 2**self._irun
            self._regime = "large" if self._irun else "small"
            if self.restarts == "reference":
                enc = self.space.encoding
                x0 = (self._first_best[0].copy() if self._first_best is not None
                      else (np.asarray(enc.lower, float) + np.asarray(enc.upper, float)) / 2)
        elif self._irun == 0:
            self._regime = "small"
        elif sum(self._small_evals) < max(1, sum(self._large_evals)):
            self._regime = "small"
            self._runs_with_small += 1
            sigma = self.sigma0 * 0.01 ** self._rng.uniform()
            multiplier = 2 ** (self._irun - self._runs_with_small)
            popsize = max(2, int(self.popsize0 * multiplier ** (self._rng.uniform() ** 2)))
            maxiter = max(1.0, min(self._maxiter0, 0.5 * sum(self._large_evals) / popsize))
        else:
            self._regime = "large"
            popsize = self.popsize0 * 2 ** (self._irun - self._runs_with_small)
            maxiter = self._maxiter0
        if x0 is None:
            x0 = self._uniform(self._rng)
        opts: dict[str, Any] = {
            "popsize": popsize,
            "CMA_stds": list(self.stds),
            "randn": self._randn,
            "seed": np.nan,  # do not touch np.random's global state
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        if maxiter is not None:
            opts["maxiter"] = maxiter
        self._es = cma.CMAEvolutionStrategy(x0, sigma, opts)
        if self._irun == 0:
            self._maxiter0 = float(self._es.opts["maxiter"])
        self._run_evals = 0
        self._run_info = {"run": self._irun, "regime": self._regime, "popsize": popsize,
                          "sigma0": sigma}

    def _end_run(self, stop: dict[str, Any]) -> None:
        """Close the current run; ``stop``: the stop conditions that ended it."""
        assert self._es is not None
        (self._small_evals if self._regime == "small" else self._large_evals).append(
            self._run_evals)
        self.runs.append({**self._run_info, "evaluations": self._run_evals, "stop": stop})
        self._irun += 1
        self._es = None

    def _reference_stop(self, f: list[float]) -> dict[str, Any]:
        """The reference's stop rules that hold after a generation of objectives ``f``
        (empty: go on)."""
        assert self._es is not None
        es, f = self._es, sorted(f, reverse=True)
        mu = max(1, len(f) // 2)
        eig = np.asarray(es.D, float) ** 2  # eigenvalues of C (pycma's D = their roots)
        out: dict[str, Any] = {}
        if abs(f[0] - f[mu - 1]) < 1e-12:
            out["flat_parent_fitness"] = f[0]
        if eig.max() > 1e14 * eig.min():
            out["condition_number"] = float(eig.max() / eig.min())
        if es.sigma * np.sqrt(eig.max()) < 1e-11:
            out["small_area"] = float(es.sigma * np.sqrt(eig.max()))
        return out

    @property
    def es(self) -> cma.CMAEvolutionStrategy | None:
        """The current pycma optimiser (None between runs)."""
        return self._es

    # --- generations -----------------------------------------------------------------

    def _sample_generation(self) -> list[np.ndarray]:
        assert self._es is not None
        enc = self.space.encoding
        X = [np.asarray(x) for x in self._es.ask()]
        for i, x in enumerate(X):
            tries = 0
            while not enc.in_bounds(x):
                if tries >= self.max_resamples:
                    warnings.warn("CMA-ES: resampling limit reached, clipping into bounds",
                                  stacklevel=4)
                    x = np.clip(x, enc.lower, enc.upper)
                    break
                x = np.asarray(self._es.ask(1)[0])
                tries += 1
            X[i] = x
        return X

    def _propose(self, n: int, first_id: int) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        while len(out) < n:
            if self._gen_X is None:
                if self._es is None:
                    self._start_run()
                self._gen_X = self._sample_generation()
                self._gen_first_id = first_id + len(out)
                self._gen_issued = 0
                self._gen_f = {}
            remaining = len(self._gen_X) - self._gen_issued
            if remaining == 0:
                break  # synchronous: wait for this generation's tells
            take = min(n - len(out), remaining)
            out.extend(self._gen_X[self._gen_issued:self._gen_issued + take])
            self._gen_issued += take
        return out

    def _observe(self, eval_id: int, params: np.ndarray, objective: float,
                 measures: np.ndarray) -> None:
        self._add_in_order(eval_id, params, objective, measures)
        assert self._gen_X is not None and self._es is not None
        slot = eval_id - self._gen_first_id
        assert 0 <= slot < len(self._gen_X), (eval_id, self._gen_first_id)
        self._gen_f[slot] = objective
        if len(self._gen_f) < len(self._gen_X):
            return
        X = self._gen_X
        f = [self._gen_f[i] for i in range(len(X))]
        # pycma minimises; the objective (time to completion) is maximised.
        self._es.tell(X, [-v for v in f])
        self._run_evals += len(X)
        self._gen_X = None
        if self.restarts == "reference":
            for x, v in zip(X, f, strict=True):  # slot order = evaluation-id order
                if self._first_best is None or v > self._first_best[1]:
                    self._first_best = (np.asarray(x, float).copy(), float(v))
            stop = self._reference_stop(f)
        else:
            stop = dict(self._es.stop())
        if stop:
            self._end_run(stop)

    @property
    def restart_count(self) -> int:
        """Number of finished runs (restarts so far)."""
        return self._irun

    def best(self) -> tuple[np.ndarray, float] | None:
        """Best (params, objective [s]) over all evaluations, from the pseudo-archive."""
        elite = self.archive.best_elite
        if elite is None:
            return None
        return np.asarray(elite["solution"]), float(elite["objective"])


