"""Re-simulation of logged elites and the rules that pick the failure families to show.

:class:`Replayer` re-runs a logged scenario in this process with a trace; :func:`pick`
walks the candidates a rule's ``select`` key orders (MAP-Elites archives first) and
re-runs them until ``accept`` holds. The rules: a noisy human (:func:`noisy_key`), the
column formation (:func:`column_key`, :func:`between_goal`), a blending collision
(:func:`collision_key`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from dataclasses import replace as dc_replace
from typing import Any

import numpy as np

from sa_qd_master.report.discovery import Run, time_limit
from sa_qd_master.report.statistics import LOW_VARIATION_M

__all__ = [
    "BLEND_POLICIES",
    "COLUMN_OFFSET_M",
    "MAX_REPLAY_TRIES",
    "Pick",
    "Replay",
    "Replayer",
    "at_limit",
    "between_goal",
    "candidates",
    "collision_accept",
    "collision_key",
    "column_accept",
    "column_key",
    "noisy_accept",
    "noisy_key",
    "optimal_human",
    "pick",
    "tiers",
]

COLUMN_OFFSET_M = 0.05       # wrong goal within this distance of the start->human-goal segment [m]
MAX_REPLAY_TRIES = 60        # re-runs per rule before giving up
#: Policies of the obstacle runs searched for a blending collision.
BLEND_POLICIES = ("blend-timid", "blend-timid-direct")

#: A rule's ordering key of an elite (``run``, its row of :meth:`Run.elites`); None leaves it out.
Select = Callable[[Run, Any], "float | None"]
#: A rule's test of a re-run.
Accept = Callable[["Replay"], bool]


@dataclass
class Replay:
    """One re-run of a logged elite (``result``: an ``EpisodeResult`` with a trace)."""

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
    """Re-runs logged scenarios in this process with a trace (cached), with the run's
    policy (unless told another), sim mode, rate and simulated user's advance rule."""

    def __init__(self) -> None:
        self._cache: dict[tuple[str, int, str, str], Replay] = {}
        self.count = 0

    def __call__(self, run: Run, eval_id: int, *, policy: str | None = None, scenario: Any = None) -> Replay:
        from sa_qd_assist.core.scenario import Scenario
        from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, run_episode

        policy = policy or run.config.policy
        rec = run.records()[int(eval_id)]
        modified = scenario is not None
        scen = scenario if modified else Scenario.from_dict(rec.scenario)
        key = (str(run.path), int(eval_id), policy, json.dumps(scen.to_dict(), sort_keys=True))
        if key not in self._cache:
            res = run_episode(scen, policy, sim=run.config.sim, rate_hz=run.config.rate_hz or DEFAULT_RATE_HZ,
                              trace=True, advance_rule=run.config.advance_rule)
            self.count += 1
            study = run.config.study_spec  # a study's other assessment or noisy user: the replay is not it
            other = study is not None and (study.assessment.name != "time" or study.user.stochastic)
            logged = None if (modified or policy != run.config.policy or other) else rec.assessment
            self._cache[key] = Replay(run, int(eval_id), policy, scen, res, logged)
        return self._cache[key]


# --- picking ---------------------------------------------------------------------------

def candidates(runs: Sequence[Run], select: Select) -> list[tuple[float, Run, int]]:
    """(key, run, eval_id) of every elite ``select`` keeps, by key, then run path and id."""
    out = []
    for r in runs:
        el = r.elites()
        for _, row in el.iterrows():
            key = select(r, row)
            if key is not None:
                out.append((key, r, int(row["eval_id"])))
    out.sort(key=lambda t: (t[0], str(t[1].path), t[2]))
    return out


def tiers(runs: Sequence[Run]) -> list[tuple[str, list[Run]]]:
    """The runs in search order: (tier name, runs), MAP-Elites archives first."""
    me = [r for r in runs if r.config.algorithm == "map-elites"]
    other = [r for r in runs if r.config.algorithm != "map-elites"]
    return [(t, rs) for t, rs in (("MAP-Elites archives", me), ("archives of the other algorithms", other)) if rs]


@dataclass
class Pick:
    """The outcome of :func:`pick`: the accepted re-run (or None), its tier, the re-runs made
    and the outcomes of the rejected ones (outcome -> count)."""

    replay: Replay | None
    tier: str
    tried: int
    rejected: dict[str, int] = field(default_factory=dict)


def pick(runs: Sequence[Run], select: Select, accept: Accept, replayer: Replayer,
         max_tries: int = MAX_REPLAY_TRIES) -> Pick:
    """Re-run the candidates of ``select`` tier by tier until one passes ``accept``
    (at most ``max_tries`` re-runs)."""
    tried = 0
    seen: dict[str, int] = {}
    for tier, rs in tiers(runs):
        for _, run, eval_id in candidates(rs, select):
            if tried >= max_tries:
                break
            tried += 1
            rep = replayer(run, eval_id)
            if not accept(rep):
                seen[rep.result.outcome] = seen.get(rep.result.outcome, 0) + 1
                continue
            return Pick(rep, tier, tried, seen)
    return Pick(None, "", tried, seen)


# --- the rules -------------------------------------------------------------------------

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


def at_limit(r: Run, row: Any) -> bool:
    """The elite's time to completion is the time limit."""
    return float(row["objective"]) >= time_limit(r.config) - 1e-9


def noisy_key(r: Run, row: Any) -> float | None:
    """(a) Elites at the time limit, in decreasing order of human_variation."""
    return -r.measure_of(int(row["eval_id"]), "human_variation") if at_limit(r, row) else None


def noisy_accept(rep: Replay) -> bool:
    """(a) The belief ends on a goal other than the human's."""
    return rep.result.outcome == "timeout-wrong-goal"


def optimal_human(scenario: Any) -> Any:
    """The scenario with every disturbance set to 0."""
    return dc_replace(scenario, disturbances=(0.0,) * len(scenario.disturbances))


def column_key(r: Run, row: Any) -> float | None:
    """(b) Elites at the time limit with human_variation <= LOW_VARIATION_M [m] and a goal
    between the start and the human's goal, in increasing order of human_variation."""
    if not at_limit(r, row):
        return None
    hv = r.measure_of(int(row["eval_id"]), "human_variation")
    if not hv <= LOW_VARIATION_M:
        return None
    from sa_qd_assist.core.scenario import Scenario

    scen = Scenario.from_dict(r.records()[int(row["eval_id"])].scenario)
    return hv if between_goal(scen) is not None else None


def column_accept(rep: Replay) -> bool:
    """(b) The belief ends on the in-between goal."""
    g = between_goal(rep.scenario)
    return (rep.result.outcome == "timeout-wrong-goal" and g is not None
            and int(np.argmax(rep.result.final_belief)) == g)


def collision_key(r: Run, row: Any) -> float | None:
    """(c) Colliding elites, in increasing order of human_variation."""
    if float(row["collision"]) < 0.5:
        return None
    return r.measure_of(int(row["eval_id"]), "human_variation")


def collision_accept(rep: Replay) -> bool:
    """(c) The re-run collides."""
    return rep.result.outcome == "collision"
