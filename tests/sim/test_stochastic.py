"""The stochastic simulated user: aggregation of K repeats, seeded per-tick noise."""

from __future__ import annotations

import pytest

from sa_qd_worker.sim.episode import evaluate_scenario
from sa_qd_worker.sim.stochastic import aggregate, repeat_seed

SC = {"goals": [[0.05, 0.1], [0.2, 0.15]], "human_goal": 0, "disturbances": [0.01, -0.02, 0.03, 0.0, 0.01],
      "obstacle": None}


def test_aggregate_rules() -> None:
    v = [3.0, 5.0, 4.0, 10.0]
    assert aggregate(v, "mean") == 5.5
    assert aggregate(v, "worst") == 10.0  # lower is better (time): the largest
    assert aggregate(v, "worst", higher_is_better=True) == 3.0  # clearance: the smallest
    assert aggregate(v, "quantile", quantile=0.5) == 4.5
    assert aggregate(v, "quantile", quantile=1.0) == 10.0
    for bad in ([], [1.0, float("nan")]):
        with pytest.raises(ValueError, match="finite"):
            aggregate(bad, "mean")
    with pytest.raises(ValueError, match="aggregate: expected one of"):
        aggregate(v, "median")
    with pytest.raises(ValueError, match="quantile"):
        aggregate(v, "quantile", quantile=1.5)


def test_repeat_seeds_differ_and_replay() -> None:
    seeds = [repeat_seed(7, k) for k in range(5)]
    assert len(set(seeds)) == 5 and seeds == [repeat_seed(7, k) for k in range(5)]
    assert repeat_seed(8, 0) != seeds[0]


@pytest.mark.slow
def test_repeated_noisy_user_is_seeded_and_aggregated() -> None:
    plain = evaluate_scenario(SC, {"policy": "ho"})
    st = {"noise": 0.0, "repeats": 2, "aggregate": "mean", "seed": 3}
    quiet = evaluate_scenario(SC, {"policy": "ho", "stochastic": st})
    assert quiet["assessment"] == plain["assessment"] and quiet["measures"] == plain["measures"]
    noisy = {**st, "noise": 0.01, "repeats": 3}
    a = evaluate_scenario(SC, {"policy": "ho", "stochastic": noisy})
    b = evaluate_scenario(SC, {"policy": "ho", "stochastic": noisy})
    assert a == b  # the same seed: the same evaluation
    times = [r["assessment"] for r in a["repeats"]]
    assert len(times) == 3 and len(set(times)) > 1  # the noise changes the episodes
    assert a["assessment"] == pytest.approx(sum(times) / 3)
    worst = evaluate_scenario(SC, {"policy": "ho", "stochastic": {**noisy, "aggregate": "worst"}})
    assert worst["assessment"] == max(times)
    other = evaluate_scenario(SC, {"policy": "ho", "stochastic": {**noisy, "seed": 4}})
    assert [r["assessment"] for r in other["repeats"]] != times
    with pytest.raises(ValueError, match="repeats"):
        evaluate_scenario(SC, {"stochastic": {**noisy, "repeats": 0}})
