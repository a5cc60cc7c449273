"""scripts/checks/ at a tiny size: the identity check and the run comparison find what they must.

(ros_selfcheck's test is tests/ros/test_interfaces.py::test_service_call_between_two_processes, keyboard_check's
tests/ros/test_teleop_keyboard.py; compare_runs is also run over ROS by tests/ros/.)"""

from __future__ import annotations

import json
import os
import sys

import pytest

from tests.scripts.conftest import run_script, small_run


def test_check_identical_writes_and_compares(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    run_script("checks/check_identical.py", str(a), "--first", "2")
    run_script("checks/check_identical.py", str(b), "--first", "2")
    same = run_script("checks/check_identical.py", "--compare", str(a), str(b))
    assert same.stdout.startswith("identical: 2 episodes + 2 evaluate_scenario calls")
    data = json.loads(b.read_text())
    data["cases"][1]["result"]["assessment"] = (1.5).hex()
    b.write_text(json.dumps(data))
    diff = run_script("checks/check_identical.py", "--compare", str(a), str(b), check=False)
    assert diff.returncode == 1 and diff.stdout.startswith("DIFFERENT: 1 of 2 episodes differ, first [1]")


def test_check_identical_refuses_a_bad_size(tmp_path):
    out = run_script("checks/check_identical.py", str(tmp_path / "x.json"), "--first", "0", check=False)
    assert out.returncode == 2 and "--first" in out.stderr and not (tmp_path / "x.json").exists()


def test_compare_runs_same_seed_identical_other_seed_not(tmp_path):
    args = ("--algorithm", "random", "--space", "distance-variation", "--evaluations", "6", "--rate", "10")
    a = small_run(tmp_path / "a", *args, "--seed", "1")
    b = small_run(tmp_path / "b", *args, "--seed", "1")
    c = small_run(tmp_path / "c", *args, "--seed", "2")
    assert run_script("checks/compare_runs.py", str(a), str(b)).returncode == 0
    out = run_script("checks/compare_runs.py", str(a), str(c), check=False)
    assert out.returncode == 1, out.stdout


@pytest.mark.slow
def test_fixed_searches_twice_compare_identical(tmp_path):
    env = dict(os.environ, FIXED_SEARCHES_EVALUATIONS="6")
    sa_qd = f"{sys.executable} -m sa_qd_master.cli.main"
    for name in ("one", "two"):
        run_script("checks/fixed_searches.sh", str(tmp_path / name), sa_qd, env=env)
    runs = sorted(p.name for p in (tmp_path / "one").iterdir())
    assert runs == ["cma-es", "cma-mae", "cma-me", "map-elites", "me-rat", "obst", "random"]
    out = run_script("checks/compare_runs.py", str(tmp_path / "one"), str(tmp_path / "two"))
    assert len(out.stdout.splitlines()) >= 7, out.stdout
