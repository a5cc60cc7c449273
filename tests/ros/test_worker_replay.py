"""``sa-qd replay`` republishes the recorded messages byte for byte; --resimulate reports an
identical result; --plot draws it."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import pytest

from tests.ros.conftest import ROOT, SCENARIOS

pytestmark = pytest.mark.ros


def _bag_hashes(path: Path) -> dict[str, list[str]]:
    from sa_qd_worker.ros.bag import read_messages

    out: dict[str, list[str]] = defaultdict(list)
    for topic, _, _, raw in read_messages(path, deserialize=False):
        # DDS pads a serialized message to 4-byte alignment on the wire (measured: a result
        # ending with a string of odd length arrives with one zero byte more than rclpy's
        # serialize_message wrote to the bag); the content is the same
        out[topic].append(hashlib.sha256(raw + b"\0" * (-len(raw) % 4)).hexdigest())
    return dict(out)


def _evaluate_one(start_worker, ros_group, worker_proc_holder) -> Path:
    from sa_qd_worker.ros.ros_client import WorkerClient

    proc, _ = start_worker()
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        res = client.evaluate(SCENARIOS["two_goals"], policy="blend-aggressive", timeout_s=60)
    ros_group.end(proc)  # no live publisher may mix into what the replay sends
    return Path(res["bag_path"])


def test_replay_republishes_recorded_messages(start_worker, start_node, ros_group, tmp_path):
    bag = _evaluate_one(start_worker, ros_group, None)
    expected = _bag_hashes(bag)
    ns = "/sa_qd/workers/w1"
    specs = [f"{ns}/ee_pose:geometry_msgs/msg/PoseStamped", f"{ns}/cmd_vel:geometry_msgs/msg/Twist",
             f"{ns}/belief:sa_qd_msgs/msg/Belief", f"{ns}/scene:sa_qd_msgs/msg/Scene:latched",
             f"{ns}/result:sa_qd_msgs/msg/EvaluationResult:latched",
             # a remapped replay: the clock goes to /replayed_clock
             "/replayed_clock:rosgraph_msgs/msg/Clock"]
    counted = [spec.split(":")[0] for spec in specs]
    out = tmp_path / "seen.json"
    counter = start_node("raw_counter.py", str(out), *specs, ready="counter ready")
    log = tmp_path / "replay.log"
    t0 = time.monotonic()
    replay = ros_group.python("-m", "sa_qd_master.cli.main", "replay", str(bag), "--speed", "4", "--delay", "0.2",
                              *[a for t in counted for a in ("--wait-for", t)],
                              "--ros-args", "-r", f"{ns}/clock:=/replayed_clock",
                              name="replay", stdout=log.open("wb"), cwd=str(ROOT))
    assert replay.wait(timeout=60) == 0, log.read_text()
    elapsed = time.monotonic() - t0
    summary = json.loads(log.read_text().strip().splitlines()[-1])
    print(summary)
    ticks = len(expected[f"{ns}/ee_pose"])
    # recorded pace: ticks / 40 Hz of sim time, at 4x
    assert summary["play"]["duration_s"] == pytest.approx(ticks / 40.0 / 4.0, abs=0.3)
    assert elapsed > ticks / 40.0 / 4.0
    assert summary["play"]["published"] == sum(len(v) for v in expected.values())
    time.sleep(0.5)
    ros_group.end(counter)
    seen = json.loads(out.read_text())
    for topic in (f"{ns}/ee_pose", f"{ns}/cmd_vel", f"{ns}/belief", f"{ns}/scene", f"{ns}/result"):
        assert seen[topic] == expected[topic], topic
    assert seen["/replayed_clock"] == expected[f"{ns}/clock"]


def test_replay_resimulate_and_plot(start_worker, ros_group, tmp_path):
    bag = _evaluate_one(start_worker, ros_group, None)
    png = tmp_path / "episode.png"
    out = subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "replay", str(bag), "--resimulate",
                          "--plot", str(png)], capture_output=True, text=True, timeout=120, cwd=str(ROOT))
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["resimulate"]["identical"] is True and report["resimulate"]["differences"] == {}
    assert report["resimulate"]["policy"] == "blend-aggressive"
    assert png.stat().st_size > 10_000
    assert "play" not in report

