"""Statistics of finished runs: two-way ANOVA, simple main effects, pairwise tests, the
behaviour-space distortion and the obstacle study's elite counts.

The ANOVA functions take one row per trial: columns ``algorithm``, ``space`` and the metric.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from sa_qd_master.report.discovery import Run, time_limit

__all__ = [
    "ALPHA",
    "LOW_VARIATION_M",
    "AnovaResult",
    "cell_counts",
    "distortion_stats",
    "obstacle_stats",
    "pairwise_tests",
    "simple_main_effects",
    "two_way_anova",
]

#: Significance level of the pairwise tests (Bonferroni-corrected).
ALPHA = 0.05
#: "Low human variation" [m] (range 0..0.112).
LOW_VARIATION_M = 0.02


@dataclass
class AnovaResult:
    """A two-way ANOVA table (``rows``: source, sum_sq, df, F, p), or why there is none."""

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


def cell_counts(run: Run) -> np.ndarray:
    """(dims...) evaluations per archive cell, from the log's measures (or the summary's counts)."""
    return run.cell_counts().reshape(run.space.dims)


def distortion_stats(counts: np.ndarray) -> dict[str, float]:
    """Cells visited, the most evaluations in one cell, and the share of cells that hold
    half of the evaluations (the smallest such set)."""
    flat = np.sort(counts.ravel())[::-1]
    total = int(flat.sum())
    half = int(np.searchsorted(np.cumsum(flat), total / 2.0) + 1) if total else 0
    return {"evaluations": float(total), "visited": float(np.count_nonzero(flat)),
            "visited_share": float(np.count_nonzero(flat) / flat.size), "max": float(flat[0]) if total else 0.0,
            "half_cells": float(half), "half_share": float(half / flat.size)}


def obstacle_stats(run: Run) -> dict[str, float]:
    """Coverage (of all 10 x 100 x 2 = 2,000 cells, which the paper's 47 % / 69 % are: HO,
    which never collides, can fill at most half; and of each collision layer's 1,000 cells),
    elites, share of colliding elites, mean time of
    the no-collision elites [s], no-collision elites at the time limit, colliding elites with
    low human variation."""
    from sa_qd_master.search.archive import coverage

    el = run.elites()
    limit = time_limit(run.config)
    coll = el["collision"] >= 0.5
    free = el[~coll]
    low = el[coll & (el["human_variation"] <= LOW_VARIATION_M)]
    layer_cells = run.space.cells / 2  # the collision axis has two bins
    return {"coverage": coverage(run.archive), "elites": float(len(el)),
            "coverage_free_layer": float(len(free)) / layer_cells,
            "coverage_collision_layer": float(coll.sum()) / layer_cells,
            "collision_share": float(coll.mean()) if len(el) else float("nan"),
            "collision_elites": float(coll.sum()),
            "mean_time_free": float(free["objective"].mean()) if len(free) else float("nan"),
            "timeouts_free": float((free["objective"] >= limit - 1e-9).sum()),
            "collisions_low_variation": float(len(low))}
