"""The report's re-simulation rules."""

from __future__ import annotations

from sa_qd_master.report import resimulation as rp


def test_between_goal_rule():
    from sa_qd_assist.core.scenario import Scenario

    column = Scenario(goals=((0.125, 0.18), (0.125, 0.03)), human_goal=0, disturbances=(0.0,) * 5, obstacle=None)
    assert rp.between_goal(column) == 1
    beside = Scenario(goals=((0.05, 0.18), (0.24, 0.03)), human_goal=0, disturbances=(0.0,) * 5, obstacle=None)
    assert rp.between_goal(beside) is None
    behind = Scenario(goals=((0.125, 0.03), (0.125, 0.18)), human_goal=0, disturbances=(0.0,) * 5, obstacle=None)
    assert rp.between_goal(behind) is None
