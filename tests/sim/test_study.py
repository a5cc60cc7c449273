"""The study file: strict schema (one-line errors naming the key), resolution, digest, parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sa_qd_worker.sim.study import MAX_STUDY_BYTES, StudyError, load_study, parse_study
from sa_qd_worker.sim.study_params import scenario_of, study_parameters

BASE = """
name = "s"
[[goals]]
x = [0.0, 0.25]
y = [0.0, 0.2]
[[goals]]
x = 0.1
y = 0.1
[[measures]]
name = "goal_distance"
"""


def with_(extra: str, base: str = BASE) -> str:
    return base + "\n" + extra


def top(extra: str) -> str:
    """BASE with a top-level key (before the first table)."""
    return BASE.replace('name = "s"\n', f'name = "s"\n{extra}\n', 1)


#: (study text, the key the one-line error must start with)
MALFORMED = [
    ("", "name"),                                                          # 1 no name
    ('name = "bad name!"\n' + BASE.split("\n", 2)[2], "name"),             # 2 characters
    (top("colour = 1"), "colour"),                                 # 3 unknown top key
    (top('policy = "teleport"'), "policy"),                              # 4 unknown policy
    (top("rate_hz = 5000.0"), "rate_hz"),                                # 5 out of range
    (top('rate_hz = "fast"'), "rate_hz"),                                # 6 wrong type
    (top("time_limit_s = 0.1"), "time_limit_s"),                         # 7 out of range
    (with_('[robot]\nname = "r2d2"'), "robot.name"),                       # 8 unknown robot
    ('name = "s"\n[[measures]]\nname = "collision"', "goals"),             # 9 no goals
    (BASE + "".join("\n[[goals]]\nx = 0.1\ny = 0.1" for _ in range(5)), "goals"),   # 10: 7 goals
    (BASE.replace("x = 0.1", "x = 0.4"), "goals[1].x"),                    # 11 outside the region
    (BASE.replace("x = [0.0, 0.25]", "x = [0.2, 0.1]"), "goals[0].x"),     # 12 low > high
    (BASE.replace("x = 0.1\n", "x = 0.1\nheight = 3\n"), "goals[1].height"),  # 13 unknown goal key
    (BASE.replace("x = 0.1\n", ""), "goals[1].x"),                         # 14 missing coordinate
    (with_('[[goals]]\nx = 0.1\ny = 0.1\nshape = "cone"'), "goals[2].shape"),  # 15 unknown shape
    (with_("[[obstacles]]\nx = 0.1\ny = 0.0\nradius = 0.0"), "obstacles[0].radius"),  # 16 radius 0
    (with_("[[obstacles]]\nx = 0.1\ny = 0.0"), "obstacles[0].radius"),     # 17 missing radius
    (with_("\n".join("[[obstacles]]\nx = 0.1\ny = 0.0\nradius = 0.05" for _ in range(4))), "obstacles"),  # 18
    (with_("[user]\ngoal = 2"), "user.goal"),                              # 19 goal index
    (with_("[user]\nwaypoints = 0"), "user.waypoints"),                    # 20
    (with_('[user]\nadvance_rule = "teleport"'), "user.advance_rule"),     # 21
    (with_("[user]\ndisturbances = [-0.2, 0.05]"), "user.disturbances"),  # 22
    (with_("[user]\ngain = -1.0"), "user.gain"),                           # 23
    (with_("[user.stochastic]\nrepeats = 21"), "user.stochastic.repeats"),  # 24
    (with_('[user.stochastic]\naggregate = "median"'), "user.stochastic.aggregate"),  # 25
    (with_("[user.stochastic]\nquantile = 0.9"), "user.stochastic.quantile"),  # 26 quantile w/o aggregate
    (with_("[user.stochastic]\nnoise = 1.0"), "user.stochastic.noise"),    # 27
    (with_('[[measures]]\nname = "happiness"'), "measures[1].name"),       # 28 unknown measure
    (with_('[[measures]]\nname = "goal_distance"'), "measures"),           # 29 twice
    (with_('[[measures]]\nname = "collision"\nbins = 0'), "measures[1].bins"),  # 30
    (with_('[[measures]]\nname = "collision"\nrange = [1.0, 0.0]'), "measures[1].range"),  # 31
    (with_('[[measures]]\nname = "min_obstacle_clearance"'), "measures"),  # 32 needs an obstacle
    (with_("".join(f'\n[[measures]]\nname = "{n}"\nbins = 1000' for n in
                   ("human_variation", "rationality", "collision"))), "measures"),  # 33 too many cells
    (with_('[assessment]\ndirection = "up"'), "assessment.direction"),     # 34
    (with_('[assessment]\ndirection = "match"'), "assessment.target"),     # 35 match without target
    (with_("[assessment]\ntarget = 3.0"), "assessment.target"),            # 36 target without match
    (with_('[assessment]\nname = "speed"'), "assessment.name"),            # 37
    ("name = [", "study"),                                                 # 38 invalid TOML
    ('name = "s"\ngoals = 3\n[[measures]]\nname = "collision"', "goals"),  # 39 not tables
]


@pytest.mark.parametrize(("text", "key"), MALFORMED, ids=[f"{i + 1}-{k}" for i, (_, k) in enumerate(MALFORMED)])
def test_malformed_study_refused_naming_the_key(text: str, key: str) -> None:
    with pytest.raises(StudyError) as info:
        parse_study(text)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(key + ":") or msg.startswith(key + "."), msg


def test_malformed_file_errors_start_with_the_path(tmp_path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(with_("[user]\ngoal = 5"))
    with pytest.raises(StudyError, match=rf"^{path}: user.goal: expected"):
        load_study(path)
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * MAX_STUDY_BYTES)
    with pytest.raises(StudyError, match="larger than"):
        load_study(big)
    with pytest.raises(StudyError, match="cannot read"):
        load_study(tmp_path / "missing.toml")


def test_defaults_resolve_to_today() -> None:
    s = parse_study(BASE)
    assert (s.policy, s.rate_hz, s.time_limit_s, s.robot) == ("ho", None, 10.0, "jaco2")
    assert (s.user.goal, s.user.waypoints, s.user.advance_rule, s.user.gain) == (0, 5, "reference-near", 10.0)
    assert (s.user.disturbances.low, s.user.disturbances.high) == (-0.05, 0.05)
    assert (s.assessment.name, s.assessment.direction) == ("time", "minimise")
    assert s.measures[0].bins == 25 and s.cells == 25
    assert s.unsupported() == []
    with_obstacle = parse_study(with_("[[obstacles]]\nx = 0.1\ny = 0.0\nradius = 0.05"))
    assert with_obstacle.time_limit_s == 15.0


def test_digest_is_of_the_resolved_study() -> None:
    a = parse_study(BASE)
    b = parse_study(BASE.replace('name = "goal_distance"', 'name = "goal_distance"\nbins = 25\n# same'))
    c = parse_study(BASE.replace("x = 0.1", "x = 0.11"))
    assert a.digest() == b.digest() and len(a.digest()) == 64
    assert a.digest() != c.digest()


def test_parameters_follow_the_searched_coordinates() -> None:
    s = parse_study(with_("[[obstacles]]\nx = [0.0, 0.2]\ny = -0.03\nradius = [0.02, 0.08]\n[user]\nwaypoints = 5"))
    params = study_parameters(s)
    assert [p.name for p in params] == ["g1x", "g1y", "o_x", "o_r", "d1", "d2", "d3", "d4", "d5"]
    assert [p.env for p in params] == [True] * 4 + [False] * 5
    values = [0.2, 0.05, 0.1, 0.03, 0.01, -0.01, 0.0, 0.02, -0.02]
    sc = scenario_of(s, values)
    assert sc.goals == ((0.2, 0.05), (0.1, 0.1))
    assert (sc.obstacle.x, sc.obstacle.y, sc.obstacle.radius) == (0.1, -0.03, 0.03)
    assert sc.disturbances == (0.01, -0.01, 0.0, 0.02, -0.02)
    with pytest.raises(ValueError, match="expected 9 values"):
        scenario_of(s, values[:-1])


def test_unsupported_features_are_named() -> None:
    text = BASE + "".join("\n[[goals]]\nx = 0.1\ny = 0.1\nz = 0.1" for _ in range(2))
    problems = parse_study(text + "\n[user.stochastic]\nrepeats = 5\n[robot]\nname = \"panda\"").unsupported("ros")
    assert problems[0].startswith("robot.name: robot 'panda' from a study is not wired")
    assert any(p.startswith("goals: 4 goals") for p in problems)
    assert any(p.startswith("goals[2].z") for p in problems)
    assert any(p.startswith("user.stochastic") for p in problems)


def test_coordinates_are_finite() -> None:
    with pytest.raises(StudyError, match=r"^goals\[1\]\.y"):
        parse_study(BASE.replace("y = 0.1", "y = nan"))
    assert math.isfinite(parse_study(BASE).goals[1].y.low)
    assert np.isclose(parse_study(BASE).goals[1].x.low, 0.1)
