"""An evaluation over ROS topics is bit-identical to the in-process one, for every policy."""

from __future__ import annotations

import pytest

from sa_qd_assist.policies.registry import POLICY_NAMES as POLICIES
from sa_qd_worker.sim.human_model import ADVANCE_RULES
from tests.ros.conftest import SCENARIOS

pytestmark = pytest.mark.ros


def _compare(ros: dict, ref: dict) -> dict:
    """Keys whose values differ (every in-process key but wall_time must be equal, exactly)."""
    return {k: (ros.get(k), ref[k]) for k in ref if k != "wall_time" and ros.get(k) != ref[k]}


def test_ros_matches_in_process_every_policy(start_worker):
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    start_worker("--nodes", "inprocess")
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for policy in POLICIES:
            for name, scenario in SCENARIOS.items():
                ros = client.evaluate(scenario, policy=policy, options={"record": False}, timeout_s=60)
                ref = evaluate_scenario(scenario, {"policy": policy})
                assert _compare(ros, ref) == {}, f"{policy} / {name}"
                assert ros["policy"] == policy and ros["worker_id"] == "w1"
        for rule in ADVANCE_RULES:  # the rule reaches the human node through EpisodeStart
            for policy in ("ho", "blend-timid"):
                ros = client.evaluate(SCENARIOS["two_goals"], policy=policy,
                                      options={"record": False, "advance_rule": rule}, timeout_s=60)
                ref = evaluate_scenario(SCENARIOS["two_goals"], {"policy": policy, "advance_rule": rule})
                assert _compare(ros, ref) == {}, f"{policy} / {rule}"
                assert ros["advance_rule"] == rule


def test_recording_viz_changes_nothing(start_worker):
    """Bags with the visualization topics (/tf read from PyBullet every tick, markers): the
    results stay bit-identical to the in-process ones, in both sim modes."""
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    start_worker()
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for sim in ("kinematic", "dynamic"):
            for name, scenario in SCENARIOS.items():
                ros = client.evaluate(scenario, policy="ho", options={"sim": sim, "record_viz": True}, timeout_s=60)
                ref = evaluate_scenario(scenario, {"policy": "ho", "sim": sim})
                assert _compare(ros, ref) == {}, f"{sim} / {name}"
                assert ros["bag_path"]


def test_ros_matches_in_process_separate_processes(start_worker):
    """Same with the human and assistance nodes in their own processes (policy switched
    through the assistance node's parameter service), and at another rate."""
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    start_worker("--nodes", "processes", "--policy", "blend-timid")
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for policy, rate in (("", 40.0), ("ho", 20.0), ("blend-aggressive", 40.0)):
            ros = client.evaluate(SCENARIOS["two_goals"], policy=policy,
                                  options={"record": False, "rate_hz": rate}, timeout_s=60)
            ref = evaluate_scenario(SCENARIOS["two_goals"], {"policy": policy or "blend-timid", "rate_hz": rate})
            assert _compare(ros, ref) == {}, policy


def test_evaluate_over_ros_function(start_worker):
    """The client entry used by ``sa-qd evaluate --transport ros``: same keys as in-process."""
    from sa_qd_assist.core.scenario import Scenario
    from sa_qd_worker.ros.ros_client import evaluate_over_ros
    from sa_qd_worker.sim.episode import evaluate_scenario

    start_worker()
    scenario = Scenario.from_dict(SCENARIOS["obstacle"])
    out = evaluate_over_ros(scenario, policy="ho", options={"sim": "kinematic"}, timeout_s=60,
                            worker_id="w1", start_worker=False)
    ref = evaluate_scenario(SCENARIOS["obstacle"], {"policy": "ho"})
    assert _compare(out, ref) == {}
    assert set(ref) | {"policy", "wall_time"} <= set(out)
    assert out["bag_path"]


def test_ros_matches_in_process_single_threaded_executor(start_worker):
    """The fallback executor (--executor single) gives the same, bit-identical results."""
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario

    _, info = start_worker("--executor", "single")
    assert info["executor"] == "single"
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for name, scenario in SCENARIOS.items():
            ros = client.evaluate(scenario, policy="blend-aggressive", options={"record": False}, timeout_s=60)
            ref = evaluate_scenario(scenario, {"policy": "blend-aggressive"})
            assert _compare(ros, ref) == {}, name
