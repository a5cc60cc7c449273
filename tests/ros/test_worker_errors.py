"""A malformed request is refused with its reason and the worker answers the next one; a
silent node is a clear evaluation error, not a hang; SIGTERM ends the worker and its children."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from tests.ros.conftest import SCENARIOS

pytestmark = pytest.mark.ros


def test_malformed_requests_refused_then_served(start_worker):
    from sa_qd_worker.ros.ros_client import WorkerClient, make_request

    start_worker()
    good = SCENARIOS["two_goals"]
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        bad_goal = make_request(good, run_id="r", evaluation_id=1)
        bad_goal.scenario.goal_x = [0.05, 0.31]
        cases = [
            (bad_goal, "scenario.goal_x[1]: 0.31 outside [0, 0.25]"),
            (make_request(good, policy="nope"), "policy: expected one of"),
            (make_request(good, policy="external"), "policy: 'external' needs a worker started with"),
            (make_request(good, options={"rate": 3}), "options_json: unknown key(s) rate"),
            (make_request(good, options={"rate_hz": 5000}), "options_json.rate_hz: 5000 outside [1, 1000]"),
        ]
        uneven = make_request(good)
        uneven.scenario.goal_y = [0.1]
        cases.append((uneven, "scenario.goal_y: expected 2 entries"))
        not_json = make_request(good)
        not_json.options_json = "{rate_hz"
        cases.append((not_json, "options_json: invalid JSON"))
        # Issue 15.5: these came back as "internal worker error".
        huge_int = make_request(good)
        huge_int.options_json = '{"rate_hz": 1' + "0" * 400 + "}"
        cases.append((huge_int, "options_json: an integer of 401 digits"))
        deep = make_request(good)
        deep.options_json = '{"policy": ' + "[" * 1500 + "]" * 1500 + "}"
        cases.append((deep, "options_json: nested 1501 levels deep"))
        cases.append((make_request(good, run_id="r" * 300), "run_id: 300 characters (at most 64)"))
        cases.append((make_request(good, run_id="../../x"), "run_id: expected letters"))
        for req, reason in cases:
            res = client.call(req, timeout_s=20).result
            assert not res.ok and reason in res.error, res.error
            assert res.worker_id == "w1"
        res = client.call(make_request(good, run_id="r", evaluation_id=2), timeout_s=60).result
        assert res.ok and res.ticks > 0 and res.run_id == "r" and res.evaluation_id == 2


def test_missing_assistance_node_is_an_error_not_a_hang(start_worker):
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external")
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        t0 = time.monotonic()
        with pytest.raises(RuntimeError, match=r"peers not connected within 1 s: waiting for .*cmd_vel"):
            client.evaluate(SCENARIOS["two_goals"], options={"ready_timeout_s": 1.0}, timeout_s=30)
        assert time.monotonic() - t0 < 10


def test_node_going_silent_mid_episode_is_a_tick_timeout(start_worker, start_node):
    from sa_qd_worker.ros.ros_client import WorkerClient

    start_worker("--policy", "external")
    start_node("external_assist.py", "--ns", "/sa_qd/workers/w1", "--stop-after", "5", ready="ready")
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        with pytest.raises(RuntimeError, match=r"tick 5: no input within 1 s: your node answered ticks 0-4, then "
                                               r"stopped publishing \(.*\): waiting for a robot Twist on "
                                               r"/sa_qd/workers/w1/cmd_vel and a Belief"):
            client.evaluate(SCENARIOS["two_goals"], options={"tick_timeout_s": 1.0}, timeout_s=30)


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(p.name))
            except (OSError, ValueError, IndexError):
                pass
    return out


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["sigterm", "sigint"])
def test_signal_ends_worker_and_children(start_worker, sig):
    proc, _ = start_worker("--nodes", "processes")
    kids = _children(proc.pid)
    assert len(kids) == 2  # human and assistance nodes
    os.kill(proc.pid, sig)  # the worker only: it must end its children itself
    assert proc.wait(timeout=20) == 0
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{k}").exists() and "Z" not in Path(f"/proc/{k}/stat").read_text().split()[2]
              for k in kids if Path(f"/proc/{k}").exists()) and time.monotonic() < deadline:
        time.sleep(0.1)
    alive = [k for k in kids if Path(f"/proc/{k}").exists()]
    assert alive == [], f"children still running: {alive}"


def test_worker_sh_and_cli_help():
    import subprocess

    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([str(root / "scripts" / "worker.sh"), "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "--policy" in out.stdout and "external" in out.stdout
    for cmd in ("replay", "live"):
        out = subprocess.run([str(root / ".venv" / "bin" / "sa-qd"), cmd, "--help"], capture_output=True, text=True,
                             timeout=60)
        assert out.returncode == 0, out.stderr
