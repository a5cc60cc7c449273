"""The search loop: ask the search, dispatch to an evaluator pool, record, tell, resume.

``run_search(config, evaluator, run_dir)`` drives any :class:`~sa_qd_master.search.base.Search`
against any :class:`Evaluator` (the ROS dispatcher, or
:class:`~sa_qd_master.runs.local_evaluator.InProcessEvaluator`) until the budget is recorded.

Per result, in this order: validate, append the log line (fsynced), tell the search.
Checkpoints are written only between results, every ``config.checkpoint_every``
recorded evaluations, at the start and at the end; they hold the pickled search
(archive, optimiser, RNG state, pending ids with params) and the retry counts.

Resume (``resume=True``): load the checkpoint, then replay every log line whose id the
checkpointed search has not been told, in log order: first ``ask`` until as many ids are
issued as when the line was recorded (``issued_before_tell``; asks are split-invariant,
so this regenerates exactly the ids issued after the checkpoint, and the replayed params
are checked against the log), then ``tell``. Ids still pending afterwards are
re-dispatched with their original params; nothing recorded is lost or counted twice.

Outcomes are ignored (with a warning) when their run id is another run's, their id was
already recorded, or their id is not in flight. Failed outcomes (``ok=False``: transport
loss, worker crash, evaluation error) are re-submitted with the same id and params up to
``config.dispatch.max_retries`` times; one more failure writes a checkpoint and raises
RuntimeError (fix the cause, then resume).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import sys
import time
import uuid
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Protocol, runtime_checkable

import numpy as np

from sa_qd_master.runs.config import RunConfig
from sa_qd_master.runs.run_dir import RunDir
from sa_qd_master.search.archive import coverage, qd_score
from sa_qd_master.search.base import SearchBase

__all__ = [
    "EvalOptions",
    "EvalOutcome",
    "Evaluator",
    "ProgressLine",
    "Summary",
    "eval_seed",
    "run_search",
]

_LOG = logging.getLogger(__name__)


# --- the evaluator seam --------------------------------------------------------------

@dataclass(frozen=True)
class EvalOptions:
    """Per-request options carried with every scenario.

    Attributes:
        run_id: Id of the run; outcomes must echo it.
        policy: Assistance policy name ('ho', 'ho-nolinear', 'blend-timid', 'blend-aggressive').
        sim: 'kinematic' or 'dynamic'.
        rate_hz: Control rate [Hz]; None = the worker's default.
        seed: Per-evaluation seed (:func:`eval_seed` of the run seed and the eval id), for
            any stochastic part of an evaluation, so it can be replayed.
    """

    run_id: str
    policy: str = "ho"
    sim: str = "kinematic"
    rate_hz: float | None = None
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return dataclasses.asdict(self)

    def worker_options(self) -> dict[str, Any]:
        """``{"policy", "sim", "rate_hz"}``: the options
        ``sa_qd_worker.sim.episode.evaluate_scenario`` accepts."""
        return {"policy": self.policy, "sim": self.sim, "rate_hz": self.rate_hz}


@dataclass(frozen=True)
class EvalOutcome:
    """Result of one evaluation attempt, as returned by :meth:`Evaluator.poll`.

    Attributes:
        eval_id: The evaluation id that was submitted.
        run_id: The run id from the request's options.
        ok: True when the evaluation completed and the fields below are valid.
        error: Why it failed (ok=False): transport loss, timeout, worker crash, exception.
        assessment: Time to completion [s] (the objective), capped by the worker.
        measures: ``{measure name: value}``; must contain the space's measures.
        clipped: Names of measures the worker clipped into their range.
        reached: The end effector reached the human's goal.
        collided: The end effector touched the obstacle.
        bag_path: Recording of the episode, if any.
        worker_id: Which worker evaluated it.
        wall_time: Wall-clock duration of the evaluation on the worker [s].
    """

    eval_id: int
    run_id: str
    ok: bool
    error: str | None = None
    assessment: float | None = None
    measures: Mapping[str, float] = field(default_factory=dict)
    clipped: tuple[str, ...] = ()
    reached: bool = False
    collided: bool = False
    bag_path: str | None = None
    worker_id: str = ""
    wall_time: float = 0.0

    @classmethod
    def from_result(cls, eval_id: int, run_id: str, result: Mapping[str, Any], *,
                    worker_id: str = "", wall_time: float = 0.0) -> EvalOutcome:
        """Successful outcome from an ``evaluate_fn`` result dict.

        ``result`` keys: ``assessment`` [s] and ``measures`` ({name: value}) required;
        ``clipped`` (list of names), ``reached``, ``collided``, ``bag_path``,
        ``wall_time`` optional.
        """
        return cls(
            eval_id=int(eval_id), run_id=run_id, ok=True,
            assessment=float(result["assessment"]),
            measures={str(k): float(v) for k, v in dict(result["measures"]).items()},
            clipped=tuple(str(c) for c in result.get("clipped", ()) or ()),
            reached=bool(result.get("reached", False)),
            collided=bool(result.get("collided", False)),
            bag_path=result.get("bag_path"),
            worker_id=worker_id,
            wall_time=float(result.get("wall_time", wall_time)),
        )

    @classmethod
    def failure(cls, eval_id: int, run_id: str, error: str, *, worker_id: str = "",
                wall_time: float = 0.0) -> EvalOutcome:
        """Failed outcome (``ok=False``)."""
        return cls(eval_id=int(eval_id), run_id=run_id, ok=False, error=error,
                   worker_id=worker_id, wall_time=wall_time)


@runtime_checkable
class Evaluator(Protocol):
    """An asynchronous pool of evaluation slots.

    The loop calls ``capacity()``, then ``submit`` at most that many times, then
    ``poll``. The pool owns transport details (timeouts, per-worker queues, re-sending
    a request it lost, always with the same eval id and scenario); it reports every
    submitted id back exactly once per ``submit`` as an :class:`EvalOutcome`, with
    ``ok=False`` if it gave up. Duplicate or stale outcomes are tolerated (ignored).
    """

    def capacity(self) -> int:
        """Number of submissions the pool accepts right now (>= 0)."""
        ...

    def submit(self, eval_id: int, scenario: Any, options: EvalOptions) -> None:
        """Start evaluating ``scenario`` (a ``sa_qd_assist.core.scenario.Scenario``)."""
        ...

    def poll(self, timeout_s: float) -> list[EvalOutcome]:
        """Wait up to ``timeout_s`` [s] for at least one outcome; return all ready ones."""
        ...


def eval_seed(run_seed: int, eval_id: int) -> int:
    """Per-evaluation seed in [0, 2**32) derived from the run seed and the eval id."""
    return int(np.random.SeedSequence([int(run_seed), int(eval_id)]).generate_state(1)[0])


# --- progress and summary ------------------------------------------------------------

class ProgressLine:
    """A one-line progress display on a TTY (``\\r``-rewritten); silent otherwise.

    Args:
        total: Budget (evaluations).
        stream: Where to write (default stderr).
        enabled: None = only if ``stream`` is a TTY.
        min_interval_s: Minimum time between redraws [s].
    """

    def __init__(self, *, total: int, stream: IO[str] | None = None, enabled: bool | None = None,
                 min_interval_s: float = 0.25) -> None:
        self.total = int(total)
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.enabled = bool(isatty()) if enabled is None else enabled
        self.min_interval_s = float(min_interval_s)
        self._last_draw = 0.0
        self._window: deque[tuple[float, int]] = deque(maxlen=50)
        self._width = 0

    def update(self, done: int, cov: float, qd: float, *, force: bool = False) -> None:
        """Redraw with ``done`` evaluations, coverage in [0, 1] and QD-score."""
        now = time.monotonic()
        self._window.append((now, done))
        if not self.enabled or (not force and now - self._last_draw < self.min_interval_s):
            return
        self._last_draw = now
        (t0, n0), (t1, n1) = self._window[0], self._window[-1]
        rate = (n1 - n0) / (t1 - t0) if t1 > t0 else 0.0
        frac = done / self.total if self.total else 1.0
        bar = "#" * int(20 * frac) + "-" * (20 - int(20 * frac))
        text = (f"[{bar}] {done}/{self.total} {rate:6.1f} eval/s  coverage {100 * cov:5.1f}%  "
                f"QD {qd:10.1f}")
        pad = max(0, self._width - len(text))
        self._width = len(text)
        self.stream.write("\r" + text + " " * pad)
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled and self._width:
            self.stream.write("\n")
            self.stream.flush()
            self._width = 0


@dataclass(frozen=True)
class Summary:
    """Outcome of :func:`run_search`.

    Attributes:
        run_id, algorithm, space, run_dir: Identification.
        evaluations: Recorded evaluations (== budget when complete).
        coverage: Filled cells / cells, in [0, 1].
        qd_score: Sum of elite assessments [s].
        num_elites: Filled cells.
        best_objective: Largest assessment in the archive [s] (None if empty).
        retries: Re-submissions after failed outcomes (this session).
        ignored: Outcomes ignored (foreign run id, duplicate, unknown id) (this session).
        replayed: Log lines replayed on resume.
        resumed: Whether this session resumed a run.
        wall_time_s: Duration of this session [s].
    """

    run_id: str
    algorithm: str
    space: str
    run_dir: str
    evaluations: int
    coverage: float
    qd_score: float
    num_elites: int
    best_objective: float | None
    retries: int
    ignored: int
    replayed: int
    resumed: bool
    wall_time_s: float

    def line(self) -> str:
        """One-line human summary."""
        best = "n/a" if self.best_objective is None else f"{self.best_objective:.2f} s"
        return (f"{self.algorithm} on {self.space}: {self.evaluations} evaluations, coverage "
                f"{100 * self.coverage:.1f}%, QD-score {self.qd_score:.1f}, best {best}, "
                f"{self.wall_time_s:.1f} s, {self.retries} retries, {self.ignored} ignored "
                f"(run {self.run_id}, {self.run_dir})")


# --- the loop ------------------------------------------------------------------------

@dataclass
class _Flight:
    params: np.ndarray
    scenario: Any
    submitted_at: float = 0.0


_RESUME_FREE_KEYS = ("dispatch", "checkpoint_every")


def _config_diff(stored: RunConfig, given: RunConfig) -> list[str]:
    a, b = stored.to_dict(), given.to_dict()
    diffs = []
    for key in a:
        if key in _RESUME_FREE_KEYS:
            continue
        if a[key] != b[key]:
            diffs.append(f"{key} ({a[key]!r} in the run, {b[key]!r} given)")
    return diffs


class _Loop:
    """State of one run_search session (kept out of run_search for readability)."""

    def __init__(self, config: RunConfig, evaluator: Evaluator, rd: RunDir, *, progress: bool,
                 poll_timeout_s: float, stream: IO[str] | None) -> None:
        self.config = config
        self.evaluator = evaluator
        self.rd = rd
        self.poll_timeout_s = poll_timeout_s
        self.search: SearchBase
        self.run_id = ""
        self.recorded: set[int] = set()
        self.bag_paths: dict[int, str | None] = {}
        self.attempts: dict[int, int] = {}
        self.inflight: dict[int, _Flight] = {}
        self.to_submit: deque[int] = deque()
        self.retries = 0
        self.ignored = 0
        self.replayed = 0
        self.elapsed_before = 0.0
        self.t_start = time.monotonic()
        self.last_checkpoint = 0
        self.show_progress = progress
        self.bar = ProgressLine(total=config.evaluations, stream=stream,
                               enabled=None if progress else False)

    # --- setup ---------------------------------------------------------------------

    def start_new(self) -> None:
        self.rd.init(self.config)
        self.search = self.config.make_search()
        self.run_id = uuid.uuid4().hex[:12]
        self.rd.reset_progress()
        self.checkpoint()

    def start_resume(self) -> None:
        ckpt = self.rd.read_checkpoint()
        self.search = ckpt["search"]
        self.run_id = ckpt["run_id"]
        self.attempts = dict(ckpt.get("attempts", {}))
        self.elapsed_before = float(ckpt.get("elapsed_s", 0.0))
        n_ckpt = int(ckpt["n_recorded"])
        records = self.rd.read_evaluations(repair=True)
        told_in_ckpt = set(range(self.search.n_issued)) - set(self.search.pending)
        kept_rows = [r for r in self.rd.read_progress() if r["evaluations"] <= n_ckpt]
        self.rd.reset_progress(kept_rows)
        seen: set[int] = set()
        for rec in records:
            eval_id = int(rec["id"])
            if eval_id in seen:
                _LOG.warning("resume: duplicate log line for id %d ignored", eval_id)
                continue
            seen.add(eval_id)
            self.bag_paths[eval_id] = rec.get("bag_path")
            if eval_id in told_in_ckpt:
                continue
            self._replay(rec)
        self.recorded = seen
        if len(told_in_ckpt & seen) != n_ckpt:
            raise RuntimeError(
                f"resume: checkpoint says {n_ckpt} recorded evaluations, the log has "
                f"{len(told_in_ckpt & seen)} of them"
            )
        for eval_id, params in sorted(self.search.pending.items()):
            self.inflight[eval_id] = _Flight(params=params,
                                             scenario=self.search.space.to_scenario(params))
            self.to_submit.append(eval_id)
        self.last_checkpoint = self.search.n_told
        if self.replayed:
            _LOG.info("resume: replayed %d log lines beyond the checkpoint", self.replayed)
        self.checkpoint()

    def _replay(self, rec: Mapping[str, Any]) -> None:
        search = self.search
        eval_id = int(rec["id"])
        target = int(rec["issued_before_tell"])
        while search.n_issued < target:
            if not search.ask(target - search.n_issued):
                raise RuntimeError(
                    f"resume: replay diverged: the search issues nothing at {search.n_issued} "
                    f"ids while the log had {target} issued when id {eval_id} was told"
                )
        pending = search.pending
        if eval_id not in pending:
            raise RuntimeError(f"resume: replay diverged: id {eval_id} is not pending")
        if not np.array_equal(pending[eval_id], np.asarray(rec["params"], dtype=float)):
            raise RuntimeError(
                f"resume: replay diverged: id {eval_id} params {pending[eval_id].tolist()} "
                f"!= logged {rec['params']}"
            )
        search.tell(eval_id, float(rec["assessment"]),
                    search.space.measures_array(rec["measures"]))
        self.attempts.pop(eval_id, None)
        self.replayed += 1
        self._progress_row()

    # --- main loop -----------------------------------------------------------------

    def options(self, eval_id: int) -> EvalOptions:
        c = self.config
        return EvalOptions(run_id=self.run_id, policy=c.policy, sim=c.sim, rate_hz=c.rate_hz,
                           seed=eval_seed(c.seed, eval_id))

    def submit(self, eval_id: int) -> None:
        flight = self.inflight[eval_id]
        flight.submitted_at = time.time()
        self.evaluator.submit(eval_id, flight.scenario, self.options(eval_id))

    def run(self) -> None:
        search = self.search
        while not search.done():
            cap = int(self.evaluator.capacity())
            while cap > 0 and self.to_submit:
                self.submit(self.to_submit.popleft())
                cap -= 1
            if cap > 0:
                for eval_id, params in search.ask(cap):
                    self.inflight[eval_id] = _Flight(params=params,
                                                     scenario=search.space.to_scenario(params))
                    self.submit(eval_id)
            if not self.inflight and not self.to_submit and cap > 0:
                raise RuntimeError(
                    f"search stalled: nothing in flight and {search.name} issues nothing "
                    f"({search.n_told}/{search.budget} told)"
                )
            for outcome in self.evaluator.poll(self.poll_timeout_s):
                self.handle(outcome)
                if search.n_told - self.last_checkpoint >= self.config.checkpoint_every:
                    self.checkpoint()

    def handle(self, o: EvalOutcome) -> None:
        if o.run_id != self.run_id:
            self.ignored += 1
            _LOG.warning("ignoring outcome for id %s from run %r (this run is %r)",
                         o.eval_id, o.run_id, self.run_id)
            return
        if o.eval_id in self.recorded:
            self.ignored += 1
            _LOG.warning("ignoring duplicate outcome for already recorded id %d", o.eval_id)
            return
        flight = self.inflight.get(o.eval_id)
        if flight is None:
            self.ignored += 1
            _LOG.warning("ignoring outcome for id %s, which is not in flight", o.eval_id)
            return
        error = o.error if not o.ok else self._validate(o)
        if error is not None:
            self._failed(o, error)
            return
        now = time.time()
        measures = {n: float(o.measures[n]) for n in self.search.space.measure_names}
        extra = {k: float(v) for k, v in o.measures.items() if k not in measures}
        record = {
            "id": o.eval_id,
            "run_id": self.run_id,
            "issued_before_tell": self.search.n_issued,
            "params": [float(v) for v in flight.params],
            "scenario": flight.scenario.to_dict(),
            "assessment": float(o.assessment),  # type: ignore[arg-type]
            "measures": measures,
            "other_measures": extra,
            "clipped": list(o.clipped),
            "reached": bool(o.reached),
            "collided": bool(o.collided),
            "worker": o.worker_id,
            "bag_path": o.bag_path,
            "attempts": self.attempts.get(o.eval_id, 0) + 1,
            "timings": {
                "wall_time_s": float(o.wall_time),
                "latency_s": now - flight.submitted_at,
                "submitted_at": flight.submitted_at,
                "recorded_at": now,
            },
        }
        self.rd.append_evaluation(record)
        self.search.tell(o.eval_id, float(o.assessment),  # type: ignore[arg-type]
                         self.search.space.measures_array(measures))
        self.recorded.add(o.eval_id)
        self.bag_paths[o.eval_id] = o.bag_path
        self.attempts.pop(o.eval_id, None)
        del self.inflight[o.eval_id]
        if o.eval_id in self.to_submit:  # a late success of an attempt reported as failed
            self.to_submit.remove(o.eval_id)
        self._progress_row()

    def _validate(self, o: EvalOutcome) -> str | None:
        if o.assessment is None or not math.isfinite(o.assessment):
            return f"malformed outcome: assessment {o.assessment!r} is not a finite number"
        try:
            self.search.space.measures_array(o.measures)
        except (ValueError, TypeError) as exc:
            return f"malformed outcome: {exc}"
        return None

    def _failed(self, o: EvalOutcome, error: str) -> None:
        n = self.attempts.get(o.eval_id, 0) + 1
        self.attempts[o.eval_id] = n
        max_retries = self.config.dispatch.max_retries
        if n > max_retries:
            self.checkpoint()
            raise RuntimeError(
                f"evaluation {o.eval_id} failed {n} times (max_retries={max_retries}); "
                f"last error (worker {o.worker_id or '?'}): {error}. The run is checkpointed; "
                "fix the cause and resume."
            )
        self.retries += 1
        _LOG.warning("evaluation %d failed (attempt %d of %d, worker %s): %s; re-submitting",
                     o.eval_id, n, max_retries + 1, o.worker_id or "?", error)
        self.to_submit.append(o.eval_id)

    # --- persistence ---------------------------------------------------------------

    def elapsed(self) -> float:
        return self.elapsed_before + (time.monotonic() - self.t_start)

    def _progress_row(self) -> None:
        a = self.search.archive
        cov, qd = coverage(a), qd_score(a)
        self.rd.append_progress({"evaluations": self.search.n_told, "coverage": cov,
                                 "qd_score": qd, "num_elites": len(a),
                                 "elapsed_s": self.elapsed()})
        self.bar.update(self.search.n_told, cov, qd)

    def checkpoint(self) -> None:
        self.rd.flush()
        self.rd.write_checkpoint({
            "run_id": self.run_id,
            "search": self.search,
            "n_recorded": self.search.n_told,
            "attempts": dict(self.attempts),
            "elapsed_s": self.elapsed(),
            "saved_at": time.time(),
        })
        self.last_checkpoint = self.search.n_told

    def finish(self, *, plots: bool) -> None:
        self.checkpoint()
        self.rd.save_archive(self.search.archive, self.search.space, self.bag_paths)
        if not plots:
            return
        try:
            from sa_qd_master.runs import plots

            plots.plot_run(self.rd.path, archive=self.search.archive, space=self.search.space)
        except Exception as exc:  # plotting must never lose a finished run
            _LOG.warning("plots failed: %s", exc)

    def summary(self, resumed: bool) -> Summary:
        a = self.search.archive
        best = a.stats.obj_max
        return Summary(
            run_id=self.run_id, algorithm=self.config.algorithm, space=self.config.space,
            run_dir=str(self.rd.path), evaluations=self.search.n_told, coverage=coverage(a),
            qd_score=qd_score(a), num_elites=len(a),
            best_objective=None if best is None else float(best),
            retries=self.retries, ignored=self.ignored, replayed=self.replayed,
            resumed=resumed, wall_time_s=time.monotonic() - self.t_start,
        )


def run_search(
    config: RunConfig | None,
    evaluator: Evaluator,
    run_dir: str | Path,
    *,
    resume: bool = False,
    progress: bool = True,
    poll_timeout_s: float = 0.1,
    stream: IO[str] | None = None,
    plots: bool = True,
) -> Summary:
    """Run (or resume) a search until its budget is recorded.

    Args:
        config: The run's configuration. On resume it may be None (the run dir's
            ``config.toml`` is used); otherwise it must match the stored one except for
            ``dispatch.*`` and ``checkpoint_every``, which are taken from ``config``.
        evaluator: The evaluation pool (not closed here).
        run_dir: Run directory; must not hold a run unless ``resume``.
        resume: Continue the run in ``run_dir`` from its checkpoint and log.
        progress: Show a progress line on a TTY and print the final summary line.
        poll_timeout_s: ``evaluator.poll`` timeout [s].
        stream: Where progress/summary go (default stderr).
        plots: Write ``heatmap.png`` and ``qd_score.png`` at the end.

    Returns:
        The :class:`Summary`.

    Raises:
        FileExistsError: ``run_dir`` holds a run and ``resume`` is False.
        FileNotFoundError: ``resume`` without a checkpoint.
        ValueError: ``config`` differs from the stored one on resume; config is None
            without resume.
        RuntimeError: An evaluation failed more than ``max_retries`` times, or the
            replay on resume diverged from the log.
    """
    rd = RunDir(run_dir)
    if resume:
        stored = rd.load_config()
        if config is not None:
            diffs = _config_diff(stored, config)
            if diffs:
                raise ValueError("resume: the given config differs from the run's config.toml "
                                 "in: " + "; ".join(diffs))
            stored = dataclasses.replace(stored, dispatch=config.dispatch,
                                         checkpoint_every=config.checkpoint_every)
        config = stored
    elif config is None:
        raise ValueError("config: expected a RunConfig for a new run, got None")
    loop = _Loop(config, evaluator, rd, progress=progress, poll_timeout_s=poll_timeout_s,
                 stream=stream)
    try:
        if resume:
            loop.start_resume()
        else:
            loop.start_new()
        loop.run()
        loop.finish(plots=plots)
    finally:
        loop.bar.close()
        rd.close()
    summary = loop.summary(resume)
    if progress:
        out = stream if stream is not None else sys.stderr
        print(summary.line(), file=out, flush=True)
    return summary
