"""BC3: the MAP rationality coefficient beta of the simulated user.

Reconstruction of the paper's "Human Rationality" measure (Fisac et al. 2018 style
Boltzmann model), with every choice it leaves open stated here.

Model. The user picks the action ``u`` at position ``x`` with
``P(u | x, g, beta) = exp(beta * Q(x, u)) / sum_{u'} exp(beta * Q(x, u'))`` and
``Q(x, u) = -|u| - V(x + u, g)``, ``V`` the distance to the goal target ``g``. The paper
writes ``exp(-beta * Q)`` together with ``Q = -|u| - |x + u - g|``; taken literally that
would make a rational user *increase* its distance to the goal, contradicting its own
sentence ("so that the user minimizes the distance to the goal"; beta -> inf = actions
exactly towards the goal). We keep ``Q`` as written (a negative cost, as in Fisac et al.)
and use ``exp(+beta * Q)``. With an obstacle, ``V`` is the obstacle-aware shortest-path
length (:func:`sa_qd_assist.policies.obstacle_path.shortest_path_length`), the value function the
paper's appendix uses; without one it is the Euclidean distance.

Observations. ``m + 1 = 6`` updates, at the start and at each intermediate waypoint:
``x = w_i`` and ``u = w_{i+1} - w_i`` for ``i = 0..5`` (``w`` the human model's (7,3)
waypoints, ``w_6`` the goal target). The action is the whole displacement the user
commands towards its next waypoint, in metres, unscaled (``LENGTH_UNIT = 1`` m; a
velocity times a fixed time step would only rescale beta).

Action set (normalisation). ``N_DIRECTIONS = 72`` actions of the same magnitude as ``u``:
``u`` rotated about the vertical axis by ``k * 5`` degrees, ``k = 0..71`` (``k = 0`` is the
actual action, so it is included exactly once; the user commands horizontal velocities
only). Because all candidates have the same ``|u|``, the ``-|u|`` term cancels.

Prior and estimate. Uniform prior over ``BETA_GRID`` = 101 values 0, 10, ..., 1000 (the
paper's ``beta in [0, 1000]``, 101 cells: each grid value falls in its own archive cell).
BC3 is the argmax of the posterior; ties (within 1e-12 in log probability) go to the
smallest beta. All in log space (``logsumexp``), so beta = 1000 is stable.

Scale (measured, numpy seed 0, uniform goals and disturbances): with ``u`` in metres the MAP
over 2,000 uniform random 2-goal scenarios hits 37 of the 101 cells, concentrated at low
beta (mode 40, median 60, 3 at 1000), and a 10,000-scenario random search covers 21.5 %
of the 25 x 101 BC1 x BC3 archive -- the paper reports 22.3 % for random search and
describes exactly this concentration on the low-rationality side. Alternatives measured
on the same 2,000 scenarios: centimetres collapse the MAP onto 0-20 (3 cells); a
unit-length action onto mostly 10-40 (20 cells, none at 1000); decimetres spread it over
82 cells but put 15 % at 1000. So no rescaling is applied. Using 72 fixed directions plus
the actual action instead of the anchored ring gives the same picture (37 cells).
"""

from __future__ import annotations

import functools

import numpy as np

from sa_qd_assist.core.scenario import Scenario
from sa_qd_assist.core.scene import Scene
from sa_qd_assist.policies import obstacle_path
from sa_qd_worker.sim.human_model import DEFAULT_ADVANCE_RULE, SimulatedHuman

__all__ = [
    "BETA_GRID",
    "LENGTH_UNIT",
    "N_DIRECTIONS",
    "beta_log_posterior",
    "candidate_actions",
    "map_beta",
    "rationality",
]

#: Discrete beta grid: 0, 10, ..., 1000 (101 values).
BETA_GRID: np.ndarray = np.linspace(0.0, 1000.0, 101)
BETA_GRID.setflags(write=False)
#: Number of same-magnitude candidate actions (every 360 / 72 = 5 degrees).
N_DIRECTIONS: int = 72
#: Length unit of Q [m]: Q is computed in metres.
LENGTH_UNIT: float = 1.0
#: Log-probability tolerance under which two grid values count as tied.
_TIE_TOL: float = 1e-12


def _logsumexp(a: np.ndarray, axis: int) -> np.ndarray:
    """``scipy.special.logsumexp(a, axis=axis)`` for a finite float64 array, same bits.

    The algorithm of scipy 1.17 (pinned in requirements.lock) with the same numpy operations
    in the same order, without its array-API dispatch (~0.1 ms a call): the maxima along
    ``axis`` are taken out of the sum (``log1p(sum exp(a - max) / m) + log(m) + max``, ``m``
    their count) and a non-finite result falls back to ``log(sum(exp(a)))``.
    tests/unit/test_rationality.py checks it against scipy.

    Args:
        a: float64 array, finite values. axis: the axis summed over.
    Returns:
        ``a`` without ``axis``.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        a_max = np.max(a, axis=axis, keepdims=True)
        is_max = a == a_max
        m = np.count_nonzero(is_max, axis=axis, keepdims=True).astype(a.dtype)  # scipy: a float sum of 0/1
        e = np.exp(a - a_max)
        np.putmask(e, is_max, 0.0)  # scipy sets the maxima to -inf before exp: exp(-inf - max) = 0.0
        s = np.sum(e, axis=axis, keepdims=True, dtype=a.dtype)
        s = np.where(s == 0, s, s / m)
        sgn = np.sign(s + 1) * np.sign(m)
        s = np.where(s < -1, -s - 2, s)
        out = np.log1p(s) + np.log(np.abs(m)) + a_max
        out[sgn < 0] = np.nan
        finite = np.isfinite(out)
        if not np.all(finite):  # scipy's fallback (never taken for finite ``a``)
            out = np.where(finite, out, np.log(np.sum(np.exp(a), axis=axis, keepdims=True)))
    return np.squeeze(out, axis=axis)


@functools.lru_cache(maxsize=8)
def _ring(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(cos, sin) (n,) of the angles ``2 pi k / n``, k = 0..n-1 (read-only, computed once per n)."""
    ang = 2.0 * np.pi * np.arange(n) / n
    c, s = np.cos(ang), np.sin(ang)
    c.setflags(write=False)
    s.setflags(write=False)
    return c, s


def candidate_actions(u: np.ndarray, n_directions: int = N_DIRECTIONS) -> np.ndarray:
    """``u`` rotated about the vertical axis by ``2 pi k / n``, ``k = 0..n-1``.

    Args:
        u (np.ndarray): (3,) actual action (displacement) [m]; row 0 of the result.
        n_directions (int): number of candidates, >= 2.
    Returns:
        (n,3) candidate actions [m], all with the norm of ``u`` (z kept).
    Raises:
        ValueError: bad shape or ``n_directions < 2``.
    """
    u = np.asarray(u, dtype=np.float64)
    if u.shape != (3,):
        raise ValueError(f"u: expected shape (3,), got {u.shape}")
    if isinstance(n_directions, bool) or int(n_directions) != n_directions or n_directions < 2:
        raise ValueError(f"n_directions: expected an integer >= 2, got {n_directions!r}")
    c, s = _ring(int(n_directions))
    out = np.empty((len(c), 3))
    out[:, 0] = c * u[0] - s * u[1]
    out[:, 1] = s * u[0] + c * u[1]
    out[:, 2] = u[2]
    return out


def beta_log_posterior(
    waypoints: np.ndarray,
    goal: np.ndarray,
    *,
    betas: np.ndarray = BETA_GRID,
    n_directions: int = N_DIRECTIONS,
    length_unit: float = LENGTH_UNIT,
    obstacle_center: np.ndarray | None = None,
    obstacle_radius: float = 0.0,
) -> np.ndarray:
    """Normalised log posterior over ``betas`` after one update per waypoint step.

    Args:
        waypoints (np.ndarray): (n,3) waypoints [m], n >= 2; updates at ``waypoints[:-1]``
            with ``u = waypoints[i+1] - waypoints[i]``.
        goal (np.ndarray): (3,) the user's goal target [m].
        betas (np.ndarray): (B,) rationality grid, finite, >= 0.
        n_directions (int): candidate actions per update (see :func:`candidate_actions`).
        length_unit (float): lengths are divided by it before ``Q`` [m], > 0.
        obstacle_center (np.ndarray | None): (3,) sphere centre [m]; with it ``V`` is the
            obstacle-aware path length.
        obstacle_radius (float): sphere radius [m].
    Returns:
        (B,) log posterior (uniform prior), ``logsumexp`` = 0.
    Raises:
        ValueError: bad shapes or parameters.
    """
    w = np.asarray(waypoints, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    b = np.asarray(betas, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 3 or w.shape[0] < 2:
        raise ValueError(f"waypoints: expected shape (n,3) with n >= 2, got {w.shape}")
    if g.shape != (3,):
        raise ValueError(f"goal: expected shape (3,), got {g.shape}")
    if b.ndim != 1 or b.size < 1 or not np.all(np.isfinite(b)) or np.any(b < 0):
        raise ValueError(
            f"betas: expected a non-empty (B,) array of finite values >= 0, got {b.tolist()}"
        )
    if not (np.isfinite(length_unit) and length_unit > 0):
        raise ValueError(f"length_unit: expected a finite value > 0, got {length_unit}")
    log_post = np.full(b.shape, -np.log(b.size))  # uniform prior
    for i in range(w.shape[0] - 1):
        x, u = w[i], w[i + 1] - w[i]
        cand = x + candidate_actions(u, n_directions)
        if obstacle_center is None:
            dist = np.linalg.norm(cand - g, axis=1)
        else:
            dist = obstacle_path.shortest_path_lengths(cand, g, obstacle_center, obstacle_radius)
        q = (-np.linalg.norm(u) - dist) / length_unit  # (K,), q[0] = the actual action
        logits = b[:, None] * q[None, :]
        log_post += logits[:, 0] - _logsumexp(logits, axis=1)
    return log_post - _logsumexp(log_post, axis=0)


def map_beta(log_posterior: np.ndarray, betas: np.ndarray = BETA_GRID) -> float:
    """The MAP beta; ties (within 1e-12) -> the smallest beta.

    Args:
        log_posterior (np.ndarray): (B,) log posterior.
        betas (np.ndarray): (B,) grid.
    Raises:
        ValueError: length mismatch.
    """
    lp = np.asarray(log_posterior, dtype=np.float64)
    b = np.asarray(betas, dtype=np.float64)
    if lp.shape != b.shape or lp.ndim != 1:
        raise ValueError(f"log_posterior: expected shape {b.shape} (the grid's), got {lp.shape}")
    return float(b[lp >= lp.max() - _TIE_TOL].min())


def rationality(
    scenario: Scenario,
    scene: Scene,
    *,
    betas: np.ndarray = BETA_GRID,
    n_directions: int = N_DIRECTIONS,
    length_unit: float = LENGTH_UNIT,
    advance_rule: str = DEFAULT_ADVANCE_RULE,
) -> float:
    """BC3 of a scenario: MAP beta of its simulated user's waypoints (see module doc).

    Args:
        scenario: the scenario (human goal, disturbances).
        scene: its base-frame scene (``build_scene(scenario)``).
        betas, n_directions, length_unit: see :func:`beta_log_posterior`.
        advance_rule: the simulated user's rule (its waypoints round an obstacle depend on it).
    Returns:
        beta, one of ``betas`` (in [0, 1000] for the default grid).
    """
    human = SimulatedHuman(scenario, scene, advance_rule=advance_rule)
    log_post = beta_log_posterior(
        human.waypoints,
        human.goal_target,
        betas=betas,
        n_directions=n_directions,
        length_unit=length_unit,
        obstacle_center=scene.obstacle_center,
        obstacle_radius=scene.obstacle_radius,
    )
    return map_beta(log_post, betas)
