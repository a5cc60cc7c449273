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
    # topics of a type without a Python package here (tf2_msgs, visualization_msgs) are skipped
    skipped = summary["play"]["skipped"]
    playable = {t: v for t, v in expected.items() if not any(s.startswith(f"{t} (") for s in skipped)}
    assert summary["play"]["published"] == sum(len(v) for v in playable.values())
    assert f"{ns}/ee_pose" in playable and "/robot_description" in playable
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


def test_replay_video(start_worker, ros_group, tmp_path):
    """--video: a GIF of the recorded joint states at --fps of sim time, a PNG of the last
    state; MP4 without ffmpeg is a clear error (exit 2)."""
    import shutil

    from PIL import Image

    bag = _evaluate_one(start_worker, ros_group, None)
    ticks = len(_bag_hashes(bag)["/sa_qd/workers/w1/joint_states"])
    for name, size in (("episode.gif", "160x120"), ("last.png", "200x150")):
        out = subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "replay", str(bag), "--video",
                              str(tmp_path / name), "--fps", "10", "--size", size],
                             capture_output=True, text=True, timeout=120, cwd=str(ROOT))
        assert out.returncode == 0, out.stderr
        report = json.loads(out.stdout.strip().splitlines()[-1])["video"]
        with Image.open(tmp_path / name) as im:
            assert im.size == tuple(int(v) for v in size.split("x"))
            frames = getattr(im, "n_frames", 1)
        if name.endswith(".gif"):  # 10 fps of a 40 Hz recording: every 4th state, and the last
            assert frames == report["frames"] and abs(frames - ticks / 4) <= 2
        else:
            assert frames == report["frames"] == 1
    if shutil.which("ffmpeg") is None:
        out = subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "replay", str(bag), "--video",
                              str(tmp_path / "x.mp4")], capture_output=True, text=True, timeout=120, cwd=str(ROOT))
        assert out.returncode == 2 and "MP4 needs ffmpeg" in out.stderr

