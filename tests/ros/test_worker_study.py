"""A worker evaluates a request only under the master's study (real worker processes, real
client, real master): the request's study digest must be the worker's."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.ros.conftest import ROOT, SCENARIOS

pytestmark = pytest.mark.ros

STUDIES = ROOT / "examples" / "studies"


def test_worker_under_one_study_refuses_a_request_made_under_another(ros_group, start_worker):
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.study import load_study

    mine = load_study(STUDIES / "distance-variation-2g.toml").digest()
    other = load_study(STUDIES / "distance-rationality-2g.toml").digest()
    _, info = start_worker("--study", str(STUDIES / "distance-variation-2g.toml"), "--no-bags", worker_id="ws")
    assert info["study"] == mine
    start_worker("--no-bags", worker_id="wn")
    sc = SCENARIOS["two_goals"]
    with WorkerClient(worker_id="ws", discover_timeout_s=20) as client:
        with pytest.raises(RuntimeError, match=rf"study: the request was made under study {other[:12]}; this worker "
                                               rf"runs study 'distance-variation' {mine[:12]}"):
            client.evaluate(sc, policy="ho", options={"study_digest": other}, timeout_s=60)
        with pytest.raises(RuntimeError, match="study: the request was made under no study file"):
            client.evaluate(sc, policy="ho", options={}, timeout_s=60)
        out = client.evaluate(sc, policy="ho", options={"study_digest": mine}, timeout_s=60)
        assert out["worker_id"] == "ws" and out["outcome"]
    with WorkerClient(worker_id="wn", discover_timeout_s=20) as client:
        with pytest.raises(RuntimeError, match="this worker was started without --study"):
            client.evaluate(sc, policy="ho", options={"study_digest": mine}, timeout_s=60)
        assert client.evaluate(sc, policy="ho", options={}, timeout_s=60)["worker_id"] == "wn"


def test_worker_refuses_a_bad_study_file(ros_group, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((STUDIES / "obstacle.toml").read_text().replace("radius = 0.07", "radius = 0.5"))
    proc = ros_group.python("-m", "sa_qd_master.cli.main", "worker", "--id", "wb", "--no-bags", "--study", str(bad),
                            name="worker-bad", stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=str(ROOT))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert err.decode().strip().splitlines()[-1] == (f"sa-qd worker: {bad}: obstacles[0].radius: expected a value "
                                                    "in (0, 0.1], got 0.5")


def _records(out: Path) -> list[dict]:
    keys = ("id", "params", "scenario", "assessment", "measures", "reached", "collided", "outcome")
    recs = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines() if line.strip()]
    return sorted(({k: r.get(k) for k in keys} for r in recs), key=lambda r: r["id"])


def test_search_from_the_study_over_ros_is_the_named_space_in_process(ros_group, tmp_path):
    """A small fixed-seed search: --study over a ROS worker (started with the study) gives the
    evaluations of --space in-process; a master under another study gets its requests refused.
    One request in flight, so that the search is told in the order of the serial in-process run
    (MAP-Elites' mutations after the first 6 depend on what the archive holds when asked)."""
    study = STUDIES / "obstacle.toml"
    ros_group.python("-m", "sa_qd_master.cli.main", "worker", "--id", "a", "--no-bags", "--study", str(study),
                     name="worker-a", stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=str(ROOT))
    small = ["--algorithm", "map-elites", "--evaluations", "12", "--seed", "5", "--set", "map_elites.n_init=6",
             "--set", "dispatch.in_flight_per_worker=1"]
    ros_out, local_out = tmp_path / "ros", tmp_path / "local"
    master = ros_group.python("-m", "sa_qd_master.cli.main", "master", "--study", str(study), "--out", str(ros_out),
                              "--no-progress", "--no-plots", "--wait-workers", "1", "--wait-timeout", "60", *small,
                              name="master", cwd=str(ROOT))
    out, _ = master.communicate(timeout=300)
    assert master.returncode == 0, out
    local = subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "master", "--space", "obstacle",
                            "--goals", "1", "--policy", "blend-timid", "--transport", "local", "--procs", "0",
                            "--out", str(local_out), "--no-progress", "--no-plots", *small],
                           capture_output=True, cwd=str(ROOT), timeout=300)
    assert local.returncode == 0, local.stderr
    assert _records(ros_out) == _records(local_out)
    assert (ros_out / "study.toml").read_bytes() == study.read_bytes()
    other = ros_group.python("-m", "sa_qd_master.cli.main", "master", "--study",
                             str(STUDIES / "distance-variation-2g.toml"), "--out", str(tmp_path / "other"),
                             "--no-progress", "--no-plots", "--wait-workers", "1", "--wait-timeout", "60",
                             "--set", "dispatch.max_retries=0", *small, name="master-other", cwd=str(ROOT),
                             stderr=subprocess.PIPE)
    _, err = other.communicate(timeout=300)
    assert other.returncode != 0
    assert "study: the request was made under study" in err.decode()


def test_trace_measures_over_ros_are_the_in_process_ones(ros_group, start_worker):
    """The episode-trace measures a study asks for (options_json.measures) come back from a ROS
    worker bit-identical to the in-process episode's, and nothing else changes."""
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    names = ["min_obstacle_clearance", "ee_path_length", "belief_time", "goal_changes"]
    start_worker("--no-bags", worker_id="wm")
    sc = {**SCENARIOS["two_goals"], "obstacle": {"x": 0.08, "y": 0.0, "radius": 0.04}}
    local = evaluate_scenario(sc, {"policy": "ho", "measures": names})
    with WorkerClient(worker_id="wm", discover_timeout_s=20) as client:
        out = client.evaluate(sc, policy="ho", options={"measures": names}, timeout_s=60)
        with pytest.raises(RuntimeError, match=r"options_json\.measures: expected a list of"):
            client.evaluate(sc, policy="ho", options={"measures": ["collision"]}, timeout_s=60)
    assert out["measures"] == local["measures"]
    assert (out["assessment"], out["outcome"]) == (local["assessment"], local["outcome"])
