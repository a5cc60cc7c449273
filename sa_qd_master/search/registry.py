"""The table of search algorithms: name -> class and the configuration section it reads.

A new algorithm is a :class:`~sa_qd_master.search.base.SearchBase` subclass in a module of
this folder plus one row in :data:`ALGORITHMS`; its constructor takes ``space``, ``budget``,
``seed`` and the fields of its configuration section (``[<section>]`` of a run's TOML,
declared in ``sa_qd_master/runs/config.py``) as keyword arguments.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from sa_qd_master.search.base import SearchBase
from sa_qd_master.search.spaces import BehaviourSpace

__all__ = ["ALGORITHMS", "ALGORITHM_NAMES", "Algorithm", "make_search"]


@dataclass(frozen=True)
class Algorithm:
    """One row of the table.

    Attributes:
        module, cls: Where the class lives (imported on first use).
        section: The run configuration's section whose fields are the constructor's
            keyword arguments; None for none.
        fixed: Extra keyword arguments (e.g. ``variant`` for the pyribs emitters).
        preset: Section fields this row sets itself, over the run's section (a named
            setting such as ``cma-mae-lab``); the config's values of these keys are unused.
    """

    module: str
    cls: str
    section: str | None = None
    fixed: tuple[tuple[str, Any], ...] = ()
    preset: tuple[tuple[str, Any], ...] = ()


ALGORITHMS: dict[str, Algorithm] = {
    "map-elites": Algorithm("sa_qd_master.search.map_elites", "MapElites", "map_elites"),
    "cma-es": Algorithm("sa_qd_master.search.cma_es", "CMAES", "cma_es"),
    "random": Algorithm("sa_qd_master.search.random_search", "RandomSearch"),
    "cma-me": Algorithm("sa_qd_master.search.pyribs_emitters", "EmitterSearch", "emitters",
                        (("variant", "cma-me"),)),
    "cma-mae": Algorithm("sa_qd_master.search.pyribs_emitters", "EmitterSearch", "emitters",
                         (("variant", "cma-mae"),)),
    # CMA-MAE as the authors' lab runs it (icaros-usc/dsas qd/config/shared_autonomy/
    # cma_mae.gin and map_elites.gin): 8 emitters x 37, sigma0 0.01, every emitter from the
    # box's centre, archive learning rate 0.1, threshold_min 0.
    "cma-mae-lab": Algorithm("sa_qd_master.search.pyribs_emitters", "EmitterSearch", "emitters",
                             (("variant", "cma-mae"),),
                             (("n_emitters", 8), ("batch_size", 37), ("sigma0", 0.01),
                              ("learning_rate", 0.1), ("threshold_min", 0.0), ("x0", "centre"),
                              ("ranker", None))),
    "surrogate": Algorithm("sa_qd_master.search.surrogate", "SurrogateSearch", "surrogate"),
}
ALGORITHM_NAMES: tuple[str, ...] = tuple(ALGORITHMS)


def make_search(name: str, space: BehaviourSpace, *, budget: int, seed: int,
                options: Mapping[str, Any] | None = None) -> SearchBase:
    """Build algorithm ``name`` over ``space`` with ``budget`` evaluations.

    Args:
        options: The fields of the algorithm's configuration section (ignored when it
            has none).

    Raises:
        ValueError: Unknown algorithm name.
    """
    if name not in ALGORITHMS:
        raise ValueError(f"algorithm: expected one of {', '.join(ALGORITHM_NAMES)}, got {name!r}")
    row = ALGORITHMS[name]
    cls = getattr(importlib.import_module(row.module), row.cls)
    kwargs = dict(options or {}) if row.section else {}
    kwargs.update(row.preset)
    search = cls(space=space, budget=budget, seed=seed, **kwargs, **dict(row.fixed))
    search.name = name
    return search
