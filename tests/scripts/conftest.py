"""Helpers of the smoke tests of scripts/: run a script at a tiny size, load one as a module."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"


def run_script(rel: str, *args: str, timeout: float = 600, check: bool = True, env: dict | None = None,
               ) -> subprocess.CompletedProcess:
    """Run ``scripts/<rel>`` with this interpreter (``.sh``: with bash); stdout and stderr as text."""
    path = SCRIPTS / rel
    cmd = ["bash", str(path)] if path.suffix == ".sh" else [sys.executable, str(path)]
    out = subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=timeout, env=env, cwd=str(ROOT))
    if check and out.returncode != 0:
        raise AssertionError(f"{rel} {' '.join(args)}: exit {out.returncode}\n"
                             f"{out.stdout[-3000:]}\n{out.stderr[-3000:]}")
    return out


def load_script(rel: str) -> ModuleType:
    """``scripts/<rel>`` imported as a module (its ``main`` not run)."""
    path = SCRIPTS / rel
    spec = importlib.util.spec_from_file_location(f"script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def small_run(out: Path, *args: str) -> Path:
    """A finished in-process search of ``args`` (``sa-qd master``) in ``out``."""
    subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "master", "--transport", "local", "--procs", "0",
                    "--out", str(out), "--no-progress", "--no-plots", *args], check=True, timeout=600,
                   capture_output=True)
    return out
