"""A harness for other people's nodes (issue 22): one commander per episode, stepping records
that are true, one ``goals`` pose per goal, errors that say what happened, readable bags.
Real worker, real nodes (the example node of examples/ and tests/ros/nodes/probe_assist.py)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.ros.conftest import ROOT, SCENARIOS
from tests.ros.test_worker_standard import custom_data, start_example

pytestmark = pytest.mark.ros

NS = "/sa_qd/workers/w1"
OPTS = {"tick_timeout_s": 3, "ready_timeout_s": 20}


def probe(start_node, *args: str, sim_time: bool = True):
    ros = ["--ros-args", "-r", f"__ns:={NS}"]
    if sim_time:
        ros += ["-p", "use_sim_time:=true", "-r", f"/clock:={NS}/clock"]
    return start_node("probe_assist.py", *args, *ros, ready="probe ready")


def call(scenario: dict, options: dict | None = None, *, run_id: str = "", evaluation_id: int = 0):
    """The raw EvaluationResult message of one request to worker w1."""
    from sa_qd_worker.ros.ros_client import WorkerClient, make_request

    with WorkerClient(worker_id="w1", discover_timeout_s=30) as client:
        req = make_request(scenario, options={**OPTS, **(options or {})}, run_id=run_id,
                           evaluation_id=evaluation_id)
        return client.call(req, timeout_s=120).result


def test_one_pose_per_goal_and_stepping_record(start_worker, start_node, tmp_path):
    """The obstacle space's goal is one ``goals`` pose (its 3 grasp orientations on
    ``grasp_poses``); a clean sim-time episode's record: one command per tick; the bag says
    bit-identical and holds the record."""
    start_worker("--policy", "external", "--contract", "standard")
    probe(start_node)
    res = call(SCENARIOS["obstacle"])
    assert res.ok, res.error
    log = (tmp_path / "probe_assist.py.log").read_text()
    assert "goals 1 grasp_poses 3" in log, log
    rec = res.stepping
    assert (rec.ticks, rec.commands, rec.ticks_without_command, rec.late_commands, rec.extra_commands) == \
        (res.ticks, res.ticks, 0, 0, 0)
    assert rec.publishers == 1 and rec.last_command_tick == res.ticks - 1
    meta = custom_data(res.bag_path)
    assert meta["sa_qd.bit_identical"] == "true"
    assert json.loads(meta["sa_qd.stepping_record"])["commands"] == res.ticks


def test_two_publishers_fail_naming_the_other(ros_group, tmp_path, start_worker):
    """Two copies of the example node publish cmd_vel: the evaluation fails saying so and
    naming both nodes; the failed attempt's bag says not bit-identical, is named ``-failed``
    and rosbags' AnyReader reads its ok: false result."""
    from sa_qd_worker.ros.bag import read_messages

    start_worker("--policy", "external", "--contract", "standard")
    start_example(ros_group, tmp_path, NS, name="first")
    start_example(ros_group, tmp_path, NS, "-r", "__node:=second_copy", name="second")
    time.sleep(1.0)
    res = call(SCENARIOS["two_goals"], {"ready_timeout_s": 5}, run_id="r", evaluation_id=17)
    assert not res.ok
    assert "one publisher of /sa_qd/workers/w1/cmd_vel (found 2" in res.error, res.error
    assert "/sa_qd/workers/w1/second_copy" in res.error and "/sa_qd/workers/w1/nearest_goal_blend" in res.error
    bag = Path(res.bag_path)
    assert bag.name == "eval_17_w1-failed", bag
    assert custom_data(str(bag))["sa_qd.bit_identical"] == "false"
    results = [m for t, _, _, m in read_messages(bag) if t == f"{NS}/result"]  # rosbags' AnyReader
    assert len(results) == 1 and not results[0].ok and results[0].error == res.error


def test_node_that_dies_mid_episode_is_told_apart(start_worker, start_node):
    """A node that exits after 30 commands: "answered ticks 0-29, then stopped publishing (its
    publisher left the graph)"; a node that never sends: "no command ever arrived"."""
    start_worker("--policy", "external", "--contract", "standard")
    probe(start_node, "--exit-after", "30")
    res = call(SCENARIOS["two_goals"])
    assert not res.ok
    assert "your node answered ticks 0-29, then stopped publishing" in res.error, res.error
    assert "its publisher left the graph" in res.error, res.error
    assert res.stepping.commands == 30 and res.stepping.last_command_tick == 29


def test_wrong_message_type_is_named(start_worker, start_node):
    """A TwistStamped command where the worker expects Twist: the error names the type found."""
    start_worker("--policy", "external", "--contract", "standard")
    probe(start_node, "--stamped")
    res = call(SCENARIOS["two_goals"], {"ready_timeout_s": 4})
    assert not res.ok
    assert "found only /sa_qd/workers/w1/probe_assist (geometry_msgs/msg/TwistStamped)" in res.error, res.error
    assert "--robot-stamped" in res.error


def test_off_tick_stamps_fail(start_worker, start_node):
    """TwistStamped commands stamped 10 ms after the tick they answer fail the evaluation."""
    start_worker("--policy", "external", "--contract", "standard", "--robot-stamped")
    probe(start_node, "--stamped", "--stamp-offset-ms", "10")
    res = call(SCENARIOS["two_goals"])
    assert not res.ok and "not on the tick it answers" in res.error, res.error
    assert res.stepping.late_commands == 1


def test_stamped_on_tick_passes(start_worker, start_node):
    start_worker("--policy", "external", "--contract", "standard", "--robot-stamped")
    probe(start_node, "--stamped")
    res = call(SCENARIOS["obstacle"])
    assert res.ok, res.error
    assert res.stepping.late_commands == 0 and res.stepping.commands == res.ticks


def test_slow_node_in_wall_clock_mode_is_counted(start_worker, start_node, tmp_path):
    """A node that sleeps 30 ms per 25 ms period, wall-clock stepping: the record counts the
    ticks without a command and the worker warns with the count."""
    start_worker("--policy", "external", "--contract", "standard", "--stepping", "wall-clock")
    probe(start_node, "--sleep-ms", "30", sim_time=False)
    res = call(SCENARIOS["obstacle"])
    assert res.ok, res.error
    rec = res.stepping
    assert rec.ticks == res.ticks and rec.ticks_without_command > 0 and rec.largest_gap >= 1
    assert rec.commands < rec.ticks
    log = (tmp_path / "worker-w1.log").read_text(errors="replace")
    assert f"missed {rec.ticks_without_command} of {rec.ticks} ticks" in log, log[-2000:]
    assert custom_data(res.bag_path)["sa_qd.bit_identical"] == "false"


def test_late_node_and_restart(ros_group, start_worker, start_node, tmp_path):
    """A node started after the request was sent is waited for (ready_timeout_s); a node
    killed and restarted between evaluations serves the next one."""
    from sa_qd_worker.ros.ros_client import WorkerClient, make_request

    start_worker("--policy", "external", "--contract", "standard")
    with WorkerClient(worker_id="w1", discover_timeout_s=30) as client:
        import threading

        out = {}
        t = threading.Thread(target=lambda: out.setdefault(
            "res", client.call(make_request(SCENARIOS["obstacle"], options=OPTS), timeout_s=120).result))
        t.start()
        time.sleep(2.0)
        node = probe(start_node)
        t.join(130)
    assert out["res"].ok, out["res"].error
    node.kill()
    node.wait(10)
    probe(start_node)
    # The killed node's publisher stays on the graph until its DDS lease ends (~20 s): until
    # then the arm sees two commanders and says so; the master's retry is what serves it.
    deadline = time.monotonic() + 60
    while True:
        res = call(SCENARIOS["obstacle"])
        if res.ok or time.monotonic() > deadline:
            break
        assert "more than one commander" in res.error, res.error
        time.sleep(2.0)
    assert res.ok, res.error
    assert res.ticks == out["res"].ticks


def test_compare_runs_pairs_runs_as_given(tmp_path):
    a, b = tmp_path / "x" / "one", tmp_path / "y" / "two"
    for d in (a, b):
        d.mkdir(parents=True)
        (d / "evaluations.jsonl").write_text(json.dumps({"id": 0, "params": [1.0], "outcome": "reached"}) + "\n")
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "checks" / "compare_runs.py"), str(a), str(b)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "identical" in out.stdout, out.stdout
    (b / "evaluations.jsonl").write_text(json.dumps({"id": 0, "params": [1.0], "outcome": "timeout"}) + "\n")
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "checks" / "compare_runs.py"), str(a), str(b)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "1 differ" in out.stdout, out.stdout


def test_two_user_inputs_fail_live_naming_both(ros_group, tmp_path):
    """``sa-qd live`` with its user input node and a second one in its namespace (two
    publishers of human/cmd_vel): the episode fails with an error naming both nodes."""
    scenario = tmp_path / "scenario.json"
    scenario.write_text(json.dumps(SCENARIOS["two_goals"]))
    ros_group.python("-m", "sa_qd_worker.ros.user_input_node", "--ros-args", "-r", "__ns:=/sa_qd/live",
                     "-r", "__node:=second_input", "-r", "human/cmd_vel_in:=/teleop/cmd_vel", name="second_input",
                     cwd=str(ROOT))
    log = tmp_path / "live.log"
    live = ros_group.python("-m", "sa_qd_master.cli.main", "live", str(scenario), "--twist-topic", "/teleop/cmd_vel",
                            "--wait-timeout", "5", "--bag-dir", str(tmp_path / "bags"), name="live",
                            stdout=log.open("wb"), cwd=str(ROOT))
    assert live.wait(timeout=60) == 1, log.read_text()
    result = json.loads(log.read_text().strip().splitlines()[-1])
    error = result["error"]
    assert not result["ok"] and "one publisher of /sa_qd/live/human/cmd_vel (found 2" in error, error
    assert "/sa_qd/live/user_input (geometry_msgs/msg/Twist)" in error, error
    assert "/sa_qd/live/second_input (geometry_msgs/msg/Twist)" in error, error


def test_user_input_beside_the_simulated_user_fails_naming_both(ros_group, start_worker):
    """A worker's simulated user and a user input node both on human/cmd_vel (sa-qd
    contract): the evaluation fails naming both."""
    start_worker()
    ros_group.python("-m", "sa_qd_worker.ros.user_input_node", "--ros-args", "-r", f"__ns:={NS}", name="user_input",
                     cwd=str(ROOT))
    # The user input node prints no ready line: until its publisher is discovered an episode
    # has one commander and may run; the rule is checked once the second one is on the graph.
    deadline = time.monotonic() + 60
    while True:
        res = call(SCENARIOS["two_goals"], {"ready_timeout_s": 5})
        if not res.ok or time.monotonic() > deadline:
            break
        time.sleep(1.0)
    assert not res.ok
    assert f"one publisher of {NS}/human/cmd_vel (found 2" in res.error, res.error
    assert f"{NS}/human (geometry_msgs/msg/Twist)" in res.error and f"{NS}/user_input (" in res.error, res.error


def test_node_restarted_right_before_a_request_keeps_tick_0(ros_group, start_worker, start_node):
    """A node ended and restarted just before each request (the old one leaves the graph,
    the new one has as many endpoints): the arm sees new endpoint GIDs and lets the graph
    settle, so the first attempt gets every tick, tick 0 included."""
    start_worker("--policy", "external", "--contract", "standard")
    node = probe(start_node)
    first = call(SCENARIOS["obstacle"])
    assert first.ok, first.error
    for _ in range(3):
        ros_group.end(node)
        node = probe(start_node)
        res = call(SCENARIOS["obstacle"])
        assert res.ok, res.error
        rec = res.stepping
        assert (rec.commands, rec.extra_commands, rec.ticks_without_command, rec.last_command_tick) == \
            (first.ticks, 0, 0, first.ticks - 1), (rec, first.stepping)
        assert res.ticks == first.ticks and res.assessment == first.assessment
