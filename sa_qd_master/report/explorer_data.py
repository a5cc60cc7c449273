"""The data of the archive explorer page: one JSON-ready dict per run.

:func:`run_data` reads a run directory (or a committed summary) through
:class:`sa_qd_master.report.discovery.Run` and returns its elites (cell, measures,
assessment, outcome class, scenario, bag), its QD-score / coverage curves and, when
``traces`` is given, each elite's top-down path and belief over time. Paths come from
re-running every elite in this process (:func:`resimulate_elites`: deterministic, so the
re-run is the logged episode; each re-run's assessment is compared with the log and the
page says so). Numbers are packed small for the page: positions in 0.1 mm, beliefs in
1/1000, times in ms, each point as its difference from the one before, at most
:data:`TRACE_POINTS` points per path.
"""

from __future__ import annotations

import base64
import math
import re
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from sa_qd_master.report.discovery import Run, time_limit

__all__ = ["OUTCOME_CLASSES", "TRACE_POINTS", "outcome_class", "resimulate_elites", "run_data"]

#: The page's outcome classes, in legend order. ``EpisodeResult.outcome`` maps onto them:
#: the time-out sub-classes other than wrong goal (stall, deadlock, still moving) are "time-out".
OUTCOME_CLASSES: tuple[str, ...] = ("reached", "wrong goal", "collision", "time-out")
#: Most points of a path or a belief curve shipped per elite (evenly spaced ticks + the last).
TRACE_POINTS = 60
#: Most progress.csv rows shipped per curve.
CURVE_POINTS = 400
#: Largest GIF embedded in a page [bytes]; larger ones are linked by path only.
MAX_GIF_BYTES = 2 * 1024 * 1024


def outcome_class(outcome: str) -> str:
    """The page's class of an ``EpisodeResult.outcome`` (``sa_qd_worker.sim.episode.OUTCOMES``)."""
    if outcome == "reached":
        return "reached"
    if outcome == "collision":
        return "collision"
    if outcome == "timeout-wrong-goal":
        return "wrong goal"
    if outcome.startswith("timeout"):
        return "time-out"
    raise ValueError(f"unknown episode outcome {outcome!r}")


def _logged_class(run: Run, assessment: float, collided: bool) -> str | None:
    """The class readable from the log alone, or None when only a re-run tells it (a time-out
    with more than one goal: wrong goal or not)."""
    if collided:
        return "collision"
    if assessment < time_limit(run.config) - 1e-9:
        return "reached"
    return "time-out" if run.space.n_goals <= 1 else None


def _pack_trace(trace: dict[str, Any], n_goals: int) -> dict[str, Any]:
    """Top-down path (paper frame, 0.1 mm ints, flat x,y,...), waypoints, belief (1/1000 ints,
    flat per tick), the time of each kept tick (ms)."""
    from sa_qd_assist.core import frame

    ee = frame.base_to_paper(np.asarray(trace["ee_pos"] + trace.get("final_ee_pos", []), dtype=float))
    t = np.asarray(trace["t"] + trace["t"][-1:], dtype=float)
    n = len(ee)
    keep = np.unique(np.round(np.linspace(0, n - 1, min(n, TRACE_POINTS))).astype(int))
    out: dict[str, Any] = {
        "t": _delta(np.round(t[keep] * 1000).astype(int)[:, None]),
        "ee": _delta(np.round(ee[keep, :2] * 1e4).astype(int)),
    }
    if "waypoints" in trace:
        wp = frame.base_to_paper(np.asarray(trace["waypoints"], dtype=float))
        out["wp"] = np.round(wp[:, :2] * 1e4).astype(int).ravel().tolist()
    beliefs = trace["belief"] + trace["belief"][-1:]
    if n_goals > 1 and any(b is not None for b in beliefs):  # one goal: the belief is 1 throughout
        b = np.array([row if row is not None else [1.0 / n_goals] * n_goals for row in beliefs], dtype=float)
        out["belief"] = _delta(np.round(b[keep] * 1000).astype(int))
    return out


def _delta(rows: np.ndarray) -> list[int]:
    """(points, k) ints -> flat list, each row as its difference from the row before (the first
    as is): small numbers for a smooth path. The page sums them back (``undelta`` in explorer.js)."""
    d = np.diff(rows, axis=0, prepend=np.zeros((1, rows.shape[1]), dtype=rows.dtype))
    return d.astype(int).ravel().tolist()


def _rerun(job: tuple[dict[str, Any], str, str, float, str]) -> tuple[float, str, dict[str, Any]]:
    """(assessment [s], outcome, packed trace) of one re-run (a pool's picklable entry)."""
    from sa_qd_assist.core.scenario import Scenario
    from sa_qd_worker.sim.episode import run_episode

    scenario_dict, policy, sim, rate_hz, advance_rule = job
    sc = Scenario.from_dict(scenario_dict)
    res = run_episode(sc, policy, sim=sim, rate_hz=rate_hz, trace=True, advance_rule=advance_rule)
    return res.assessment, res.outcome, _pack_trace(res.trace or {}, sc.n_goals)


def resimulate_elites(run: Run, eval_ids: Sequence[int], *, procs: int = 1) -> dict[int, tuple[float, str, dict]]:
    """Re-run the elites ``eval_ids`` of ``run`` in-process with a trace, ``procs`` at a time.

    Returns:
        {eval_id: (assessment [s], outcome, packed trace)}.
    """
    from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ

    c = run.config
    recs = run.records()
    jobs = [(dict(recs[int(i)].scenario), c.policy, c.sim, float(c.rate_hz or DEFAULT_RATE_HZ), c.advance_rule)
            for i in eval_ids]
    if procs <= 1 or len(jobs) < 8:
        results = [_rerun(j) for j in jobs]
    else:
        with ProcessPoolExecutor(max_workers=procs) as pool:
            results = list(pool.map(_rerun, jobs, chunksize=max(1, len(jobs) // (procs * 8))))
    return {int(i): r for i, r in zip(eval_ids, results, strict=True)}


def _curves(run: Run) -> dict[str, list[float]]:
    df = run.progress()
    if len(df) > CURVE_POINTS:
        keep = np.unique(np.round(np.linspace(0, len(df) - 1, CURVE_POINTS)).astype(int))
        df = df.iloc[keep]
    return {"evaluations": [int(v) for v in df["evaluations"]],
            "coverage": [round(float(v), 5) for v in df["coverage"]],
            "qd_score": [round(float(v), 3) for v in df["qd_score"]]}


def _gifs(run: Run, eval_ids: set[int]) -> dict[int, dict[str, str]]:
    """GIFs in the run directory named after an elite (``eval_<id>...gif``, as the bags are):
    {eval_id: {"path", "data" (a data: URI, when at most MAX_GIF_BYTES)}}."""
    out: dict[int, dict[str, str]] = {}
    for p in sorted(Path(run.path).rglob("eval_*.gif"))[:1000]:
        m = re.match(r"eval_(\d+)", p.name)
        if not m or int(m.group(1)) not in eval_ids or int(m.group(1)) in out:
            continue
        entry = {"path": str(p)}
        if p.stat().st_size <= MAX_GIF_BYTES:
            entry["data"] = "data:image/gif;base64," + base64.b64encode(p.read_bytes()).decode("ascii")
        out[int(m.group(1))] = entry
    return out


def _num(v: float, digits: int) -> float | None:
    return None if not math.isfinite(v) else round(float(v), digits)


def run_data(run: Run, *, traces: dict[int, tuple[float, str, dict]] | None = None) -> dict[str, Any]:
    """The page's data of one run (JSON-ready).

    Args:
        run: the run (a run directory or a committed summary).
        traces: re-runs of its elites (:func:`resimulate_elites`); None ships no paths and
            leaves the wrong-goal / time-out split of multi-goal time-outs unknown.
    """
    from sa_qd_master.runs.run_dir import RunDir

    c, space = run.config, run.space
    el = run.elites()
    recs = run.records()
    dims = space.dims
    names = list(space.measure_names)
    grid = _grid_rows(run)
    bags = _bag_paths(run)
    elites: list[dict[str, Any]] = []
    mismatches = 0
    for row in el.to_dict("records"):
        eid = int(row["eval_id"])
        rec = recs[eid]
        assessment = float(row["objective"])
        collided = bool(rec.collided) or float(row.get("collision", 0.0) or 0.0) >= 0.5
        cls = _logged_class(run, assessment, collided)
        entry: dict[str, Any] = {"id": eid, "cell": grid[eid], "a": round(assessment, 4),
                                 "m": [_num(float(row[n]), 5) for n in names],
                                 "scenario": dict(rec.scenario)}
        other = {k: _num(float(v), 5) for k, v in rec.other_measures.items()}
        if other:
            entry["other"] = other
        if traces is not None and eid in traces:
            a_re, outcome, packed = traces[eid]
            entry["trace"] = packed
            entry["outcome_detail"] = outcome
            entry["rerun_matches"] = math.isclose(a_re, assessment, abs_tol=1e-9)
            mismatches += not entry["rerun_matches"]
            cls = outcome_class(outcome)
        entry["outcome"] = cls or "time-out (class unknown)"
        if bags.get(eid):
            entry["bag"] = bags[eid]
        elites.append(entry)
    ids = {e["id"] for e in elites}
    for eid, gif in _gifs(run, ids).items():
        next(e for e in elites if e["id"] == eid)["gif"] = gif
    return {
        "name": run.name,
        "path": str(run.path),
        "summary": run.is_summary,
        "space": {"name": space.name, "n_goals": space.n_goals,
                  "measures": [{"name": m.name, "lo": m.low, "hi": m.high, "bins": m.bins} for m in space.measures]},
        "dims": list(dims),
        "config": {"algorithm": c.algorithm, "policy": c.policy, "sim": c.sim,
                   "rate_hz": c.rate_hz, "advance_rule": c.advance_rule, "evaluations": c.evaluations},
        "time_limit": time_limit(c),
        "evaluations": int(run.status.recorded),
        "elites": elites,
        "curves": _curves(run),
        "rerun": None if traces is None else {"count": len(traces), "mismatches": mismatches},
        "has_log": RunDir(run.path).log_path.exists(),
    }


def _grid_rows(run: Run) -> dict[int, list[int]]:
    """{eval_id: [bin per axis]} of every elite, from the archive's flat cell index."""
    a = run.archive
    data = a.data()
    idx = np.asarray(data["index"], dtype=np.int64)
    bins = np.stack(np.unravel_index(idx, tuple(run.space.dims)), axis=1) if len(idx) else np.zeros((0, 1), int)
    return {int(e): [int(b) for b in row] for e, row in zip(data["eval_id"].astype(int), bins, strict=True)}


def _bag_paths(run: Run) -> dict[int, str]:
    """{eval_id: bag path} from elites.csv (the bag_path column), where written."""
    import pandas as pd

    from sa_qd_master.runs.run_dir import RunDir

    path = RunDir(run.path).elites_path
    if not path.exists():
        return {}
    df = pd.read_csv(path)
    if "bag_path" not in df.columns:
        return {}
    return {int(r["eval_id"]): str(r["bag_path"]) for r in df.to_dict("records")
            if isinstance(r["bag_path"], str) and r["bag_path"]}
