"""Tests for sa_qd_assist.core.scenario and sa_qd_assist.core.scene."""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import (
    OBSTACLE_TARGET_ROLLS,
    Obstacle,
    Scenario,
    ScenarioError,
    build_scene,
    load_scenario,
)
from sa_qd_assist.core.scene import Goal, Scene


def _valid(**overrides):
    d = {
        "goals": [[0.05, 0.1], [0.2, 0.15]],
        "human_goal": 1,
        "disturbances": [0.01, -0.02, 0.0, 0.05, -0.05],
        "obstacle": None,
    }
    d.update(overrides)
    return d


def _valid_obstacle(**obstacle):
    ob = {"x": 0.1, "y": 0.05, "radius": 0.04}
    ob.update(obstacle)
    return _valid(goals=[[0.15, 0.18]], human_goal=0, obstacle=ob)


def _rotate(quat_xyzw: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate v by a unit (x, y, z, w) quaternion."""
    x, y, z, w = quat_xyzw
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return r @ v


# ---------------------------------------------------------------- valid input


def test_from_dict_valid_fields():
    sc = Scenario.from_dict(_valid())
    assert sc.goals == ((0.05, 0.1), (0.2, 0.15))
    assert sc.human_goal == 1
    assert sc.disturbances == (0.01, -0.02, 0.0, 0.05, -0.05)
    assert sc.obstacle is None
    assert sc.n_goals == 2


def test_to_dict_round_trip():
    d = _valid()
    assert Scenario.from_dict(d).to_dict() == d


def test_to_dict_round_trip_with_obstacle():
    d = _valid_obstacle()
    sc = Scenario.from_dict(d)
    assert sc.obstacle == Obstacle(0.1, 0.05, 0.04)
    assert sc.to_dict() == d


def test_json_round_trip_exact():
    sc = Scenario.from_dict(_valid(goals=[[0.1 / 3, 0.2 / 7]], human_goal=0))
    again = Scenario.from_json(sc.to_json())
    assert again == sc
    assert json.loads(sc.to_json()) == sc.to_dict()


def test_obstacle_key_optional():
    d = _valid()
    del d["obstacle"]
    assert Scenario.from_dict(d).obstacle is None


def test_integers_accepted_as_floats():
    sc = Scenario.from_dict(_valid(goals=[[0, 0]], human_goal=0, disturbances=[0, 0, 0, 0, 0]))
    assert sc.goals == ((0.0, 0.0),)
    assert all(isinstance(v, float) for v in sc.goals[0] + sc.disturbances)


def test_inclusive_bounds_accepted():
    d = _valid(
        goals=[[0.0, 0.0], [0.25, 0.2], [0.125, 0.1]],
        human_goal=2,
        disturbances=[-0.05, 0.05, -0.05, 0.05, 0.0],
        obstacle={"x": -0.1, "y": 0.3, "radius": 0.1},
    )
    sc = Scenario.from_dict(d)
    assert sc.n_goals == 3 and sc.obstacle.radius == 0.1


def test_direct_construction_validates_and_coerces():
    sc = Scenario(goals=[[0.1, 0.1]], human_goal=0, disturbances=[0, 0, 0, 0, 0])
    assert sc.goals == ((0.1, 0.1),) and sc.disturbances == (0.0,) * 5
    with pytest.raises(ScenarioError, match=r"goals\[0\]\[0\]: 0.3 outside \[0, 0.25\]"):
        Scenario(goals=[[0.3, 0.1]], human_goal=0, disturbances=[0] * 5)
    with pytest.raises(ScenarioError, match=r"obstacle.radius"):
        Obstacle(0.0, 0.0, -0.01)


def test_frozen():
    sc = Scenario.from_dict(_valid())
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.human_goal = 0  # type: ignore[misc]


def test_scenario_error_is_value_error():
    assert issubclass(ScenarioError, ValueError)


# ---------------------------------------------------------------- bad input

_BAD = [
    ("not-a-dict", [1, 2], r"scenario: expected a JSON object, got list"),
    ("unknown-key", _valid(foo=1), r"unknown key\(s\) foo"),
    ("missing-goals", {k: v for k, v in _valid().items() if k != "goals"}, r"goals: missing"),
    (
        "missing-human-goal",
        {k: v for k, v in _valid().items() if k != "human_goal"},
        r"human_goal: missing",
    ),
    (
        "missing-disturbances",
        {k: v for k, v in _valid().items() if k != "disturbances"},
        r"disturbances: missing",
    ),
    ("goals-not-list", _valid(goals="abc"), r"goals: expected a list, got str"),
    ("zero-goals", _valid(goals=[], human_goal=0), r"goals: expected 1 to 3 entries, got 0"),
    ("four-goals", _valid(goals=[[0.1, 0.1]] * 4), r"goals: expected 1 to 3 entries, got 4"),
    ("goal-one-coord", _valid(goals=[[0.1], [0.1, 0.1]]), r"goals\[0\]: expected 2 entries, got 1"),
    (
        "goal-three-coords",
        _valid(goals=[[0.1, 0.1], [0.1, 0.1, 0.0]]),
        r"goals\[1\]: expected 2 entries, got 3",
    ),
    (
        "goal-x-high",
        _valid(goals=[[0.1, 0.1], [0.31, 0.1]]),
        r"goals\[1\]\[0\]: 0.31 outside \[0, 0.25\]",
    ),
    (
        "goal-x-negative",
        _valid(goals=[[-0.001, 0.1], [0.1, 0.1]]),
        r"goals\[0\]\[0\]: -0.001 outside \[0, 0.25\]",
    ),
    (
        "goal-y-high",
        _valid(goals=[[0.1, 0.21], [0.1, 0.1]]),
        r"goals\[0\]\[1\]: 0.21 outside \[0, 0.2\]",
    ),
    (
        "goal-str",
        _valid(goals=[["0.1", 0.1], [0.1, 0.1]]),
        r"goals\[0\]\[0\]: expected a number, got str",
    ),
    (
        "goal-bool",
        _valid(goals=[[True, 0.1], [0.1, 0.1]]),
        r"goals\[0\]\[0\]: expected a number, got bool",
    ),
    (
        "goal-none",
        _valid(goals=[[0.1, None], [0.1, 0.1]]),
        r"goals\[0\]\[1\]: expected a number, got NoneType",
    ),
    (
        "goal-nan",
        _valid(goals=[[float("nan"), 0.1], [0.1, 0.1]]),
        r"goals\[0\]\[0\]: nan is not finite",
    ),
    (
        "goal-inf",
        _valid(goals=[[0.1, float("inf")], [0.1, 0.1]]),
        r"goals\[0\]\[1\]: inf is not finite",
    ),
    ("human-goal-bool", _valid(human_goal=True), r"human_goal: expected an integer, got bool"),
    ("human-goal-float", _valid(human_goal=1.0), r"human_goal: expected an integer, got float"),
    ("human-goal-str", _valid(human_goal="1"), r"human_goal: expected an integer, got str"),
    ("human-goal-too-big", _valid(human_goal=2), r"human_goal: 2 outside \[0, 1\]"),
    ("human-goal-negative", _valid(human_goal=-1), r"human_goal: -1 outside \[0, 1\]"),
    (
        "disturbances-not-list",
        _valid(disturbances=0.01),
        r"disturbances: expected a list, got float",
    ),
    (
        "four-disturbances",
        _valid(disturbances=[0.0] * 4),
        r"disturbances: expected 5 entries, got 4",
    ),
    (
        "six-disturbances",
        _valid(disturbances=[0.0] * 6),
        r"disturbances: expected 5 entries, got 6",
    ),
    (
        "disturbance-high",
        _valid(disturbances=[0, 0, 0, 0, 0.06]),
        r"disturbances\[4\]: 0.06 outside \[-0.05, 0.05\]",
    ),
    (
        "disturbance-low",
        _valid(disturbances=[-0.051, 0, 0, 0, 0]),
        r"disturbances\[0\]: -0.051 outside \[-0.05, 0.05\]",
    ),
    (
        "disturbance-inf",
        _valid(disturbances=[0, 0, float("-inf"), 0, 0]),
        r"disturbances\[2\]: -inf is not finite",
    ),
    (
        "disturbance-str",
        _valid(disturbances=[0, "x", 0, 0, 0]),
        r"disturbances\[1\]: expected a number",
    ),
    ("obstacle-list", _valid(obstacle=[0.1, 0.1, 0.05]), r"obstacle: expected null or an object"),
    ("obstacle-missing-radius", _valid(obstacle={"x": 0.1, "y": 0.1}), r"obstacle.radius: missing"),
    (
        "obstacle-extra-key",
        _valid(obstacle={"x": 0.1, "y": 0.1, "radius": 0.05, "z": 0}),
        r"obstacle: unknown key\(s\) z",
    ),
    ("obstacle-radius-zero", _valid_obstacle(radius=0), r"obstacle.radius: 0 outside \(0, 0.1\]"),
    (
        "obstacle-radius-big",
        _valid_obstacle(radius=0.11),
        r"obstacle.radius: 0.11 outside \(0, 0.1\]",
    ),
    (
        "obstacle-radius-nan",
        _valid_obstacle(radius=float("nan")),
        r"obstacle.radius: nan is not finite",
    ),
    ("obstacle-x-high", _valid_obstacle(x=0.4), r"obstacle.x: 0.4 outside \[-0.1, 0.35\]"),
    ("obstacle-y-low", _valid_obstacle(y=-0.2), r"obstacle.y: -0.2 outside \[-0.15, 0.3\]"),
    ("obstacle-x-bool", _valid_obstacle(x=False), r"obstacle.x: expected a number, got bool"),
]


@pytest.mark.parametrize("d, message", [(d, m) for _, d, m in _BAD], ids=[i for i, _, _ in _BAD])
def test_from_dict_refuses_bad_input(d, message):
    before = copy.deepcopy(d)
    with pytest.raises(ScenarioError, match=message):
        Scenario.from_dict(d)
    assert d == before  # input not mutated


# ---------------------------------------------------------------- files


def test_load_scenario_valid(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(_valid()))
    assert load_scenario(path) == Scenario.from_dict(_valid())


def test_load_scenario_missing_file_names_it(tmp_path):
    path = tmp_path / "nope.json"
    with pytest.raises(ScenarioError, match=r"nope\.json: cannot read"):
        load_scenario(path)


def test_load_scenario_invalid_json_names_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"goals": [[0.1, 0.1]],')
    with pytest.raises(ScenarioError, match=r"broken\.json: invalid JSON"):
        load_scenario(path)


def test_load_scenario_invalid_field_names_file_and_field(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(_valid(disturbances=[0.0] * 4)))
    with pytest.raises(ScenarioError, match=r"bad\.json: disturbances: expected 5 entries, got 4"):
        load_scenario(path)


def test_load_scenario_json_nan_literal_refused(tmp_path):
    path = tmp_path / "nan.json"
    path.write_text(
        '{"goals": [[NaN, 0.1]], "human_goal": 0, "disturbances": [0, 0, 0, 0, 0], '
        '"obstacle": null}'
    )
    with pytest.raises(ScenarioError, match=r"goals\[0\]\[0\]: nan is not finite"):
        load_scenario(path)


def test_from_json_invalid():
    with pytest.raises(ScenarioError, match="invalid JSON"):
        Scenario.from_json("{")


# ---------------------------------------------------------------- build_scene


def test_build_scene_one_target_per_goal():
    sc = Scenario.from_dict(_valid())
    scene = build_scene(sc)
    assert scene.n_goals == 2 and not scene.has_obstacle
    assert scene.obstacle_center is None and scene.obstacle_radius == 0.0
    for (x, y), goal in zip(sc.goals, scene.goals, strict=True):
        np.testing.assert_allclose(goal.position, frame.paper_to_base(x, y, 0.0))
        # target = bottle base - GRASP_OFFSET along X, at TARGET_Z
        expected = frame.paper_to_base(x, y, frame.TARGET_Z) - np.array(
            [frame.GRASP_OFFSET, 0.0, 0.0]
        )
        assert goal.targets.shape == (1, 3)
        np.testing.assert_allclose(goal.targets[0], expected, atol=1e-15)
        np.testing.assert_allclose(goal.target_quats[0], frame.EE_QUAT_XYZW, atol=1e-15)


def test_build_scene_obstacle_three_targets():
    sc = Scenario.from_dict(_valid_obstacle())
    scene = build_scene(sc)
    assert scene.has_obstacle
    np.testing.assert_allclose(
        scene.obstacle_center, frame.paper_to_base(0.1, 0.05, frame.TARGET_Z)
    )
    assert scene.obstacle_radius == 0.04
    goal = scene.goals[0]
    assert goal.n_targets == 3
    # the reference's three grasp poses: one position (the grasp point facing the robot),
    # orientations turned +30, -30, 0 degrees about the approach axis
    front = goal.position - np.array([frame.GRASP_OFFSET, 0.0, 0.0])
    front[2] = frame.TARGET_Z
    np.testing.assert_array_equal(goal.targets, np.stack([front] * 3))
    x_axis = np.array([0.0, 0.0, 1.0])  # the gripper's approach axis (local z), along +X
    base = goal.target_quats[2]
    np.testing.assert_allclose(base, frame.EE_QUAT_XYZW, atol=1e-15)
    for k, quat in enumerate(goal.target_quats):
        # the gripper still points at the bottle (+X); the fingers are turned by the roll
        np.testing.assert_allclose(_rotate(quat, x_axis), [1.0, 0.0, 0.0], atol=1e-12)
        finger_0, finger_k = _rotate(base, np.array([0.0, 1.0, 0.0])), _rotate(quat, np.array([0.0, 1.0, 0.0]))
        angle = math.atan2(np.dot(np.cross(finger_0, finger_k), [1.0, 0.0, 0.0]), np.dot(finger_0, finger_k))
        assert angle == pytest.approx(OBSTACLE_TARGET_ROLLS[k])
    assert OBSTACLE_TARGET_ROLLS == pytest.approx((math.pi / 6, -math.pi / 6, 0.0))


def test_build_scene_explicit_targets_per_goal():
    sc = Scenario.from_dict(_valid())
    assert build_scene(sc, targets_per_goal=3).goals[0].n_targets == 3
    assert (
        build_scene(Scenario.from_dict(_valid_obstacle()), targets_per_goal=1).goals[0].n_targets
        == 1
    )


@pytest.mark.parametrize("k", [0, 2, 4, True], ids=["zero", "two", "four", "bool"])
def test_build_scene_bad_targets_per_goal(k):
    with pytest.raises(ValueError, match="targets_per_goal"):
        build_scene(Scenario.from_dict(_valid()), targets_per_goal=k)


# ---------------------------------------------------------------- Scene / Goal


def _goal(k: int = 1) -> Goal:
    return Goal(np.zeros(3), np.zeros((k, 3)), np.tile(frame.EE_QUAT_XYZW, (k, 1)))


def test_goal_arrays_read_only_copies():
    pos = np.zeros(3)
    g = Goal(pos, np.zeros((1, 3)), np.array([frame.EE_QUAT_XYZW]))
    pos[0] = 1.0
    assert g.position[0] == 0.0
    with pytest.raises(ValueError):
        g.targets[0, 0] = 1.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"position": np.zeros(2)}, r"Goal.position: expected shape \(3,\), got \(2,\)"),
        ({"targets": np.zeros(3)}, r"Goal.targets: expected shape \(k, 3\), got \(3,\)"),
        ({"targets": np.zeros((0, 3))}, r"Goal.targets: expected shape \(k, 3\), got \(0, 3\)"),
        (
            {"target_quats": np.tile(frame.EE_QUAT_XYZW, (2, 1))},
            r"expected 1 quaternions \(one per target\), got 2",
        ),
        ({"target_quats": np.array([[0.0, 0.0, 0.0, 2.0]])}, r"expected unit quaternions"),
        ({"position": np.array([0.0, np.nan, 0.0])}, r"Goal.position: expected finite values"),
    ],
    ids=[
        "position-shape",
        "targets-1d",
        "targets-empty",
        "quats-count",
        "quats-norm",
        "position-nan",
    ],
)
def test_goal_bad_input(kwargs, message):
    args = {
        "position": np.zeros(3),
        "targets": np.zeros((1, 3)),
        "target_quats": np.array([frame.EE_QUAT_XYZW]),
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Goal(**args)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"goals": ()}, r"Scene.goals: expected at least 1 goal, got 0"),
        ({"goals": ("g",)}, r"Scene.goals\[0\]: expected a Goal, got str"),
        ({"obstacle_radius": 0.05}, r"Scene.obstacle_radius: expected 0.0 without an obstacle"),
        (
            {"obstacle_center": np.zeros(3), "obstacle_radius": 0.0},
            r"Scene.obstacle_radius: expected a finite value > 0",
        ),
        (
            {"obstacle_center": np.zeros(2), "obstacle_radius": 0.1},
            r"Scene.obstacle_center: expected shape \(3,\)",
        ),
    ],
    ids=["no-goals", "not-goal", "radius-without-obstacle", "zero-radius", "center-shape"],
)
def test_scene_bad_input(kwargs, message):
    args = {"goals": (_goal(),), "obstacle_center": None, "obstacle_radius": 0.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Scene(**args)


def test_scene_n_goals_and_defaults():
    scene = Scene(goals=[_goal(), _goal(2)])
    assert scene.n_goals == 2 and isinstance(scene.goals, tuple)
    assert not scene.has_obstacle and scene.obstacle_radius == 0.0
