"""Default worker ids are valid ROS names, unique per host and pid (containers: every pid is 1)."""

from __future__ import annotations

from sa_qd_worker.cli.worker import LEASE_PROFILE, default_worker_id, use_short_lease
from sa_qd_worker.ros.worker_names import worker_namespace


def test_default_id_from_hostname_and_pid():
    assert default_worker_id("box1", 7) == "box1_7"
    assert default_worker_id("3f2a9c1b7d4e", 1) == "w3f2a9c1b7d4e_1"  # a container id
    assert default_worker_id("node-3.lab.example", 1) == "node_3_lab_example_1"
    assert default_worker_id("", 1) == "w_1"
    for host in ("3f2a9c1b7d4e", "node-3.lab", "a" * 80, "_x"):
        worker_namespace(default_worker_id(host, 1))  # valid ROS name: no ValueError
    assert default_worker_id("c1", 1) != default_worker_id("c2", 1)


def test_short_lease_unless_chosen():
    env: dict = {}
    use_short_lease(env)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(LEASE_PROFILE) and LEASE_PROFILE.is_file()
    mine = {"FASTRTPS_DEFAULT_PROFILES_FILE": "/my.xml"}
    use_short_lease(mine)
    assert mine == {"FASTRTPS_DEFAULT_PROFILES_FILE": "/my.xml"}
    other = {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}
    use_short_lease(other)
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in other
