"""A study's assessment direction as the archive's objective, and the episode-trace measures an
episode reports for a study (the same episode otherwise)."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_worker.sim.study import parse_study

STUDY = """
name = "o"
[[goals]]
x = [0.0, 0.25]
y = 0.15
[[obstacles]]
x = [0.0, 0.25]
y = -0.03
radius = 0.05
[[measures]]
name = "human_variation"
[assessment]
"""


def study(assessment: str):
    return parse_study(STUDY + assessment)


def test_time_minimise_is_the_time_itself() -> None:
    s = study('name = "time"')
    assert s.assessment_range() == (0.0, 15.0)
    for v in (0.0, 3.975, 15.0):
        assert s.objective(v) == v  # bit for bit: the paper's objective


def test_directions_map_to_a_nonnegative_objective() -> None:
    worst_clear = study('name = "min_obstacle_clearance"\ndirection = "minimise"')
    best_clear = study('name = "min_obstacle_clearance"\ndirection = "maximise"')
    fastest = study('name = "time"\ndirection = "maximise"')
    match = study('name = "time"\ndirection = "match"\ntarget = 5.0')
    # smallest clearance scores highest when searching for the worst performance
    assert worst_clear.objective(0.01) > worst_clear.objective(0.2) >= 0.0
    assert best_clear.objective(0.2) > best_clear.objective(0.01) >= 0.0
    assert worst_clear.objective(-0.02) == worst_clear.objective(0.0) == pytest.approx(0.3)  # clipped into range
    assert fastest.objective(2.0) > fastest.objective(9.0) and fastest.objective(15.0) == 0.0
    assert match.objective(5.0) == 15.0 and match.objective(4.0) == match.objective(6.0) == 14.0
    assert study('name = "goal_changes"').objective(3.0) == 3.0


@pytest.mark.slow
def test_trace_measures_leave_the_episode_unchanged() -> None:
    from sa_qd_worker.sim.episode import evaluate_scenario

    sc = {"goals": [[0.05, 0.15], [0.2, 0.1]], "human_goal": 0, "disturbances": [0.01, -0.02, 0.03, 0.0, 0.01],
          "obstacle": {"x": 0.08, "y": 0.0, "radius": 0.04}}
    names = ["min_obstacle_clearance", "ee_path_length", "belief_time", "goal_changes"]
    plain = evaluate_scenario(sc, {"policy": "ho"})
    more = evaluate_scenario(sc, {"policy": "ho", "measures": names})
    for key in ("assessment", "outcome", "ticks", "final_belief", "reached", "collided"):
        assert more[key] == plain[key]
    assert {k: v for k, v in more["measures"].items() if k not in names} == plain["measures"]
    m = more["measures"]
    assert 0.0 < m["ee_path_length"] < 1.0
    assert 0.0 < m["belief_time"] <= plain["assessment"] and m["goal_changes"] >= 0
    # the clearance of the traced path, recomputed from the trace
    from sa_qd_assist.core.scenario import Scenario, build_scene
    from sa_qd_worker.sim.episode import run_episode

    traced = run_episode(Scenario.from_dict(sc), "ho", trace=True)
    scene = build_scene(Scenario.from_dict(sc))
    path = np.array(traced.trace["ee_pos"] + traced.trace["final_ee_pos"])
    expect = float(np.min(np.linalg.norm(path - scene.obstacle_center, axis=1)) - scene.obstacle_radius)
    assert m["min_obstacle_clearance"] == pytest.approx(expect, abs=1e-12)
    with pytest.raises(ValueError, match="not an episode-trace measure"):
        evaluate_scenario(sc, {"measures": ["collision"]})
