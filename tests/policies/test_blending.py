"""BlendingPolicy: arbitration schedule, shared belief, blended command."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scene import Goal, Scene
from sa_qd_assist.policies.blending import BlendingPolicy, blend_alpha, confidence_of
from sa_qd_assist.policies.hindsight import HindsightPolicy
from sa_qd_assist.policies.registry import make_policy

EE_QUAT = np.array(frame.EE_QUAT_XYZW)
DT = 1.0 / 40.0

CONFIDENCES = [0.0, 0.4, 0.5, 0.8, 1.0]


@pytest.mark.parametrize(
    ("mode", "expected"),
    [
        ("aggressive", [0.0, 1.0, 1.0, 1.0, 1.0]),  # 1 from conf >= 0.4
        # 1.5 * (conf - 0.4) clipped to [0, 0.6]: 0, 0, 0.15, 0.6, min(0.9, 0.6)
        ("timid", [0.0, 0.0, 0.15, 0.6, 0.6]),
    ],
    ids=["aggressive", "timid"],
)
@pytest.mark.parametrize("i", range(len(CONFIDENCES)), ids=[f"conf={c}" for c in CONFIDENCES])
def test_blend_alpha_schedule(mode, expected, i):
    assert blend_alpha(CONFIDENCES[i], mode) == pytest.approx(expected[i], abs=1e-12)


def test_blend_alpha_bad_mode():
    with pytest.raises(ValueError, match="mode: expected one of"):
        blend_alpha(0.5, "bold")
    with pytest.raises(ValueError, match="mode"):
        BlendingPolicy(mode="bold")


def test_confidence_of():
    assert confidence_of(np.array([1.0])) == 1.0
    assert confidence_of(np.array([0.2, 0.7, 0.1])) == pytest.approx(0.5)


def _goal(x: float, y: float) -> Goal:
    return Goal(
        frame.paper_to_base(x, y), frame.paper_to_base(x, y, frame.TARGET_Z)[None], EE_QUAT[None]
    )


def _human_twist(ee: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Simple simulated user: 10 * (goal - ee), z = 0, norm clipped to 0.25, then * 0.2."""
    u = 10.0 * (goal - ee)
    u[2] = 0.0
    n = np.linalg.norm(u)
    if n > 0.25:
        u *= 0.25 / n
    return np.concatenate([0.2 * u, np.zeros(3)])


@pytest.mark.parametrize("name", ["blend-timid", "blend-timid-paper"])
def test_single_goal_timid_runs_at_0_6(name):
    goal = _goal(0.125, 0.15)
    p = make_policy(name)
    p.reset(Scene((goal,)))
    assert np.isnan(p.alpha)
    ee = frame.start_position()
    user = np.array([0.03, 0.0, 0, 0, 0, 0.1])  # along the line to the target, plus a turn
    tw = p.act(ee, EE_QUAT, user, DT)
    assert p.alpha == pytest.approx(0.6)
    # robot: 2.45 / 40 towards the target (+X); rotation: after the user's turn of 0.1 rad/s for
    # 0.1 s the EE is 0.01 rad off, back along -Z: 0.07 * (0.2 / (pi/32) * 0.01 + 0.01) / 0.05,
    # damped by 0.01 / (pi/12)
    w = 0.07 * (0.2 / (np.pi / 32) * 0.01 + 0.01) / 0.05 * 0.01 / (np.pi / 12)
    robot = np.array([0.06125, 0, 0, 0, 0, -w])
    if name == "blend-timid-paper":  # the paper's text: alpha * robot + (1 - alpha) * user, all 6
        np.testing.assert_allclose(tw, 0.6 * robot + 0.4 * user, atol=1e-12)
    else:  # the authors' code: HO's command (robot + user) with only x-y blended with the user
        ho = robot + user
        np.testing.assert_allclose(tw[:2], 0.6 * ho[:2] + 0.4 * user[:2], atol=1e-12)
        np.testing.assert_allclose(tw[2:], ho[2:], atol=1e-12)


def test_aggressive_uncertain_gives_user_command():
    p = make_policy("blend-aggressive")
    p.reset(Scene((_goal(0.0, 0.1), _goal(0.25, 0.1))))
    user = np.array([0.0, 0.0, 0.01, 0, 0, 0])  # vertical: no evidence for either goal
    tw = p.act(frame.start_position(), EE_QUAT, user, DT)
    assert p.alpha == 0.0
    np.testing.assert_array_equal(tw, user)


def test_belief_matches_hindsight_updates():
    scene = Scene((_goal(0.05, 0.1), _goal(0.2, 0.15)))
    blend, ho = BlendingPolicy(mode="timid"), HindsightPolicy()
    blend.reset(scene)
    ho.reset(scene)
    ee = frame.start_position()
    for k in range(40):
        user = np.array([0.02, 0.03 * np.cos(k / 5), 0, 0, 0, 0])
        blend.act(ee, EE_QUAT, user, DT)
        ho.act(ee, EE_QUAT, user, DT)
        ee = ee + user[:3] * DT
    np.testing.assert_allclose(blend.belief, ho.belief, atol=1e-15)


def test_robot_command_heads_for_most_probable_goal():
    scene = Scene((_goal(0.0, 0.1), _goal(0.25, 0.1)))
    p = BlendingPolicy(mode="aggressive", semantics="paper-text", obstacle_model="wrap")
    p.reset(scene)
    ee = frame.start_position()
    goal = scene.goals[1].targets[0]
    for _ in range(200):
        tw = p.act(ee, EE_QUAT, _human_twist(ee, goal), DT)
        ee = ee + tw[:3] * DT
        if p.alpha == 1.0:
            break
    assert p.alpha == 1.0 and np.argmax(p.belief) == 1
    np.testing.assert_allclose(tw, p.last_evaluation.actions[1], atol=1e-15)


def test_obstacle_push_is_scaled_by_alpha():
    goal = _goal(0.125, 0.15)
    c = frame.paper_to_base(0.125, 0.0, frame.TARGET_Z)
    p = BlendingPolicy(mode="timid", semantics="paper-text", obstacle_model="wrap")
    p.reset(Scene((goal,), c, 0.04))
    ee = c + np.array([0.0, 0.04, 0.0])  # on the surface: push 0.05 m/s along +Y
    tw = p.act(ee, EE_QUAT, np.zeros(6), DT)
    robot = p.last_evaluation.actions[0] + np.array([0, 0.05, 0, 0, 0, 0])
    np.testing.assert_allclose(tw, 0.6 * robot, atol=1e-12)


@pytest.mark.parametrize("name", ["blend-timid", "blend-aggressive"])
def test_blending_reaches_well_separated_goal(name):
    """Goals at paper (0, 0.1), (0.25, 0.1), user to the second. Measured: timid 5.98 s,
    aggressive 6.68 s."""
    scene = Scene((_goal(0.0, 0.1), _goal(0.25, 0.1)))
    p = make_policy(name)
    p.reset(scene)
    ee = frame.start_position()
    goal = scene.goals[1].targets[0]
    reached = None
    for i in range(400):
        tw = p.act(ee, EE_QUAT, _human_twist(ee, goal), DT)
        ee = ee + tw[:3] * DT
        if np.linalg.norm(ee - goal) < 0.01:
            reached = (i + 1) * DT
            break
    assert reached is not None


def test_direct_blending_collides_where_obstacle_aware_blending_does_not():
    """Goal straight behind the sphere (the study's geometry), optimal human (examples/scenarios/obstacle.json): the
    robot share of blend-timid-direct points through the sphere and the user's 0.4 share cannot
    steer round it; obstacle-aware blend-timid and HO keep the grasp point outside."""
    from pathlib import Path

    from sa_qd_assist.core.scenario import load_scenario
    from sa_qd_worker.sim.episode import run_episode

    sc = load_scenario(Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "obstacle.json")
    direct = run_episode(sc, "blend-timid-direct")
    aware = run_episode(sc, "blend-timid")
    ho = run_episode(sc, "ho")
    assert direct.outcome == "collision"
    assert direct.measures["collision"] == 1.0
    assert aware.outcome != "collision" and aware.measures["collision"] == 0.0
    assert ho.outcome == "reached"
    assert make_policy("blend-timid-direct").obstacle_aware is False


def test_path_margin_is_validated_and_changes_the_wrapping_value():
    """Cost-to-go at the start, goal behind the sphere: wrapping a sphere inflated by 2 cm is
    a longer path than wrapping the sphere itself, so V is larger; bad margins name the field."""
    from pathlib import Path

    from sa_qd_assist.core.scenario import load_scenario
    from sa_qd_worker.sim.episode import Episode, shared_arm

    with pytest.raises(ValueError, match="path_margin"):
        BlendingPolicy(path_margin=-0.01)
    with pytest.raises(ValueError, match="path_margin"):
        HindsightPolicy(path_margin=float("nan"))
    sc = load_scenario(Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "obstacle.json")
    ep = Episode(sc, arm=shared_arm(), rate_hz=40)
    obs = ep.observe()
    values = {}
    for margin in (0.0, 0.02):
        pol = HindsightPolicy(path_margin=margin, obstacle_model="wrap")
        pol.reset(ep.scene)
        pol.act(obs.ee_pos, obs.ee_quat, np.zeros(6), DT)
        values[margin] = float(pol.last_evaluation.values[0])
    assert values[0.02] > values[0.0] > 0.0
