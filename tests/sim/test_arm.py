"""JacoArm: start pose, Cartesian velocity tracking, limits, determinism, contacts, reach."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pybullet
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scene import Goal, Scene
from sa_qd_worker.sim import arm as arm_mod
from sa_qd_worker.sim.arm import JOINT_NAMES, JacoArm

ROOT = Path(__file__).resolve().parents[2]
MODES = ("kinematic", "dynamic")


def quat_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle [rad] between two xyzw unit quaternions."""
    return 2.0 * math.acos(min(1.0, abs(float(np.dot(a, b)))))


def make_goal(x: float, y: float) -> Goal:
    """A goal at paper (x, y) with its single grasp target (gripper along +X)."""
    position = frame.paper_to_base(x, y, 0.0)
    target = position - np.array([frame.GRASP_OFFSET, 0.0, 0.0])
    target[2] = frame.TARGET_Z
    return Goal(
        position=position, targets=target[None], target_quats=np.array([frame.EE_QUAT_XYZW])
    )


def make_scene(n_goals: int = 1, obstacle: tuple[np.ndarray, float] | None = None) -> Scene:
    goals = tuple(make_goal(x, 0.15) for x in (0.05, 0.2, 0.125)[:n_goals])
    if obstacle is None:
        return Scene(goals=goals)
    return Scene(goals=goals, obstacle_center=obstacle[0], obstacle_radius=obstacle[1])


def wavy_twist(t: float) -> np.ndarray:
    """A smooth, varying command (6,) [m/s] staying inside the workspace over 5 s."""
    return np.array(
        [
            0.06 + 0.04 * math.sin(1.3 * t),
            0.08 * math.sin(0.9 * t),
            0.03 * math.cos(1.7 * t),
            0,
            0,
            0,
        ]
    )


def run(arm: JacoArm, scene: Scene, rate_hz: float, seconds: float) -> np.ndarray:
    """Reset, drive ``wavy_twist``; (ticks, 7) positions + quaternions after each tick."""
    arm.reset(scene)
    dt = 1.0 / rate_hz
    out = []
    for k in range(round(seconds * rate_hz)):
        arm.step(wavy_twist(k * dt), dt)
        pos, quat = arm.ee_pose()
        out.append(np.concatenate([pos, quat]))
    return np.array(out)


@pytest.fixture(scope="module", params=MODES)
def arm(request):
    with JacoArm(mode=request.param) as a:
        yield a


@pytest.fixture(scope="module")
def arms():
    made = {m: JacoArm(mode=m) for m in MODES}
    yield made
    for a in made.values():
        a.close()


# ----------------------------------------------------------------------------- construction
def test_joint_names_and_mode(arm):
    assert arm.joint_names == JOINT_NAMES == tuple(f"j2s6s200_joint_{i}" for i in range(1, 7))
    assert arm.mode in MODES
    assert arm.physics_hz == 240


def test_start_pose_matches_frame(arm):
    arm.reset(make_scene())
    pos, quat = arm.ee_pose()
    assert pos.dtype == quat.dtype == np.float64 and pos.shape == (3,) and quat.shape == (4,)
    np.testing.assert_allclose(pos, frame.start_position(), atol=1e-6)  # IK is exact to ~1e-12 m
    assert quat_angle(quat, np.array(frame.EE_QUAT_XYZW)) < 1e-6
    q, qd = arm.joint_state()
    np.testing.assert_array_equal(q, arm.start_joint_positions)
    np.testing.assert_array_equal(qd, np.zeros(6))
    lower, upper = arm.joint_limits
    assert np.all(q > lower + 0.3) and np.all(q < upper - 0.3)  # well inside the joint limits


def test_start_pose_is_elbow_up(arm):
    """The elbow (joint 3) is above the shoulder-wrist line, near the shoulder's height."""
    arm.reset(make_scene())
    cid, rid = arm.client_id, arm.robot_id
    z = [
        pybullet.getLinkState(rid, i, computeForwardKinematics=1, physicsClientId=cid)[4][2]
        for i in (2, 3, 5)
    ]
    shoulder, elbow, wrist = z
    assert elbow > max(shoulder, wrist) - 0.01


def test_start_configuration_is_a_constant_across_instances():
    with JacoArm() as a, JacoArm(mode="dynamic", physics_hz=120) as b:
        np.testing.assert_array_equal(a.start_joint_positions, b.start_joint_positions)
        assert a.client_id != b.client_id


@pytest.mark.parametrize("rate_hz", [10, 20, 40], ids=["10Hz", "20Hz", "40Hz"])
def test_constant_velocity_moves_ee(arm, rate_hz):
    """0.05 m/s along +X for 2 s moves the grasp point 0.10 m; orientation held."""
    arm.reset(make_scene())
    p0, q0 = arm.ee_pose()
    dt = 1.0 / rate_hz
    worst = 0.0
    for _ in range(2 * rate_hz):
        arm.step(np.array([0.05, 0, 0, 0, 0, 0]), dt)
        pos, quat = arm.ee_pose()
        ref, _ = arm.reference_pose()
        worst = max(worst, float(np.linalg.norm(pos - ref)))
    pos, quat = arm.ee_pose()
    d = pos - p0
    # Measured: |d_x - 0.10| < 15 um, |d_y|, |d_z| < 50 um, tracking error < 0.07 mm.
    assert abs(d[0] - 0.10) < 2e-4
    assert np.all(np.abs(d[1:]) < 2e-4)
    assert worst < 2e-4
    assert quat_angle(quat, q0) < 1e-3


def test_velocity_limits_respected(arm):
    """A command far beyond the arm's speed is scaled to <= 0.95 of every joint limit."""
    arm.reset(make_scene())
    dt = 1.0 / 20
    vlim = arm.velocity_limits
    np.testing.assert_allclose(vlim, np.radians([36, 36, 36, 48, 48, 48]), rtol=1e-9)  # URDF values
    worst_cmd = worst_move = 0.0
    for _ in range(40):
        q0, _ = arm.joint_state()
        arm.step(np.array([1.0, 0.5, 0.0, 0, 0, 0]), dt)
        q1, qd = arm.joint_state()
        worst_cmd = max(worst_cmd, float(np.max(np.abs(qd) / vlim)))
        worst_move = max(worst_move, float(np.max(np.abs(q1 - q0) / dt / vlim)))
    if arm.mode == "kinematic":
        assert worst_cmd <= 0.95 + 1e-12 and worst_move <= 0.95 + 1e-9
        assert worst_cmd > 0.9  # the limit did bind
    else:  # the motors overshoot their target by ~0.1 %
        assert worst_cmd <= 0.96 and worst_move <= 0.96


def test_angular_command_rotates_reference(arm):
    """A yaw rate of 0.2 rad/s for 1 s turns the gripper by 0.2 rad about +Z."""
    arm.reset(make_scene())
    _, q0 = arm.ee_pose()
    for _ in range(40):
        arm.step(np.array([0, 0, 0, 0, 0, 0.2]), 1.0 / 40)
    _, quat = arm.ee_pose()
    assert abs(quat_angle(quat, q0) - 0.2) < 2e-3


# ----------------------------------------------------------------------------- determinism
def test_reset_restores_bit_identically(arm):
    scene = make_scene(2)
    arm.reset(scene)
    pose0 = [a.copy() for a in arm.ee_pose()]
    js0 = [a.copy() for a in arm.joint_state()]
    first = run(arm, scene, 40, 2.0)
    arm.reset(scene)
    for a, b in zip(arm.ee_pose() + arm.joint_state(), pose0 + js0, strict=True):
        np.testing.assert_array_equal(a, b)
    again = run(arm, scene, 40, 2.0)
    np.testing.assert_array_equal(first, again)


def test_episode_independent_of_history(arm):
    """An episode after others (obstacle, other goals) equals one on a fresh arm."""
    scene = make_scene(1)
    other = make_scene(3, obstacle=(frame.start_position() + np.array([0.1, 0.05, 0.0]), 0.05))
    with JacoArm(mode=arm.mode) as fresh:
        expected = run(fresh, scene, 20, 2.0)
    run(arm, other, 40, 1.0)
    arm.step(np.array([0.0, 0.0, 0.0, 0.3, 0.0, 0.0]), 0.05)
    np.testing.assert_array_equal(run(arm, scene, 20, 2.0), expected)


_SUBPROCESS_SCRIPT = """
import json, sys
sys.path.insert(0, {root!r})
from tests.sim.test_arm import JacoArm, make_scene, run
out = {{}}
for mode in ("kinematic", "dynamic"):
    with JacoArm(mode=mode) as arm:
        out[mode] = [repr(float(v)) for v in run(arm, make_scene(2), 40, 1.5).ravel()]
print(json.dumps(out))
"""


def test_determinism_across_processes(arms):
    proc = subprocess.run(
        [sys.executable, "-c", _SUBPROCESS_SCRIPT.format(root=str(ROOT))],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=str(ROOT),
    )
    assert proc.returncode == 0, proc.stderr
    theirs = json.loads(proc.stdout.strip().splitlines()[-1])
    for mode in MODES:
        mine = [repr(float(v)) for v in run(arms[mode], make_scene(2), 40, 1.5).ravel()]
        assert mine == theirs[mode]


def test_kinematic_and_dynamic_agree(arms):
    """Same commands, 5 s at 20 Hz: positions within 0.2 mm (measured ~0.03 mm), angles 1e-3 rad."""
    kin = run(arms["kinematic"], make_scene(), 20, 5.0)
    dyn = run(arms["dynamic"], make_scene(), 20, 5.0)
    assert np.max(np.abs(kin[:, :3] - dyn[:, :3])) < 2e-4
    assert max(quat_angle(a, b) for a, b in zip(kin[:, 3:], dyn[:, 3:], strict=True)) < 1e-3
    assert np.linalg.norm(kin[-1, :3] - kin[0, :3]) > 0.2  # the arm did move


# ----------------------------------------------------------------------------- scenery
def test_bottles_placed_and_parked(arm):
    scene = make_scene(2)
    arm.reset(scene)
    cid = arm.client_id
    for k, body in enumerate(arm._scenery.bottles):
        pos, _ = pybullet.getBasePositionAndOrientation(body, physicsClientId=cid)
        if k < 2:
            expected = scene.goals[k].position + np.array([0.0, 0.0, frame.BOTTLE_HEIGHT / 2])
            np.testing.assert_allclose(pos, expected, atol=1e-12)
        else:
            assert np.linalg.norm(pos) > 10.0


def test_bottles_do_not_block_the_arm(arms):
    """Driving the hand through a bottle: dynamic motion unchanged (bottles are scenery)."""
    start = frame.start_position()
    bottle = start + np.array([0.12, 0.0, -frame.TARGET_Z])  # bottle axis 12 cm ahead
    goal = Goal(
        position=bottle,
        targets=(start + np.array([0.06, 0, 0]))[None],
        target_quats=np.array([frame.EE_QUAT_XYZW]),
    )
    scene = Scene(goals=(goal,))
    for arm in arms.values():
        arm.reset(scene)
        for _ in range(80):
            arm.step(np.array([0.1, 0, 0, 0, 0, 0]), 1.0 / 40)
        pos, _ = arm.ee_pose()
        assert abs(pos[0] - (start[0] + 0.2)) < 1e-3


def test_reset_accepts_duck_typed_scene(arm):
    goal = SimpleNamespace(position=np.array([0.7, 0.0, 0.0]))
    arm.reset(SimpleNamespace(goals=[goal], obstacle_center=None, obstacle_radius=0.0))
    np.testing.assert_allclose(arm.ee_pose()[0], frame.start_position(), atol=1e-6)


# ----------------------------------------------------------------------------- obstacle
def drive_until_contact(
    arm: JacoArm, scene: Scene, twist: np.ndarray, seconds: float
) -> int | None:
    """Tick of the first contact, or None."""
    arm.reset(scene)
    for k in range(int(seconds * 40)):
        arm.step(twist, 1.0 / 40)
        if arm.obstacle_contact():
            return k
    return None


@pytest.mark.parametrize(
    "offset",
    [(0.15, 0.0, 0.0), (0.15, 0.07, 0.0), (0.15, -0.1, 0.0)],
    ids=["on-axis", "left", "right-finger"],
)
def test_obstacle_contact_when_driving_into_sphere(arm, offset):
    center = frame.start_position() + np.array(offset)
    scene = make_scene(obstacle=(center, 0.04))
    arm.reset(scene)
    assert not arm.obstacle_contact()
    tick = drive_until_contact(arm, scene, np.array([0.05, 0, 0, 0, 0, 0]), 5.0)
    assert tick is not None
    pos, _ = arm.ee_pose()
    assert pos[0] < center[0]  # found on the way in


@pytest.mark.parametrize(
    "offset",
    [(0.15, 0.2, 0.0), (0.15, 0.0, 0.09), (0.15, 0.0, -0.095)],
    ids=["beside", "above", "below"],
)
def test_no_obstacle_contact_when_passing_by(arm, offset):
    scene = make_scene(obstacle=(frame.start_position() + np.array(offset), 0.04))
    assert drive_until_contact(arm, scene, np.array([0.05, 0, 0, 0, 0, 0]), 5.0) is None


def test_ee_only_contact_is_the_grasp_point(arm):
    """A finger touches a sphere beside the axis while the grasp point stays outside it."""
    center = frame.start_position() + np.array([0.15, 0.07, 0.0])
    scene = make_scene(obstacle=(center, 0.04))
    tick = drive_until_contact(arm, scene, np.array([0.05, 0, 0, 0, 0, 0]), 5.0)
    assert tick is not None
    assert not arm.obstacle_contact(ee_only=True)
    pos, _ = arm.ee_pose()
    assert np.linalg.norm(pos - center) > 0.04
    # Straight at the centre the grasp point itself enters the sphere.
    center = frame.start_position() + np.array([0.15, 0.0, 0.0])
    arm.reset(make_scene(obstacle=(center, 0.04)))
    for _ in range(200):
        arm.step(np.array([0.05, 0, 0, 0, 0, 0]), 1.0 / 40)
        if arm.obstacle_contact(ee_only=True):
            break
    pos, _ = arm.ee_pose()
    assert np.linalg.norm(pos - center) <= 0.04


def test_no_obstacle_no_contact(arm):
    assert drive_until_contact(arm, make_scene(), np.array([0.05, 0, 0, 0, 0, 0]), 2.0) is None


def test_contact_threshold_is_exact_for_the_hulls(arm):
    """A sphere 3 cm off a hull vertex of link 2 (along its support direction) touches at R = 3 cm.

    This also pins HULL_MARGIN: PyBullet reports hull distances less that margin.
    """
    arm.reset(make_scene())
    cid, rid = arm.client_id, arm.robot_id
    verts = np.array(
        [
            [float(v) for v in line.split()[1:]]
            for line in (arm_mod.ASSET_DIR / "meshes" / "link_2_0.obj").read_text().splitlines()
            if line.startswith("v ")
        ]
    )
    state = pybullet.getLinkState(rid, 2, computeForwardKinematics=1, physicsClientId=cid)
    rot = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    direction = np.array([1.0, 0.0, 0.0])
    vertex = verts[np.argmax(verts @ direction)]
    center = np.array(state[4]) + rot @ (vertex + 0.03 * direction)
    for radius, expected in ((0.0302, True), (0.0298, False)):
        arm.reset(make_scene(obstacle=(center, radius)))
        assert arm.obstacle_contact() is expected


# ----------------------------------------------------------------------------- reach
CORNERS = [(x, y) for x in frame.X_RANGE for y in frame.Y_RANGE] + [(frame.MID_X, 0.1)]


@pytest.mark.parametrize("corner", CORNERS, ids=[f"x{x:g}-y{y:g}" for x, y in CORNERS])
def test_goal_region_reachable(corner):
    """P control (gain 2/s, <= 0.15 m/s) from the start reaches each grasp target within 5 mm."""
    goal = make_goal(*corner)
    target = goal.targets[0]
    with JacoArm() as arm:
        arm.reset(Scene(goals=(goal,)))
        dt = 1.0 / 40
        for _ in range(int(15 / dt)):
            pos, _ = arm.ee_pose()
            v = 2.0 * (target - pos)
            v *= min(1.0, 0.15 / max(float(np.linalg.norm(v)), 1e-12))
            arm.step(np.concatenate([v, np.zeros(3)]), dt)
        pos, quat = arm.ee_pose()
        assert np.linalg.norm(pos - target) < 5e-3  # measured: < 0.01 mm
        assert quat_angle(quat, np.array(frame.EE_QUAT_XYZW)) < 1e-2
        q, _ = arm.joint_state()
        lower, upper = arm.joint_limits
        assert np.all(q > lower) and np.all(q < upper)


# ----------------------------------------------------------------------------- bad input
def test_bad_constructor_args():
    with pytest.raises(ValueError, match="mode: expected one of kinematic, dynamic, got 'fast'"):
        JacoArm(mode="fast")
    with pytest.raises(ValueError, match="physics_hz: expected an int >= 1, got 0"):
        JacoArm(physics_hz=0)
    with pytest.raises(ValueError, match="physics_hz"):
        JacoArm(physics_hz=240.0)  # type: ignore[arg-type]


def test_bad_step_args(arm):
    arm.reset(make_scene())
    with pytest.raises(ValueError, match=r"twist: expected a finite \(6,\) array"):
        arm.step(np.zeros(3), 0.05)
    with pytest.raises(ValueError, match="twist"):
        arm.step(np.array([np.nan, 0, 0, 0, 0, 0]), 0.05)
    with pytest.raises(ValueError, match="dt: expected a finite period > 0"):
        arm.step(np.zeros(6), 0.0)
    with pytest.raises(ValueError, match=r"dt: expected >= 0\.5 / physics_hz"):
        arm.step(np.zeros(6), 1e-4)


def test_bad_scene(arm):
    with pytest.raises(ValueError, match=r"scene\.goals: expected at most 3 goals, got 4"):
        arm.reset(
            SimpleNamespace(
                goals=[make_goal(0.1, 0.1)] * 4, obstacle_center=None, obstacle_radius=0.0
            )
        )
    with pytest.raises(
        ValueError, match=r"scene\.obstacle_radius: expected a finite value > 0, got 0\.0"
    ):
        arm.reset(
            SimpleNamespace(
                goals=[make_goal(0.1, 0.1)], obstacle_center=np.zeros(3), obstacle_radius=0.0
            )
        )


def test_use_after_close_raises():
    arm = JacoArm()
    arm.close()
    arm.close()  # idempotent
    with pytest.raises(RuntimeError, match="after close"):
        arm.step(np.zeros(6), 0.05)
    with pytest.raises(RuntimeError, match="after close"):
        arm.ee_pose()
