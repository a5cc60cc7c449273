"""Sections 7 and 8, from in-process re-runs: why elites time out, and replays of elites
picked by the rules of :mod:`sa_qd_master.report.resimulation`."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from sa_qd_master.report.context import ReportContext
from sa_qd_master.report.discovery import Run, time_limit
from sa_qd_master.report.document import shown
from sa_qd_master.report.figures import plot_replay
from sa_qd_master.report.resimulation import (
    BLEND_POLICIES,
    COLUMN_OFFSET_M,
    MAX_REPLAY_TRIES,
    Accept,
    Replay,
    Select,
    collision_accept,
    collision_key,
    column_accept,
    column_key,
    noisy_accept,
    noisy_key,
    optimal_human,
    pick,
)
from sa_qd_master.report.statistics import LOW_VARIATION_M

__all__ = ["section_replays", "section_timeouts"]


def section_timeouts(ctx: ReportContext) -> None:
    from sa_qd_worker.sim.episode import OUTCOMES

    d = ctx.doc
    d("The paper checks that timeouts come from the assistance algorithm and are not simulation artefacts. "
      "Here the elites at the time limit of each MAP-Elites archive (lowest trial number; at most "
      f"{ctx.classify_max} per archive, evenly spread over their evaluation ids) are re-run in-process and "
      "classed by the episode's outcome: `timeout-wrong-goal` (belief ends on another goal), "
      "`timeout-deadlock` (the assistance cancels a user who still pushes), `timeout-stall` (the simulated "
      "user stopped commanding: an artefact of the user model), `timeout` (still moving).", "")
    if not ctx.do_replays:
        d("Re-runs disabled (--no-replays).", "")
        return
    targets = [r for r in (ctx.first(label, "map-elites") for label in ctx.labels) if r is not None]
    first_obstacle: dict[str, Run] = {}
    for r in sorted(ctx.obstacle_runs, key=lambda r: (r.config.policy, r.trial, str(r.path))):
        if r.config.algorithm == "map-elites":
            first_obstacle.setdefault(r.config.policy, r)
    targets += list(first_obstacle.values())
    if not targets:
        d("No finished MAP-Elites run.", "")
        return
    rows = []
    ctx.data["timeouts"] = []
    for r in targets:
        el = r.elites()
        limit = time_limit(r.config)
        at_limit = el[el["objective"] >= limit - 1e-9]
        if r.config.space == "obstacle":
            at_limit = at_limit[at_limit["collision"] < 0.5]
        ids = at_limit["eval_id"].to_numpy(int)
        if len(ids) > ctx.classify_max:
            ids = ids[np.unique(np.linspace(0, len(ids) - 1, ctx.classify_max).round().astype(int))]
        counts = dict.fromkeys(OUTCOMES, 0)
        match = 0
        for i in ids:
            rep = ctx.replayer(r, int(i))
            counts[rep.result.outcome] = counts.get(rep.result.outcome, 0) + 1
            match += bool(rep.matches_log)
        comparable = all(ctx.replayer(r, int(i)).logged is not None for i in ids)  # not for a study's other score
        rows.append([r.name, f"{len(at_limit)} of {len(el)}", str(len(ids)),
                     *[str(counts[o]) for o in OUTCOMES], f"{match} of {len(ids)}" if comparable else "n/a (study)"])
        ctx.data["timeouts"].append({"run": shown(r.path), "at_limit": len(at_limit), "rerun": len(ids),
                                      "outcomes": counts, "matches_log": match})
    d.table(["archive", "elites at the time limit" + " (no collision, obstacle)", "re-run", *OUTCOMES,
             "re-run time = logged time"], rows)


def _describe(ctx: ReportContext, tag: str, rep: Replay, how: str) -> None:
    """The picked elite: its figure, logged and re-run outcome, scenario and measures."""
    d = ctx.doc
    r, res = rep.run, rep.result
    rec = r.records()[rep.eval_id]
    path, rel = ctx.fig(f"replay_{tag}.png")
    title = (f"{tag}: {r.name}, eval {rep.eval_id}, {rep.policy}: {res.outcome}, {res.assessment:.2f} s")
    plot_replay(rep, path, title)
    meas = {**rec.measures, **rec.other_measures}
    mtext = ", ".join(f"{k} {v:.4g}" for k, v in sorted(meas.items()))
    if rep.logged is None:  # a study's other assessment or noisy user: one deterministic re-run of the time
        match = "re-run deterministically (the logged assessment is the study's, not this run's time)"
    else:
        match = ("re-run time equals the logged time" if rep.matches_log
                 else f"re-run time differs from the logged {rep.logged:.2f} s")
    study = r.config.study_spec
    aname = "time" if study is None else study.assessment.name
    logged = f"logged time {rec.assessment:.2f} s" if aname == "time" else f"logged {aname} {rec.assessment:.4g}"
    d(f"Evaluation id **{rep.eval_id}** of `{shown(r.path)}` ({how}); "
      f"{logged}, "
      f"re-run ({rep.policy}, {r.config.sim}, {res.rate_hz:g} Hz): **{res.outcome}** after "
      f"{res.assessment:.2f} s, final belief [{', '.join(f'{b:.3f}' for b in res.final_belief)}] "
      f"(human's goal g{rep.scenario.human_goal}); {match}.", "")
    d(f"Scenario: goals {[list(map(lambda v: round(v, 4), g)) for g in rep.scenario.goals]}, disturbances "
      f"{[round(v, 4) for v in rep.scenario.disturbances]}"
      + (f", obstacle x {rep.scenario.obstacle.x:.4f} y {rep.scenario.obstacle.y:.4f} r "
         f"{rep.scenario.obstacle.radius:.3f}" if rep.scenario.obstacle else "") + f"; measures: {mtext}.", "")
    d(f"![replay {tag}]({rel})", "")


def _variant(ctx: ReportContext, tag: str, rep: Replay, text: str, *, policy: str | None = None,
             scenario: Any = None) -> None:
    """The picked elite re-run with another ``policy`` or a modified ``scenario``."""
    d = ctx.doc
    v = ctx.replayer(rep.run, rep.eval_id, policy=policy, scenario=scenario)
    path, rel = ctx.fig(f"replay_{tag}.png")
    plot_replay(v, path, f"{tag}: eval {rep.eval_id} {text}, {v.policy}: {v.result.outcome}, "
                          f"{v.result.assessment:.2f} s")
    d(f"Same elite, {text} ({v.policy}): **{v.result.outcome}** after {v.result.assessment:.2f} s, final belief "
      f"[{', '.join(f'{b:.3f}' for b in v.result.final_belief)}].", "", f"![replay {tag}]({rel})", "")
    ctx.data.setdefault("replays", {})[tag] = {"outcome": v.result.outcome, "assessment": v.result.assessment}


def _replay_block(ctx: ReportContext, tag: str, title: str, rule: str, runs: Sequence[Run], select: Select,
                  accept: Accept, extra: Callable[[Replay], None] | None = None) -> None:
    """One rule's subsection: the first elite of ``runs`` the rule picks, or why none."""
    d = ctx.doc
    d(f"### {title}", "", f"Rule: {rule}", "")
    found = pick(runs, select, accept, ctx.replayer)
    rep = found.replay
    if rep is not None:
        _describe(ctx, tag, rep, f"picked from the {found.tier}, after {found.tried} re-run(s)")
        if extra is not None:
            extra(rep)
        ctx.data.setdefault("replays", {})[tag] = {"run": shown(rep.run.path), "eval_id": rep.eval_id,
                                                   "outcome": rep.result.outcome,
                                                   "assessment": rep.result.assessment}
        return
    tally = ", ".join(f"{k} {v}" for k, v in sorted(found.rejected.items())) or "none"
    d(f"No elite qualifies (searched {len(runs)} finished run(s); {found.tried} candidate(s) re-run, their "
      f"outcomes: {tally}).", "")
    ctx.data.setdefault("replays", {})[tag] = None


def section_replays(ctx: ReportContext) -> None:
    d = ctx.doc
    d("Elites picked from the archives by the rules below (not by hand), re-run in-process with "
      "`run_episode(trace=True)` under the run's policy, simulation mode, control rate and simulated user's "
      "advance rule, and drawn with `plot_episode` (left: top view with the human's waypoints and the "
      f"end-effector path; right: the belief over time). Each rule re-runs at most {MAX_REPLAY_TRIES} candidates.", "")
    if not ctx.do_replays:
        d("Re-runs disabled (--no-replays).", "")
        return
    ho = [r for r in ctx.table_runs if r.config.policy == "ho"]

    def with_optimal_human(rep: Replay) -> None:
        _variant(ctx, "a-optimal-human", rep, "with all disturbances set to 0 (an optimal human)",
                 scenario=optimal_human(rep.scenario))

    _replay_block(
        ctx, "a-noisy-human", "(a) The noisy-human failure",
        "among the elites of the finished `ho` runs of the main experiment (MAP-Elites archives first, then the "
        "others) whose time to completion is the time limit (10 s), in decreasing order of human_variation, the "
        "first whose re-run ends with the belief on a goal other than the human's (outcome timeout-wrong-goal). "
        "The paper's Fig. 'elites' (left); the same scenario with an optimal human follows (center).",
        ho, noisy_key, noisy_accept, extra=with_optimal_human)

    _replay_block(
        ctx, "b-column", "(b) The column-formation failure",
        f"among the 10 s elites of the finished `ho` runs (MAP-Elites first) with human_variation <= "
        f"{LOW_VARIATION_M} m and another goal between the start and the human's goal (its projection on the "
        f"start-to-human-goal segment inside it, within {COLUMN_OFFSET_M} m of the segment), in increasing "
        "order of human_variation, the first whose re-run ends with the belief on that in-between goal. The "
        "paper's Fig. 'elites' (right).",
        [r for r in ho if r.config.goals and r.config.goals >= 2], column_key, column_accept)

    # the paper's timid blending first; the other blending reading only without such a run
    blend = ([r for r in ctx.obstacle_runs if r.config.policy == BLEND_POLICIES[0]]
             or [r for r in ctx.obstacle_runs if r.config.policy in BLEND_POLICIES])
    _replay_block(
        ctx, "c-blend-collision", "(c) A blending collision",
        "among the colliding elites (collision = 1) of the finished `blend-timid` obstacle runs "
        "(`blend-timid-direct` runs when there is none; MAP-Elites first), in increasing order of human_variation "
        "(the most nearly optimal human first), the first whose re-run collides. The paper's Fig. "
        "'obstacle examples'; hindsight optimisation on the same scenario follows.",
        blend, collision_key, collision_accept,
        extra=lambda rep: _variant(ctx, "c-same-with-ho", rep, "with hindsight optimisation", policy="ho"))
