"""Shared autonomy via hindsight optimization (Javdani et al.), reference constants.

Per control tick, for every goal and each of its target poses:

* ``V`` at the current state: translation value of the distance ``d`` plus rotation value of the
  angle to the target orientation (:mod:`sa_qd_assist.costs`);
* ``Q`` = per-step cost at the current state + ``V`` at the state reached by applying the
  user's twist for ``action_apply_time`` (0.1 s);
* per goal the target with the lowest ``V`` gives the goal's ``V``, ``Q`` and action;
* the goal predictor is updated with ``(Q, V)`` (before the action is computed, as in the
  reference);
* per-target action: ``-dQ/d(robot action) = -grad V(after user action)`` divided by
  ``ROBOT_TRANSLATION_COST_MULTIPLIER`` (40) for translation and
  ``ROBOT_ROTATION_COST_MULTIPLIER`` (0.05) for rotation, scaled by ``d / 0.02`` inside 2 cm
  and ``theta / (pi/12)`` inside pi/12 (both measured after the user's action);
* output: ``sum_g p(g) a_g / sum_g p(g) + user twist`` (+ the obstacle push, below).

Obstacle-aware (``obstacle_aware=True`` and ``scene.obstacle_center`` is not None): ``d`` is the
length of the shortest path around the sphere (:func:`obstacle_path.shortest_path_length`) and
the translation action points along :func:`obstacle_path.next_direction`, both from the
position after the user's action; the path avoids the sphere of ``scene.obstacle_radius``
inflated by ``obstacle_path.DEFAULT_MARGIN`` (0.01 m, that module's default). In addition a
potential-field push away from the centre is added when the end effector is within
``radius + obstacle_margin`` (default 0.02 m) of the centre, at the speed
``obstacle_push_speed * clip((radius + margin - dist) / margin, 0, 1)`` (default up to
0.05 m/s, reached on the sphere's surface and inside it), computed at the current
end-effector position.

The reference applies its per-step cost and apply time per control tick regardless of the
tick's length, so ``dt`` does not enter the computation (it is checked, > 0): the evidence per
second grows with the control rate (40 Hz in the reference teleop).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sa_qd_assist import costs
from sa_qd_assist.goal_predictor import MAX_PROB_ANY_GOAL, GoalPredictor

if TYPE_CHECKING:  # pragma: no cover
    from sa_qd_assist.scene import Scene

#: Default potential-field margin outside the obstacle sphere [m] and its top speed [m/s].
OBSTACLE_MARGIN: float = 0.02
OBSTACLE_PUSH_SPEED: float = 0.05


def _as_vec(name: str, x: np.ndarray, n: int) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite values, got {a}")
    return a


def check_act_inputs(ee_pos, ee_quat, user_twist, dt) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate ``act`` arguments.

    Returns:
        float64 copies of ee_pos (3,), ee_quat (4,) normalised, user_twist (6,).
    Raises:
        ValueError: bad shape, non-finite values, a zero quaternion or dt <= 0.
    """
    p = _as_vec("ee_pos", ee_pos, 3)
    q = _as_vec("ee_quat", ee_quat, 4)
    if np.linalg.norm(q) == 0.0:
        raise ValueError("ee_quat: expected a non-zero quaternion, got norm 0")
    u = _as_vec("user_twist", user_twist, 6)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: expected a finite value > 0 [s], got {dt!r}")
    return p, q / np.linalg.norm(q), u


@dataclass(frozen=True)
class TickEvaluation:
    """Result of evaluating all goals at one control tick.

    Attributes:
        values: (n_goals,) V of each goal's best target at the current state.
        q_values: (n_goals,) Q of that target for the user's action.
        actions: (n_goals, 6) per-goal robot action [m/s, rad/s] (base frame).
        best_targets: (n_goals,) index of the target with the lowest V per goal.
    """

    values: np.ndarray
    q_values: np.ndarray
    actions: np.ndarray
    best_targets: np.ndarray


class GoalEvaluator:
    """Per-target V, Q and action of every goal of a scene (shared by HO and blending).

    Args:
        scene: the scene (goals with target poses, optional obstacle sphere), base frame.
        linear: keep the reference's near-goal linear cost zone.
        action_apply_time: time the user's twist is applied to predict the next state [s].
        obstacle_aware: use the sphere-wrapping path when the scene has an obstacle.
        obstacle_margin: potential-field margin outside the sphere [m].
        obstacle_push_speed: potential-field top speed [m/s].
    Raises:
        ValueError: a scene without goals or with badly shaped targets.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        linear: bool,
        action_apply_time: float,
        obstacle_aware: bool,
        obstacle_margin: float,
        obstacle_push_speed: float,
    ) -> None:
        goals = tuple(scene.goals)
        if len(goals) < 1:
            raise ValueError("scene.goals: expected at least 1 goal, got 0")
        self._targets: list[np.ndarray] = []
        self._quats: list[np.ndarray] = []
        for i, g in enumerate(goals):
            t = np.asarray(g.targets, dtype=np.float64)
            q = np.asarray(g.target_quats, dtype=np.float64)
            if t.ndim != 2 or t.shape[1] != 3 or t.shape[0] < 1:
                raise ValueError(
                    f"scene.goals[{i}].targets: expected shape (k, 3) with k >= 1, got {t.shape}"
                )
            if q.shape != (t.shape[0], 4):
                raise ValueError(
                    f"scene.goals[{i}].target_quats: expected ({t.shape[0]}, 4), got {q.shape}"
                )
            self._targets.append(t)
            self._quats.append(q / np.linalg.norm(q, axis=1, keepdims=True))
        self.n_goals = len(goals)
        self.linear = bool(linear)
        self.apply_time = float(action_apply_time)
        center = getattr(scene, "obstacle_center", None)
        self.obstacle_center = (
            None if center is None else _as_vec("scene.obstacle_center", center, 3)
        )
        self.obstacle_radius = float(getattr(scene, "obstacle_radius", 0.0))
        self.use_obstacle = bool(obstacle_aware) and self.obstacle_center is not None
        self.margin = float(obstacle_margin)
        self.push_speed = float(obstacle_push_speed)
        if self.use_obstacle:
            from sa_qd_assist import obstacle_path  # imported only when needed

            self._path = obstacle_path

    # -- translation distance and direction (Euclidean or around the sphere)
    def _distances(self, pos: np.ndarray, targets: np.ndarray) -> np.ndarray:
        if not self.use_obstacle:
            return np.linalg.norm(targets - pos, axis=1)
        c, r = self.obstacle_center, self.obstacle_radius
        return np.array([float(self._path.shortest_path_length(pos, t, c, r)) for t in targets])

    def _direction(self, pos: np.ndarray, target: np.ndarray) -> np.ndarray:
        if not self.use_obstacle:
            diff = target - pos
            n = float(np.linalg.norm(diff))
            return diff / n if n > 0.0 else np.zeros(3)
        return np.asarray(
            self._path.next_direction(pos, target, self.obstacle_center, self.obstacle_radius),
            dtype=np.float64,
        )

    def evaluate(
        self, ee_pos: np.ndarray, ee_quat: np.ndarray, user_twist: np.ndarray
    ) -> TickEvaluation:
        """V, Q and action of every goal for one tick.

        Args:
            ee_pos: (3,) [m]; ee_quat: (4,) unit xyzw; user_twist: (6,) [m/s, rad/s]; all
                already validated (see :func:`check_act_inputs`).
        """
        lin, T = self.linear, self.apply_time
        pos_after = ee_pos + user_twist[:3] * T
        quat_after = costs.rotate_quat(ee_quat, user_twist[3:], T)
        values = np.empty(self.n_goals)
        q_values = np.empty(self.n_goals)
        actions = np.zeros((self.n_goals, 6))
        best = np.empty(self.n_goals, dtype=np.int64)
        for g, (targets, quats) in enumerate(zip(self._targets, self._quats, strict=True)):
            d_now = self._distances(ee_pos, targets)
            d_after = self._distances(pos_after, targets)
            th_now = costs.quaternion_angle(ee_quat, quats)
            th_after = costs.quaternion_angle(quat_after, quats)
            v = costs.translation_value(d_now, linear=lin) + costs.rotation_value(
                th_now, linear=lin
            )
            q = (
                costs.translation_cost(d_now, linear=lin, apply_time=T)
                + costs.rotation_cost(th_now, linear=lin, apply_time=T)
                + costs.translation_value(d_after, linear=lin)
                + costs.rotation_value(th_after, linear=lin)
            )
            k = int(np.argmin(v))
            best[g], values[g], q_values[g] = k, v[k], q[k]
            # translation: -grad V = V'(d) * (direction towards the target), / 40, damped
            da = float(d_after[k])
            trans = (
                float(costs.translation_value_slope(da, linear=lin))
                / costs.ROBOT_TRANSLATION_COST_MULTIPLIER
            ) * self._direction(pos_after, targets[k])
            trans *= float(costs.damping_factor(da, costs.TRANSLATION_DAMPING_DISTANCE))
            # rotation: -grad V / 0.05, damped
            rot = (
                -costs.rotation_value_gradient(quat_after, quats[k], linear=lin)
                / costs.ROBOT_ROTATION_COST_MULTIPLIER
            )
            rot *= float(costs.damping_factor(th_after[k], costs.ROTATION_DAMPING_ANGLE))
            actions[g, :3], actions[g, 3:] = trans, rot
        return TickEvaluation(values, q_values, actions, best)

    def obstacle_push(self, ee_pos: np.ndarray) -> np.ndarray:
        """(6,) potential-field twist away from the sphere's centre [m/s]; zeros without one."""
        out = np.zeros(6)
        if not self.use_obstacle:
            return out
        diff = ee_pos - self.obstacle_center
        dist = float(np.linalg.norm(diff))
        if dist >= self.obstacle_radius + self.margin:
            return out
        if dist == 0.0:
            diff, dist = np.array([0.0, 0.0, 1.0]), 1.0  # at the centre: push up (arbitrary, fixed)
        gain = (
            min(1.0, (self.obstacle_radius + self.margin - dist) / self.margin)
            if self.margin > 0
            else 1.0
        )
        out[:3] = self.push_speed * gain * diff / dist
        return out


class HindsightPolicy:
    """Hindsight-optimization assistance (policy interface of ``docs/design.md``).

    Args:
        linear: keep the near-goal linear cost zone (``'ho'``); False gives ``'ho-nolinear'``.
        action_apply_time: time the user's twist is applied to predict the next state [s].
        obstacle_aware: sphere-wrapping value, direction and potential-field push when the
            scene has an obstacle.
        max_prob: goal predictor cap on any goal's probability.
        obstacle_margin: potential-field margin outside the sphere [m].
        obstacle_push_speed: potential-field top speed [m/s].
        name: policy name; default ``'ho'`` or ``'ho-nolinear'``.
    Raises:
        ValueError: action_apply_time <= 0, negative margin or speed.
    """

    def __init__(
        self,
        *,
        linear: bool = True,
        action_apply_time: float = costs.ACTION_APPLY_TIME,
        obstacle_aware: bool = True,
        max_prob: float = MAX_PROB_ANY_GOAL,
        obstacle_margin: float = OBSTACLE_MARGIN,
        obstacle_push_speed: float = OBSTACLE_PUSH_SPEED,
        name: str | None = None,
    ) -> None:
        check_policy_params(action_apply_time, obstacle_margin, obstacle_push_speed)
        self.linear = bool(linear)
        self.action_apply_time = float(action_apply_time)
        self.obstacle_aware = bool(obstacle_aware)
        self.max_prob = float(max_prob)
        self.obstacle_margin = float(obstacle_margin)
        self.obstacle_push_speed = float(obstacle_push_speed)
        self.name = name if name is not None else ("ho" if self.linear else "ho-nolinear")
        self._evaluator: GoalEvaluator | None = None
        self._predictor: GoalPredictor | None = None
        self._last: TickEvaluation | None = None

    def reset(self, scene: Scene) -> None:
        """Start an episode in ``scene``: uniform belief, no history."""
        self._evaluator = GoalEvaluator(
            scene,
            linear=self.linear,
            action_apply_time=self.action_apply_time,
            obstacle_aware=self.obstacle_aware,
            obstacle_margin=self.obstacle_margin,
            obstacle_push_speed=self.obstacle_push_speed,
        )
        self._predictor = GoalPredictor(self._evaluator.n_goals, max_prob=self.max_prob)
        self._last = None

    def act(
        self, ee_pos: np.ndarray, ee_quat: np.ndarray, user_twist: np.ndarray, dt: float
    ) -> np.ndarray:
        """One control tick.

        Args:
            ee_pos: (3,) end-effector position [m], base frame.
            ee_quat: (4,) end-effector orientation, xyzw, base frame.
            user_twist: (6,) user command [m/s, rad/s], base frame.
            dt: control period [s] (> 0; not used by the reference's per-tick constants).
        Returns:
            (6,) float64 robot twist [m/s, rad/s], base frame.
        Raises:
            RuntimeError: called before ``reset``.
            ValueError: badly shaped or non-finite inputs, dt <= 0.
        """
        if self._evaluator is None or self._predictor is None:
            raise RuntimeError("act() called before reset(scene)")
        p, q, u = check_act_inputs(ee_pos, ee_quat, user_twist, dt)
        ev = self._evaluator.evaluate(p, q, u)
        self._predictor.update(ev.q_values, ev.values)
        self._last = ev
        prob = self._predictor.probabilities
        twist = prob @ ev.actions / prob.sum() + u + self._evaluator.obstacle_push(p)
        return np.asarray(twist, dtype=np.float64)

    @property
    def belief(self) -> np.ndarray:
        """(n_goals,) goal probabilities; an empty (0,) array before ``reset``."""
        if self._predictor is None:
            return np.zeros(0)
        return self._predictor.probabilities

    @property
    def alpha(self) -> float:
        """Blending arbitration: not defined for hindsight optimization, always nan."""
        return float("nan")

    @property
    def last_evaluation(self) -> TickEvaluation | None:
        """V, Q and per-goal actions of the last tick (None before the first ``act``)."""
        return self._last


def check_policy_params(
    action_apply_time: float, obstacle_margin: float, obstacle_push_speed: float
) -> None:
    """Validate shared policy parameters; raises ValueError naming the bad one."""
    if not action_apply_time > 0:
        raise ValueError(f"action_apply_time: expected > 0 [s], got {action_apply_time!r}")
    if not obstacle_margin >= 0:
        raise ValueError(f"obstacle_margin: expected >= 0 [m], got {obstacle_margin!r}")
    if not obstacle_push_speed >= 0:
        raise ValueError(f"obstacle_push_speed: expected >= 0 [m/s], got {obstacle_push_speed!r}")
