"""sa_qd_assist.ros.conversions / lockstep / request_options / bag: pure parts of the ROS worker
(no rclpy.init)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from sa_qd_assist.core.scenario import Scenario, ScenarioError, build_scene
from sa_qd_assist.ros import conversions as cv
from sa_qd_worker.ros.request_options import EvaluationOptions, parse_options, resolve_policy
from sa_qd_worker.sim.lockstep import TickInputs

SC = {"goals": [[0.05, 0.1], [0.2, 0.15]], "human_goal": 1, "disturbances": [0.01, -0.02, 0.0, 0.05, -0.05],
      "obstacle": None}
SC_OB = {"goals": [[0.15, 0.18]], "human_goal": 0, "disturbances": [0.0] * 5,
         "obstacle": {"x": 0.1, "y": 0.05, "radius": 0.04}}


@pytest.mark.parametrize("module", ["sa_qd_assist.ros.conversions", "sa_qd_worker.sim.lockstep",
                                    "sa_qd_worker.ros.request_options", "sa_qd_worker.ros.bag"])
def test_pure_modules_import_no_rclpy(module):
    code = f"import sys, {module}; sys.exit(1 if 'rclpy' in sys.modules else 0)"
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0


@pytest.mark.parametrize("d", [SC, SC_OB], ids=["goals", "obstacle"])
def test_scenario_round_trip_exact(d):
    sc = Scenario.from_dict(d)
    back = Scenario.from_dict(cv.scenario_dict_from_msg(cv.scenario_msg(sc)))
    assert back == sc


def test_scenario_msg_errors_use_request_field_names():
    m = cv.scenario_msg(SC)
    m.goal_x = [0.05, 0.31]
    with pytest.raises(ScenarioError) as exc:
        Scenario.from_dict(cv.scenario_dict_from_msg(m))
    assert cv.request_field(str(exc.value)) == "scenario.goal_x[1]: 0.31 outside [0, 0.25]"
    m.goal_y = [0.1]
    with pytest.raises(ScenarioError, match=r"scenario.goal_y: expected 2 entries \(as goal_x\), got 1"):
        cv.scenario_dict_from_msg(m)
    assert cv.request_field("human_goal: 3 outside [0, 1]") == "scenario.human_goal: 3 outside [0, 1]"


@pytest.mark.parametrize("d", [SC, SC_OB], ids=["goals", "obstacle"])
def test_scene_round_trip_exact(d):
    scene = build_scene(Scenario.from_dict(d))
    m = cv.scene_msg(scene, episode=5, dt=0.025)
    back = cv.scene_from_msg(m)
    assert m.episode == 5 and m.dt == 0.025
    for g, h in zip(scene.goals, back.goals, strict=True):
        assert np.array_equal(g.position, h.position) and np.array_equal(g.targets, h.targets)
        assert np.array_equal(g.target_quats, h.target_quats)
    if scene.obstacle_center is None:
        assert back.obstacle_center is None
    else:
        assert np.array_equal(scene.obstacle_center, back.obstacle_center)
        assert back.obstacle_radius == scene.obstacle_radius


def test_twist_pose_belief_exact_and_serializable():
    from rclpy.serialization import deserialize_message, serialize_message

    rng = np.random.default_rng(0)
    v = rng.normal(size=6)
    t = deserialize_message(serialize_message(cv.twist_msg(v)), type(cv.twist_msg(v)))
    assert np.array_equal(cv.twist_from_msg(t), v)
    pos, quat = rng.normal(size=3), rng.normal(size=4)
    p = cv.pose_msg(pos, quat, cv.tick_ns(3, 1 / 40))
    p2 = deserialize_message(serialize_message(p), type(p))
    assert all(np.array_equal(a, b) for a, b in zip(cv.pose_from_msg(p2), (pos, quat), strict=True))
    assert cv.stamp_ns(p2) == 75_000_000  # tick 3 at 40 Hz = 0.075 s
    b = cv.belief_msg(np.array([0.2, 0.5, 0.3]), math.nan, episode=9, ns=0)
    assert b.confidence == pytest.approx(0.2) and math.isnan(b.blend_alpha) and b.episode == 9
    probs, alpha = cv.belief_from_msg(b)
    assert probs.tolist() == [0.2, 0.5, 0.3] and math.isnan(alpha)
    with pytest.raises(ValueError, match="finite"):
        cv.twist_msg([0, 0, math.inf, 0, 0, 0])


def test_result_dict_round_trip():
    result = {"assessment": 2.5, "reached": True, "collided": False, "ticks": 100, "outcome": "reached",
              "measures": {"goal_distance": 0.4, "rationality": 80.0}, "final_belief": [0.99, 0.01],
              "rate_hz": 40.0, "sim": "kinematic", "policy": "ho", "wall_time": 0.5}
    m = cv.result_msg(result, ok=True, run_id="r", evaluation_id=3, bag_path="/b", worker_id="w")
    back = cv.result_dict_from_msg(m)
    assert {k: back[k] for k in result} == result
    assert back["bag_path"] == "/b" and back["worker_id"] == "w"
    assert list(back)[: len(cv.RESULT_KEYS)] == list(cv.RESULT_KEYS)
    assert list(m.measures.names) == ["goal_distance", "rationality"] and list(m.measures.values) == [0.4, 80.0]


def test_failed_result_msg_keeps_the_request_fallbacks():
    m = cv.result_msg(None, ok=False, error="boom", run_id="r", evaluation_id=4, worker_id="w",
                      policy="ho", sim="dynamic", rate_hz=20.0)
    assert (m.ok, m.error, m.run_id, m.evaluation_id, m.worker_id) == (False, "boom", "r", 4, "w")
    assert (m.policy, m.sim, m.rate_hz) == ("ho", "dynamic", 20.0) and list(m.measures.names) == []


def test_new_messages_serialize():
    from rclpy.serialization import deserialize_message, serialize_message

    from sa_qd_msgs.msg import EpisodeAck, EpisodeStart

    start = EpisodeStart(episode=3, rate_hz=40.0, lockstep=True, scenario=cv.scenario_msg(SC_OB))
    back = deserialize_message(serialize_message(start), EpisodeStart)
    assert back.episode == 3 and back.lockstep and back.scenario.obstacle.radius == 0.04
    ack = deserialize_message(serialize_message(EpisodeAck(episode=3, node="/h")), EpisodeAck)
    assert ack.node == "/h"


def test_tick_inputs_lockstep_fifo_and_missing():
    q = TickInputs(lockstep=True)
    assert q.missing() == ["user", "robot", "belief"]
    q.push_robot(np.ones(6))
    q.push_user(np.zeros(6))
    q.push_user(np.full(6, 2.0))
    assert q.missing() == ["belief"]
    with pytest.raises(RuntimeError, match="waiting for belief"):
        q.pop()
    q.push_belief(np.array([0.5, 0.5]), 0)
    s = q.pop()
    assert s.user_twist.tolist() == [0.0] * 6 and s.robot_twist.tolist() == [1.0] * 6 and s.belief_ns == 0
    assert q.missing() == ["robot", "belief"]  # the second user twist waits for its tick
    q.clear()
    assert q.missing() == ["user", "robot", "belief"]


def test_tick_inputs_live_sample_and_hold():
    q = TickInputs(lockstep=False)
    s = q.latest()
    assert s.robot_twist.tolist() == [0.0] * 6 and s.user_twist is None and s.belief is None
    q.push_robot(np.ones(6))
    q.push_robot(np.full(6, 3.0))
    assert q.latest().robot_twist.tolist() == [3.0] * 6 and q.latest().robot_twist.tolist() == [3.0] * 6
    with pytest.raises(RuntimeError, match="lockstep"):
        q.pop()


def test_parse_options():
    assert parse_options("") == EvaluationOptions()
    o = parse_options('{"rate_hz": 20, "sim": "dynamic", "record": false, "compression": "none"}')
    assert (o.rate_hz, o.sim, o.record, o.compression) == (20.0, "dynamic", False, "none")
    assert parse_options('{"advance_rule": "reference"}').advance_rule == "reference"
    for text, match in [("[1]", "expected a JSON object"), ('{"x": 1}', r"unknown key\(s\) x"),
                        ('{"rate_hz": 0.5}', r"rate_hz: 0.5 outside \[1, 1000\]"),
                        ('{"rate_hz": true}', "rate_hz: expected a (finite )?number"),
                        ('{"sim": "fast"}', "sim: expected one of"),
                        ('{"record": 1}', "record: expected true or false"),
                        ('{"tick_timeout_s": 0}', r"tick_timeout_s: 0 outside \(0, inf\]"),
                        ('{"advance_rule": "near"}', "advance_rule: expected one of"),
                        ("{", "invalid JSON")]:
        with pytest.raises(ValueError, match=match):
            parse_options(text)


def test_resolve_policy():
    assert resolve_policy("", worker_assist="ho") == "ho"
    assert resolve_policy("blend-timid", worker_assist="ho") == "blend-timid"
    assert resolve_policy("", worker_assist="external") == "external"
    with pytest.raises(ValueError, match="external assistance node"):
        resolve_policy("ho", worker_assist="external")
    with pytest.raises(ValueError, match="needs a worker started with --policy external"):
        resolve_policy("external", worker_assist="ho")
    with pytest.raises(ValueError, match="expected one of"):
        resolve_policy("hoo", worker_assist="ho")


def test_run_token_is_parsed_checked_and_never_recorded():
    from sa_qd_worker.ros.request_options import check_token, parse_options

    opts = parse_options('{"token": "s3cret", "rate_hz": 20}')
    assert opts.token == "s3cret" and "token" not in opts.to_dict() and "s3cret" not in repr(opts)
    check_token("s3cret", "s3cret")
    check_token("anything", "")  # a worker without a token serves any request
    with pytest.raises(ValueError, match="run token") as err:
        check_token("guess", "s3cret")
    assert "s3cret" not in str(err.value) and "guess" not in str(err.value)
    with pytest.raises(ValueError, match=r"options_json\.token"):
        parse_options('{"token": 7}')
