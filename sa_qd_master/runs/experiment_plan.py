"""The paper's experiments as plans: which trials, with which configuration, where.

A plan is a list of :class:`Trial` s, each its own run directory; ``experiment.toml``
records it. Running a plan is :mod:`sa_qd_master.runs.experiments`.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sa_qd_master.runs.config import ALGORITHMS, POLICIES, SIMS, ConfigError, RunConfig

__all__ = [
    "DEFAULTS",
    "EXPERIMENTS",
    "OBSTACLE_POLICIES",
    "PLAN_FILE",
    "TABLE1_ALGORITHMS",
    "TABLE1_SPACES",
    "Plan",
    "Trial",
    "command_line",
    "parse_space_label",
    "plan_from_file",
    "plan_obstacle",
    "plan_table1",
    "space_choices",
    "space_label",
    "write_plan",
]

EXPERIMENTS = ("table1", "obstacle")
#: The paper's behaviour spaces, as ``<space>-<goals>g`` labels.
TABLE1_SPACES = ("distance-rationality-2g", "distance-variation-2g", "distance-variation-3g")
#: The paper's algorithms first (MAP-Elites, CMA-ES, random), then the extra rows.
TABLE1_ALGORITHMS = ("map-elites", "cma-es", "random", "cma-me", "cma-mae")
#: HO and timid blending as the authors' code ran them, then the other readings: timid blending
#: as the paper's text reads (``blend-timid-paper``) and with a robot command that ignores the
#: obstacle (``blend-timid-direct``).
OBSTACLE_POLICIES = ("ho", "blend-timid", "blend-timid-paper", "blend-timid-direct")
PLAN_FILE = "experiment.toml"
LOCK_FILE = ".run.lock"  # RunDir.LOCK: one lock for every writer of a run directory

DEFAULTS: dict[str, dict[str, Any]] = {
    "table1": {"trials": 5, "evaluations": 10_000, "out": "runs/table1"},
    "obstacle": {"trials": 1, "evaluations": 20_000, "out": "runs/obstacle"},
}

# --- labels ----------------------------------------------------------------------------

def space_label(space: str, goals: int) -> str:
    """``"distance-variation-2g"`` for (``distance-variation``, 2)."""
    return f"{space}-{goals}g"


def space_choices() -> tuple[str, ...]:
    """What ``--space`` / ``--spaces`` accept: every space name, then every ``<space>-<goals>g``."""
    from sa_qd_master.search import spaces

    return (*spaces.SPACE_NAMES,
            *(space_label(name, g) for name in spaces.SPACE_NAMES for g in spaces.allowed_goals(name)))


def parse_space_label(label: str, flag: str = "--spaces") -> tuple[str, int]:
    """(space, goals) of ``"<space>-<goals>g"``, or of a bare space name (its default goals);
    ``flag`` names the flag in messages.

    Raises:
        ConfigError: Unknown space or unsupported number of goals.
    """
    from sa_qd_master.search import spaces

    m = re.fullmatch(r"(.+)-(\d+)g", label.strip())
    name, goals = (m.group(1), int(m.group(2))) if m else (label.strip(), None)
    if name not in spaces.SPACE_NAMES:
        raise ConfigError(f"{flag} {label!r}: unknown space (known: "
                          f"{', '.join(spaces.SPACE_NAMES)}; write e.g. distance-variation-3g)")
    allowed = spaces.allowed_goals(name)
    goals = allowed[0] if goals is None else goals
    if goals not in allowed:
        raise ConfigError(f"{flag} {label!r}: space {name} supports {list(allowed)} goals, got {goals}")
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
            rate_hz: float | None, sim: str, overrides: Sequence[str], study: str | None = None) -> RunConfig:
    sets = _parse_set(overrides)
    fixed = {"algorithm", "space", "goals", "evaluations", "seed", "policy", "rate_hz", "sim", "study"}
    clash = sorted(fixed & set(sets))
    if clash:
        raise ConfigError(f"--set {clash[0]}=...: set it with its own option (--{clash[0].replace('_', '-')})")
    if study is not None:  # the study sets space, goals, policy and rate (a different --policy is an error)
        return RunConfig().with_overrides({
            "algorithm": algorithm, "study": study, "evaluations": int(evaluations), "seed": int(seed),
            "sim": sim, **({"policy": policy} if policy != "ho" else {}),
            **({"rate_hz": rate_hz} if rate_hz is not None else {}), **sets})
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
                overrides: Sequence[str] = (), study: str | None = None) -> Plan:
    """The main experiment: spaces x algorithms x trials (trial i has seed ``seed + i``);
    with ``study`` (a study file) the study's space instead of ``spaces``.

    Trials are ordered trial index first, so that a partial run of the plan has the same
    number of trials in every cell.

    Raises:
        ConfigError: Invalid argument or override.
    """
    _check_common(trials, first_trial, evaluations, seed, sim, rate_hz)
    algorithms = _unique(algorithms, "algorithms", ALGORITHMS)
    if policy not in POLICIES:
        raise ConfigError(f"--policy: expected one of {list(POLICIES)}, got {policy!r}")
    if study is not None:
        study = str(Path(study).resolve())
        probe = _config(algorithm=algorithms[0], space="", goals=0, evaluations=evaluations, seed=seed,
                        policy=policy, rate_hz=rate_hz, sim=sim, overrides=overrides, study=study)
        labels = [space_label(probe.space, int(probe.goals or 0))]
    else:
        parsed = [parse_space_label(s) for s in spaces]
        labels = _unique([space_label(*p) for p in parsed], "spaces", [space_label(*p) for p in parsed])
    out_trials = []
    for i in range(first_trial, first_trial + trials):
        for label in labels:
            space, goals = (None, None) if study is not None else parse_space_label(label)
            for alg in algorithms:
                cfg = _config(algorithm=alg, space=space, goals=goals, evaluations=evaluations,
                              seed=seed + i, policy=policy, rate_hz=rate_hz, sim=sim, overrides=overrides,
                              study=study)
                out_trials.append(Trial("table1", i, cfg, f"{label}/{alg}/trial-{i}"))
    settings = {"trials": trials, "first_trial": first_trial, "evaluations": evaluations,
                "algorithms": list(algorithms), "spaces": labels, "seed": seed, "policy": policy,
                "rate_hz": rate_hz, "sim": sim, "set": list(overrides), "study": study}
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
_PLAN_KEYS = {"table1": ("evaluations", "seed", "policy", "rate_hz", "sim", "set", "study"),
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
                      sim=common["sim"] or "kinematic", overrides=overrides, study=stored.get("study"))
        trials.append(Trial(experiment, int(e["trial"]), cfg, str(e["run_dir"])))
    settings = {k: v for k, v in stored.items() if k not in ("trial", "commands")}
    return Plan(experiment, out, tuple(trials), settings)


def command_line(plan: Plan) -> str:
    """The canonical ``sa-qd experiment ...`` command of ``plan`` (shell-quoted; transport
    options are not part of a plan)."""
    st = plan.settings
    args = ["experiment", plan.experiment, "--out", str(plan.out), "--trials", str(st["trials"]),
            "--first-trial", str(st["first_trial"]), "--evaluations", str(st["evaluations"])]
    if plan.experiment == "table1":
        args += ["--algorithms", *st["algorithms"]]
        args += ["--study", st["study"]] if st.get("study") else ["--spaces", *st["spaces"]]
        args += ["--policy", st["policy"]]
    else:
        args += ["--policies", *st["policies"], "--algorithm", st["algorithm"]]
    args += ["--seed", str(st["seed"]), "--sim", st["sim"]]
    if st.get("rate_hz") is not None:
        args += ["--rate", f"{st['rate_hz']:g}"]
    for item in st.get("set") or ():
        args += ["--set", item]
    return "sa-qd " + " ".join(shlex.quote(a) for a in args)
