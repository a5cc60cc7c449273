"""The JACO2 robot model as loaded into PyBullet: joints, links, limits, link-frame queries.

:func:`load_robot` loads the shipped URDF (:data:`URDF_PATH`) into a client and reads what the
arm needs once (:class:`RobotModel`); :func:`fixed_link_poses` and :func:`moving_link_poses`
are the read-only link-frame queries of the TF tree (forward kinematics of the current joint
state).

End effector = ``j2s6s200_grasp_point``, a fixed link of the shipped URDF: on the hand
axis, 0.14 m from the ``j2s6s200_link_6`` origin, i.e. 0.02 m behind the upstream
``j2s6s200_end_effector`` (fingertip level) in the middle of the distal finger pads. Its
frame: z along the approach direction, y along the finger (closing) axis, so
``frame.EE_QUAT_XYZW`` (z -> base +X, y -> base +Y) is the gripper pointing forward,
horizontal, with the fingers closing horizontally.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet

#: The shipped light description (see its README.md).
ASSET_DIR: Path = Path(__file__).resolve().parents[1] / "assets" / "j2s6s200"
URDF_PATH: Path = ASSET_DIR / "j2s6s200.urdf"
#: Actuated joints, base to wrist.
JOINT_NAMES: tuple[str, ...] = tuple(f"j2s6s200_joint_{i}" for i in range(1, 7))
#: The end-effector (grasp point) link.
EE_LINK_NAME: str = "j2s6s200_grasp_point"
#: JACO2 joint speed limits [rad/s] used if the URDF gives none: 36 deg/s (1-3), 48 deg/s (4-6).
DEFAULT_VELOCITY_LIMITS: tuple[float, ...] = tuple(
    math.radians(d) for d in (36, 36, 36, 48, 48, 48)
)

_IDENTITY_QUAT = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class RobotModel:
    """What the arm reads once from the loaded URDF.

    Attributes:
        robot: body id. joints: the actuated joints' indices (6,), :data:`JOINT_NAMES` order.
        root_link: name of the root link. links: (index, name, parent name, fixed) of every link.
        moving_ids, moving_names: the links moved by a joint. ee_link: grasp point link index.
        limited: (6,) bool, the revolute (limited) joints. lower, upper: (6,) limits [rad],
            +-inf for continuous joints. vlim: (6,) speed limits [rad/s]. forces: (6,) motor
            efforts [N m].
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


def load_robot(cid: int) -> RobotModel:
    """Load :data:`URDF_PATH` (fixed base at the origin) into client ``cid``.

    Raises:
        RuntimeError: a joint of :data:`JOINT_NAMES` or the :data:`EE_LINK_NAME` link is missing.
    """
    robot = pybullet.loadURDF(
        str(URDF_PATH),
        basePosition=(0.0, 0.0, 0.0),
        useFixedBase=True,
        flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
        physicsClientId=cid,
    )
    infos = [
        pybullet.getJointInfo(robot, j, physicsClientId=cid)
        for j in range(pybullet.getNumJoints(robot, physicsClientId=cid))
    ]
    by_joint = {info[1].decode(): info for info in infos}
    by_link = {info[12].decode(): info[0] for info in infos}
    missing = [n for n in JOINT_NAMES if n not in by_joint] + (
        [] if EE_LINK_NAME in by_link else [EE_LINK_NAME]
    )
    if missing:
        raise RuntimeError(f"{URDF_PATH}: expected joints/links {missing} to exist")
    root_link = pybullet.getBodyInfo(robot, physicsClientId=cid)[0].decode()
    # (link index, link name, parent link name, attached by a fixed joint) of every link
    links = tuple(
        (int(info[0]), info[12].decode(),
         root_link if info[16] < 0 else infos[info[16]][12].decode(),
         info[2] == pybullet.JOINT_FIXED)
        for info in infos)
    lower = np.array([by_joint[n][8] for n in JOINT_NAMES], dtype=np.float64)
    upper = np.array([by_joint[n][9] for n in JOINT_NAMES], dtype=np.float64)
    # PyBullet reports the +-2 pi <limit> of URDF "continuous" joints but does not
    # enforce it; only "revolute" joints are limited (in both modes).
    urdf_types = {
        j.get("name"): j.get("type") for j in ET.parse(URDF_PATH).getroot().iter("joint")
    }
    limited = np.array(
        [
            urdf_types[n] == "revolute" and lo < up
            for n, lo, up in zip(JOINT_NAMES, lower, upper, strict=True)
        ]
    )
    vlim = np.array([by_joint[n][11] for n in JOINT_NAMES], dtype=np.float64)
    return RobotModel(
        robot=robot,
        joints=[int(by_joint[n][0]) for n in JOINT_NAMES],
        root_link=root_link,
        links=links,
        moving_ids=[i for i, _, _, fixed in links if not fixed],
        moving_names=[name for _, name, _, fixed in links if not fixed],
        ee_link=int(by_link[EE_LINK_NAME]),
        limited=limited,
        lower=np.where(limited, lower, -np.inf),
        upper=np.where(limited, upper, np.inf),
        vlim=np.where(vlim > 0.0, vlim, np.array(DEFAULT_VELOCITY_LIMITS)),
        forces=[float(by_joint[n][10]) for n in JOINT_NAMES],
    )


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
        base = ((0.0, 0.0, 0.0), _IDENTITY_QUAT) if parent == model.root_link else _link_frame(cid, model, ids[parent])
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
