"""A stochastic simulated user: K episodes of one scenario, each with its own noise, aggregated.

A study's ``[user.stochastic]`` (``sa_qd_worker.sim.study``) gives the per-tick noise std of the
user's command [m/s], the number of repeats K and how they are aggregated. Repeat ``k`` of an
evaluation with seed ``s`` (``sa_qd_master.runs.evaluator.eval_seed`` of the run seed and the
evaluation id) draws its noise from ``default_rng(SeedSequence([s, k]))``, so an evaluation
replays exactly. The assessment is aggregated by the study's rule (:func:`aggregate`); the
measures that differ between repeats (the episode-trace ones) by their mean; the outcome,
``reached``, ``collided``, ticks and final belief are those of the repeat whose assessment is
nearest the aggregate (the first such). ``repeats`` lists every repeat's assessment and outcome.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["AGGREGATES", "aggregate", "evaluate_repeated", "repeat_seed"]

AGGREGATES = ("mean", "worst", "quantile")
_KEYS = ("noise", "repeats", "aggregate", "quantile", "seed", "assessment", "higher_is_better")


def aggregate(values: Sequence[float], how: str, *, quantile: float = 0.5, higher_is_better: bool = False) -> float:
    """One value of K repeats' ``values``.

    Args:
        how: ``mean``; ``worst`` (the largest value where lower is better, e.g. time; the
            smallest where higher is better, e.g. clearance); ``quantile`` (numpy's linear
            quantile ``quantile`` of the values, in [0, 1]).
    Raises:
        ValueError: no values, a non-finite value, an unknown rule or a quantile outside [0, 1].
    """
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if v.size == 0 or not np.all(np.isfinite(v)):
        raise ValueError(f"values: expected finite values, got {v.tolist()}")
    if how == "mean":
        return float(v.mean())
    if how == "worst":
        return float(v.min() if higher_is_better else v.max())
    if how == "quantile":
        if not 0.0 <= quantile <= 1.0:
            raise ValueError(f"quantile: expected a value in [0, 1], got {quantile}")
        return float(np.quantile(v, quantile))
    raise ValueError(f"aggregate: expected one of {', '.join(AGGREGATES)}, got {how!r}")


def repeat_seed(seed: int, k: int) -> int:
    """The noise seed of repeat ``k`` of an evaluation with seed ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(k)]).generate_state(1)[0])


def evaluate_repeated(stochastic: Mapping[str, Any], run_one: Callable[[float, int], dict[str, Any]]) -> dict[str, Any]:
    """The result dict of a stochastic user's evaluation (``evaluate_scenario``'s ``stochastic`` option).

    Args:
        stochastic: ``{noise [m/s], repeats, aggregate, quantile, seed, assessment ("time" or a
            measure), higher_is_better}``.
        run_one: ``run_one(noise, seed)`` -> one episode's result dict (the scenario's, with a
            user of that noise and seed).
    Raises:
        ValueError: a bad stochastic option.
    """
    st = dict(stochastic)
    unknown = sorted(set(st) - set(_KEYS))
    if unknown:
        raise ValueError(f"options.stochastic: unknown key(s) {unknown}; expected {', '.join(_KEYS)}")
    noise, repeats = float(st.get("noise", 0.0)), st.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= 20:
        raise ValueError(f"options.stochastic.repeats: expected an int in [1, 20], got {repeats!r}")
    if not (math.isfinite(noise) and 0.0 <= noise <= 0.05):
        raise ValueError(f"options.stochastic.noise: expected a value in [0, 0.05] m/s, got {noise!r}")
    name = str(st.get("assessment", "time"))
    results = [run_one(noise, repeat_seed(int(st.get("seed", 0)), k)) for k in range(repeats)]
    scores = [r["assessment"] if name == "time" else r["measures"][name] for r in results]
    value = aggregate(scores, str(st.get("aggregate", "mean")), quantile=float(st.get("quantile", 0.5)),
                      higher_is_better=bool(st.get("higher_is_better", False)))
    nearest = min(range(repeats), key=lambda i: abs(scores[i] - value))
    out = dict(results[nearest])
    measures = {}
    for n in results[0]["measures"]:
        vals = [r["measures"][n] for r in results]
        measures[n] = vals[0] if all(v == vals[0] for v in vals) else float(np.mean(vals))
    if name == "time":
        out["assessment"] = value
    else:
        out["assessment"] = float(np.mean([r["assessment"] for r in results]))
        measures[name] = value
    out["measures"] = measures
    out["repeats"] = [{"assessment": r["assessment"], "outcome": r["outcome"],
                       **({} if name == "time" else {name: r["measures"][name]})} for r in results]
    return out
