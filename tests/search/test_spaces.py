"""Behaviour spaces and the parameter encoding (sa_qd_master.search.spaces)."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_master.search.spaces import SPACE_NAMES, GoalsEncoding, ObstacleEncoding, make_space


def test_paper_axes():
    dr = make_space("distance-rationality")
    assert dr.measure_names == ("goal_distance", "rationality")
    assert dr.ranges == [(0.0, 0.32), (0.0, 1000.0)] and dr.dims == [25, 101]
    dv = make_space("distance-variation", goals=3)
    assert dv.measure_names == ("goal_distance", "human_variation")
    assert dv.ranges == [(0.0, 0.32), (0.0, 0.112)] and dv.dims == [25, 100]
    assert dv.n_goals == 3 and dv.solution_dim == 2 * 3 + 5
    ob = make_space("obstacle")
    assert ob.measure_names == ("objects_x_distance", "human_variation", "collision")
    assert ob.dims == [10, 100, 2] and ob.n_goals == 1 and ob.solution_dim == 7


def test_goals_encoding_layout_and_bounds():
    enc = GoalsEncoding(n_goals=2)
    assert enc.names == ("g1x", "g1y", "g2x", "g2y", "d1", "d2", "d3", "d4", "d5")
    np.testing.assert_array_equal(enc.lower, [0, 0, 0, 0] + [-0.05] * 5)
    np.testing.assert_array_equal(enc.upper, [0.25, 0.2, 0.25, 0.2] + [0.05] * 5)
    np.testing.assert_array_equal(enc.env_mask, [True] * 4 + [False] * 5)
    np.testing.assert_array_equal(enc.per_kind(0.01, 0.005), [0.01] * 4 + [0.005] * 5)


def test_goals_to_scenario_human_goal_is_goal_zero():
    space = make_space("distance-variation", goals=2)
    p = np.array([0.1, 0.05, 0.2, 0.15, 0.01, -0.02, 0.0, 0.03, -0.05])
    sc = space.to_scenario(p)
    assert sc.goals == ((0.1, 0.05), (0.2, 0.15))
    assert sc.human_goal == 0
    assert sc.disturbances == (0.01, -0.02, 0.0, 0.03, -0.05)
    assert sc.obstacle is None
    assert sc.to_dict()["goals"] == [[0.1, 0.05], [0.2, 0.15]]


def test_obstacle_to_scenario_uses_fixed_depths():
    space = make_space("obstacle", goal_y=0.16, obstacle_y=0.06, obstacle_radius=0.02)
    sc = space.to_scenario(np.array([0.12, 0.1, 0, 0, 0, 0, 0.05]))
    assert sc.goals == ((0.12, 0.16),)
    assert (sc.obstacle.x, sc.obstacle.y, sc.obstacle.radius) == (0.1, 0.06, 0.02)


@pytest.mark.parametrize("params, match", [
    (np.zeros(8), r"expected shape \(9,\)"),
    (np.array([0.3, 0, 0, 0, 0, 0, 0, 0, 0]), r"params\[0\] \(g1x\): 0.3 outside"),
    (np.array([0, 0, 0, 0, 0, 0, 0, 0, np.nan]), "finite"),
], ids=["wrong_shape", "out_of_bounds", "nan"])
def test_to_scenario_bad_params(params, match):
    with pytest.raises(ValueError, match=match):
        make_space("distance-variation").encoding.check(params)


def test_measures_array_order_and_missing():
    space = make_space("obstacle")
    arr = space.measures_array({"collision": 1.0, "human_variation": 0.02,
                                "objects_x_distance": 0.1, "rationality": 3.0})
    np.testing.assert_array_equal(arr, [0.1, 0.02, 1.0])
    with pytest.raises(ValueError, match="missing"):
        space.measures_array({"human_variation": 0.02})


def test_overrides_and_errors():
    space = make_space("distance-variation", ranges={"human_variation": (0.0, 0.1)},
                       bins={"goal_distance": 10})
    assert space.ranges[1] == (0.0, 0.1) and space.dims[0] == 10
    with pytest.raises(ValueError, match="space"):
        make_space("nope")
    with pytest.raises(ValueError, match="goals"):
        make_space("obstacle", goals=2)
    with pytest.raises(ValueError, match="goals"):
        make_space("distance-rationality", goals=1)
    with pytest.raises(ValueError, match=r"measures\.rationality"):
        make_space("distance-variation", bins={"rationality": 4})
    with pytest.raises(ValueError, match="low < high"):
        make_space("distance-variation", ranges={"goal_distance": (0.3, 0.1)})
    with pytest.raises(ValueError, match="bins >= 1"):
        make_space("distance-variation", bins={"goal_distance": 0})


def test_obstacle_encoding_validation():
    with pytest.raises(ValueError, match="obstacle_y"):
        ObstacleEncoding(goal_y=0.1, obstacle_y=0.15)
    with pytest.raises(ValueError, match="obstacle_radius"):
        ObstacleEncoding(obstacle_radius=0.0)


def test_space_names():
    assert SPACE_NAMES == ("distance-rationality", "distance-variation", "obstacle")


def test_one_table_of_measures_and_ranges():
    from sa_qd_assist.core import measures, scenario
    from sa_qd_master.search import spaces

    assert spaces.MeasureSpec is measures.MeasureSpec
    for name in SPACE_NAMES:
        space = make_space(name)
        assert space.measures == spaces.default_measures(name)
        assert all(m == measures.MEASURE_SPECS[m.name] for m in space.measures)
    for const in ("GOAL_X_RANGE", "GOAL_Y_RANGE", "DISTURBANCE_RANGE", "N_DISTURBANCES"):
        assert getattr(spaces, const) is getattr(scenario, const)


def test_clip_axes_into_the_space_others_into_the_table():
    raw = {"human_variation": 0.2, "rationality": -1.0, "collision": 1.0, "objects_x_distance": 0.30,
           "custom": 7.0}
    values, clipped = make_space("obstacle").clip(raw)
    assert list(values) == list(raw)  # every key, in order
    assert values == {"human_variation": 0.112, "rationality": 0.0, "collision": 1.0,
                      "objects_x_distance": 0.2, "custom": 7.0}
    assert clipped == ["human_variation", "rationality", "objects_x_distance"]  # in the mapping's order
    wide = make_space("obstacle", ranges={"objects_x_distance": (0.0, 0.4), "human_variation": (0.0, 0.3)})
    values, clipped = wide.clip(raw)
    assert values["objects_x_distance"] == 0.30 and values["human_variation"] == 0.2
    assert values["rationality"] == 0.0 and clipped == ["rationality"]  # not an axis: the table's range
    narrow = make_space("distance-rationality", ranges={"goal_distance": (0.0, 0.1)})
    values, clipped = narrow.clip({"goal_distance": 0.2, "human_variation": 0.05, "rationality": 80.0})
    assert values == {"goal_distance": 0.1, "human_variation": 0.05, "rationality": 80.0}
    assert clipped == ["goal_distance"]
    with pytest.raises(ValueError, match="NaN"):
        narrow.clip({"goal_distance": float("nan"), "rationality": 1.0})


def test_clip_default_space_matches_the_table_clip_bit_for_bit():
    from sa_qd_assist.core.measures import clip_measures, measure_specs

    rng = np.random.default_rng(3)
    for _ in range(200):
        raw = {"goal_distance": float(rng.uniform(-0.1, 0.5)), "human_variation": float(rng.uniform(0, 0.2)),
               "rationality": float(rng.choice([0.0, 10.0, 1000.0, 1010.0])), "collision": float(rng.integers(2)),
               "objects_x_distance": float(rng.uniform(0, 0.45))}
        names = list(raw)
        want, want_clipped = clip_measures([raw[n] for n in names], measure_specs(names))
        for space in SPACE_NAMES:
            values, clipped = make_space(space).clip(raw)
            assert [values[n] for n in names] == want.tolist() and clipped == want_clipped
