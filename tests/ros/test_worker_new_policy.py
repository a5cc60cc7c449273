"""A policy added as docs/design.md says runs through a real ROS worker, bit-identical to in-process."""

from __future__ import annotations

import pytest

from tests.ros.conftest import ROOT, SCENARIOS, wait_for_line

pytestmark = pytest.mark.ros

#: The worker's launcher: register the example policy, then ``sa-qd worker`` as usual.
LAUNCHER = (
    "import sys\n"
    "from tests.policies import example_policy\n"
    "example_policy.register()\n"
    "from sa_qd_master.cli.main import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def test_registered_policy_over_ros_matches_in_process(ros_group, tmp_path, monkeypatch):
    from sa_qd_assist.policies import registry
    from sa_qd_worker.ros.ros_client import WorkerClient
    from sa_qd_worker.sim.episode import evaluate_scenario
    from tests.policies import example_policy as ex

    log = tmp_path / "worker.log"
    proc = ros_group.python("-c", LAUNCHER, "worker", "--id", "w1", "--bag-dir", str(tmp_path / "bags"),
                            "--nodes", "inprocess", "--policy", ex.NAME,
                            name="worker-w1", stdout=log.open("wb"), cwd=str(ROOT))
    wait_for_line(log, proc, '{"event": "ready"', 60.0)
    ros_group.apply_to_current_process()
    monkeypatch.setitem(registry.POLICY_TABLE, ex.NAME, ex.ROW)  # the same row in this process
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        for name, scenario in SCENARIOS.items():
            for policy in ("", ex.NAME):  # the worker's default (--policy) and by name
                ros = client.evaluate(scenario, policy=policy, options={"record": False}, timeout_s=60)
                ref = evaluate_scenario(scenario, {"policy": ex.NAME})
                diff = {k: (ros.get(k), ref[k]) for k in ref if k != "wall_time" and ros.get(k) != ref[k]}
                assert diff == {}, f"{name} / {policy!r}"
                assert ros["policy"] == ex.NAME
            n = len(scenario["goals"])
            assert ros["final_belief"] == [1.0 / n] * n  # its uniform belief, not a goal predictor's
