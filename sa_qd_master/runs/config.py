"""Run configuration: a validated dataclass, TOML load/save, CLI overrides.

(Over 500 lines on purpose: every setting of a run, its default, unit and validation in
one file, so a reader checks a configuration against one place. The schema helpers are in
:mod:`.config_schema`, the argparse bridge in :mod:`.config_args`.)

Layout (TOML): top-level run keys, then one table per concern::

    algorithm = "map-elites"       # map-elites | cma-es | random | cma-me | cma-mae | cma-mae-lab
    space = "distance-variation"   # distance-rationality | distance-variation | obstacle
    goals = 2                      # 2 or 3 (distance-*), 1 (obstacle); omit for default
    evaluations = 10000
    seed = 0
    policy = "ho"
    sim = "kinematic"
    advance_rule = "reference-near"  # the simulated user's waypoint advance: reference-near | reference | proximity
    # rate_hz omitted = the worker's default
    checkpoint_every = 100         # evaluations between checkpoints
    study = "my-study.toml"        # optional: a study file (docs/studies.md); relative to this file.
                                   # It then sets space, goals, policy, rate_hz, advance_rule and
                                   # the measures; [measures] and [obstacle] are refused with it

    [map_elites]  n_init, sigma_goals [m], sigma_disturbances [m]
    [cma_es]      popsize, sigma0 [m], stds_goals, stds_disturbances, restarts, max_resamples
    [emitters]    n_emitters, batch_size, sigma0 [m], ranker, learning_rate, threshold_min, x0
    [surrogate]   n_init, round_size, inner_iterations, n_emitters, batch_size, sigma0 [m],
                  learning_rate, n_trees, kappa, pipeline, background
    [obstacle]    goal_y [m], obstacle_y [m], radius [m]
    [dispatch]    in_flight_per_worker, request_timeout_s [s], max_retries, tick_timeout_s [s],
                  ready_timeout_s [s]    (the last two sent to the workers; omitted = theirs)
    [measures.<name>]  range = [low, high], bins = n     (overrides of the space's axes)

Defaults are the paper's settings. Any problem raises :class:`ConfigError` whose message
starts with the offending key, e.g. ``map_elites.n_init: expected int >= 1, got 0``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sa_qd_assist.policies.registry import POLICY_NAMES
from sa_qd_master.runs.config_args import cli_overrides, cli_values
from sa_qd_master.runs.config_schema import ConfigError
from sa_qd_master.runs.config_schema import Section as _Section
from sa_qd_master.runs.config_schema import coerce as _coerce
from sa_qd_master.runs.config_schema import require as _require
from sa_qd_master.runs.config_schema import toml_value as _toml_value
from sa_qd_master.runs.config_schema import typed_field as _f
from sa_qd_master.search import registry, spaces
from sa_qd_master.search.base import SearchBase
from sa_qd_master.search.pyribs_emitters import X0_RULES
from sa_qd_worker.sim.episode import RATE_LIMITS_HZ
from sa_qd_worker.sim.human_model import ADVANCE_RULES, DEFAULT_ADVANCE_RULE
from sa_qd_worker.sim.sim_modes import SIM_MODES

__all__ = [
    "ADVANCE_RULES",
    "ALGORITHMS",
    "POLICIES",
    "RANKERS",
    "SIMS",
    "CMAESSettings",
    "ConfigError",
    "DispatchSettings",
    "EmitterSettings",
    "MapElitesSettings",
    "MeasureOverride",
    "ObstacleSettings",
    "RunConfig",
    "SurrogateSearchSettings",
    "from_args",
    "load_config",
]

ALGORITHMS = registry.ALGORITHM_NAMES
#: The built-in policies, and ``external``: whatever node the workers drive (workers started
#: with ``--policy external``; ROS transport only).
POLICIES = (*POLICY_NAMES, "external")
SIMS = SIM_MODES
RANKERS = ("imp", "2imp", "obj", "2obj", "rd", "2rd")
RESTARTS = ("bipop", "ipop", "reference")


#: Bounds of [dispatch]: a worker's service queue holds 1000 requests; a day per request at most.
MAX_IN_FLIGHT_PER_WORKER = 100
MAX_REQUEST_TIMEOUT_S = 86400.0


@dataclass(frozen=True)
class MapElitesSettings(_Section):
    """MAP-Elites (paper: 100 uniform initial scenarios, sigma_phi 0.01, sigma_theta 0.005)."""

    _section = "map_elites"
    n_init: int = _f(100, "int", "uniform scenarios before mutation starts")
    sigma_goals: float = _f(0.01, "float", "mutation std of environment coordinates [m]")
    sigma_disturbances: float = _f(0.005, "float", "mutation std of disturbances [m]")

    def __post_init__(self) -> None:
        _require(self.n_init >= 1, "map_elites.n_init", "int >= 1", self.n_init)
        _require(self.sigma_goals > 0, "map_elites.sigma_goals", "float > 0", self.sigma_goals)
        _require(self.sigma_disturbances > 0, "map_elites.sigma_disturbances", "float > 0",
                 self.sigma_disturbances)


@dataclass(frozen=True)
class CMAESSettings(_Section):
    """CMA-ES with restarts (paper: lambda 12, sigma 0.05, diag 1.0 goals / 0.5 disturbances).

    ``stds_*`` are pycma ``CMA_stds`` multipliers of ``sigma0``; parameters are in metres.
    """

    _section = "cma_es"
    popsize: int = _f(12, "int", "initial population size lambda")
    sigma0: float = _f(0.05, "float", "initial step size [m]")
    stds_goals: float = _f(1.0, "float", "CMA_stds of environment coordinates")
    stds_disturbances: float = _f(0.5, "float", "CMA_stds of disturbances")
    restarts: str = _f("bipop", "str", "bipop | ipop | reference (the authors' code)")
    max_resamples: int = _f(1000, "int", "rejection-sampling attempts per solution")

    def __post_init__(self) -> None:
        _require(self.popsize >= 2, "cma_es.popsize", "int >= 2", self.popsize)
        _require(self.sigma0 > 0, "cma_es.sigma0", "float > 0", self.sigma0)
        _require(self.stds_goals > 0, "cma_es.stds_goals", "float > 0", self.stds_goals)
        _require(self.stds_disturbances > 0, "cma_es.stds_disturbances", "float > 0",
                 self.stds_disturbances)
        _require(self.restarts in RESTARTS, "cma_es.restarts", f"one of {list(RESTARTS)}",
                 self.restarts)
        _require(self.max_resamples >= 1, "cma_es.max_resamples", "int >= 1", self.max_resamples)


@dataclass(frozen=True)
class EmitterSettings(_Section):
    """pyribs EvolutionStrategyEmitter settings for CMA-ME / CMA-MAE.

    ``ranker`` None means the algorithm's standard ranker: "2imp" for CMA-ME, "imp" for
    CMA-MAE. ``learning_rate`` / ``threshold_min`` only apply to CMA-MAE.
    """

    _section = "emitters"
    n_emitters: int = _f(5, "int", "number of emitters")
    batch_size: int = _f(12, "int", "solutions per emitter per batch")
    sigma0: float = _f(0.02, "float", "initial step size [m]")
    ranker: str | None = _f(None, "str?", "pyribs ranker name")
    learning_rate: float = _f(0.01, "float", "CMA-MAE archive learning rate")
    threshold_min: float = _f(0.0, "float", "CMA-MAE initial cell threshold [s]")
    x0: str = _f("random", "str", "where emitters start: random | centre")

    def __post_init__(self) -> None:
        _require(self.n_emitters >= 1, "emitters.n_emitters", "int >= 1", self.n_emitters)
        _require(self.batch_size >= 2, "emitters.batch_size", "int >= 2", self.batch_size)
        _require(self.sigma0 > 0, "emitters.sigma0", "float > 0", self.sigma0)
        _require(self.ranker is None or self.ranker in RANKERS, "emitters.ranker",
                 f"one of {list(RANKERS)} or omitted", self.ranker)
        _require(0 < self.learning_rate <= 1, "emitters.learning_rate", "float in (0, 1]",
                 self.learning_rate)
        _require(math.isfinite(self.threshold_min), "emitters.threshold_min", "finite float",
                 self.threshold_min)
        _require(self.x0 in X0_RULES, "emitters.x0", f"one of {list(X0_RULES)}", self.x0)


@dataclass(frozen=True)
class SurrogateSearchSettings(_Section):
    """The surrogate-assisted search (``sa_qd_master/search/surrogate.py``)."""

    _section = "surrogate"
    n_init: int = _f(100, "int", "uniform scenarios of round 0")
    round_size: int = _f(200, "int", "real evaluations per later round")
    inner_iterations: int = _f(200, "int", "CMA-MAE iterations on the model per round")
    n_emitters: int = _f(8, "int", "emitters of the model search")
    batch_size: int = _f(37, "int", "solutions per emitter per model-search iteration")
    sigma0: float = _f(0.01, "float", "initial step size of the model search [m]")
    learning_rate: float = _f(0.1, "float", "archive learning rate of the model search")
    n_trees: int = _f(64, "int", "trees of the model ensemble")
    kappa: float = _f(1.0, "float", "weight of the ensemble's spread in the model search")
    pipeline: bool = _f(True, "bool", "train while the previous round runs (round r from rounds < r-1)")
    background: bool = _f(True, "bool", "compute rounds in a thread (same results either way)")

    def __post_init__(self) -> None:
        for key, ok, expected in (
            ("n_init", 2 <= self.n_init <= 1_000_000, "int in [2, 1000000]"),
            ("round_size", 1 <= self.round_size <= 1_000_000, "int in [1, 1000000]"),
            ("inner_iterations", 1 <= self.inner_iterations <= 100_000, "int in [1, 100000]"),
            ("n_emitters", 1 <= self.n_emitters <= 1000, "int in [1, 1000]"),
            ("batch_size", 2 <= self.batch_size <= 10_000, "int in [2, 10000]"),
            ("sigma0", self.sigma0 > 0, "float > 0"),
            ("learning_rate", 0 < self.learning_rate <= 1, "float in (0, 1]"),
            ("n_trees", 2 <= self.n_trees <= 10_000, "int in [2, 10000]"),
            ("kappa", math.isfinite(self.kappa) and self.kappa >= 0, "finite float >= 0"),
        ):
            _require(ok, f"surrogate.{key}", expected, getattr(self, key))


@dataclass(frozen=True)
class ObstacleSettings(_Section):
    """Fixed geometry of the obstacle space [m]."""

    _section = "obstacle"
    goal_y: float = _f(spaces.OBSTACLE_GOAL_Y, "float", "goal depth [m]")
    obstacle_y: float = _f(spaces.OBSTACLE_Y, "float", "obstacle centre depth [m]")
    radius: float = _f(spaces.OBSTACLE_RADIUS, "float", "obstacle radius [m]")

    def __post_init__(self) -> None:
        try:
            spaces.ObstacleEncoding(goal_y=self.goal_y, obstacle_y=self.obstacle_y,
                                    obstacle_radius=self.radius)
        except ValueError as exc:
            msg = str(exc).replace("obstacle_radius:", "radius:")
            raise ConfigError(f"obstacle.{msg}") from None


@dataclass(frozen=True)
class DispatchSettings(_Section):
    """How evaluations are dispatched to workers."""

    _section = "dispatch"
    in_flight_per_worker: int = _f(2, "int", "requests queued per worker")
    request_timeout_s: float = _f(60.0, "float", "seconds before a request counts as lost")
    max_retries: int = _f(3, "int", "re-dispatches of a failed evaluation before aborting")
    tick_timeout_s: float | None = _f(None, "float?", "worker: wall time allowed for one tick's inputs "
                                                      "[s] (omitted: the worker's 5 s)")
    ready_timeout_s: float | None = _f(None, "float?", "worker: wall time allowed for connecting and the "
                                                       "ready signals [s] (omitted: the worker's 10 s)")

    def __post_init__(self) -> None:
        _require(1 <= self.in_flight_per_worker <= MAX_IN_FLIGHT_PER_WORKER, "dispatch.in_flight_per_worker",
                 f"int in [1, {MAX_IN_FLIGHT_PER_WORKER}]", self.in_flight_per_worker)
        _require(math.isfinite(self.request_timeout_s) and 0 < self.request_timeout_s <= MAX_REQUEST_TIMEOUT_S,
                 "dispatch.request_timeout_s", f"float in (0, {MAX_REQUEST_TIMEOUT_S:g}] [s]",
                 self.request_timeout_s)
        _require(self.max_retries >= 0, "dispatch.max_retries", "int >= 0", self.max_retries)
        for key in ("tick_timeout_s", "ready_timeout_s"):
            v = getattr(self, key)
            # Below request_timeout_s: else the master counts a request lost while the worker still waits.
            _require(v is None or (math.isfinite(v) and 0 < v < self.request_timeout_s), f"dispatch.{key}",
                     f"float in (0, dispatch.request_timeout_s = {self.request_timeout_s:g}) [s] or omitted", v)


@dataclass(frozen=True)
class MeasureOverride:
    """Override of one archive axis: ``range`` (low, high) and/or ``bins``."""

    range: tuple[float, float] | None = None
    bins: int | None = None

    @classmethod
    def from_dict(cls, name: str, data: Any) -> MeasureOverride:
        key = f"measures.{name}"
        if not isinstance(data, Mapping):
            raise ConfigError(f"{key}: expected a table with range and/or bins, got {data!r}")
        for k in data:
            if k not in ("range", "bins"):
                raise ConfigError(f"{key}.{k}: unknown key (known: range, bins)")
        rng = data.get("range")
        if rng is not None:
            if (not isinstance(rng, (list, tuple)) or len(rng) != 2
                    or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in rng)):
                raise ConfigError(f"{key}.range: expected [low, high], got {rng!r}")
            rng = (float(rng[0]), float(rng[1]))
        bins = data.get("bins")
        if bins is not None:
            bins = _coerce(f"{key}.bins", bins, "int")
        return cls(range=rng, bins=bins)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.range is not None:
            out["range"] = list(self.range)
        if self.bins is not None:
            out["bins"] = self.bins
        return out


_SECTIONS: dict[str, type[_Section]] = {
    "map_elites": MapElitesSettings,
    "cma_es": CMAESSettings,
    "emitters": EmitterSettings,
    "surrogate": SurrogateSearchSettings,
    "obstacle": ObstacleSettings,
    "dispatch": DispatchSettings,
}


#: Config keys that may differ between a run's config.toml and the config resuming it.
RESUME_FREE_KEYS = ("dispatch", "checkpoint_every")


@dataclass(frozen=True)
class RunConfig:
    """Everything a search run needs; validated on construction (raises ConfigError).

    ``goals`` None resolves to the space's default (2, or 1 for ``obstacle``).
    ``rate_hz`` None means the worker's default control rate.
    """

    algorithm: str = _f("map-elites", "str")
    space: str = _f("distance-variation", "str")
    goals: int | None = _f(None, "int?")
    evaluations: int = _f(10_000, "int")
    seed: int = _f(0, "int")
    policy: str = _f("ho", "str")
    rate_hz: float | None = _f(None, "float?")
    sim: str = _f("kinematic", "str")
    advance_rule: str = _f(DEFAULT_ADVANCE_RULE, "str")
    checkpoint_every: int = _f(100, "int")
    study: str | None = _f(None, "str?")
    map_elites: MapElitesSettings = field(default_factory=MapElitesSettings)
    cma_es: CMAESSettings = field(default_factory=CMAESSettings)
    emitters: EmitterSettings = field(default_factory=EmitterSettings)
    surrogate: SurrogateSearchSettings = field(default_factory=SurrogateSearchSettings)
    obstacle: ObstacleSettings = field(default_factory=ObstacleSettings)
    dispatch: DispatchSettings = field(default_factory=DispatchSettings)
    measures: Mapping[str, MeasureOverride] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _require(self.algorithm in ALGORITHMS, "algorithm", f"one of {list(ALGORITHMS)}",
                 self.algorithm)
        if self.study is not None:
            self._take_study()
            return
        _require(self.space in spaces.SPACE_NAMES, "space",
                 f"one of {list(spaces.SPACE_NAMES)}", self.space)
        allowed = spaces.allowed_goals(self.space)
        if self.goals is None:
            object.__setattr__(self, "goals", allowed[0])
        _require(isinstance(self.goals, int) and not isinstance(self.goals, bool)
                 and self.goals in allowed,
                 "goals", f"one of {list(allowed)} for space {self.space!r}", self.goals)
        _require(isinstance(self.evaluations, int) and self.evaluations >= 1, "evaluations",
                 "int >= 1", self.evaluations)
        _require(isinstance(self.seed, int) and self.seed >= 0, "seed", "int >= 0", self.seed)
        _require(self.policy in POLICIES, "policy", f"one of {list(POLICIES)}", self.policy)
        lo_hz, hi_hz = RATE_LIMITS_HZ
        _require(self.rate_hz is None or (isinstance(self.rate_hz, (int, float)) and not isinstance(self.rate_hz, bool)
                                          and lo_hz <= self.rate_hz <= hi_hz),
                 "rate_hz", f"a rate in [{lo_hz:g}, {hi_hz:g}] Hz (the workers' limits) or omitted", self.rate_hz)
        _require(self.sim in SIMS, "sim", f"one of {list(SIMS)}", self.sim)
        _require(self.advance_rule in ADVANCE_RULES, "advance_rule", f"one of {list(ADVANCE_RULES)}",
                 self.advance_rule)
        _require(isinstance(self.checkpoint_every, int) and self.checkpoint_every >= 1,
                 "checkpoint_every", "int >= 1", self.checkpoint_every)
        object.__setattr__(self, "measures", dict(self.measures))
        try:
            self.make_space()
        except ValueError as exc:
            msg = str(exc)
            if not msg.startswith(("measures.", "goals")):
                # MeasureSpec messages start with the measure name.
                name = msg.split(":", 1)[0]
                rest = msg.split(":", 1)[1] if ":" in msg else msg
                field_ = "range" if "range" in rest else "bins"
                msg = f"measures.{name}.{field_}:{rest}"
            raise ConfigError(msg) from None

    def _take_study(self) -> None:
        """Read the study file; it sets the space, goals, policy, rate and advance rule (a
        different value given beside it is an error naming the key)."""
        from sa_qd_worker.sim.study import StudyError, load_study

        try:
            study = load_study(self.study)
            study.check_runnable()
        except StudyError as exc:
            msg = str(exc)
            raise ConfigError(msg if msg.startswith(str(self.study)) else f"study {self.study}: {msg}") from None
        object.__setattr__(self, "_study", study)
        defaults = RunConfig.__dataclass_fields__
        for key, value in (("space", study.name), ("goals", len(study.goals)), ("policy", study.policy),
                           ("rate_hz", study.rate_hz), ("advance_rule", study.user.advance_rule)):
            given = getattr(self, key)
            if given not in (defaults[key].default, value):
                raise ConfigError(f"{key}: {given!r} given beside the study, which sets {value!r} "
                                  f"(edit {self.study} instead)")
            object.__setattr__(self, key, value)
        if self.measures:
            raise ConfigError(f"measures: given beside the study (its [[measures]] set the axes; edit {self.study})")
        if self.obstacle != ObstacleSettings():
            raise ConfigError(f"obstacle: given beside the study (its [[obstacles]] set them; edit {self.study})")
        _require(isinstance(self.evaluations, int) and self.evaluations >= 1, "evaluations",
                 "int >= 1", self.evaluations)
        _require(isinstance(self.seed, int) and self.seed >= 0, "seed", "int >= 0", self.seed)
        _require(self.sim in SIMS, "sim", f"one of {list(SIMS)}", self.sim)
        _require(isinstance(self.checkpoint_every, int) and self.checkpoint_every >= 1,
                 "checkpoint_every", "int >= 1", self.checkpoint_every)
        object.__setattr__(self, "measures", {})

    @property
    def study_spec(self) -> Any:
        """The run's :class:`sa_qd_worker.sim.study.Study` (None without a study file)."""
        return getattr(self, "_study", None)

    @property
    def study_digest(self) -> str | None:
        """SHA-256 of the run's resolved study (sent with every request), or None."""
        study = self.study_spec
        return None if study is None else study.digest()

    # --- derived objects -----------------------------------------------------------

    def make_space(self) -> spaces.BehaviourSpace:
        """The behaviour space of this run (measures overrides and obstacle geometry applied;
        with a study file, the study's space)."""
        if self.study_spec is not None:
            from sa_qd_master.search.study_space import space_from_study

            return space_from_study(self.study_spec)
        return spaces.make_space(
            self.space,
            goals=self.goals,
            ranges={k: v.range for k, v in self.measures.items() if v.range is not None},
            bins={k: v.bins for k, v in self.measures.items() if v.bins is not None},
            goal_y=self.obstacle.goal_y,
            obstacle_y=self.obstacle.obstacle_y,
            obstacle_radius=self.obstacle.radius,
        )

    def make_search(self, space: spaces.BehaviourSpace | None = None) -> SearchBase:
        """The search of this run's algorithm over ``space`` (default: :meth:`make_space`),
        built from the algorithm's row of :data:`sa_qd_master.search.registry.ALGORITHMS`."""
        row = registry.ALGORITHMS[self.algorithm]
        options = getattr(self, row.section).to_dict() if row.section else None
        return registry.make_search(self.algorithm, self.make_space() if space is None else space,
                                    budget=self.evaluations, seed=self.seed, options=options)

    def differences(self, other: RunConfig, *, other_word: str = "given") -> list[str]:
        """What differs between this (a run's stored) config and ``other``, as
        ``"key (stored in the run, other <other_word>)"`` lines; empty when a run of this
        config may be resumed under ``other``.

        Ignored: the keys free on resume (:data:`RESUME_FREE_KEYS`) and the sections
        this run never reads (``[obstacle]`` outside the obstacle space, the other
        algorithms' sections), so a run made before such a section's default changed
        still resumes.
        """
        a, b = self.to_dict(), other.to_dict()
        inert = {row.section for name, row in registry.ALGORITHMS.items()
                 if row.section and row.section != registry.ALGORITHMS[self.algorithm].section}
        if self.space != "obstacle":
            inert.add("obstacle")
        return [f"{k} ({a[k]!r} in the run, {b.get(k)!r} {other_word})" for k in a
                if k not in RESUME_FREE_KEYS and not (k in inert and self.algorithm == other.algorithm
                                                      and self.space == other.space)
                and a[k] != b.get(k)]

    # --- dict / TOML ---------------------------------------------------------------

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunConfig:
        """Build from a nested dict (as parsed from TOML); unknown keys raise ConfigError."""
        top = {f.name: f for f in dataclasses.fields(cls)}
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key in _SECTIONS:
                kwargs[key] = _SECTIONS[key].from_dict(value)
            elif key == "measures":
                if not isinstance(value, Mapping):
                    raise ConfigError(f"measures: expected a table of measure tables, got {value!r}")
                kwargs[key] = {n: MeasureOverride.from_dict(n, v) for n, v in value.items()}
            elif key in top:
                kwargs[key] = _coerce(key, value, top[key].metadata["kind"])
            else:
                raise ConfigError(f"{key}: unknown key (known: {', '.join(top)})")
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (None values kept)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in _SECTIONS:
                out[f.name] = value.to_dict()
            elif f.name == "measures":
                out[f.name] = {k: v.to_dict() for k, v in value.items()}
            else:
                out[f.name] = value
        return out

    def to_toml(self, *, study_path: str | None = None) -> str:
        """TOML text that :func:`load_config` reads back to an equal config (``study_path``:
        write that as the study's path instead, e.g. the run directory's copy)."""
        d = self.to_dict()
        if study_path is not None:
            d["study"] = study_path
        lines = []
        for key, value in d.items():
            if key in _SECTIONS or key == "measures":
                continue
            if value is None:
                lines.append(f"# {key} omitted (default)")
            else:
                lines.append(f"{key} = {_toml_value(value)}")
        for section in _SECTIONS:
            lines.append("")
            lines.append(f"[{section}]")
            for key, value in d[section].items():
                if value is None:
                    lines.append(f"# {key} omitted (default)")
                else:
                    lines.append(f"{key} = {_toml_value(value)}")
        for name, override in d["measures"].items():
            lines.append("")
            lines.append(f"[measures.{name}]")
            for key, value in override.items():
                lines.append(f"{key} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"

    def with_overrides(self, overrides: Mapping[str, Any]) -> RunConfig:
        """Copy with ``{"key" | "section.key" | "measures.name.range": value}`` applied.

        Changing ``space`` without ``goals`` resets goals to the new space's default.

        Raises:
            ConfigError: Unknown key or invalid value.
        """
        d = self.to_dict()
        if "space" in overrides and "goals" not in overrides:
            d["goals"] = None
        if self.study is not None and "study" not in overrides:
            # the stored study sets these; keep them off the dict so that a new value is an error
            for key in ("space", "goals", "policy", "rate_hz", "advance_rule"):
                d[key] = RunConfig.__dataclass_fields__[key].default
        if "study" in overrides and overrides["study"] is not None:
            for key in ("space", "goals", "policy", "rate_hz", "advance_rule"):
                if key not in overrides:
                    d[key] = RunConfig.__dataclass_fields__[key].default
        for key, value in overrides.items():
            parts = key.split(".")
            if len(parts) == 1 and key in d and key not in _SECTIONS and key != "measures":
                d[key] = value
            elif len(parts) == 2 and parts[0] in _SECTIONS:
                if parts[1] not in d[parts[0]]:
                    raise ConfigError(
                        f"{key}: unknown key (known: {', '.join(d[parts[0]])})"
                    )
                d[parts[0]][parts[1]] = value
            elif len(parts) == 3 and parts[0] == "measures":
                d["measures"].setdefault(parts[1], {})[parts[2]] = value
            else:
                raise ConfigError(f"{key}: unknown key")
        return RunConfig.from_dict(d)


def load_config(path: str | Path) -> RunConfig:
    """Read a TOML run configuration (a relative ``study`` path is relative to the file).

    Raises:
        ConfigError: Unparseable TOML, unknown key or invalid value.
        FileNotFoundError: ``path`` does not exist.
    """
    with open(path, "rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path}: invalid TOML: {exc}") from None
    study = data.get("study")
    if isinstance(study, str) and not Path(study).is_absolute():
        data = {**data, "study": str(Path(path).parent / study)}
    return RunConfig.from_dict(data)




def from_args(
    args: argparse.Namespace | Mapping[str, Any] | None = None,
    *,
    base: RunConfig | None = None,
) -> RunConfig:
    """Config from CLI arguments (the bridge: :mod:`sa_qd_master.runs.config_args`).

    Reads ``config`` (a TOML path) if present, then applies every recognised top-level
    key whose value is not None (``algorithm``, ``space``, ``goals``, ``evaluations``,
    ``seed``, ``policy``, ``rate_hz``, ``sim``, ``checkpoint_every``), dotted keys
    (``"dispatch.max_retries"``), and ``set``: a list of ``"key=value"`` strings whose
    values are parsed as TOML (``--set map_elites.n_init=50``). Other attributes of
    ``args`` (run dir, resume flag, ...) are ignored.

    Raises:
        ConfigError: Invalid value, unknown ``--set`` key, malformed ``--set`` item.
    """
    values = cli_values(args)
    config = base if base is not None else RunConfig()
    path = values.pop("config", None)
    if path is not None:
        config = load_config(path)
    top = {f.name for f in dataclasses.fields(RunConfig)} - set(_SECTIONS) - {"measures"}
    overrides = cli_overrides(values, keys=top, tables=(*_SECTIONS, "measures"))
    return config.with_overrides(overrides) if overrides else config
