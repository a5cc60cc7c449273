"""Per-goal V, Q and robot action of a scene at one control tick (shared by HO and blending).

The formulas are those of :mod:`~sa_qd_assist.policies.hindsight` (its module doc); both
obstacle models are on the scalar per-tick path here, in one place, so that the float
operations and thus the results stay the same for every policy that uses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from sa_qd_assist.policies import costs, obstacle_detour, obstacle_path
from sa_qd_assist.policies.inputs import Quat, Twist, Vec3, as_vec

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
            None if center is None else as_vec("scene.obstacle_center", center, 3)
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
                already validated (see :func:`~sa_qd_assist.policies.inputs.check_act_inputs`).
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
