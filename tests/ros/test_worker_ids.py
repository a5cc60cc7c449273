"""Worker ids: a second worker with an id already served refuses to start (they would cross-talk);
a killed worker's requests are re-sent within seconds (its short DDS lease), not after the timeout."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time

import pytest

from tests.ros.conftest import ROOT

pytestmark = pytest.mark.ros


def test_second_worker_with_same_id_refuses_to_start(start_worker, ros_group, tmp_path):
    first, info = start_worker(worker_id="dup")
    assert info["service"] == "/sa_qd/workers/dup/evaluate"
    log = tmp_path / "second.log"
    second = ros_group.python("-m", "sa_qd_master.cli.main", "worker", "--id", "dup", "--no-bags", name="second",
                              stdout=log.open("wb"), stderr=subprocess.STDOUT, cwd=str(ROOT))
    rc = second.wait(timeout=60)
    text = log.read_text(errors="replace")
    assert rc == 1, text
    assert "worker id 'dup' is already in use: /sa_qd/workers/dup/evaluate has a server" in text, text
    assert '"event": "ready"' not in text
    assert first.poll() is None  # the first one keeps serving


def test_killed_worker_requests_resent_within_seconds(ros_group, tmp_path):
    workers = {wid: ros_group.python("-m", "sa_qd_master.cli.main", "worker", "--id", wid, "--no-bags",
                                     name=f"worker-{wid}", stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     cwd=str(ROOT)) for wid in ("a", "b")}
    out, err = tmp_path / "run", tmp_path / "master.err"
    master = ros_group.python("-m", "sa_qd_master.cli.main", "master", "--out", str(out), "--no-plots",
                              "--wait-workers", "2", "--wait-timeout", "60", "--algorithm", "random",
                              "--space", "distance-variation", "--evaluations", "60", "--seed", "5", "--rate", "10",
                              "--set", "dispatch.request_timeout_s=60", name="master",
                              stdout=subprocess.DEVNULL, stderr=err.open("wb"), cwd=str(ROOT))
    evals = out / "evaluations.jsonl"
    deadline = time.monotonic() + 120
    while not (evals.exists() and len(evals.read_text().splitlines()) >= 5):
        assert time.monotonic() < deadline and master.poll() is None, err.read_text(errors="replace")
        time.sleep(0.1)
    os.killpg(workers["a"].pid, signal.SIGKILL)
    t_kill = time.monotonic()
    noticed = None
    while noticed is None and time.monotonic() - t_kill < 30:
        text = err.read_text(errors="replace")
        if "worker a left the graph" in text or "worker a not ready" in text:
            noticed = time.monotonic() - t_kill
        time.sleep(0.05)
    assert noticed is not None and noticed < 10, err.read_text(errors="replace")
    print(f"kill-to-re-send: {noticed:.2f} s")
    assert master.wait(timeout=240) == 0, err.read_text(errors="replace")
    ids = sorted(json.loads(line)["id"] for line in evals.read_text().splitlines() if line.strip())
    assert ids == list(range(60))
