"""The per-tick messages read from a raw subscription's CDR bytes.

:mod:`sa_qd_assist.ros.cdr` reads the form rclpy (rmw_fastrtps) writes; any other form
(another encapsulation, an unexpected size) goes through rclpy's deserializer, as before.
Used by the arm, human and assistance nodes, which subscribe their per-tick topics raw.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from rclpy.serialization import deserialize_message

from sa_qd_assist.ros import cdr
from sa_qd_assist.ros import conversions as cv
from sa_qd_msgs.msg import Belief

__all__ = ["belief", "pose_stamped", "twist", "twist_stamped"]


def twist(data: bytes) -> np.ndarray:
    """(6,) float64 ``[vx, vy, vz, wx, wy, wz]`` of a ``Twist``."""
    values = cdr.read_twist(data)
    if values is None:
        return cv.twist_from_msg(deserialize_message(data, Twist))
    return np.array(values, dtype=np.float64)


def twist_stamped(data: bytes) -> tuple[int, np.ndarray]:
    """(stamp [ns], (6,) float64) of a ``TwistStamped``."""
    got = cdr.read_twist_stamped(data)
    if got is None:
        msg = deserialize_message(data, TwistStamped)
        return cv.stamp_ns(msg), cv.twist_from_msg(msg.twist)
    return got[0], np.array(got[1], dtype=np.float64)


def pose_stamped(data: bytes) -> tuple[int, tuple[float, ...], tuple[float, ...]]:
    """(stamp [ns], position 3-tuple [m], quaternion 4-tuple xyzw) of a ``PoseStamped``."""
    got = cdr.read_pose_stamped(data)
    if got is None:
        msg = deserialize_message(data, PoseStamped)
        pos, quat = cv.pose_from_msg(msg)
        return cv.stamp_ns(msg), tuple(pos.tolist()), tuple(quat.tolist())
    return got


def belief(data: bytes) -> tuple[int, int, np.ndarray]:
    """(stamp [ns], episode, probabilities (n,) float64) of a ``sa_qd_msgs/Belief``."""
    got = cdr.read_belief(data)
    if got is None:
        msg = deserialize_message(data, Belief)
        return cv.stamp_ns(msg), msg.episode, cv.belief_from_msg(msg)[0]
    return got[0], got[1], np.array(got[2], dtype=np.float64)
