"""Helpers of the worker tests: start ``sa-qd worker`` (and test nodes) in a RosProcessGroup."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NODES = Path(__file__).resolve().parent / "nodes"

#: Scenarios of the identity tests: 2 goals, 3 goals, obstacle (1 goal), a far disturbance.
SCENARIOS = {
    "two_goals": {"goals": [[0.05, 0.1], [0.2, 0.15]], "human_goal": 0,
                  "disturbances": [0.01, -0.02, 0.03, 0.0, 0.01], "obstacle": None},
    "three_goals": {"goals": [[0.0, 0.2], [0.125, 0.1], [0.25, 0.05]], "human_goal": 2,
                    "disturbances": [-0.05, 0.05, -0.05, 0.05, -0.05], "obstacle": None},
    "obstacle": {"goals": [[0.15, 0.15]], "human_goal": 0, "disturbances": [0.0, 0.02, 0.0, -0.02, 0.0],
                 "obstacle": {"x": 0.13, "y": 0.02, "radius": 0.04}},
}


def wait_for_line(log: Path, proc, prefix: str, timeout_s: float) -> dict:
    """Poll ``log`` (the process's stdout file) for a JSON line starting with ``prefix``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if log.exists():
            for line in log.read_text(errors="replace").splitlines():
                if line.startswith(prefix):
                    return json.loads(line)
        if proc.poll() is not None:
            raise RuntimeError(f"process exited ({proc.returncode}):\n{log.read_text(errors='replace')[-3000:]}")
        time.sleep(0.05)
    raise TimeoutError(f"no '{prefix}' line within {timeout_s} s:\n{log.read_text(errors='replace')[-3000:]}")


@pytest.fixture
def start_worker(ros_group, tmp_path):
    """``start_worker(*args, worker_id='w1') -> (proc, ready_info)``: an ``sa-qd worker`` process
    (bags under tmp_path/bags) whose ready line was seen; this process joins its ROS domain."""

    def start(*args: str, worker_id: str = "w1", bag_dir: Path | None = None, timeout_s: float = 60.0):
        log = tmp_path / f"worker-{worker_id}.log"
        bags = bag_dir or tmp_path / "bags"
        proc = ros_group.python("-m", "sa_qd_master.cli.main", "worker", "--id", worker_id, "--bag-dir", str(bags),
                                *args, name=f"worker-{worker_id}", stdout=log.open("wb"), cwd=str(ROOT))
        info = wait_for_line(log, proc, '{"event": "ready"', timeout_s)
        ros_group.apply_to_current_process()
        return proc, info

    return start


@pytest.fixture
def start_node(ros_group, tmp_path):
    """``start_node(script, *args) -> proc``: a test node from tests/ros/nodes, its output in tmp_path."""

    def start(script: str, *args: str, ready: str | None = None, timeout_s: float = 30.0):
        log = tmp_path / f"{script}.log"
        proc = ros_group.python(str(NODES / script), *args, name=script, stdout=log.open("wb"))
        if ready:
            deadline = time.monotonic() + timeout_s
            while ready not in (log.read_text(errors="replace") if log.exists() else ""):
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"{script} not ready:\n{log.read_text(errors='replace')}")
                time.sleep(0.05)
        return proc

    return start
