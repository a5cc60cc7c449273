"""What made a run: the code (git commit and whether the tree was dirty, or the package
version) and the library versions, one entry per session (a resumed run may have been
continued by other code), in ``provenance.json`` of the run directory.

Read back with bounds (a run directory may come from elsewhere); a missing or damaged file
reads as no sessions.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from sa_qd_assist.core.bounded_json import load_file_bounded

__all__ = ["LIBRARIES", "PROVENANCE_FILE", "code_state", "read_provenance", "record_session"]

PROVENANCE_FILE = "provenance.json"
#: Distributions whose versions decide a run's numbers.
LIBRARIES = ("sa-qd", "numpy", "ribs", "cma", "scikit-learn", "scipy", "pybullet", "ros-jazzy-rclpy")
_MAX_BYTES = 1 << 20
_MAX_SESSIONS = 1000


def code_state() -> dict[str, Any]:
    """``{"commit", "dirty", "python", "libraries": {name: version}}`` of the running code;
    ``commit`` None outside a git checkout (the package version then names the code)."""
    root = Path(__file__).resolve().parents[2]
    commit: str | None = None
    dirty: bool | None = None
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip() or None
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10, check=True).stdout
        dirty = bool(status.strip())
    except (OSError, subprocess.SubprocessError):
        commit, dirty = None, None
    libraries = {}
    for name in LIBRARIES:
        try:
            libraries[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            libraries[name] = None
    return {"commit": commit, "dirty": dirty, "python": platform.python_version(),
            "libraries": libraries}


def read_provenance(run_dir: str | Path) -> list[dict[str, Any]]:
    """The sessions recorded in ``run_dir`` (oldest first); [] when none or unreadable."""
    path = Path(run_dir) / PROVENANCE_FILE
    try:
        data = load_file_bounded(path, what=str(path), max_bytes=_MAX_BYTES)
    except (OSError, ValueError):
        return []
    sessions = data.get("sessions") if isinstance(data, dict) else None
    return [s for s in sessions if isinstance(s, dict)][:_MAX_SESSIONS] if isinstance(sessions, list) else []


def record_session(run_dir: str | Path, *, kind: str) -> None:
    """Append this session (``kind`` "new" or "resume") to ``provenance.json``, atomically."""
    path = Path(run_dir) / PROVENANCE_FILE
    sessions = read_provenance(run_dir)[-(_MAX_SESSIONS - 1):]
    sessions.append({"kind": kind, "started_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                     **code_state()})
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({"sessions": sessions}, indent=1) + "\n")
    os.replace(tmp, path)
