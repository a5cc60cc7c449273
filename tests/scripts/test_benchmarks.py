"""scripts/benchmarks/ at a tiny size: each benchmark runs and prints its figures.

(bench_surrogate's smoke test is tests/search/test_bench_surrogate.py, bench_explorer's
tests/report/test_explorer_browser.py::test_bench_explorer_prints_its_figures.)"""

from __future__ import annotations

import json
import math
import os

import pytest

from tests.scripts.conftest import ROOT, run_script


def test_bench_arm_prints_a_row_per_mode_and_rate():
    out = run_script("benchmarks/bench_arm.py", "--repeats", "1", "--seconds", "0.5").stdout
    rows = [line.split() for line in out.splitlines() if line.startswith(("kinematic", "dynamic"))]
    assert [(r[0], r[1]) for r in rows] == [("kinematic", "10Hz"), ("dynamic", "10Hz"), ("kinematic", "20Hz"),
                                            ("dynamic", "20Hz"), ("kinematic", "40Hz"), ("dynamic", "40Hz"),
                                            ("kinematic", "240Hz")]
    for r in rows:
        ms, track_max = float(r[2]), float(r[3].removesuffix("mm"))
        assert ms > 0 and math.isfinite(track_max) and 0 <= track_max < 20  # mm: the arm follows the reference


def test_bench_speedup_against_this_checkout_gives_the_same_results():
    """This checkout as both the base and the new code: the same assessments, a ratio near 1."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = run_script("benchmarks/bench_speedup.py", str(ROOT), "--n", "2", "--blocks", "2", "--policies", "ho",
                     "--kinds", "2goal", "--rate", "20", env=env).stdout
    row = [line for line in out.splitlines() if line.strip().startswith("ho")]
    assert len(row) == 1 and row[0].rstrip().endswith("True"), out
    assert float(row[0].split("|")[3].strip().removesuffix("x")) > 0


@pytest.mark.ros
def test_bench_ros_one_layout_matches_in_process(tmp_path):
    report = tmp_path / "ros.json"
    run_script("benchmarks/bench_ros.py", "--n", "1", "--layouts", "inprocess", "--executors", "events",
               "--json", str(report))
    (lay,) = json.loads(report.read_text())["layouts"]
    assert lay["mismatches"] == 0 and lay["worker_exit"] is not None
    assert lay["ros_evals_per_s"] > 0 and lay["inprocess_evals_per_s"] > 0


@pytest.mark.ros
def test_bench_standard_both_contracts_give_the_same_results(tmp_path):
    report = tmp_path / "standard.json"
    run_script("benchmarks/bench_standard.py", "--n", "1", "--json", str(report))
    data = json.loads(report.read_text())
    assert data["same_results"] is True and data["sa_qd"]["evals_per_s"] > 0 and data["standard"]["evals_per_s"] > 0


@pytest.mark.ros
def test_bench_bag_viz_recording_changes_no_result(tmp_path):
    report = tmp_path / "viz.json"
    run_script("benchmarks/bench_bag_viz.py", "--n", "1", "--scenario", str(ROOT / "examples/scenarios/column.json"),
               "--json", str(report))
    data = json.loads(report.read_text())
    assert data["mismatches"] == 0
    assert data["record_viz_true"]["messages_per_bag"] > data["record_viz_false"]["messages_per_bag"] > 0


def _isolated_ros_env(tmp_path) -> dict:
    from sa_qd_worker.ros.processes import unique_domain_id

    return {**os.environ, "ROS_DOMAIN_ID": str(unique_domain_id()), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "ROS_LOG_DIR": str(tmp_path / "roslog")}


@pytest.mark.ros
def test_bench_ros_floor_prints_the_ms_per_tick_of_its_runs(tmp_path):
    report = tmp_path / "floor.json"
    run_script("benchmarks/bench_ros_floor.py", "--ticks", "50", "--runs", "2", "--json", str(report),
               env=_isolated_ros_env(tmp_path))
    data = json.loads(report.read_text())
    assert data["ticks"] == 50 and len(data["ms_per_tick_runs"]) == 2
    assert data["ms_per_tick"] == pytest.approx(sum(data["ms_per_tick_runs"]) / 2, abs=1e-3)  # the median of two
    assert run_script("benchmarks/bench_ros_floor.py", "--ticks", "0", check=False).returncode == 2


@pytest.mark.ros
def test_bench_ros_ab_of_this_checkout_against_itself_has_no_mismatch(tmp_path):
    out = run_script("benchmarks/bench_ros_ab.py", "--base", str(ROOT), "--n", "1", "--rounds", "1",
                     env=_isolated_ros_env(tmp_path), timeout=900).stdout
    data = json.loads(out[out.index("{"):])
    assert data["evaluations_each"] == 1
    assert data["mismatches"] == {"base-nobags": 0, "base-bags": 0, "new-nobags": 0, "new-bags": 0}


@pytest.mark.ros
def test_profile_ros_names_the_groups_of_a_tick(tmp_path):
    out = run_script("benchmarks/profile_ros.py", "--n", "1", "--top", "3", env=_isolated_ros_env(tmp_path),
                     timeout=900).stdout
    assert "bag (rosbags writer, BagRecorder)" in out and "policy" in out.lower()
