"""The obstacle study as the authors' code ran it, on real episodes (PyBullet arm, real policies)."""

from __future__ import annotations

import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import Obstacle, Scenario
from sa_qd_assist.policies import obstacle_detour
from sa_qd_master.search import spaces
from sa_qd_worker.sim.episode import run_episode

#: Two of 100 random obstacle layouts (nos. 23 and 40 of scripts/studies/obstacle_outcomes.py, numpy
#: default_rng(0), the study's geometry) where timid blending drives the end effector into the
#: sphere and hindsight optimization reaches the goal.
BLENDING_COLLIDES = [
    {"goals": [[0.10744351529464416, 0.15]], "human_goal": 0,
     "disturbances": [0.04764623219360446, 0.02756911881018284, -0.0191142637280739,
                      -0.023016321449919986, 0.03631202041893178],
     "obstacle": {"x": 0.12221238670836607, "y": -0.03, "radius": 0.07}},
    {"goals": [[0.12591924480014474, 0.15]], "human_goal": 0,
     "disturbances": [0.041383766767316296, -0.002385292803124696, 0.03637862410970849,
                      0.02015685660618728, -0.020607574402544238],
     "obstacle": {"x": 0.1883616346459763, "y": -0.03, "radius": 0.07}},
]


@pytest.mark.parametrize("spec", BLENDING_COLLIDES, ids=["a", "b"])
def test_timid_blending_collides_where_ho_reaches(spec):
    sc = Scenario.from_dict(spec)
    blend = run_episode(sc, "blend-timid")
    assert blend.collided and blend.outcome == "collision"
    ho = run_episode(sc, "ho")
    assert ho.reached and not ho.collided


def _behind() -> Scenario:
    x = frame.MID_X  # the start's lateral position: goal, sphere and start in line
    return Scenario(goals=((x, spaces.OBSTACLE_GOAL_Y),), human_goal=0, disturbances=(0.0,) * 5,
                    obstacle=Obstacle(x=x, y=spaces.OBSTACLE_Y, radius=spaces.OBSTACLE_RADIUS))


def test_in_line_the_user_and_the_robot_break_ties_to_opposite_sides():
    start = tuple(frame.start_position().tolist())
    c = (start[0] + 0.12, start[1], start[2])
    goal = (start[0] + 0.24, start[1], start[2])
    wps = obstacle_detour.user_waypoints(start, goal, c, 0.07, 5)
    assert min(w[1] for w in wps[1:-1]) < -0.05 and max(w[1] for w in wps[1:-1]) <= 0.0  # user: -Y
    aim, length = obstacle_detour.detour_target(start, goal, c, 0.07)
    assert aim[1] > 0.05 and length > 0.24  # robot: +Y, round the padded sphere


def test_goal_straight_behind_the_sphere_optimal_user():
    """The paper's in-line case. Hindsight optimization reaches the goal, as in the paper
    (the robot alone moves the arm near the sphere and goes round on its +Y side). Not the
    paper's picture (see docs/results.md): the authors' timid blending reaches too (it keeps
    the user's whole x-y input, which wins the side), and only blending whose robot command
    ignores the sphere collides."""
    sc = _behind()
    outcomes = {p: run_episode(sc, p) for p in ("ho", "blend-timid", "blend-timid-direct", "ho-wrap")}
    assert not any(r.collided for p, r in outcomes.items() if p != "blend-timid-direct")
    assert outcomes["ho"].reached
    assert outcomes["blend-timid"].reached
    assert outcomes["ho-wrap"].reached
    assert outcomes["blend-timid-direct"].outcome == "collision"


@pytest.mark.parametrize("radius, blend_collides", [(0.03, True), (0.055, True), (0.063, False), (0.07, False)])
def test_in_line_blending_collides_below_a_sphere_size(radius, blend_collides):
    """The paper's in-line picture (optimal user, goal straight behind the sphere: timid
    blending collides, HO reaches) appears in this planar study for smaller spheres at the
    study's depth (examples/scenarios/obstacle-in-line-collision.json: 0.055): the user's
    first waypoint needs no repair, so the user heads straight on while the robot's detour
    takes its +Y tie, and only later the user turns to -Y: opposite sides. From radius
    ~0.063 (the study's 0.07 included) the first waypoint is already moved to -Y, the end
    effector leaves the line on the first tick and the robot's detour follows it there.
    (Radii 0.05 and 0.06 are left out: there a repaired waypoint's segment starts on the
    padded sphere and the reference's 100-step repair puts it 1 m to the side.) HO reaches
    at every size."""
    x = frame.MID_X
    sc = Scenario(goals=((x, spaces.OBSTACLE_GOAL_Y),), human_goal=0, disturbances=(0.0,) * 5,
                  obstacle=Obstacle(x=x, y=spaces.OBSTACLE_Y, radius=radius))
    ho = run_episode(sc, "ho")
    blend = run_episode(sc, "blend-timid")
    assert ho.reached and not ho.collided
    assert blend.collided == blend_collides
    assert blend.reached == (not blend_collides)
