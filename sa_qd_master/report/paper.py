"""The paper's published numbers and the titles the report shows for spaces and algorithms.

Every number here is the paper's (labelled "paper" wherever the report shows it); all the
others are computed from the run directories.
"""

from __future__ import annotations

__all__ = [
    "ALG_TITLES",
    "FOLLOWUP_CHECKPOINTS",
    "FOLLOWUP_SPACE",
    "FOLLOWUP_TABLE",
    "PAPER_ANOVA",
    "PAPER_BUDGET",
    "PAPER_OBSTACLE",
    "PAPER_OBSTACLE_BUDGET",
    "PAPER_TABLE",
    "SPACE_TITLES",
    "alg_title",
    "row_title",
    "space_title",
]

#: Paper, Table 1, mean of 5 trials at 10,000 evaluations: (coverage [%], QD-score).
PAPER_TABLE: dict[tuple[str, str], tuple[float, float]] = {
    ("random", "distance-rationality-2g"): (22.3, 3464.0),
    ("random", "distance-variation-2g"): (48.4, 7782.0),
    ("random", "distance-variation-3g"): (41.9, 7586.0),
    ("cma-es", "distance-rationality-2g"): (24.8, 4540.0),
    ("cma-es", "distance-variation-2g"): (38.9, 7422.0),
    ("cma-es", "distance-variation-3g"): (34.5, 7265.0),
    ("map-elites", "distance-rationality-2g"): (62.8, 10128.0),
    ("map-elites", "distance-variation-2g"): (63.0, 11216.0),
    ("map-elites", "distance-variation-3g"): (57.4, 11204.0),
}
PAPER_BUDGET = 10_000
#: Follow-up (surrogate-assisted search) paper, BC1 & BC2 with 2 goals: (coverage [%], QD-score).
FOLLOWUP_TABLE: dict[tuple[str, str], tuple[float, float]] = {
    ("cma-mae", "distance-variation-2g"): (76.3, 17972.0),
    ("map-elites", "distance-variation-2g"): (59.1, 11758.0),
    ("random", "distance-variation-2g"): (47.9, 9647.0),
}
#: Follow-up paper's per-run data (icaros-usc/dsas qd/figure_data.json, "Shared Autonomy",
#: recomputed from that file: shared/notes/surrogate-search.md), BC1 & BC2 with 2 goals, mean
#: over runs: {lab algorithm: (runs, {real evaluations: (coverage [%], QD-score)})}.
FOLLOWUP_CHECKPOINTS: dict[str, tuple[int, dict[int, tuple[float, float]]]] = {
    "DSAS (CMA-MAEGA on a surrogate)": (5, {1000: (19.5, 4240.0), 2000: (39.6, 8917.0),
                                            5000: (76.4, 17778.0), 10000: (90.8, 21400.0)}),
    "SAS (CMA-MAE on a surrogate)": (5, {1000: (16.8, 3610.0), 2000: (33.8, 7595.0),
                                         5000: (72.6, 16931.0), 10000: (89.0, 21043.0)}),
    "CMA-MAE": (10, {1000: (13.4, 2776.0), 2000: (30.5, 6806.0), 5000: (54.6, 12665.0),
                     10000: (76.3, 17972.0)}),
    "MAP-Elites": (10, {1000: (14.0, 2542.0), 2000: (22.6, 4268.0), 5000: (39.4, 7756.0),
                        10000: (59.1, 11758.0)}),
    "random": (10, {1000: (22.3, 3887.0), 2000: (30.9, 5666.0), 5000: (40.9, 7970.0),
                    10000: (47.9, 9647.0)}),
}
FOLLOWUP_SPACE = "distance-variation-2g"
#: Paper, appendix, one MAP-Elites run of 20,000 evaluations per policy.
PAPER_OBSTACLE: dict[str, dict[str, float]] = {
    "ho": {"coverage": 47.0, "mean_time": 6.70},
    "blend-timid": {"coverage": 69.0, "mean_time": 7.95},
}
PAPER_OBSTACLE_BUDGET = 20_000
PAPER_ANOVA = "interaction algorithm x space: QD-score F(4,36) = 62.39, coverage F(4,36) = 77.92, both p < 0.001"

SPACE_TITLES = {
    "distance-rationality-2g": "BC1 & BC3, 2 goals",
    "distance-variation-2g": "BC1 & BC2, 2 goals",
    "distance-variation-3g": "BC1 & BC2, 3 goals",
    "distance-rationality-3g": "BC1 & BC3, 3 goals",
    "obstacle-1g": "obstacle, 1 goal",
}
ALG_TITLES = {"map-elites": "MAP-Elites", "cma-es": "CMA-ES", "random": "Random", "cma-me": "CMA-ME",
              "cma-mae": "CMA-MAE", "cma-mae-lab": "CMA-MAE (lab settings)",
              "surrogate": "surrogate search"}


def alg_title(a: str) -> str:
    """``'MAP-Elites'`` for ``'map-elites'``; an unknown algorithm as it is."""
    return ALG_TITLES.get(a, a)


def space_title(label: str) -> str:
    """``'BC1 & BC2, 2 goals (`distance-variation-2g`)'``: title and label of a behaviour space."""
    return f"{SPACE_TITLES.get(label, label)} (`{label}`)"


def row_title(alg: str, policy: str) -> str:
    """A table row's title: the algorithm, with the policy in brackets unless it is ``ho``."""
    return alg_title(alg) if policy == "ho" else f"{alg_title(alg)} [{policy}]"
