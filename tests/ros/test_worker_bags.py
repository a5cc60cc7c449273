"""A bag per evaluation, complete (every topic of the contract), read back by rosbags'
AnyReader and by the mcap reader with the ROS 2 decoder; a dead worker leaves no
bag that looks complete."""

from __future__ import annotations

import os
import signal
import time
from collections import Counter
from pathlib import Path

import pytest

from tests.ros.conftest import SCENARIOS

pytestmark = pytest.mark.ros

NS = "/sa_qd/workers/w1"
TOPICS = {
    "clock": "rosgraph_msgs/msg/Clock", "joint_states": "sensor_msgs/msg/JointState",
    "ee_pose": "geometry_msgs/msg/PoseStamped", "scene": "sa_qd_msgs/msg/Scene",
    "episode_start": "sa_qd_msgs/msg/EpisodeStart", "episode_ack": "sa_qd_msgs/msg/EpisodeAck",
    "human/cmd_vel": "geometry_msgs/msg/Twist", "cmd_vel": "geometry_msgs/msg/Twist",
    "belief": "sa_qd_msgs/msg/Belief", "scenario": "sa_qd_msgs/msg/Scenario",
    "result": "sa_qd_msgs/msg/EvaluationResult",
}
#: The visualization topics (absolute names, sa_qd_worker/ros/viz.py).
VIZ = {"/tf": "tf2_msgs/msg/TFMessage", "/tf_static": "tf2_msgs/msg/TFMessage",
       "/robot_description": "std_msgs/msg/String", "/scene_markers": "visualization_msgs/msg/MarkerArray"}


def _expected_counts(ticks: int) -> dict[str, int]:
    per_tick = {"clock", "joint_states", "ee_pose", "human/cmd_vel", "cmd_vel"}
    out = {f"{NS}/{t}": (ticks if t in per_tick else 1) for t in TOPICS}
    out[f"{NS}/belief"] = ticks + 1  # the ready signal, then one per tick
    out.update({"/tf": ticks, "/tf_static": 1, "/robot_description": 1})
    return out


def _without_markers(counts: Counter) -> dict[str, int]:
    """The counts but ``/scene_markers`` (one at the start, then one per belief change)."""
    out = dict(counts)
    assert 1 <= out.pop("/scene_markers") <= out[f"{NS}/belief"]
    return out


def test_bag_per_evaluation_read_by_both_readers(start_worker, tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    from sa_qd_worker.ros.bag import typestore
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.ros.viz import tf_tree_problems

    start_worker()
    results = []
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for i, name in enumerate(("two_goals", "obstacle")):
            results.append(client.evaluate(SCENARIOS[name], policy="ho", timeout_s=60, run_id="bagtest",
                                           evaluation_id=i))
    paths = [Path(r["bag_path"]) for r in results]
    assert len(set(paths)) == 2
    assert [p.name for p in paths] == ["eval_0_w1", "eval_1_w1"]
    assert not list((tmp_path / "bags").rglob("*.partial"))
    for res, path in zip(results, paths, strict=True):
        assert (path / "metadata.yaml").is_file()
        # rosbags AnyReader: every topic, the right types and counts, the result last.
        with AnyReader([path], default_typestore=typestore()) as reader:
            types = {c.topic: c.msgtype for c in reader.connections}
            assert types == {**{f"{NS}/{t}": mt for t, mt in TOPICS.items()}, **VIZ}
            counts = Counter(c.topic for c, _, _ in reader.messages())
            assert _without_markers(counts) == _expected_counts(res["ticks"])
            for conn, _, raw in reader.messages():  # every message deserializes
                reader.deserialize(raw, conn.msgtype)
            last = list(reader.messages())[-1]
            stored = reader.deserialize(last[2], last[0].msgtype)
            assert last[0].topic == f"{NS}/result"
            assert stored.ok and stored.assessment == res["assessment"] and stored.ticks == res["ticks"]
            assert list(stored.final_belief) == res["final_belief"]
            assert stored.bag_path == str(path)
        # mcap reader with the ROS 2 decoder: every message decodes.
        mcaps = list(path.glob("*.mcap"))
        assert len(mcaps) == 1
        with mcaps[0].open("rb") as f:
            decoded = Counter()
            result = None
            for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                decoded[channel.topic] += 1
                if channel.topic.endswith("/result"):
                    result = msg
        assert dict(decoded) == dict(counts)
        # Every marker's frame and every URDF link reaches base_link through /tf, /tf_static.
        assert tf_tree_problems(path) == []
        assert result.outcome == res["outcome"] and result.assessment == res["assessment"]
        assert list(result.measures.names) == list(res["measures"])


def test_bag_compression_none_and_record_false(start_worker, tmp_path):
    from rosbags.highlevel import AnyReader

    from sa_qd_worker.ros.bag import typestore
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker()
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        plain = client.evaluate(SCENARIOS["two_goals"], options={"compression": "none"}, timeout_s=60)
        zstd = client.evaluate(SCENARIOS["two_goals"], options={"compression": "zstd"}, timeout_s=60)
        off = client.evaluate(SCENARIOS["two_goals"], options={"record": False}, timeout_s=60)
        no_viz = client.evaluate(SCENARIOS["two_goals"], options={"record_viz": False}, timeout_s=60)
    size = {k: sum(p.stat().st_size for p in Path(r["bag_path"]).glob("*.mcap")) for k, r in
            (("none", plain), ("zstd", zstd))}
    assert size["zstd"] < size["none"]
    assert off["bag_path"] == ""
    with AnyReader([Path(no_viz["bag_path"])], default_typestore=typestore()) as reader:
        assert not {c.topic for c in reader.connections} & set(VIZ)
    assert {k: v for k, v in no_viz.items() if k not in ("wall_time", "bag_path")} == \
        {k: v for k, v in zstd.items() if k not in ("wall_time", "bag_path")}


def test_killed_worker_leaves_only_a_partial_bag(start_worker, tmp_path):
    """SIGKILL during an episode: the bag stays in <name>.partial/ (no metadata.yaml) and
    replay refuses it."""
    import subprocess
    import sys

    from sa_qd_worker.ros.ros_client import WorkerClient, make_request

    proc, _ = start_worker("--policy", "external")  # no assistance node: the episode waits
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        client.client.call_async(make_request(SCENARIOS["two_goals"], options={"ready_timeout_s": 60},
                                              run_id="killed", evaluation_id=7))
        deadline = time.monotonic() + 20
        partial = tmp_path / "bags" / "killed" / "eval_7_w1.partial"
        while not partial.exists() and time.monotonic() < deadline:
            client.executor.spin_once(timeout_sec=0.05)
        assert partial.is_dir()
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert not (tmp_path / "bags" / "killed" / "eval_7_w1").exists()
    assert not list(partial.rglob("metadata.yaml"))
    out = subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "replay", str(partial)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "not a complete rosbag2 folder" in out.stderr
