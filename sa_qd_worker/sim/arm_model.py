"""A robot model as loaded into PyBullet: joints, links, limits, link-frame queries.

:func:`load_robot` loads a robot's URDF (a :class:`~.robots.RobotSpec`, default the shipped
JACO2, :data:`URDF_PATH`) into a client and reads what the arm needs once
(:class:`RobotModel`); :func:`fixed_link_poses` and :func:`moving_link_poses` are the
read-only link-frame queries of the TF tree (forward kinematics of the current joint state).

The arm joints are the movable joints on the chain from the URDF root to the end-effector
link, base to wrist; every other movable joint (fingers) is held at a fixed position.

JACO2 end effector = ``j2s6s200_grasp_point``, a fixed link of the shipped URDF: on the hand
axis, 0.14 m from the ``j2s6s200_link_6`` origin, i.e. 0.02 m behind the upstream
``j2s6s200_end_effector`` (fingertip level) in the middle of the distal finger pads. Its
frame: z along the approach direction, y along the finger (closing) axis, so
``frame.EE_QUAT_XYZW`` (z -> base +X, y -> base +Y) is the gripper pointing forward,
horizontal, with the fingers closing horizontally.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet

from sa_qd_worker.sim.robots import FALLBACK_VELOCITY_LIMIT, JACO2, RobotSpec, resolve_robot

#: The shipped light JACO2 description (see its README.md).
ASSET_DIR: Path = Path(JACO2.urdf).parent
URDF_PATH: Path = Path(JACO2.urdf)
#: JACO2 actuated joints, base to wrist.
JOINT_NAMES: tuple[str, ...] = tuple(f"j2s6s200_joint_{i}" for i in range(1, 7))
#: The JACO2 end-effector (grasp point) link.
EE_LINK_NAME: str = JACO2.ee_link
#: JACO2 joint speed limits [rad/s] used if the URDF gives none: 36 deg/s (1-3), 48 deg/s (4-6).
DEFAULT_VELOCITY_LIMITS: tuple[float, ...] = JACO2.fallback_velocity_limits

_IDENTITY_QUAT = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class RobotModel:
    """What the arm reads once from the loaded URDF (n arm joints, m >= n movable joints).

    Attributes:
        robot: body id. spec: the robot. joint_names: the arm joints (n,), base to wrist.
        joints: their indices (n,). root_link: name of the root link. base_pose: the root's
            ((x, y, z) [m], (x, y, z, w)) in the scene frame. links: (index, name, parent
            name, fixed) of every link. moving_ids, moving_names: the links moved by a joint.
        ee_link: end-effector link index.
        limited: (n,) bool, the revolute (limited) joints. lower, upper: (n,) limits [rad],
            +-inf for continuous joints. vlim: (n,) speed limits [rad/s]. forces: (n,) motor
            efforts [N m].
        held: ((joint index, position), ...) of the movable joints off the arm chain.
        dof_positions: (m,) positions of all movable joints at the held values, arm joints 0
            (what ``calculateJacobian`` takes). dof_columns: the arm joints' columns among
            them (n,), or None when the arm joints are all the movable joints, in order.
    """

    robot: int
    joints: list[int]
    root_link: str
    links: tuple[tuple[int, str, str, bool], ...]
    moving_ids: list[int]
    moving_names: list[str]
    ee_link: int
    limited: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    vlim: np.ndarray
    forces: list[float]
    spec: RobotSpec = JACO2
    joint_names: tuple[str, ...] = JOINT_NAMES
    base_pose: tuple[tuple[float, float, float], tuple[float, float, float, float]] = ((0.0, 0.0, 0.0), _IDENTITY_QUAT)
    held: tuple[tuple[int, float], ...] = ()
    dof_positions: tuple[float, ...] = ()
    dof_columns: tuple[int, ...] | None = None


def _arm_chain(infos: list, ee: int) -> list[int]:
    """Indices of the movable joints from the root to link ``ee``, base to wrist."""
    chain, j = [], ee
    while j >= 0:
        if infos[j][2] != pybullet.JOINT_FIXED:
            chain.append(j)
        j = infos[j][16]
    return chain[::-1]


def _nearest_zero(lower: float, upper: float) -> float:
    """The value nearest 0 within [lower, upper] (0 without limits, lower > upper)."""
    return min(max(0.0, lower), upper) if lower <= upper else 0.0


def load_robot(cid: int, robot: RobotSpec | str | None = None) -> RobotModel:
    """Load ``robot`` (default the JACO2; fixed base at its ``base_position``) into client ``cid``.

    Raises:
        RuntimeError: the URDF does not load, the end-effector link is missing, or the
            number of arm joints differs from ``home_joints``.
    """
    spec = resolve_robot(robot)
    try:
        body = pybullet.loadURDF(
            spec.urdf,
            basePosition=spec.base_position,
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
    except pybullet.error as exc:
        raise RuntimeError(f"robot {spec.name}: cannot load {spec.urdf} ({exc})") from None
    infos = [
        pybullet.getJointInfo(body, j, physicsClientId=cid)
        for j in range(pybullet.getNumJoints(body, physicsClientId=cid))
    ]
    by_link = {info[12].decode(): info[0] for info in infos}
    if spec.ee_link not in by_link:
        raise RuntimeError(f"{spec.urdf}: expected joints/links {[spec.ee_link]} to exist")
    ee = int(by_link[spec.ee_link])
    arm = _arm_chain(infos, ee)
    names = tuple(infos[j][1].decode() for j in arm)
    if len(arm) != len(spec.home_joints):
        raise RuntimeError(f"robot {spec.name}: home_joints has {len(spec.home_joints)} values, the chain to "
                           f"{spec.ee_link} has {len(arm)} movable joints ({', '.join(names)})")
    by_joint = {info[1].decode(): info for info in infos}
    root_link = pybullet.getBodyInfo(body, physicsClientId=cid)[0].decode()
    # (link index, link name, parent link name, attached by a fixed joint) of every link
    links = tuple(
        (int(info[0]), info[12].decode(),
         root_link if info[16] < 0 else infos[info[16]][12].decode(),
         info[2] == pybullet.JOINT_FIXED)
        for info in infos)
    lower = np.array([by_joint[n][8] for n in names], dtype=np.float64)
    upper = np.array([by_joint[n][9] for n in names], dtype=np.float64)
    # PyBullet reports the +-2 pi <limit> of URDF "continuous" joints but does not
    # enforce it; only "revolute" joints are limited (in both modes).
    urdf_types = {
        j.get("name"): j.get("type") for j in ET.parse(spec.urdf).getroot().iter("joint")
    }
    limited = np.array(
        [
            urdf_types[n] == "revolute" and lo < up
            for n, lo, up in zip(names, lower, upper, strict=True)
        ]
    )
    vlim = np.array([by_joint[n][11] for n in names], dtype=np.float64)
    fallback = np.array(spec.fallback_velocity_limits or [FALLBACK_VELOCITY_LIMIT] * len(arm), dtype=np.float64)
    movable = [int(info[0]) for info in infos if info[2] != pybullet.JOINT_FIXED]
    given = dict(spec.held_joints)
    held = tuple((j, float(given.get(infos[j][1].decode(), _nearest_zero(infos[j][8], infos[j][9]))))
                 for j in movable if j not in arm)
    held_at = dict(held)
    return RobotModel(
        robot=body,
        joints=[int(j) for j in arm],
        root_link=root_link,
        links=links,
        moving_ids=[i for i, _, _, fixed in links if not fixed],
        moving_names=[name for _, name, _, fixed in links if not fixed],
        ee_link=ee,
        limited=limited,
        lower=np.where(limited, lower, -np.inf),
        upper=np.where(limited, upper, np.inf),
        vlim=np.where(vlim > 0.0, vlim, fallback),
        forces=[float(by_joint[n][10]) for n in names],
        spec=spec,
        joint_names=names,
        base_pose=(tuple(float(v) for v in spec.base_position), _IDENTITY_QUAT),  # type: ignore[arg-type]
        held=held,
        dof_positions=tuple(held_at.get(j, 0.0) for j in movable),
        dof_columns=None if movable == arm else tuple(movable.index(j) for j in arm),
    )


def hold_joints(cid: int, model: RobotModel, *, motors: bool) -> None:
    """Put the joints off the arm chain at their held positions (``motors``: and hold them
    there with position motors of the URDF effort, for dynamic mode)."""
    for j, v in model.held:
        pybullet.resetJointState(model.robot, j, v, 0.0, physicsClientId=cid)
        if motors:
            force = pybullet.getJointInfo(model.robot, j, physicsClientId=cid)[10]
            pybullet.setJointMotorControl2(model.robot, j, pybullet.POSITION_CONTROL, targetPosition=v,
                                           force=force, physicsClientId=cid)


def held_jacobian(cid: int, model: RobotModel, q: list[float]) -> np.ndarray:
    """(6, n) geometric Jacobian [linear; angular] of the end effector at arm joints ``q`` (n,)
    [rad], the held joints at their positions, for a robot with ``dof_columns``."""
    cols = model.dof_columns
    assert cols is not None
    full = list(model.dof_positions)
    for c, v in zip(cols, q, strict=True):
        full[c] = v
    zeros = [0.0] * len(full)
    lin, ang = pybullet.calculateJacobian(model.robot, model.ee_link, (0.0, 0.0, 0.0), full, zeros, zeros,
                                          physicsClientId=cid)
    return np.array([*lin[0], *lin[1], *lin[2], *ang[0], *ang[1], *ang[2]]).reshape(6, -1)[:, cols]


def _link_frame(cid: int, model: RobotModel, index: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    st = pybullet.getLinkState(model.robot, index, computeForwardKinematics=1, physicsClientId=cid)
    return tuple(st[4]), tuple(st[5])


def fixed_link_poses(cid: int, model: RobotModel) -> list[tuple[str, str, tuple[float, ...], tuple[float, ...]]]:
    """Every link attached to its parent by a fixed joint, with its constant pose in the
    parent's frame (from PyBullet's link states at the current joint state):
    ``[(parent name, link name, (x, y, z) [m], (x, y, z, w)), ...]``."""
    ids = {name: i for i, name, _, _ in model.links}
    out = []
    for i, name, parent, fixed in model.links:
        if not fixed:
            continue
        child = _link_frame(cid, model, i)
        base = model.base_pose if parent == model.root_link else _link_frame(cid, model, ids[parent])
        inv = pybullet.invertTransform(base[0], base[1], physicsClientId=cid)
        pos, quat = pybullet.multiplyTransforms(inv[0], inv[1], child[0], child[1], physicsClientId=cid)
        out.append((parent, name, tuple(pos), tuple(quat)))
    return out


def moving_link_poses(cid: int, model: RobotModel) -> list[tuple[str, tuple[float, ...], tuple[float, ...]]]:
    """Pose of every link moved by a joint in the base frame (URDF link frames) of the current
    joint state: ``[(link name, (x, y, z) [m], (x, y, z, w)), ...]``, base to wrist."""
    states = pybullet.getLinkStates(model.robot, model.moving_ids, computeForwardKinematics=1,
                                    physicsClientId=cid)
    return [(name, st[4], st[5]) for name, st in zip(model.moving_names, states, strict=True)]
