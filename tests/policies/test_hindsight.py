"""HindsightPolicy and the policy factory: actions, damping, obstacle, point-mass loops."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scene import Goal, Scene
from sa_qd_assist.policies import costs, obstacle_path
from sa_qd_assist.policies.hindsight import HindsightPolicy
from sa_qd_assist.policies.registry import POLICY_NAMES, AssistancePolicy, make_policy

EE_QUAT = np.array(frame.EE_QUAT_XYZW)
DT = 1.0 / 40.0


def _goal(x: float, y: float, quats: np.ndarray | None = None) -> Goal:
    """Goal at paper (x, y) with one target at target height (orientation EE_QUAT)."""
    q = EE_QUAT[None] if quats is None else quats
    return Goal(frame.paper_to_base(x, y), frame.paper_to_base(x, y, frame.TARGET_Z)[None], q)


def _scene(xy, obstacle=None) -> Scene:
    goals = tuple(_goal(x, y) for x, y in xy)
    if obstacle is None:
        return Scene(goals)
    ox, oy, r = obstacle
    return Scene(goals, frame.paper_to_base(ox, oy, frame.TARGET_Z), r)


def _human_twist(ee: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Simple simulated user: 10 * (goal - ee), z = 0, norm clipped to 0.25, then * 0.2."""
    u = 10.0 * (goal - ee)
    u[2] = 0.0
    n = np.linalg.norm(u)
    if n > 0.25:
        u *= 0.25 / n
    return np.concatenate([0.2 * u, np.zeros(3)])


def _run(policy, scene: Scene, human_goal: int, t_max: float = 10.0):
    """Point-mass loop at 40 Hz from the standard start; returns (t_reached | None, ee, belief)."""
    policy.reset(scene)
    ee = frame.start_position()
    goal = scene.goals[human_goal].targets[0]
    for i in range(round(t_max / DT)):
        twist = policy.act(ee, EE_QUAT, _human_twist(ee, goal), DT)
        ee = ee + twist[:3] * DT
        if np.linalg.norm(ee - goal) < 0.01:
            return (i + 1) * DT, ee, policy.belief
    return None, ee, policy.belief


# ----------------------------------------------------------------------------- interface


def test_make_policy_names_and_protocol():
    assert POLICY_NAMES == ("ho", "ho-nolinear", "blend-timid", "blend-aggressive", "ho-wrap",
                            "blend-timid-paper", "blend-timid-direct")
    for name in POLICY_NAMES:
        p = make_policy(name)
        assert p.name == name
        assert isinstance(p, AssistancePolicy)


def test_make_policy_unknown_lists_valid_names():
    with pytest.raises(ValueError, match="ho, ho-nolinear, blend-timid, blend-aggressive"):
        make_policy("hoo")


def test_act_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        HindsightPolicy().act(np.zeros(3), EE_QUAT, np.zeros(6), DT)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((np.zeros(2), EE_QUAT, np.zeros(6), DT), r"ee_pos: expected shape \(3,\)"),
        ((np.zeros(3), np.zeros(4), np.zeros(6), DT), "ee_quat: expected a non-zero"),
        ((np.zeros(3), EE_QUAT, np.zeros(3), DT), r"user_twist: expected shape \(6,\)"),
        ((np.zeros(3), EE_QUAT, np.zeros(6), 0.0), "dt: expected"),
    ],
    ids=["pos-shape", "zero-quat", "twist-shape", "dt"],
)
def test_act_bad_inputs(args, match):
    p = HindsightPolicy()
    p.reset(_scene([(0.1, 0.1)]))
    with pytest.raises(ValueError, match=match):
        p.act(*args)


def test_alpha_is_nan_and_belief_uniform_after_reset():
    p = make_policy("ho")
    assert p.belief.shape == (0,)  # before reset
    p.reset(_scene([(0.05, 0.1), (0.2, 0.1), (0.1, 0.15)]))
    assert np.isnan(p.alpha)
    np.testing.assert_allclose(p.belief, [1 / 3] * 3)


def test_act_is_deterministic_float64():
    scene = _scene([(0.05, 0.1), (0.2, 0.15)])
    out = []
    for _ in range(2):
        p = make_policy("ho")
        p.reset(scene)
        ee = frame.start_position()
        seq = []
        for k in range(30):
            tw = p.act(ee, EE_QUAT, np.array([0.03, 0.01 * np.sin(k), 0, 0, 0, 0.02]), DT)
            ee = ee + tw[:3] * DT
            seq.append(tw)
        out.append(np.array(seq))
    assert out[0].dtype == np.float64 and out[0].shape == (30, 6)
    np.testing.assert_array_equal(out[0], out[1])


# ----------------------------------------------------------------------------- actions


def test_far_action_is_2_45_over_40_toward_target():
    scene = _scene([(0.125, 0.15)])
    p = HindsightPolicy()
    p.reset(scene)
    target = scene.goals[0].targets[0]
    ee = target + np.array([-0.2, 0.0, 0.0])
    tw = p.act(ee, EE_QUAT, np.zeros(6), DT)
    # 2.45 / 40 = 0.06125 m/s along +X (towards the target); no rotation (aligned)
    np.testing.assert_allclose(tw, [0.06125, 0, 0, 0, 0, 0], atol=1e-12)


def test_action_damped_inside_2cm():
    scene = _scene([(0.125, 0.15)])
    p = HindsightPolicy()
    p.reset(scene)
    target = scene.goals[0].targets[0]
    tw = p.act(target + np.array([0.0, -0.01, 0.0]), EE_QUAT, np.zeros(6), DT)
    # d = 0.01: (32.142857 * 0.01 + 0.2) / 40 = 0.0130357, times 0.01 / 0.02 -> 0.00651786 along +Y
    expected = (2.25 / 0.07 * 0.01 + 0.2) / 40 * 0.5
    np.testing.assert_allclose(tw[:3], [0, expected, 0], atol=1e-12)


def test_nolinear_action_inside_7cm_is_still_full_speed():
    scene = _scene([(0.125, 0.15)])
    p = HindsightPolicy(linear=False)
    p.reset(scene)
    target = scene.goals[0].targets[0]
    tw = p.act(target + np.array([-0.05, 0.0, 0.0]), EE_QUAT, np.zeros(6), DT)
    np.testing.assert_allclose(tw[:3], [0.06125, 0, 0], atol=1e-12)  # 2.45 / 40


def test_action_uses_state_after_user_action():
    scene = _scene([(0.125, 0.15)])
    p = HindsightPolicy()
    p.reset(scene)
    target = scene.goals[0].targets[0]
    user = np.array([0.05, 0, 0, 0, 0, 0])
    tw = p.act(target - np.array([0.025, 0, 0]), EE_QUAT, user, DT)
    # after 0.1 s at 0.05 m/s: d = 0.02 -> (32.142857 * 0.02 + 0.2) / 40 = 0.0210714, no damping
    robot = (2.25 / 0.07 * 0.02 + 0.2) / 40
    np.testing.assert_allclose(tw[:3], [robot + 0.05, 0, 0], atol=1e-12)


def test_rotation_action_far_and_damped():
    rot_z = np.array([0.0, 0.0, np.sin(0.25), np.cos(0.25)])  # 0.5 rad about Z
    target_q = costs.quat_multiply(rot_z, EE_QUAT)
    goal = Goal(
        frame.paper_to_base(0.125, 0.1), frame.paper_to_base(0.125, 0.1, 0.1)[None], target_q[None]
    )
    p = HindsightPolicy()
    p.reset(Scene((goal,)))
    tw = p.act(goal.targets[0], EE_QUAT, np.zeros(6), DT)
    # far (0.5 > pi/12): 0.07 * (0.2 + 0.01) / 0.05 = 0.294 rad/s about +Z, translation 0 at target
    np.testing.assert_allclose(tw, [0, 0, 0, 0, 0, 0.294], atol=1e-12)
    q_near = costs.rotate_quat(target_q, np.array([0, 0, -1.0]), 0.05)  # 0.05 rad short of it
    tw = p.act(goal.targets[0], q_near, np.zeros(6), DT)
    # near (0.05 < pi/32): 0.07 * (0.2 / (pi/32) * 0.05 + 0.01) / 0.05, times 0.05 / (pi/12)
    expected = 0.07 * (0.2 / (np.pi / 32) * 0.05 + 0.01) / 0.05 * 0.05 / (np.pi / 12)
    np.testing.assert_allclose(tw[3:], [0, 0, expected], atol=1e-9)


def test_goal_uses_lowest_value_target():
    base = frame.paper_to_base(0.125, 0.1, 0.1)
    offset = np.array([0.05, 0.0, 0.0])
    targets = np.stack([base + offset, base - offset])
    goal = Goal(frame.paper_to_base(0.125, 0.1), targets, np.stack([EE_QUAT, EE_QUAT]))
    p = HindsightPolicy()
    p.reset(Scene((goal,)))
    ee = base - np.array([0.2, 0.0, 0.0])
    p.act(ee, EE_QUAT, np.zeros(6), DT)
    ev = p.last_evaluation
    assert ev.best_targets[0] == 1  # the nearer target
    # V at d = 0.15: 2.45 * 0.15 - 0.07875 = 0.28875
    assert ev.values[0] == pytest.approx(0.28875, abs=1e-12)


def test_combined_twist_is_belief_weighted_plus_user():
    scene = _scene([(0.05, 0.1), (0.2, 0.15)])
    p = HindsightPolicy()
    p.reset(scene)
    ee = frame.start_position()
    user = np.array([0.02, -0.01, 0, 0, 0, 0])
    tw = p.act(ee, EE_QUAT, user, DT)
    ev, b = p.last_evaluation, p.belief
    np.testing.assert_allclose(tw, b @ ev.actions + user, atol=1e-15)
    # Q = cost + V(after): far from both goals, cost 0.245
    np.testing.assert_array_less(ev.values, ev.q_values + 0.245)


# ----------------------------------------------------------------------------- obstacle


def test_obstacle_value_uses_path_length_and_direction():
    scene = _scene([(0.125, 0.15)], obstacle=(0.125, 0.0, 0.04))
    target = scene.goals[0].targets[0]
    ee = frame.start_position()
    p = HindsightPolicy(obstacle_model="wrap")
    p.reset(scene)
    tw = p.act(ee, EE_QUAT, np.zeros(6), DT)
    c, r = scene.obstacle_center, scene.obstacle_radius
    length = obstacle_path.shortest_path_length(ee, target, c, r)
    assert length > np.linalg.norm(target - ee) + 1e-3  # the straight line is blocked
    assert p.last_evaluation.values[0] == pytest.approx(2.45 * length - 0.07875, abs=1e-12)
    direction = obstacle_path.next_direction(ee, target, c, r)
    np.testing.assert_allclose(tw[:3], 0.06125 * direction, atol=1e-12)
    # not obstacle-aware: Euclidean
    p2 = HindsightPolicy(obstacle_aware=False)
    p2.reset(scene)
    tw2 = p2.act(ee, EE_QUAT, np.zeros(6), DT)
    np.testing.assert_allclose(tw2[:3], [0.06125, 0, 0], atol=1e-12)


def test_obstacle_potential_field_push():
    scene = _scene([(0.125, 0.15)], obstacle=(0.125, 0.0, 0.04))
    c = scene.obstacle_center
    p = HindsightPolicy(obstacle_model="wrap")
    p.reset(scene)
    ev = p._evaluator
    out = np.array([0.0, 1.0, 0.0])
    # on the surface: full 0.05 m/s outwards; 1 cm out (half the 2 cm margin): 0.025; 3 cm out: 0
    np.testing.assert_allclose(ev.obstacle_push(c + 0.04 * out)[:3], 0.05 * out, atol=1e-12)
    np.testing.assert_allclose(ev.obstacle_push(c + 0.05 * out)[:3], 0.025 * out, atol=1e-12)
    np.testing.assert_array_equal(ev.obstacle_push(c + 0.07 * out), np.zeros(6))
    # but HO never adds it: within radius + 0.02 + 0.02 the robot's action alone moves the
    # arm (the reference), and the push acts only within radius + 0.02
    ee = c + 0.04 * out
    tw = p.act(ee, EE_QUAT, np.zeros(6), DT)
    np.testing.assert_array_equal(tw, p.last_evaluation.actions[0])


# ----------------------------------------------------------------------------- point-mass loops


def test_ho_reaches_well_separated_goal():
    """Goals at paper (0, 0.1) and (0.25, 0.1), user straight to the second. Measured: 3.28 s."""
    t, _, belief = _run(make_policy("ho"), _scene([(0.0, 0.1), (0.25, 0.1)]), 1)
    assert t is not None and t < 10.0
    assert belief[1] == pytest.approx(0.99)


def test_column_formation_fails_for_ho_not_for_nolinear():
    """Goals in column at paper (0.125, 0.03) and (0.125, 0.18), the user wants the far one.

    Measured (40 Hz, same height): 'ho' times out at 10 s with belief [0.99, 0.01] on the
    near goal and the end effector held at paper y = 0.082, 5.2 cm past the near target,
    the user pushing at full 0.05 m/s; 'ho-nolinear' reaches the far goal in 3.6 s.
    """
    scene = _scene([(0.125, 0.03), (0.125, 0.18)])
    t, ee, belief = _run(make_policy("ho"), scene, 1)
    assert t is None
    assert belief[0] == pytest.approx(0.99)
    y = frame.base_to_paper(ee)[1]
    assert 0.03 < y < 0.12  # stuck past the near goal, short of the far one
    t_nl, _, belief_nl = _run(make_policy("ho-nolinear"), scene, 1)
    assert t_nl is not None and t_nl < 10.0
    assert belief_nl[1] > 0.5


def test_ho_near_the_sphere_moves_by_the_robot_action_alone():
    """Reference AssistancePolicy.py ~166: within radius + padding + 0.02 the user's twist is
    dropped (and no push is added); outside it the user's twist is added."""
    import numpy as np

    from sa_qd_assist.core import frame
    from sa_qd_assist.core.scenario import Obstacle, Scenario, build_scene
    from sa_qd_assist.policies.hindsight import ROBOT_ONLY_EXTRA
    from sa_qd_assist.policies.registry import make_policy

    sc = Scenario(goals=((0.125, 0.15),), human_goal=0, disturbances=(0.0,) * 5,
                  obstacle=Obstacle(0.125, 0.05, 0.03))
    scene = build_scene(sc)
    c = scene.obstacle_center
    reach = scene.obstacle_radius + 0.02 + ROBOT_ONLY_EXTRA
    quat = np.array(frame.EE_QUAT_XYZW)
    for offset, near in ((reach - 0.005, True), (reach + 0.005, False)):
        p = c + np.array([-offset, 0.0, 0.0])
        pol = make_policy("ho")
        pol.reset(scene)
        user = np.array([0.0, 0.04, 0.0, 0.0, 0.0, 0.0])
        tw = pol.act(p, quat, user, 0.025)
        robot = pol.last_evaluation.actions[0]
        if near:
            np.testing.assert_array_equal(tw, robot)
        else:
            np.testing.assert_allclose(tw, robot + user, atol=1e-12)
