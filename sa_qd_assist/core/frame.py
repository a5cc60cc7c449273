"""The paper's table frame and the robot base frame.

Paper frame (what scenarios are written in): metres on the table top, ``x`` lateral in
[0, 0.25], ``y`` depth (away from the robot) in [0, 0.2]. The robot stands in front of
that region, facing it; its end effector starts on the lateral midline ``x = 0.125`` at
``y = START_Y < 0``.

Base frame (what the arm, the poses and the assistance node use): origin at the robot
base on the table top, ``X`` forward (towards the objects), ``Y`` to the robot's left,
``Z`` up. The transform is a fixed planar map:

    X = BASE_X_OFFSET + y
    Y = -(x - 0.125)
    Z = height above the table

so paper ``x`` grows to the robot's right, as in the paper's top-view figures drawn from
behind the robot.
"""

from __future__ import annotations

import numpy as np

#: Paper-frame goal region [m].
X_RANGE: tuple[float, float] = (0.0, 0.25)
Y_RANGE: tuple[float, float] = (0.0, 0.2)
MID_X: float = 0.125

#: Base-frame X of the paper-frame line y = 0 [m]. Chosen for the JACO2 (sa_qd_worker.sim.arm):
#: at 0.55 the start (X = 0.40) left joint 5 within 0.09 rad of its limit and points 5 cm
#: behind the start were unreachable with the held orientation; at 0.62 every point of
#: X in [start - 0.05, farthest goal + 0.05], |Y| <= 0.175, Z in [0.05, 0.2] is reachable,
#: >= 0.13 rad from the joint limits, min Jacobian singular value >= 0.07.
BASE_X_OFFSET: float = 0.62

#: Start of the end effector in the paper frame [m] and its height [m].
START_X: float = MID_X
START_Y: float = -0.15
#: Height of the grasp targets (and of the start) above the table [m].
TARGET_Z: float = 0.10
START_Z: float = TARGET_Z

#: Bottle (cylinder) geometry [m].
BOTTLE_RADIUS: float = 0.03
BOTTLE_HEIGHT: float = 0.20
#: Grasp target stands this far in front of the bottle centre, on the robot's side [m].
GRASP_OFFSET: float = 0.06

#: End-effector orientation held during an episode: gripper pointing along +X,
#: as an (x, y, z, w) quaternion in the base frame. Set by the arm model: the grasp-point
#: frame has z along the approach and y along the finger axis, so this is the gripper
#: pointing forward, horizontal, fingers closing horizontally (frame x pointing down).
EE_QUAT_XYZW: tuple[float, float, float, float] = (0.0, 0.7071067811865476, 0.0, 0.7071067811865476)


def paper_to_base(x: float, y: float, z: float = 0.0) -> np.ndarray:
    """Map a paper-frame point to the base frame.

    Args:
        x: lateral coordinate [m]. y: depth [m]. z: height above the table [m].
    Returns:
        (3,) base-frame position [m].
    """
    return np.array([BASE_X_OFFSET + y, -(x - MID_X), z], dtype=np.float64)


def base_to_paper(p: np.ndarray) -> np.ndarray:
    """Map base-frame points (..., 3) [m] to paper-frame (..., 2) [m] (height dropped)."""
    p = np.asarray(p, dtype=np.float64)
    return np.stack([MID_X - p[..., 1], p[..., 0] - BASE_X_OFFSET], axis=-1)


def start_position() -> np.ndarray:
    """(3,) base-frame start position of the end effector [m]."""
    return paper_to_base(START_X, START_Y, START_Z)
