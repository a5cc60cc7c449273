"""An :class:`~sa_qd_master.runs.search_loop.Evaluator` running evaluations in local processes.

``InProcessEvaluator(evaluate_fn, n_procs=...)`` calls
``evaluate_fn(scenario_dict, options_dict) -> result dict`` (the real one is
``sa_qd_worker.sim.episode.evaluate_scenario``) in a ``ProcessPoolExecutor``; ``n_procs=0``
evaluates serially inside ``poll`` (deterministic order, handy for tests and debugging).

``evaluate_fn`` receives ``options.worker_options()`` (policy, sim, rate_hz; exactly what
``evaluate_scenario`` accepts), or ``options.to_dict()`` (adds run_id, seed) with
``full_options=True``. It must be picklable by reference (a module-level function) and its result
dict must hold ``assessment`` [s] and ``measures`` ({name: value});
``reached``, ``collided``, ``bag_path`` are optional (see ``EvalOutcome.from_result``).
An exception inside ``evaluate_fn`` and a crashed worker process both come back as
``ok=False`` outcomes (the search loop retries them); a crashed pool is recreated.
The default start method is "spawn" (no inherited threads, PyBullet or ROS state).
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import time
import traceback
from collections import deque
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the module stays stdlib-only so spawned workers import it fast
    from sa_qd_master.runs.evaluator import EvalOptions, EvalOutcome

__all__ = ["EvaluateFn", "InProcessEvaluator"]

EvaluateFn = Callable[[dict[str, Any], dict[str, Any]], Mapping[str, Any]]


def _evaluate_one(evaluate_fn: EvaluateFn, scenario: dict[str, Any],
                  options: dict[str, Any], worker_prefix: str) -> dict[str, Any]:
    """Run one evaluation (in a worker process); a plain dict, turned into an
    EvalOutcome by the parent: ``{"ok", "result" | "error", "worker_id", "wall_time"}``."""
    worker_id = f"{worker_prefix}-{os.getpid()}"
    t0 = time.perf_counter()
    try:
        result = dict(evaluate_fn(scenario, options))
        return {"ok": True, "result": result, "worker_id": worker_id,
                "wall_time": time.perf_counter() - t0}
    except Exception as exc:  # reported, not raised: the loop decides about retries
        tb = traceback.format_exc(limit=5)
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}\n{tb}",
                "worker_id": worker_id, "wall_time": time.perf_counter() - t0}


def _to_outcome(eval_id: int, run_id: str, raw: dict[str, Any]) -> EvalOutcome:
    from sa_qd_master.runs.evaluator import EvalOutcome

    if raw["ok"]:
        try:
            return EvalOutcome.from_result(eval_id, run_id, raw["result"],
                                           worker_id=raw["worker_id"], wall_time=raw["wall_time"])
        except (KeyError, TypeError, ValueError) as exc:
            return EvalOutcome.failure(eval_id, run_id, f"malformed result: {exc!r}",
                                       worker_id=raw["worker_id"], wall_time=raw["wall_time"])
    return EvalOutcome.failure(eval_id, run_id, raw["error"], worker_id=raw["worker_id"],
                               wall_time=raw["wall_time"])


def _scenario_dict(scenario: Any) -> dict[str, Any]:
    if hasattr(scenario, "to_dict"):
        return scenario.to_dict()
    if isinstance(scenario, Mapping):
        return dict(scenario)
    raise TypeError(f"scenario: expected a Scenario or a dict, got {type(scenario).__name__}")


class InProcessEvaluator:
    """Local process pool implementing the Evaluator protocol.

    Args:
        evaluate_fn: ``(scenario_dict, options_dict) -> result dict``.
        n_procs: Worker processes; None = ``os.cpu_count()``; 0 = serial in ``poll``.
        in_flight_per_proc: Submissions queued per process (capacity = n_procs x this).
        mp_context: multiprocessing start method ("spawn", "forkserver", "fork").
        worker_prefix: Prefix of the reported worker ids ("<prefix>-<pid>").
        full_options: Pass ``options.to_dict()`` instead of ``options.worker_options()``.

    Raises:
        ValueError: Invalid n_procs / in_flight_per_proc / mp_context.
    """

    def __init__(self, evaluate_fn: EvaluateFn, *, n_procs: int | None = None,
                 in_flight_per_proc: int = 1, mp_context: str = "spawn",
                 worker_prefix: str = "local", full_options: bool = False) -> None:
        if not callable(evaluate_fn):
            raise ValueError(f"evaluate_fn: expected a callable, got {evaluate_fn!r}")
        n_procs = (os.cpu_count() or 1) if n_procs is None else n_procs
        if n_procs < 0:
            raise ValueError(f"n_procs: expected >= 0, got {n_procs}")
        if in_flight_per_proc < 1:
            raise ValueError(f"in_flight_per_proc: expected >= 1, got {in_flight_per_proc}")
        if mp_context not in multiprocessing.get_all_start_methods():
            raise ValueError(f"mp_context: expected one of {multiprocessing.get_all_start_methods()}, "
                             f"got {mp_context!r}")
        self.evaluate_fn = evaluate_fn
        self.n_procs = int(n_procs)
        self.slots = max(1, self.n_procs) * int(in_flight_per_proc)
        self.mp_context = mp_context
        self.worker_prefix = worker_prefix
        self.full_options = bool(full_options)
        self._executor: ProcessPoolExecutor | None = None
        self._futures: dict[Future[dict[str, Any]], tuple[int, str]] = {}
        self._done: queue.Queue[EvalOutcome] = queue.Queue()
        self._serial: deque[tuple[int, str, dict[str, Any], dict[str, Any]]] = deque()
        self._closed = False

    # --- Evaluator protocol ----------------------------------------------------------

    def capacity(self) -> int:
        """Free slots now."""
        busy = len(self._serial) if self.n_procs == 0 else len(self._futures)
        return max(0, self.slots - busy)

    def submit(self, eval_id: int, scenario: Any, options: EvalOptions) -> None:
        """Queue one evaluation.

        Raises:
            RuntimeError: The evaluator is closed.
        """
        if self._closed:
            raise RuntimeError("submit() after close()")
        scen = _scenario_dict(scenario)
        opts = options.to_dict() if self.full_options else options.worker_options()
        if self.n_procs == 0:
            self._serial.append((int(eval_id), options.run_id, scen, opts))
            return
        args = (self.evaluate_fn, scen, opts, self.worker_prefix)
        try:
            future = self._pool().submit(_evaluate_one, *args)
        except BrokenProcessPool:
            self._reset_pool()
            future = self._pool().submit(_evaluate_one, *args)
        self._futures[future] = (int(eval_id), options.run_id)
        future.add_done_callback(self._on_done)

    def poll(self, timeout_s: float) -> list[EvalOutcome]:
        """Wait up to ``timeout_s`` [s] for an outcome; return all ready outcomes."""
        if self.n_procs == 0:
            out = []
            while self._serial:
                eval_id, run_id, scen, opts = self._serial.popleft()
                raw = _evaluate_one(self.evaluate_fn, scen, opts, self.worker_prefix)
                out.append(_to_outcome(eval_id, run_id, raw))
            return out
        out = []
        try:
            out.append(self._done.get(timeout=max(0.0, timeout_s)) if timeout_s > 0
                       else self._done.get_nowait())
        except queue.Empty:
            return []
        while True:
            try:
                out.append(self._done.get_nowait())
            except queue.Empty:
                break
        return out

    # --- pool management -------------------------------------------------------------

    def _pool(self) -> ProcessPoolExecutor:
        if self._executor is None:
            self._executor = ProcessPoolExecutor(
                max_workers=self.n_procs,
                mp_context=multiprocessing.get_context(self.mp_context),
            )
        return self._executor

    def _reset_pool(self) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
        self._executor = None

    def _on_done(self, future: Future[dict[str, Any]]) -> None:
        from sa_qd_master.runs.evaluator import EvalOutcome

        eval_id, run_id = self._futures.pop(future, (-1, ""))
        try:
            outcome = _to_outcome(eval_id, run_id, future.result())
        except BrokenProcessPool as exc:
            outcome = EvalOutcome.failure(eval_id, run_id, f"worker process died: {exc}",
                                          worker_id=self.worker_prefix)
        except BaseException as exc:  # cancelled or unpicklable result
            outcome = EvalOutcome.failure(eval_id, run_id, f"{type(exc).__name__}: {exc}",
                                          worker_id=self.worker_prefix)
        self._done.put(outcome)

    def close(self) -> None:
        """Shut the pool down (pending evaluations are cancelled)."""
        self._closed = True
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None

    def __enter__(self) -> InProcessEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
