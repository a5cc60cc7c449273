"""pyribs GridArchive built from a behaviour space, QD metrics and saving.

The objective stored in the archive is the assessment: time to completion [s]; higher
means the assistance performed worse, i.e. a better (more revealing) scenario. Every
archive also stores the evaluation id of its elites in the extra field ``eval_id``.

pyribs 0.12 has no file format of its own; archives are saved as a pickle (pyribs
objects are picklable) and as ``archive.data(return_type="pandas")`` CSV, whose column
names (``solution_0``, ``objective``, ``measures_0``, ``threshold``, ``index``,
``eval_id``) are pyribs' own.
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from ribs.archives import GridArchive

from sa_qd_master.search.spaces import BehaviourSpace

__all__ = [
    "EVAL_ID_FIELD",
    "archive_add",
    "coverage",
    "elites_frame",
    "load_archive",
    "make_archive",
    "qd_score",
    "save_archive",
]

#: Extra archive field holding the evaluation id of each elite.
EVAL_ID_FIELD = "eval_id"


def make_archive(
    space: BehaviourSpace,
    *,
    seed: int | np.random.SeedSequence | None,
    learning_rate: float | None = None,
    threshold_min: float = -np.inf,
) -> GridArchive:
    """GridArchive over ``space``'s measure axes with an ``eval_id`` extra field.

    Args:
        space: Behaviour space (dims, ranges, solution dim).
        seed: Seed of the archive's own RNG (used by pyribs emitters' ``sample_elites``).
        learning_rate, threshold_min: CMA-MAE soft-archive settings (None / -inf = a
            plain elitist MAP-Elites archive).
    """
    if isinstance(seed, np.random.SeedSequence):
        seed = int(seed.generate_state(1)[0])
    return GridArchive(
        solution_dim=space.solution_dim,
        dims=space.dims,
        ranges=space.ranges,
        learning_rate=learning_rate,
        threshold_min=threshold_min,
        seed=seed,
        extra_fields={EVAL_ID_FIELD: ((), np.int64)},
    )


def archive_add(archive: GridArchive, eval_id: int, params: np.ndarray, objective: float,
                measures: np.ndarray) -> dict[str, Any]:
    """Add one evaluation (``params (dim,)``, ``objective`` [s], ``measures (k,)``)."""
    return archive.add_single(solution=params, objective=objective, measures=measures,
                              **{EVAL_ID_FIELD: eval_id})


def coverage(archive: GridArchive) -> float:
    """Filled cells / all cells, in [0, 1]."""
    return float(archive.stats.coverage)


def qd_score(archive: GridArchive) -> float:
    """Sum of the elites' objectives [s] (empty cells count 0)."""
    return float(archive.stats.qd_score)


def elites_frame(archive: GridArchive, space: BehaviourSpace) -> pd.DataFrame:
    """One row per elite with readable columns, sorted by cell index.

    Columns: ``index`` (flat cell index), ``eval_id``, ``objective`` [s], one column per
    measure name, one per parameter name.
    """
    data = archive.data()
    frame = pd.DataFrame({
        "index": data["index"].astype(np.int64),
        "eval_id": data[EVAL_ID_FIELD].astype(np.int64),
        "objective": data["objective"],
    })
    for i, name in enumerate(space.measure_names):
        frame[name] = data["measures"][:, i]
    for i, name in enumerate(space.encoding.names):
        frame[name] = data["solution"][:, i]
    return frame.sort_values("index", kind="stable").reset_index(drop=True)


def save_archive(archive: GridArchive, directory: str | Path, *, stem: str = "archive") -> None:
    """Write ``<stem>.pkl`` (pickled GridArchive) and ``<stem>.csv`` (pyribs columns).

    Both are written atomically (temporary file, then ``os.replace``).
    """
    directory = Path(directory)
    pkl = directory / f"{stem}.pkl"
    tmp = pkl.with_suffix(".pkl.tmp")
    with open(tmp, "wb") as fh:
        pickle.dump(archive, fh, protocol=pickle.HIGHEST_PROTOCOL)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, pkl)
    csv = directory / f"{stem}.csv"
    tmp = csv.with_suffix(".csv.tmp")
    archive.data(return_type="pandas").to_csv(tmp, index=False)
    os.replace(tmp, csv)


def load_archive(path: str | Path) -> GridArchive:
    """Load an archive written by :func:`save_archive` (``.pkl``)."""
    with open(path, "rb") as fh:
        archive = pickle.load(fh)
    if not isinstance(archive, GridArchive):
        raise ValueError(f"{path}: expected a pickled GridArchive, got {type(archive).__name__}")
    return archive
