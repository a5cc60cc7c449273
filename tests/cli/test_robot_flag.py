"""``--robot``: one spelling and one set of values in ``sa-qd worker`` and ``sa-qd evaluate``;
``sa-qd evaluate --robot panda`` runs the episode on the Franka Panda; bad values are refused."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from sa_qd_master.cli.main import build_parser
from sa_qd_worker.sim.robots import ROBOT_NAMES

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = str(ROOT / "examples" / "scenarios" / "column.json")


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "evaluate", *args],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


def _robot_actions() -> dict[str, argparse.Action]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: a for name in ("worker", "evaluate") for a in sub.choices[name]._actions if a.dest == "robot"}


def test_worker_and_evaluate_share_the_robot_flag():
    actions = _robot_actions()
    assert set(actions) == {"worker", "evaluate"}
    for action in actions.values():
        assert action.option_strings == ["--robot"] and tuple(action.choices) == ROBOT_NAMES == ("jaco2", "panda")
        assert "panda" in action.help and "jaco2" in action.help
    assert actions["worker"].default == "jaco2"
    assert build_parser().parse_args(["worker", "--robot", "panda"]).robot == "panda"


def test_evaluate_on_the_panda():
    panda = _run(SCENARIO, "--policy", "ho-nolinear", "--robot", "panda")
    jaco = _run(SCENARIO, "--policy", "ho-nolinear")
    assert panda.returncode == 0 and jaco.returncode == 0, panda.stderr + jaco.stderr
    res, ref = json.loads(panda.stdout), json.loads(jaco.stdout)
    assert res["outcome"] == "reached" and ref["outcome"] == "reached"
    same_ticks = abs(res["ticks"] - ref["ticks"]) <= 2  # the same task-space controller on another arm
    assert same_ticks, (res["ticks"], ref["ticks"])


def test_bad_robot_values_are_refused():
    out = _run(SCENARIO, "--robot", "ur5")
    assert out.returncode == 2 and "argument --robot: invalid choice: 'ur5'" in out.stderr
    out = _run(SCENARIO, "--robot", "panda", "--transport", "ros")
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.strip().splitlines() == [
        "sa-qd evaluate: --robot needs --transport local (over ROS the worker's robot runs: sa-qd worker --robot NAME)"]
