"""scripts/setup.sh run again with nothing changed does no work and changes nothing."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _snapshot(venv: Path) -> dict[str, float]:
    stamps = venv / ".sa-qd-stamps"
    files = [*stamps.iterdir(), venv / "lib/python3.11/site-packages/sa_qd_msgs/__init__.py",
             venv / "lib/python3.11/site-packages/tf2_msgs/__init__.py"]
    return {str(p): p.stat().st_mtime_ns for p in files}


def test_setup_twice_is_a_no_op():
    venv = ROOT / ".venv"
    first = subprocess.run([str(ROOT / "scripts/setup.sh")], capture_output=True, text=True,
                           timeout=1800)
    assert first.returncode == 0, first.stdout + first.stderr
    before = _snapshot(venv)
    second = subprocess.run([str(ROOT / "scripts/setup.sh")], capture_output=True, text=True,
                            timeout=600)
    assert second.returncode == 0, second.stdout + second.stderr
    assert "packages up to date" in second.stdout
    assert "sa_qd_msgs up to date" in second.stdout
    assert "tf2_msgs up to date" in second.stdout
    assert "service call between two processes: ok" in second.stdout
    assert _snapshot(venv) == before


def test_setup_rejects_unknown_option():
    out = subprocess.run([str(ROOT / "scripts/setup.sh"), "--bogus"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2
    assert "unknown option '--bogus'" in out.stderr
