"""A real search over a lab's node that crashes (issue 22): ``sa-qd master --policy
external`` over a standard-contract worker driving tests/ros/nodes/probe_assist.py; the node
is killed (SIGKILL: its publisher lingers until its DDS lease ends) and restarted mid-search,
then the master is killed and resumed. The run ends with exactly its budget, and the
records tell what happened to every failed attempt: its ``-failed`` bag holds an ``ok:
false`` result with the error, the master logged the same error for that evaluation, and
the retry that counted has the plain bag name and its line in evaluations.jsonl."""

from __future__ import annotations

import json
import os
import re
import signal
import time
from pathlib import Path

import pytest

from tests.ros.conftest import ROOT
from tests.ros.test_master_search import _assert_exact, _records
from tests.ros.test_worker_harness import probe
from tests.ros.test_worker_standard import custom_data

pytestmark = pytest.mark.ros

#: What a failed attempt of this test may say: the killed node's silence, the restarted
#: node beside the dead one's lingering publisher, or a node not back yet.
DIAGNOSES = ("then stopped publishing", "no command ever arrived", "more than one commander",
             "one publisher of /sa_qd/workers/w1/cmd_vel (found 2", "peers not connected")


def _wait_records(out: Path, n: int, proc, timeout_s: float = 180.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if (out / "evaluations.jsonl").exists() and len(_records(out)) >= n:
            return
        assert proc.poll() is None, f"master exited ({proc.returncode})"
        time.sleep(0.05)
    raise TimeoutError(f"fewer than {n} evaluations within {timeout_s} s")


def test_node_killed_restarted_and_master_resumed(ros_group, start_worker, start_node, tmp_path):
    from sa_qd_worker.ros.bag import read_messages

    start_worker("--policy", "external", "--contract", "standard")
    node = probe(start_node)
    out = tmp_path / "run"
    k = 14
    logs = [tmp_path / "master-1.log", tmp_path / "master-2.log"]
    # Small and slow-ish: 10 Hz, the worker's time-outs set from the master (dispatch.*).
    master = ros_group.python(
        "-m", "sa_qd_master.cli.main", "master", "--out", str(out), "--no-progress", "--no-plots",
        "--wait-workers", "1", "--wait-timeout", "60", "--policy", "external", "--algorithm", "random",
        "--space", "distance-variation",
        "--goals", "2", "--evaluations", str(k), "--seed", "6", "--rate", "10",
        "--set", "dispatch.tick_timeout_s=2", "--set", "dispatch.ready_timeout_s=12",
        "--set", "dispatch.max_retries=5", name="master", stdout=logs[0].open("wb"), cwd=str(ROOT))
    _wait_records(out, 3, master)
    os.killpg(node.pid, signal.SIGKILL)  # mid-episode: the worker is never idle with 2 requests queued
    node.wait(10)
    time.sleep(1.0)
    probe(start_node)
    _wait_records(out, 8, master)
    os.killpg(master.pid, signal.SIGKILL)
    master.wait(10)
    before = len(_records(out))
    assert 8 <= before < k
    resumed = ros_group.python("-m", "sa_qd_master.cli.main", "master", "--resume", str(out), "--no-progress",
                               "--no-plots", "--wait-workers", "1", name="master-resume",
                               stdout=logs[1].open("wb"), cwd=str(ROOT))
    assert resumed.wait(240) == 0, logs[1].read_text(errors="replace")[-3000:]
    recs = _assert_exact(out, k)
    assert len(recs) == k  # exactly the budget: nothing lost, nothing counted twice

    # Every evaluation that counted has its plain-named bag; every failed attempt a -failed one.
    counted = {r["id"]: r for r in recs}
    # (``-2`` when the killed master's last request was answered and the resumed one sent it again)
    assert all(re.fullmatch(rf"eval_{r['id']}_w1(-\d+)?", Path(r["bag_path"]).name) for r in recs), recs
    failed = sorted(tmp_path.glob("bags/*/eval_*_w1-failed*"))
    assert failed, "the killed node failed no attempt"
    attempts = []
    for bag in failed:
        eid = int(re.match(r"eval_(\d+)_w1-failed", bag.name).group(1))
        results = [m for t, _, _, m in read_messages(bag) if t == "/sa_qd/workers/w1/result"]
        assert len(results) == 1 and not results[0].ok and results[0].evaluation_id == eid
        error = results[0].error
        assert any(d in error for d in DIAGNOSES), error
        assert custom_data(str(bag))["sa_qd.bit_identical"] == "false"
        assert json.loads(custom_data(str(bag))["sa_qd.options"])["tick_timeout_s"] == 2.0  # from dispatch.*
        assert eid in counted  # a retry counted (its bag checked above)
        attempts.append((eid, error))
    # The killed episode ends on the node's silence ("answered ticks 0-k, then stopped
    # publishing") or, when the restarted node came up first, on the dead one's publisher
    # still beside it ("more than one commander"): either way it names what happened.
    assert any(("your node answered ticks 0-" in e and "then stopped publishing" in e)
               or "more than one commander" in e for _, e in attempts), attempts
    # The master's log says the same, per evaluation (failures answered to the killed master
    # may be missing there; none is logged that no bag has).
    logged = [line for log in logs for line in log.read_text(errors="replace").splitlines()
              if re.search(r"evaluation \d+ failed \(attempt \d+ of 6, worker w1\)", line)]
    assert logged
    for line in logged:
        eid = int(re.search(r"evaluation (\d+) failed", line).group(1))
        assert any(e == eid and error in line for e, error in attempts), line
