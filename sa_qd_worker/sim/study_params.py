"""A study's search parameters: the vector its searched coordinates make, and the scenario of one.

The parameters are every searched coordinate of :class:`sa_qd_worker.sim.study.Study`, in
file order: each goal's ``x, y, z``, each obstacle's ``x, y, radius``, then the user's
disturbances ``d1..dN`` (when searched). Names: ``g1x`` .. (``g_x`` when there is one goal),
``o1x`` .. (``o_x``), ``o1r`` (``o_r``) for a radius, ``d1`` ..; the paper's spaces name theirs
the same way (``sa_qd_master.search.spaces``). Goal and obstacle coordinates are the
environment (the paper's phi), disturbances the user's (theta).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sa_qd_assist.core.scenario import Obstacle, Scenario
from sa_qd_worker.sim.study import Coordinate, Study

__all__ = ["Layout", "StudyParam", "check_scenario_fits", "layout_of", "scenario_of", "study_parameters"]


@dataclass(frozen=True)
class StudyParam:
    """One search parameter: name, closed bounds [m], environment (True) or user (False)."""

    name: str
    low: float
    high: float
    env: bool


def _prefix(letter: str, i: int, n: int) -> str:
    return f"{letter}_" if n == 1 else f"{letter}{i + 1}"


def study_parameters(study: Study) -> tuple[StudyParam, ...]:
    """The study's search parameters, in vector order (see the module doc)."""
    out: list[StudyParam] = []
    for i, g in enumerate(study.goals):
        for axis in ("x", "y", "z"):
            c: Coordinate = getattr(g, axis)
            if c.searched:
                out.append(StudyParam(f"{_prefix('g', i, len(study.goals))}{axis}", c.low, c.high, True))
    for i, o in enumerate(study.obstacles):
        for axis, tag in (("x", "x"), ("y", "y"), ("radius", "r")):
            c = getattr(o, axis)
            if c.searched:
                out.append(StudyParam(f"{_prefix('o', i, len(study.obstacles))}{tag}", c.low, c.high, True))
    d = study.user.disturbances
    if d.searched:
        out += [StudyParam(f"d{k + 1}", d.low, d.high, False) for k in range(study.user.waypoints)]
    return tuple(out)


@dataclass(frozen=True)
class Layout:
    """Every coordinate of one parameter vector, whatever the episode supports [m], paper frame.

    Attributes:
        goals: ((x, y, z), ...) per goal. obstacles: ((x, y, radius), ...) per sphere.
        disturbances: (waypoints,) lateral shifts. user_goal: index of the user's goal.
    """

    goals: tuple[tuple[float, float, float], ...]
    obstacles: tuple[tuple[float, float, float], ...]
    disturbances: tuple[float, ...]
    user_goal: int


def layout_of(study: Study, params: Sequence[float]) -> Layout:
    """The :class:`Layout` of the parameter vector ``params`` (len = number of parameters).

    Raises:
        ValueError: wrong length.
    """
    n = len(study_parameters(study))
    if len(params) != n:
        raise ValueError(f"params: expected {n} values, got {len(params)}")
    it = iter(float(p) for p in params)

    def take(c: Coordinate) -> float:
        return next(it) if c.searched else c.low

    goals = tuple((take(g.x), take(g.y), take(g.z)) for g in study.goals)
    obstacles = tuple((take(o.x), take(o.y), take(o.radius)) for o in study.obstacles)
    d = study.user.disturbances
    dist = tuple(take(d) for _ in range(study.user.waypoints))
    return Layout(goals=goals, obstacles=obstacles, disturbances=dist, user_goal=study.user.goal)


def scenario_of(study: Study, params: Sequence[float]) -> Scenario:
    """The scenario of the parameter vector ``params`` (len = number of parameters) [m].

    Raises:
        ValueError: wrong length, or more than one obstacle; ScenarioError: a value the
            scenario refuses (the study's ``unsupported()`` lists what the episode cannot take).
    """
    lay = layout_of(study, params)
    if len(lay.obstacles) > 1:
        raise ValueError("obstacles: the scenario holds at most 1 obstacle today (study.unsupported())")
    obstacle = Obstacle(*lay.obstacles[0]) if lay.obstacles else None
    return Scenario(goals=tuple((x, y) for x, y, _ in lay.goals), human_goal=lay.user_goal,
                    disturbances=lay.disturbances, obstacle=obstacle)


def check_scenario_fits(study: Study, scenario: Scenario) -> None:
    """Refuse a scenario the study cannot produce (a scenario file run under ``--study``).

    Raises:
        ValueError: the first field that differs from the study's fixed value or lies outside
            its searched range, named as in the scenario file (``goals[1][0]``, ``obstacle.x``, ...).
    """
    def fits(value: float, c: Coordinate, field: str) -> None:
        if c.searched and not c.low <= value <= c.high:
            raise ValueError(f"{field}: {value:g} outside the study's [{c.low:g}, {c.high:g}]")
        if not c.searched and value != c.low:
            raise ValueError(f"{field}: {value:g}, the study fixes it at {c.low:g}")

    if scenario.n_goals != len(study.goals):
        raise ValueError(f"goals: {scenario.n_goals} goals, the study has {len(study.goals)}")
    for i, ((x, y), g) in enumerate(zip(scenario.goals, study.goals, strict=True)):
        fits(x, g.x, f"goals[{i}][0]")
        fits(y, g.y, f"goals[{i}][1]")
    if scenario.human_goal != study.user.goal:
        raise ValueError(f"human_goal: {scenario.human_goal}, the study's user wants goal {study.user.goal}")
    if (scenario.obstacle is not None) != bool(study.obstacles):
        raise ValueError(f"obstacle: the study has {len(study.obstacles)}, the scenario "
                         f"{'one' if scenario.obstacle is not None else 'none'}")
    if scenario.obstacle is not None:
        o = study.obstacles[0]
        for key, c in (("x", o.x), ("y", o.y), ("radius", o.radius)):
            fits(getattr(scenario.obstacle, key), c, f"obstacle.{key}")
    if len(scenario.disturbances) != study.user.waypoints:
        raise ValueError(f"disturbances: {len(scenario.disturbances)}, the study's user has {study.user.waypoints}")
    for i, d in enumerate(scenario.disturbances):
        fits(d, study.user.disturbances, f"disturbances[{i}]")
