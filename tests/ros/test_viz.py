"""sa_qd_worker.ros.viz: /tf, /tf_static, /robot_description and markers written with rosbags'
type store (no tf2_msgs / visualization_msgs wheel), decoded by both readers, TF tree whole."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.core.scenario import Scenario, build_scene
from sa_qd_worker.ros.bag import BagRecorder, read_messages
from sa_qd_worker.ros.viz import VIZ_TOPICS, VizRecorder, _Msgs, belief_colour, tf_message_cdr, tf_tree_problems
from sa_qd_worker.sim.arm import JacoArm
from sa_qd_worker.sim.human_model import SimulatedHuman
from tests.ros.conftest import SCENARIOS


@pytest.fixture(scope="module")
def arm():
    with JacoArm() as a:
        yield a


def test_tf_cdr_is_rosbags_serialization(arm):
    m = _Msgs()
    cases = [[("base_link", n, p, q) for n, p, q in arm.link_poses()],
             [("a", "bb", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0)), ("abc", "x", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0))],
             []]
    for transforms in cases:
        for ns in (0, 5, 1_234_567_890_123):
            ref = m.cdr(m.TFMessage(transforms=[m.transform(ns, *t) for t in transforms]), "tf2_msgs/msg/TFMessage")
            assert tf_message_cdr(ns, transforms) == ref


def test_belief_colour_range():
    assert belief_colour(0.0)[3] == pytest.approx(0.35) and belief_colour(1.0)[3] == pytest.approx(1.0)
    assert belief_colour(2.0) == belief_colour(1.0)


@pytest.mark.parametrize("name", ["three_goals", "obstacle"])
def test_viz_bag_decodes_and_tf_tree_is_connected(arm, tmp_path, name):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    scenario = Scenario.from_dict(SCENARIOS[name])
    scene = build_scene(scenario)
    arm.reset(scene)
    rec = BagRecorder(tmp_path / "bag", start_wall_ns=1_000_000_000)
    viz = VizRecorder(rec, arm, scene, waypoints=SimulatedHuman(scenario, scene).waypoints,
                      human_goal=scenario.human_goal)
    n = scene.n_goals
    viz.start(0)
    for k in range(20):
        viz.tick(k * 25_000_000)
        arm.step(np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]), 0.025)
        b = np.full(n, 1.0 / n)
        b[0] += 0.002 * k * (n > 1)
        viz.belief(k * 25_000_000, b / b.sum())
    path = rec.close()
    assert tf_tree_problems(path) == []
    msgs = list(read_messages(path))
    counts = {}
    for topic, mtype, _, _ in msgs:
        counts[topic] = counts.get(topic, 0) + 1
        assert mtype == {v[0]: v[1] for v in VIZ_TOPICS.values()}[topic]
    assert counts["/tf"] == 20 and counts["/tf_static"] == 1 and counts["/robot_description"] == 1
    assert 1 <= counts["/scene_markers"] < 20  # a belief change below 0.01 is not rewritten
    markers = next(msg for topic, _, _, msg in msgs if topic == "/scene_markers").markers
    kinds = {mk.ns for mk in markers}
    assert {"table", "goals", "belief", "grasp_targets", "user_waypoints"} <= kinds
    assert ("obstacle" in kinds) == (name == "obstacle")
    with next(path.glob("*.mcap")).open("rb") as f:
        decoded = {}
        for _, channel, _, _msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
    assert decoded == counts


def test_tf_tree_problems_reports_a_dangling_frame(arm, tmp_path):
    rec = BagRecorder(tmp_path / "bag", start_wall_ns=0)
    rec.add_topic("/tf", "tf2_msgs/msg/TFMessage")
    rec.write("/tf", 0, tf_message_cdr(0, [("odom", "x", (0, 0, 0), (0, 0, 0, 1))]))
    path = rec.close()
    problems = tf_tree_problems(path)
    assert any("'x' does not reach 'base_link'" in p for p in problems)
