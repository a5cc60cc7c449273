"""Shared autonomy via hindsight optimization (Javdani et al.), reference constants.

Per control tick, for every goal and each of its target poses:

* ``V`` at the current state: translation value of the distance ``d`` plus rotation value of the
  angle to the target orientation (:mod:`sa_qd_assist.policies.costs`);
* ``Q`` = per-step cost at the current state + ``V`` at the state reached by applying the
  user's twist for ``action_apply_time`` (0.1 s);
* per goal the target with the lowest ``V`` gives the goal's ``V``, ``Q`` and action;
* the goal predictor is updated with ``(Q, V)`` (before the action is computed, as in the
  reference);
* per-target action: ``-dQ/d(robot action) = -grad V(after user action)`` divided by
  ``ROBOT_TRANSLATION_COST_MULTIPLIER`` (40) for translation and
  ``ROBOT_ROTATION_COST_MULTIPLIER`` (0.05) for rotation, scaled by ``d / 0.02`` inside 2 cm
  and ``theta / (pi/12)`` inside pi/12 (both measured after the user's action);
* output: ``sum_g p(g) a_g / sum_g p(g) + user twist`` (+ the obstacle push, below); with an
  obstacle, within ``radius + path margin + ROBOT_ONLY_EXTRA`` (0.02) of its centre the
  robot's action alone (no user twist, no push), as the reference.

Obstacle-aware (``obstacle_aware=True`` and ``scene.obstacle_center`` is not None): ``d`` is the
length of the shortest path around the sphere (:func:`obstacle_path.shortest_path_length`) and
the translation action points along :func:`obstacle_path.next_direction`, both from the
position after the user's action; the path avoids the sphere of ``scene.obstacle_radius``
inflated by ``obstacle_path.DEFAULT_MARGIN`` (0.02 m, that module's default). In addition a
potential-field push away from the centre is added when the end effector is within
``radius + obstacle_margin`` (default 0.02 m) of the centre, at the speed
``obstacle_push_speed * clip((radius + margin - dist) / margin, 0, 1)`` (default up to
0.05 m/s, reached on the sphere's surface and inside it), computed at the current
end-effector position.

The reference applies its per-step cost and apply time per control tick regardless of the
tick's length, so ``dt`` does not enter the computation (it is checked, > 0): the evidence per
second grows with the control rate (40 Hz in the reference teleop).

Speed: ``act`` runs 10^6-10^7 times per search, on 1-3 goals of 1-3 targets, so the per-tick
path works on Python floats and tuples (numpy's per-call overhead dominates on 3- and
4-vectors): the inputs are validated once, in ``act``
(:func:`~sa_qd_assist.policies.inputs.act_inputs`), the targets, their normalised quaternions
and the cost constants are prepared once per episode, in ``reset``
(:class:`~sa_qd_assist.policies.goal_evaluator.GoalEvaluator`), and the scalar fast paths of
:mod:`sa_qd_assist.core.quaternion`, :mod:`sa_qd_assist.policies.costs` and
:mod:`sa_qd_assist.policies.obstacle_path` evaluate the same formulas in the same order as their
vectorised counterparts. :class:`TickEvaluation` arrays are only built when asked for.
"""

from __future__ import annotations

import math

import numpy as np

from sa_qd_assist.policies import costs, obstacle_path
from sa_qd_assist.policies.goal_evaluator import (  # noqa: F401  (GoalEvaluator etc. re-exported)
    OBSTACLE_DELTA_SWITCH,
    OBSTACLE_MARGIN,
    OBSTACLE_MODELS,
    OBSTACLE_PUSH_SPEED,
    ROBOT_ONLY_EXTRA,
    GoalEvaluator,
    RawEvaluation,
    TickEvaluation,
)
from sa_qd_assist.policies.goal_policy import GoalPolicy
from sa_qd_assist.policies.goal_predictor import MAX_PROB_ANY_GOAL
from sa_qd_assist.policies.inputs import (  # noqa: F401  (re-exported: the old import paths)
    Quat,
    Twist,
    Vec3,
    act_inputs,
    check_act_inputs,
    check_policy_params,
    unit_quat,
)


class HindsightPolicy(GoalPolicy):
    """Hindsight-optimization assistance (policy interface of ``docs/design.md``).

    Args:
        linear: keep the near-goal linear cost zone (``'ho'``); False gives ``'ho-nolinear'``.
        action_apply_time: time the user's twist is applied to predict the next state [s].
        obstacle_aware: sphere-wrapping value, direction and potential-field push when the
            scene has an obstacle.
        max_prob: goal predictor cap on any goal's probability.
        obstacle_margin: potential-field margin outside the sphere [m].
        obstacle_push_speed: potential-field top speed [m/s].
        path_margin: margin added to the sphere radius for the wrapping path [m] (default
            2 cm, the simulated human's; 0 wraps the sphere itself).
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
        path_margin: float = obstacle_path.DEFAULT_MARGIN,
        obstacle_model: str = "reference",
        name: str | None = None,
    ) -> None:
        super().__init__(linear=linear, action_apply_time=action_apply_time, obstacle_aware=obstacle_aware,
                         max_prob=max_prob, obstacle_margin=obstacle_margin,
                         obstacle_push_speed=obstacle_push_speed, path_margin=path_margin,
                         obstacle_model=obstacle_model,
                         name=name if name is not None else ("ho" if bool(linear) else "ho-nolinear"))

    def _command(self, p: Vec3, u: Twist, ev: RawEvaluation, prob: list[float]) -> list[float]:
        """``sum_g p(g) a_g / sum_g p(g) + user twist`` (+ obstacle push); the robot's action
        alone within the robot-only zone of the obstacle."""
        # sums from 0.0 in goal order, as the builtin sum() (whose int 0 start also turns a
        # -0.0 into 0.0)
        total = sum(prob)
        t0 = t1 = t2 = t3 = t4 = t5 = 0.0
        for pg, (a0, a1, a2, a3, a4, a5) in zip(prob, ev.actions, strict=True):
            t0 += pg * a0
            t1 += pg * a1
            t2 += pg * a2
            t3 += pg * a3
            t4 += pg * a4
            t5 += pg * a5
        ev_ = self._evaluator
        if ev_.use_obstacle:
            c = ev_._center
            dx, dy, dz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
            if math.sqrt(dx * dx + dy * dy + dz * dz) <= ev_._path_radius + ROBOT_ONLY_EXTRA:
                return np.array([t0 / total, t1 / total, t2 / total,
                                 t3 / total, t4 / total, t5 / total], dtype=np.float64)
        twist = [t0 / total + u[0], t1 / total + u[1], t2 / total + u[2],
                 t3 / total + u[3], t4 / total + u[4], t5 / total + u[5]]
        push = ev_._push(p)
        if push is not None:
            twist[0] += push[0]
            twist[1] += push[1]
            twist[2] += push[2]
        return twist
