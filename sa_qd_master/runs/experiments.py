"""The paper's experiments as plans of independent, resumable trials.

- ``table1`` (paper, "Experiments"): the behaviour spaces distance-rationality with 2 goals
  (BC1 & BC3), distance-variation with 2 goals (BC1 & BC2) and distance-variation with 3
  goals, x MAP-Elites, CMA-ES, random search (the paper's rows) plus CMA-ME and CMA-MAE;
  5 trials of 10,000 evaluations each.
- ``obstacle`` (paper, appendix "Comparing Hindsight Optimization with Policy Blending"):
  space ``obstacle`` (1 goal and a sphere), MAP-Elites, one run of 20,000 evaluations per
  assistance policy (``ho``, ``blend-timid``).

Every trial is its own run directory ``<out>/<space>-<goals>g/<algorithm>/trial-<i>``
(obstacle: ``<out>/obstacle-1g/map-elites-<policy>/trial-<i>``) with seed ``base seed + i``,
so a trial means the same thing wherever and whenever it runs, and trials can be spread
over hosts (``--first-trial``, ``--algorithms``, ``--spaces``; ``sa-qd report`` takes
several directories). Running a plan visits its trials in order:

- a finished trial (``config.toml`` equal to the plan's, every evaluation of the budget in
  ``evaluations.jsonl``, ``archive.pkl`` written after the last one) is skipped;
- an unfinished one is resumed (``run_search(..., resume=True)``);
- a new one is started;
- a run directory holding a different configuration, or locked by another process
  (``.run.lock``, the ``flock`` every writer of a run directory holds), is left alone and reported.

``<out>/experiment.toml`` records the plan: the settings and the list of trials, one
table per experiment; ``sa-qd experiment resume <out>`` runs exactly those trials again.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from sa_qd_master.runs.config import ConfigError, RunConfig
from sa_qd_master.runs.evaluation_record import read_ids
from sa_qd_master.runs.experiment_plan import (
    DEFAULTS,
    EXPERIMENTS,
    OBSTACLE_POLICIES,
    PLAN_FILE,
    TABLE1_ALGORITHMS,
    TABLE1_SPACES,
    Plan,
    Trial,
    check_plan_file,
    command_line,
    parse_space_label,
    plan_from_file,
    plan_obstacle,
    plan_table1,
    read_plan_file,
    space_label,
    write_plan,
)
from sa_qd_master.runs.run_archive import load_run_archive  # also imported from here (report/discovery.py)
from sa_qd_master.runs.run_dir import RunDir, RunDirLockedError

#: The plan's names, re-exported: callers use this module as the one entry to experiments.
__all__ = [
    "DEFAULTS",
    "EXPERIMENTS",
    "OBSTACLE_POLICIES",
    "PLAN_FILE",
    "TABLE1_ALGORITHMS",
    "TABLE1_SPACES",
    "Plan",
    "Trial",
    "TrialResult",
    "TrialStatus",
    "check_plan_file",
    "command_line",
    "format_results",
    "parse_space_label",
    "plan_from_file",
    "plan_lines",
    "plan_obstacle",
    "plan_table1",
    "read_plan_file",
    "run_plan",
    "space_label",
    "trial_metrics",
    "trial_status",
    "write_plan",
]

# --- trial state -----------------------------------------------------------------------

@dataclass(frozen=True)
class TrialStatus:
    """State of a trial's run directory.

    Attributes:
        state: ``new`` | ``done`` | ``unfinished`` | ``conflict``.
        recorded: Evaluations in the log.
        detail: Why (for ``conflict``), else "".
    """

    state: str
    recorded: int = 0
    detail: str = ""


def trial_status(run_dir: str | Path, planned: RunConfig | None = None) -> TrialStatus:
    """Classify a run directory (read only).

    ``done``: config.toml present (and equal to ``planned`` but for dispatch settings), as
    many distinct evaluation ids in the log as the budget, and ``archive.npz`` (or an older
    version's ``archive.pkl``, never read) written no earlier than the log's last line.
    ``unfinished``: a log or checkpoint to resume from (the log alone rebuilds the run).
    ``new``: nothing there. ``conflict``: anything else (another configuration, unreadable
    files).
    """
    rd = RunDir(run_dir)
    if not rd.has_run():
        return TrialStatus("new")
    try:
        stored = rd.load_config()
    except (ConfigError, OSError) as exc:
        return TrialStatus("conflict", detail=f"unreadable config.toml: {exc}")
    if planned is not None:
        diffs = stored.differences(planned, other_word="planned")
        if diffs:
            return TrialStatus("conflict", detail="holds another configuration: " + "; ".join(diffs))
    from sa_qd_master.runs.summary import is_summary, read_summary

    if is_summary(rd.path):  # a finished trial's committed summary (no log)
        try:
            n = int(read_summary(rd.path)["evaluations"])
        except (ValueError, OSError) as exc:
            return TrialStatus("conflict", detail=f"unreadable summary: {exc}")
        return TrialStatus("done" if n >= stored.evaluations and rd.archive_path.exists() else "conflict", n,
                           detail="" if n >= stored.evaluations else "a summary of an unfinished run")
    try:
        n = len(read_ids(rd.log_path))
    except (ValueError, OSError) as exc:
        return TrialStatus("conflict", detail=f"unreadable evaluations.jsonl: {exc}")
    archives = [a for a in (rd.archive_path, rd.path / "archive.pkl") if a.exists()]
    if (n >= stored.evaluations and archives and rd.log_path.exists()
            and max(a.stat().st_mtime for a in archives) >= rd.log_path.stat().st_mtime):
        return TrialStatus("done", n)
    if n == 0 and not rd.checkpoint_path.exists():
        return TrialStatus("new", 0, detail="config.toml without a checkpoint or log (a start that died)")
    return TrialStatus("unfinished", n)


def trial_metrics(run_dir: str | Path) -> dict[str, float]:
    """Coverage [0, 1], QD-score [s], elites and recorded evaluations of a finished run,
    from its ``archive.npz`` (or, without one, the log replayed) and ``evaluations.jsonl``."""
    from sa_qd_master.search.archive import coverage, qd_score

    rd = RunDir(run_dir)
    archive = load_run_archive(rd)
    return {"coverage": coverage(archive), "qd_score": qd_score(archive), "num_elites": float(len(archive)),
            "evaluations": float(len(read_ids(rd.log_path)))}


@contextlib.contextmanager
def _trial_lock(path: Path) -> Iterator[str | None]:
    """Hold the run directory's lock (:meth:`RunDir.lock`, the one every writer takes);
    yields None when obtained, else the message naming the holder."""
    try:
        with RunDir(path).lock():
            yield None
    except RunDirLockedError as exc:
        yield str(exc)


# --- running ---------------------------------------------------------------------------

@dataclass(frozen=True)
class TrialResult:
    """What happened to one trial in :func:`run_plan`.

    Attributes:
        trial: The trial.
        action: ``ran`` | ``resumed`` | ``skipped`` (finished before) | ``conflict`` |
            ``busy`` (locked by another process) | ``failed``.
        metrics: :func:`trial_metrics` keys when the trial is finished, else {}.
        detail: Error or conflict message.
        wall_time_s: Time spent on it in this session [s].
        resumed_from: Evaluations recorded before this session (``resumed``).
    """

    trial: Trial
    action: str
    metrics: Mapping[str, float] = field(default_factory=dict)
    detail: str = ""
    wall_time_s: float = 0.0
    resumed_from: int = 0

    @property
    def finished(self) -> bool:
        return bool(self.metrics)


def _fmt_metrics(m: Mapping[str, float]) -> str:
    return (f"{int(m['evaluations'])} evaluations, coverage {100 * m['coverage']:.2f}%, "
            f"QD-score {m['qd_score']:.1f}")


def run_plan(plan: Plan, evaluator_factory: Callable[[], Any], *, stream: IO[str] | None = None,
             progress: bool = False, plots: bool = True) -> list[TrialResult]:
    """Run every trial of ``plan`` that is not finished; one line per trial on ``stream``.

    Args:
        plan: The plan.
        evaluator_factory: Called once, when the first trial needs evaluations; the
            evaluator is reused for all trials (and closed by the caller if needed).
        stream: Where the lines go (default stdout).
        progress: Show run_search's progress bar (TTY only) and its summary line.
        plots: Let run_search write heatmap.png / qd_score.png per trial.

    Returns:
        One :class:`TrialResult` per trial, in plan order.

    Raises:
        KeyboardInterrupt: Propagated after printing where to resume; the trial is
            checkpointed by its log and resumes on the next call.
    """
    from sa_qd_master.runs.search_loop import run_search

    out = stream if stream is not None else sys.stdout
    evaluator = None
    results: list[TrialResult] = []
    n = len(plan.trials)
    width = len(str(n))
    for k, trial in enumerate(plan.trials, 1):
        head = f"[{k:>{width}}/{n}] {trial.label} (seed {trial.config.seed}):"
        run_dir = plan.run_dir(trial)
        status = trial_status(run_dir, trial.config)
        if status.state == "done":
            m = trial_metrics(run_dir)
            results.append(TrialResult(trial, "skipped", m))
            print(f"{head} finished before, skipped: {_fmt_metrics(m)}", file=out, flush=True)
            continue
        if status.state == "conflict":
            results.append(TrialResult(trial, "conflict", detail=status.detail))
            print(f"{head} NOT RUN: {run_dir} {status.detail}", file=out, flush=True)
            continue
        t0 = time.monotonic()
        with _trial_lock(run_dir) as busy:
            if busy is not None:
                results.append(TrialResult(trial, "busy", detail=busy))
                print(f"{head} NOT RUN: {busy}", file=out, flush=True)
                continue
            status = trial_status(run_dir, trial.config)  # re-read under the lock
            if status.state == "done":
                m = trial_metrics(run_dir)
                results.append(TrialResult(trial, "skipped", m))
                print(f"{head} finished before, skipped: {_fmt_metrics(m)}", file=out, flush=True)
                continue
            resume = status.state == "unfinished"
            if status.state == "new" and RunDir(run_dir).config_path.exists():
                RunDir(run_dir).config_path.unlink()  # a start that died before its first checkpoint
            if evaluator is None:
                evaluator = evaluator_factory()
            try:
                run_search(trial.config, evaluator, run_dir, resume=resume, progress=progress, plots=plots)
            except KeyboardInterrupt:
                print(f"{head} interrupted; rerun the same command to resume it", file=out, flush=True)
                raise
            except (RuntimeError, ValueError, OSError) as exc:
                results.append(TrialResult(trial, "failed", detail=str(exc),
                                           wall_time_s=time.monotonic() - t0))
                print(f"{head} FAILED: {exc}", file=out, flush=True)
                continue
        m = trial_metrics(run_dir)
        dt = time.monotonic() - t0
        action = "resumed" if resume else "ran"
        how = f"resumed at {status.recorded}/{trial.config.evaluations}" if resume else "ran"
        results.append(TrialResult(trial, action, m, wall_time_s=dt, resumed_from=status.recorded))
        print(f"{head} {how}: {_fmt_metrics(m)} in {dt:.1f} s", file=out, flush=True)
    return results


def _mean_sd(values: Sequence[float]) -> tuple[float, float | None]:
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), (float(arr.std(ddof=1)) if len(arr) > 1 else None)


def format_results(results: Sequence[TrialResult]) -> str:
    """A plain-text table: per space and algorithm (and policy), finished/planned trials,
    coverage and QD-score mean ± sd over the finished trials."""
    groups: dict[tuple[str, str, str], list[TrialResult]] = {}
    for r in results:
        c = r.trial.config
        groups.setdefault((r.trial.space_label, c.algorithm, c.policy), []).append(r)
    rows = [("space", "algorithm", "policy", "trials", "coverage [%]", "QD-score [s]")]
    for (label, alg, policy), rs in groups.items():
        done = [r for r in rs if r.finished]
        if done:
            cm, cs = _mean_sd([100 * r.metrics["coverage"] for r in done])
            qm, qs = _mean_sd([r.metrics["qd_score"] for r in done])
            cov = f"{cm:.2f}" + (f" ± {cs:.2f}" if cs is not None else "")
            qd = f"{qm:.1f}" + (f" ± {qs:.1f}" if qs is not None else "")
        else:
            cov = qd = "-"
        rows.append((label, alg, policy, f"{len(done)}/{len(rs)}", cov, qd))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def plan_lines(plan: Plan) -> list[str]:
    """``--dry-run`` listing: one line per trial with its run directory and state."""
    lines = [f"{plan.experiment}: {len(plan.trials)} trial(s) under {plan.out}"]
    remaining = 0
    for t in plan.trials:
        st = trial_status(plan.run_dir(t), t.config)
        if st.state != "done":
            remaining += t.config.evaluations - st.recorded
        extra = {"new": "new", "done": "finished: would be skipped",
                 "unfinished": f"unfinished: would resume at {st.recorded}/{t.config.evaluations}",
                 "conflict": f"CONFLICT: {st.detail}"}[st.state]
        lines.append(f"  {t.label:<44} seed {t.config.seed:<4} {t.config.evaluations} evals  "
                     f"{t.rel_dir}  [{extra}]")
    lines.append(f"  evaluations still to run: {remaining}")
    return lines
