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


def test_replayer_uses_the_runs_advance_rule(tmp_path):
    """A real small run made with a non-default advance rule of the simulated user: every
    elite re-runs to its logged assessment (and the default rule would not reproduce them all,
    so the rule is what the replay depends on)."""
    from sa_qd_assist.core.scenario import Scenario
    from sa_qd_master.report.discovery import discover
    from sa_qd_master.runs.config import RunConfig
    from sa_qd_master.runs.local_evaluator import InProcessEvaluator
    from sa_qd_master.runs.search_loop import run_search
    from sa_qd_worker.sim.episode import evaluate_scenario, run_episode
    from sa_qd_worker.sim.human_model import DEFAULT_ADVANCE_RULE

    cfg = RunConfig(algorithm="map-elites", space="distance-variation", goals=2, evaluations=60, seed=5,
                    policy="ho", advance_rule="reference")
    assert cfg.advance_rule != DEFAULT_ADVANCE_RULE
    cfg = cfg.with_overrides({"map_elites.n_init": 30, "measures.goal_distance.bins": 4,
                              "measures.human_variation.bins": 4})
    with InProcessEvaluator(evaluate_scenario, n_procs=0) as ev:
        run_search(cfg, ev, tmp_path / "run", progress=False, plots=False)
    (run,), problems = discover([tmp_path / "run"])
    assert not problems and run.config.advance_rule == "reference"
    ids = [int(i) for i in run.elites()["eval_id"]]
    assert len(ids) >= 3
    replayer = rp.Replayer()
    replays = [replayer(run, i) for i in ids]
    assert all(r.matches_log for r in replays), [(r.eval_id, r.result.assessment, r.logged) for r in replays]
    assert all(r.result.advance_rule == "reference" for r in replays)
    default = [run_episode(Scenario.from_dict(run.records()[i].scenario), "ho").assessment for i in ids]
    assert any(a != r.logged for a, r in zip(default, replays, strict=True)), "the default rule reproduces this run too"
