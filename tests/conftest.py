"""Shared fixtures: an isolated ROS process group per test."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sa_qd_worker.ros.processes import RosProcessGroup  # noqa: E402


@pytest.fixture
def ros_group(tmp_path):
    """A RosProcessGroup (unique domain, localhost discovery, temp log dir) ended after the test."""
    group = RosProcessGroup(log_dir=tmp_path / "roslog")
    try:
        yield group
    finally:
        group.stop()
