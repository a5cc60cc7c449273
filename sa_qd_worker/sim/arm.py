"""A robot arm in PyBullet, driven by Cartesian velocity commands: the Kinova JACO2 6-DOF
(j2s6s200, the default) or another :class:`~.robots.RobotSpec` (the Franka Panda, 7 joints).

World (one ``pybullet.DIRECT`` connection per :class:`JacoArm`; PyBullet world = the robot
**base frame** of :mod:`sa_qd_assist.core.frame`): the robot (:mod:`.arm_model`) at its base
position (JACO2: the origin) on a table, a pool of 3 bottles on the goal positions and a probe sphere at the obstacle's
centre, all scenery that never collides (:mod:`.arm_scenery`). The arm has no
self-collision. With nothing colliding, the kinematic and dynamic modes move the arm the same
way. End effector = the spec's ``ee_link`` (JACO2: ``j2s6s200_grasp_point``); joints off the
arm chain (the Panda's fingers) are held at their spec positions.

Control (:meth:`JacoArm.step`): a reference pose integrates the commanded twist (position
by ``v dt``, orientation by ``exp(w dt)``); each control tick computes

    xdot = [v + POSITION_GAIN (p_ref - p), w + ORIENTATION_GAIN rotvec(R_ref R^T)]
    qdot = J^T (J J^T + DLS_DAMPING^2 I)^-1 xdot

scaled down uniformly so that ``max |qdot_i| / limit_i <= VELOCITY_LIMIT_FRACTION``, and
holds ``qdot`` for the period (zero-order hold, as a real velocity interface does). The
reference never leads the arm by more than ``MAX_POSITION_ERROR`` / ``MAX_ORIENTATION_ERROR``
(anti-windup when the velocity limits bind).

* ``mode="kinematic"``: ``q += qdot dt`` once per control tick (exact for a held ``qdot``,
  so physics substeps would change nothing; revolute joints clamped to their limits) and
  ``resetJointStatesMultiDof``; no ``stepSimulation``. Re-evaluating the Jacobian at every
  240 Hz substep instead was measured (scripts/benchmarks/bench_arm.py) to cut the max tracking error
  only from 0.026 to 0.018 mm (40 Hz control) at 6x the cost, so it is not done.
* ``mode="dynamic"``: gravity on, ``VELOCITY_CONTROL`` motors with the URDF efforts
  (JACO2: 40, 80, 40, 20, 20, 20 N m) as maximum forces (held joints: position motors), ``round(dt * physics_hz)``
  ``stepSimulation`` calls of ``1 / physics_hz`` s; default solver iterations.

Over 500 lines: one class holds the arm's construction and its per-tick path (``step_floats``,
``_control``: Python floats, no indirection); the model, scenery and start pose are modules.

Determinism: no randomness; :meth:`JacoArm.reset` restores the state saved once after
placing the arm at its start pose (``saveState``/``restoreState`` with
``deterministicOverlappingPairs=1``), so the same reset + step calls give bit-identical
poses within a process, across processes, and after any other episodes.
"""

from __future__ import annotations

import functools
import math
from types import TracebackType
from typing import Any

import numpy as np
import pybullet
from numpy.linalg import _umath_linalg

from sa_qd_assist.core.quaternion import quat_error_tuple, quat_exp_tuple, quat_multiply_tuple, quat_normalized_tuple
from sa_qd_worker.sim.arm_model import (
    ASSET_DIR,
    EE_LINK_NAME,
    JOINT_NAMES,
    URDF_PATH,
    fixed_link_poses,
    held_jacobian,
    hold_joints,
    load_robot,
    moving_link_poses,
)
from sa_qd_worker.sim.arm_scenery import (  # TABLE_*: still imported from here by ros/viz.py
    HULL_MARGIN,
    MAX_GOALS,
    TABLE_CENTER,
    TABLE_HALF_EXTENTS,
    Scenery,
    add_table,
    placement_of,
)
from sa_qd_worker.sim.robots import RobotSpec, resolve_robot
from sa_qd_worker.sim.sim_modes import SIM_MODES
from sa_qd_worker.sim.start_pose import START_SEED, solve_start_pose

__all__ = ["ASSET_DIR", "DLS_DAMPING", "EE_LINK_NAME", "HULL_MARGIN", "JOINT_NAMES", "MAX_GOALS", "MODES",
           "ORIENTATION_GAIN", "POSITION_GAIN", "START_SEED", "TABLE_CENTER", "TABLE_HALF_EXTENTS", "URDF_PATH",
           "VELOCITY_LIMIT_FRACTION", "JacoArm"]

#: Simulation modes.
MODES: tuple[str, ...] = SIM_MODES  # the one definition: sim_modes.py
#: Commanded joint speeds are scaled so that max |qdot_i| / limit_i <= this.
VELOCITY_LIMIT_FRACTION: float = 0.95
#: Feedback gains on the integrated reference [1/s].
POSITION_GAIN: float = 10.0
ORIENTATION_GAIN: float = 10.0
#: Damping of the least-squares Jacobian pseudo-inverse (units of J: m/rad and rad/rad).
DLS_DAMPING: float = 0.01
#: The reference is kept within this distance [m] / angle [rad] of the arm (anti-windup).
MAX_POSITION_ERROR: float = 0.02
MAX_ORIENTATION_ERROR: float = 0.2
#: Gravity [m/s^2] (dynamic mode).
GRAVITY: float = -9.81


def _solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for a (6, 6) float64 matrix and a (6,) float64 vector.

    Calls the LAPACK gufunc behind ``np.linalg.solve`` directly (the same routine, so the
    same bits) without its ~3 us of argument handling and ``errstate`` set-up. Only for
    well-conditioned ``a`` (the damped ``J J^T + DLS_DAMPING^2 I`` is positive definite):
    a singular matrix would give nan with a RuntimeWarning instead of ``LinAlgError``.
    """
    return _umath_linalg.solve1(a, b, signature="dd->d")


# ----------------------------------------------------------------------------- the arm
class JacoArm:
    """A robot arm (default the JACO2) on a table with bottles and an optional obstacle, one
    PyBullet client; n arm joints (JACO2 6, Panda 7).

    Args:
        mode: ``"kinematic"`` (joint velocities integrated and set, no dynamics) or
            ``"dynamic"`` (velocity motors, gravity, ``stepSimulation``).
        physics_hz: physics rate [Hz] (dynamic mode: ``round(dt * physics_hz)`` substeps
            per control period), >= 1.
        robot: a :class:`~.robots.RobotSpec` or a name of :data:`~.robots.ROBOTS` (default jaco2).
        start_position: (3,) [m, base frame] where the grasp point starts; default
            ``frame.start_position()`` (an experiment elsewhere passes its own, e.g. the
            3-D replica study).
    Raises:
        ValueError: unknown ``mode``, ``robot``, bad ``physics_hz`` or ``start_position``.
        RuntimeError: the robot does not load or the start pose could not be solved.

    Usage::

        with JacoArm(mode="kinematic") as arm:
            arm.reset(scene)
            arm.step(np.array([0.05, 0, 0, 0, 0, 0]), 1 / 40)
            pos, quat = arm.ee_pose()
    """

    def __init__(self, *, mode: str = "kinematic", physics_hz: int = 240, robot: RobotSpec | str | None = None,
                 start_position: np.ndarray | None = None) -> None:
        if mode not in MODES:
            raise ValueError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
        if (
            isinstance(physics_hz, bool)
            or not isinstance(physics_hz, (int, np.integer))
            or physics_hz < 1
        ):
            raise ValueError(f"physics_hz: expected an int >= 1, got {physics_hz!r}")
        if start_position is not None:
            start_position = np.array(start_position, dtype=np.float64)
            if start_position.shape != (3,) or not np.all(np.isfinite(start_position)):
                raise ValueError(f"start_position: expected 3 finite values [m], got {start_position.tolist()}")
        self._start_position = start_position
        self._mode = mode
        self._physics_hz = int(physics_hz)
        self._spec = resolve_robot(robot)
        self._cid: int | None = None
        cid = pybullet.connect(pybullet.DIRECT)
        if cid < 0:
            raise RuntimeError("pybullet.connect(DIRECT) failed")
        self._cid = cid
        try:
            self._build_world()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ construction
    def _build_world(self) -> None:
        cid = self._cid
        pybullet.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=cid)
        pybullet.setTimeStep(1.0 / self._physics_hz, physicsClientId=cid)
        pybullet.setGravity(
            0.0, 0.0, GRAVITY if self._mode == "dynamic" else 0.0, physicsClientId=cid
        )

        self._table = add_table(cid)  # the scenery: the table before the robot, the rest after it

        model = self._model = load_robot(cid, self._spec)
        self._robot = model.robot
        self._joints = model.joints
        self._root_link = model.root_link
        self._ee_link = model.ee_link
        self._limited, self._lower, self._upper = model.limited, model.lower, model.upper
        self._vlim = model.vlim
        self._forces = model.forces
        n = len(self._joints)
        self._limited_idx = [i for i in range(n) if self._limited[i]]
        self._lower_l = self._lower.tolist()
        self._upper_l = self._upper.tolist()
        self._inv_vlim = (1.0 / self._vlim).tolist()
        self._damping = (DLS_DAMPING * DLS_DAMPING) * np.eye(6)
        self._zeros_n = [0.0] * n
        self._last_dt: Any = None  # the control period last checked by step() [s], and its substeps
        self._n_sub = 0
        # Default PyBullet velocity motors off in both modes; dynamic mode sets its own.
        pybullet.setJointMotorControlArray(
            self._robot,
            self._joints,
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[0.0] * n,
            forces=[0.0] * n,
            physicsClientId=cid,
        )
        hold_joints(cid, model, motors=self._mode == "dynamic")
        if model.dof_columns is not None:  # held joints among the movable ones (Panda fingers)
            self._jacobian = functools.partial(held_jacobian, cid, model)  # type: ignore[method-assign]

        self._scenery = Scenery(cid)

        self._q_start = self._solve_start_pose()
        self._set_joint_state(self._q_start.tolist(), self._zeros_n)
        if self._mode == "dynamic":
            self._set_motors(np.zeros(n))
        self._saved_state = pybullet.saveState(physicsClientId=cid)
        self._restore()

    def _solve_start_pose(self) -> np.ndarray:
        """Joint angles (n,) [rad] putting the grasp point at the start pose (see :mod:`.start_pose`)."""
        return solve_start_pose(self._set_joint_state, self._ee_link_pose, self._jacobian,
                                self._limited, self._lower, self._upper, seed=self._spec.home_joints,
                                start_position=self._start_position)

    # ------------------------------------------------------------------ low level
    # Per-tick state is kept in Python floats (lists/tuples): on 3- and 6-vectors that is
    # several times faster than numpy, and step() runs ~10^3 times per episode.
    def _set_joint_state(self, q: list[float], qd: list[float]) -> None:
        """Set the joint angles (n,) [rad] and speeds (n,) [rad/s], lists of Python floats."""
        pybullet.resetJointStatesMultiDof(
            self._robot,
            self._joints,
            [[v] for v in q],
            [[v] for v in qd],
            physicsClientId=self._cid,
        )

    def _set_motors(self, qd: Any) -> None:
        pybullet.setJointMotorControlArray(
            self._robot,
            self._joints,
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[float(v) for v in qd],
            forces=self._forces,
            physicsClientId=self._cid,
        )

    def _ee_link_pose(self) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """Grasp-point position (3,) [m] and xyzw quaternion from the current joint state.

        Uses the link's COM frame (entries 0, 1 of getLinkState), which coincides with the
        link frame here and is returned in full double precision (entries 4, 5 are not).
        """
        state = pybullet.getLinkState(
            self._robot, self._ee_link, computeForwardKinematics=1, physicsClientId=self._cid
        )
        return np.array(state[0], dtype=np.float64), tuple(state[1])

    def _jacobian(self, q: list[float]) -> np.ndarray:
        """(6, n) geometric Jacobian [linear; angular] of the grasp point at ``q`` (n Python
        floats [rad]), base frame (a robot with held joints: :func:`.arm_model.held_jacobian`)."""
        lin, ang = pybullet.calculateJacobian(
            self._robot,
            self._ee_link,
            (0.0, 0.0, 0.0),
            q,
            self._zeros_n,
            self._zeros_n,
            physicsClientId=self._cid,
        )
        return np.array([*lin[0], *lin[1], *lin[2], *ang[0], *ang[1], *ang[2]]).reshape(6, -1)

    def _update_pose(self) -> None:
        state = pybullet.getLinkState(
            self._robot, self._ee_link, computeForwardKinematics=1, physicsClientId=self._cid
        )
        self._pos = state[0]
        self._quat = state[1]

    def _restore(self) -> None:
        """Back to the saved start state; reference = start pose."""
        pybullet.restoreState(stateId=self._saved_state, physicsClientId=self._cid)
        if self._mode == "dynamic":
            self._set_motors(self._zeros_n)
        self._q = self._q_start.tolist()
        self._qd = list(self._zeros_n)
        self._update_pose()
        self._p_ref = self._pos
        self._q_ref = self._quat

    def _check_open(self) -> None:
        if self._cid is None:
            raise RuntimeError("JacoArm used after close()")

    # ------------------------------------------------------------------ public API
    @property
    def mode(self) -> str:
        """``"kinematic"`` or ``"dynamic"``."""
        return self._mode

    @property
    def physics_hz(self) -> int:
        """Physics rate [Hz]."""
        return self._physics_hz

    @property
    def client_id(self) -> int:
        """The PyBullet physics client id of this arm."""
        self._check_open()
        return self._cid  # type: ignore[return-value]

    @property
    def robot_id(self) -> int:
        """PyBullet body id of the robot."""
        return self._robot

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the n actuated joints, base to wrist."""
        return self._model.joint_names

    @property
    def robot(self) -> RobotSpec:
        """The robot (its spec)."""
        return self._spec

    @property
    def base_pose(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The URDF root's pose in the scene (base) frame: ((x, y, z) [m], (x, y, z, w))."""
        return self._model.base_pose

    @property
    def start_joint_positions(self) -> np.ndarray:
        """(n,) joint angles [rad] of the start pose (a copy)."""
        return self._q_start.copy()

    @property
    def velocity_limits(self) -> np.ndarray:
        """(n,) joint speed limits [rad/s]; commands use <= VELOCITY_LIMIT_FRACTION of them."""
        return self._vlim.copy()

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower (n,), upper (n,)) joint angle limits [rad]; +-inf for continuous joints."""
        return self._lower.copy(), self._upper.copy()

    def reset(self, scene: Any) -> None:
        """Start an episode: robot back to the start pose, bottles and obstacle placed.

        Args:
            scene: a :class:`sa_qd_assist.core.scene.Scene` (duck-typed): ``goals`` (1..3 objects
                with ``position`` (3,) = bottle base on the table [m], base frame),
                ``obstacle_center`` ((3,) sphere centre [m] or None), ``obstacle_radius`` [m].
        Raises:
            ValueError: more than 3 goals, bad shapes, or a non-positive obstacle radius.
            RuntimeError: after close().
        """
        self._check_open()
        placement = placement_of(scene)  # checked before anything moves
        self._restore()
        self._scenery.place(placement)

    def step(self, twist: np.ndarray, dt: float) -> None:
        """Track a Cartesian velocity command of the grasp point for one control period.

        Args:
            twist: (6,) [vx, vy, vz [m/s], wx, wy, wz [rad/s]], base frame; the angular part
                is normally zero (orientation held at the reference).
            dt: control period [s], with ``round(dt * physics_hz) >= 1``.
        Raises:
            ValueError: ``twist`` not a finite (6,) array or bad ``dt``.
            RuntimeError: after close().
        """
        tw = np.asarray(twist, dtype=np.float64)
        tl = tw.tolist()
        if tw.shape != (6,) or not all(map(math.isfinite, tl)):
            self._check_open()
            raise ValueError(f"twist: expected a finite (6,) array, got {twist!r}")
        self.step_floats(tl, dt)

    def step_floats(self, twist: list[float], dt: float) -> None:
        """:meth:`step` for a twist given as 6 finite Python floats (not checked).

        Raises:
            ValueError: bad ``dt``. RuntimeError: after close().
        """
        self._check_open()
        if dt != self._last_dt:  # the same period at every tick: checked once
            self._last_dt, self._n_sub = self._check_period(dt)
        n_sub = self._n_sub
        dt = float(dt)
        vx, vy, vz, wx, wy, wz = twist

        qdot = self._control(vx, vy, vz, wx, wy, wz)
        if self._mode == "kinematic":
            q = [a + b * dt for a, b in zip(self._q, qdot, strict=False)]  # both (n,)
            lower, upper = self._lower_l, self._upper_l
            for i in self._limited_idx:  # revolute joints stop at their limits
                if q[i] < lower[i]:
                    q[i], qdot[i] = lower[i], 0.0
                elif q[i] > upper[i]:
                    q[i], qdot[i] = upper[i], 0.0
            self._q, self._qd = q, qdot
            pybullet.resetJointStatesMultiDof(  # as _set_joint_state(q, qdot)
                self._robot, self._joints, [[v] for v in q], [[v] for v in qdot], physicsClientId=self._cid
            )
        else:
            self._set_motors(qdot)
            for _ in range(n_sub):
                pybullet.stepSimulation(physicsClientId=self._cid)
            states = pybullet.getJointStates(self._robot, self._joints, physicsClientId=self._cid)
            self._q = [st[0] for st in states]
            self._qd = [st[1] for st in states]
        state = pybullet.getLinkState(  # as _update_pose()
            self._robot, self._ee_link, computeForwardKinematics=1, physicsClientId=self._cid
        )
        self._pos, self._quat = state[0], state[1]

        # Integrate the reference over the period.
        rx, ry, rz = self._p_ref
        self._p_ref = (rx + vx * dt, ry + vy * dt, rz + vz * dt)
        if wx != 0.0 or wy != 0.0 or wz != 0.0:
            self._q_ref = quat_normalized_tuple(
                quat_multiply_tuple(quat_exp_tuple(wx * dt, wy * dt, wz * dt), self._q_ref)
            )

    def _check_period(self, dt: Any) -> tuple[float, int]:
        """``(dt, n_sub)`` for a valid control period ``dt`` [s]; raises ValueError otherwise."""
        if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt: expected a finite period > 0 [s], got {dt!r}")
        n_sub = round(dt * self._physics_hz)
        if n_sub < 1:
            raise ValueError(
                f"dt: expected >= 0.5 / physics_hz = {0.5 / self._physics_hz:g} s, got {dt!r}"
            )
        return dt, n_sub

    def _control(
        self, vx: float, vy: float, vz: float, wx: float, wy: float, wz: float
    ) -> list[float]:
        """Joint velocities (n,) [rad/s] for the commanded twist from the current state."""
        px, py, pz = self._pos
        rx, ry, rz = self._p_ref
        ex, ey, ez = rx - px, ry - py, rz - pz
        n = math.sqrt(ex * ex + ey * ey + ez * ez)
        if n > MAX_POSITION_ERROR:  # anti-windup: pull the reference back towards the arm
            k = MAX_POSITION_ERROR / n
            ex, ey, ez = ex * k, ey * k, ez * k
            self._p_ref = (px + ex, py + ey, pz + ez)
        ox, oy, oz = quat_error_tuple(self._q_ref, self._quat)
        n = math.sqrt(ox * ox + oy * oy + oz * oz)
        if n > MAX_ORIENTATION_ERROR:
            k = MAX_ORIENTATION_ERROR / n
            ox, oy, oz = ox * k, oy * k, oz * k
            self._q_ref = quat_normalized_tuple(quat_multiply_tuple(quat_exp_tuple(ox, oy, oz), self._quat))
        kp, ko = POSITION_GAIN, ORIENTATION_GAIN
        xdot = np.array(
            [vx + kp * ex, vy + kp * ey, vz + kp * ez, wx + ko * ox, wy + ko * oy, wz + ko * oz]
        )
        jac = self._jacobian(self._q)
        a = jac @ jac.T
        a += self._damping
        qdot = (jac.T @ _solve(a, xdot)).tolist()
        ratio = max([abs(a) * b for a, b in zip(qdot, self._inv_vlim, strict=False)])  # both (n,)
        if ratio > VELOCITY_LIMIT_FRACTION:
            k = VELOCITY_LIMIT_FRACTION / ratio
            qdot = [a * k for a in qdot]
        return qdot

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Grasp-point pose, base frame: (position (3,) [m], xyzw quaternion (4,)), float64."""
        self._check_open()
        return np.array(self._pos, dtype=np.float64), np.array(self._quat, dtype=np.float64)

    def ee_pose_floats(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """:meth:`ee_pose` as tuples of Python floats: (position 3-tuple [m], xyzw 4-tuple)."""
        self._check_open()
        return self._pos, self._quat

    def reference_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The integrated reference being tracked: (position (3,) [m], xyzw quaternion (4,))."""
        self._check_open()
        return np.array(self._p_ref, dtype=np.float64), np.array(self._q_ref, dtype=np.float64)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q (n,) [rad], qd (n,) [rad/s]) of the actuated joints, float64 copies."""
        self._check_open()
        return np.array(self._q, dtype=np.float64), np.array(self._qd, dtype=np.float64)

    @property
    def root_link(self) -> str:
        """Name of the URDF's root link (JACO2 ``base``): it stays at :attr:`base_pose`."""
        return self._root_link

    def fixed_links(self) -> list[tuple[str, str, tuple[float, ...], tuple[float, ...]]]:
        """Every link attached by a fixed joint, with its pose in its parent's frame:
        ``[(parent name, link name, (x, y, z) [m], (x, y, z, w)), ...]`` (:func:`.arm_model.fixed_link_poses`)."""
        self._check_open()
        return fixed_link_poses(self._cid, self._model)

    def link_poses(self) -> list[tuple[str, tuple[float, ...], tuple[float, ...]]]:
        """Base-frame pose of every link moved by a joint, base to wrist: ``[(link name, (x, y, z)
        [m], (x, y, z, w)), ...]``. Read-only (forward kinematics, as every :meth:`step` computes
        for the grasp point): calling it never changes the episode."""
        self._check_open()
        return moving_link_poses(self._cid, self._model)

    def obstacle_contact(self, *, ee_only: bool = False) -> bool:
        """True if the arm touches or penetrates the obstacle sphere (False without obstacle):
        a link's collision hulls (fingers included) or the grasp point come within its radius
        of its centre (:meth:`.arm_scenery.Scenery.obstacle_contact`, exact for the hulls).

        Args:
            ee_only: test the grasp point only (the end effector as a point, as the
                assistance policies model it).
        """
        self._check_open()
        return self._scenery.obstacle_contact(self._robot, self._pos, ee_only=ee_only)

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self._cid is not None:
            try:
                pybullet.disconnect(physicsClientId=self._cid)
            finally:
                self._cid = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def __enter__(self) -> JacoArm:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
