"""Shared autonomy via hindsight optimization (Javdani et al.), reference constants.

(Over 500 lines on purpose: the per-goal evaluator that HO and blending share holds both
obstacle models on the scalar per-tick path, whose float operations are kept in one place so
that results stay bit-identical.)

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
4-vectors): the inputs are validated once, in ``act`` (:func:`act_inputs`), the targets,
their normalised quaternions and the cost constants are prepared once per episode, in
``reset`` (:class:`GoalEvaluator`), and the scalar fast paths of :mod:`sa_qd_assist.policies.costs` and
:mod:`sa_qd_assist.policies.obstacle_path` evaluate the same formulas in the same order as their
vectorised counterparts. :class:`TickEvaluation` arrays are only built when asked for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from sa_qd_assist.policies import costs, obstacle_detour, obstacle_path
from sa_qd_assist.policies.goal_predictor import MAX_PROB_ANY_GOAL, GoalPredictor

if TYPE_CHECKING:  # pragma: no cover
    from sa_qd_assist.core.scene import Scene

#: Default potential-field margin outside the obstacle sphere [m] and its top speed [m/s].
OBSTACLE_MARGIN: float = 0.02
OBSTACLE_PUSH_SPEED: float = 0.05
#: Within ``radius + path margin + ROBOT_ONLY_EXTRA`` of the sphere's centre the user's twist is
#: dropped and the robot's action alone moves the arm, with no push (the reference:
#: ``AssistancePolicy.get_assisted_action``, icaros-usc/dsas AssistancePolicy.py ~166:
#: ``dist <= obstacle_radius + obstacle_padding + 0.02``; the paper: "the robot's motion is
#: determined only by the robot's policy").
ROBOT_ONLY_EXTRA: float = 0.02
#: How the value and the action go round an obstacle: ``"reference"`` (the authors'
#: ``HuberAssistancePolicyObstacle``: a lateral repair point recomputed every tick
#: (:mod:`~sa_qd_assist.policies.obstacle_detour`), the translation Huber switch at
#: :data:`OBSTACLE_DELTA_SWITCH`, Q without the user's action, no potential-field push) or
#: ``"wrap"`` (sa-qd's reading of the paper's text before issue 11: the shortest path
#: wrapping round the sphere, from the state after the user's action, and the push).
OBSTACLE_MODELS: tuple[str, ...] = ("reference", "wrap")
#: Translation Huber switch of the reference obstacle policy [m] (0.07 without an obstacle).
OBSTACLE_DELTA_SWITCH: float = 0.02


Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Twist = tuple[float, float, float, float, float, float]


def _as_vec(name: str, x: np.ndarray, n: int) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite values, got {a}")
    return a


def _as_floats(name: str, x: np.ndarray, n: int) -> tuple[float, ...]:
    """``x`` as a tuple of ``n`` finite Python floats (the checks of :func:`_as_vec`)."""
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {a.shape}")
    out = tuple(a.tolist())
    if not all(map(math.isfinite, out)):
        raise ValueError(f"{name}: expected finite values, got {a}")
    return out


def act_inputs(ee_pos, ee_quat, user_twist, dt) -> tuple[Vec3, Quat, Twist]:
    """Validate ``act`` arguments, as :func:`check_act_inputs`, into tuples of Python floats.

    Returns:
        ee_pos (3,), ee_quat (4,) normalised, user_twist (6,).
    Raises:
        ValueError: bad shape, non-finite values, a zero quaternion or dt <= 0.
    """
    p = _as_floats("ee_pos", ee_pos, 3)
    q = unit_quat(_as_floats("ee_quat", ee_quat, 4))
    u = _as_floats("user_twist", user_twist, 6)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: expected a finite value > 0 [s], got {dt!r}")
    return p, q, u


def unit_quat(q: tuple[float, ...]) -> Quat:
    """A finite xyzw 4-tuple of floats normalised (as ``act`` does); ValueError if it is zero."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n == 0.0:
        raise ValueError("ee_quat: expected a non-zero quaternion, got norm 0")
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def check_act_inputs(ee_pos, ee_quat, user_twist, dt) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate ``act`` arguments.

    Returns:
        float64 copies of ee_pos (3,), ee_quat (4,) normalised, user_twist (6,).
    Raises:
        ValueError: bad shape, non-finite values, a zero quaternion or dt <= 0.
    """
    p, q, u = act_inputs(ee_pos, ee_quat, user_twist, dt)
    return np.array(p), np.array(q), np.array(u)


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


class RawEvaluation(NamedTuple):
    """:class:`TickEvaluation` as Python lists (what the per-tick path passes around).

    Attributes:
        values, q_values: (n_goals,) floats. actions: (n_goals,) 6-tuples [m/s, rad/s].
        best_targets: (n_goals,) ints.
    """

    values: list[float]
    q_values: list[float]
    actions: list[Twist]
    best_targets: list[int]

    def to_arrays(self) -> TickEvaluation:
        """The same evaluation as numpy arrays."""
        return TickEvaluation(
            np.array(self.values, dtype=np.float64),
            np.array(self.q_values, dtype=np.float64),
            np.array(self.actions, dtype=np.float64).reshape(len(self.actions), 6),
            np.array(self.best_targets, dtype=np.int64),
        )


def _goal_action(trans: costs.HuberTerm, rot: costs.HuberTerm, d: float, u: Vec3,
                 r: tuple[float, float, float, float]) -> Twist:
    """A goal's robot action (6,): translation ``-grad V = V'(d) * u / 40`` damped within 2 cm
    (``d`` [m], ``u`` unit direction), rotation ``V'(theta) * axis / 0.05`` damped within
    pi/12 (``r`` = rotation vector components and angle ``theta`` [rad])."""
    ux, uy, uz = u
    rx, ry, rz, th = r
    gain = trans.slope(d) / costs.ROBOT_TRANSLATION_COST_MULTIPLIER
    damp = min(1.0, d / costs.TRANSLATION_DAMPING_DISTANCE)
    if th > 0.0:
        ax, ay, az = rx / th, ry / th, rz / th
    else:
        ax = ay = az = 0.0
    slope = rot.slope(th)
    rot_damp = min(1.0, th / costs.ROTATION_DAMPING_ANGLE)
    m = costs.ROBOT_ROTATION_COST_MULTIPLIER
    return (gain * ux * damp, gain * uy * damp, gain * uz * damp,
            slope * ax / m * rot_damp, slope * ay / m * rot_damp, slope * az / m * rot_damp)


class GoalEvaluator:
    """Per-target V, Q and action of every goal of a scene (shared by HO and blending).

    Args:
        scene: the scene (goals with target poses, optional obstacle sphere), base frame.
        linear: keep the reference's near-goal linear cost zone.
        action_apply_time: time the user's twist is applied to predict the next state [s].
        obstacle_aware: use the sphere-wrapping path when the scene has an obstacle.
        obstacle_margin: potential-field margin outside the sphere [m].
        obstacle_push_speed: potential-field top speed [m/s].
        path_margin: margin added to the sphere radius for the wrapping path, and the
            padding of the reference detour [m].
        obstacle_model: one of :data:`OBSTACLE_MODELS`.
    Raises:
        ValueError: a scene without goals or with badly shaped targets, an unknown model.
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
        path_margin: float = obstacle_path.DEFAULT_MARGIN,
        obstacle_model: str = "reference",
    ) -> None:
        if obstacle_model not in OBSTACLE_MODELS:
            raise ValueError(f"obstacle_model: expected one of {', '.join(OBSTACLE_MODELS)}, "
                             f"got {obstacle_model!r}")
        goals = tuple(scene.goals)
        if len(goals) < 1:
            raise ValueError("scene.goals: expected at least 1 goal, got 0")
        #: per goal, its targets as (position 3-tuple [m], unit xyzw quaternion 4-tuple, end half
        #: of the wrapping path or None): the per-episode constants of the scalar per-tick path
        self._goal_targets: list[list[tuple[Vec3, Quat, obstacle_path.PathEnd | None]]] = []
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
            q = q / np.linalg.norm(q, axis=1, keepdims=True)
            q = q / np.sqrt(np.sum(q * q, axis=1, keepdims=True))  # again, as rotation_vector_between did per tick
            self._goal_targets.append(
                [(tuple(tk), tuple(qk), None) for tk, qk in zip(t.tolist(), q.tolist(), strict=True)])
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
        self._trans = costs.translation_term(linear=self.linear, apply_time=self.apply_time)
        self._rot = costs.rotation_term(linear=self.linear, apply_time=self.apply_time)
        self._center: Vec3 | None = None
        if self.obstacle_center is not None:
            self._center = tuple(self.obstacle_center.tolist())
        #: sphere radius inflated by the path margin [m]
        self._path_radius = self.obstacle_radius + float(path_margin)
        self._padding = float(path_margin)
        #: the authors' obstacle policy (lateral repair point) instead of the wrapping path
        self.reference_obstacle = self.use_obstacle and obstacle_model == "reference"
        self._trans_obstacle = costs.HuberTerm(
            costs.TRANSLATION_LINEAR_MULTIPLIER, OBSTACLE_DELTA_SWITCH, costs.TRANSLATION_CONSTANT_ADD, 1.0,
            linear=self.linear, apply_time=self.apply_time)
        # each target's end half of the wrapping paths, once per episode
        if self.use_obstacle and not self.reference_obstacle:
            self._goal_targets = [
                [(t, tq, obstacle_path.path_end(t, self._center, self._path_radius)) for t, tq, _ in targets]
                for targets in self._goal_targets
            ]

    # -- per tick, scalar
    def _evaluate(self, p: Vec3, q: Quat, u: Twist) -> RawEvaluation:
        """V, Q and action of every goal for one tick (already validated inputs, see
        :func:`act_inputs`): ``p`` (3,) [m], ``q`` (4,) unit xyzw, ``u`` (6,) [m/s, rad/s]."""
        if self.reference_obstacle:
            return self._evaluate_reference_obstacle(p, q)
        T = self.apply_time
        trans, rot = self._trans, self._rot
        use_obstacle, center, path_radius = self.use_obstacle, self._center, self._path_radius
        pa = (p[0] + u[0] * T, p[1] + u[1] * T, p[2] + u[2] * T)  # after the user's action
        qa = costs.rotate_quat_tuple(q, (u[3], u[4], u[5]), T)
        same_rotation = qa is q  # no rotation commanded: the angles after = the angles now
        q_conj = (-q[0], -q[1], -q[2], q[3])
        qa_conj = (-qa[0], -qa[1], -qa[2], qa[3])
        if use_obstacle:  # the start halves of the paths from p and from pa, shared by all targets
            start_now = obstacle_path.path_start(p, center, path_radius)
            start_after = obstacle_path.path_start(pa, center, path_radius)
        values: list[float] = []
        q_values: list[float] = []
        actions: list[Twist] = []
        best_targets: list[int] = []
        for targets in self._goal_targets:
            best_v = 0.0
            for k, (t, tq, end) in enumerate(targets):
                # V at the current state
                if use_obstacle:
                    d_now = obstacle_path.split_path(start_now, end, p, t, center, path_radius).length()
                else:
                    dx, dy, dz = t[0] - p[0], t[1] - p[1], t[2] - p[2]
                    d_now = math.sqrt(dx * dx + dy * dy + dz * dz)
                r_now = costs.rotation_vector_tuple(tq, q_conj)
                th_now = r_now[3]
                v = trans.value(d_now) + rot.value(th_now)
                if k > 0 and not v < best_v:  # the first target with the lowest V wins (numpy.argmin)
                    continue
                # Q (and, below, the action) from the state after the user's action: best target only
                path_after = None
                if use_obstacle:
                    path_after = obstacle_path.split_path(start_after, end, pa, t, center, path_radius)
                    d_after = path_after.length()
                else:
                    dx, dy, dz = t[0] - pa[0], t[1] - pa[1], t[2] - pa[2]
                    d_after = math.sqrt(dx * dx + dy * dy + dz * dz)
                r_after = r_now if same_rotation else costs.rotation_vector_tuple(tq, qa_conj)
                th_after = r_after[3]
                qv = trans.cost(d_now) + rot.cost(th_now) + trans.value(d_after) + rot.value(th_after)
                best_v, best_q, best_k = v, qv, k
                best = (t, d_after, r_after, path_after)
            t, d_after, (rx, ry, rz, th_after), path_after = best
            # translation: -grad V = V'(d) * (direction towards the target), / 40, damped
            if use_obstacle:
                ux, uy, uz = path_after.direction()
            else:
                dx, dy, dz = t[0] - pa[0], t[1] - pa[1], t[2] - pa[2]
                n = math.sqrt(dx * dx + dy * dy + dz * dz)
                ux, uy, uz = (dx / n, dy / n, dz / n) if n > 0.0 else (0.0, 0.0, 0.0)
            actions.append(_goal_action(trans, rot, d_after, (ux, uy, uz), (rx, ry, rz, th_after)))
            values.append(best_v)
            q_values.append(best_q)
            best_targets.append(best_k)
        return RawEvaluation(values, q_values, actions, best_targets)

    def _evaluate_reference_obstacle(self, p: Vec3, q: Quat) -> RawEvaluation:
        """:meth:`_evaluate` with the authors' obstacle policy (``HuberAssistancePolicyObstacle``):
        per target, the path length through the repair point (or straight when clear) for V,
        Q = cost + V at the same state (the user's action is not applied), the translation
        action towards the repair point (away from the centre when inside the unpadded
        sphere), the rotation from the current orientation."""
        trans, rot, center, radius = self._trans_obstacle, self._rot, self._center, self.obstacle_radius
        padding = self._padding
        q_conj = (-q[0], -q[1], -q[2], q[3])
        cx, cy, cz = p[0] - center[0], p[1] - center[1], p[2] - center[2]
        dc = math.sqrt(cx * cx + cy * cy + cz * cz)
        inside = dc < radius
        values: list[float] = []
        q_values: list[float] = []
        actions: list[Twist] = []
        best_targets: list[int] = []
        for targets in self._goal_targets:
            best_v = 0.0
            for k, (t, tq, _) in enumerate(targets):
                aim, d = obstacle_detour.detour_target(p, t, center, radius, padding)
                r_now = costs.rotation_vector_tuple(tq, q_conj)
                th = r_now[3]
                v = trans.value(d) + rot.value(th)
                if k > 0 and not v < best_v:
                    continue
                best_v, best_q, best_k = v, trans.cost(d) + rot.cost(th) + v, k
                best = (aim, r_now)
            aim, (rx, ry, rz, th) = best
            if inside:  # collided: straight out, away from the centre
                dx, dy, dz, n = cx, cy, cz, dc
            else:
                dx, dy, dz = aim[0] - p[0], aim[1] - p[1], aim[2] - p[2]
                n = math.sqrt(dx * dx + dy * dy + dz * dz)
            ux, uy, uz = (dx / n, dy / n, dz / n) if n > 0.0 else (0.0, 0.0, 0.0)
            actions.append(_goal_action(trans, rot, n, (ux, uy, uz), (rx, ry, rz, th)))
            values.append(best_v)
            q_values.append(best_q)
            best_targets.append(best_k)
        return RawEvaluation(values, q_values, actions, best_targets)

    def _push(self, p: Vec3) -> Vec3 | None:
        """Potential-field translation [m/s] at ``p`` (3-tuple); None when there is none (no
        obstacle, or the reference obstacle model, which has no push)."""
        if not self.use_obstacle or self.reference_obstacle:
            return None
        c = self._center
        diff = (p[0] - c[0], p[1] - c[1], p[2] - c[2])
        dist = math.sqrt(diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2])
        if dist >= self.obstacle_radius + self.margin:
            return None
        if dist == 0.0:
            diff, dist = (0.0, 0.0, 1.0), 1.0  # at the centre: push up (arbitrary, fixed)
        gain = (
            min(1.0, (self.obstacle_radius + self.margin - dist) / self.margin)
            if self.margin > 0
            else 1.0
        )
        k = self.push_speed * gain
        return (k * diff[0] / dist, k * diff[1] / dist, k * diff[2] / dist)

    # -- array interface
    def evaluate(
        self, ee_pos: np.ndarray, ee_quat: np.ndarray, user_twist: np.ndarray
    ) -> TickEvaluation:
        """V, Q and action of every goal for one tick.

        Args:
            ee_pos: (3,) [m]; ee_quat: (4,) unit xyzw; user_twist: (6,) [m/s, rad/s]; all
                already validated (see :func:`check_act_inputs`).
        """
        raw = self._evaluate(
            tuple(np.asarray(ee_pos, dtype=np.float64).tolist()),
            tuple(np.asarray(ee_quat, dtype=np.float64).tolist()),
            tuple(np.asarray(user_twist, dtype=np.float64).tolist()),
        )
        return raw.to_arrays()

    def obstacle_push(self, ee_pos: np.ndarray) -> np.ndarray:
        """(6,) potential-field twist away from the sphere's centre [m/s]; zeros without one."""
        out = np.zeros(6)
        push = self._push(tuple(np.asarray(ee_pos, dtype=np.float64).tolist()))
        if push is not None:
            out[:3] = push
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
        check_policy_params(action_apply_time, obstacle_margin, obstacle_push_speed, path_margin)
        if obstacle_model not in OBSTACLE_MODELS:
            raise ValueError(f"obstacle_model: expected one of {', '.join(OBSTACLE_MODELS)}, "
                             f"got {obstacle_model!r}")
        self.obstacle_model = obstacle_model
        self.path_margin = float(path_margin)
        self.linear = bool(linear)
        self.action_apply_time = float(action_apply_time)
        self.obstacle_aware = bool(obstacle_aware)
        self.max_prob = float(max_prob)
        self.obstacle_margin = float(obstacle_margin)
        self.obstacle_push_speed = float(obstacle_push_speed)
        self.name = name if name is not None else ("ho" if self.linear else "ho-nolinear")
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
        return np.array(self.act_floats(*act_inputs(ee_pos, ee_quat, user_twist, dt)), dtype=np.float64)

    def act_floats(self, p: Vec3, q: Quat, u: Twist) -> list[float]:
        """:meth:`act` on validated Python floats (see :func:`act_inputs`): ``p`` (3,) [m],
        ``q`` (4,) unit xyzw (:func:`unit_quat`), ``u`` (6,) [m/s, rad/s] -> twist (6,) list.

        Raises:
            RuntimeError: called before ``reset``.
        """
        if self._evaluator is None or self._predictor is None:
            raise RuntimeError("act() called before reset(scene)")
        ev = self._evaluator._evaluate(p, q, u)
        prob = self._predictor.update_lists(ev.q_values, ev.values)
        self._last_raw, self._last = ev, None
        # sum_g p(g) a_g / sum_g p(g) + user twist (+ obstacle push); sums from 0.0 in goal
        # order, as the builtin sum() (whose int 0 start also turns a -0.0 into 0.0)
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
        push = self._evaluator._push(p)
        if push is not None:
            twist[0] += push[0]
            twist[1] += push[1]
            twist[2] += push[2]
        return twist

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
        if self._last is None and self._last_raw is not None:
            self._last = self._last_raw.to_arrays()
        return self._last


def check_policy_params(
    action_apply_time: float,
    obstacle_margin: float,
    obstacle_push_speed: float,
    path_margin: float = obstacle_path.DEFAULT_MARGIN,
) -> None:
    """Validate shared policy parameters; raises ValueError naming the bad one."""
    if not action_apply_time > 0:
        raise ValueError(f"action_apply_time: expected > 0 [s], got {action_apply_time!r}")
    if not obstacle_margin >= 0:
        raise ValueError(f"obstacle_margin: expected >= 0 [m], got {obstacle_margin!r}")
    if not obstacle_push_speed >= 0:
        raise ValueError(f"obstacle_push_speed: expected >= 0 [m/s], got {obstacle_push_speed!r}")
    if not (math.isfinite(path_margin) and path_margin >= 0):
        raise ValueError(f"path_margin: expected a finite value >= 0 [m], got {path_margin!r}")
