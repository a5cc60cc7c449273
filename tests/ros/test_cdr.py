"""sa_qd_assist.ros.cdr: the packed per-tick messages are the messages rclpy serializes, and
what it reads is what rclpy deserializes (no rclpy.init: serialization only)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from sa_qd_assist.ros import cdr
from sa_qd_assist.ros import conversions as cv
from sa_qd_msgs.msg import Belief
from sa_qd_worker.ros.bag import joint_state_cdr, rosbags_cdr

FRAMES = ("base_link", "", "b", "abc", "abcd", "x" * 7)
JOINTS = tuple(f"j2s6s200_joint_{i}" for i in range(1, 7))


def _same(packed: bytes, msg) -> None:
    """``packed`` decodes to ``msg`` with rclpy, has rclpy's size, and equals rosbags' CDR of
    it byte for byte (rosbags zeroes padding; Fast CDR leaves whatever was in memory)."""
    assert len(packed) == len(bytes(serialize_message(msg)))
    assert deserialize_message(packed, type(msg)) == msg
    assert packed == rosbags_cdr(msg)


@pytest.mark.parametrize("frame_id", FRAMES)
def test_packed_messages_are_rclpys(frame_id):
    rng = random.Random(len(frame_id))
    for _ in range(20):
        ns = rng.randrange(0, 10**12)
        pos, quat = [rng.uniform(-1, 1) for _ in range(3)], [rng.uniform(-1, 1) for _ in range(4)]
        tw = [rng.uniform(-1, 1) for _ in range(6)]
        _same(cdr.clock(ns), cv.clock_msg(ns))
        _same(cdr.twist(tw), cv.twist_msg(np.array(tw)))
        _same(cdr.twist_stamped(tw, ns, frame_id), cv.twist_stamped_msg(np.array(tw), ns, frame_id))
        _same(cdr.pose_stamped(pos, quat, ns, frame_id), cv.pose_msg(np.array(pos), np.array(quat), ns, frame_id))
        for names in (JOINTS, JOINTS[:5], ("a",), ("ab", "c", "defg")):
            q, qd = [rng.uniform(-3, 3) for _ in names], [rng.uniform(-3, 3) for _ in names]
            wire, bag = cdr.joint_state(names, q, qd, ns, frame_id)
            msg = cv.joint_state_msg(names, q, qd, ns, frame_id)
            assert len(wire) == len(bytes(serialize_message(msg))) and deserialize_message(wire, type(msg)) == msg
            assert bag == joint_state_cdr(names, q, qd, ns, frame_id)
        for n in (1, 2, 3, 5):
            p = np.array([rng.random() for _ in range(n)])
            p /= p.sum()
            alpha = rng.choice([math.nan, rng.random()])
            msg = cv.belief_msg(p, alpha, episode=rng.randrange(2**63), ns=ns, frame_id=frame_id)
            packed = cdr.belief(*cv.belief_fields(p, alpha), episode=msg.episode, ns=ns, frame_id=frame_id)
            assert len(packed) == len(bytes(serialize_message(msg)))
            back = deserialize_message(packed, Belief)
            assert (back.header, back.episode, list(back.probabilities), back.confidence) == \
                (msg.header, msg.episode, list(msg.probabilities), msg.confidence)
            assert back.blend_alpha == msg.blend_alpha or (math.isnan(back.blend_alpha) and math.isnan(alpha))
            assert packed == rosbags_cdr(msg)


@pytest.mark.parametrize("frame_id", FRAMES)
def test_read_what_rclpy_serializes(frame_id):
    rng = random.Random(7 + len(frame_id))
    for _ in range(20):
        ns = rng.randrange(0, 10**12)
        pos, quat = [rng.uniform(-1, 1) for _ in range(3)], [rng.uniform(-1, 1) for _ in range(4)]
        tw = [rng.uniform(-1, 1) for _ in range(6)]
        assert cdr.read_twist(bytes(serialize_message(cv.twist_msg(np.array(tw))))) == tuple(tw)
        data = bytes(serialize_message(cv.twist_stamped_msg(np.array(tw), ns, frame_id)))
        assert cdr.read_twist_stamped(data) == (ns, tuple(tw))
        data = bytes(serialize_message(cv.pose_msg(np.array(pos), np.array(quat), ns, frame_id)))
        assert cdr.read_pose_stamped(data) == (ns, tuple(pos), tuple(quat))
        p = [rng.random() for _ in range(rng.randrange(0, 4))]
        msg = Belief(probabilities=p, episode=rng.randrange(2**63), blend_alpha=rng.random())
        msg.header.stamp = cv.ns_to_time(ns)
        msg.header.frame_id = frame_id
        assert cdr.read_belief(bytes(serialize_message(msg))) == (ns, msg.episode, tuple(p), msg.blend_alpha)


def test_other_forms_are_left_to_rclpy():
    """Another encapsulation, a truncated or a longer message: None (the caller deserializes)."""
    twist = bytes(serialize_message(Twist()))
    assert cdr.read_twist(twist) == (0.0,) * 6
    assert cdr.read_twist(b"\x01\x00" + twist[2:]) is None  # big endian
    assert cdr.read_twist(twist[:-1]) is None
    assert cdr.read_twist(twist + b"\0" * 4) is None
    pose = bytes(serialize_message(PoseStamped()))
    assert cdr.read_pose_stamped(pose[:-8]) is None
    assert cdr.read_pose_stamped(pose[:14]) is None
    assert cdr.read_twist_stamped(bytes(serialize_message(TwistStamped())) + b"\0" * 8) is None
    assert cdr.read_belief(bytes(serialize_message(Belief()))[:-1]) is None
    assert cdr.read_belief(bytes(serialize_message(Clock()))) is None
