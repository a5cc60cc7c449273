"""The surrogate-assisted search: exact measures, the model, rounds, determinism, replay."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sa_qd_assist.core import measures as core_measures
from sa_qd_master.runs.config import ConfigError, RunConfig, SurrogateSearchSettings
from sa_qd_master.runs.evaluation_record import EvaluationRecord
from sa_qd_master.runs.search_loop import rebuild_search
from sa_qd_master.search.exact_measures import exact_measure_functions, model_features
from sa_qd_master.search.spaces import make_space
from sa_qd_master.search.surrogate import SurrogateSearch, expected_gain
from sa_qd_master.search.surrogate_model import TreeEnsemble

SMALL = {"n_init": 30, "round_size": 20, "inner_iterations": 5, "n_emitters": 2, "batch_size": 8,
         "n_trees": 8}


def _objective(params: np.ndarray) -> float:
    """A smooth stand-in for an episode's time [s] in [2, 10]."""
    return float(2.0 + 8.0 * math.exp(-((params[0] - 0.1) ** 2 + (params[-1] - 0.02) ** 2) / 0.005))


def _measures(space, params: np.ndarray) -> np.ndarray:
    sc = space.to_scenario(params)
    values = {"human_variation": core_measures.human_variation(sc)}
    if sc.n_goals > 1:
        values["goal_distance"] = core_measures.goal_distance(sc)
    if sc.obstacle is not None:
        values["objects_x_distance"] = core_measures.objects_lateral_distance(sc)
        values["collision"] = float(values["objects_x_distance"] < 0.05)
    values["rationality"] = 1000.0 * math.exp(-40.0 * values["human_variation"])
    clipped, _ = space.clip(values)
    return space.measures_array(clipped)


def _drive(search, *, chunk: int = 7, reverse: bool = False) -> list[tuple[int, list[float], int]]:
    """Run ``search`` to its budget with asks of ``chunk`` and tells in (optionally reversed)
    batches; returns (id, params, issued_before_tell) per tell, in tell order."""
    log = []
    while not search.done():
        batch = search.ask(chunk)
        if not batch:
            if not search.pending:
                search.settle()
                batch = search.ask(chunk)
            if not batch:
                batch = sorted(search.pending.items())[:1]
                eid, p = batch[0]
                log.append((eid, p.tolist(), search.n_issued))
                search.tell(eid, _objective(p), _measures(search.space, p))
                continue
        for eid, p in (reversed(batch) if reverse else batch):
            log.append((eid, p.tolist(), search.n_issued))
            search.tell(eid, _objective(p), _measures(search.space, p))
    return log


@pytest.mark.parametrize("name,goals", [("distance-variation", 2), ("distance-variation", 3),
                                        ("obstacle", 1), ("distance-rationality", 2)])
def test_exact_measures_match_the_scalar_definitions(name, goals):
    space = make_space(name, goals=goals)
    enc = space.encoding
    params = np.random.default_rng(0).uniform(enc.lower, enc.upper, size=(200, enc.dim))
    fns = exact_measure_functions(space)
    expected_axes = {"goal_distance", "human_variation", "objects_x_distance"} & set(space.measure_names)
    assert {space.measure_names[a] for a in fns} == expected_axes
    for axis, fn in fns.items():
        got = fn(params)
        name_ = space.measure_names[axis]
        for p, v in zip(params, got, strict=True):
            sc = space.to_scenario(p)
            ref = {"goal_distance": core_measures.goal_distance,
                   "human_variation": core_measures.human_variation,
                   "objects_x_distance": core_measures.objects_lateral_distance}[name_](sc)
            assert v == pytest.approx(ref, abs=1e-12)
    assert model_features(space, params).shape[0] == 200


def test_expected_gain():
    mean = np.array([5.0, 5.0, 5.0, 1.0])
    std = np.array([0.0, 0.0, 1.0, 1.0])
    current = np.array([3.0, 7.0, 5.0, 5.0])
    g = expected_gain(mean, std, current)
    assert g[0] == 2.0 and g[1] == 0.0  # no spread: the plain improvement
    assert g[2] == pytest.approx(1 / math.sqrt(2 * math.pi))  # at the mean: std * pdf(0)
    assert 0.0 < g[3] < 1e-3  # four sigmas below: almost nothing
    assert np.all(expected_gain(mean, std + 0.5, current) >= g - 1e-12)  # more spread, more gain


def test_tree_ensemble_fast_predict_equals_sklearn():
    rng = np.random.default_rng(1)
    x = rng.uniform(size=(300, 6))
    y = np.column_stack([np.sin(6 * x[:, 0]) + x[:, 1], 100 * x[:, 2]])
    model = TreeEnsemble(n_trees=10, seed=3).fit(x, y)
    mean, std = model.predict(x[:40])
    per_tree = np.stack([t.predict(x[:40]) for t in model._forest.estimators_])
    assert np.array_equal(mean, per_tree.mean(axis=0) * model._scale + model._lo)
    assert np.allclose(std, per_tree.std(axis=0) * model._scale)
    assert np.allclose(model.predict(x[:5])[0], y[:5])  # leaves of one sample fit the data
    with pytest.raises(ValueError, match="n_trees"):
        TreeEnsemble(n_trees=1)


def test_rounds_budget_and_only_real_results_in_the_archive():
    space = make_space("distance-variation", goals=2)
    s = SurrogateSearch(space=space, budget=95, seed=4, background=False, **SMALL)
    assert [s.round_len(r) for r in range(6)] == [30, 20, 20, 20, 5, 0]
    assert [s.train_rounds(r) for r in (1, 2, 3, 4)] == [0, 0, 1, 2]
    log = _drive(s)
    assert s.n_issued == s.n_told == 95 and s.ask(5) == []
    told = {eid: _objective(np.array(p)) for eid, p, _ in log}
    data = s.archive.data()
    assert len(data["eval_id"]) > 0
    for eid, obj in zip(data["eval_id"], data["objective"], strict=True):
        assert obj == told[int(eid)]
    rounds = s.stats()["rounds"]
    assert [r["round"] for r in rounds] == [1, 2, 3, 4]
    assert [r["rows"] for r in rounds] == [30, 30, 50, 70]  # round r trains on rounds < r-1


def test_model_rounds_beat_uniform_sampling_on_a_smooth_objective():
    space = make_space("distance-variation", goals=2)
    s = SurrogateSearch(space=space, budget=130, seed=5, background=False, **SMALL)
    log = _drive(s)
    objs = [_objective(np.array(p)) for _, p, _ in sorted(log)]
    # round 0 is uniform; the model's rounds must find better scenarios on average
    assert np.mean(objs[70:]) > np.mean(objs[:30]) + 0.5


def test_same_seed_same_scenarios_in_any_order_thread_or_not_and_on_replay():
    space = make_space("distance-variation", goals=2)
    runs = []
    for background, chunk, reverse in ((False, 7, False), (True, 3, True), (True, 50, False)):
        s = SurrogateSearch(space=space, budget=110, seed=6, background=background, **SMALL)
        log = _drive(s, chunk=chunk, reverse=reverse)
        runs.append((s, log))
    by_id = [{eid: p for eid, p, _ in log} for _, log in runs]
    assert by_id[0] == by_id[1] == by_id[2]
    cells = [sorted(zip(s.archive.data()["index"].tolist(), s.archive.data()["eval_id"].tolist(), strict=True))
             for s, _ in runs]
    assert cells[0] == cells[1] == cells[2]
    # replay a log as resume does, stopping half-way: same state as the live search then
    s, log = runs[1]
    cfg = RunConfig(algorithm="surrogate", space="distance-variation", goals=2, evaluations=110, seed=6,
                    surrogate=SurrogateSearchSettings(**SMALL))
    records = [EvaluationRecord(id=eid, run_id="r", issued_before_tell=issued, params=tuple(p),
                                scenario=space.to_scenario(np.array(p)).to_dict(), assessment=_objective(np.array(p)),
                                measures=dict(zip(space.measure_names,
                                                  _measures(space, np.array(p)).tolist(), strict=True)))
               for eid, p, issued in log]
    rebuilt = rebuild_search(cfg, records)
    assert rebuilt.n_told == 110 and rebuilt.done()
    assert sorted(zip(rebuilt.archive.data()["index"].tolist(),
                      rebuilt.archive.data()["eval_id"].tolist(), strict=True)) == cells[1]


def test_settings_are_checked():
    with pytest.raises(ConfigError, match=r"surrogate\.round_size"):
        RunConfig.from_dict({"algorithm": "surrogate", "surrogate": {"round_size": 0}})
    with pytest.raises(ConfigError, match=r"surrogate\.n_init: expected int in \[2, 1000000\], got 10000000000"):
        RunConfig.from_dict({"algorithm": "surrogate", "surrogate": {"n_init": 10**10}})
    with pytest.raises(ConfigError, match=r"surrogate\.kappa"):
        RunConfig.from_dict({"algorithm": "surrogate", "surrogate": {"kappa": -1.0}})
    with pytest.raises(ConfigError, match=r"surrogate\.nope"):
        RunConfig.from_dict({"algorithm": "surrogate", "surrogate": {"nope": 1}})
    with pytest.raises(ValueError, match="n_init"):
        SurrogateSearch(space=make_space("distance-variation"), budget=10, seed=0, n_init=1)
