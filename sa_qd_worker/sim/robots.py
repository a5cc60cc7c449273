"""The robots an arm can be: a :class:`RobotSpec` per robot, :data:`ROBOTS` by name, and
:func:`robot_spec_from_table` for a robot given in a study file (pure: no PyBullet).

A robot is a URDF, its end-effector link and its home joint angles (the seed of the start-pose
IK, :mod:`.start_pose`). The arm's joints are the movable joints on the chain from the URDF
root to the end-effector link, base to wrist; every other movable joint (fingers) is held at a
fixed position. The end-effector frame must have z along the approach direction and y along
the finger (closing) axis, so that ``frame.EE_QUAT_XYZW`` is the gripper pointing forward,
horizontal, fingers closing horizontally (true of both built-in robots).

The scene frame (the PyBullet world, ``base_link`` in the bags) is the base frame of
:mod:`sa_qd_assist.core.frame`, chosen for the JACO2; a robot's URDF root sits at
``base_position`` in it.

Built-in robots:

* ``jaco2`` (default): the Kinova JACO2 j2s6s200 sa-qd ships (``sa_qd_worker/assets``),
  end effector ``j2s6s200_grasp_point``, base at the origin (see ``frame.BASE_X_OFFSET`` for
  how the goal region was placed for it).
* ``panda``: the Franka Emika Panda of ``pybullet_data`` (``franka_panda/panda.urdf``, 7
  joints, fingers held open at 0.04 m), end effector ``panda_grasptarget`` (0.105 m ahead of
  ``panda_hand`` on its axis, between the finger pads), base ``panda_link0`` at
  ``(0.1, 0, 0)`` in the scene frame, i.e. 0.1 m nearer the goal region than the JACO2's base.
  Measured with ``scripts/robot_reach.py`` (the arm's own controller, kinematic mode, 40 Hz,
  straight lines at 0.05 m/s from the start, orientation held): every corner of the
  grasp-target region is reached within 1 mm, >= 0.21 rad from every joint limit on the way,
  smallest Jacobian singular value 0.144; so is every corner of the box the JACO2's
  ``BASE_X_OFFSET`` was checked on (X in [0.42, 0.87], |Y| <= 0.175, Z in [0.05, 0.2]),
  >= 0.020 rad from the limits. Other placements measured the same way: base at the origin,
  the grasp-target corners >= 0.20 rad from the limits but the box corner (0.87, +0.175, 0.20)
  lost (joint limit); at (0.05, 0, 0) that corner reached only at a limit; at (-0.1, 0, 0) the
  four far box corners lost; at (0, 0, -0.1) the grasp-target corner x=0 y=0.2 within 0.001
  rad of a limit. The start pose is a wrist-over configuration (joint 1 near -1.8, joint 5
  near +2.2 rad): the Panda cannot hold its hand horizontal this low with joints 1, 3 and 5 at
  zero, as joint 6 would need ``pi/2 + q2 - q4``, more than its 3.82 rad limit.
"""

from __future__ import annotations

import functools
import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pybullet_data

__all__ = ["DEFAULT_ROBOT", "JACO2", "MAX_URDF_BYTES", "PANDA", "ROBOTS", "ROBOT_NAMES", "RobotSpec", "resolve_robot",
           "robot_for_joints", "robot_spec_from_table"]

#: Speed limit [rad/s] of an arm joint whose URDF gives none and whose spec gives none.
FALLBACK_VELOCITY_LIMIT: float = 1.0
#: Largest URDF file a study may name [bytes] (the Panda's is 11 kB).
MAX_URDF_BYTES: int = 2_000_000
#: Bounds of a study's robot: arm joints, |home joint| [rad], |base coordinate| [m], name lengths.
MAX_ARM_JOINTS: int = 12
MAX_HOME_ANGLE: float = 4.0 * math.pi
MAX_BASE_OFFSET: float = 2.0
MAX_NAME_CHARS: int = 128


@dataclass(frozen=True)
class RobotSpec:
    """One robot (hashable: one shared arm per spec and simulation mode).

    Attributes:
        name: label (a key of :data:`ROBOTS` for the built-in robots).
        urdf: absolute path of the URDF file.
        ee_link: the end-effector link (z approach, y finger axis; see the module doc).
        home_joints: (n,) seed of the start-pose IK [rad], one per arm joint, base to wrist.
        base_position: the URDF root's position in the scene frame [m].
        held_joints: ``((joint name, position), ...)`` of movable joints off the arm chain
            [m or rad]; the others off the chain are held at the value nearest 0 in their limits.
        fallback_velocity_limits: (n,) speed limits [rad/s] of arm joints whose URDF gives
            none (empty: :data:`FALLBACK_VELOCITY_LIMIT`).
    """

    name: str
    urdf: str
    ee_link: str
    home_joints: tuple[float, ...]
    base_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    held_joints: tuple[tuple[str, float], ...] = ()
    fallback_velocity_limits: tuple[float, ...] = ()


_JACO2_DIR = Path(__file__).resolve().parents[1] / "assets" / "j2s6s200"

#: The shipped JACO2 (its start-pose seed: the elbow-up branch, upper arm forward at shoulder
#: height, forearm folded back down, hand forward, fingers closing horizontally).
JACO2 = RobotSpec(
    name="jaco2", urdf=str(_JACO2_DIR / "j2s6s200.urdf"), ee_link="j2s6s200_grasp_point",
    home_joints=(1.527, 1.770, 5.512, 3.089, 0.971, -0.030),
    # JACO2 joint speed limits used if the URDF gives none: 36 deg/s (1-3), 48 deg/s (4-6).
    fallback_velocity_limits=tuple(math.radians(d) for d in (36, 36, 36, 48, 48, 48)),
)
#: The Franka Panda of pybullet_data (see the module doc for its placement and start pose).
PANDA = RobotSpec(
    name="panda", urdf=str(Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"),
    ee_link="panda_grasptarget",
    home_joints=(-1.824, 1.192, 0.753, -2.911, 2.170, 1.941, -0.200),
    base_position=(0.1, 0.0, 0.0),
    held_joints=(("panda_finger_joint1", 0.04), ("panda_finger_joint2", 0.04)),
)
#: The built-in robots by name.
ROBOTS: dict[str, RobotSpec] = {r.name: r for r in (JACO2, PANDA)}
ROBOT_NAMES: tuple[str, ...] = tuple(ROBOTS)
DEFAULT_ROBOT: str = "jaco2"

_TABLE_KEYS = ("name", "urdf", "ee_link", "home_joints", "base_position")
_NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_\-]*")


def resolve_robot(robot: RobotSpec | str | None) -> RobotSpec:
    """A spec for ``robot``: a spec itself, a name of :data:`ROBOTS`, or None (the default).

    Raises:
        ValueError: an unknown name.
    """
    if robot is None:
        return ROBOTS[DEFAULT_ROBOT]
    if isinstance(robot, RobotSpec):
        return robot
    if isinstance(robot, str) and robot in ROBOTS:
        return ROBOTS[robot]
    raise ValueError(f"robot: expected one of {', '.join(ROBOT_NAMES)}, got {robot!r}")


@functools.cache
def _urdf_joint_names(urdf: str) -> frozenset[str]:
    return frozenset(j.get("name", "") for j in ET.parse(urdf).getroot().iter("joint"))


def robot_for_joints(names: Iterable[str]) -> str | None:
    """The built-in robot (a name of :data:`ROBOTS`) whose URDF has every joint in ``names``
    (recorded ``joint_states`` names), or None (no names, or no such robot)."""
    wanted = set(names)
    if not wanted:
        return None
    return next((name for name, spec in ROBOTS.items() if wanted <= _urdf_joint_names(spec.urdf)), None)


def _numbers(key: str, value: Any, lo_len: int, hi_len: int, bound: float) -> tuple[float, ...]:
    ok = isinstance(value, (list, tuple)) and lo_len <= len(value) <= hi_len and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and abs(v) <= bound
        for v in value)
    if not ok:
        n = f"{lo_len}" if lo_len == hi_len else f"{lo_len} to {hi_len}"
        raise ValueError(f"robot.{key}: expected a list of {n} finite numbers within +-{bound:g}, got {value!r}")
    return tuple(float(v) for v in value)


def _text(key: str, value: Any) -> str:
    if not (isinstance(value, str) and 0 < len(value) <= MAX_NAME_CHARS and value.isprintable()):
        raise ValueError(f"robot.{key}: expected a non-empty string of at most {MAX_NAME_CHARS} characters, "
                         f"got {value!r}")
    return value


def robot_spec_from_table(table: Mapping[str, Any]) -> RobotSpec:
    """The robot of a study file's ``[robot]`` table (parsed TOML; nothing is run or loaded).

    Either ``name`` alone, a key of :data:`ROBOTS`; or ``urdf`` (path of an existing file of at
    most :data:`MAX_URDF_BYTES`, ending in ``.urdf``), ``ee_link`` and ``home_joints`` (1 to
    :data:`MAX_ARM_JOINTS` angles [rad]), optionally ``name`` (a label, not a built-in name)
    and ``base_position`` (3 coordinates [m]). Whether the URDF has that link and that many
    arm joints is checked when an arm loads it.

    Raises:
        ValueError: naming the key (``robot.<key>: ...``).
    """
    if not isinstance(table, Mapping):
        raise ValueError(f"robot: expected a table, got {type(table).__name__}")
    unknown = sorted(str(k) for k in table if k not in _TABLE_KEYS)
    if unknown:
        raise ValueError(f"robot.{unknown[0]}: unknown key; expected {', '.join(_TABLE_KEYS)}")
    if "urdf" not in table:
        extra = sorted(k for k in table if k != "name")
        if extra:
            raise ValueError(f"robot.{extra[0]}: only with robot.urdf (a built-in robot is given by its name alone)")
        if "name" not in table:
            raise ValueError(f"robot.name: missing; expected one of {', '.join(ROBOT_NAMES)}, or robot.urdf, "
                             "robot.ee_link and robot.home_joints")
        name = table["name"]
        if not (isinstance(name, str) and name in ROBOTS):
            raise ValueError(f"robot.name: expected one of {', '.join(ROBOT_NAMES)}, got {name!r}")
        return ROBOTS[name]
    for key in ("ee_link", "home_joints"):
        if key not in table:
            raise ValueError(f"robot.{key}: missing (needed with robot.urdf)")
    name = table.get("name", "custom")
    if not (isinstance(name, str) and len(name) <= 64 and _NAME_RE.fullmatch(name)) or name in ROBOTS:
        raise ValueError(f"robot.name: expected a label of letters, digits, _ or - (not a built-in robot's name "
                         f"with robot.urdf), got {name!r}")
    raw = table["urdf"]
    path = Path(_text("urdf", raw)).expanduser()
    if path.suffix.lower() != ".urdf":
        raise ValueError(f"robot.urdf: expected a .urdf file, got {raw!r}")
    try:
        path = path.resolve(strict=True)
        is_file, size = path.is_file(), path.stat().st_size
    except OSError as exc:
        raise ValueError(f"robot.urdf: {raw!r} cannot be read ({exc.strerror or exc})") from None
    if not is_file:
        raise ValueError(f"robot.urdf: {raw!r} is not a file")
    if size > MAX_URDF_BYTES:
        raise ValueError(f"robot.urdf: {raw!r} has {size} bytes, expected at most {MAX_URDF_BYTES}")
    ee_link = _text("ee_link", table["ee_link"])
    home = _numbers("home_joints", table["home_joints"], 1, MAX_ARM_JOINTS, MAX_HOME_ANGLE)
    base = _numbers("base_position", table.get("base_position", [0.0, 0.0, 0.0]), 3, 3, MAX_BASE_OFFSET)
    return RobotSpec(name=name, urdf=str(path), ee_link=ee_link, home_joints=home,
                     base_position=(base[0], base[1], base[2]))
