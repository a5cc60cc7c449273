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
  (``.experiment.lock``, an ``flock``), is left alone and reported.

``<out>/experiment.toml`` records the plan: the settings and the list of trials, one
table per experiment; ``sa-qd experiment resume <out>`` runs exactly those trials again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import json
import math
import os
import re
import shlex
import sys
import time
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from sa_qd_master.runs.config import ALGORITHMS, POLICIES, SIMS, ConfigError, RunConfig
from sa_qd_master.runs.run_dir import RunDir

__all__ = [
    "EXPERIMENTS",
    "OBSTACLE_POLICIES",
    "PLAN_FILE",
    "TABLE1_ALGORITHMS",
    "TABLE1_SPACES",
    "Plan",
    "Trial",
    "TrialResult",
    "TrialStatus",
    "format_results",
    "parse_space_label",
    "plan_from_file",
    "plan_obstacle",
    "plan_table1",
    "run_plan",
    "space_label",
    "trial_metrics",
    "trial_status",
    "write_plan",
]

EXPERIMENTS = ("table1", "obstacle")
#: The paper's behaviour spaces, as ``<space>-<goals>g`` labels.
TABLE1_SPACES = ("distance-rationality-2g", "distance-variation-2g", "distance-variation-3g")
#: The paper's algorithms first (MAP-Elites, CMA-ES, random), then the extra rows.
TABLE1_ALGORITHMS = ("map-elites", "cma-es", "random", "cma-me", "cma-mae")
#: HO and timid blending as in the paper, then timid blending whose robot command ignores the
#: obstacle (``blend-timid-direct``; see docs/results.md on why the paper's collisions need it).
OBSTACLE_POLICIES = ("ho", "blend-timid", "blend-timid-direct")
PLAN_FILE = "experiment.toml"
LOCK_FILE = ".experiment.lock"

DEFAULTS: dict[str, dict[str, Any]] = {
    "table1": {"trials": 5, "evaluations": 10_000, "out": "runs/table1"},
    "obstacle": {"trials": 1, "evaluations": 20_000, "out": "runs/obstacle"},
}

#: Config keys that may differ between a trial's config.toml and the plan (run_search's rule).
_RESUME_FREE_KEYS = ("dispatch", "checkpoint_every")


# --- labels ----------------------------------------------------------------------------

def space_label(space: str, goals: int) -> str:
    """``"distance-variation-2g"`` for (``distance-variation``, 2)."""
    return f"{space}-{goals}g"


def parse_space_label(label: str) -> tuple[str, int]:
    """(space, goals) of ``"<space>-<goals>g"``, or of a bare space name (its default goals).

    Raises:
        ConfigError: Unknown space or unsupported number of goals.
    """
    from sa_qd_master.search import spaces

    m = re.fullmatch(r"(.+)-(\d+)g", label.strip())
    name, goals = (m.group(1), int(m.group(2))) if m else (label.strip(), None)
    if name not in spaces.SPACE_NAMES:
        raise ConfigError(f"--spaces {label!r}: unknown space (known: "
                          f"{', '.join(spaces.SPACE_NAMES)}; write e.g. distance-variation-3g)")
    allowed = spaces.allowed_goals(name)
    goals = allowed[0] if goals is None else goals
    if goals not in allowed:
        raise ConfigError(f"--spaces {label!r}: space {name} supports {list(allowed)} goals, got {goals}")
    return name, goals


# --- plans -----------------------------------------------------------------------------

@dataclass(frozen=True)
class Trial:
    """One run of a plan.

    Attributes:
        experiment: ``table1`` or ``obstacle``.
        index: Trial number i (seed = base seed + i).
        config: The run's configuration.
        rel_dir: Run directory relative to the plan's ``out``.
    """

    experiment: str
    index: int
    config: RunConfig
    rel_dir: str

    @property
    def space_label(self) -> str:
        return space_label(self.config.space, int(self.config.goals or 0))

    @property
    def label(self) -> str:
        """``"distance-variation-2g map-elites trial-0"`` (policy added when not ho)."""
        c = self.config
        policy = f" [{c.policy}]" if (c.policy != "ho" or self.experiment == "obstacle") else ""
        return f"{self.space_label} {c.algorithm}{policy} trial-{self.index}"


@dataclass(frozen=True)
class Plan:
    """An experiment's trials and the settings they were built from.

    Attributes:
        experiment: ``table1`` or ``obstacle``.
        out: Root directory of the run directories.
        trials: The trials, in run order.
        settings: The arguments of the plan (what ``experiment.toml`` records).
    """

    experiment: str
    out: Path
    trials: tuple[Trial, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)

    def run_dir(self, trial: Trial) -> Path:
        return self.out / trial.rel_dir


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected key=value")
        key, text = item.split("=", 1)
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        out[key.strip()] = value
    return out


def _config(*, algorithm: str, space: str, goals: int, evaluations: int, seed: int, policy: str,
            rate_hz: float | None, sim: str, overrides: Sequence[str]) -> RunConfig:
    sets = _parse_set(overrides)
    fixed = {"algorithm", "space", "goals", "evaluations", "seed", "policy", "rate_hz", "sim"}
    clash = sorted(fixed & set(sets))
    if clash:
        raise ConfigError(f"--set {clash[0]}=...: set it with its own option (--{clash[0].replace('_', '-')})")
    return RunConfig().with_overrides({
        "algorithm": algorithm, "space": space, "goals": goals, "evaluations": int(evaluations),
        "seed": int(seed), "policy": policy, "rate_hz": rate_hz, "sim": sim, **sets,
    })


def _check_common(trials: int, first_trial: int, evaluations: int, seed: int, sim: str,
                  rate_hz: float | None) -> None:
    if trials < 1:
        raise ConfigError(f"--trials: expected >= 1, got {trials}")
    if first_trial < 0:
        raise ConfigError(f"--first-trial: expected >= 0, got {first_trial}")
    if evaluations < 1:
        raise ConfigError(f"--evaluations: expected >= 1, got {evaluations}")
    if seed < 0:
        raise ConfigError(f"--seed: expected >= 0, got {seed}")
    if sim not in SIMS:
        raise ConfigError(f"--sim: expected one of {list(SIMS)}, got {sim!r}")
    if rate_hz is not None and not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ConfigError(f"--rate: expected a positive number, got {rate_hz}")


def _unique(values: Sequence[str], what: str, known: Sequence[str]) -> list[str]:
    out: list[str] = []
    for v in values:
        if v not in known:
            raise ConfigError(f"--{what}: {v!r} is not one of {list(known)}")
        if v not in out:
            out.append(v)
    if not out:
        raise ConfigError(f"--{what}: expected at least one value")
    return out


def plan_table1(*, out: str | Path, trials: int = 5, first_trial: int = 0, evaluations: int = 10_000,
                algorithms: Sequence[str] = TABLE1_ALGORITHMS, spaces: Sequence[str] = TABLE1_SPACES,
                seed: int = 0, policy: str = "ho", rate_hz: float | None = None, sim: str = "kinematic",
                overrides: Sequence[str] = ()) -> Plan:
    """The main experiment: spaces x algorithms x trials (trial i has seed ``seed + i``).

    Trials are ordered trial index first, so that a partial run of the plan has the same
    number of trials in every cell.

    Raises:
        ConfigError: Invalid argument or override.
    """
    _check_common(trials, first_trial, evaluations, seed, sim, rate_hz)
    algorithms = _unique(algorithms, "algorithms", ALGORITHMS)
    if policy not in POLICIES:
        raise ConfigError(f"--policy: expected one of {list(POLICIES)}, got {policy!r}")
    parsed = [parse_space_label(s) for s in spaces]
    labels = _unique([space_label(*p) for p in parsed], "spaces", [space_label(*p) for p in parsed])
    out_trials = []
    for i in range(first_trial, first_trial + trials):
        for label in labels:
            space, goals = parse_space_label(label)
            for alg in algorithms:
                cfg = _config(algorithm=alg, space=space, goals=goals, evaluations=evaluations,
                              seed=seed + i, policy=policy, rate_hz=rate_hz, sim=sim, overrides=overrides)
                out_trials.append(Trial("table1", i, cfg, f"{label}/{alg}/trial-{i}"))
    settings = {"trials": trials, "first_trial": first_trial, "evaluations": evaluations,
                "algorithms": list(algorithms), "spaces": labels, "seed": seed, "policy": policy,
                "rate_hz": rate_hz, "sim": sim, "set": list(overrides)}
    return Plan("table1", Path(out), tuple(out_trials), settings)


def plan_obstacle(*, out: str | Path, trials: int = 1, first_trial: int = 0, evaluations: int = 20_000,
                  policies: Sequence[str] = OBSTACLE_POLICIES, seed: int = 0, algorithm: str = "map-elites",
                  rate_hz: float | None = None, sim: str = "kinematic", overrides: Sequence[str] = ()) -> Plan:
    """The appendix: space ``obstacle``, one MAP-Elites run per policy (and trial).

    Raises:
        ConfigError: Invalid argument or override.
    """
    _check_common(trials, first_trial, evaluations, seed, sim, rate_hz)
    policies = _unique(policies, "policies", POLICIES)
    if algorithm not in ALGORITHMS:
        raise ConfigError(f"--algorithm: expected one of {list(ALGORITHMS)}, got {algorithm!r}")
    out_trials = []
    for i in range(first_trial, first_trial + trials):
        for policy in policies:
            cfg = _config(algorithm=algorithm, space="obstacle", goals=1, evaluations=evaluations,
                          seed=seed + i, policy=policy, rate_hz=rate_hz, sim=sim, overrides=overrides)
            out_trials.append(Trial("obstacle", i, cfg, f"obstacle-1g/{algorithm}-{policy}/trial-{i}"))
    settings = {"trials": trials, "first_trial": first_trial, "evaluations": evaluations,
                "policies": list(policies), "algorithm": algorithm, "seed": seed, "rate_hz": rate_hz,
                "sim": sim, "set": list(overrides)}
    return Plan("obstacle", Path(out), tuple(out_trials), settings)


# --- experiment.toml -------------------------------------------------------------------

def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


#: Settings that change what a trial computes; must agree between invocations on one ``out``.
_PLAN_KEYS = {"table1": ("evaluations", "seed", "policy", "rate_hz", "sim", "set"),
              "obstacle": ("evaluations", "seed", "algorithm", "rate_hz", "sim", "set")}


def _trial_entry(plan: Plan, t: Trial) -> dict[str, Any]:
    c = t.config
    return {"run_dir": t.rel_dir, "trial": t.index, "space": c.space, "goals": int(c.goals or 0),
            "algorithm": c.algorithm, "policy": c.policy, "seed": c.seed, "evaluations": c.evaluations}


def read_plan_file(out: str | Path) -> dict[str, Any]:
    """``<out>/experiment.toml`` as a dict ({} when absent).

    Raises:
        ConfigError: Unparseable file.
    """
    path = Path(out) / PLAN_FILE
    if not path.exists():
        return {}
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: invalid TOML: {exc}") from None


def check_plan_file(plan: Plan) -> None:
    """Refuse a plan whose trial-defining settings differ from ``experiment.toml``'s.

    Raises:
        ConfigError: The stored plan of this experiment has other settings.
    """
    stored = read_plan_file(plan.out).get(plan.experiment)
    if not stored:
        return
    diffs = []
    for key in _PLAN_KEYS[plan.experiment]:
        a, b = stored.get(key), plan.settings.get(key)
        if key == "set":
            a, b = list(a or []), list(b or [])
        if key == "rate_hz" and a is not None:
            a = float(a)
        if a != b:
            diffs.append(f"{key} ({a!r} in {PLAN_FILE}, {b!r} given)")
    if diffs:
        raise ConfigError(f"{plan.out / PLAN_FILE}: this directory holds a {plan.experiment} plan with "
                          f"other settings: {'; '.join(diffs)}. Use another --out.")


def write_plan(plan: Plan, command: str | None = None) -> Path:
    """Write (merge) ``<out>/experiment.toml``: this experiment's settings, the command that
    ran it, and the union of its trials with those already recorded; other experiments'
    tables are kept. Written atomically."""
    data = read_plan_file(plan.out)
    stored = data.get(plan.experiment, {})
    trials = {e["run_dir"]: e for e in stored.get("trial", [])}
    for t in plan.trials:
        trials[t.rel_dir] = _trial_entry(plan, t)
    commands = list(stored.get("commands", []))
    command = command or command_line(plan)
    if command not in commands:
        commands.append(command)
    data[plan.experiment] = {**{k: v for k, v in plan.settings.items() if v is not None},
                             "commands": commands,
                             "trial": sorted(trials.values(), key=lambda e: (e["trial"], e["run_dir"]))}
    lines = ["# sa-qd experiment plan: one table per experiment, its settings and its trials.",
             "# Rerun exactly these trials (finished ones are skipped): sa-qd experiment resume <this dir>", ""]
    for name in EXPERIMENTS:
        if name not in data:
            continue
        table = data[name]
        lines.append(f"[{name}]")
        for key, value in table.items():
            if key != "trial" and value is not None:
                lines.append(f"{key} = {_toml(value)}")
        for entry in table.get("trial", []):
            lines.append("")
            lines.append(f"[[{name}.trial]]")
            for key, value in entry.items():
                lines.append(f"{key} = {_toml(value)}")
        lines.append("")
    plan.out.mkdir(parents=True, exist_ok=True)
    path = plan.out / PLAN_FILE
    tmp = path.with_name(PLAN_FILE + f".{os.getpid()}.tmp")
    tmp.write_text("\n".join(lines))
    os.replace(tmp, path)
    return path


def plan_from_file(out: str | Path, experiment: str) -> Plan:
    """The plan of ``experiment`` recorded in ``<out>/experiment.toml``: exactly its trials.

    Raises:
        ConfigError: No such file or table, or an invalid entry.
    """
    out = Path(out)
    stored = read_plan_file(out).get(experiment)
    if not stored:
        raise ConfigError(f"{out / PLAN_FILE}: no [{experiment}] plan")
    common = {k: stored.get(k) for k in ("rate_hz", "sim")}
    overrides = list(stored.get("set", []))
    trials = []
    for e in stored.get("trial", []):
        cfg = _config(algorithm=e["algorithm"], space=e["space"], goals=int(e["goals"]),
                      evaluations=int(e["evaluations"]), seed=int(e["seed"]), policy=e["policy"],
                      rate_hz=None if common["rate_hz"] is None else float(common["rate_hz"]),
                      sim=common["sim"] or "kinematic", overrides=overrides)
        trials.append(Trial(experiment, int(e["trial"]), cfg, str(e["run_dir"])))
    settings = {k: v for k, v in stored.items() if k not in ("trial", "commands")}
    return Plan(experiment, out, tuple(trials), settings)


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


def _config_diffs(stored: RunConfig, planned: RunConfig) -> list[str]:
    a, b = stored.to_dict(), planned.to_dict()
    return [f"{k} ({a[k]!r} in the run, {b[k]!r} planned)" for k in a
            if k not in _RESUME_FREE_KEYS and a[k] != b.get(k)]


_ID_PREFIX = re.compile(rb'\{"id":(\d+),')


def _logged_ids(rd: RunDir) -> set[int]:
    """Distinct evaluation ids of the complete lines of the log (a torn last line is not
    counted). Lines are written by run_search with ``id`` as their first key; any other
    line is parsed as JSON."""
    if not rd.log_path.exists():
        return set()
    ids: set[int] = set()
    with open(rd.log_path, "rb") as fh:
        for i, raw in enumerate(fh):
            if not raw.endswith(b"\n"):
                break
            m = _ID_PREFIX.match(raw)
            if m:
                ids.add(int(m.group(1)))
            elif raw.strip():
                try:
                    ids.add(int(json.loads(raw)["id"]))
                except (ValueError, KeyError, TypeError) as exc:
                    raise ValueError(f"{rd.log_path}: line {i + 1} is not a valid record: {exc}") from None
    return ids


def trial_status(run_dir: str | Path, planned: RunConfig | None = None) -> TrialStatus:
    """Classify a run directory (read only).

    ``done``: config.toml present (and equal to ``planned`` but for dispatch settings), as
    many distinct evaluation ids in the log as the budget, and ``archive.pkl`` written no
    earlier than the log's last line. ``unfinished``: a checkpoint to resume from.
    ``new``: nothing there. ``conflict``: anything else (another configuration, a log
    without a checkpoint, unreadable files).
    """
    rd = RunDir(run_dir)
    if not rd.has_run():
        return TrialStatus("new")
    try:
        stored = rd.load_config()
    except (ConfigError, OSError) as exc:
        return TrialStatus("conflict", detail=f"unreadable config.toml: {exc}")
    if planned is not None:
        diffs = _config_diffs(stored, planned)
        if diffs:
            return TrialStatus("conflict", detail="holds another configuration: " + "; ".join(diffs))
    try:
        n = len(_logged_ids(rd))
    except (ValueError, OSError) as exc:
        return TrialStatus("conflict", detail=f"unreadable evaluations.jsonl: {exc}")
    if (n >= stored.evaluations and rd.archive_path.exists()
            and rd.archive_path.stat().st_mtime >= rd.log_path.stat().st_mtime):
        return TrialStatus("done", n)
    if not rd.checkpoint_path.exists():
        if n == 0:
            return TrialStatus("new", 0, detail="config.toml without a checkpoint or log (a start that died)")
        return TrialStatus("conflict", n, detail="evaluations.jsonl without checkpoint.pkl: cannot resume")
    return TrialStatus("unfinished", n)


def trial_metrics(run_dir: str | Path) -> dict[str, float]:
    """Coverage [0, 1], QD-score [s], elites and recorded evaluations of a finished run,
    from its ``archive.pkl`` and ``evaluations.jsonl``."""
    from sa_qd_master.search.archive import coverage, load_archive, qd_score

    rd = RunDir(run_dir)
    archive = load_archive(rd.archive_path)
    return {"coverage": coverage(archive), "qd_score": qd_score(archive), "num_elites": float(len(archive)),
            "evaluations": float(len(_logged_ids(rd)))}


@contextlib.contextmanager
def _trial_lock(path: Path) -> Iterator[bool]:
    """Exclusive, non-blocking ``flock`` on ``<run dir>/.experiment.lock``; yields whether
    it was obtained (released on exit, and by the kernel if the process dies)."""
    path.mkdir(parents=True, exist_ok=True)
    fd = os.open(path / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.uname().nodename} {os.getpid()}\n".encode())
            yield True
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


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
        with _trial_lock(run_dir) as locked:
            if not locked:
                results.append(TrialResult(trial, "busy", detail="locked by another process"))
                print(f"{head} NOT RUN: {run_dir} is being run by another process ({LOCK_FILE})",
                      file=out, flush=True)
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


def command_line(plan: Plan) -> str:
    """The canonical ``sa-qd experiment ...`` command of ``plan`` (shell-quoted; transport
    options are not part of a plan)."""
    st = plan.settings
    args = ["experiment", plan.experiment, "--out", str(plan.out), "--trials", str(st["trials"]),
            "--first-trial", str(st["first_trial"]), "--evaluations", str(st["evaluations"])]
    if plan.experiment == "table1":
        args += ["--algorithms", *st["algorithms"], "--spaces", *st["spaces"], "--policy", st["policy"]]
    else:
        args += ["--policies", *st["policies"], "--algorithm", st["algorithm"]]
    args += ["--seed", str(st["seed"]), "--sim", st["sim"]]
    if st.get("rate_hz") is not None:
        args += ["--rate", f"{st['rate_hz']:g}"]
    for item in st.get("set") or ():
        args += ["--set", item]
    return "sa-qd " + " ".join(shlex.quote(a) for a in args)


def replace_out(plan: Plan, out: str | Path) -> Plan:
    """The same plan rooted at another directory."""
    return dataclasses.replace(plan, out=Path(out))
