"""The study file on the command line: study check, and --study refused where it does not fit."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ROOT / "examples" / "studies"


def sa_qd(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_study_check_prints_the_resolution_and_draws_a_png(tmp_path) -> None:
    png = tmp_path / "layout.png"
    out = sa_qd("study", "check", str(STUDIES / "four-objects-two-heights.toml"), "--png", str(png))
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "parameters (15): g1x [0, 0.25], g1y [0.1, 0.2]" in text
    assert "measures: goal_distance [0, 0.32] 25 bins x human_variation [0, 0.112] 20 bins = 500 cells" in text
    assert "assessment: min_obstacle_clearance, minimise" in text
    assert "not runnable yet: goals: 4 goals" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "bad.toml"
    bad.write_text((STUDIES / "obstacle.toml").read_text().replace('direction = "minimise"', 'direction = "up"'))
    out = sa_qd("study", "check", str(bad))
    assert out.returncode == 2
    assert out.stderr.strip() == (f"sa-qd study check: {bad}: assessment.direction: expected one of "
                                  "['minimise', 'maximise', 'match'], got 'up'")


@pytest.mark.parametrize(("args", "message"), [
    (["evaluate", "examples/scenarios/column.json", "--study", "examples/studies/obstacle.toml"],
     "sa-qd evaluate: goals: 2 goals, the study has 1"),
    (["evaluate", "examples/scenarios/column.json", "--study", "examples/studies/distance-variation-2g.toml"],
     "sa-qd evaluate: human_goal: 1, the study's user wants goal 0"),
    (["evaluate", "examples/scenarios/column.json", "--study", "examples/studies/distance-variation-2g.toml",
      "--policy", "blend-timid"],
     "sa-qd evaluate: --policy blend-timid: the study examples/studies/distance-variation-2g.toml sets 'ho'"),
    (["master", "--study", "examples/studies/obstacle.toml", "--policy", "blend-aggressive", "--transport", "local"],
     "sa-qd master: policy: 'blend-aggressive' given beside the study, which sets 'blend-timid' "
     "(edit examples/studies/obstacle.toml instead)"),
    (["master", "--study", "examples/studies/four-objects-two-heights.toml", "--transport", "local"],
     "sa-qd master: study examples/studies/four-objects-two-heights.toml: goals: 4 goals; the episode simulates "
     "1 to 3 today"),
    (["master", "--study", "examples/studies/noisy-user-5-repeats.toml", "--transport", "ros"],
     "sa-qd master: user.stochastic: a stochastic user runs in-process only yet (--transport local)"),
])
def test_study_flags_refuse_with_one_line(tmp_path, args, message) -> None:
    out = sa_qd(*args, "--out", str(tmp_path / "run")) if args[0] == "master" else sa_qd(*args)
    assert out.returncode == 2, out.stdout
    assert out.stderr.strip().splitlines()[-1] == message


def test_evaluate_under_a_study(tmp_path) -> None:
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps({"goals": [[0.125, 0.15]], "human_goal": 0, "disturbances": [0.0] * 5,
                                    "obstacle": {"x": 0.1, "y": -0.03, "radius": 0.07}}))
    out = sa_qd("evaluate", str(scenario), "--study", "examples/studies/obstacle.toml")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["policy"] == "blend-timid"  # the study's policy
