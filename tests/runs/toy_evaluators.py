"""A cheap deterministic stand-in for ``sa_qd_worker.sim.episode.evaluate_scenario``.

Kept in its own stdlib-only module so that spawned pool workers, which import it by
name to unpickle the function, start fast.
"""

from __future__ import annotations

import math


def toy_evaluate(scenario: dict, options: dict) -> dict:
    """Measures from the scenario, a smooth objective in [2, 10] s; microseconds."""
    goals, h, d = scenario["goals"], scenario["human_goal"], scenario["disturbances"]
    var = math.sqrt(sum(x * x for x in d))
    m = {"human_variation": var, "rationality": 1000.0 * math.exp(-40.0 * var)}
    if len(goals) > 1:
        m["goal_distance"] = min(math.dist(goals[h], g) for i, g in enumerate(goals) if i != h)
    if scenario.get("obstacle"):
        m["objects_x_distance"] = abs(goals[0][0] - scenario["obstacle"]["x"])
        m["collision"] = float(m["objects_x_distance"] < scenario["obstacle"]["radius"])
    t = 2.0 + 8.0 * math.exp(-((goals[0][0] - 0.1) ** 2 + (var - 0.04) ** 2) / 0.01)
    return {"assessment": t, "measures": m, "clipped": [], "reached": t < 10.0}


def fails_on_odd(scenario: dict, options: dict) -> dict:
    """toy_evaluate, but raises for about half of the scenarios (a deterministic bug)."""
    if int(scenario["disturbances"][0] * 1e6) % 2:
        raise RuntimeError("simulated worker bug")
    return toy_evaluate(scenario, options)
