"""Functional core, ROS shell: the core modules import no rclpy (checked in a fresh process)."""

from __future__ import annotations

import subprocess
import sys

import pytest

CORE = [
    "sa_qd_assist.frame", "sa_qd_assist.scene", "sa_qd_assist.costs", "sa_qd_assist.goal_predictor",
    "sa_qd_assist.hindsight", "sa_qd_assist.blending", "sa_qd_assist.policies", "sa_qd_assist.obstacle_path",
    "sa_qd_worker.scenario", "sa_qd_worker.human_model", "sa_qd_worker.measures", "sa_qd_worker.rationality",
    "sa_qd_worker.arm", "sa_qd_worker.episode", "sa_qd_worker.scenario_plot", "sa_qd_worker.joy_mapping",
    "sa_qd_master.spaces", "sa_qd_master.config", "sa_qd_master.search", "sa_qd_master.search_loop",
    "sa_qd_master.run_dir", "sa_qd_master.local_evaluator",
]


@pytest.mark.parametrize("module", CORE)
def test_core_module_imports_no_rclpy(module):
    code = f"import sys, {module}; sys.exit(1 if 'rclpy' in sys.modules else 0)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, f"{module} imports rclpy (or failed): {out.stderr[-500:]}"
