"""``sa-qd evaluate``: the JSON contract, outputs, and refusal of bad files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "evaluate", *args],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


def test_evaluate_prints_result_and_writes_trace_and_plot(tmp_path):
    trace, plot = tmp_path / "t.json", tmp_path / "p.png"
    out = _run(str(ROOT / "examples/scenarios/column.json"), "--policy", "ho-nolinear",
               "--trace", str(trace), "--plot", str(plot), "--rate", "20")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    for key in ("assessment", "reached", "collided", "measures", "ticks", "final_belief"):
        assert key in res
    assert set(res["measures"]) >= {"goal_distance", "human_variation", "rationality", "collision"}
    assert res["reached"] and res["rate_hz"] == 20.0
    t = json.loads(trace.read_text())
    assert len(t["trace"]["ee_pos"]) == res["ticks"]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


#: The paper's checks with ``sa-qd evaluate``'s defaults (simulated user's default advance rule,
#: default rate, kinematic arm) on the committed example files: (file, policy, outcome).
PAPER_CHECKS = [
    # goal straight behind the sphere, in line with the start, optimal user (a 5.5 cm sphere:
    # see docs/results.md for the study's 7 cm one): timid blending collides, HO reaches
    ("obstacle-in-line-collision.json", "blend-timid", "collision"),
    ("obstacle-in-line-collision.json", "ho", "reached"),
    # an off-line study layout (7 cm sphere), nearly optimal user: the same contrast
    ("obstacle-blend-collision.json", "blend-timid", "collision"),
    ("obstacle-blend-collision.json", "ho", "reached"),
    # the noisy-user wrong-goal time-out, and the column formation (HO times out on the
    # wrong goal, ho-nolinear reaches)
    ("noisy.json", "ho", "timeout-wrong-goal"),
    ("noisy-straight.json", "ho", "reached"),  # the same goals, an optimal user: the noise did it
    ("column.json", "ho", "timeout-wrong-goal"),
    ("column.json", "ho-nolinear", "reached"),
]


@pytest.mark.parametrize("name, policy, outcome", PAPER_CHECKS,
                         ids=[f"{n.removesuffix('.json')}-{p}" for n, p, _ in PAPER_CHECKS])
def test_evaluate_with_the_defaults_reproduces_the_papers_checks(name, policy, outcome):
    out = _run(str(ROOT / "examples/scenarios" / name), "--policy", policy)
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["outcome"] == outcome, res
    assert res["collided"] == (outcome == "collision")
    assert res["reached"] == (outcome == "reached")
    if outcome.startswith("timeout"):
        assert res["assessment"] == 10.0  # the main experiment's limit
    if outcome == "collision":
        assert res["measures"]["collision"] == 1.0 and res["assessment"] == 15.0


BAD = {
    "goal-out-of-range": ({"goals": [[0.31, 0.1], [0.1, 0.1]], "human_goal": 0,
                           "disturbances": [0] * 5, "obstacle": None}, "goals[0][0]"),
    "four-disturbances": ({"goals": [[0.1, 0.1]], "human_goal": 0, "disturbances": [0] * 4,
                           "obstacle": None}, "disturbances"),
    "bad-human-goal": ({"goals": [[0.1, 0.1]], "human_goal": 3, "disturbances": [0] * 5,
                        "obstacle": None}, "human_goal"),
    "unknown-key": ({"goals": [[0.1, 0.1]], "human_goal": 0, "disturbances": [0] * 5,
                     "obstacle": None, "speed": 1}, "speed"),
    "negative-radius": ({"goals": [[0.1, 0.1]], "human_goal": 0, "disturbances": [0] * 5,
                         "obstacle": {"x": 0.1, "y": 0.05, "radius": -0.01}}, "obstacle.radius"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_scenario_file_is_refused(tmp_path, case):
    data, field = BAD[case]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    plot = tmp_path / "never.png"
    out = _run(str(path), "--plot", str(plot))
    assert out.returncode == 2
    assert field in out.stderr
    assert out.stdout == ""
    assert not plot.exists()


def test_unreadable_and_invalid_json_files(tmp_path):
    out = _run(str(tmp_path / "missing.json"))
    assert out.returncode == 2 and "missing.json" in out.stderr
    bad = tmp_path / "x.json"
    bad.write_text("{not json")
    out = _run(str(bad))
    assert out.returncode == 2 and "x.json" in out.stderr
