"""``report.md`` from experiment run directories: tables, statistics, figures and replays.

:func:`build_report` finds every run directory (a directory with ``config.toml``) under
the given paths, keeps the finished ones (the whole budget logged, ``archive.pkl``
written), and writes ``<out>/report.md`` with PNGs in ``<out>/figures/`` (embedded by
relative path) and the computed numbers in ``<out>/report.json``:

1. coverage and QD-score per algorithm x behaviour space (mean ± sd over trials), beside
   the paper's published numbers (labelled as such);
2. a two-way ANOVA (algorithm x space, statsmodels ``ols`` + ``anova_lm`` type II), simple
   main effects of the algorithm within each space (one-way ANOVA) and pairwise t-tests on
   the two-way model's pooled error with a Bonferroni correction;
3. QD-score and coverage over evaluations (mean, min-max band over trials);
4. one archive heatmap per algorithm and space (the lowest trial number);
5. the behaviour-space distortion: evaluations per cell for random search and MAP-Elites;
6. the obstacle study (HO vs blending): coverage, collisions, time to completion, heatmaps
   split by collision;
7. why elites time out: their re-run outcome classes;
8. replays of elites picked from the archives by stated rules (noisy human, column
   formation, a blending collision), re-run in-process with a trace and drawn with
   :func:`sa_qd_worker.sim.scenario_plot.plot_episode`;
9. provenance (every run directory and its state).

Every number is computed from the run directories except the paper's, which are
constants of this module marked "paper".
"""

from __future__ import annotations

import json
import logging
import math
import re
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sa_qd_master.runs.config import ConfigError, RunConfig
from sa_qd_master.runs.experiments import TABLE1_ALGORITHMS, TABLE1_SPACES, TrialStatus, space_label, trial_status
from sa_qd_master.runs.run_dir import RunDir

__all__ = [
    "PAPER_BUDGET",
    "PAPER_OBSTACLE",
    "PAPER_TABLE",
    "SECTIONS",
    "Run",
    "build_report",
    "discover",
    "pairwise_tests",
    "simple_main_effects",
    "two_way_anova",
]

_LOG = logging.getLogger(__name__)

# --- the paper's published numbers (constants, labelled "paper" wherever shown) ---------

#: Paper, Table 1, mean of 5 trials at 10,000 evaluations: (coverage [%], QD-score).
PAPER_TABLE: dict[tuple[str, str], tuple[float, float]] = {
    ("random", "distance-rationality-2g"): (22.3, 3464.0),
    ("random", "distance-variation-2g"): (48.4, 7782.0),
    ("random", "distance-variation-3g"): (41.9, 7586.0),
    ("cma-es", "distance-rationality-2g"): (24.8, 4540.0),
    ("cma-es", "distance-variation-2g"): (38.9, 7422.0),
    ("cma-es", "distance-variation-3g"): (34.5, 7265.0),
    ("map-elites", "distance-rationality-2g"): (62.8, 10128.0),
    ("map-elites", "distance-variation-2g"): (63.0, 11216.0),
    ("map-elites", "distance-variation-3g"): (57.4, 11204.0),
}
PAPER_BUDGET = 10_000
#: Follow-up (surrogate-assisted search) paper, BC1 & BC2 with 2 goals: (coverage [%], QD-score).
FOLLOWUP_TABLE: dict[tuple[str, str], tuple[float, float]] = {
    ("cma-mae", "distance-variation-2g"): (76.3, 17972.0),
    ("map-elites", "distance-variation-2g"): (59.1, 11758.0),
    ("random", "distance-variation-2g"): (47.9, 9647.0),
}
#: Paper, appendix, one MAP-Elites run of 20,000 evaluations per policy.
PAPER_OBSTACLE: dict[str, dict[str, float]] = {
    "ho": {"coverage": 47.0, "mean_time": 6.70},
    "blend-timid": {"coverage": 69.0, "mean_time": 7.95},
}
PAPER_OBSTACLE_BUDGET = 20_000
PAPER_ANOVA = "interaction algorithm x space: QD-score F(4,36) = 62.39, coverage F(4,36) = 77.92, both p < 0.001"

SPACE_TITLES = {
    "distance-rationality-2g": "BC1 & BC3, 2 goals",
    "distance-variation-2g": "BC1 & BC2, 2 goals",
    "distance-variation-3g": "BC1 & BC2, 3 goals",
    "distance-rationality-3g": "BC1 & BC3, 3 goals",
    "obstacle-1g": "obstacle, 1 goal",
}
ALG_TITLES = {"map-elites": "MAP-Elites", "cma-es": "CMA-ES", "random": "Random", "cma-me": "CMA-ME",
              "cma-mae": "CMA-MAE"}

#: Section headings of report.md, in order (the tests check they are all there).
SECTIONS = (
    "## 1. Coverage and QD-score",
    "## 2. Statistical analysis",
    "## 3. QD-score over evaluations",
    "## 4. Archives",
    "## 5. Behaviour-space distortion",
    "## 6. Obstacle study: hindsight optimisation vs blending",
    "## 7. Why elites time out",
    "## 8. Replays of chosen elites",
    "## 9. Provenance",
)

#: Replay rules' parameters.
LOW_VARIATION_M = 0.02       # "low human variation" [m] (range 0..0.112)
COLUMN_OFFSET_M = 0.05       # wrong goal within this distance of the start->human-goal segment [m]
MAX_REPLAY_TRIES = 60        # re-runs per rule before giving up
ALPHA = 0.05


def _alg(a: str) -> str:
    return ALG_TITLES.get(a, a)


def _space_title(label: str) -> str:
    return f"{SPACE_TITLES.get(label, label)} (`{label}`)"


def _row_title(alg: str, policy: str) -> str:
    return _alg(alg) if policy == "ho" else f"{_alg(alg)} [{policy}]"


def _fmt_p(p: float) -> str:
    if p is None or not math.isfinite(p):
        return "n/a"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def _shown(path: Path) -> str:
    """A run directory as the report shows it: relative to the working directory when inside it."""
    try:
        return str(Path(path).relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _p_relation(p: float) -> str:
    """``'= 0.012'`` or ``'< 0.001'``: a p-value after the letter p."""
    text = _fmt_p(p)
    return text if text.startswith("<") else f"= {text}"


def _fmt_f(x: float, nd: int = 2) -> str:
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{x:.{nd}f}"


# --- runs ------------------------------------------------------------------------------

@dataclass
class Run:
    """A run directory and lazily loaded contents."""

    path: Path
    config: RunConfig
    trial: int
    status: TrialStatus
    _archive: Any = field(default=None, repr=False)
    _records: dict[int, dict[str, Any]] | None = field(default=None, repr=False)
    _space: Any = field(default=None, repr=False)

    @property
    def label(self) -> str:
        return space_label(self.config.space, int(self.config.goals or 0))

    @property
    def finished(self) -> bool:
        return self.status.state == "done"

    @property
    def key(self) -> tuple[str, str, str]:
        """(space label, algorithm, policy): the cell of the run."""
        return self.label, self.config.algorithm, self.config.policy

    @property
    def name(self) -> str:
        c = self.config
        alg = f"{_alg(c.algorithm)} [{c.policy}]" if c.space == "obstacle" else _row_title(c.algorithm, c.policy)
        return f"{self.label} {alg} trial-{self.trial}"

    @property
    def space(self) -> Any:
        if self._space is None:
            self._space = self.config.make_space()
        return self._space

    @property
    def archive(self) -> Any:
        if self._archive is None:
            from sa_qd_master.search.archive import load_archive

            self._archive = load_archive(RunDir(self.path).archive_path)
        return self._archive

    def records(self) -> dict[int, dict[str, Any]]:
        """Log records of the archive's elites by evaluation id (only the fields the report
        uses: id, assessment, scenario, measures, other_measures, reached, collided)."""
        if self._records is None:
            elite_ids = set(self.archive.data("eval_id").astype(int).tolist())
            keep = ("id", "assessment", "scenario", "measures", "other_measures", "reached", "collided")
            self._records = {int(r["id"]): {k: r.get(k) for k in keep}
                             for r in iter_log(RunDir(self.path).log_path) if int(r["id"]) in elite_ids}
        return self._records

    def all_measures(self) -> np.ndarray:
        """(evaluations, measure dims) measures of every logged evaluation, in log order."""
        names = self.space.measure_names
        rows = [[float(r["measures"][n]) for n in names] for r in iter_log(RunDir(self.path).log_path)]
        return np.array(rows, dtype=float).reshape(len(rows), len(names))

    def metrics(self) -> dict[str, float]:
        from sa_qd_master.search.archive import coverage, qd_score

        a = self.archive
        obj = a.data("objective")
        limit = time_limit(self.config)
        return {"coverage": coverage(a), "qd_score": qd_score(a), "num_elites": float(len(a)),
                "mean_elite_time": float(np.mean(obj)) if len(obj) else float("nan"),
                "timeout_share": float(np.mean(obj >= limit - 1e-9)) if len(obj) else float("nan"),
                "evaluations": float(self.status.recorded)}

    def progress(self) -> pd.DataFrame:
        path = RunDir(self.path).progress_path
        if not path.exists():
            return pd.DataFrame(columns=["evaluations", "coverage", "qd_score"])
        return pd.read_csv(path).dropna()

    def elites(self) -> pd.DataFrame:
        """One row per elite: eval_id, objective, measures by name, cell grid index."""
        a = self.archive
        data = a.data()
        frame = pd.DataFrame({"eval_id": data["eval_id"].astype(np.int64), "objective": data["objective"]})
        for i, name in enumerate(self.space.measure_names):
            frame[name] = data["measures"][:, i]
        return frame.sort_values("eval_id", kind="stable").reset_index(drop=True)

    def measure_of(self, eval_id: int, name: str) -> float:
        rec = self.records()[int(eval_id)]
        if name in rec.get("measures", {}):
            return float(rec["measures"][name])
        return float(rec.get("other_measures", {}).get(name, float("nan")))


def iter_log(path: Path) -> Iterable[dict[str, Any]]:
    """The records of an ``evaluations.jsonl``, streamed (a torn last line is skipped)."""
    if not path.exists():
        return
    with open(path, "rb") as fh:
        for raw in fh:
            if not raw.endswith(b"\n"):
                break  # torn last line
            if raw.strip():
                yield json.loads(raw)


def time_limit(config: RunConfig) -> float:
    """The episode time limit of the config's space [s]."""
    from sa_qd_worker.sim.episode import TIME_LIMIT_OBSTACLE_S, TIME_LIMIT_S

    return TIME_LIMIT_OBSTACLE_S if config.space == "obstacle" else TIME_LIMIT_S


def _trial_number(path: Path, config: RunConfig) -> int:
    m = re.fullmatch(r"trial-(\d+)", path.name)
    return int(m.group(1)) if m else int(config.seed)


def discover(dirs: Iterable[str | Path]) -> tuple[list[Run], list[str]]:
    """Every run directory under ``dirs`` (a dir itself, or any below holding config.toml).

    Returns:
        (runs sorted by path, notes about skipped or duplicate directories).
    """
    notes: list[str] = []
    paths: list[Path] = []
    for d in dirs:
        d = Path(d)
        if not d.exists():
            notes.append(f"`{d}` does not exist")
            continue
        found = [d] if (d / RunDir.CONFIG).is_file() else sorted(p.parent for p in d.rglob(RunDir.CONFIG))
        if not found:
            notes.append(f"`{d}` holds no run directory")
        paths += found
    runs: list[Run] = []
    seen: dict[str, Path] = {}
    for p in sorted(dict.fromkeys(x.resolve() for x in paths)):
        try:
            cfg = RunDir(p).load_config()
        except (ConfigError, OSError) as exc:
            notes.append(f"`{p}`: unreadable config.toml ({exc})")
            continue
        ident = json.dumps({k: v for k, v in cfg.to_dict().items() if k not in ("dispatch", "checkpoint_every")},
                           sort_keys=True)
        if ident in seen:
            notes.append(f"`{p}` has the same configuration as `{seen[ident]}`: counted once")
            continue
        seen[ident] = p
        runs.append(Run(p, cfg, _trial_number(p, cfg), trial_status(p)))
    return runs, notes


# --- statistics ------------------------------------------------------------------------

@dataclass
class AnovaResult:
    ok: bool
    reason: str = ""
    rows: list[dict[str, Any]] = field(default_factory=list)


def two_way_anova(df: pd.DataFrame, metric: str) -> AnovaResult:
    """Two-way ANOVA ``metric ~ C(algorithm) * C(space)`` (type II) on one row per trial.

    Needs >= 2 algorithms, >= 2 spaces, every algorithm x space cell with >= 2 trials.
    """
    n_alg, n_space = df["algorithm"].nunique(), df["space"].nunique()
    if n_alg < 2 or n_space < 2:
        return AnovaResult(False, f"not enough groups for a two-way ANOVA ({n_alg} algorithm(s), "
                                  f"{n_space} behaviour space(s); needs 2 of each)")
    cells = df.groupby(["algorithm", "space"]).size()
    if len(cells) < n_alg * n_space or int(cells.min()) < 2:
        smallest = 0 if len(cells) < n_alg * n_space else int(cells.min())
        return AnovaResult(False, f"not enough trials for ANOVA: every algorithm x space cell needs at least "
                                  f"2 finished trials (the smallest has {smallest})")
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = smf.ols(f"{metric} ~ C(algorithm) * C(space)", data=df).fit()
        table = anova_lm(model, typ=2)
    names = {"C(algorithm)": "algorithm", "C(space)": "behaviour space",
             "C(algorithm):C(space)": "algorithm x space", "Residual": "residual"}
    rows = []
    for idx, r in table.iterrows():
        rows.append({"source": names.get(str(idx), str(idx)), "sum_sq": float(r["sum_sq"]), "df": float(r["df"]),
                     "F": float(r["F"]) if pd.notna(r["F"]) else float("nan"),
                     "p": float(r["PR(>F)"]) if pd.notna(r["PR(>F)"]) else float("nan")})
    return AnovaResult(True, rows=rows)


def simple_main_effects(df: pd.DataFrame, metric: str) -> list[dict[str, Any]]:
    """One-way ANOVA of the algorithm within each space (scipy ``f_oneway``)."""
    from scipy import stats

    out = []
    for space, g in df.groupby("space", sort=False):
        groups = [x[metric].to_numpy(float) for _, x in g.groupby("algorithm", sort=False)]
        k, n = len(groups), sum(len(x) for x in groups)
        row: dict[str, Any] = {"space": space, "k": k, "n": n, "F": float("nan"), "p": float("nan"), "reason": ""}
        if k < 2:
            row["reason"] = "only one algorithm"
        elif min(len(x) for x in groups) < 2:
            row["reason"] = "not enough trials (needs 2 per algorithm)"
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = stats.f_oneway(*groups)
            row.update(F=float(res.statistic), p=float(res.pvalue))
            if not math.isfinite(row["F"]):
                row["reason"] = "no variance within the algorithms"
        row["df1"], row["df2"] = k - 1, n - k
        out.append(row)
    return out


def pairwise_tests(df: pd.DataFrame, metric: str, order: Sequence[str]) -> list[dict[str, Any]]:
    """t-tests of every algorithm pair within each space on the pooled within-cell error of
    the two-way model (MSE = residual of ``metric ~ algorithm x space``, df = trials - cells:
    the usual comparisons for simple main effects); Bonferroni-corrected over all the tests
    of this metric (statsmodels ``multipletests``). A pair needs 2 trials in each cell."""
    from scipy import stats
    from statsmodels.stats.multitest import multipletests

    cells = df.groupby(["algorithm", "space"])[metric]
    dof = int(cells.count().sub(1).clip(lower=0).sum())
    sse = float(cells.apply(lambda x: float(((x - x.mean()) ** 2).sum())).sum())
    mse = sse / dof if dof > 0 else float("nan")
    rows = []
    for space, g in df.groupby("space", sort=False):
        algs = [a for a in order if a in set(g["algorithm"])]
        for i, a in enumerate(algs):
            for b in algs[i + 1:]:
                xa = g.loc[g["algorithm"] == a, metric].to_numpy(float)
                xb = g.loc[g["algorithm"] == b, metric].to_numpy(float)
                row: dict[str, Any] = {"space": space, "a": a, "b": b, "diff": float(xa.mean() - xb.mean()),
                                       "t": float("nan"), "df": float("nan"), "p": float("nan"),
                                       "p_bonf": float("nan"), "differs": False, "reason": ""}
                if len(xa) < 2 or len(xb) < 2:
                    row["reason"] = "not enough trials"
                elif not (mse > 0):
                    row["reason"] = "no variance"
                else:
                    t = row["diff"] / math.sqrt(mse * (1.0 / len(xa) + 1.0 / len(xb)))
                    row.update(t=float(t), df=float(dof), p=float(2.0 * stats.t.sf(abs(t), dof)))
                rows.append(row)
    finite = [r for r in rows if math.isfinite(r["p"])]
    if finite:
        reject, p_adj, _, _ = multipletests([r["p"] for r in finite], alpha=ALPHA, method="bonferroni")
        for r, rej, pa in zip(finite, reject, p_adj, strict=True):
            r["p_bonf"], r["differs"] = float(pa), bool(rej)
    return rows


# --- figures ---------------------------------------------------------------------------

def _figure(w: float, h: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _curves(runs: Sequence[Run], column: str) -> tuple[np.ndarray, np.ndarray]:
    """(evaluations (N,), values (trials, N)) aligned on the evaluation count, NaN-padded."""
    frames = [r.progress() for r in runs]
    n = max((int(f["evaluations"].max()) for f in frames if len(f)), default=0)
    x = np.arange(1, n + 1)
    ys = np.full((len(frames), n), np.nan)
    for i, f in enumerate(frames):
        if len(f):
            e = f["evaluations"].to_numpy(int)
            ys[i, e - 1] = f[column].to_numpy(float)
    return x, ys


def plot_progress(groups: Mapping[str, Mapping[tuple[str, str], Sequence[Run]]], path: Path) -> Path:
    """QD-score (top) and coverage (bottom) over evaluations, one column per space; per
    algorithm the mean over trials and the min-max band."""
    labels = list(groups)
    fig = _figure(4.8 * len(labels), 7.2)
    colours = {"map-elites": "tab:red", "cma-es": "tab:blue", "random": "tab:gray", "cma-me": "tab:orange",
               "cma-mae": "tab:purple"}
    for j, label in enumerate(labels):
        for i, (column, ylabel, scale) in enumerate((("qd_score", "QD-score [s]", 1.0),
                                                     ("coverage", "coverage [%]", 100.0))):
            ax = fig.add_subplot(2, len(labels), i * len(labels) + j + 1)
            for (alg, policy), runs in groups[label].items():
                x, ys = _curves(runs, column)
                if not len(x):
                    continue
                ys = ys * scale
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    mean, lo, hi = np.nanmean(ys, 0), np.nanmin(ys, 0), np.nanmax(ys, 0)
                c = colours.get(alg)
                ax.plot(x, mean, color=c, lw=1.4, label=f"{_row_title(alg, policy)} (n={len(runs)})")
                ax.fill_between(x, lo, hi, color=c, alpha=0.2, lw=0)
            ax.set_xlabel("evaluations")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(SPACE_TITLES.get(label, label), fontsize=10)
                ax.legend(fontsize=7)
    fig.savefig(path, dpi=100)
    return path


def _cell_counts(run: Run) -> np.ndarray:
    """(dims...) evaluations per archive cell, from the log's measures."""
    from sa_qd_master.search.archive import make_archive

    space = run.space
    a = make_archive(space, seed=0)
    m = run.all_measures()
    counts = np.zeros(int(np.prod(space.dims)), dtype=np.int64)
    if len(m):
        np.add.at(counts, a.index_of(m), 1)
    return counts.reshape(space.dims)


def distortion_stats(counts: np.ndarray) -> dict[str, float]:
    """Cells visited, the most evaluations in one cell, and the share of cells that hold
    half of the evaluations (the smallest such set)."""
    flat = np.sort(counts.ravel())[::-1]
    total = int(flat.sum())
    half = int(np.searchsorted(np.cumsum(flat), total / 2.0) + 1) if total else 0
    return {"evaluations": float(total), "visited": float(np.count_nonzero(flat)),
            "visited_share": float(np.count_nonzero(flat) / flat.size), "max": float(flat[0]) if total else 0.0,
            "half_cells": float(half), "half_share": float(half / flat.size)}


def plot_distortion(runs: Sequence[Run], path: Path) -> Path:
    """Evaluations per cell (log colour), one panel per run (2-D spaces)."""
    from matplotlib.colors import LogNorm

    fig = _figure(5.6 * len(runs), 4.6)
    for k, run in enumerate(runs):
        counts = _cell_counts(run).astype(float)
        ax = fig.add_subplot(1, len(runs), k + 1)
        b = run.archive.boundaries
        vmax = max(1.0, float(counts.max()))
        mesh = ax.pcolormesh(b[0], b[1], np.ma.masked_less(counts.T, 1), cmap="viridis",
                             norm=LogNorm(vmin=1, vmax=max(vmax, 1.0001)))
        fig.colorbar(mesh, ax=ax, label="evaluations in the cell")
        names = run.space.measure_names
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.set_xlim(b[0][0], b[0][-1])
        ax.set_ylim(b[1][0], b[1][-1])
        ax.set_title(f"{_alg(run.config.algorithm)}, trial-{run.trial}: {int(counts.sum())} evaluations", fontsize=9)
    fig.savefig(path, dpi=100)
    return path


# --- replays ---------------------------------------------------------------------------

@dataclass
class Replay:
    run: Run
    eval_id: int
    policy: str
    scenario: Any
    result: Any  # EpisodeResult
    logged: float | None  # logged assessment [s] (None for a modified scenario)

    @property
    def matches_log(self) -> bool | None:
        if self.logged is None:
            return None
        return math.isclose(self.result.assessment, self.logged, abs_tol=1e-9)


class Replayer:
    """Re-runs logged scenarios in this process with a trace (cached)."""

    def __init__(self) -> None:
        self._cache: dict[tuple[str, int, str, str], Replay] = {}
        self.count = 0

    def __call__(self, run: Run, eval_id: int, *, policy: str | None = None, scenario: Any = None) -> Replay:
        from sa_qd_assist.core.scenario import Scenario
        from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, run_episode

        policy = policy or run.config.policy
        rec = run.records()[int(eval_id)]
        modified = scenario is not None
        scen = scenario if modified else Scenario.from_dict(rec["scenario"])
        key = (str(run.path), int(eval_id), policy, json.dumps(scen.to_dict(), sort_keys=True))
        if key not in self._cache:
            res = run_episode(scen, policy, sim=run.config.sim, rate_hz=run.config.rate_hz or DEFAULT_RATE_HZ,
                              trace=True)
            self.count += 1
            logged = None if (modified or policy != run.config.policy) else float(rec["assessment"])
            self._cache[key] = Replay(run, int(eval_id), policy, scen, res, logged)
        return self._cache[key]


def _plot_replay(rep: Replay, path: Path, title: str) -> Path:
    from sa_qd_worker.sim.scenario_plot import plot_episode

    result = {**rep.result.to_dict(), "policy": rep.policy}
    return plot_episode(rep.scenario, rep.result.trace, result, path, title=title)


def _start_xy() -> np.ndarray:
    from sa_qd_assist.core import frame

    return np.array([frame.START_X, frame.START_Y])


def between_goal(scenario: Any, max_offset: float = COLUMN_OFFSET_M) -> int | None:
    """Index of another goal lying between the start and the human's goal: its projection
    on the start->human-goal segment strictly inside it and its distance to the segment
    <= ``max_offset`` [m]; the closest such goal, or None."""
    s = _start_xy()
    h = np.asarray(scenario.goals[scenario.human_goal], float)
    d = h - s
    L2 = float(d @ d)
    best, best_off = None, math.inf
    for i, g in enumerate(scenario.goals):
        if i == scenario.human_goal:
            continue
        g = np.asarray(g, float)
        t = float((g - s) @ d / L2) if L2 > 0 else -1.0
        off = float(np.linalg.norm(g - (s + t * d)))
        if 0.0 < t < 1.0 and off <= max_offset and off < best_off:
            best, best_off = i, off
    return best


# --- the report ------------------------------------------------------------------------

class _Doc:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def __call__(self, *lines: str) -> None:
        self.lines.extend(lines)

    def table(self, header: Sequence[str], rows: Iterable[Sequence[str]]) -> None:
        self.lines.append("| " + " | ".join(header) + " |")
        self.lines.append("|" + "|".join("---" for _ in header) + "|")
        for r in rows:
            cells = [str(c) if str(c).strip() else "-" for c in r]
            self.lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
        self.lines.append("")

    def text(self) -> str:
        return "\n".join(self.lines).rstrip() + "\n"


def _mean_sd(values: Sequence[float]) -> tuple[float, float | None]:
    arr = np.asarray(values, float)
    return float(arr.mean()), (float(arr.std(ddof=1)) if len(arr) > 1 else None)


def format_cell(coverages: Sequence[float], qds: Sequence[float]) -> str:
    """``"12.34 ± 0.56% / 123.4 ± 5.6 (n=2)"`` from coverages in [0, 1] and QD-scores."""
    cm, cs = _mean_sd([100 * c for c in coverages])
    qm, qs = _mean_sd(qds)
    cov = f"{cm:.2f}%" if cs is None else f"{cm:.2f} ± {cs:.2f}%"
    qd = f"{qm:.1f}" if qs is None else f"{qm:.1f} ± {qs:.1f}"
    return f"{cov} / {qd} (n={len(coverages)})"


def _ordered_labels(labels: Iterable[str]) -> list[str]:
    labels = set(labels)
    return [lab for lab in TABLE1_SPACES if lab in labels] + sorted(labels - set(TABLE1_SPACES))


def _ordered_rows(keys: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    keys = set(keys)
    rank = {a: i for i, a in enumerate(TABLE1_ALGORITHMS)}
    return sorted(keys, key=lambda k: (rank.get(k[0], 99), k[0], k[1] != "ho", k[1]))


class _Builder:
    def __init__(self, runs: list[Run], notes: list[str], out: Path, *, replays: bool, classify_max: int) -> None:
        self.all_runs = runs
        self.notes = notes
        self.out = out
        self.fig_dir = out / "figures"
        self.fig_dir.mkdir(parents=True, exist_ok=True)
        self.do_replays = replays
        self.classify_max = int(classify_max)
        self.doc = _Doc()
        self.data: dict[str, Any] = {}
        self.replayer = Replayer()
        self.runs = [r for r in runs if r.finished]
        self.table_runs = [r for r in self.runs if r.config.space != "obstacle"]
        self.obstacle_runs = [r for r in self.runs if r.config.space == "obstacle"]
        self.cells: dict[tuple[str, str, str], list[Run]] = {}
        for r in sorted(self.table_runs, key=lambda r: (r.trial, str(r.path))):
            self.cells.setdefault(r.key, []).append(r)
        self.labels = _ordered_labels(k[0] for k in self.cells)
        self.rows = _ordered_rows((k[1], k[2]) for k in self.cells)
        self.metrics: dict[str, dict[str, float]] = {str(r.path): r.metrics() for r in self.runs}

    def fig(self, name: str) -> tuple[Path, str]:
        return self.fig_dir / name, f"figures/{name}"

    def first(self, label: str, alg: str, policy: str = "ho") -> Run | None:
        rs = self.cells.get((label, alg, policy))
        return rs[0] if rs else None

    # --- sections --------------------------------------------------------------------

    def header(self) -> None:
        d = self.doc
        d("# sa-qd experiment report", "")
        d("Reproduction of Fontaine & Nikolaidis, *A Quality Diversity Approach to Automatically Generating "
          "Human-Robot Interaction Scenarios in Shared Autonomy*. Every number below is computed from the run "
          "directories listed in the provenance section; numbers marked **paper** are the published ones, "
          "copied for comparison.", "")
        n_unf = len(self.all_runs) - len(self.runs)
        d(f"Run directories found: {len(self.all_runs)}; finished: {len(self.runs)} "
          f"({len(self.table_runs)} of the main experiment, {len(self.obstacle_runs)} of the obstacle study); "
          f"unfinished (left out): {n_unf}.", "")
        settings = sorted({(r.config.policy, r.config.sim, r.config.rate_hz) for r in self.runs},
                          key=lambda s: (s[0], s[1], s[2] or 0))
        if settings:
            from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ

            d("Simulation settings of the finished runs: " + "; ".join(
                f"policy {p}, {s} arm, {rate or DEFAULT_RATE_HZ:g} Hz control" for p, s, rate in settings) + ".", "")

    def section_table(self) -> None:
        d = self.doc
        d(SECTIONS[0], "")
        if not self.cells:
            d("No finished run of the main experiment.", "")
            return
        budgets = sorted({int(r.config.evaluations) for r in self.table_runs})
        mixed = len(budgets) > 1
        if mixed:
            d(f"Budgets differ between runs ({', '.join(map(str, budgets))} evaluations); each cell shows its own.")
        else:
            note = "" if budgets[0] == PAPER_BUDGET else (
                f" **The paper's numbers are at {PAPER_BUDGET:,} evaluations, so they are not directly "
                f"comparable with these.**")
            d(f"Budget: {budgets[0]:,} evaluations per trial.{note}")
        d("", "Each cell: coverage (mean ± sd over trials) / QD-score [s] (mean ± sd), n = finished trials. "
          "QD-score = sum over the archive's elites of the time to completion; CMA-ES and random search are "
          "scored on the pseudo-archive of all their evaluations, as in the paper.", "")
        header = ["algorithm"]
        for label in self.labels:
            header += [f"{SPACE_TITLES.get(label, label)}: this reproduction", "paper"]
        rows = []
        cells_json = []
        for alg, policy in self.rows:
            row = [_row_title(alg, policy)]
            for label in self.labels:
                rs = self.cells.get((label, alg, policy), [])
                if rs:
                    ms = [self.metrics[str(r.path)] for r in rs]
                    cell = format_cell([m["coverage"] for m in ms], [m["qd_score"] for m in ms])
                    if mixed:
                        cell += f" [{'/'.join(sorted({str(r.config.evaluations) for r in rs}))} evals]"
                    cells_json.append({"space": label, "algorithm": alg, "policy": policy, "trials": len(rs),
                                       "coverage": [m["coverage"] for m in ms],
                                       "qd_score": [m["qd_score"] for m in ms],
                                       "run_dirs": [str(r.path) for r in rs]})
                else:
                    cell = "not run"
                paper = PAPER_TABLE.get((alg, label)) if policy == "ho" else None
                row += [cell, f"{paper[0]:.1f}% / {paper[1]:.0f}" if paper else "not in the paper"]
            rows.append(row)
        d.table(header, rows)
        self.data["table"] = cells_json
        fu = [f"{_alg(a)} {c:.1f}% / {q:.0f}" for (a, lab), (c, q) in FOLLOWUP_TABLE.items()]
        d("**Paper** (follow-up, surrogate-assisted search, BC1 & BC2 with 2 goals, same grid): " + "; ".join(fu)
          + ".", "")
        # Elite quality.
        d("Elite quality: mean time to completion of the elites [s] / share of elites at the time limit "
          "(timeouts), mean over trials.", "")
        header = ["algorithm"] + [SPACE_TITLES.get(lab, lab) for lab in self.labels]
        rows = []
        for alg, policy in self.rows:
            row = [_row_title(alg, policy)]
            for label in self.labels:
                rs = self.cells.get((label, alg, policy), [])
                if rs:
                    ms = [self.metrics[str(r.path)] for r in rs]
                    mt = np.nanmean([m["mean_elite_time"] for m in ms])
                    ts = np.nanmean([m["timeout_share"] for m in ms])
                    row.append(f"{mt:.2f} s / {100 * ts:.1f}%")
                else:
                    row.append("not run")
            rows.append(row)
        d.table(header, rows)

    def _frame(self) -> pd.DataFrame:
        recs = []
        for (label, alg, policy), rs in self.cells.items():
            for r in rs:
                m = self.metrics[str(r.path)]
                recs.append({"space": label, "algorithm": alg if policy == "ho" else f"{alg}[{policy}]",
                             "trial": r.trial, "qd": m["qd_score"], "coverage": 100 * m["coverage"]})
        return pd.DataFrame(recs, columns=["space", "algorithm", "trial", "qd", "coverage"])

    def section_stats(self) -> None:
        d = self.doc
        d(SECTIONS[1], "")
        df = self._frame()
        order = [a if p == "ho" else f"{a}[{p}]" for a, p in self.rows]
        d(f"**Paper**: two-way ANOVA, {PAPER_ANOVA}; simple main effects with Bonferroni correction: MAP-Elites "
          "above CMA-ES and random search in QD-score and coverage (p < 0.001 in all comparisons).", "")
        if df.empty:
            d("No finished run of the main experiment: not enough trials for ANOVA.", "")
            return
        self.data["stats"] = {}
        for metric, title in (("qd", "QD-score"), ("coverage", "coverage [%]")):
            d(f"### {title}", "")
            res = two_way_anova(df, metric)
            stats_json: dict[str, Any] = {"anova": res.rows if res.ok else res.reason}
            if res.ok:
                d(f"Two-way ANOVA ({title} ~ algorithm x behaviour space, type II sums of squares):", "")
                resid = next((r["df"] for r in res.rows if r["source"] == "residual"), float("nan"))
                d.table(["source", "sum of squares", "df", "F", "p"],
                        [[r["source"], f"{r['sum_sq']:.4g}", f"{r['df']:.0f}",
                          (f"F({r['df']:.0f},{resid:.0f}) = {_fmt_f(r['F'])}" if r["source"] != "residual" else "-"),
                          _fmt_p(r["p"]) if r["source"] != "residual" else "-"] for r in res.rows])
            else:
                d(f"Two-way ANOVA: {res.reason}.", "")
            paper_algs = ("map-elites", "cma-es", "random")
            sub = df[df["algorithm"].isin(paper_algs)]
            if res.ok and set(df["algorithm"]) - set(paper_algs) and sub["algorithm"].nunique() >= 2:
                res3 = two_way_anova(sub, metric)
                stats_json["anova_paper_algorithms"] = res3.rows if res3.ok else res3.reason
                inter = next((r for r in res3.rows if r["source"] == "algorithm x space"), None) if res3.ok else None
                resid3 = next((r["df"] for r in res3.rows if r["source"] == "residual"), float("nan")) if res3.ok \
                    else float("nan")
                main = next((r for r in res3.rows if r["source"] == "algorithm"), None) if res3.ok else None
                d("The same ANOVA on the paper's algorithms only (" + ", ".join(paper_algs) + "): "
                  + (f"algorithm F({main['df']:.0f},{resid3:.0f}) = {_fmt_f(main['F'])}, p {_p_relation(main['p'])}; "
                     f"interaction algorithm x space F({inter['df']:.0f},{resid3:.0f}) = {_fmt_f(inter['F'])}, "
                     f"p {_p_relation(inter['p'])}." if inter is not None and main is not None
                     else f"{res3.reason}."), "")
            sme = simple_main_effects(df, metric)
            stats_json["simple_main_effects"] = sme
            d("Simple main effects of the algorithm within each behaviour space (one-way ANOVA):", "")
            d.table(["behaviour space", "algorithms", "trials", "F", "p"],
                    [[SPACE_TITLES.get(r["space"], r["space"]), str(r["k"]), str(r["n"]),
                      (f"F({r['df1']},{r['df2']}) = {_fmt_f(r['F'])}" if not r["reason"] else r["reason"]),
                      _fmt_p(r["p"])] for r in sme])
            pw = pairwise_tests(df, metric, order)
            stats_json["pairwise"] = pw
            n_tests = sum(1 for r in pw if math.isfinite(r["p"]))
            d(f"Pairwise t-tests on the pooled within-cell error of the two-way model, Bonferroni-corrected "
              f"over the {n_tests} tests of {title} (a pair differs when the corrected p < {ALPHA}):", "")
            d.table(["behaviour space", "pair (A vs B)", "mean A - mean B", "t (df)", "p", "p Bonferroni", "differs"],
                    [[SPACE_TITLES.get(r["space"], r["space"]), f"{r['a']} vs {r['b']}", f"{r['diff']:.2f}",
                      (f"{_fmt_f(r['t'])} ({r['df']:.0f})" if not r["reason"] else r["reason"]),
                      _fmt_p(r["p"]), _fmt_p(r["p_bonf"]),
                      ("yes: " + (f"{r['a']} > {r['b']}" if r["diff"] > 0 else f"{r['b']} > {r['a']}"))
                      if r["differs"] else "no"] for r in pw])
            differs = [r for r in pw if r["differs"]]
            if differs:
                d("Pairs that differ: " + "; ".join(
                    f"{SPACE_TITLES.get(r['space'], r['space'])}: "
                    + (f"{r['a']} > {r['b']}" if r["diff"] > 0 else f"{r['b']} > {r['a']}")
                    + f" (p {_p_relation(r['p_bonf'])})" for r in differs) + ".", "")
            else:
                d("No pair differs after the correction.", "")
            # The paper's hypothesis, checked on these runs.
            me_rows = [r for r in pw if "map-elites" in (r["a"], r["b"]) and
                       ({r["a"], r["b"]} & {"cma-es", "random"})]
            if me_rows:
                wins = sum(1 for r in me_rows if (r["diff"] > 0) == (r["a"] == "map-elites"))
                sig = sum(1 for r in me_rows if r["differs"] and (r["diff"] > 0) == (r["a"] == "map-elites"))
                d(f"Hypothesis (MAP-Elites above CMA-ES and random search), {title}: MAP-Elites has the higher mean "
                  f"in {wins} of {len(me_rows)} comparisons, significantly (Bonferroni) in {sig}.", "")
            self.data["stats"][metric] = stats_json

    def section_progress(self) -> None:
        d = self.doc
        d(SECTIONS[2], "")
        if not self.cells:
            d("No finished run of the main experiment.", "")
            return
        groups = {lab: {(a, p): self.cells[(lab, a, p)] for a, p in self.rows if (lab, a, p) in self.cells}
                  for lab in self.labels}
        path, rel = self.fig("progress.png")
        plot_progress(groups, path)
        d("QD-score (top) and coverage (bottom) against evaluations, one column per behaviour space; line = mean "
          "over trials, band = min-max over trials (from each run's progress.csv).", "")
        d(f"![QD-score and coverage over evaluations]({rel})", "")

    def section_archives(self) -> None:
        from sa_qd_master.runs.plots import plot_archive_heatmap

        d = self.doc
        d(SECTIONS[3], "")
        if not self.cells:
            d("No finished run of the main experiment.", "")
            return
        d("One archive per algorithm and behaviour space (the lowest trial number), coloured by the elites' time "
          "to completion [s] (red: the assistance took long or timed out). Colour range 0 to the time limit.", "")
        header = ["algorithm"] + [SPACE_TITLES.get(lab, lab) for lab in self.labels]
        rows = []
        for alg, policy in self.rows:
            row = [_row_title(alg, policy)]
            for label in self.labels:
                r = self.first(label, alg, policy)
                if r is None:
                    row.append("not run")
                    continue
                path, rel = self.fig(f"archive_{label}_{alg}_{policy}.png")
                m = self.metrics[str(r.path)]
                plot_archive_heatmap(r.archive, r.space, path, vmin=0.0, vmax=time_limit(r.config),
                                     title=f"{_row_title(alg, policy)}, {label}, trial-{r.trial}: "
                                           f"coverage {100 * m['coverage']:.1f}%, QD {m['qd_score']:.0f}")
                row.append(f"![{alg} {label}]({rel})")
            rows.append(row)
        d.table(header, rows)

    def section_distortion(self) -> None:
        d = self.doc
        d(SECTIONS[4], "")
        d("Where random search and MAP-Elites put their evaluations: the count of evaluations per archive cell "
          "(from the measures in evaluations.jsonl, lowest trial number). The paper's Fig. \"Distribution of cells "
          "explored\": uniform sampling of the parameters concentrates in a small part of the behaviour space.", "")
        rows = []
        any_fig = False
        for label in self.labels:
            pair = [r for r in (self.first(label, "random"), self.first(label, "map-elites")) if r is not None]
            if not pair:
                continue
            path, rel = self.fig(f"distortion_{label}.png")
            plot_distortion(pair, path)
            any_fig = True
            d(f"**{_space_title(label)}**", "", f"![evaluations per cell, {label}]({rel})", "")
            for r in pair:
                st = distortion_stats(_cell_counts(r))
                rows.append([SPACE_TITLES.get(label, label), _alg(r.config.algorithm), f"trial-{r.trial}",
                             f"{int(st['evaluations'])}", f"{int(st['visited'])} ({100 * st['visited_share']:.2f}%)",
                             f"{int(st['max'])}", f"{int(st['half_cells'])} ({100 * st['half_share']:.2f}%)"])
        if any_fig:
            d.table(["behaviour space", "algorithm", "trial", "evaluations", "cells visited (of all cells)",
                     "most evaluations in one cell", "fewest cells holding half of the evaluations"], rows)
        else:
            d("No finished random-search or MAP-Elites run of the main experiment.", "")

    def section_obstacle(self) -> None:
        from sa_qd_master.runs.plots import plot_archive_heatmap

        d = self.doc
        d(SECTIONS[5], "")
        d(f"**Paper** (one MAP-Elites run of {PAPER_OBSTACLE_BUDGET:,} evaluations per policy): coverage 47% "
          "(HO) vs 69% (timid blending); mean time to completion without collision 6.70 s (HO) vs 7.95 s "
          "(blending); blending collides even for a nearly optimal human, HO almost never.", "")
        if not self.obstacle_runs:
            d("No finished run of the obstacle study.", "")
            return
        groups: dict[tuple[str, str], list[Run]] = {}
        for r in sorted(self.obstacle_runs, key=lambda r: (r.trial, str(r.path))):
            groups.setdefault((r.config.policy, r.config.algorithm), []).append(r)
        budgets = sorted({r.config.evaluations for r in self.obstacle_runs})
        d(f"Budget: {', '.join(f'{b:,}' for b in budgets)} evaluations per run"
          + ("" if budgets == [PAPER_OBSTACLE_BUDGET] else
             f" (**the paper used {PAPER_OBSTACLE_BUDGET:,}: not directly comparable**)") + ". Values are means "
          "over the runs of a policy; elites are split by the collision measure.", "")
        rows = []
        self.data["obstacle"] = []
        for (policy, alg), rs in sorted(groups.items()):
            stats = [obstacle_stats(r) for r in rs]
            mean = {k: float(np.nanmean([s[k] for s in stats])) for k in stats[0]}
            paper = PAPER_OBSTACLE.get(policy)
            rows.append([policy, _alg(alg), str(len(rs)), f"{100 * mean['coverage']:.2f}%", f"{mean['elites']:.0f}",
                         f"{100 * mean['collision_share']:.1f}%", _fmt_f(mean["mean_time_free"]) + " s",
                         f"{mean['timeouts_free']:.0f}", f"{mean['collisions_low_variation']:.0f}",
                         f"{paper['coverage']:.0f}% / {paper['mean_time']:.2f} s" if paper else "not in the paper"])
            self.data["obstacle"].append({"policy": policy, "algorithm": alg, "runs": [str(r.path) for r in rs],
                                          "stats": stats})
        d.table(["policy", "algorithm", "runs", "coverage", "elites", "colliding elites",
                 "mean time to completion, no-collision elites", "no-collision elites at the time limit",
                 f"colliding elites with human variation <= {LOW_VARIATION_M} m",
                 "paper: coverage / mean time without collision"], rows)
        for (policy, alg), rs in sorted(groups.items()):
            r = rs[0]
            path, rel = self.fig(f"obstacle_{policy}_{alg}.png")
            plot_archive_heatmap(r.archive, r.space, path, vmin=0.0, vmax=time_limit(r.config),
                                 title=f"{policy} ({_alg(alg)}, trial-{r.trial}): collision = False | True")
            d(f"**{policy}**, trial-{r.trial}: archive split by collision (left: no collision, right: collision).",
              "", f"![obstacle archive {policy}]({rel})", "")

    def section_timeouts(self) -> None:
        from sa_qd_worker.sim.episode import OUTCOMES

        d = self.doc
        d(SECTIONS[6], "")
        d("The paper checks that timeouts come from the assistance algorithm and are not simulation artefacts. "
          "Here the elites at the time limit of each MAP-Elites archive (lowest trial number; at most "
          f"{self.classify_max} per archive, evenly spread over their evaluation ids) are re-run in-process and "
          "classed by the episode's outcome: `timeout-wrong-goal` (belief ends on another goal), "
          "`timeout-deadlock` (the assistance cancels a user who still pushes), `timeout-stall` (the simulated "
          "user stopped commanding: an artefact of the user model), `timeout` (still moving).", "")
        if not self.do_replays:
            d("Re-runs disabled (--no-replays).", "")
            return
        targets = [r for r in (self.first(label, "map-elites") for label in self.labels) if r is not None]
        first_obstacle: dict[str, Run] = {}
        for r in sorted(self.obstacle_runs, key=lambda r: (r.config.policy, r.trial, str(r.path))):
            if r.config.algorithm == "map-elites":
                first_obstacle.setdefault(r.config.policy, r)
        targets += list(first_obstacle.values())
        if not targets:
            d("No finished MAP-Elites run.", "")
            return
        rows = []
        self.data["timeouts"] = []
        for r in targets:
            el = r.elites()
            limit = time_limit(r.config)
            at_limit = el[el["objective"] >= limit - 1e-9]
            if r.config.space == "obstacle":
                at_limit = at_limit[at_limit["collision"] < 0.5]
            ids = at_limit["eval_id"].to_numpy(int)
            if len(ids) > self.classify_max:
                ids = ids[np.unique(np.linspace(0, len(ids) - 1, self.classify_max).round().astype(int))]
            counts = dict.fromkeys(OUTCOMES, 0)
            match = 0
            for i in ids:
                rep = self.replayer(r, int(i))
                counts[rep.result.outcome] = counts.get(rep.result.outcome, 0) + 1
                match += bool(rep.matches_log)
            rows.append([r.name, f"{len(at_limit)} of {len(el)}", str(len(ids)),
                         *[str(counts[o]) for o in OUTCOMES], f"{match} of {len(ids)}"])
            self.data["timeouts"].append({"run": str(r.path), "at_limit": len(at_limit), "rerun": len(ids),
                                          "outcomes": counts, "matches_log": match})
        d.table(["archive", "elites at the time limit" + " (no collision, obstacle)", "re-run", *OUTCOMES,
                 "re-run time = logged time"], rows)

    # --- replays -----------------------------------------------------------------------

    def _candidates(self, runs: Sequence[Run], select) -> list[tuple[float, Run, int]]:
        out = []
        for r in runs:
            el = r.elites()
            for _, row in el.iterrows():
                key = select(r, row)
                if key is not None:
                    out.append((key, r, int(row["eval_id"])))
        out.sort(key=lambda t: (t[0], str(t[1].path), t[2]))
        return out

    def _tiers(self, runs: Sequence[Run]) -> list[tuple[str, list[Run]]]:
        me = [r for r in runs if r.config.algorithm == "map-elites"]
        other = [r for r in runs if r.config.algorithm != "map-elites"]
        return [(t, rs) for t, rs in (("MAP-Elites archives", me), ("archives of the other algorithms", other)) if rs]

    def _replay_block(self, tag: str, title: str, rule: str, runs: Sequence[Run], select, accept,
                      extra=None) -> None:
        d = self.doc
        d(f"### {title}", "", f"Rule: {rule}", "")
        tried = 0
        seen: dict[str, int] = {}
        for tier, rs in self._tiers(runs):
            for _, run, eval_id in self._candidates(rs, select):
                if tried >= MAX_REPLAY_TRIES:
                    break
                tried += 1
                rep = self.replayer(run, eval_id)
                if not accept(rep):
                    seen[rep.result.outcome] = seen.get(rep.result.outcome, 0) + 1
                    continue
                self._describe(tag, rep, f"picked from the {tier}, after {tried} re-run(s)")
                if extra is not None:
                    extra(rep)
                self.data.setdefault("replays", {})[tag] = {"run": str(run.path), "eval_id": eval_id,
                                                             "outcome": rep.result.outcome,
                                                             "assessment": rep.result.assessment}
                return
        tally = ", ".join(f"{k} {v}" for k, v in sorted(seen.items())) or "none"
        d(f"No elite qualifies (searched {len(runs)} finished run(s); {tried} candidate(s) re-run, their "
          f"outcomes: {tally}).", "")
        self.data.setdefault("replays", {})[tag] = None

    def _describe(self, tag: str, rep: Replay, how: str) -> None:
        d = self.doc
        r, res = rep.run, rep.result
        rec = r.records()[rep.eval_id]
        path, rel = self.fig(f"replay_{tag}.png")
        title = (f"{tag}: {r.name}, eval {rep.eval_id}, {rep.policy}: {res.outcome}, {res.assessment:.2f} s")
        _plot_replay(rep, path, title)
        meas = {**rec.get("measures", {}), **rec.get("other_measures", {})}
        mtext = ", ".join(f"{k} {v:.4g}" for k, v in sorted(meas.items()))
        match = ("re-run time equals the logged time" if rep.matches_log
                 else f"re-run time differs from the logged {rep.logged:.2f} s")
        d(f"Evaluation id **{rep.eval_id}** of `{_shown(r.path)}` ({how}); "
          f"logged time {float(rec['assessment']):.2f} s, "
          f"re-run ({rep.policy}, {r.config.sim}, {res.rate_hz:g} Hz): **{res.outcome}** after "
          f"{res.assessment:.2f} s, final belief [{', '.join(f'{b:.3f}' for b in res.final_belief)}] "
          f"(human's goal g{rep.scenario.human_goal}); {match}.", "")
        d(f"Scenario: goals {[list(map(lambda v: round(v, 4), g)) for g in rep.scenario.goals]}, disturbances "
          f"{[round(v, 4) for v in rep.scenario.disturbances]}"
          + (f", obstacle x {rep.scenario.obstacle.x:.4f} y {rep.scenario.obstacle.y:.4f} r "
             f"{rep.scenario.obstacle.radius:.3f}" if rep.scenario.obstacle else "") + f"; measures: {mtext}.", "")
        d(f"![replay {tag}]({rel})", "")

    def _variant(self, tag: str, rep: Replay, text: str, *, policy: str | None = None, scenario: Any = None) -> None:
        d = self.doc
        v = self.replayer(rep.run, rep.eval_id, policy=policy, scenario=scenario)
        path, rel = self.fig(f"replay_{tag}.png")
        _plot_replay(v, path, f"{tag}: eval {rep.eval_id} {text}, {v.policy}: {v.result.outcome}, "
                              f"{v.result.assessment:.2f} s")
        d(f"Same elite, {text} ({v.policy}): **{v.result.outcome}** after {v.result.assessment:.2f} s, final belief "
          f"[{', '.join(f'{b:.3f}' for b in v.result.final_belief)}].", "", f"![replay {tag}]({rel})", "")
        self.data.setdefault("replays", {})[tag] = {"outcome": v.result.outcome, "assessment": v.result.assessment}

    def section_replays(self) -> None:
        d = self.doc
        d(SECTIONS[7], "")
        d("Elites picked from the archives by the rules below (not by hand), re-run in-process with "
          "`run_episode(trace=True)` under the run's policy, simulation mode and control rate, and drawn with "
          "`plot_episode` (left: top view with the human's waypoints and the end-effector path; right: the belief "
          f"over time). Each rule re-runs at most {MAX_REPLAY_TRIES} candidates.", "")
        if not self.do_replays:
            d("Re-runs disabled (--no-replays).", "")
            return
        ho = [r for r in self.table_runs if r.config.policy == "ho"]

        def at_limit(r: Run, row: Any) -> bool:
            return float(row["objective"]) >= time_limit(r.config) - 1e-9

        def noisy_key(r: Run, row: Any) -> float | None:
            return -r.measure_of(int(row["eval_id"]), "human_variation") if at_limit(r, row) else None

        def optimal_human(rep: Replay) -> None:
            from dataclasses import replace as dc_replace

            scen = dc_replace(rep.scenario, disturbances=(0.0,) * len(rep.scenario.disturbances))
            self._variant("a-optimal-human", rep, "with all disturbances set to 0 (an optimal human)",
                          scenario=scen)

        self._replay_block(
            "a-noisy-human", "(a) The noisy-human failure",
            "among the elites of the finished `ho` runs of the main experiment (MAP-Elites archives first, then the "
            "others) whose time to completion is the time limit (10 s), in decreasing order of human_variation, the "
            "first whose re-run ends with the belief on a goal other than the human's (outcome timeout-wrong-goal). "
            "The paper's Fig. 'elites' (left); the same scenario with an optimal human follows (center).",
            ho, noisy_key, lambda rep: rep.result.outcome == "timeout-wrong-goal", extra=optimal_human)

        def column_key(r: Run, row: Any) -> float | None:
            if not at_limit(r, row):
                return None
            hv = r.measure_of(int(row["eval_id"]), "human_variation")
            if not hv <= LOW_VARIATION_M:
                return None
            from sa_qd_assist.core.scenario import Scenario

            scen = Scenario.from_dict(r.records()[int(row["eval_id"])]["scenario"])
            return hv if between_goal(scen) is not None else None

        def column_accept(rep: Replay) -> bool:
            g = between_goal(rep.scenario)
            return (rep.result.outcome == "timeout-wrong-goal" and g is not None
                    and int(np.argmax(rep.result.final_belief)) == g)

        self._replay_block(
            "b-column", "(b) The column-formation failure",
            f"among the 10 s elites of the finished `ho` runs (MAP-Elites first) with human_variation <= "
            f"{LOW_VARIATION_M} m and another goal between the start and the human's goal (its projection on the "
            f"start-to-human-goal segment inside it, within {COLUMN_OFFSET_M} m of the segment), in increasing "
            "order of human_variation, the first whose re-run ends with the belief on that in-between goal. The "
            "paper's Fig. 'elites' (right).",
            [r for r in ho if r.config.goals and r.config.goals >= 2], column_key, column_accept)

        blend = [r for r in self.obstacle_runs if r.config.policy in ("blend-timid", "blend-timid-direct")]

        def collision_key(r: Run, row: Any) -> float | None:
            if float(row["collision"]) < 0.5:
                return None
            return r.measure_of(int(row["eval_id"]), "human_variation")

        self._replay_block(
            "c-blend-collision", "(c) A blending collision",
            "among the colliding elites (collision = 1) of the finished `blend-timid` and "
            "`blend-timid-direct` obstacle runs (MAP-Elites first), in increasing order of human_variation "
            "(the most nearly optimal human first), the first whose re-run collides. The paper's Fig. "
            "'obstacle examples'; hindsight optimisation on the same scenario follows.",
            blend, collision_key, lambda rep: rep.result.outcome == "collision",
            extra=lambda rep: self._variant("c-same-with-ho", rep, "with hindsight optimisation", policy="ho"))

    def section_provenance(self) -> None:
        d = self.doc
        d(SECTIONS[8], "")
        d("Every run directory found (`finished` ones are used; others are left out).", "")
        rows = []
        for r in self.all_runs:
            c = r.config
            rows.append([f"`{_shown(r.path)}`", c.space, str(c.goals), c.algorithm, c.policy, str(c.seed),
                         f"{r.status.recorded}/{c.evaluations}",
                         "finished" if r.finished else f"{r.status.state} {r.status.detail}".strip()])
        d.table(["run directory", "space", "goals", "algorithm", "policy", "seed", "evaluations", "state"], rows)
        for n in self.notes:
            d(f"- {n}")
        if self.notes:
            d("")
        d(f"In-process re-runs made for this report: {self.replayer.count}.", "")

    def build(self) -> Path:
        self.header()
        self.section_table()
        self.section_stats()
        self.section_progress()
        self.section_archives()
        self.section_distortion()
        self.section_obstacle()
        self.section_timeouts()
        self.section_replays()
        self.section_provenance()
        path = self.out / "report.md"
        path.write_text(self.doc.text())
        (self.out / "report.json").write_text(json.dumps(self.data, indent=1, default=_json_default))
        return path


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def obstacle_stats(run: Run) -> dict[str, float]:
    """Coverage, elites, share of colliding elites, mean time of the no-collision elites [s],
    no-collision elites at the time limit, colliding elites with low human variation."""
    from sa_qd_master.search.archive import coverage

    el = run.elites()
    limit = time_limit(run.config)
    coll = el["collision"] >= 0.5
    free = el[~coll]
    low = el[coll & (el["human_variation"] <= LOW_VARIATION_M)]
    return {"coverage": coverage(run.archive), "elites": float(len(el)),
            "collision_share": float(coll.mean()) if len(el) else float("nan"),
            "collision_elites": float(coll.sum()),
            "mean_time_free": float(free["objective"].mean()) if len(free) else float("nan"),
            "timeouts_free": float((free["objective"] >= limit - 1e-9).sum()),
            "collisions_low_variation": float(len(low))}


def build_report(dirs: Sequence[str | Path], out: str | Path, *, replays: bool = True,
                 classify_max: int = 40) -> Path:
    """Write ``<out>/report.md`` (+ ``figures/*.png``, ``report.json``) from the run
    directories under ``dirs``; returns the report's path.

    Args:
        dirs: Experiment or run directories.
        out: Output directory (created).
        replays: Re-run elites (sections 7 and 8); False skips them (faster).
        classify_max: Most elites re-run per archive in section 7.
    """
    runs, notes = discover(dirs)
    builder = _Builder(runs, notes, Path(out), replays=replays, classify_max=classify_max)
    return builder.build()
