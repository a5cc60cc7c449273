"""scripts/docker_check.sh when a container engine is here: build the image, a master and 3 worker
containers, one killed mid-run and one added, then exact ids, bags, spread (a few minutes)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _engine() -> str | None:
    if shutil.which("docker") is None:
        return "no docker command"
    if subprocess.run(["docker", "info"], capture_output=True, timeout=30).returncode != 0:
        return "docker info failed (no daemon, or no access to it)"
    return None


@pytest.mark.slow
def test_docker_check(tmp_path):
    why = _engine()
    if why:
        pytest.skip(f"needs a container engine: {why}")
    env = dict(os.environ, SA_QD_RUNS=str(tmp_path / "runs"), SA_QD_VENV=os.environ.get(
        "SA_QD_VENV", str(Path(sys.executable).parents[1])))
    proc = subprocess.run([str(ROOT / "scripts" / "docker_check.sh"), "--evaluations", "300"], env=env,
                          capture_output=True, text=True, timeout=3600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert "each exactly once" in proc.stdout and "elite bags open" in proc.stdout
