"""Sections of the main experiment (coverage and QD-score, progress, archives, distortion),
the report's header and its provenance section.

Each ``section_*`` appends the body of one section (after its heading) to ``ctx.doc``.
"""

from __future__ import annotations

import math

import numpy as np

from sa_qd_master.report.context import ReportContext
from sa_qd_master.report.discovery import time_limit
from sa_qd_master.report.document import format_cell, shown
from sa_qd_master.report.figures import plot_distortion, plot_progress
from sa_qd_master.report.paper import (
    FOLLOWUP_TABLE,
    PAPER_BUDGET,
    PAPER_TABLE,
    SPACE_TITLES,
    alg_title,
    row_title,
    space_title,
)
from sa_qd_master.report.statistics import cell_counts, distortion_stats
from sa_qd_master.runs.provenance import read_provenance

__all__ = [
    "section_archives",
    "section_distortion",
    "section_header",
    "section_progress",
    "section_provenance",
    "section_table",
]


def section_header(ctx: ReportContext) -> None:
    d = ctx.doc
    d("# sa-qd experiment report", "")
    d("Reproduction of Fontaine & Nikolaidis, *A Quality Diversity Approach to Automatically Generating "
      "Human-Robot Interaction Scenarios in Shared Autonomy*. Every number below is computed from the run "
      "directories listed in the provenance section; numbers marked **paper** are the published ones, "
      "copied for comparison.", "")
    n_unf = len(ctx.all_runs) - len(ctx.runs)
    d(f"Run directories found: {len(ctx.all_runs)}; finished: {len(ctx.runs)} "
      f"({len(ctx.table_runs)} of the main experiment, {len(ctx.obstacle_runs)} of the obstacle study); "
      f"unfinished (left out): {n_unf}.", "")
    settings = sorted({(r.config.policy, r.config.sim, r.config.rate_hz) for r in ctx.runs},
                      key=lambda s: (s[0], s[1], s[2] or 0))
    if settings:
        from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ

        d("Simulation settings of the finished runs: " + "; ".join(
            f"policy {p}, {s} arm, {rate or DEFAULT_RATE_HZ:g} Hz control" for p, s, rate in settings) + ".", "")


def section_table(ctx: ReportContext) -> None:
    d = ctx.doc
    if not ctx.cells:
        d("No finished run of the main experiment.", "")
        return
    budgets = sorted({int(r.config.evaluations) for r in ctx.table_runs})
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
    for label in ctx.labels:
        header += [f"{SPACE_TITLES.get(label, label)}: this reproduction", "paper"]
    rows = []
    cells_json = []
    for alg, policy in ctx.rows:
        row = [row_title(alg, policy)]
        for label in ctx.labels:
            rs = ctx.cells.get((label, alg, policy), [])
            if rs:
                ms = [ctx.metrics[str(r.path)] for r in rs]
                cell = format_cell([m["coverage"] for m in ms], [m["qd_score"] for m in ms])
                if mixed:
                    cell += f" [{'/'.join(sorted({str(r.config.evaluations) for r in rs}))} evals]"
                cells_json.append({"space": label, "algorithm": alg, "policy": policy, "trials": len(rs),
                                   "coverage": [m["coverage"] for m in ms],
                                   "qd_score": [m["qd_score"] for m in ms],
                                   "run_dirs": [shown(r.path) for r in rs]})
            else:
                cell = "not run"
            paper = PAPER_TABLE.get((alg, label)) if policy == "ho" else None
            row += [cell, f"{paper[0]:.1f}% / {paper[1]:.0f}" if paper else "not in the paper"]
        rows.append(row)
    d.table(header, rows)
    ctx.data["table"] = cells_json
    fu = [f"{alg_title(a)} {c:.1f}% / {q:.0f}" for (a, lab), (c, q) in FOLLOWUP_TABLE.items()]
    d("**Paper** (follow-up, surrogate-assisted search, BC1 & BC2 with 2 goals, same grid): " + "; ".join(fu)
      + ".", "")
    # Elite quality.
    d("Elite quality: mean time to completion of the elites [s] / share of elites at the time limit "
      "(timeouts), mean over trials.", "")
    header = ["algorithm"] + [SPACE_TITLES.get(lab, lab) for lab in ctx.labels]
    rows = []
    for alg, policy in ctx.rows:
        row = [row_title(alg, policy)]
        for label in ctx.labels:
            rs = ctx.cells.get((label, alg, policy), [])
            if rs:
                ms = [ctx.metrics[str(r.path)] for r in rs]
                mt = np.nanmean([m["mean_elite_time"] for m in ms])
                ts = np.nanmean([m["timeout_share"] for m in ms])
                row.append(f"{mt:.2f} s / {100 * ts:.1f}%")
            else:
                row.append("not run")
        rows.append(row)
    d.table(header, rows)


def section_progress(ctx: ReportContext) -> None:
    d = ctx.doc
    if not ctx.cells:
        d("No finished run of the main experiment.", "")
        return
    groups = {lab: {(a, p): ctx.cells[(lab, a, p)] for a, p in ctx.rows if (lab, a, p) in ctx.cells}
              for lab in ctx.labels}
    path, rel = ctx.fig("progress.png")
    plot_progress(groups, path)
    d("QD-score (top) and coverage (bottom) against evaluations, one column per behaviour space; line = mean "
      "over trials, band = min-max over trials (from each run's progress.csv).", "")
    d(f"![QD-score and coverage over evaluations]({rel})", "")


def section_archives(ctx: ReportContext) -> None:
    from sa_qd_master.runs.plots import plot_archive_heatmap

    d = ctx.doc
    if not ctx.cells:
        d("No finished run of the main experiment.", "")
        return
    d("One archive per algorithm and behaviour space (the lowest trial number), coloured by the elites' time "
      "to completion [s] (red: the assistance took long or timed out). Colour range 0 to the time limit.", "")
    header = ["algorithm"] + [SPACE_TITLES.get(lab, lab) for lab in ctx.labels]
    rows = []
    for alg, policy in ctx.rows:
        row = [row_title(alg, policy)]
        for label in ctx.labels:
            r = ctx.first(label, alg, policy)
            if r is None:
                row.append("not run")
                continue
            path, rel = ctx.fig(f"archive_{label}_{alg}_{policy}.png")
            m = ctx.metrics[str(r.path)]
            plot_archive_heatmap(r.archive, r.space, path, vmin=0.0, vmax=time_limit(r.config),
                                 title=f"{row_title(alg, policy)}, {label}, trial-{r.trial}: "
                                       f"coverage {100 * m['coverage']:.1f}%, QD {m['qd_score']:.0f}")
            row.append(f"![{alg} {label}]({rel})")
        rows.append(row)
    d.table(header, rows)


def section_distortion(ctx: ReportContext) -> None:
    d = ctx.doc
    d("Where random search and MAP-Elites put their evaluations: the count of evaluations per archive cell "
      "(from the measures in evaluations.jsonl, lowest trial number). The paper's Fig. \"Distribution of cells "
      "explored\": uniform sampling of the parameters concentrates in a small part of the behaviour space.", "")
    rows = []
    any_fig = False
    for label in ctx.labels:
        pair = [r for r in (ctx.first(label, "random"), ctx.first(label, "map-elites")) if r is not None]
        if not pair:
            continue
        path, rel = ctx.fig(f"distortion_{label}.png")
        plot_distortion(pair, path)
        any_fig = True
        d(f"**{space_title(label)}**", "", f"![evaluations per cell, {label}]({rel})", "")
        for r in pair:
            st = distortion_stats(cell_counts(r))
            rows.append([SPACE_TITLES.get(label, label), alg_title(r.config.algorithm), f"trial-{r.trial}",
                         f"{int(st['evaluations'])}", f"{int(st['visited'])} ({100 * st['visited_share']:.2f}%)",
                         f"{int(st['max'])}", f"{int(st['half_cells'])} ({100 * st['half_share']:.2f}%)"])
    if any_fig:
        d.table(["behaviour space", "algorithm", "trial", "evaluations", "cells visited (of all cells)",
                 "most evaluations in one cell", "fewest cells holding half of the evaluations"], rows)
    else:
        d("No finished random-search or MAP-Elites run of the main experiment.", "")


def _code(sessions: list[dict]) -> str:
    """``abc1234`` / ``abc1234+dirty`` per session (" > " between them); "not recorded" for
    runs made before ``provenance.json`` existed."""
    if not sessions:
        return "not recorded"
    parts = []
    for s in sessions:
        commit = s.get("commit")
        tag = str(commit)[:7] if isinstance(commit, str) else f"sa-qd {(s.get('libraries') or {}).get('sa-qd')}"
        parts.append(tag + ("+dirty" if s.get("dirty") else ""))
    return " > ".join(dict.fromkeys(parts))


def section_provenance(ctx: ReportContext) -> None:
    d = ctx.doc
    d("Every run directory found (`finished` ones are used; others are left out). Code: the git commit "
      "each session ran (`+dirty`: with uncommitted changes). Wall time: "
      "the search's elapsed time at its last evaluation (`progress.csv`, summed over the sessions "
      "of a resumed run), with the evaluations per second it implies.", "")
    rows = []
    walls: list[tuple[float, int]] = []
    libraries: set[tuple[tuple[str, str], ...]] = set()
    for r in ctx.all_runs:
        c = r.config
        prog = r.progress()
        wall = float(prog["elapsed_s"].iloc[-1]) if "elapsed_s" in prog and len(prog) else float("nan")
        n = int(prog["evaluations"].iloc[-1]) if len(prog) else 0
        if r.finished and math.isfinite(wall) and wall > 0:
            walls.append((wall, n))
        sessions = read_provenance(r.path)
        for s in sessions:
            libraries.add(tuple(sorted((str(k), str(v)) for k, v in (s.get("libraries") or {}).items())))
        rows.append([f"`{shown(r.path)}`", c.space, str(c.goals), c.algorithm, c.policy, str(c.seed),
                     f"{r.status.recorded}/{c.evaluations}",
                     f"{wall:.0f} s" if math.isfinite(wall) else "-",
                     f"{n / wall:.1f}" if math.isfinite(wall) and wall > 0 else "-",
                     _code(sessions),
                     "finished" if r.finished else f"{r.status.state} {r.status.detail}".strip()])
    d.table(["run directory", "space", "goals", "algorithm", "policy", "seed", "evaluations", "wall time",
             "evaluations/s", "code (commit per session)", "state"], rows)
    if libraries:
        d("Library versions recorded by the runs' sessions (`provenance.json`): " + "; ".join(
            ", ".join(f"{k} {v}" for k, v in libs) for libs in sorted(libraries)) + ".", "")
    if walls:
        total_s = sum(w for w, _ in walls)
        total_n = sum(n for _, n in walls)
        d(f"Finished runs: {len(walls)}, {total_n:,} evaluations in {total_s / 3600:.2f} h of summed wall "
          f"time ({total_n / total_s:.1f} evaluations/s per run on average).", "")
        ctx.data["wall_time"] = {"runs": len(walls), "evaluations": total_n, "seconds": total_s}
    for n in ctx.notes:
        d(f"- {n}")
    if ctx.notes:
        d("")
    d(f"In-process re-runs made for this report: {ctx.replayer.count}.", "")


