"""The episode's start and scene as parameters (used by the 3-D replica study): their defaults
are today's geometry, and bad values are refused with the parameter's name."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import Obstacle, Scenario, build_scene
from sa_qd_worker.sim.arm import JacoArm
from sa_qd_worker.sim.episode import run_episode
from sa_qd_worker.sim.human_model import SimulatedHuman

SCENARIO = Scenario(goals=((0.15, 0.15),), human_goal=0, disturbances=(0.0, 0.02, 0.0, -0.02, 0.0),
                    obstacle=Obstacle(x=0.13, y=0.02, radius=0.04))


def test_the_default_start_and_scene_passed_explicitly_give_the_same_episode():
    start = frame.start_position()
    with JacoArm(start_position=start) as arm:
        explicit = run_episode(SCENARIO, "ho", arm=arm, start=start, scene=build_scene(SCENARIO))
    assert explicit == run_episode(SCENARIO, "ho")


def test_a_raised_start_starts_the_arm_and_the_user_there():
    start = frame.start_position() + np.array([0.0, 0.0, 0.05])
    with JacoArm(start_position=start) as arm:
        arm.reset(build_scene(SCENARIO))
        assert np.linalg.norm(arm.ee_pose()[0] - start) < 1e-6
    human = SimulatedHuman(SCENARIO, build_scene(SCENARIO), start=start)
    assert np.array_equal(human.waypoints[0], start)


def test_bad_start_values_are_refused():
    with pytest.raises(ValueError, match="start_position: expected 3 finite values"):
        JacoArm(start_position=[0.0, float("nan"), 0.1])
    with pytest.raises(ValueError, match="start: expected 3 finite values"):
        SimulatedHuman(SCENARIO, build_scene(SCENARIO), start=[0.1, 0.2])
    with pytest.raises(ValueError, match="start: expected an arm built at that start"):
        run_episode(SCENARIO, "ho", start=frame.start_position())
