"""Scenarios: goal objects, the human's goal, its waypoint disturbances, an obstacle.

A :class:`Scenario` is written in the paper's table frame (metres, ``x`` lateral in
[0, 0.25], ``y`` depth in [0, 0.2]; see :mod:`sa_qd_assist.core.frame`). JSON contract::

    {"goals": [[x, y], ...], "human_goal": 0, "disturbances": [d1, d2, d3, d4, d5],
     "obstacle": null}                      # or {"x": .., "y": .., "radius": ..}

Ranges (inclusive unless noted): goal ``x`` in [0, 0.25], ``y`` in [0, 0.2]; 1 to 3 goals;
``human_goal`` an integer index into ``goals`` (a bool is not an integer); exactly 5
disturbances in [-0.05, 0.05]; obstacle ``x`` in [-0.1, 0.35], ``y`` in [-0.15, 0.3],
``radius`` in (0, 0.1]. ``"obstacle"`` may be omitted (= null). Bad input raises
:class:`ScenarioError` naming the field, e.g. ``goals[1][0]: 0.31 outside [0, 0.25]``.

:func:`build_scene` turns a scenario into the base-frame :class:`~sa_qd_assist.core.scene.Scene`.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from typing import Any

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_assist.core.quaternion import quat_multiply_tuple
from sa_qd_assist.core.scene import Goal, Scene

__all__ = [
    "DISTURBANCE_RANGE",
    "GOAL_X_RANGE",
    "GOAL_Y_RANGE",
    "N_DISTURBANCES",
    "N_GOALS_RANGE",
    "OBSTACLE_RADIUS_MAX",
    "OBSTACLE_TARGET_ROLLS",
    "OBSTACLE_X_RANGE",
    "OBSTACLE_Y_RANGE",
    "Obstacle",
    "Scenario",
    "ScenarioError",
    "build_scene",
    "load_scenario",
]

GOAL_X_RANGE: tuple[float, float] = frame.X_RANGE
GOAL_Y_RANGE: tuple[float, float] = frame.Y_RANGE
DISTURBANCE_RANGE: tuple[float, float] = (-0.05, 0.05)
N_DISTURBANCES: int = 5
N_GOALS_RANGE: tuple[int, int] = (1, 3)
OBSTACLE_X_RANGE: tuple[float, float] = (-0.1, 0.35)
OBSTACLE_Y_RANGE: tuple[float, float] = (-0.15, 0.3)
#: Obstacle radius lies in (0, OBSTACLE_RADIUS_MAX] [m].
OBSTACLE_RADIUS_MAX: float = 0.1
#: Rolls [rad] about the approach axis (base X) of the 3 grasp poses of the obstacle study,
#: in the reference's order: all three at one position (the grasp point facing the robot),
#: turned +30, -30 and 0 degrees (icaros-usc/dsas ``get_morsel.get_prestab_pose_for_morsel``:
#: the object's transform times a rotation about its y axis, no translation).
OBSTACLE_TARGET_ROLLS: tuple[float, float, float] = (math.pi / 6, -math.pi / 6, 0.0)

_KEYS = ("goals", "human_goal", "disturbances", "obstacle")
_OBSTACLE_KEYS = ("x", "y", "radius")


class ScenarioError(ValueError):
    """A scenario (dict, JSON text or file) is invalid; the message names the field."""


def _fmt(v: float) -> str:
    return f"{v:g}"


def _number(value: Any, field: str) -> float:
    """``value`` as a finite float; ints and floats accepted, bools and strings refused."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ScenarioError(f"{field}: expected a number, got {type(value).__name__} {value!r}")
    try:
        out = float(value)
    except OverflowError:
        raise ScenarioError(f"{field}: {type(value).__name__} too large for a float") from None
    if not math.isfinite(out):
        raise ScenarioError(f"{field}: {out} is not finite")
    return out


def _in_range(value: Any, field: str, lo: float, hi: float, *, lo_open: bool = False) -> float:
    out = _number(value, field)
    if out > hi or out < lo or (lo_open and out == lo):
        bracket = "(" if lo_open else "["
        raise ScenarioError(f"{field}: {_fmt(out)} outside {bracket}{_fmt(lo)}, {_fmt(hi)}]")
    return out


def _sequence(value: Any, field: str, lo: int, hi: int) -> Sequence[Any]:
    """``value`` as a list/tuple with lo <= len <= hi."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ScenarioError(f"{field}: expected a list, got {type(value).__name__} {value!r}")
    n = len(value)
    if not lo <= n <= hi:
        want = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise ScenarioError(f"{field}: expected {want} entries, got {n}")
    return value


@dataclass(frozen=True)
class Obstacle:
    """A spherical obstacle, paper frame.

    Attributes:
        x (float): lateral centre [m], in [-0.1, 0.35].
        y (float): depth of the centre [m], in [-0.15, 0.3].
        radius (float): sphere radius [m], in (0, 0.1].

    Raises:
        ScenarioError: a field out of range or not a finite number.
    """

    x: float
    y: float
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _in_range(self.x, "obstacle.x", *OBSTACLE_X_RANGE))
        object.__setattr__(self, "y", _in_range(self.y, "obstacle.y", *OBSTACLE_Y_RANGE))
        object.__setattr__(
            self,
            "radius",
            _in_range(self.radius, "obstacle.radius", 0.0, OBSTACLE_RADIUS_MAX, lo_open=True),
        )

    def to_dict(self) -> dict[str, float]:
        """``{"x": .., "y": .., "radius": ..}`` [m]."""
        return {"x": self.x, "y": self.y, "radius": self.radius}


@dataclass(frozen=True)
class Scenario:
    """One scenario, paper frame [m].

    Attributes:
        goals (tuple[tuple[float, float], ...]): 1 to 3 goal positions ``(x, y)`` [m].
        human_goal (int): index into ``goals`` of the goal the simulated human wants.
        disturbances (tuple[float, ...]): 5 lateral shifts of the human's intermediate
            waypoints [m] (positive = towards larger paper ``x``).
        obstacle (Obstacle | None): spherical obstacle, or None.

    Lists are accepted and stored as tuples of floats.

    Raises:
        ScenarioError: any field of the wrong type, length or range (message names it).
    """

    goals: tuple[tuple[float, float], ...]
    human_goal: int
    disturbances: tuple[float, ...]
    obstacle: Obstacle | None = None

    def __post_init__(self) -> None:
        goals_in = _sequence(self.goals, "goals", *N_GOALS_RANGE)
        goals = []
        for i, g in enumerate(goals_in):
            g = _sequence(g, f"goals[{i}]", 2, 2)
            goals.append(
                (
                    _in_range(g[0], f"goals[{i}][0]", *GOAL_X_RANGE),
                    _in_range(g[1], f"goals[{i}][1]", *GOAL_Y_RANGE),
                )
            )
        hg = self.human_goal
        if isinstance(hg, bool) or not isinstance(hg, numbers.Integral):
            raise ScenarioError(f"human_goal: expected an integer, got {type(hg).__name__} {hg!r}")
        if not 0 <= int(hg) < len(goals):
            raise ScenarioError(
                f"human_goal: {int(hg)} outside [0, {len(goals) - 1}] "
                f"(index into {len(goals)} goals)"
            )
        dist_in = _sequence(self.disturbances, "disturbances", N_DISTURBANCES, N_DISTURBANCES)
        dist = tuple(
            _in_range(d, f"disturbances[{i}]", *DISTURBANCE_RANGE) for i, d in enumerate(dist_in)
        )
        if self.obstacle is not None and not isinstance(self.obstacle, Obstacle):
            raise ScenarioError(
                f"obstacle: expected an Obstacle or None, got {type(self.obstacle).__name__}"
            )
        object.__setattr__(self, "goals", tuple(goals))
        object.__setattr__(self, "human_goal", int(hg))
        object.__setattr__(self, "disturbances", dist)

    @property
    def n_goals(self) -> int:
        """Number of goals."""
        return len(self.goals)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Scenario:
        """Build and validate a scenario from its JSON-contract dict.

        Args:
            d: ``{"goals", "human_goal", "disturbances"[, "obstacle"]}`` (see module doc).
        Raises:
            ScenarioError: not a dict, unknown or missing keys, or any invalid field.
        """
        if not isinstance(d, Mapping):
            raise ScenarioError(f"scenario: expected a JSON object, got {type(d).__name__}")
        unknown = sorted(str(k) for k in d if k not in _KEYS)
        if unknown:
            raise ScenarioError(
                f"scenario: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_KEYS)}"
            )
        for key in _KEYS[:3]:
            if key not in d:
                raise ScenarioError(f"{key}: missing")
        raw = d.get("obstacle")
        obstacle = None
        if raw is not None:
            if not isinstance(raw, Mapping):
                raise ScenarioError(
                    "obstacle: expected null or an object {x, y, radius}, "
                    f"got {type(raw).__name__}"
                )
            unknown = sorted(str(k) for k in raw if k not in _OBSTACLE_KEYS)
            if unknown:
                raise ScenarioError(
                    f"obstacle: unknown key(s) {', '.join(unknown)}; "
                    f"allowed: {', '.join(_OBSTACLE_KEYS)}"
                )
            for key in _OBSTACLE_KEYS:
                if key not in raw:
                    raise ScenarioError(f"obstacle.{key}: missing")
            obstacle = Obstacle(raw["x"], raw["y"], raw["radius"])
        return cls(
            goals=d["goals"],
            human_goal=d["human_goal"],
            disturbances=d["disturbances"],
            obstacle=obstacle,
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON-contract dict (lists of floats; ``obstacle`` None or a dict)."""
        return {
            "goals": [[x, y] for x, y in self.goals],
            "human_goal": self.human_goal,
            "disturbances": list(self.disturbances),
            "obstacle": None if self.obstacle is None else self.obstacle.to_dict(),
        }

    def to_json(self, *, indent: int | None = None) -> str:
        """JSON text of :meth:`to_dict` (floats round-trip exactly)."""
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_json(cls, text: str) -> Scenario:
        """Parse JSON text and validate it (see :meth:`from_dict`).

        Raises:
            ScenarioError: invalid JSON or an invalid scenario.
        """
        from sa_qd_assist.core.bounded_json import loads_bounded

        try:
            d = loads_bounded(text, what="scenario", max_chars=MAX_SCENARIO_FILE_BYTES)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        return cls.from_dict(d)


#: Largest scenario file read (a scenario is a few hundred bytes).
MAX_SCENARIO_FILE_BYTES = 1 << 20


def load_scenario(path: str | PathLike[str]) -> Scenario:
    """Read and validate a scenario JSON file.

    Raises:
        ScenarioError: the file cannot be read, is not valid JSON, or is an invalid
            scenario; the message starts with the file's path.
    """
    from sa_qd_assist.core.bounded_json import load_file_bounded

    try:
        d = load_file_bounded(path, what=f"{path}", max_bytes=MAX_SCENARIO_FILE_BYTES)
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc}") from exc
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    try:
        return Scenario.from_dict(d)
    except ScenarioError as exc:
        raise ScenarioError(f"{path}: {exc}") from exc


def _goal(x: float, y: float, rolls: Sequence[float]) -> Goal:
    position = frame.paper_to_base(x, y, 0.0)
    base_quat = np.asarray(frame.EE_QUAT_XYZW, dtype=np.float64)
    target = position - frame.GRASP_OFFSET * np.array([1.0, 0.0, 0.0])  # gripper along +X
    target[2] = frame.TARGET_Z
    targets, quats = [], []
    for roll in rolls:
        targets.append(target.copy())
        q_roll = np.array([math.sin(roll / 2.0), 0.0, 0.0, math.cos(roll / 2.0)])
        q = np.array(quat_multiply_tuple(q_roll, base_quat))
        quats.append(q / np.linalg.norm(q))
    return Goal(position=position, targets=np.array(targets), target_quats=np.array(quats))


def build_scene(scenario: Scenario, *, targets_per_goal: int | None = None) -> Scene:
    """The base-frame scene of a scenario.

    Goal ``i`` is ``Goal(position = paper_to_base(x_i, y_i, 0), ...)`` (bottle base on the
    table). Its grasp targets stand ``frame.GRASP_OFFSET`` from the bottle's vertical axis
    on the robot's side, at height ``frame.TARGET_Z``:

    * 1 target (main experiment, one grasp on the side facing the robot): at
      ``position - GRASP_OFFSET * X_hat``, orientation ``frame.EE_QUAT_XYZW`` (gripper
      along +X, towards the bottle);
    * 3 targets (obstacle study, the paper's "three target grasp poses" as the authors'
      code builds them): all at that same position, orientations
      ``q_x(roll) * EE_QUAT_XYZW`` for the rolls ``(+30, -30, 0)`` degrees about the
      approach axis (:data:`OBSTACLE_TARGET_ROLLS`). The arm holds its orientation, so
      only the last is reached; the others enter the policies' costs (minimum over
      targets) with their rotation term.

    The obstacle sphere's centre is ``paper_to_base(obstacle.x, obstacle.y, TARGET_Z)``:
    at the height of the start and the targets, so the end effector's plane of motion
    cuts the sphere through its equator (the hardest case, and every path stays planar).

    Args:
        scenario: the scenario.
        targets_per_goal: 1 or 3; default 3 when the scenario has an obstacle, else 1.
    Raises:
        ValueError: ``targets_per_goal`` not None, 1 or 3.
    """
    if targets_per_goal is None:
        targets_per_goal = 1 if scenario.obstacle is None else 3
    if isinstance(targets_per_goal, bool) or targets_per_goal not in (1, 3):
        raise ValueError(f"targets_per_goal: expected None, 1 or 3, got {targets_per_goal!r}")
    rolls = (0.0,) if targets_per_goal == 1 else OBSTACLE_TARGET_ROLLS
    goals = tuple(_goal(x, y, rolls) for x, y in scenario.goals)
    if scenario.obstacle is None:
        return Scene(goals=goals, obstacle_center=None, obstacle_radius=0.0)
    ob = scenario.obstacle
    return Scene(
        goals=goals,
        obstacle_center=frame.paper_to_base(ob.x, ob.y, frame.TARGET_Z),
        obstacle_radius=ob.radius,
    )
