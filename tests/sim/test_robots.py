"""A second robot (issue 23 item 5): the robot specs, a study's [robot] table, the Franka Panda
loaded with real PyBullet (start pose, reach, held fingers, determinism) and one episode per
policy on it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import Scenario
from sa_qd_assist.core.scene import Scene
from sa_qd_assist.policies.registry import POLICY_NAMES
from sa_qd_worker.sim.arm import JacoArm
from sa_qd_worker.sim.arm_model import JOINT_NAMES
from sa_qd_worker.sim.episode import REACH_DISTANCE, run_episode, shared_arm
from sa_qd_worker.sim.robot_description import visual_urdf
from sa_qd_worker.sim.robots import JACO2, MAX_URDF_BYTES, PANDA, ROBOTS, resolve_robot, robot_spec_from_table
from tests.ros.conftest import SCENARIOS
from tests.sim.test_arm import make_goal, quat_angle

PANDA_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))


@pytest.fixture(scope="module")
def panda():
    with JacoArm(robot="panda") as a:
        yield a


# ----------------------------------------------------------------------------- specs
def test_builtin_robots_and_resolve():
    assert set(ROBOTS) == {"jaco2", "panda"}
    assert resolve_robot(None) is JACO2 and resolve_robot("panda") is PANDA and resolve_robot(PANDA) is PANDA
    for spec in ROBOTS.values():
        assert Path(spec.urdf).is_file() and spec.ee_link and spec.home_joints
    with pytest.raises(ValueError, match="robot: expected one of jaco2, panda, got 'ur5'"):
        resolve_robot("ur5")


def test_table_by_name_and_by_urdf(tmp_path):
    assert robot_spec_from_table({"name": "panda"}) is PANDA
    spec = robot_spec_from_table({"urdf": PANDA.urdf, "ee_link": "panda_grasptarget",
                                  "home_joints": list(PANDA.home_joints), "name": "my-panda",
                                  "base_position": [0, 0, 0]})
    assert spec.name == "my-panda" and spec.urdf == str(Path(PANDA.urdf).resolve())
    assert spec.home_joints == PANDA.home_joints and spec.base_position == (0.0, 0.0, 0.0)
    assert robot_spec_from_table({"urdf": PANDA.urdf, "ee_link": "x", "home_joints": [0]}).name == "custom"


def _bad_tables(tmp_path: Path) -> list[tuple[object, str]]:
    big = tmp_path / "big.urdf"
    with big.open("wb") as f:
        f.truncate(MAX_URDF_BYTES + 1)
    (tmp_path / "dir.urdf").mkdir()
    ok = {"urdf": PANDA.urdf, "ee_link": "panda_grasptarget", "home_joints": list(PANDA.home_joints)}
    return [
        ([], "robot: expected a table"),
        ({}, "robot.name: missing"),
        ({"name": "ur5"}, "robot.name: expected one of jaco2, panda"),
        ({"name": 3}, "robot.name: expected one of"),
        ({"name": "panda", "ee_link": "x"}, "robot.ee_link: only with robot.urdf"),
        ({"colour": "red", "name": "panda"}, "robot.colour: unknown key"),
        ({**ok, "name": "panda"}, "robot.name: expected a label"),
        ({**ok, "name": "a b"}, "robot.name: expected a label"),
        ({k: v for k, v in ok.items() if k != "ee_link"}, "robot.ee_link: missing"),
        ({k: v for k, v in ok.items() if k != "home_joints"}, "robot.home_joints: missing"),
        ({**ok, "urdf": str(tmp_path / "none.urdf")}, "robot.urdf: .* cannot be read"),
        ({**ok, "urdf": str(tmp_path / "dir.urdf")}, "robot.urdf: .* is not a file"),
        ({**ok, "urdf": str(big)}, f"robot.urdf: .* has {MAX_URDF_BYTES + 1} bytes"),
        ({**ok, "urdf": PANDA.urdf[:-5] + ".xacro"}, "robot.urdf: expected a .urdf file"),
        ({**ok, "urdf": 5}, "robot.urdf: expected a non-empty string"),
        ({**ok, "ee_link": ""}, "robot.ee_link: expected a non-empty string"),
        ({**ok, "home_joints": []}, "robot.home_joints: expected a list of 1 to 12"),
        ({**ok, "home_joints": [0.0] * 13}, "robot.home_joints: expected a list of 1 to 12"),
        ({**ok, "home_joints": [True, 0.0]}, "robot.home_joints: expected"),
        ({**ok, "home_joints": [math.nan]}, "robot.home_joints: expected"),
        ({**ok, "home_joints": "0 0 0"}, "robot.home_joints: expected"),
        ({**ok, "base_position": [0.0, 0.0]}, "robot.base_position: expected a list of 3"),
        ({**ok, "base_position": [0.0, 0.0, 5.0]}, "robot.base_position: expected .* within \\+-2"),
    ]


def test_bad_tables_are_refused_naming_the_key(tmp_path):
    cases = _bad_tables(tmp_path)
    for table, message in cases:
        with pytest.raises(ValueError, match=message) as info:
            robot_spec_from_table(table)  # type: ignore[arg-type]
        assert "\n" not in str(info.value)
    assert len(cases) >= 20


def test_custom_robot_checked_when_loaded():
    wrong_count = robot_spec_from_table({"urdf": PANDA.urdf, "ee_link": "panda_grasptarget", "home_joints": [0.0] * 6})
    with pytest.raises(RuntimeError, match="home_joints has 6 values, the chain to panda_grasptarget has 7"):
        JacoArm(robot=wrong_count)
    no_link = robot_spec_from_table({"urdf": PANDA.urdf, "ee_link": "gripper", "home_joints": [0.0] * 7})
    with pytest.raises(RuntimeError, match="expected joints/links \\['gripper'\\] to exist"):
        JacoArm(robot=no_link)


# ----------------------------------------------------------------------------- the arms
def test_jaco2_chain_is_its_six_joints():
    with JacoArm() as arm:
        assert arm.joint_names == JOINT_NAMES and arm.robot is JACO2
        assert arm.base_pose == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))


def test_panda_start_pose(panda):
    assert panda.joint_names == PANDA_JOINTS and panda.root_link == "panda_link0"
    assert panda.base_pose == ((0.1, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    root = next(p for n, p, _ in panda.link_poses() if n == "panda_link1")  # joint 1 stands on the base
    assert root[0] == pytest.approx(0.1, abs=1e-6) and root[1] == pytest.approx(0.0, abs=1e-6)
    q, qd = panda.joint_state()
    assert q.shape == (7,) and qd.shape == (7,)
    pos, quat = panda.ee_pose()
    assert np.linalg.norm(pos - frame.start_position()) < 1e-6
    assert quat_angle(quat, np.array(frame.EE_QUAT_XYZW)) < 1e-6
    lower, upper = panda.joint_limits
    assert np.min(np.minimum(q - lower, upper - q)) > 0.2  # measured 0.23 rad
    names = [n for n, _, _ in panda.link_poses()]
    assert names == [f"panda_link{i}" for i in range(1, 8)] + ["panda_leftfinger", "panda_rightfinger"]
    fixed = {child: parent for parent, child, _, _ in panda.fixed_links()}
    assert fixed == {"panda_link8": "panda_link7", "panda_hand": "panda_link8", "panda_grasptarget": "panda_hand"}


def test_panda_fingers_held_open_and_grasp_point_between_them(panda):
    import pybullet

    cid, body = panda.client_id, panda.robot_id
    finger = {pybullet.getJointInfo(body, j, physicsClientId=cid)[1].decode(): j
              for j in range(pybullet.getNumJoints(body, physicsClientId=cid))}
    for mode in ("kinematic", "dynamic"):
        arm = shared_arm(mode, "panda")
        arm.reset(Scene(goals=(make_goal(0.1, 0.1),)))
        for _ in range(80):
            arm.step(np.array([0.05, 0.03, 0.0, 0.0, 0.0, 0.0]), 0.025)
        cid, body = arm.client_id, arm.robot_id
        for name in ("panda_finger_joint1", "panda_finger_joint2"):
            assert pybullet.getJointState(body, finger[name], physicsClientId=cid)[0] == pytest.approx(0.04, abs=1e-3)
        tips = [np.array(p) for n, p, _ in arm.link_poses() if n.endswith("finger")]
        pos, _ = arm.ee_pose()
        # fingers either side of the grasp point along base Y (closing horizontally)
        assert abs(tips[0][1] - tips[1][1]) > 0.07 and abs(0.5 * (tips[0][1] + tips[1][1]) - pos[1]) < 1e-3


CORNERS = [(x, y) for x in frame.X_RANGE for y in frame.Y_RANGE]


@pytest.mark.parametrize("corner", CORNERS, ids=[f"x{x:g}-y{y:g}" for x, y in CORNERS])
def test_panda_reaches_the_goal_region_corners(panda, corner):
    """P control from the start to each corner's grasp target: within 0.1 mm, >= 0.15 rad from
    every joint limit on the way (scripts/robot_reach.py measured >= 0.21 rad)."""
    goal = make_goal(*corner)
    target = goal.targets[0]
    panda.reset(Scene(goals=(goal,)))
    lower, upper = panda.joint_limits
    margin = math.inf
    dt = 1.0 / 40
    for _ in range(int(12 / dt)):
        pos, _ = panda.ee_pose()
        v = 2.0 * (target - pos)
        v *= min(1.0, 0.15 / max(float(np.linalg.norm(v)), 1e-12))
        panda.step(np.concatenate([v, np.zeros(3)]), dt)
        q, _ = panda.joint_state()
        margin = min(margin, float(np.min(np.minimum(q - lower, upper - q))))
    pos, quat = panda.ee_pose()
    assert np.linalg.norm(pos - target) < 1e-4
    assert quat_angle(quat, np.array(frame.EE_QUAT_XYZW)) < 1e-3
    assert margin > 0.15


def test_panda_reset_is_bit_identical_and_differs_from_jaco2(panda):
    def run(arm):
        arm.reset(Scene(goals=(make_goal(0.2, 0.1),)))
        for k in range(60):
            arm.step(np.array([0.04, 0.02 * math.sin(0.1 * k), 0.01, 0.0, 0.0, 0.0]), 0.025)
        return arm.ee_pose()[0], arm.joint_state()[0]

    a, qa = run(panda)
    b, qb = run(panda)
    assert a.tobytes() == b.tobytes() and qa.tobytes() == qb.tobytes()
    with JacoArm() as jaco:
        c, qc = run(jaco)
    assert np.linalg.norm(a - c) < 1e-3 and qc.shape == (6,)  # same task-space motion, other arm


def test_panda_robot_description_names_its_links():
    import xml.etree.ElementTree as ET

    root = ET.fromstring(visual_urdf(robot="panda"))
    assert root.get("name") == "panda"
    links = {link.get("name") for link in root.iter("link")}
    assert {f"panda_link{i}" for i in range(8)} | {"panda_hand", "panda_grasptarget"} <= links
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert meshes and all(m.startswith("file://") and Path(m[len("file://"):]).is_file() for m in meshes)
    assert all(link.find("visual") is not None for link in root.iter("link") if link.find("collision") is not None)


# ----------------------------------------------------------------------------- episodes
@pytest.mark.parametrize("policy", POLICY_NAMES)
def test_one_episode_per_policy_on_the_panda(policy):
    """Every policy (hindsight optimization and blending families) drives the Panda to the
    user's goal in the two-goal scenario (kinematic mode, 40 Hz)."""
    scenario = Scenario.from_dict(SCENARIOS["two_goals"])
    res = run_episode(scenario, policy, robot="panda", trace=True)
    assert res.outcome == "reached" and res.reached and 1.0 < res.assessment < 10.0
    final = np.array(res.trace["final_ee_pos"][0])
    assert min(np.linalg.norm(final - t) for t in _targets(scenario)) <= REACH_DISTANCE
    arm = shared_arm("kinematic", "panda")
    q, _ = arm.joint_state()
    assert q.shape == (7,) and np.linalg.norm(q - arm.start_joint_positions) > 0.05  # the Panda moved


def _targets(scenario: Scenario) -> list[np.ndarray]:
    from sa_qd_assist.core.scenario import build_scene

    return list(build_scene(scenario).goals[scenario.human_goal].targets)


@pytest.mark.parametrize("policy", ["ho", "blend-timid"])
def test_panda_dynamic_and_obstacle(policy):
    """Dynamic mode on the Panda, and the obstacle scenario: reached as on the JACO2."""
    res = run_episode(Scenario.from_dict(SCENARIOS["two_goals"]), policy, robot="panda", sim="dynamic")
    assert res.outcome == "reached" and res.sim == "dynamic"
    res = run_episode(Scenario.from_dict(SCENARIOS["obstacle"]), policy, robot="panda")
    assert res.outcome == "reached" and not res.collided


def test_robot_for_joints_names_the_recorded_robot():
    from sa_qd_worker.sim.robots import robot_for_joints

    assert robot_for_joints(PANDA_JOINTS) == "panda" and robot_for_joints(JOINT_NAMES) == "jaco2"
    assert robot_for_joints([]) is None and robot_for_joints(["elbow"]) is None


def test_renderer_draws_the_panda_at_recorded_joints(panda):
    """Replay's video: the Panda renderer moves with panda_joint* angles (the JACO2's ignores them)."""
    from sa_qd_assist.core.scenario import build_scene
    from sa_qd_worker.sim.render import EpisodeRenderer

    scene = build_scene(Scenario.from_dict(SCENARIOS["two_goals"]))
    start = dict(zip(PANDA_JOINTS, panda.start_joint_positions.tolist(), strict=True))
    moved = {**start, "panda_joint1": start["panda_joint1"] + 0.5}
    with EpisodeRenderer(scene, robot="panda", width=96, height=72) as r:
        a, b = r.render(start), r.render(moved)
    with EpisodeRenderer(scene, width=96, height=72) as r:
        c, d = r.render(start), r.render(moved)
    assert np.asarray(a).shape == (72, 96, 3) and not np.array_equal(np.asarray(a), np.asarray(b))
    assert np.array_equal(np.asarray(c), np.asarray(d))
