"""The real ros2/teleop_twist_keyboard node, typed at through a pseudo-terminal, drives
``sa-qd live``, and the episode's bag records its Twist / TwistStamped
(scripts/checks/keyboard_check.py). The node's file is not shipped: set SA_QD_TELEOP_KEYBOARD to an
unmodified teleop_twist_keyboard.py (2.4.0, Jazzy's, for the stamped case), else this skips."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.ros.conftest import ROOT

pytestmark = pytest.mark.ros

ENV_VAR = "SA_QD_TELEOP_KEYBOARD"
TELEOP = os.environ.get(ENV_VAR, "")


@pytest.mark.skipif(not TELEOP, reason=f"no teleop_twist_keyboard.py: set {ENV_VAR}=/path/to/"
                                       "teleop_twist_keyboard.py (ros2/teleop_twist_keyboard, not shipped)")
@pytest.mark.parametrize("stamped", [False, True], ids=["twist", "stamped"])
def test_teleop_twist_keyboard_drives_live(stamped, tmp_path):
    if not Path(TELEOP).is_file():
        pytest.fail(f"{ENV_VAR}={TELEOP}: no such file")
    cmd = [sys.executable, str(ROOT / "scripts" / "checks" / "keyboard_check.py"), TELEOP, "--json",
           "--out-dir", str(tmp_path), *(["--stamped"] if stamped else [])]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=str(ROOT))
    if proc.returncode == 3:
        pytest.skip(proc.stderr.strip().splitlines()[-1])
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    s = json.loads(proc.stdout)
    want = "geometry_msgs/msg/TwistStamped" if stamped else "geometry_msgs/msg/Twist"
    assert s["types"]["/cmd_vel"] == want
    assert s["topics"]["/cmd_vel"] == s["input_messages"] >= 1
    assert s["topics"]["/sa_qd/live/human/cmd_vel"] >= s["input_messages"]
    assert s["topics"]["/sa_qd/live/result"] == 1
    assert s["keyboard_exit"] == 0  # it quit on Ctrl-C typed into its terminal
