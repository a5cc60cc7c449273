"""The master over real ROS 2 worker processes: every algorithm, faults, resume, joins."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

SMALL = ["--set", "map_elites.n_init=8", "--set", "emitters.n_emitters=2", "--set", "emitters.batch_size=4",
         "--set", "cma_es.popsize=6"]


def _worker(group, wid: str, tmp: Path, *extra: str):
    return group.python("-m", "sa_qd_master.cli.main", "worker", "--id", wid, "--bag-dir", str(tmp / "bags" / wid),
                        *extra, name=f"worker-{wid}", stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _master(group, out: Path, *args: str, wait: int = 2):
    return group.python("-m", "sa_qd_master.cli.main", "master", "--out", str(out), "--no-progress", "--no-plots",
                        "--wait-workers", str(wait), "--wait-timeout", "60", *args, name="master")


def _records(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines() if line.strip()]


def _finish(proc, timeout: float = 300) -> str:
    out, _ = proc.communicate(timeout=timeout)
    text = out.decode(errors="replace") if out else ""
    assert proc.returncode == 0, text
    return text


def _assert_exact(out: Path, k: int) -> list[dict]:
    recs = _records(out)
    ids = [r["eval_id"] if "eval_id" in r else r["id"] for r in recs]
    assert sorted(ids) == list(range(k)), ids
    return recs


@pytest.mark.parametrize("algorithm", ["map-elites", "cma-es", "random", "cma-me", "cma-mae"])
def test_search_per_algorithm_with_two_workers(ros_group, tmp_path, algorithm):
    for wid in ("a", "b"):
        _worker(ros_group, wid, tmp_path, "--no-bags")
    out = tmp_path / "run"
    k = 24
    _finish(_master(ros_group, out, "--algorithm", algorithm, "--space", "distance-variation", "--goals", "2",
                    "--evaluations", str(k), "--seed", "3", "--rate", "10", *SMALL))
    recs = _assert_exact(out, k)
    assert {r["worker"] if "worker" in r else r["worker_id"] for r in recs} <= {"a", "b"}
    assert (out / "archive.csv").exists() and (out / "elites.csv").exists()


def test_worker_killed_mid_run_still_completes(ros_group, tmp_path):
    a = _worker(ros_group, "a", tmp_path, "--no-bags")
    _worker(ros_group, "b", tmp_path, "--no-bags")
    out = tmp_path / "run"
    k = 60
    master = _master(ros_group, out, "--algorithm", "map-elites", "--space", "distance-variation",
                     "--evaluations", str(k), "--seed", "1", "--rate", "10", "--set",
                     "dispatch.request_timeout_s=5.0", *SMALL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "evaluations.jsonl").exists() and len(_records(out)) >= 10:
            break
        time.sleep(0.2)
    os.killpg(a.pid, signal.SIGKILL)
    _finish(master)
    _assert_exact(out, k)


def test_master_killed_and_resumed(ros_group, tmp_path):
    for wid in ("a", "b"):
        _worker(ros_group, wid, tmp_path, "--no-bags")
    out = tmp_path / "run"
    k = 60
    args = ["--algorithm", "map-elites", "--space", "distance-variation", "--evaluations", str(k), "--seed", "2",
            "--rate", "10", *SMALL]
    master = _master(ros_group, out, *args)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "evaluations.jsonl").exists() and len(_records(out)) >= 25:
            break
        time.sleep(0.1)
    os.killpg(master.pid, signal.SIGKILL)
    master.wait()
    before = len(_records(out))
    assert 0 < before < k
    resumed = ros_group.python("-m", "sa_qd_master.cli.main", "master", "--resume", str(out), "--no-progress",
                               "--no-plots", "--wait-workers", "2", name="master-resume")
    _finish(resumed)
    _assert_exact(out, k)


def test_worker_joining_mid_run_gets_work(ros_group, tmp_path):
    _worker(ros_group, "a", tmp_path, "--no-bags")
    out = tmp_path / "run"
    # At 20 Hz one worker does ~15 evaluations/s here (measured); the late one needs ~5 s to start
    # (imports, the 2 s duplicate-id check, discovery): 300 evaluations leave it time to join.
    k = 300
    master = _master(ros_group, out, "--algorithm", "random", "--space", "distance-variation", "--evaluations",
                     str(k), "--seed", "4", "--rate", "20", *SMALL, wait=1)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "evaluations.jsonl").exists() and len(_records(out)) >= 5:
            break
        time.sleep(0.1)
    _worker(ros_group, "late", tmp_path, "--no-bags")
    _finish(master)
    recs = _assert_exact(out, k)
    workers = [r.get("worker", r.get("worker_id")) for r in recs]
    assert "late" in workers


@pytest.mark.parametrize("algorithm", ["cma-es", "random"])
def test_synchronous_algorithms_repeat_with_one_worker(ros_group, tmp_path, algorithm):
    _worker(ros_group, "solo", tmp_path, "--no-bags")
    archives = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        _finish(_master(ros_group, out, "--algorithm", algorithm, "--space", "distance-rationality",
                        "--evaluations", "18", "--seed", "9", "--rate", "10", *SMALL, wait=1))
        archives.append((out / "archive.csv").read_text())
    assert archives[0] == archives[1]
