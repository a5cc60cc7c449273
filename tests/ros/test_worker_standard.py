"""The standard-message contract (docs/topics.md, "Plugging in your own node"): the
third-party-style example node (examples/third_party_assist_node.py, plain rclpy, no sa-qd
import), unmodified, driven by ``sa-qd worker --policy external --contract standard``."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
import yaml

from tests.ros.conftest import ROOT, SCENARIOS

pytestmark = pytest.mark.ros

EXAMPLE = ROOT / "examples" / "third_party_assist_node.py"
IGNORED = ("wall_time", "bag_path", "worker_id")


def start_example(ros_group, tmp_path, ns: str, *ros_args: str, sim_time: bool = True, name: str = "example"):
    """The example node in ``ns``, wired with remaps only (the five lines of docs/topics.md)."""
    args = ["--ros-args", "-r", f"__ns:={ns}", "-r", "teleop/cmd_vel:=human/cmd_vel",
            "-r", "assist/cmd_vel:=cmd_vel"]
    if sim_time:
        args += ["-p", "use_sim_time:=true", "-r", f"/clock:={ns}/clock"]
    return ros_group.python(str(EXAMPLE), *args, *ros_args, name=name,
                            stdout=(tmp_path / f"{name}.log").open("wb"), stderr=subprocess.STDOUT)


def same(res: dict) -> dict:
    return {k: v for k, v in res.items() if k not in IGNORED}


def evaluate_on(worker_ids: tuple[str, ...], scenario: dict) -> dict[str, dict]:
    """The result of ``scenario`` on each worker, one after the other."""
    from sa_qd_worker.ros.ros_client import WorkerClient

    out = {}
    for wid in worker_ids:
        with WorkerClient(worker_id=wid, discover_timeout_s=30) as client:
            out[wid] = client.evaluate(scenario, options={"tick_timeout_s": 20, "ready_timeout_s": 30},
                                       timeout_s=240)
    return out


def custom_data(bag: str) -> dict:
    meta = yaml.safe_load((Path(bag) / "metadata.yaml").read_text())
    return meta["rosbag2_bagfile_information"]["custom_data"]


def test_example_node_sim_time_is_repeatable(ros_group, tmp_path, start_worker):
    """Three scenarios, then the first again: identical results; the bag holds the standard
    topics, the node's commands (one per tick) and says which stepping ran."""
    from sa_qd_worker.ros.bag import read_messages
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external", "--contract", "standard")
    start_example(ros_group, tmp_path, "/sa_qd/workers/w1")
    results = []
    with WorkerClient(worker_id="w1", discover_timeout_s=30) as client:
        for name in ("two_goals", "three_goals", "obstacle", "two_goals", "three_goals"):
            res = client.evaluate(SCENARIOS[name], options={"tick_timeout_s": 20, "ready_timeout_s": 30},
                                  timeout_s=240)
            assert res["policy"] == "external" and res["ticks"] > 10, res
            results.append(res)
    assert same(results[3]) == same(results[0])
    assert same(results[4]) == same(results[1])
    ns = "/sa_qd/workers/w1"
    counts = Counter(t for t, _, _, _ in read_messages(Path(results[0]["bag_path"]), deserialize=False))
    for topic in ("goals", "objects", "clock", "ee_pose", "joint_states", "human/cmd_vel", "sim_user/cmd_vel"):
        assert counts[f"{ns}/{topic}"] >= 1, (topic, counts)
    assert counts[f"{ns}/cmd_vel"] == results[0]["ticks"]
    assert counts[f"{ns}/human/cmd_vel"] == results[0]["ticks"]
    meta = custom_data(results[0]["bag_path"])
    assert meta["sa_qd.contract"] == "standard" and meta["sa_qd.stepping"] == "sim-time"
    assert meta["sa_qd.bit_identical"] == "true"
    # the node assists: its command is not the user's
    msgs = list(read_messages(Path(results[0]["bag_path"])))
    user = [m for t, _, _, m in msgs if t == f"{ns}/human/cmd_vel"]
    robot = [m for t, _, _, m in msgs if t == f"{ns}/cmd_vel"]
    assert any(abs(u.linear.x - r.linear.x) > 1e-6 for u, r in zip(user, robot, strict=True))
    # sim time never goes backwards across episodes
    clocks = [m.clock.sec * 10**9 + m.clock.nanosec for b in results
              for t, _, _, m in read_messages(Path(b["bag_path"])) if t == f"{ns}/clock"]
    assert clocks == sorted(clocks) and len(set(clocks)) == len(clocks)
    # the latched topics of the last episode (three_goals), as a node joining now gets them
    got = latched(ns)
    assert len(got["goals"].poses) == 3
    assert sorted(m.id for m in got["objects"].markers if m.ns == "objects") == [0, 1, 2]
    assert {t.header.frame_id for t in got["tf_static"].transforms} >= {"base_link"}


def latched(ns: str, timeout_s: float = 20.0) -> dict:
    """The latched standard topics as a late joiner sees them: ``goals``, ``objects``, ``tf_static``."""
    import rclpy
    from geometry_msgs.msg import PoseArray
    from rclpy.executors import SingleThreadedExecutor
    from tf2_msgs.msg import TFMessage
    from visualization_msgs.msg import MarkerArray

    from sa_qd_assist.ros.ros_common import LATCHED_QOS

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    got: dict = {}
    try:
        node = rclpy.create_node("late_joiner", context=ctx)
        for name, cls in (("goals", PoseArray), ("objects", MarkerArray), ("tf_static", TFMessage)):
            node.create_subscription(cls, f"{ns}/{name}", lambda m, k=name: got.setdefault(k, m), LATCHED_QOS)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        deadline = time.monotonic() + timeout_s
        while len(got) < 3 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        ex.shutdown()
        node.destroy_node()
    finally:
        ctx.try_shutdown()
    return got


def test_stamped_topics_give_the_same_results(ros_group, tmp_path, start_worker):
    """TwistStamped in and out (``--user-stamped --robot-stamped``; the node's
    ``user_stamped``/``cmd_stamped``) evaluates exactly as Twist does."""

    start_worker("--policy", "external", "--contract", "standard", worker_id="plain")
    start_worker("--policy", "external", "--contract", "standard", "--user-stamped", "--robot-stamped",
                 worker_id="stamped")
    start_example(ros_group, tmp_path, "/sa_qd/workers/plain", name="plain")
    start_example(ros_group, tmp_path, "/sa_qd/workers/stamped", "-p", "user_stamped:=true", "-p",
                  "cmd_stamped:=true", name="stamped")
    out = evaluate_on(("plain", "stamped"), SCENARIOS["three_goals"])
    assert out["plain"]["ticks"] > 10
    assert same(out["plain"]) == same(out["stamped"])


def test_rate_mismatch_names_the_silent_topic(ros_group, tmp_path, start_worker):
    """A node whose timer is slower than the control rate skips periods: the evaluation fails
    naming the command topic and hinting at the rate."""
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external", "--contract", "standard")
    start_example(ros_group, tmp_path, "/sa_qd/workers/w1", "-p", "rate_hz:=20.0")
    with WorkerClient(worker_id="w1", discover_timeout_s=30) as client:
        with pytest.raises(RuntimeError) as err:
            client.evaluate(SCENARIOS["two_goals"], options={"tick_timeout_s": 3, "ready_timeout_s": 30},
                            timeout_s=240)
        message = str(err.value)
        assert "/sa_qd/workers/w1/cmd_vel" in message and "rate mismatch" in message, message
        assert "tick 0:" in message, message  # a 20 Hz timer first fires at 0.05 s: never within tick 0


def test_wall_clock_stepping_runs_and_says_so(ros_group, tmp_path, start_worker):
    """A node on wall time (no use_sim_time) with ``--stepping wall-clock``: it runs; the bag
    says wall-clock and not bit-identical."""
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external", "--contract", "standard", "--stepping", "wall-clock")
    start_example(ros_group, tmp_path, "/sa_qd/workers/w1", sim_time=False)
    with WorkerClient(worker_id="w1", discover_timeout_s=30) as client:
        res = client.evaluate(SCENARIOS["two_goals"], options={"ready_timeout_s": 30}, timeout_s=240)
    assert res["ticks"] > 10
    meta = custom_data(res["bag_path"])
    assert meta["sa_qd.stepping"] == "wall-clock" and meta["sa_qd.bit_identical"] == "false"


def test_standard_contract_needs_external(tmp_path):
    out = subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "worker", "--contract", "standard",
                          "--no-bags"], capture_output=True, text=True, timeout=120, cwd=str(ROOT))
    assert out.returncode == 2 and "--policy external" in out.stderr, out.stderr


def test_tf2_msgs_type_hash_matches_jazzy():
    """The tf2_msgs built by scripts/setup.sh has the real package's RIHS01 hashes."""
    pytest.importorskip("tf2_msgs")
    import tf2_msgs
    from rosbags.typesys import Stores, get_typestore

    share = Path(tf2_msgs.__file__).resolve().parents[4] / "share" / "tf2_msgs" / "msg"
    store = get_typestore(Stores.ROS2_JAZZY)
    for name in ("TFMessage", "TF2Error"):
        desc = json.loads((share / f"{name}.json").read_text())
        full = f"tf2_msgs/msg/{name}"
        assert [h["hash_string"] for h in desc["type_hashes"] if h["type_name"] == full] == [store.hash_rihs01(full)]


def test_search_finds_failures_of_the_example_node_repeatably(ros_group, tmp_path, start_worker):
    """A real ``sa-qd master`` search over ROS, one worker ``--contract standard`` driving the
    example node unmodified: it finds time-outs, and two runs of one seed give identical
    evaluations (scripts/checks/compare_runs.py)."""
    start_worker("--policy", "external", "--contract", "standard", "--no-bags")
    start_example(ros_group, tmp_path, "/sa_qd/workers/w1")
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name / "run"  # compare_runs.py pairs runs by folder name
        proc = ros_group.python("-m", "sa_qd_master.cli.main", "master", "--out", str(out), "--no-progress",
                                "--no-plots", "--wait-workers", "1", "--wait-timeout", "60",
                                "--algorithm", "map-elites",
                                "--space", "distance-rationality", "--goals", "2", "--evaluations", "30",
                                "--seed", "5", "--policy", "external", "--set", "map_elites.n_init=10",
                                name=f"master-{name}", cwd=str(ROOT))
        text, _ = proc.communicate(timeout=900)
        assert proc.returncode == 0, text.decode(errors="replace") if text else ""
        runs.append(out)
    cmp = subprocess.run([sys.executable, str(ROOT / "scripts" / "checks" / "compare_runs.py"), *map(str, runs)],
                         capture_output=True, text=True, timeout=120)
    assert cmp.returncode == 0, cmp.stdout + cmp.stderr
    recs = [json.loads(line) for line in (runs[0] / "evaluations.jsonl").read_text().splitlines() if line.strip()]
    assert len(recs) == 30
    assert any(not r["reached"] for r in recs), [r["assessment"] for r in recs]
    assert any(r["reached"] for r in recs)


def test_optional_belief_is_recorded_and_reported(start_worker, start_node):
    """A node that publishes a Belief besides its command: the bag records it and the result's
    final belief is the node's."""
    from sa_qd_worker.ros.bag import read_messages
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external", "--contract", "standard")
    ns = "/sa_qd/workers/w1"
    start_node("standard_belief.py", "--belief", "0.25", "0.75", "--ros-args", "-r", f"__ns:={ns}",
               "-p", "use_sim_time:=true", "-r", f"/clock:={ns}/clock", ready="ready")
    with WorkerClient(worker_id="w1", discover_timeout_s=30) as client:
        res = client.evaluate(SCENARIOS["two_goals"], options={"tick_timeout_s": 20, "ready_timeout_s": 30},
                              timeout_s=240)
    assert res["final_belief"] == [0.25, 0.75]
    counts = Counter(t for t, _, _, _ in read_messages(Path(res["bag_path"]), deserialize=False))
    assert counts[f"{ns}/belief"] >= res["ticks"] - 1


def test_node_without_sim_time_is_told_to_use_it(ros_group, tmp_path, start_worker):
    """Sim-time stepping with a node that does not follow /clock: the evaluation fails saying
    how to start it (use_sim_time, the /clock remap, or --stepping wall-clock)."""
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external", "--contract", "standard")
    start_example(ros_group, tmp_path, "/sa_qd/workers/w1", sim_time=False)
    with WorkerClient(worker_id="w1", discover_timeout_s=30) as client:
        with pytest.raises(RuntimeError) as err:
            client.evaluate(SCENARIOS["two_goals"], options={"ready_timeout_s": 5}, timeout_s=240)
    message = str(err.value)
    assert "a subscriber of /sa_qd/workers/w1/clock" in message and "use_sim_time:=true" in message, message
    assert "--stepping wall-clock" in message, message


def test_separate_processes_give_the_same_results(ros_group, tmp_path, start_worker):
    """``--nodes processes`` (the simulated user in its own process, relaying through the arm)
    evaluates exactly as the default layout."""

    start_worker("--policy", "external", "--contract", "standard", worker_id="inproc")
    start_worker("--policy", "external", "--contract", "standard", "--nodes", "processes", worker_id="procs")
    start_example(ros_group, tmp_path, "/sa_qd/workers/inproc", name="inproc")
    start_example(ros_group, tmp_path, "/sa_qd/workers/procs", name="procs")
    out = evaluate_on(("inproc", "procs"), SCENARIOS["obstacle"])
    assert out["inproc"]["ticks"] > 10
    assert same(out["inproc"]) == same(out["procs"])


def test_faster_timer_is_called_once_per_step(ros_group, tmp_path, start_worker):
    """A 100 Hz timer at a 40 Hz control rate: rcl skips the missed periods, one command per
    step, so the results equal the 40 Hz node's."""

    start_worker("--policy", "external", "--contract", "standard", worker_id="at40")
    start_worker("--policy", "external", "--contract", "standard", worker_id="at100")
    start_example(ros_group, tmp_path, "/sa_qd/workers/at40", name="at40")
    start_example(ros_group, tmp_path, "/sa_qd/workers/at100", "-p", "rate_hz:=100.0", name="at100")
    out = evaluate_on(("at40", "at100"), SCENARIOS["two_goals"])
    assert out["at40"]["ticks"] > 10
    assert same(out["at40"]) == same(out["at100"])
