"""The one policy interface: a policy written to docs/design.md's "Add a policy" (``act``
only, one row in the table) runs on both episode paths; the reference policies' two entries
agree."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.core.scenario import Scenario, build_scene
from sa_qd_assist.policies import registry
from sa_qd_assist.policies.base import AssistancePolicy, PolicyBase
from sa_qd_assist.policies.inputs import act_inputs
from tests.policies import example_policy as ex

SCENARIO = {"goals": [[0.05, 0.1], [0.2, 0.15]], "human_goal": 1,
            "disturbances": [0.01, -0.02, 0.03, 0.0, 0.01], "obstacle": None}


@pytest.fixture
def with_example_row(monkeypatch):
    """The example policy as one more row of the table (undone after the test)."""
    monkeypatch.setitem(registry.POLICY_TABLE, ex.NAME, ex.ROW)


def test_example_policy_runs_on_both_episode_paths(with_example_row, monkeypatch):
    from sa_qd_worker.sim.episode import run_episode

    sc = Scenario.from_dict(SCENARIO)
    fast = run_episode(sc, ex.NAME)  # the float loop: act_floats derived from act
    traced = run_episode(sc, ex.NAME, trace=True)  # the array loop: act
    assert fast.outcome == "reached" and fast.ticks > 10
    fast_d, traced_d = fast.to_dict(), traced.to_dict()
    traced_d.pop("trace", None)
    fast_d.pop("trace", None)
    assert fast_d == traced_d
    assert fast.final_belief == [0.5, 0.5]
    # the policy really drove the arm: plain teleoperation (gain 1) takes fewer ticks
    monkeypatch.setattr(ex, "GAIN", 1.0)
    assert run_episode(sc, ex.NAME).ticks < fast.ticks


def test_example_policy_counts_one_act_per_tick(with_example_row):
    from sa_qd_worker.sim.episode import Episode, shared_arm
    from sa_qd_worker.sim.human_model import SimulatedHuman

    sc = Scenario.from_dict(SCENARIO)
    policy = registry.make_policy(ex.NAME)
    assert isinstance(policy, AssistancePolicy) and policy.name == ex.NAME
    ep = Episode(sc, arm=shared_arm("kinematic"))
    human = SimulatedHuman(sc, ep.scene)
    policy.reset(ep.scene)
    while not ep.done:
        pos, quat = ep.arm.ee_pose_floats()
        ep.advance_floats(policy.act_floats(pos, quat, human.command(pos[0], pos[1]), ep.dt))
    assert policy.ticks == ep.tick > 0


def test_policy_base_needs_act_or_act_floats():
    with pytest.raises(TypeError, match="implement act"):
        class NoAct(PolicyBase):
            def reset(self, scene):
                pass


@pytest.mark.parametrize("name", registry.POLICY_NAMES)
def test_reference_policies_act_equals_act_floats(name):
    """``act`` (arrays) and ``act_floats`` (floats) of every named policy give the same twists."""
    scene = build_scene(Scenario.from_dict(SCENARIO))
    a, b = registry.make_policy(name), registry.make_policy(name)
    a.reset(scene)
    b.reset(scene)
    rng = np.random.default_rng(7)
    pos = np.array(scene.goals[0].targets[0]) + np.array([-0.2, 0.05, 0.05])
    quat = np.asarray(scene.goals[0].target_quats[0])
    for _ in range(20):
        user = rng.uniform(-0.05, 0.05, 6)
        ra = a.act(pos, quat, user, 0.025)
        rb = b.act_floats(*act_inputs(pos, quat, user, 0.025), 0.025)
        assert ra.tolist() == list(rb)
        np.testing.assert_array_equal(a.belief, b.belief)
        pos = pos + 0.025 * ra[:3]


def test_table_rows_one_line_each_and_switches_checked():
    assert registry.POLICY_NAMES == ("ho", "ho-nolinear", "blend-timid", "blend-aggressive", "ho-wrap",
                                     "blend-timid-paper", "blend-timid-direct")
    for name, row in registry.POLICY_TABLE.items():
        assert row.meaning and "\n" not in row.meaning, name
        assert registry.make_policy(name).name == name
    with pytest.raises(ValueError, match="obstacle"):
        registry.Switches("ho", obstacle="around")
    with pytest.raises(ValueError, match="only for blending"):
        registry.Switches("ho", semantics="paper-text")
    with pytest.raises(ValueError, match="taken"):
        registry.register_policy("ho", registry.POLICY_TABLE["ho"])
