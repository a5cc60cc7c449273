"""The surrogate search over real ROS 2 workers: the in-process archive, and a resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.ros.test_master_search import _assert_exact, _finish, _master, _records, _worker

pytestmark = pytest.mark.ros

SMALL = ["--set", "surrogate.n_init=12", "--set", "surrogate.round_size=8", "--set", "surrogate.inner_iterations=5",
         "--set", "surrogate.n_emitters=2", "--set", "surrogate.batch_size=6", "--set", "surrogate.n_trees=8"]
ARGS = ["--algorithm", "surrogate", "--space", "distance-variation", "--goals", "2", "--seed", "5", "--rate", "10",
        *SMALL]


def _elites(out: Path) -> list[tuple[str, str, str]]:
    """(cell, eval id, objective) of every elite: the archive without timings."""
    import csv

    with open(out / "archive.csv", newline="") as f:
        return sorted((r["index"], r["eval_id"], r["objective"]) for r in csv.DictReader(f))


def test_surrogate_over_ros_gives_the_in_process_archive(ros_group, tmp_path):
    for wid in ("a", "b"):
        _worker(ros_group, wid, tmp_path, "--no-bags")
    k = 40
    ros_out = tmp_path / "ros"
    _finish(_master(ros_group, ros_out, *ARGS, "--evaluations", str(k)))
    local_out = tmp_path / "local"
    subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "master", "--transport", "local", "--procs", "2",
                    "--out", str(local_out), "--no-progress", "--no-plots", *ARGS, "--evaluations", str(k)],
                   check=True, timeout=600, env=dict(os.environ))
    _assert_exact(ros_out, k)
    _assert_exact(local_out, k)
    params = {r["id"]: r["params"] for r in _records(local_out)}
    assert {r["id"]: r["params"] for r in _records(ros_out)} == params
    assert _elites(ros_out) == _elites(local_out)


def test_surrogate_master_killed_and_resumed_finishes_its_budget(ros_group, tmp_path):
    for wid in ("a", "b"):
        _worker(ros_group, wid, tmp_path, "--no-bags")
    out = tmp_path / "run"
    k = 48
    master = _master(ros_group, out, *ARGS, "--evaluations", str(k))
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        if (out / "evaluations.jsonl").exists() and len(_records(out)) >= 22:  # inside the model's rounds
            break
        time.sleep(0.1)
    os.killpg(master.pid, signal.SIGKILL)
    master.wait()
    before = len(_records(out))
    assert 12 < before < k
    resumed = ros_group.python("-m", "sa_qd_master.cli.main", "master", "--resume", str(out), "--no-progress",
                               "--no-plots", "--wait-workers", "2", name="master-resume")
    _finish(resumed)
    recs = _assert_exact(out, k)
    assert len(recs) == k  # exactly the budget: nothing lost, nothing counted twice
