"""A master and a worker in separate network namespaces (veth + bridge) complete a search.

Needs root and iproute2 (skipped otherwise). Fast DDS is restricted to UDPv4 so that the
processes, which share /dev/shm, really talk across the virtual network.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from sa_qd_worker.ros.processes import RosProcessGroup

pytestmark = pytest.mark.ros


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


@pytest.fixture
def two_hosts():
    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.skip("needs root and iproute2 for ip netns")
    tag = f"{os.getpid() % 10000}"
    sw, hm, hw = f"saqdsw{tag}", f"saqdm{tag}", f"saqdw{tag}"
    try:
        try:
            _ip("netns", "add", sw)
        except subprocess.CalledProcessError as exc:
            pytest.skip(f"this machine does not allow network namespaces: {exc.stderr.strip()}")
        for ns in (hm, hw):
            _ip("netns", "add", ns)
        for ns in (sw, hm, hw):
            _ip("-n", ns, "link", "set", "lo", "up")
        _ip("-n", sw, "link", "add", "br0", "type", "bridge")
        _ip("-n", sw, "link", "set", "br0", "up")
        for i, ns in enumerate((hm, hw), start=1):
            _ip("link", "add", f"v{tag}h{i}", "type", "veth", "peer", "name", f"v{tag}s{i}")
            _ip("link", "set", f"v{tag}h{i}", "netns", ns)
            _ip("link", "set", f"v{tag}s{i}", "netns", sw)
            _ip("-n", sw, "link", "set", f"v{tag}s{i}", "master", "br0")
            _ip("-n", sw, "link", "set", f"v{tag}s{i}", "up")
            _ip("-n", ns, "link", "set", f"v{tag}h{i}", "name", "eth0")
            _ip("-n", ns, "addr", "add", f"10.77.{tag[-2:].lstrip('0') or '0'}.{i}/24", "dev", "eth0")
            _ip("-n", ns, "link", "set", "eth0", "multicast", "on")
            _ip("-n", ns, "link", "set", "eth0", "up")
            _ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0")
        yield hm, hw
    finally:
        for ns in (hm, hw, sw):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def test_master_and_worker_in_separate_namespaces(two_hosts, tmp_path):
    master_ns, worker_ns = two_hosts
    group = RosProcessGroup(log_dir=tmp_path / "log", localhost_only=False,
                            env={"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
                                 "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"})
    try:
        group.start(["ip", "netns", "exec", worker_ns, sys.executable, "-m", "sa_qd_master.cli.main", "worker",
                     "--id", "remote", "--no-bags"], name="worker", stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL)
        out = tmp_path / "run"
        master = group.start(["ip", "netns", "exec", master_ns, sys.executable, "-m", "sa_qd_master.cli.main",
                              "master", "--algorithm", "random", "--space", "distance-variation",
                              "--evaluations", "12", "--seed", "5", "--rate", "10", "--out", str(out),
                              "--no-progress", "--no-plots", "--wait-workers", "1", "--wait-timeout", "60"],
                             name="master")
        text, _ = master.communicate(timeout=300)
        assert master.returncode == 0, text.decode(errors="replace")
        recs = [json.loads(x) for x in (out / "evaluations.jsonl").read_text().splitlines() if x.strip()]
        assert sorted(r["id"] for r in recs) == list(range(12))
        assert {r["worker"] for r in recs} == {"remote"}
    finally:
        group.stop()
