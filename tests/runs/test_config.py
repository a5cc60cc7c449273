"""RunConfig: defaults, TOML round trip, errors naming the key, CLI overrides."""

from __future__ import annotations

import argparse
import json
import tomllib

import pytest

from sa_qd_master.runs.config import ConfigError, MeasureOverride, RunConfig, from_args, load_config


def test_defaults_are_the_papers_settings():
    c = RunConfig()
    assert (c.algorithm, c.space, c.goals, c.evaluations, c.policy, c.sim) == (
        "map-elites", "distance-variation", 2, 10_000, "ho", "kinematic")
    assert c.rate_hz is None
    assert (c.map_elites.n_init, c.map_elites.sigma_goals, c.map_elites.sigma_disturbances) == (
        100, 0.01, 0.005)
    assert (c.cma_es.popsize, c.cma_es.sigma0, c.cma_es.stds_goals,
            c.cma_es.stds_disturbances, c.cma_es.restarts) == (12, 0.05, 1.0, 0.5, "bipop")
    assert c.emitters.learning_rate == 0.01
    assert (c.obstacle.goal_y, c.obstacle.obstacle_y, c.obstacle.radius) == (0.15, -0.03, 0.07)
    assert (c.dispatch.in_flight_per_worker, c.dispatch.request_timeout_s) == (2, 60.0)
    assert RunConfig(space="obstacle").goals == 1


def test_toml_round_trip(tmp_path):
    c = RunConfig(algorithm="cma-mae", space="obstacle", evaluations=123, seed=7, rate_hz=40.0,
                  measures={"human_variation": MeasureOverride(range=(0.0, 0.1), bins=50)})
    c = c.with_overrides({"emitters.ranker": "2imp", "dispatch.max_retries": 5})
    path = tmp_path / "c.toml"
    path.write_text(c.to_toml())
    assert load_config(path) == c
    assert load_config(path).make_space().dims == [10, 50, 2]


@pytest.mark.parametrize("toml, key", [
    ('algorithm = "cma"', "algorithm"),
    ('space = "grid"', "space"),
    ('bogus = 1', "bogus"),
    ('space = "obstacle"\ngoals = 2', "goals"),
    ('goals = 4', "goals"),
    ('evaluations = 0', "evaluations"),
    ('evaluations = "10"', "evaluations"),
    ('seed = -1', "seed"),
    ('policy = "x"', "policy"),
    ('rate_hz = 0', "rate_hz"),
    ('[map_elites]\nn_init = 0', "map_elites.n_init"),
    ('[map_elites]\nsigma = 0.1', "map_elites.sigma"),
    ('[cma_es]\npopsize = 1', "cma_es.popsize"),
    ('[cma_es]\nrestarts = "none"', "cma_es.restarts"),
    ('[emitters]\nlearning_rate = 2.0', "emitters.learning_rate"),
    ('[obstacle]\nradius = 0.5', "obstacle.radius"),
    ('[dispatch]\nmax_retries = -1', "dispatch.max_retries"),
    ('[dispatch]\ntick_timeout_s = 0', "dispatch.tick_timeout_s"),
    ('[dispatch]\nrequest_timeout_s = 5\nready_timeout_s = 10', "dispatch.ready_timeout_s"),
    ('[measures.goal_distance]\nrange = [0.3, 0.1]', "measures.goal_distance.range"),
    ('[measures.goal_distance]\nbins = 0', "measures.goal_distance.bins"),
    ('[measures.goal_distance]\nwidth = 3', "measures.goal_distance.width"),
    ('[measures.rationality]\nbins = 3', "measures.rationality"),
], ids=lambda v: v if "=" not in v else None)
def test_errors_name_the_key(tmp_path, toml, key):
    path = tmp_path / "bad.toml"
    path.write_text(toml + "\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value).startswith(key + ":") or str(info.value).startswith(key + " "), str(info.value)
    assert isinstance(info.value, ValueError)


def test_from_args_namespace_and_set(tmp_path):
    path = tmp_path / "base.toml"
    path.write_text(RunConfig(algorithm="random", evaluations=50).to_toml())
    ns = argparse.Namespace(config=str(path), algorithm=None, seed=3, space="obstacle",
                            run_dir="ignored", resume=False,
                            set=["map_elites.n_init=20", "dispatch.request_timeout_s=5"])
    c = from_args(ns)
    assert (c.algorithm, c.evaluations, c.seed, c.space, c.goals) == ("random", 50, 3, "obstacle", 1)
    assert c.map_elites.n_init == 20 and c.dispatch.request_timeout_s == 5.0
    with pytest.raises(ConfigError, match=r"^map_elites\.nope"):
        from_args({"set": ["map_elites.nope=1"]})
    with pytest.raises(ConfigError, match="key=value"):
        from_args({"set": ["n_init"]})


def test_advance_rule_is_a_named_run_option_carried_to_the_worker():
    from sa_qd_master.runs.config import ADVANCE_RULES
    from sa_qd_master.runs.evaluator import EvalOptions
    from sa_qd_worker.sim import human_model

    assert ADVANCE_RULES == human_model.ADVANCE_RULES
    assert RunConfig().advance_rule == "reference-near"
    assert RunConfig(advance_rule="proximity").advance_rule == "proximity"
    with pytest.raises(ConfigError, match=r"^advance_rule"):
        RunConfig(advance_rule="near")
    opts = EvalOptions(run_id="r", advance_rule="proximity").worker_options()
    assert opts["advance_rule"] == "proximity"


def test_differences_ignore_sections_the_run_never_reads():
    """A Table 1 run made before the obstacle defaults changed still resumes; a change
    the run reads (its own algorithm's section, the obstacle geometry of an obstacle
    run, the budget) still conflicts."""
    from sa_qd_master.runs.config import CMAESSettings, MapElitesSettings, ObstacleSettings

    old_obstacle = ObstacleSettings(goal_y=0.15, obstacle_y=0.05, radius=0.03)
    stored = RunConfig(space="distance-variation", obstacle=old_obstacle)
    assert stored.differences(RunConfig(space="distance-variation")) == []
    # another algorithm's section is not read by MAP-Elites
    assert stored.differences(RunConfig(space="distance-variation",
                                        cma_es=CMAESSettings(popsize=20))) == []
    own = stored.differences(RunConfig(space="distance-variation",
                                       map_elites=MapElitesSettings(n_init=50)))
    assert len(own) == 1 and own[0].startswith("map_elites (")
    assert [d.split(" ")[0] for d in stored.differences(RunConfig(space="distance-variation",
                                                                  evaluations=5))] == ["evaluations"]
    obstacle_run = RunConfig(space="obstacle", obstacle=old_obstacle)
    diffs = obstacle_run.differences(RunConfig(space="obstacle"), other_word="planned")
    assert len(diffs) == 1 and diffs[0].startswith("obstacle (") and diffs[0].endswith(" planned)")
    # a change of space is named, and then every section counts again
    assert "space" in [d.split(" ")[0] for d in stored.differences(RunConfig(space="obstacle"))]


def test_worker_timeouts_are_dispatch_settings_carried_in_the_request():
    """``dispatch.tick_timeout_s`` / ``ready_timeout_s`` reach the request's options_json
    (only when set), survive the TOML round trip, and are free on resume."""
    from sa_qd_master.runs.evaluator import EvalOptions
    from sa_qd_worker.ros.request_options import parse_options

    c = RunConfig()
    assert (c.dispatch.tick_timeout_s, c.dispatch.ready_timeout_s) == (None, None)
    assert "tick_timeout_s" not in EvalOptions(run_id="r").request_options()
    d = c.with_overrides({"dispatch.tick_timeout_s": 2, "dispatch.ready_timeout_s": 30.5})
    assert (d.dispatch.tick_timeout_s, d.dispatch.ready_timeout_s) == (2.0, 30.5)
    assert RunConfig.from_dict(tomllib.loads(d.to_toml())) == d
    assert d.differences(c) == [] and c.differences(d) == []
    opts = EvalOptions(run_id="r", tick_timeout_s=d.dispatch.tick_timeout_s,
                       ready_timeout_s=d.dispatch.ready_timeout_s).request_options()
    assert "policy" not in opts and (opts["tick_timeout_s"], opts["ready_timeout_s"]) == (2.0, 30.5)
    parsed = parse_options(json.dumps(opts))  # what the worker makes of them
    assert (parsed.tick_timeout_s, parsed.ready_timeout_s) == (2.0, 30.5)
