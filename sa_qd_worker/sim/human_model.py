"""The paper's simulated user: a proportional controller towards disturbed waypoints.

Waypoints (7,3), base frame [m]: ``w0`` = the end effector's start
(``frame.start_position()``), ``w1..w5`` equidistant (by arc length) on the nominal path
from the start to the goal target, each shifted laterally by its disturbance, and
``w6`` = the goal target. The nominal path is the straight segment; with an obstacle, the
authors' waypoints: the straight ones, each moved sideways in 1 cm steps until the segment
from the previous one clears the sphere padded by 2 cm, on the shorter side, ties to base
``-Y`` (:func:`sa_qd_assist.policies.obstacle_detour.user_waypoints`; the robot's detour ties
to ``+Y``); with ``advance_rule="proximity"`` (sa-qd's user before issue 11) the shortest
path wrapping around the sphere (:mod:`sa_qd_assist.policies.obstacle_path`). The goal
target is the human goal's only target, or with several targets the one with the shortest
(obstacle-aware) path from the start (ties -> the lowest index).

Lateral shift: paper ``x`` is lateral, so a disturbance ``d`` adds ``+d`` to the paper
``x`` of the waypoint, i.e. ``paper_to_base(d, 0) - paper_to_base(0, 0)`` = ``-d`` on base
``Y``. Start, targets and obstacle centre share the height ``frame.TARGET_Z``, so all
waypoints are at that height.

Command (``act``), reference constants: ``u = 10 * (w - ee)`` with ``w`` the current
waypoint, ``u_z = 0``, ``u`` clipped to norm 0.25, then ``* 0.2`` (user input scaling):
at most 0.05 m/s. Rotation is zero. Output: (6,) twist ``[vx, vy, vz, wx, wy, wz]``
[m/s, rad/s], base frame.

Waypoint advance rules (``advance_rule``, :data:`ADVANCE_RULES`):

``"reference-near"`` (the default): the reference rule below, and a waypoint also counts as
reached once the end effector is within :data:`ADVANCE_RADIUS` (2 cm) of it horizontally
(the unscaled command falls below ``HUMAN_GAIN * ADVANCE_RADIUS``). Why not the exact
reference: its user creeps up to each waypoint when nothing pushes the end effector past it
in depth (the proportional command decays as ``exp(-2 t)`` and it waits for 0.5 mm), so under
direct teleoperation, e.g. blending below confidence 0.4, it times out on its own: measured
(``scripts/studies/outcome_classes.py``, 300 random 2-goal scenarios, seed 0) ``blend-timid`` reaches
79 / times out without a wrong-goal belief 122 (23 of them stalls) with ``"reference"``,
298 / 1 with ``"reference-near"``; with ``ho`` 235 / 0 and 264 / 0, and no deadlock with
either (the old ``"proximity"`` rule: 42; docs/results.md has every row). The authors'
code only ran blending with one goal, where its confidence is 1 and the robot always pushes.

``"reference"``: exactly the rule of the authors' own code (icaros-usc/dsas,
``ada_assistance_policy/AdaHandler.py``, the simulated-user branch of
``old_execute_policy``, around line 358; its comment calls it the rule of the earlier
work). The command of this tick is computed towards the current waypoint ``w_i`` first;
then, unless ``w_i`` is the goal target, the index advances by one (at most one per tick)
for the next tick when

* the end effector has passed ``w_i`` in depth: ``w_i.X < ee.X`` (the reference tests its
  world x, the depth axis; paper ``y``/depth is base ``+X`` here, :mod:`sa_qd_assist.core.frame`), or
* the unscaled command (``10 * (w_i - ee)``, ``z = 0``, clipped at 0.25, before the 0.2
  input scaling) has norm below :data:`REFERENCE_ADVANCE_SPEED` = 0.005, i.e. the end
  effector is within 0.5 mm of ``w_i`` horizontally.

``"proximity"``: the rule sa-qd used before issue 11, kept as a named option. Before each
command the current intermediate waypoint ``w_i`` is passed when

* the end effector is within 2 cm of it, horizontally (the user cannot command height,
  so a height gap never blocks the advance), or
* the end effector is past it along the path: ``(ee - w_i) . s_i > 0``, with ``s_i`` the
  horizontal unit direction of the segment ``w_{i-1} -> w_i`` arriving at it, i.e. the
  end effector has crossed the line through ``w_i`` perpendicular to that segment.
  A zero-length segment has no direction; then only the 2 cm rule applies.

  Measured (``scripts/studies/outcome_classes.py``, random 2-goal scenarios, ``ho``): this rule
  produces ``timeout-deadlock`` episodes that the reference rule does not produce on the
  same scenarios, so those time-outs are the simulated user's, not the assistance's
  (docs/results.md).

With ``"proximity"`` several waypoints may be passed in one call. With either rule the
final goal target is never skipped: once it is current the user keeps steering towards it.
"""

from __future__ import annotations

import math

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import Scenario
from sa_qd_assist.core.scene import Scene
from sa_qd_assist.policies import obstacle_detour, obstacle_path

__all__ = [
    "ADVANCE_RADIUS",
    "ADVANCE_RULES",
    "DEFAULT_ADVANCE_RULE",
    "HUMAN_CLIP_NORM",
    "HUMAN_GAIN",
    "N_INTERMEDIATE",
    "REFERENCE_ADVANCE_SPEED",
    "USER_TRANSLATION_SCALE",
    "SimulatedHuman",
    "select_target",
]

#: Proportional gain of the simulated user [1/s before scaling].
HUMAN_GAIN: float = 10.0
#: Norm at which the unscaled command is clipped.
HUMAN_CLIP_NORM: float = 0.25
#: User translation input scaling of the reference teleop handler.
USER_TRANSLATION_SCALE: float = 0.2
#: Horizontal distance within which a waypoint counts as reached [m].
ADVANCE_RADIUS: float = 0.02
#: Reference rule: advance when the unscaled command's norm is below this.
REFERENCE_ADVANCE_SPEED: float = 0.005
#: The waypoint-advance rules (see the module doc); the first is the default.
ADVANCE_RULES: tuple[str, ...] = ("reference-near", "reference", "proximity")
DEFAULT_ADVANCE_RULE: str = ADVANCE_RULES[0]
#: Number of intermediate (disturbed) waypoints.
N_INTERMEDIATE: int = 5


def _path_length(a: np.ndarray, b: np.ndarray, scene: Scene) -> float:
    if scene.obstacle_center is None:
        return float(np.linalg.norm(b - a))
    return obstacle_path.shortest_path_length(a, b, scene.obstacle_center, scene.obstacle_radius)


def select_target(start: np.ndarray, scene: Scene, goal_index: int) -> np.ndarray:
    """The target of goal ``goal_index`` with the shortest path from ``start``.

    Args:
        start (np.ndarray): (3,) start position [m], base frame.
        scene: the scene (its obstacle, if any, is avoided).
        goal_index: index of the goal.
    Returns:
        (3,) target position [m] (ties -> the lowest target index).
    """
    targets = scene.goals[goal_index].targets
    lengths = [_path_length(np.asarray(start, dtype=np.float64), t, scene) for t in targets]
    return targets[int(np.argmin(lengths))].copy()


class SimulatedHuman:
    """Deterministic simulated user following disturbed waypoints (see module doc).

    Args:
        scenario: gives the human goal index and the 5 disturbances [m].
        scene: base-frame scene built from ``scenario`` (goal targets, obstacle).
        advance_rule: one of :data:`ADVANCE_RULES` (default ``"reference-near"``).
        start: (3,) [m, base frame] where the user's path starts (the arm's start);
            default ``frame.start_position()``.
    Raises:
        ValueError: the scene's number of goals differs from the scenario's, or an
            unknown ``advance_rule``.
    """

    def __init__(self, scenario: Scenario, scene: Scene, *,
                 advance_rule: str = DEFAULT_ADVANCE_RULE, start: np.ndarray | None = None,
                 noise_std: float = 0.0, seed: int = 0) -> None:
        if not (math.isfinite(noise_std) and 0.0 <= noise_std <= 1.0):
            raise ValueError(f"noise_std: expected a value in [0, 1] m/s, got {noise_std!r}")
        #: a stochastic user (a study's ``[user.stochastic]``): per-tick Gaussian noise of this std
        #: [m/s] on the commanded horizontal velocity, drawn from ``default_rng(seed)``; 0 = the
        #: paper's deterministic user (no draw at all)
        self.noise_std = float(noise_std)
        self._rng = np.random.default_rng(seed) if noise_std > 0.0 else None
        if advance_rule not in ADVANCE_RULES:
            raise ValueError(f"advance_rule: expected one of {', '.join(ADVANCE_RULES)}, "
                             f"got {advance_rule!r}")
        self.advance_rule = advance_rule
        # "reference-near": the reference rule, and a waypoint within ADVANCE_RADIUS counts as
        # reached (the unscaled command is HUMAN_GAIN * distance below the clip)
        self._advance_speed = (HUMAN_GAIN * ADVANCE_RADIUS if advance_rule == "reference-near"
                               else REFERENCE_ADVANCE_SPEED)
        if scene.n_goals != scenario.n_goals:
            raise ValueError(
                f"scene: expected {scenario.n_goals} goals (the scenario's), got {scene.n_goals}"
            )
        start = frame.start_position() if start is None else np.array(start, dtype=np.float64)
        if start.shape != (3,) or not np.all(np.isfinite(start)):
            raise ValueError(f"start: expected 3 finite values [m], got {start.tolist()}")
        target = select_target(start, scene, scenario.human_goal)
        fractions = np.arange(N_INTERMEDIATE + 2) / (N_INTERMEDIATE + 1)  # 0, 1/6, ..., 1
        if scene.obstacle_center is None:
            nominal = start + fractions[:, None] * (target - start)
        elif advance_rule == "proximity":  # sa-qd's user before issue 11: the wrapping path
            c, r = scene.obstacle_center, scene.obstacle_radius
            nominal = obstacle_path.points_along_path(start, target, c, r, fractions)
        else:  # the authors' waypoints: straight, repaired sideways (ties to -Y)
            c, r = scene.obstacle_center, scene.obstacle_radius
            nominal = np.array(obstacle_detour.user_waypoints(
                tuple(start.tolist()), tuple(target.tolist()), tuple(np.asarray(c, dtype=float).tolist()),
                float(r), N_INTERMEDIATE))
        nominal[0], nominal[-1] = start, target
        # lateral shift: +d on paper x, through the (affine) frame map
        lateral = frame.paper_to_base(1.0, 0.0, 0.0) - frame.paper_to_base(0.0, 0.0, 0.0)
        waypoints = nominal.copy()
        waypoints[1:-1] += np.asarray(scenario.disturbances)[:, None] * lateral[None, :]
        # horizontal unit direction of the segment arriving at each waypoint (row 0 unused)
        seg = np.zeros_like(waypoints)
        seg[1:] = np.diff(waypoints, axis=0)
        seg[:, 2] = 0.0
        norms = np.linalg.norm(seg, axis=1, keepdims=True)
        seg = np.divide(seg, norms, out=np.zeros_like(seg), where=norms > 1e-12)
        for arr in (nominal, waypoints, seg):
            arr.setflags(write=False)
        self._nominal = nominal
        self._waypoints = waypoints
        self._segment_dirs = seg
        self._target = target
        self._index = 1
        # Per-tick state as Python floats; the norms and dot products are numpy's
        # (np.linalg.norm(v) is sqrt(v.dot(v)), a BLAS ddot, whose rounding differs from a
        # Python sum of products), taken on a preallocated (3,) buffer whose z stays 0.
        self._wp: list[list[float]] = waypoints.tolist()
        self._buf = np.zeros(3)

    @property
    def waypoints(self) -> np.ndarray:
        """(7,3) read-only waypoints [m], base frame: start, 5 disturbed, goal target."""
        return self._waypoints

    @property
    def nominal_waypoints(self) -> np.ndarray:
        """(7,3) waypoints before the disturbances [m], base frame."""
        return self._nominal

    @property
    def goal_target(self) -> np.ndarray:
        """(3,) the goal target the user heads for [m], base frame (= ``waypoints[-1]``)."""
        return self._target.copy()

    @property
    def waypoint_index(self) -> int:
        """Index into ``waypoints`` of the current waypoint, 1..6 (6 = the goal target)."""
        return self._index

    @property
    def current_target(self) -> np.ndarray:
        """(3,) current waypoint [m], base frame."""
        return self._waypoints[self._index].copy()

    def reset(self) -> None:
        """Restart from the first intermediate waypoint."""
        self._index = 1

    def _advance(self, x: float, y: float) -> None:
        """Pass the waypoints due for the end effector at horizontal position (x, y) [m]."""
        last = len(self._wp) - 1
        buf = self._buf
        while self._index < last:
            wx, wy, _ = self._wp[self._index]
            buf[0], buf[1] = x - wx, y - wy  # buf[2] stays 0: horizontal offset
            near = math.sqrt(buf.dot(buf)) <= ADVANCE_RADIUS
            if not (near or buf.dot(self._segment_dirs[self._index]) > 0.0):  # near or past
                break
            self._index += 1

    def act(self, ee_pos: np.ndarray) -> np.ndarray:
        """Command a twist towards the current waypoint, advancing it by the rule.

        ``"proximity"``: advance first (possibly several waypoints), then command.
        ``"reference"``: command towards the current waypoint, then advance by at most one
        for the next tick (see the module doc).

        Args:
            ee_pos (np.ndarray): (3,) end-effector position [m], base frame.
        Returns:
            (6,) twist [m/s, rad/s], base frame; translation norm <= 0.05 m/s, vertical
            and rotational components zero.
        Raises:
            ValueError: ``ee_pos`` not a finite (3,) array.
        """
        ee = np.asarray(ee_pos, dtype=np.float64)
        if ee.shape != (3,) or not all(map(math.isfinite, ee.tolist())):
            raise ValueError(
                f"ee_pos: expected a finite (3,) array, got shape {ee.shape} {ee.tolist()}"
            )
        x, y, _ = ee.tolist()
        return np.array(self.command(x, y))

    def command(self, x: float, y: float) -> tuple[float, float, float, float, float, float]:
        """:meth:`act` for the end effector's horizontal position ``(x, y)`` [m], base frame,
        given as finite Python floats (not checked): the twist as a 6-tuple [m/s, rad/s]."""
        reference = self.advance_rule != "proximity"
        if not reference:
            self._advance(x, y)
        wx, wy, _ = self._wp[self._index]
        buf = self._buf
        cx, cy = HUMAN_GAIN * (wx - x), HUMAN_GAIN * (wy - y)
        buf[0], buf[1] = cx, cy  # the command, vertical component 0
        norm = math.sqrt(buf.dot(buf))
        if norm > HUMAN_CLIP_NORM:
            k = HUMAN_CLIP_NORM / norm
            cx, cy = cx * k, cy * k
            norm = HUMAN_CLIP_NORM
        if reference and self._index < len(self._wp) - 1 and \
                (wx < x or norm < self._advance_speed):
            self._index += 1
        if self._rng is not None:
            nx, ny = self._rng.normal(0.0, self.noise_std, 2).tolist()
            return (USER_TRANSLATION_SCALE * cx + nx, USER_TRANSLATION_SCALE * cy + ny, 0.0, 0.0, 0.0, 0.0)
        return (USER_TRANSLATION_SCALE * cx, USER_TRANSLATION_SCALE * cy, 0.0, 0.0, 0.0, 0.0)
