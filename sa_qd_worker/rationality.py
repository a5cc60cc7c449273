"""BC3: the MAP rationality coefficient beta of the simulated user (draft)."""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from sa_qd_assist import obstacle_path
from sa_qd_assist.scene import Scene
from sa_qd_worker.human_model import SimulatedHuman
from sa_qd_worker.scenario import Scenario

BETA_GRID: np.ndarray = np.linspace(0.0, 1000.0, 101)
N_DIRECTIONS: int = 72
LENGTH_UNIT: float = 1.0


def _ring(u: np.ndarray, n: int) -> np.ndarray:
    ang = 2.0 * np.pi * np.arange(n) / n
    c, s = np.cos(ang), np.sin(ang)
    out = np.empty((n, 3))
    out[:, 0] = c * u[0] - s * u[1]
    out[:, 1] = s * u[0] + c * u[1]
    out[:, 2] = u[2]
    return out


def beta_log_posterior(waypoints, goal, *, betas=BETA_GRID, n_directions=N_DIRECTIONS, length_unit=LENGTH_UNIT,
                       obstacle_center=None, obstacle_radius=0.0):
    w = np.asarray(waypoints, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    betas = np.asarray(betas, dtype=np.float64)
    log_post = np.full(betas.shape, -np.log(len(betas)))
    for i in range(len(w) - 2):
        x, u = w[i], w[i + 1] - w[i]
        cand = x + _ring(u, n_directions)
        if obstacle_center is None:
            dist = np.linalg.norm(cand - g, axis=1)
        else:
            dist = np.array([obstacle_path.shortest_path_length(p, g, obstacle_center, obstacle_radius) for p in cand])
        q = (-np.linalg.norm(u) - dist) / length_unit
        logits = betas[:, None] * q[None, :]
        log_post += logits[:, 0] - logsumexp(logits, axis=1)
    return log_post - logsumexp(log_post)


def rationality(scenario: Scenario, scene: Scene, *, betas=BETA_GRID, n_directions=N_DIRECTIONS,
                length_unit=LENGTH_UNIT) -> float:
    human = SimulatedHuman(scenario, scene)
    lp = beta_log_posterior(human.waypoints, human.goal_target, betas=betas, n_directions=n_directions,
                            length_unit=length_unit, obstacle_center=scene.obstacle_center,
                            obstacle_radius=scene.obstacle_radius)
    return float(np.asarray(betas)[int(np.argmax(lp))])
