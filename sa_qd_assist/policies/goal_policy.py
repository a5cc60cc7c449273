"""The lifecycle shared by the goal-inference policies (hindsight optimization, blending).

:class:`GoalPolicy` holds the shared constructor parameters, makes a fresh
:class:`~sa_qd_assist.policies.goal_evaluator.GoalEvaluator` and
:class:`~sa_qd_assist.policies.goal_predictor.GoalPredictor` on ``reset``, and per tick
evaluates every goal, updates the belief and hands both to the subclass's :meth:`_command`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sa_qd_assist.policies import costs, obstacle_path
from sa_qd_assist.policies.base import PolicyBase
from sa_qd_assist.policies.goal_evaluator import (
    OBSTACLE_MARGIN,
    OBSTACLE_MODELS,
    OBSTACLE_PUSH_SPEED,
    GoalEvaluator,
    RawEvaluation,
    TickEvaluation,
)
from sa_qd_assist.policies.goal_predictor import MAX_PROB_ANY_GOAL, GoalPredictor
from sa_qd_assist.policies.inputs import Quat, Twist, Vec3, check_policy_params

if TYPE_CHECKING:  # pragma: no cover
    from sa_qd_assist.core.scene import Scene


class GoalPolicy(PolicyBase):
    """A policy that infers the user's goal (policy interface of ``docs/design.md``).

    Args:
        linear: keep the near-goal linear cost zone.
        action_apply_time: time the user's twist is applied to predict the next state [s].
        obstacle_aware: take the scene's obstacle into account (value, direction, push).
        max_prob: goal predictor cap on any goal's probability.
        obstacle_margin: potential-field margin outside the sphere [m].
        obstacle_push_speed: potential-field top speed [m/s].
        path_margin: margin added to the sphere radius for the wrapping path, and the padding
            of the reference detour [m] (default 2 cm, the simulated human's).
        obstacle_model: one of :data:`~sa_qd_assist.policies.goal_evaluator.OBSTACLE_MODELS`.
        name: policy name; default :attr:`default_name`.
    Raises:
        ValueError: action_apply_time <= 0, negative margin or speed, unknown obstacle model.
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
        check_policy_params(action_apply_time, obstacle_margin, obstacle_push_speed, path_margin)
        if obstacle_model not in OBSTACLE_MODELS:
            raise ValueError(f"obstacle_model: expected one of {', '.join(OBSTACLE_MODELS)}, "
                             f"got {obstacle_model!r}")
        super().__init__(name=name)
        self.obstacle_model = obstacle_model
        self.path_margin = float(path_margin)
        self.linear = bool(linear)
        self.action_apply_time = float(action_apply_time)
        self.obstacle_aware = bool(obstacle_aware)
        self.max_prob = float(max_prob)
        self.obstacle_margin = float(obstacle_margin)
        self.obstacle_push_speed = float(obstacle_push_speed)
        self._evaluator: GoalEvaluator | None = None
        self._predictor: GoalPredictor | None = None
        self._last_raw: RawEvaluation | None = None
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
            path_margin=self.path_margin,
            obstacle_model=self.obstacle_model,
        )
        self._predictor = GoalPredictor(self._evaluator.n_goals, max_prob=self.max_prob)
        self._last_raw = None
        self._last = None

    def _check_reset(self) -> None:
        if self._evaluator is None or self._predictor is None:
            raise RuntimeError("act() called before reset(scene)")

    def act_floats(self, p: Vec3, q: Quat, u: Twist, dt: float) -> list[float]:
        """One control tick on validated Python floats (see
        :func:`~sa_qd_assist.policies.inputs.act_inputs`): evaluate every goal, update the
        belief (before the command, as the reference), then :meth:`_command`.

        Args:
            p: (3,) [m]. q: (4,) unit xyzw. u: (6,) [m/s, rad/s]. dt: control period [s]
                (not used by the reference's per-tick constants).
        Returns:
            twist (6,) [m/s, rad/s], base frame.
        Raises:
            RuntimeError: called before ``reset``.
        """
        self._check_reset()
        ev = self._evaluator._evaluate(p, q, u)
        prob = self._predictor.update_lists(ev.q_values, ev.values)
        self._last_raw, self._last = ev, None
        return self._command(p, u, ev, prob)

    def _command(self, p: Vec3, u: Twist, ev: RawEvaluation, prob: list[float]) -> list[float]:
        """The robot twist (6,) of a tick from the goals' evaluation ``ev`` and the updated
        belief ``prob`` (n_goals,)."""
        raise NotImplementedError

    @property
    def belief(self) -> np.ndarray:
        """(n_goals,) goal probabilities; an empty (0,) array before ``reset``."""
        if self._predictor is None:
            return np.zeros(0)
        return self._predictor.probabilities

    @property
    def last_evaluation(self) -> TickEvaluation | None:
        """V, Q and per-goal actions of the last tick (None before the first ``act``)."""
        if self._last is None and self._last_raw is not None:
            self._last = self._last_raw.to_arrays()
        return self._last
