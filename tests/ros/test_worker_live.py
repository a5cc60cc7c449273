"""``sa-qd live``: a separate process publishing sensor_msgs/Joy drives the arm to the goal
at wall-clock pace; the result and a bag are written as usual."""

from __future__ import annotations

import json
import time
from collections import Counter
from pathlib import Path

import pytest

from tests.ros.conftest import ROOT, SCENARIOS

pytestmark = pytest.mark.ros


def test_live_with_joystick_reaches_goal(ros_group, start_node, tmp_path):
    scenario = tmp_path / "scenario.json"
    scenario.write_text(json.dumps(SCENARIOS["two_goals"]))
    ros_group.apply_to_current_process()
    start_node("joy_driver.py", "--joy", "/gamepad", "--ns", "/sa_qd/live", "--goal", "0", ready="ready")
    log = tmp_path / "live.log"
    t0 = time.monotonic()
    live = ros_group.python("-m", "sa_qd_master.cli.main", "live", str(scenario), "--joy-topic", "/gamepad",
                            "--bag-dir", str(tmp_path / "bags"), name="live", stdout=log.open("wb"), cwd=str(ROOT))
    assert live.wait(timeout=60) == 0, log.read_text()
    wall = time.monotonic() - t0
    result = json.loads(log.read_text().strip().splitlines()[-1])
    assert result["reached"] is True and result["outcome"] == "reached"
    # wall-clock pace: the episode took (at least) its sim time
    assert result["wall_time"] >= result["assessment"] - 0.1
    assert wall >= result["assessment"]
    from sa_qd_worker.ros.bag import read_messages

    counts = Counter(t for t, _, _, _ in read_messages(Path(result["bag_path"]), deserialize=False))
    assert counts["/sa_qd/live/ee_pose"] == result["ticks"]
    assert counts["/sa_qd/live/human/cmd_vel"] > 10  # from the joy teleop node
    assert counts["/gamepad"] > 10  # the joystick input itself
    assert counts["/sa_qd/live/result"] == 1


def test_live_with_twist_topic(ros_group, start_node, tmp_path):
    """--twist-topic: any Twist source replaces the joystick (here the joy driver through a
    standalone joy teleop node remapped onto /teleop/cmd_vel); the bag records that input."""
    scenario = tmp_path / "scenario.json"
    scenario.write_text(json.dumps(SCENARIOS["two_goals"]))
    ros_group.apply_to_current_process()
    start_node("joy_driver.py", "--joy", "/pad", "--ns", "/sa_qd/live", "--goal", "0", ready="ready")
    ros_group.python("-m", "sa_qd_worker.ros.joy_teleop_node", "--ros-args", "--params-file",
                     str(ROOT / "sa_qd_worker" / "config" / "joy_teleop.yaml"), "-r", "joy:=/pad",
                     "-r", "human/cmd_vel:=/teleop/cmd_vel", name="teleop", cwd=str(ROOT))
    log = tmp_path / "live.log"
    live = ros_group.python("-m", "sa_qd_master.cli.main", "live", str(scenario), "--twist-topic", "/teleop/cmd_vel",
                            "--bag-dir", str(tmp_path / "bags"), name="live", stdout=log.open("wb"), cwd=str(ROOT))
    assert live.wait(timeout=60) == 0, log.read_text()
    result = json.loads(log.read_text().strip().splitlines()[-1])
    assert result["reached"] is True
    from sa_qd_worker.ros.bag import read_messages

    counts = Counter(t for t, _, _, _ in read_messages(Path(result["bag_path"]), deserialize=False))
    assert counts["/teleop/cmd_vel"] > 10  # the teleop's own Twist is recorded
    assert counts["/sa_qd/live/human/cmd_vel"] > 10  # and the clipped one
