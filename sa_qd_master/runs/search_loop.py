"""The search loop: ask the search, dispatch to an evaluator pool, record, tell, resume.

(About 500 lines: one state machine, the loop and its resume, kept together.)

``run_search(config, evaluator, run_dir)`` drives any :class:`~sa_qd_master.search.base.Search`
against any :class:`Evaluator` (the ROS dispatcher, or
:class:`~sa_qd_master.runs.local_evaluator.InProcessEvaluator`) until the budget is recorded.

Per result, in this order: validate, append the log line (fsynced), tell the search.
Checkpoints are written only between results, every ``config.checkpoint_every``
recorded evaluations, at the start and at the end; they are data only (JSON: run id,
recorded count, retry counts of ids in flight, elapsed time), never a pickle.

Resume (``resume=True``): build the search afresh from the config and replay every log
line, in log order: first ``ask`` until as many ids are issued as when the line was
recorded (``issued_before_tell``; asks are split-invariant, so this regenerates exactly
the ids issued in the run, and the replayed params are checked against the log), then
``tell``. Ids still pending afterwards are re-dispatched with their original params;
nothing recorded is lost or counted twice. The log alone rebuilds the run: a missing,
damaged or other-version checkpoint only costs the retry counts (a warning says so).

The whole session holds the run directory's lock (:meth:`RunDir.lock`): a second writer
of the same directory is refused with the holder's pid.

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
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from sa_qd_master.runs.config import RunConfig
from sa_qd_master.runs.evaluation_record import EvaluationRecord, Timings
from sa_qd_master.runs.evaluator import EvalOptions, EvalOutcome, Evaluator, eval_seed
from sa_qd_master.runs.progress import ProgressLine
from sa_qd_master.runs.provenance import record_session
from sa_qd_master.runs.run_dir import RunDir
from sa_qd_master.search.archive import coverage, qd_score
from sa_qd_master.search.base import SearchBase

__all__ = ["Summary", "rebuild_search", "replay_record", "run_search"]

_LOG = logging.getLogger(__name__)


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


# --- replay ------------------------------------------------------------------------

def replay_record(search: SearchBase, rec: EvaluationRecord) -> None:
    """Ask until ``rec.issued_before_tell`` ids are issued, check its params, tell it.

    Raises:
        RuntimeError: the replay diverged from the log.
    """
    eval_id = rec.id
    target = rec.issued_before_tell
    while search.n_issued < target:
        if not search.ask(target - search.n_issued):
            search.settle()
            if search.ask(target - search.n_issued):
                continue
            raise RuntimeError(
                f"resume: replay diverged: the search issues nothing at {search.n_issued} "
                f"ids while the log had {target} issued when id {eval_id} was told"
            )
    pending = search.pending
    if eval_id not in pending:
        raise RuntimeError(f"resume: replay diverged: id {eval_id} is not pending")
    if not np.array_equal(pending[eval_id], np.asarray(rec.params, dtype=float)):
        raise RuntimeError(
            f"resume: replay diverged: id {eval_id} params {pending[eval_id].tolist()} "
            f"!= logged {list(rec.params)}"
        )
    search.tell(eval_id, search.space.objective(rec.assessment), search.space.measures_array(rec.measures))


def rebuild_search(config: RunConfig, records: Iterable[EvaluationRecord]) -> SearchBase:
    """The run's search rebuilt from scratch by replaying its log (duplicate ids skipped):
    the same archive, optimiser and RNG state as the run had after its last record."""
    search = config.make_search()
    seen: set[int] = set()
    for rec in records:
        if rec.id not in seen:
            seen.add(rec.id)
            replay_record(search, rec)
    return search


# --- the loop ------------------------------------------------------------------------

@dataclass
class _Flight:
    params: np.ndarray
    scenario: Any
    submitted_at: float = 0.0




class _Loop:
    """State of one run_search session (kept out of run_search for readability)."""

    def __init__(self, config: RunConfig, evaluator: Evaluator, rd: RunDir, *, progress: bool,
                 poll_timeout_s: float, stream: IO[str] | None, progress_every_s: float = 10.0,
                 progress_sink: Callable[[str], None] | None = None) -> None:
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
        self._progress_from = 0
        self.show_progress = progress
        self.bar = ProgressLine(total=config.evaluations, stream=stream,
                               enabled=None if progress else False, interval_s=progress_every_s,
                               sink=progress_sink)

    # --- setup ---------------------------------------------------------------------

    def start_new(self) -> None:
        self.rd.init(self.config)
        record_session(self.rd.path, kind="new")
        self.search = self.config.make_search()
        self.run_id = uuid.uuid4().hex[:12]
        self.rd.reset_progress()
        self.checkpoint()

    def start_resume(self) -> None:
        record_session(self.rd.path, kind="resume")
        records = self.rd.read_evaluations(repair=True)
        ckpt: dict[str, Any] | None = None
        try:
            ckpt = self.rd.read_checkpoint()
        except FileNotFoundError:
            legacy = [p.name for p in self.rd.legacy_pickles]
            why = (f"only an older version's {', '.join(legacy)} (never unpickled)" if legacy
                   else f"no {self.rd.CHECKPOINT}")
            _LOG.warning("resume: %s; rebuilding the run from %s alone (%d records)", why, self.rd.LOG,
                         len(records))
        except (ValueError, OSError) as exc:
            _LOG.warning("resume: checkpoint unusable (%s); rebuilding the run from %s alone (%d records)",
                         exc, self.rd.LOG, len(records))
        if ckpt is not None:
            self.run_id = ckpt["run_id"]
            self.attempts = dict(ckpt["attempts"])
            self.elapsed_before = ckpt["elapsed_s"]
        else:
            self.run_id = records[0].run_id if records else uuid.uuid4().hex[:12]
        self.search = self.config.make_search()
        rows = self.rd.read_progress()
        kept_rows = [r for i, r in enumerate(rows) if r["evaluations"] == i + 1 and r["evaluations"] <= len(records)]
        if ckpt is None and kept_rows:
            self.elapsed_before = float(kept_rows[-1]["elapsed_s"])
        self.rd.reset_progress(kept_rows)
        self._progress_from = len(kept_rows)
        seen: set[int] = set()
        for rec in records:
            eval_id = rec.id
            if eval_id in seen:
                _LOG.warning("resume: duplicate log line for id %d ignored", eval_id)
                continue
            if rec.run_id != self.run_id:
                raise RuntimeError(f"resume: log line for id {eval_id} is from run {rec.run_id!r}, "
                                   f"this run is {self.run_id!r}")
            seen.add(eval_id)
            self.bag_paths[eval_id] = rec.bag_path
            self._replay(rec)
        self.recorded = seen
        if ckpt is not None and ckpt["n_recorded"] > len(seen):
            raise RuntimeError(
                f"resume: checkpoint says {ckpt['n_recorded']} recorded evaluations, the log has "
                f"{len(seen)}"
            )
        for eval_id, params in sorted(self.search.pending.items()):
            self.inflight[eval_id] = _Flight(params=params,
                                             scenario=self.search.space.to_scenario(params))
            self.to_submit.append(eval_id)
        self.last_checkpoint = self.search.n_told
        if self.replayed:
            _LOG.info("resume: replayed %d log lines", self.replayed)
        self.checkpoint()

    def _replay(self, rec: EvaluationRecord) -> None:
        search = self.search
        eval_id = rec.id
        replay_record(search, rec)
        self.attempts.pop(eval_id, None)
        self.replayed += 1
        if search.n_told > self._progress_from:
            self._progress_row()

    # --- main loop -----------------------------------------------------------------

    def options(self, eval_id: int) -> EvalOptions:
        c = self.config
        seed = eval_seed(c.seed, eval_id)
        stochastic = None if c.study_spec is None else c.study_spec.stochastic_options(seed)
        return EvalOptions(run_id=self.run_id, policy=c.policy, sim=c.sim, rate_hz=c.rate_hz,
                           seed=seed, advance_rule=c.advance_rule, stochastic=stochastic,
                           tick_timeout_s=c.dispatch.tick_timeout_s, ready_timeout_s=c.dispatch.ready_timeout_s,
                           study_digest=c.study_digest,
                           measures=() if c.study_spec is None else c.study_spec.trace_measures())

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
                self._ask_and_submit(cap)
            if not self.inflight and not self.to_submit and cap > 0:
                search.settle()  # e.g. a model still training: wait for it, then ask again
                self._ask_and_submit(cap)
            if not self.inflight and not self.to_submit and cap > 0:
                raise RuntimeError(
                    f"search stalled: nothing in flight and {search.name} issues nothing "
                    f"({search.n_told}/{search.budget} told)"
                )
            for outcome in self.evaluator.poll(self.poll_timeout_s):
                self.handle(outcome)
                if search.n_told - self.last_checkpoint >= self.config.checkpoint_every:
                    self.checkpoint()

    def _ask_and_submit(self, cap: int) -> None:
        for eval_id, params in self.search.ask(cap):
            self.inflight[eval_id] = _Flight(params=params,
                                             scenario=self.search.space.to_scenario(params))
            self.submit(eval_id)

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
        values, clipped = self.search.space.clip(o.measures)  # the run's ranges, not the worker's
        measures = {n: values[n] for n in self.search.space.measure_names}
        extra = {k: float(v) for k, v in values.items() if k not in measures}
        space = self.search.space
        assessment = space.assessment_value(o.assessment, o.measures)  # type: ignore[arg-type]
        record = EvaluationRecord(
            id=o.eval_id, run_id=self.run_id, issued_before_tell=self.search.n_issued,
            params=tuple(float(v) for v in flight.params), scenario=flight.scenario.to_dict(),
            assessment=assessment,
            measures=measures, other_measures=extra, clipped=tuple(clipped),
            reached=bool(o.reached), collided=bool(o.collided), worker=o.worker_id,
            bag_path=o.bag_path, attempts=self.attempts.get(o.eval_id, 0) + 1,
            outcome=o.outcome, stepping=dict(o.stepping),
            timings=Timings(wall_time_s=float(o.wall_time), latency_s=now - flight.submitted_at,
                            submitted_at=flight.submitted_at, recorded_at=now),
        )
        self.rd.append_evaluation(record)
        self.search.tell(o.eval_id, space.objective(assessment), space.measures_array(measures))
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
            self.search.space.clip(o.measures)
            value = self.search.space.assessment_value(o.assessment, o.measures)
            if not math.isfinite(value):
                return f"malformed outcome: assessment {self.search.space.assessment} {value!r} is not finite"
        except (ValueError, TypeError, KeyError) as exc:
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
            "n_recorded": self.search.n_told,
            "attempts": {str(k): v for k, v in sorted(self.attempts.items())},
            "elapsed_s": self.elapsed(),
            "saved_at": time.time(),
        })
        self.last_checkpoint = self.search.n_told

    def finish(self, *, plots: bool) -> None:
        self.checkpoint()
        self.rd.save_archive(self.search.archive, self.search.space, self.bag_paths)
        stats = self.search.stats()
        if stats:
            self.rd.write_search_stats(stats)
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
    progress_every_s: float = 10.0,
    progress_sink: Callable[[str], None] | None = None,
) -> Summary:
    """Run (or resume) a search until its budget is recorded.

    Args:
        config: The run's configuration. On resume it may be None (the run dir's
            ``config.toml`` is used); otherwise it must match the stored one except for
            ``dispatch.*`` and ``checkpoint_every``, which are taken from ``config``.
        evaluator: The evaluation pool (not closed here).
        run_dir: Run directory; must not hold a run unless ``resume``.
        resume: Continue the run in ``run_dir`` from its checkpoint and log.
        progress: Show progress (a live line on a TTY, a line every ``progress_every_s`` otherwise)
            and print the final summary line.
        poll_timeout_s: ``evaluator.poll`` timeout [s].
        stream: Where progress/summary go (default stderr).
        plots: Write ``heatmap.png`` and ``qd_score.png`` at the end.
        progress_every_s: Period of the progress lines (without a TTY, and to the sink) [s].
        progress_sink: Also gets each progress line and the summary line (e.g. ``/rosout``).

    Returns:
        The :class:`Summary`.

    Raises:
        FileExistsError: ``run_dir`` holds a run and ``resume`` is False.
        FileNotFoundError: ``resume`` without a config.toml.
        RunDirLockedError: another process writes ``run_dir``.
        RunDirWriteError: a write failed (disk full, ...); the run stays resumable.
        ValueError: ``config`` differs from the stored one on resume; config is None
            without resume.
        RuntimeError: An evaluation failed more than ``max_retries`` times, or the
            replay on resume diverged from the log.
    """
    rd = RunDir(run_dir)
    if not resume and rd.has_run():
        raise FileExistsError(f"{rd.path}: a run already exists here (resume it, or choose a new directory)")
    with rd.lock():
        return _run_locked(config, evaluator, rd, resume=resume, progress=progress, poll_timeout_s=poll_timeout_s,
                           stream=stream, plots=plots, progress_every_s=progress_every_s,
                           progress_sink=progress_sink)


def _run_locked(config: RunConfig | None, evaluator: Evaluator, rd: RunDir, *, resume: bool, progress: bool,
                poll_timeout_s: float, stream: IO[str] | None, plots: bool, progress_every_s: float,
                progress_sink: Callable[[str], None] | None) -> Summary:
    if resume:
        stored = rd.load_config()
        if config is not None:
            diffs = stored.differences(config)
            if diffs:
                raise ValueError("resume: the given config differs from the run's config.toml "
                                 "in: " + "; ".join(diffs))
            stored = dataclasses.replace(stored, dispatch=config.dispatch,
                                         checkpoint_every=config.checkpoint_every)
        config = stored
    elif config is None:
        raise ValueError("config: expected a RunConfig for a new run, got None")
    loop = _Loop(config, evaluator, rd, progress=progress, poll_timeout_s=poll_timeout_s,
                 stream=stream, progress_every_s=progress_every_s, progress_sink=progress_sink)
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
        if progress_sink is not None:
            progress_sink(summary.line())
    return summary
