"""sa_qd_msgs: every message serializes, and a service call crosses two real processes."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

MESSAGES = ["Obstacle", "Scenario", "Goal", "Scene", "Belief", "Measures", "EvaluationResult"]


def _filled(cls):
    """An instance of ``cls`` with every field set to a non-default value."""
    from geometry_msgs.msg import Point, Pose

    from sa_qd_msgs import msg

    m = cls()
    if cls is msg.Obstacle:
        m.present, m.x, m.y, m.radius = True, 0.1, 0.05, 0.03
    elif cls is msg.Scenario:
        m.goal_x, m.goal_y, m.human_goal = [0.05, 0.2], [0.1, 0.15], 1
        m.disturbances = [0.01, -0.02, 0.03, -0.04, 0.05]
        m.obstacle = _filled(msg.Obstacle)
    elif cls is msg.Goal:
        m.position = Point(x=0.6, y=0.1, z=0.0)
        m.target_poses = [Pose(), Pose()]
        m.target_poses[1].position.x = 0.54
        m.target_poses[1].orientation.w = 1.0
    elif cls is msg.Scene:
        m.header.frame_id = "base"
        m.header.stamp.sec = 3
        m.episode = 7
        m.goals = [_filled(msg.Goal)]
        m.has_obstacle, m.obstacle_radius = True, 0.03
        m.obstacle_center = Point(x=0.6, y=0.0, z=0.1)
    elif cls is msg.Belief:
        m.probabilities = [0.25, 0.75]
        m.confidence = 0.5
        m.blend_alpha = math.nan
    elif cls is msg.Measures:
        m.names = ["goal_distance", "human_variation"]
        m.values = [0.1, 0.05]
    elif cls is msg.EvaluationResult:
        m.run_id, m.evaluation_id, m.ok, m.error = "run", 12, True, ""
        m.assessment, m.reached, m.collided, m.ticks = 4.25, True, False, 170
        m.measures = _filled(msg.Measures)
        m.final_belief = [0.01, 0.99]
        m.bag_path, m.worker_id, m.wall_time = "/tmp/bag", "w1", 0.02
    return m


def _same(a, b) -> bool:
    if hasattr(a, "get_fields_and_field_types"):
        return all(_same(getattr(a, f), getattr(b, f)) for f in a.get_fields_and_field_types())
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    if isinstance(a, (list, tuple)) or hasattr(a, "tolist"):
        a, b = list(a), list(b)
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.mark.parametrize("name", MESSAGES, ids=MESSAGES)
def test_message_serialization_round_trip(name):
    from rclpy.serialization import deserialize_message, serialize_message

    from sa_qd_msgs import msg

    cls = getattr(msg, name)
    original = _filled(cls)
    data = serialize_message(original)
    back = deserialize_message(data, cls)
    assert _same(original, back)
    assert not _same(cls(), back)  # the filled message differs from the default one


def test_service_types_round_trip():
    from rclpy.serialization import deserialize_message, serialize_message

    from sa_qd_msgs import msg
    from sa_qd_msgs.msg import EvaluationResult, Scenario
    from sa_qd_msgs.srv import EvaluateScenario

    req = EvaluateScenario.Request(run_id="r", evaluation_id=5, policy="ho",
                                   options_json='{"rate_hz": 20}')
    req.scenario = _filled(Scenario)
    back = deserialize_message(serialize_message(req), EvaluateScenario.Request)
    assert _same(req, back)
    res = EvaluateScenario.Response()
    res.result = _filled(EvaluationResult)
    res.result.ok, res.result.error = False, "scenario.goal_x[0]: bad"
    back = deserialize_message(serialize_message(res), EvaluateScenario.Response)
    assert _same(res, back)
    assert back.result.measures.names == ["goal_distance", "human_variation"]
    # the response carries exactly one EvaluationResult, not a copy of its fields
    assert list(EvaluateScenario.Response.get_fields_and_field_types()) == ["result"]
    assert set(msg.Measures.get_fields_and_field_types()) == {"names", "values"}


@pytest.mark.ros
def test_service_call_between_two_processes():
    """scripts/checks/ros_selfcheck.py starts a server process and calls it with the real types."""
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "checks" / "ros_selfcheck.py")],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "service call between two processes: ok" in out.stdout
