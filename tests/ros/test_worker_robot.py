"""A worker started with ``--robot panda`` (issue 23 item 5): hindsight optimization and blending
over real ROS nodes on the Franka Panda give the in-process results bit for bit, and the bag
(read by rosbags) has the Panda's joint states, TF frames and robot_description."""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import pytest

from tests.ros.conftest import ROOT, SCENARIOS

pytestmark = pytest.mark.ros

NS = "/sa_qd/workers/w1"
PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
PANDA_MOVING = {f"panda_link{i}" for i in range(1, 8)} | {"panda_leftfinger", "panda_rightfinger"}


def _bag_contents(path: Path) -> dict:
    from rosbags.highlevel import AnyReader

    from sa_qd_worker.ros.bag import typestore

    out: dict = {"tf": defaultdict(set), "tf_static": {}, "joint_names": set(), "descriptions": []}
    with AnyReader([path], default_typestore=typestore()) as reader:
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/tf":
                for tf in msg.transforms:
                    out["tf"][tf.header.frame_id].add(tf.child_frame_id)
            elif conn.topic == "/tf_static":
                for tf in msg.transforms:
                    t = tf.transform.translation
                    out["tf_static"][(tf.header.frame_id, tf.child_frame_id)] = (t.x, t.y, t.z)
            elif conn.topic == f"{NS}/joint_states":
                out["joint_names"].add(tuple(msg.name))
            elif conn.topic == "/robot_description":
                out["descriptions"].append(msg.data)
    return out


def test_panda_worker_matches_in_process_and_its_bag_names_the_panda(start_worker):
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.ros.viz import tf_tree_problems
    from sa_qd_worker.sim.episode import evaluate_scenario

    start_worker("--robot", "panda")
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for i, (policy, name) in enumerate((("ho", "two_goals"), ("blend-timid", "two_goals"),
                                             ("ho", "obstacle"))):
            ros = client.evaluate(SCENARIOS[name], policy=policy, timeout_s=120, run_id="panda", evaluation_id=i)
            ref = evaluate_scenario(SCENARIOS[name], {"policy": policy, "robot": "panda"})
            diff = {k: (ros.get(k), ref[k]) for k in ref if k != "wall_time" and ros.get(k) != ref[k]}
            assert diff == {}, f"{policy} / {name}"
            assert ros["outcome"] == "reached"
            path = Path(ros["bag_path"])
            assert tf_tree_problems(path) == []
            bag = _bag_contents(path)
            assert bag["joint_names"] == {tuple(PANDA_JOINTS)}
            assert set(bag["tf"]) == {"base_link"} and bag["tf"]["base_link"] == PANDA_MOVING
            assert bag["tf_static"][("base_link", "panda_link0")] == (0.1, 0.0, 0.0)
            assert {child for _, child in bag["tf_static"]} == {"panda_link0", "panda_link8", "panda_hand",
                                                                 "panda_grasptarget"}
            (description,) = bag["descriptions"]
            root = ET.fromstring(description)
            assert root.get("name") == "panda" and "j2s6s200" not in description
            links = {link.get("name") for link in root.iter("link")}
            assert links == {f"panda_link{i}" for i in range(9)} | {"panda_hand", "panda_leftfinger",
                                                                    "panda_rightfinger", "panda_grasptarget"}
    # sa-qd replay re-simulates the bag on the robot its joint_states name, and draws it
    png = path.parent / "last.png"
    out = subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "replay", str(path), "--resimulate",
                          "--video", str(png), "--size", "160x120"], capture_output=True, text=True, timeout=180,
                         cwd=str(ROOT))
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["resimulate"]["identical"] is True and report["resimulate"]["outcome"] == "reached"
    assert png.stat().st_size > 1000
