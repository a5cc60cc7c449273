"""The process helper ends what it started and cleans its shared-memory files."""

from __future__ import annotations

import os
import time

import pytest

from sa_qd_worker.ros.processes import SHM_DIR, RosProcessGroup, _mapped_shm_files, shm_files_of

NODE = """
import rclpy, sys
from std_msgs.msg import String
rclpy.init()
n = rclpy.create_node('hygiene')
p = n.create_publisher(String, 'chatter', 10)
n.create_timer(0.05, lambda: p.publish(String(data='x')))
print('up', flush=True)
rclpy.spin(n)
"""


@pytest.mark.ros
@pytest.mark.parametrize("stubborn,foreign", [(False, False), (True, False), (False, True)],
                         ids=["sigint", "ignores-sigint-and-sigterm", "other-ros-processes-on-the-machine"])
def test_group_ends_processes_and_cleans_shm(tmp_path, stubborn, foreign):
    code = NODE
    if stubborn:
        code = "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n" \
               "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n" + NODE.replace(
                   "rclpy.spin(n)", "import time\nwhile True: time.sleep(1)")
    group = RosProcessGroup(log_dir=tmp_path / "log")
    assert group.env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert 1 <= group.domain_id <= 100
    procs = [group.python("-c", code, name=f"n{i}") for i in range(2)]
    other = RosProcessGroup(log_dir=tmp_path / "other")  # somebody else's ROS process, alive throughout
    if foreign:
        assert other.python("-c", NODE, name="foreign").stdout.readline().strip() == b"up"
    for p in procs:
        assert p.stdout.readline().strip() == b"up"
    pids = [p.pid for p in procs]
    # Only what these processes map (by pid), never the machine's /dev/shm as a whole: other
    # ROS processes on this machine may create and remove files meanwhile (issue 15.8).
    deadline = time.monotonic() + 10
    while not (own := shm_files_of(set(pids))) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert own, "the nodes map Fast DDS shared-memory files"
    group.stop()
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    time.sleep(0.1)
    leftover = {n for n in own if (SHM_DIR / n).exists()} - _mapped_shm_files()
    other.stop()
    assert not leftover, leftover
    assert any((tmp_path / "log").iterdir()), "the processes logged into the group's log dir"


def test_unique_domain_ids_differ():
    from sa_qd_worker.ros.processes import unique_domain_id

    ids = {unique_domain_id() for _ in range(20)}
    assert len(ids) > 10
    assert all(1 <= i <= 100 for i in ids)
