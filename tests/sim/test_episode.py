"""The evaluation core end to end: real PyBullet arm, simulated human, each policy."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sa_qd_assist.core.scenario import Scenario, load_scenario
from sa_qd_assist.policies.registry import POLICY_NAMES
from sa_qd_master.search.spaces import make_space
from sa_qd_worker.sim.episode import TIME_LIMIT_S, Episode, evaluate_scenario, run_episode

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "scenarios"


def _sc(goals, human_goal=0, dist=(0, 0, 0, 0, 0), obstacle=None) -> Scenario:
    return Scenario.from_dict({"goals": goals, "human_goal": human_goal, "disturbances": list(dist),
                               "obstacle": obstacle})


@pytest.mark.parametrize("policy", POLICY_NAMES)
@pytest.mark.parametrize("human_goal", [0, 1], ids=["left", "right"])
def test_optimal_human_reaches_separated_goals(policy, human_goal):
    # the default user (reference-near): HO and blending alike
    res = run_episode(_sc([[0.02, 0.15], [0.23, 0.15]], human_goal), policy)
    assert res.advance_rule == "reference-near" == res.to_dict()["advance_rule"]
    assert res.reached and not res.collided, res
    assert res.outcome == "reached"
    assert res.assessment < TIME_LIMIT_S
    assert res.assessment == pytest.approx(res.ticks / res.rate_hz)


def test_exact_reference_user_creeps_under_low_confidence_blending_the_default_does_not():
    """The exact reference user (authors' rule) advances only once past a waypoint in depth
    or within 0.5 mm of it; with nothing pushing it past (timid blending at confidence < 0.4
    is direct teleoperation) it creeps up to each waypoint and times out, still on the right
    goal: a time-out of the user model, not of the assistance. The default rule
    (reference-near: also within 2 cm) reaches the goal, as the old proximity rule did."""
    sc = load_scenario(EXAMPLES / "separated.json")
    ref = run_episode(sc, "blend-timid", advance_rule="reference")
    assert not ref.reached and ref.outcome in ("timeout-stall", "timeout")
    assert ref.final_belief[sc.human_goal] > 0.5
    assert run_episode(sc, "blend-timid").reached
    assert run_episode(sc, "blend-timid", advance_rule="proximity").reached


def test_column_formation_fails_for_ho_and_not_without_linear_term():
    sc = load_scenario(EXAMPLES / "column.json")
    ho = run_episode(sc, "ho")
    assert not ho.reached and ho.assessment == TIME_LIMIT_S
    assert ho.outcome == "timeout-wrong-goal"
    assert ho.final_belief[0] == pytest.approx(0.99)  # stuck on the near goal
    nolin = run_episode(sc, "ho-nolinear")
    assert nolin.reached and nolin.assessment < 6.0


def test_noisy_human_drags_ho_to_the_wrong_goal():
    sc = load_scenario(EXAMPLES / "noisy.json")
    straight = Scenario(goals=sc.goals, human_goal=sc.human_goal, disturbances=(0.0,) * 5)
    assert run_episode(straight, "ho").reached  # the layout alone is fine
    noisy = run_episode(sc, "ho")
    assert noisy.outcome == "timeout-wrong-goal"
    assert noisy.final_belief[1] > 0.95
    assert run_episode(sc, "ho-nolinear").reached


def test_measures_in_result_match_formulas():
    res = run_episode(_sc([[0.0, 0.1], [0.03, 0.14]], 0, (0.03, -0.04, 0, 0, 0)), "ho")
    # goal distance: hypot(0.03, 0.04) = 0.05; variation: sqrt(0.03^2 + 0.04^2) = 0.05
    assert res.measures["goal_distance"] == pytest.approx(0.05)
    assert res.measures["human_variation"] == pytest.approx(0.05)
    assert 0.0 <= res.measures["rationality"] <= 1000.0
    assert res.measures["collision"] == 0.0
    assert "clipped" not in res.to_dict() and "raw_measures" not in res.to_dict()


def test_out_of_range_measure_is_reported_raw_and_clipped_by_the_space():
    # goals at opposite corners: hypot(0.25, 0.2) = 0.3202 > 0.32, the default range's top
    res = run_episode(_sc([[0.0, 0.0], [0.25, 0.2]], 0), "ho-nolinear")
    assert res.measures["goal_distance"] == pytest.approx(0.320156, abs=1e-6)  # raw
    values, clipped = make_space("distance-rationality").clip(res.measures)
    assert values["goal_distance"] == 0.32
    assert clipped == ["goal_distance"]
    values, clipped = make_space("distance-rationality", ranges={"goal_distance": (0.0, 0.4)}).clip(res.measures)
    assert values["goal_distance"] == res.measures["goal_distance"] and clipped == []


def test_same_scenario_twice_is_bit_identical():
    sc = load_scenario(EXAMPLES / "noisy.json")
    a = run_episode(sc, "blend-timid", trace=True)
    b = run_episode(sc, "blend-timid", trace=True)
    assert a.to_dict() == b.to_dict()
    assert a.trace["ee_pos"] == b.trace["ee_pos"]


def test_fresh_process_gives_the_same_result():
    sc = load_scenario(EXAMPLES / "noisy.json")
    here = evaluate_scenario(sc.to_dict(), {"policy": "ho"})
    code = ("import json,sys; from sa_qd_worker.sim.episode import evaluate_scenario;"
            "print(json.dumps(evaluate_scenario(json.loads(sys.argv[1]), {'policy': 'ho'})))")
    out = subprocess.run([sys.executable, "-c", code, json.dumps(sc.to_dict())], capture_output=True,
                         text=True, timeout=120, check=True)
    there = json.loads(out.stdout.strip().splitlines()[-1])
    assert there == json.loads(json.dumps(here))  # bit-identical floats survive JSON repr


def test_kinematic_and_dynamic_agree():
    """Same episode in both modes: assessment within 2 control ticks (0.05 s at 40 Hz)."""
    sc = _sc([[0.05, 0.12], [0.2, 0.1]], 1, (0.01, -0.01, 0.02, 0, 0))
    kin = run_episode(sc, "ho", sim="kinematic")
    dyn = run_episode(sc, "ho", sim="dynamic")
    assert kin.reached and dyn.reached
    assert abs(kin.assessment - dyn.assessment) <= 2 / 40 + 1e-9


def test_obstacle_episode_has_obstacle_measures():
    res = run_episode(load_scenario(EXAMPLES / "obstacle.json"), "ho")
    assert set(res.measures) == {"human_variation", "rationality", "collision", "objects_x_distance"}
    assert res.measures["collision"] == float(res.collided)


def test_episode_rejects_bad_rate_and_misuse():
    from sa_qd_worker.sim.episode import shared_arm

    sc = _sc([[0.02, 0.15], [0.23, 0.15]])
    with pytest.raises(ValueError, match="rate_hz"):
        Episode(sc, arm=shared_arm(), rate_hz=0)
    ep = Episode(sc, arm=shared_arm(), rate_hz=40)
    with pytest.raises(RuntimeError, match="before the episode ended"):
        ep.result()
    with pytest.raises(ValueError, match="robot_twist"):
        ep.advance([0.0, 0.0])


def test_evaluate_scenario_rejects_unknown_options():
    with pytest.raises(ValueError, match="unknown key"):
        evaluate_scenario(_sc([[0.02, 0.15]]).to_dict(), {"speed": 3})


def test_evaluate_scenario_runs_and_reports_the_advance_rule():
    sc = load_scenario(EXAMPLES / "noisy-straight.json")
    ref = evaluate_scenario(sc.to_dict(), {"policy": "blend-timid", "advance_rule": "reference"})
    old = evaluate_scenario(sc.to_dict(), {"policy": "blend-timid", "advance_rule": "proximity"})
    assert (ref["advance_rule"], old["advance_rule"]) == ("reference", "proximity")
    assert evaluate_scenario(sc.to_dict(), {"policy": "blend-timid"})["advance_rule"] == "reference-near"
    assert ref["assessment"] > old["assessment"] + 3.0  # the reference user creeps: visibly slower
    with pytest.raises(ValueError, match="advance_rule"):
        evaluate_scenario(sc.to_dict(), {"advance_rule": "near"})


#: Three of the 41 random 2-goal scenarios (scripts/studies/outcome_classes.py, seed 0) that end in a
#: deadlock time-out under the old proximity rule with ho, and reach the goal under both the
#: default and the exact reference rule.
OLD_RULE_DEADLOCKS = [
    {"goals": [[0.0749279726343462, 0.08453744423953169], [0.007079917786365741, 0.02485665529991279]],
     "disturbances": [0.017062441469363032, 0.014718951157425011, 0.011538511148125388,
                      -0.011632244573811658, 0.04972099357892111]},
    {"goals": [[0.12435567387190474, 0.10586243203935408], [0.19644642517845187, 0.08293116987113416]],
     "disturbances": [0.023448357178872933, 0.02111428779897498, 0.04320596866133783,
                      -0.038506736671909486, 0.02290151170763094]},
    {"goals": [[0.1631536440841596, 0.05476981971991144], [0.17566301766494657, 0.18876028538841816]],
     "disturbances": [-0.037318289773875225, 0.03647782954007742, -0.04405358483996616,
                      -0.011922949168911054, -0.007022593882142339]},
]


@pytest.mark.parametrize("spec", OLD_RULE_DEADLOCKS, ids=["a", "b", "c"])
def test_old_rule_deadlocks_reach_the_goal_with_the_reference_rules(spec):
    sc = Scenario.from_dict({**spec, "human_goal": 0, "obstacle": None})
    assert run_episode(sc, "ho", advance_rule="proximity").outcome == "timeout-deadlock"
    for rule in ("reference-near", "reference"):
        res = run_episode(sc, "ho", advance_rule=rule)
        assert res.reached and res.outcome == "reached", rule


def _drive_to(ep: Episode, target, belief, gain: float = 2.0) -> None:
    """Move the end effector towards ``target`` (3,) with a P-controller until the time limit."""
    import numpy as np

    while not ep.done:
        obs = ep.observe()
        v = np.clip(gain * (np.asarray(target) - obs.ee_pos), -0.05, 0.05)
        user = np.array([0.03, 0.0, 0.0, 0.0, 0.0, 0.0])  # a user still pushing
        ep.advance(np.concatenate([v, np.zeros(3)]), belief=belief, user_twist=user)


@pytest.mark.parametrize("belief, expected", [
    (None, "timeout-wrong-goal"),          # no belief (an external node without one): where the arm ends
    ([0.9, 0.1], "timeout-deadlock"),      # a belief on the user's goal: the belief decides
    ([0.1, 0.9], "timeout-wrong-goal"),
])
def test_time_out_at_another_goal_without_a_belief_is_wrong_goal(belief, expected):
    """An assistance that holds the arm at the other goal's grasp point until the time limit."""
    from sa_qd_worker.sim.episode import WRONG_GOAL_DISTANCE, shared_arm

    sc = _sc([[0.02, 0.15], [0.23, 0.15]], human_goal=0)
    ep = Episode(sc, arm=shared_arm(), rate_hz=40)
    other = ep.scene.goals[1].targets[0] + [-0.015, 0.0, 0.0]  # 1.5 cm short: never "reached"
    _drive_to(ep, other, belief)
    res = ep.result()
    assert not res.reached and res.outcome == expected
    assert WRONG_GOAL_DISTANCE == 0.05


def test_time_out_between_goals_without_a_belief_is_not_wrong_goal():
    from sa_qd_worker.sim.episode import shared_arm

    sc = _sc([[0.02, 0.15], [0.23, 0.15]], human_goal=0)
    ep = Episode(sc, arm=shared_arm(), rate_hz=40)
    start = ep.observe().ee_pos.copy()
    _drive_to(ep, start, None)  # stays at the start, far from both goals
    assert ep.result().outcome == "timeout-deadlock"
