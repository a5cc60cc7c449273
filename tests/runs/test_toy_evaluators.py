"""The toy evaluator of the search-loop tests (:mod:`toy_evaluators`) gives the measures it says."""

from __future__ import annotations

import math

from toy_evaluators import toy_evaluate


def test_toy_evaluate_measures():
    sc = {"goals": [[0.1, 0.0], [0.1, 0.1]], "human_goal": 0, "disturbances": [0.03, 0.04, 0, 0, 0],
          "obstacle": None}
    r = toy_evaluate(sc, {})
    assert math.isclose(r["measures"]["goal_distance"], 0.1)
    assert math.isclose(r["measures"]["human_variation"], 0.05)
    assert 2.0 <= r["assessment"] <= 10.0
