"""Section: surrogate-assisted search beside the lab's numbers, at their checkpoints.

Per behaviour space: coverage and QD-score at 1,000 / 2,000 / 5,000 / 10,000 real
evaluations (mean over trials, from each run's ``progress.csv``), coverage as a share of
the cells any scenario can reach (:mod:`sa_qd_master.search.reachable_cells`, where the
space's measures are all functions of the parameters), the wall time per trial, and, for
BC1 & BC2 with 2 goals, the lab's published means (marked "lab").
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from sa_qd_master.report.context import ReportContext
from sa_qd_master.report.figures import plot_against_lab
from sa_qd_master.report.paper import FOLLOWUP_CHECKPOINTS, FOLLOWUP_SPACE, SPACE_TITLES, row_title

__all__ = ["CHECKPOINTS", "section_surrogate"]

#: Real-evaluation counts the lab reports.
CHECKPOINTS = (1000, 2000, 5000, 10000)


@cache
def _reachable(space_key: tuple) -> float | None:
    from sa_qd_master.search.reachable_cells import reachable_share
    from sa_qd_master.search.spaces import make_space

    name, goals, ranges, bins = space_key
    return reachable_share(make_space(name, goals=goals, ranges=dict(ranges), bins=dict(bins)))


def _study_reachable(space) -> float | None:
    """The reachable share of a study's space (None where it needs episodes, or is not computable)."""
    from sa_qd_master.search.reachable_cells import reachable_share

    try:
        return reachable_share(space)
    except (ValueError, KeyError, TypeError):
        return None


def _space_key(run) -> tuple:
    sp = run.space
    return (sp.name, sp.n_goals, tuple((m.name, (m.low, m.high)) for m in sp.measures),
            tuple((m.name, m.bins) for m in sp.measures))


def _at(run, n: int) -> tuple[float, float] | None:
    prog = run.progress()
    if not len(prog) or int(prog["evaluations"].max()) < n:
        return None
    row = prog[prog["evaluations"] <= n].iloc[-1]
    return 100.0 * float(row["coverage"]), float(row["qd_score"])


def _first_reaching(run, coverage: float) -> int | None:
    """The first evaluation count at which ``run``'s coverage reached ``coverage`` (or None)."""
    prog = run.progress()
    hit = prog[prog["coverage"] >= coverage - 1e-12]
    return int(hit["evaluations"].iloc[0]) if len(hit) else None


def _wall(run) -> float:
    prog = run.progress()
    return float(prog["elapsed_s"].iloc[-1]) if "elapsed_s" in prog and len(prog) else math.nan


def section_surrogate(ctx: ReportContext) -> None:
    d = ctx.doc
    if not ctx.cells:
        d("No finished run of the main experiment.", "")
        return
    d("Coverage [%] / QD-score [s] at the lab's checkpoints of real evaluations (mean over trials), the "
      "final coverage as a share of the cells any scenario can reach (computed from the parameter box, no "
      "episodes; \"-\" where a measure needs an episode), and the wall time per trial (mean, this machine). "
      "Rows marked **lab** are the surrogate-assisted search paper's published means (Bhatt et al., CoRL "
      "2023, per-run data of icaros-usc/dsas), on the same 25 x 100 grid but with the lab's goal region "
      "and start; their wall times were not measured on this machine.", "")
    out = []
    for label in ctx.labels:
        keys = [(a, p) for a, p in ctx.rows if (label, a, p) in ctx.cells]
        if not keys:
            continue
        first = ctx.cells[(label, *keys[0])][0]
        share = _reachable(_space_key(first)) if first.config.study_spec is None else _study_reachable(first.space)
        d(f"**{SPACE_TITLES.get(label, label)}** (`{label}`); reachable cells: "
          + (f"{100 * share:.1f}%" if share is not None else "not computable without episodes") + ".", "")
        finals = {k: float(np.mean([ctx.metrics[str(r.path)]["coverage"] for r in ctx.cells[(label, *k)]]))
                  for k in keys}
        baselines = {k: v for k, v in finals.items() if k[0] != "surrogate"}
        best_key = max(baselines, key=baselines.get) if baselines else None
        target = baselines[best_key] if best_key else None
        if best_key:
            d(f"Best final coverage of the other algorithms here: {row_title(*best_key)}, {100 * target:.1f}%; "
              "the column \"to reach it\" gives the real evaluations each algorithm needed to first reach "
              "that coverage (mean over the trials that did).", "")
        rows = []
        for alg, policy in keys:
            rs = ctx.cells[(label, alg, policy)]
            row = [row_title(alg, policy), str(len(rs))]
            entry = {"space": label, "algorithm": alg, "policy": policy, "trials": len(rs), "at": {}}
            for n in CHECKPOINTS:
                vals = [v for v in (_at(r, n) for r in rs) if v is not None]
                if vals:
                    cov, qd = float(np.mean([v[0] for v in vals])), float(np.mean([v[1] for v in vals]))
                    row.append(f"{cov:.1f}% / {qd:,.0f}" + ("" if len(vals) == len(rs) else f" (n={len(vals)})"))
                    entry["at"][str(n)] = {"coverage": cov, "qd_score": qd, "trials": len(vals)}
                else:
                    row.append("-")
            final = finals[(alg, policy)]
            row.append(f"{100 * final / share:.1f}%" if share else "-")
            reach = [n for n in (_first_reaching(r, target) for r in rs) if n is not None] if target else []
            row.append(f"{np.mean(reach):,.0f} ({len(reach)} of {len(rs)})" if reach else "never")
            entry["evaluations_to_best_baseline"] = reach
            walls = [w for w in (_wall(r) for r in rs) if math.isfinite(w)]
            row.append(f"{np.mean(walls) / 60:.1f} min" if walls else "-")
            entry.update(reachable_share=share, wall_time_s=walls)
            rows.append(row)
            out.append(entry)
        if label == FOLLOWUP_SPACE:
            for name, (n_runs, points) in FOLLOWUP_CHECKPOINTS.items():
                rows.append([f"**lab**: {name}", str(n_runs)]
                            + [f"{points[n][0]:.1f}% / {points[n][1]:,.0f}" for n in CHECKPOINTS] + ["-", "-", "-"])
        d.table(["algorithm", "trials"] + [f"at {n:,}" for n in CHECKPOINTS]
                + ["final coverage of reachable cells", "to reach it", "wall time per trial"], rows)
        path, rel = ctx.fig(f"lab_{label}.png")
        plot_against_lab({k: ctx.cells[(label, *k)] for k in keys},
                         FOLLOWUP_CHECKPOINTS if label == FOLLOWUP_SPACE else {}, path,
                         title=f"{SPACE_TITLES.get(label, label)}: coverage and QD-score over real evaluations",
                         ceiling=share)
        d(f"![coverage and QD-score over real evaluations, {label}]({rel})", "")
    ctx.data["against_lab"] = out
