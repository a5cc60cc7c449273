"""scripts/studies/ at a tiny size; their random scenarios are the committed ones."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sa_qd_assist.core import frame
from tests.policies.test_obstacle_study import BLENDING_COLLIDES
from tests.scripts.conftest import ROOT, load_script, run_script, small_run
from tests.sim.test_episode import OLD_RULE_DEADLOCKS


def test_outcome_classes_draws_the_committed_scenarios():
    """tests/sim/test_episode.py's deadlock scenarios are among outcome_classes' 300 (seed 0);
    rate_study draws the same sequence from the same seed."""
    drawn = load_script("studies/outcome_classes.py").random_scenarios(300, 2, 0)
    goals = [sc.goals for sc in drawn]
    for spec in OLD_RULE_DEADLOCKS:
        i = goals.index(tuple(map(tuple, spec["goals"])))
        assert list(drawn[i].disturbances) == spec["disturbances"]
    rate = load_script("studies/rate_study.py").random_scenarios(np.random.default_rng(0), 2, 300)
    assert rate == drawn


def test_obstacle_outcomes_draws_the_committed_layouts():
    """Layouts 23 and 40 of obstacle_outcomes (seed 0) are tests/policies/test_obstacle_study.py's."""
    drawn = load_script("studies/obstacle_outcomes.py").layouts(100, 0)
    assert [drawn[23].to_dict(), drawn[40].to_dict()] == BLENDING_COLLIDES


def test_outcome_classes_tiny(tmp_path):
    out = tmp_path / "oc.json"
    text = run_script("studies/outcome_classes.py", "--n", "2", "--rules", "reference", "proximity",
                      "--json", str(out)).stdout
    assert "changed class (reference -> proximity)" in text
    data = json.loads(out.read_text())
    assert len(data["rows"]) == 2 and sum(data["counts"]["reference"].values()) == 2


def test_rate_study_tiny():
    out = run_script("studies/rate_study.py", "--n", "2", "--rates", "20").stdout
    rows = [line.split() for line in out.splitlines() if line.strip()[:2] in ("20", "40")]
    assert [r[0] for r in rows] == ["20", "40"]
    assert float(rows[1][1]) == 0.0  # 40 Hz against itself


def test_obstacle_outcomes_tiny():
    out = run_script("studies/obstacle_outcomes.py", "--n", "2", "--policies", "ho").stdout
    assert out.startswith("ho") and "in line: reached" in out and "2 random" in out


def test_obstacle_3d_replica_starts_raised():
    out = run_script("studies/obstacle_3d_replica.py", "--n", "1").stdout
    start = json.loads(out.splitlines()[0].split("start ")[1].split("]")[0] + "]")
    assert start[2] == pytest.approx(frame.TARGET_Z + 0.14, abs=1e-3)  # the replica's start, 14 cm up
    assert "in line:" in out and out.count("{") == 3  # one count per policy


def test_elite_times_by_rule_reproduces_a_committed_summary():
    trial = ROOT / "results/paper-budget/table1/distance-variation-2g/map-elites/trial-0"
    first = run_script("studies/elite_times_by_rule.py", str(trial), "--max", "2", "--rules", "proximity").stdout
    rule = first.split("run's rule ")[1].split(";")[0]
    out = run_script("studies/elite_times_by_rule.py", str(trial), "--max", "2", "--rules", rule).stdout
    assert out.splitlines()[1].split()[0] == rule and out.rstrip().endswith("logged = re-run for 2 of 2"), out


def test_rebin_goal_distance_on_a_small_3_goal_run(tmp_path):
    run = small_run(tmp_path / "run", "--algorithm", "random", "--space", "distance-variation", "--goals", "3",
                    "--evaluations", "12", "--seed", "1", "--rate", "10")
    out = run_script("studies/rebin_goal_distance.py", str(run)).stdout
    assert "coverage" in out.lower(), out


@pytest.mark.slow
def test_lab_region_ceiling():
    out = run_script("studies/lab_region_ceiling.py").stdout.splitlines()
    assert out[0].startswith("sa-qd region") and "goal distance [0.0000, 0.3" in out[0]
    assert out[1].startswith("lab region") and "reachable cells" in out[1]


@pytest.mark.ros
def test_sim_time_study_tiny():
    out = run_script("studies/sim_time_study.py", "--episodes", "1", "--steps", "5").stdout
    rows = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    assert [r["mode"] for r in rows] == ["reset", "reset_gap", "mono"]
    assert all(r["ok"] + r["stale"] + r["timeout"] >= 1 for r in rows)
