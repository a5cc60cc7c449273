"""CDR bytes of the contract's per-tick messages, packed and read with ``struct``.

Every control tick the arm, human and assistance nodes exchange a ``Clock``, a
``JointState``, a ``PoseStamped``, two ``Twist`` and a ``Belief`` (docs/topics.md). Building
an rclpy message object costs a type-checked Python assignment per field before rclpy's C
serializer runs, and reading one a Python object per field; for these few messages the
functions here pack the bytes rclpy's ``serialize_message`` gives (XCDR1 little endian, the
encapsulation rmw_fastrtps writes; tested byte for byte in tests/ros/test_cdr.py) and read
the fields the nodes use. Nodes publish the bytes with ``Publisher.publish(bytes)`` and
subscribe with ``raw=True``. Received bytes in any other form (another encapsulation, an
unexpected size) return None: the caller deserializes them with rclpy, as before.

Pure functions, no rclpy import. Floats cross unchanged (float64 in, float64 out).
Alignment: CDR aligns each primitive to its size, counted from the end of the 4-byte
encapsulation header.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Sequence

__all__ = [
    "ENCAPSULATION",
    "belief",
    "clock",
    "joint_state",
    "pose_stamped",
    "read_belief",
    "read_pose_stamped",
    "read_twist",
    "read_twist_stamped",
    "twist",
    "twist_stamped",
]

#: XCDR1 little-endian encapsulation (the representation id CDR_LE, options 0).
ENCAPSULATION = b"\x00\x01\x00\x00"

_TIME = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_6D = struct.Struct("<6d")
_7D = struct.Struct("<7d")
_TWIST_SIZE = 4 + 48


def _pad(offset: int, align: int) -> bytes:
    return b"\0" * (-offset % align)


def _cdr_string(text: str, offset: int) -> bytes:
    """A CDR string (uint32 length with the NUL, the bytes, NUL) at ``offset`` (relative to the
    end of the encapsulation), with the padding before its length."""
    data = text.encode() + b"\0"
    return _pad(offset, 4) + _U32.pack(len(data)) + data


@functools.lru_cache(maxsize=64)
def _header_tail(frame_id: str, align: int) -> bytes:
    """After a Header's stamp (offset 8): its frame_id, then padding to ``align``."""
    s = _cdr_string(frame_id, 8)
    return s + _pad(8 + len(s), align)


def _stamp(ns: int) -> bytes:
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return _TIME.pack(sec, nanosec)


def clock(ns: int) -> bytes:
    """``rosgraph_msgs/Clock`` at time ``ns`` [ns] >= 0."""
    return ENCAPSULATION + _stamp(ns)


def twist(values: Sequence[float]) -> bytes:
    """``geometry_msgs/Twist`` of 6 floats ``[vx, vy, vz, wx, wy, wz]`` (not checked)."""
    return ENCAPSULATION + _6D.pack(*values)


def twist_stamped(values: Sequence[float], ns: int, frame_id: str) -> bytes:
    """``geometry_msgs/TwistStamped``: 6 floats, stamp ``ns`` [ns], ``frame_id``."""
    return ENCAPSULATION + _stamp(ns) + _header_tail(frame_id, 8) + _6D.pack(*values)


def pose_stamped(pos: Sequence[float], quat: Sequence[float], ns: int, frame_id: str) -> bytes:
    """``geometry_msgs/PoseStamped``: position (3,) [m], quaternion (4,) xyzw, stamp ``ns``."""
    return (ENCAPSULATION + _stamp(ns) + _header_tail(frame_id, 8)
            + _7D.pack(pos[0], pos[1], pos[2], quat[0], quat[1], quat[2], quat[3]))


@functools.lru_cache(maxsize=16)
def _joint_names(frame_id: str, names: tuple[str, ...]) -> tuple[bytes, int]:
    """frame_id and the name sequence of a JointState (after the stamp), and the offset
    after them."""
    out = bytearray(_header_tail(frame_id, 1))
    off = 8 + len(out)
    out += _pad(off, 4) + _U32.pack(len(names))
    for name in names:
        off = 8 + len(out)
        out += _cdr_string(name, off)
    return bytes(out), 8 + len(out)


def _float64_seq(values: Sequence[float], offset: int) -> bytes:
    n = len(values)
    out = _pad(offset, 4) + _U32.pack(n)
    if n:
        out += _pad(offset + len(out), 8) + struct.pack(f"<{n}d", *values)
    return out


def joint_state(names: tuple[str, ...], q: Sequence[float], qd: Sequence[float], ns: int,
                frame_id: str) -> tuple[bytes, bytes]:
    """``sensor_msgs/JointState`` (empty ``effort``): (the bytes rclpy sends, the bytes
    rosbags writes). They differ only at the end: rclpy (Fast CDR) aligns the absent
    elements of the empty ``effort`` to 8 bytes, rosbags does not (its strict deserializer
    rejects the padded form; :func:`sa_qd_worker.ros.bag.joint_state_cdr`)."""
    head, off = _joint_names(frame_id, names)
    body = bytearray(ENCAPSULATION + _stamp(ns) + head)
    for values in (q, qd):
        body += _float64_seq(values, off)
        off = len(body) - 4
    body += _pad(off, 4) + _U32.pack(0)
    bag = bytes(body)
    return bag + _pad(len(bag) - 4, 8), bag


def belief(probabilities: Sequence[float], confidence: float, blend_alpha: float, *, episode: int, ns: int,
           frame_id: str) -> bytes:
    """``sa_qd_msgs/Belief``: probabilities (n,), confidence, blend alpha, episode, stamp ``ns``."""
    out = bytearray(ENCAPSULATION + _stamp(ns) + _header_tail(frame_id, 8))
    out += struct.pack("<Q", int(episode))
    out += _float64_seq(probabilities, len(out) - 4)
    out += _pad(len(out) - 4, 8) + struct.pack("<2d", confidence, blend_alpha)
    return bytes(out)


# --- reading --------------------------------------------------------------------------------
def read_twist(data: bytes) -> tuple[float, ...] | None:
    """The 6 floats of a ``Twist``'s CDR bytes (None: not in the form :func:`twist` writes)."""
    if len(data) != _TWIST_SIZE or data[:4] != ENCAPSULATION:
        return None
    return _6D.unpack_from(data, 4)


def _read_header(data: bytes) -> tuple[int, str, int] | None:
    """(stamp [ns], frame_id, offset after it, relative to the encapsulation)."""
    if len(data) < 16 or data[:4] != ENCAPSULATION:
        return None
    sec, nanosec = _TIME.unpack_from(data, 4)
    (n,) = _U32.unpack_from(data, 12)
    end = 16 + n
    if n < 1 or end > len(data) or data[end - 1] != 0:
        return None
    return sec * 1_000_000_000 + nanosec, data[16:end - 1].decode(), end - 4


def read_twist_stamped(data: bytes) -> tuple[int, tuple[float, ...]] | None:
    """(stamp [ns], 6 floats) of a ``TwistStamped`` (None: another form)."""
    head = _read_header(data)
    if head is None:
        return None
    ns, _, off = head
    off += -off % 8
    if len(data) != 4 + off + 48:
        return None
    return ns, _6D.unpack_from(data, 4 + off)


def read_pose_stamped(data: bytes) -> tuple[int, tuple[float, float, float], tuple[float, float, float, float]] | None:
    """(stamp [ns], position 3-tuple [m], quaternion 4-tuple xyzw) of a ``PoseStamped``."""
    head = _read_header(data)
    if head is None:
        return None
    ns, _, off = head
    off += -off % 8
    if len(data) != 4 + off + 56:
        return None
    v = _7D.unpack_from(data, 4 + off)
    return ns, v[:3], v[3:]


def read_belief(data: bytes) -> tuple[int, int, tuple[float, ...], float] | None:
    """(stamp [ns], episode, probabilities, blend alpha) of a ``sa_qd_msgs/Belief``."""
    head = _read_header(data)
    if head is None:
        return None
    ns, _, off = head
    off += -off % 8
    if len(data) < 4 + off + 12:
        return None
    (episode,) = struct.unpack_from("<Q", data, 4 + off)
    (n,) = _U32.unpack_from(data, 4 + off + 8)
    off += 12
    off += -off % 8
    if len(data) != 4 + off + 8 * n + 16:
        return None
    probs = struct.unpack_from(f"<{n}d", data, 4 + off)
    _, alpha = struct.unpack_from("<2d", data, 4 + off + 8 * n)
    return ns, episode, probs, alpha
