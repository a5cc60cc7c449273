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

__all__ = ["StudyParam", "scenario_of", "study_parameters"]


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


def scenario_of(study: Study, params: Sequence[float]) -> Scenario:
    """The scenario of the parameter vector ``params`` (len = number of parameters) [m].

    Raises:
        ValueError: wrong length; ScenarioError: a value the scenario refuses (the study's
            ``unsupported()`` lists what the episode cannot take).
    """
    n = len(study_parameters(study))
    if len(params) != n:
        raise ValueError(f"params: expected {n} values, got {len(params)}")
    it = iter(float(p) for p in params)

    def take(c: Coordinate) -> float:
        return next(it) if c.searched else c.low

    goals = []
    for g in study.goals:
        x, y, _z = take(g.x), take(g.y), take(g.z)
        goals.append((x, y))
    obstacles = [Obstacle(x=take(o.x), y=take(o.y), radius=take(o.radius)) for o in study.obstacles]
    d = study.user.disturbances
    dist = tuple(take(d) for _ in range(study.user.waypoints))
    if len(obstacles) > 1:
        raise ValueError("obstacles: the scenario holds at most 1 obstacle today (study.unsupported())")
    return Scenario(goals=tuple(goals), human_goal=study.user.goal, disturbances=dist,
                    obstacle=obstacles[0] if obstacles else None)
