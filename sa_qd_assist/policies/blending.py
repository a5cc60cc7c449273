"""Linear policy blending (Dragan & Srinivasa), as the authors' code ran it and as the paper's text reads.

Two semantics (``semantics``, :data:`BLEND_SEMANTICS`):

``"reference"`` (default; the authors' ``AdaAssistancePolicy.get_blend_action``): below the
confidence threshold (top - second probability <= 0.4; always above it with one goal) the
user's twist alone; else the hindsight-optimization command of the most probable goal
(its robot action plus the user's twist, or the robot action alone within the sphere's
robot-only zone) with only its x-y part blended: ``xy = alpha * ho_xy + (1 - alpha) * user_xy``,
the rest as hindsight optimization. Timid ``alpha = 1.5 * (conf - 0.4)`` up to 0.8, then 0.6;
aggressive: the hindsight command as it is. With the obstacle policy of the reference
(the lateral repair point, :mod:`~sa_qd_assist.policies.obstacle_detour`), so the user and
the robot may go round the sphere on opposite sides.

``"paper-text"`` (sa-qd's reading of the paper's text before issue 11, the policy
``blend-timid-paper``):

The belief comes from the same goal predictor updates as hindsight optimization (same Q and
V, from the user's twist). The robot's autonomous command is the hindsight-style per-goal
action (``-grad V / 40``, rotation ``/ 0.05``, damped inside 2 cm and pi/12; sphere-wrapping
direction when obstacle-aware) of the most probable goal (ties: the lowest goal index), plus
the potential-field push when near the obstacle. The push is part of the robot's command, so
it is scaled by ``alpha`` like the rest of it (the user's share is not corrected): this is the
blending the paper found unsafe near obstacles. Command = ``alpha * robot + (1 - alpha) * user``.

Arbitration on confidence = top probability - second probability (1 with one goal):
aggressive ``alpha = 1 if conf >= 0.4 else 0``; timid ``alpha = clip(1.5 * (conf - 0.4), 0, 0.6)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from sa_qd_assist.policies import costs, obstacle_path
from sa_qd_assist.policies.goal_evaluator import (
    OBSTACLE_MARGIN,
    OBSTACLE_PUSH_SPEED,
    ROBOT_ONLY_EXTRA,
    RawEvaluation,
)
from sa_qd_assist.policies.goal_policy import GoalPolicy
from sa_qd_assist.policies.goal_predictor import MAX_PROB_ANY_GOAL
from sa_qd_assist.policies.inputs import Twist, Vec3

if TYPE_CHECKING:  # pragma: no cover
    from sa_qd_assist.core.scene import Scene

BLEND_MODES: tuple[str, ...] = ("timid", "aggressive")
#: Blending semantics (see the module doc); the first is the default.
BLEND_SEMANTICS: tuple[str, ...] = ("reference", "paper-text")
#: Confidence from which the robot gets a share [-].
CONFIDENCE_THRESHOLD: float = 0.4
#: Timid slope [1/confidence] and cap.
TIMID_SLOPE: float = 1.5
TIMID_MAX_ALPHA: float = 0.6


def blend_alpha(confidence: float, mode: str) -> float:
    """Arbitration weight of the robot for a confidence in [0, 1].

    Args:
        confidence: top minus second goal probability.
        mode: ``'timid'`` or ``'aggressive'``.
    Returns:
        alpha in [0, 1]: aggressive 1 if confidence >= 0.4 else 0; timid
        ``clip(1.5 * (confidence - 0.4), 0, 0.6)`` (0 at 0.4, 0.15 at 0.5, 0.6 from 0.8 up).
    Raises:
        ValueError: unknown mode or non-finite confidence.
    """
    if mode not in BLEND_MODES:
        raise ValueError(f"mode: expected one of {BLEND_MODES}, got {mode!r}")
    c = float(confidence)
    if not math.isfinite(c):
        raise ValueError(f"confidence: expected a finite value, got {confidence!r}")
    if mode == "aggressive":
        return 1.0 if c >= CONFIDENCE_THRESHOLD else 0.0
    return min(max(TIMID_SLOPE * (c - CONFIDENCE_THRESHOLD), 0.0), TIMID_MAX_ALPHA)


def confidence_of(probabilities: np.ndarray) -> float:
    """Top minus second probability of a (n,) distribution; 1.0 when n == 1."""
    return _confidence(np.asarray(probabilities, dtype=np.float64).ravel().tolist())


def _confidence(p: Sequence[float]) -> float:
    """:func:`confidence_of` of a sequence of floats."""
    if len(p) == 1:
        return 1.0
    top, second = sorted(p, reverse=True)[:2]
    return top - second


class BlendingPolicy(GoalPolicy):
    """Linear policy blending (policy interface of ``docs/design.md``).

    Args:
        mode: ``'timid'`` or ``'aggressive'``.
        linear, action_apply_time, obstacle_aware, max_prob, obstacle_margin,
        obstacle_push_speed, path_margin, obstacle_model: as for
        :class:`~sa_qd_assist.policies.goal_policy.GoalPolicy`.
        semantics: one of :data:`BLEND_SEMANTICS` (module doc).
        name: policy name; default ``'blend-<mode>'``.
    Raises:
        ValueError: unknown mode or semantics, or bad parameters.
    """

    def __init__(
        self,
        *,
        mode: str = "timid",
        linear: bool = True,
        action_apply_time: float = costs.ACTION_APPLY_TIME,
        obstacle_aware: bool = True,
        max_prob: float = MAX_PROB_ANY_GOAL,
        obstacle_margin: float = OBSTACLE_MARGIN,
        obstacle_push_speed: float = OBSTACLE_PUSH_SPEED,
        path_margin: float = obstacle_path.DEFAULT_MARGIN,
        obstacle_model: str = "reference",
        semantics: str = "reference",
        name: str | None = None,
    ) -> None:
        if mode not in BLEND_MODES:
            raise ValueError(f"mode: expected one of {BLEND_MODES}, got {mode!r}")
        super().__init__(linear=linear, action_apply_time=action_apply_time, obstacle_aware=obstacle_aware,
                         max_prob=max_prob, obstacle_margin=obstacle_margin,
                         obstacle_push_speed=obstacle_push_speed, path_margin=path_margin,
                         obstacle_model=obstacle_model, name=name if name is not None else f"blend-{mode}")
        if semantics not in BLEND_SEMANTICS:
            raise ValueError(f"semantics: expected one of {', '.join(BLEND_SEMANTICS)}, got {semantics!r}")
        self.semantics = semantics
        self.mode = mode
        self._alpha = float("nan")

    def reset(self, scene: Scene) -> None:
        """Start an episode in ``scene``: uniform belief, alpha nan until the first ``act``."""
        super().reset(scene)
        self._alpha = float("nan")

    def _command(self, p: Vec3, u: Twist, ev: RawEvaluation, prob: list[float]) -> list[float]:
        """``alpha * robot + (1 - alpha) * user`` of the most probable goal's action (module doc)."""
        robot = list(ev.actions[prob.index(max(prob))])  # the first most probable goal (numpy.argmax)
        if self.semantics == "reference":
            return self._reference_blend(p, u, robot, _confidence(prob))
        push = self._evaluator._push(p)
        if push is not None:
            robot[0] += push[0]
            robot[1] += push[1]
            robot[2] += push[2]
        alpha = self._alpha = blend_alpha(_confidence(prob), self.mode)
        beta = 1.0 - alpha
        return [alpha * r + beta * uj for r, uj in zip(robot, u, strict=False)]  # both (6,)

    def _reference_blend(self, p: Vec3, u: Twist, robot: list[float], conf: float) -> list[float]:
        """The authors' blend (module doc) of the most probable goal's ``robot`` action (6,)."""
        if not conf > CONFIDENCE_THRESHOLD:  # direct teleoperation
            self._alpha = 0.0
            return list(u)
        ev = self._evaluator
        assisted = robot
        robot_only = False
        if ev.use_obstacle:
            c = ev._center
            dx, dy, dz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
            robot_only = math.sqrt(dx * dx + dy * dy + dz * dz) <= ev._path_radius + ROBOT_ONLY_EXTRA
        if not robot_only:
            assisted = [a + uj for a, uj in zip(robot, u, strict=True)]
        if self.mode == "aggressive":
            self._alpha = 1.0
            return assisted
        alpha = self._alpha = TIMID_SLOPE * (conf - CONFIDENCE_THRESHOLD) if conf <= 0.8 else TIMID_MAX_ALPHA
        assisted[0] = alpha * assisted[0] + (1.0 - alpha) * u[0]
        assisted[1] = alpha * assisted[1] + (1.0 - alpha) * u[1]
        return assisted

    @property
    def alpha(self) -> float:
        """Robot share of the last command (nan before the first ``act``)."""
        return self._alpha
