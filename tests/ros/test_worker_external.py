"""An external assistance node (a test node in its own process, written from docs/topics.md
only) is driven through the contract; a remapped topic works."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from tests.ros.conftest import SCENARIOS

pytestmark = pytest.mark.ros


def test_external_assistance_node_through_remapped_topics(start_worker, start_node):
    """Worker --policy external; the external node publishes its command on /ext/robot_cmd and
    the worker is told so with ``--ros-args -r cmd_vel:=/ext/robot_cmd``."""
    from sa_qd_worker.ros.bag import read_messages
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external", "--ros-args", "-r", "cmd_vel:=/ext/robot_cmd")
    start_node("external_assist.py", "--ns", "/sa_qd/workers/w1", "--ros-args", "-r", "cmd_vel:=/ext/robot_cmd",
               ready="ready")
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for name in ("two_goals", "obstacle"):
            res = client.evaluate(SCENARIOS[name], timeout_s=60)
            assert res["policy"] == "external" and res["ticks"] > 10
            msgs = list(read_messages(Path(res["bag_path"]), deserialize=False))
            counts = Counter(t for t, _, _, _ in msgs)
            assert counts["/ext/robot_cmd"] == res["ticks"]  # recorded under the remapped name
            assert "/sa_qd/workers/w1/cmd_vel" not in counts
            # pure teleoperation: the robot command is the human's, tick by tick
            user = [raw for t, _, _, raw in msgs if t == "/sa_qd/workers/w1/human/cmd_vel"]
            robot = [raw for t, _, _, raw in msgs if t == "/ext/robot_cmd"]
            assert robot == user
            n_goals = len(SCENARIOS[name]["goals"])
            assert res["final_belief"] == [1.0 / n_goals] * n_goals


def test_remapped_topic_with_separate_processes(start_worker):
    """``--ros-args -r ee_pose:=arm/pose`` reaches every node, children included; results stay
    identical to in-process."""
    from sa_qd_worker.ros.bag import read_messages
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    start_worker("--nodes", "processes", "--ros-args", "-r", "ee_pose:=arm/pose")
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        res = client.evaluate(SCENARIOS["three_goals"], policy="ho", timeout_s=60)
        topics = dict(client.node.get_topic_names_and_types())
    ref = evaluate_scenario(SCENARIOS["three_goals"], {"policy": "ho"})
    assert {k: res[k] for k in ref if k != "wall_time"} == {k: ref[k] for k in ref if k != "wall_time"}
    assert "/sa_qd/workers/w1/arm/pose" in topics and "/sa_qd/workers/w1/ee_pose" not in topics
    counts = Counter(t for t, _, _, _ in read_messages(Path(res["bag_path"]), deserialize=False))
    assert counts["/sa_qd/workers/w1/arm/pose"] == res["ticks"]
