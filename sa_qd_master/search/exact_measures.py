"""Measures that are functions of the scenario parameters, computed without an episode.

A surrogate-assisted search predicts only what needs an episode (the assessment,
rationality, collision); the measures below are computed exactly from ``params``, batched:

- ``goal_distance`` (BC1): distance from the human goal (goal 0) to the nearest other goal
  [m], ``sa_qd_assist.core.measures.goal_distance``;
- ``human_variation`` (BC2): root sum of squares of the disturbances [m],
  ``core.measures.human_variation``;
- ``objects_x_distance``: ``|goal x - obstacle x|`` [m], ``core.measures.objects_lateral_distance``.

Each function takes ``params (n, dim)`` of the space's encoding and returns ``(n,)``; they
agree with the scalar definitions of ``core/measures.py`` to rounding (tested).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sa_qd_master.search.spaces import BehaviourSpace, GoalsEncoding, ObstacleEncoding

__all__ = ["exact_measure_functions", "model_features", "param_groups"]

MeasureFn = Callable[[np.ndarray], np.ndarray]


def _goal_distance(n_goals: int) -> MeasureFn:
    def fn(params: np.ndarray) -> np.ndarray:
        g0 = params[:, 0:2]
        others = [np.hypot(params[:, 2 * i] - g0[:, 0], params[:, 2 * i + 1] - g0[:, 1])
                  for i in range(1, n_goals)]
        return np.min(np.stack(others, axis=1), axis=1)
    return fn


def _human_variation(first: int) -> MeasureFn:
    def fn(params: np.ndarray) -> np.ndarray:
        return np.sqrt(np.sum(params[:, first:] ** 2, axis=1))
    return fn


def _objects_x_distance(params: np.ndarray) -> np.ndarray:
    return np.abs(params[:, 0] - params[:, 1])


def exact_measure_functions(space: BehaviourSpace) -> dict[int, MeasureFn]:
    """``{axis index: fn(params (n, dim)) -> (n,)}`` for the axes of ``space`` that are
    functions of the parameters; the other axes (rationality, collision) need an episode."""
    enc = space.encoding
    out: dict[int, MeasureFn] = {}
    for axis, name in enumerate(space.measure_names):
        if name == "goal_distance" and isinstance(enc, GoalsEncoding) and enc.n_goals >= 2:
            out[axis] = _goal_distance(enc.n_goals)
        elif name == "human_variation":
            out[axis] = _human_variation(int(np.count_nonzero(enc.env_mask)))
        elif name == "objects_x_distance" and isinstance(enc, ObstacleEncoding):
            out[axis] = _objects_x_distance
    return out


def param_groups(space: BehaviourSpace) -> dict[int, np.ndarray]:
    """``{axis: indices of the parameters its exact measure reads}`` (the exact axes only)."""
    enc = space.encoding
    n_env = int(np.count_nonzero(enc.env_mask))
    groups: dict[int, np.ndarray] = {}
    for axis in exact_measure_functions(space):
        name = space.measure_names[axis]
        if name == "human_variation":
            groups[axis] = np.arange(n_env, enc.dim)
        elif name == "goal_distance":
            groups[axis] = np.arange(0, 2 * enc.n_goals)
        else:  # objects_x_distance
            groups[axis] = np.arange(0, 2)
    return groups


def model_features(space: BehaviourSpace, params: np.ndarray) -> np.ndarray:
    """Inputs of the surrogate model: ``(n, dim + k)`` = the parameters, every exact
    measure of the one table that applies to the encoding (also those that are not axes of
    the space), and the other goals' / the obstacle's position relative to the human goal."""
    params = np.atleast_2d(np.asarray(params, dtype=float))
    enc = space.encoding
    n_env = int(np.count_nonzero(enc.env_mask))
    cols = [params, _human_variation(n_env)(params)[:, None]]
    if isinstance(enc, GoalsEncoding) and enc.n_goals >= 2:
        cols.append(_goal_distance(enc.n_goals)(params)[:, None])
        for i in range(1, enc.n_goals):
            cols.append(params[:, 2 * i:2 * i + 2] - params[:, 0:2])
    if isinstance(enc, ObstacleEncoding):
        cols.append((params[:, 0] - params[:, 1])[:, None])
        cols.append(_objects_x_distance(params)[:, None])
    return np.hstack(cols)
