"""The behaviour space of a study file, and the paper's named spaces as aliases of study files.

:func:`space_from_study` builds a :class:`~sa_qd_master.search.spaces.BehaviourSpace` from a
:class:`~sa_qd_worker.sim.study.Study`: its measures are the archive's axes and its searched
coordinates the parameter vector (:mod:`sa_qd_worker.sim.study_params`). A study shaped like a
paper space (goals over the whole region and nothing else searched but the disturbances; or
the obstacle study's one goal and one sphere, lateral positions searched) gets that space's
encoding, :class:`~sa_qd_master.search.spaces.GoalsEncoding` or
:class:`~sa_qd_master.search.spaces.ObstacleEncoding` (the surrogate's exact measures know
them), any other study a :class:`StudyEncoding`; both give the same scenarios
(tests/search/test_study_space.py).

The named spaces are aliases of the files in ``studies/`` (:data:`STUDY_ALIASES`, copies in
``examples/studies/``): ``make_space(name, goals=n)`` and ``space_from_study(alias_study(name, n))``
are the same space, and a fixed-seed search from either is bit-identical (tested).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sa_qd_assist.core.scenario import GOAL_X_RANGE, GOAL_Y_RANGE, Scenario
from sa_qd_master.search import spaces
from sa_qd_worker.sim.study import DEFAULT_DISTURBANCES, Study, load_study
from sa_qd_worker.sim.study_params import scenario_of, study_parameters

__all__ = ["STUDIES_DIR", "STUDY_ALIASES", "StudyEncoding", "alias_study", "space_from_study", "study_summary"]

STUDIES_DIR = Path(__file__).resolve().parent / "studies"
#: ``(space, goals)`` -> the study file (in :data:`STUDIES_DIR`) the named space is an alias of.
STUDY_ALIASES: dict[tuple[str, int], str] = {
    ("distance-variation", 2): "distance-variation-2g.toml",
    ("distance-variation", 3): "distance-variation-3g.toml",
    ("distance-rationality", 2): "distance-rationality-2g.toml",
    ("obstacle", 1): "obstacle.toml",
}


def alias_study(space: str, goals: int | None = None) -> Study:
    """The study file a named space (with ``goals``, None = the space's default) is an alias of.

    Raises:
        ValueError: no file for that space and number of goals (e.g. distance-rationality, 3).
    """
    n = spaces.default_goals(space) if goals is None else goals
    key = (space, n)
    if key not in STUDY_ALIASES:
        raise ValueError(f"space: no study file for {space!r} with {n} goals "
                         f"(files: {', '.join(f'{s} {g}g' for s, g in STUDY_ALIASES)})")
    return load_study(STUDIES_DIR / STUDY_ALIASES[key])


class StudyEncoding(spaces.ParamEncoding):
    """The parameter vector of any study (:func:`sa_qd_worker.sim.study_params.study_parameters`)."""

    def __init__(self, study: Study) -> None:
        params = study_parameters(study)
        if not params:
            raise ValueError("study: nothing is searched (give some coordinate as [low, high])")
        self.study = study
        self.names = tuple(p.name for p in params)
        self.lower = np.array([p.low for p in params])
        self.upper = np.array([p.high for p in params])
        self.env_mask = np.array([p.env for p in params])
        self.n_goals = len(study.goals)

    def to_scenario(self, params: np.ndarray) -> Scenario:
        return scenario_of(self.study, self.check(params).tolist())

    def __repr__(self) -> str:
        return f"StudyEncoding({self.study.name!r})"


def _paper_encoding(study: Study) -> spaces.ParamEncoding | None:
    """The paper space's encoding when ``study`` has exactly its parameters, else None."""
    u = study.user
    user_default = (u.goal == 0 and u.waypoints == spaces.N_DISTURBANCES and u.disturbances.searched
                    and (u.disturbances.low, u.disturbances.high) == DEFAULT_DISTURBANCES)
    flat = all(not g.z.searched and g.z.low == 0.0 for g in study.goals)
    if not (user_default and flat):
        return None
    whole = [g.x.searched and (g.x.low, g.x.high) == GOAL_X_RANGE and g.y.searched
             and (g.y.low, g.y.high) == GOAL_Y_RANGE for g in study.goals]
    if not study.obstacles and all(whole) and len(study.goals) >= 2:
        return spaces.GoalsEncoding(n_goals=len(study.goals))
    if len(study.goals) == 1 and len(study.obstacles) == 1:
        g, o = study.goals[0], study.obstacles[0]
        if (g.x.searched and (g.x.low, g.x.high) == GOAL_X_RANGE and not g.y.searched
                and o.x.searched and (o.x.low, o.x.high) == GOAL_X_RANGE
                and not o.y.searched and not o.radius.searched and o.y.low < g.y.low):
            return spaces.ObstacleEncoding(goal_y=g.y.low, obstacle_y=o.y.low, obstacle_radius=o.radius.low)
    return None


def space_from_study(study: Study) -> spaces.BehaviourSpace:
    """The behaviour space of ``study``: its measures as axes, its searched coordinates as
    parameters (see the module doc).

    Raises:
        ValueError: nothing searched.
    """
    encoding = _paper_encoding(study) or StudyEncoding(study)
    a = study.assessment
    paper = a.name == "time" and a.direction == "minimise"  # the objective is the time itself
    return spaces.BehaviourSpace(name=study.name, measures=study.measures, n_goals=len(study.goals),
                                 encoding=encoding, assessment=a.name,
                                 objective_of=None if paper else study.objective)


def study_summary(study: Study) -> list[str]:
    """What ``study`` resolves to, as lines: parameters and bounds, measures and archive size,
    assessment and direction, the user, and what the episode cannot run yet."""
    params = study_parameters(study)
    rate = "the worker default" if study.rate_hz is None else f"{study.rate_hz:g} Hz"
    lines = [f"study {study.name}: sha256 {study.digest()}",
             f"  policy {study.policy}, rate {rate}, "
             f"time limit {study.time_limit_s:g} s, robot {study.robot}",
             f"  {len(study.goals)} goal(s), {len(study.obstacles)} obstacle(s); the user wants goal {study.user.goal}",
             f"  parameters ({len(params)}): " + ", ".join(
                 f"{p.name} [{p.low:g}, {p.high:g}]" for p in params),
             "  measures: " + " x ".join(f"{m.name} [{m.low:g}, {m.high:g}] {m.bins} bins" for m in study.measures)
             + f" = {study.cells} cells",
             f"  assessment: {study.assessment.name}, {study.assessment.direction}"
             + ("" if study.assessment.target is None else f" target {study.assessment.target:g}"),
             f"  user: {study.user.waypoints} waypoints, advance rule {study.user.advance_rule}, gain "
             f"{study.user.gain:g}" + (f"; stochastic: noise {study.user.noise:g} m/s, {study.user.repeats} "
                                       f"repeats, {study.user.aggregate}" if study.user.stochastic else "")]
    problems = study.unsupported()
    lines += [f"  not runnable yet: {p}" for p in problems] if problems else ["  runnable: yes"]
    return lines
