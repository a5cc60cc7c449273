"""Section 6, the obstacle study: hindsight optimisation vs blending."""

from __future__ import annotations

import numpy as np

from sa_qd_master.report.context import ReportContext
from sa_qd_master.report.discovery import Run, time_limit
from sa_qd_master.report.document import fmt_f, shown
from sa_qd_master.report.paper import PAPER_OBSTACLE, PAPER_OBSTACLE_BUDGET, alg_title
from sa_qd_master.report.statistics import LOW_VARIATION_M, obstacle_stats

__all__ = ["section_obstacle"]


def section_obstacle(ctx: ReportContext) -> None:
    from sa_qd_master.runs.plots import plot_archive_heatmap

    d = ctx.doc
    d(f"**Paper** (one MAP-Elites run of {PAPER_OBSTACLE_BUDGET:,} evaluations per policy): coverage 47% "
      "(HO) vs 69% (timid blending); mean time to completion without collision 6.70 s (HO) vs 7.95 s "
      "(blending); blending collides even for a nearly optimal human, HO almost never.", "")
    if not ctx.obstacle_runs:
        d("No finished run of the obstacle study.", "")
        return
    groups: dict[tuple[str, str], list[Run]] = {}
    for r in sorted(ctx.obstacle_runs, key=lambda r: (r.trial, str(r.path))):
        groups.setdefault((r.config.policy, r.config.algorithm), []).append(r)
    budgets = sorted({r.config.evaluations for r in ctx.obstacle_runs})
    d(f"Budget: {', '.join(f'{b:,}' for b in budgets)} evaluations per run"
      + ("" if budgets == [PAPER_OBSTACLE_BUDGET] else
         f" (**the paper used {PAPER_OBSTACLE_BUDGET:,}: not directly comparable**)") + ". Values are means "
      "over the runs of a policy; elites are split by the collision measure.", "")
    rows = []
    ctx.data["obstacle"] = []
    for (policy, alg), rs in sorted(groups.items()):
        stats = [obstacle_stats(r) for r in rs]
        mean = {k: float(np.nanmean([s[k] for s in stats])) for k in stats[0]}
        paper = PAPER_OBSTACLE.get(policy)
        rows.append([policy, alg_title(alg), str(len(rs)), f"{100 * mean['coverage']:.2f}%",
                     f"{100 * mean['coverage_free_layer']:.1f}% / {100 * mean['coverage_collision_layer']:.1f}%",
                     f"{mean['elites']:.0f}",
                     f"{100 * mean['collision_share']:.1f}%", fmt_f(mean["mean_time_free"]) + " s",
                     f"{mean['timeouts_free']:.0f}", f"{mean['collisions_low_variation']:.0f}",
                     f"{paper['coverage']:.0f}% / {paper['mean_time']:.2f} s" if paper else "not in the paper"])
        ctx.data["obstacle"].append({"policy": policy, "algorithm": alg, "runs": [shown(r.path) for r in rs],
                                      "stats": stats})
    d.table(["policy", "algorithm", "runs", "coverage",
             "coverage per layer (no collision / collision)", "elites", "colliding elites",
             "mean time to completion, no-collision elites", "no-collision elites at the time limit",
             f"colliding elites with human variation <= {LOW_VARIATION_M} m",
             "paper: coverage / mean time without collision"], rows)
    for (policy, alg), rs in sorted(groups.items()):
        r = rs[0]
        path, rel = ctx.fig(f"obstacle_{policy}_{alg}.png")
        plot_archive_heatmap(r.archive, r.space, path, vmin=0.0, vmax=time_limit(r.config),
                             title=f"{policy} ({alg_title(alg)}, trial-{r.trial}): collision = False | True")
        d(f"**{policy}**, trial-{r.trial}: archive split by collision (left: no collision, right: collision).",
          "", f"![obstacle archive {policy}]({rel})", "")
