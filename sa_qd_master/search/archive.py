"""pyribs GridArchive built from a behaviour space, QD metrics and saving.

The objective stored in the archive is the assessment: time to completion [s]; higher
means the assistance performed worse, i.e. a better (more revealing) scenario. Every
archive also stores the evaluation id of its elites in the extra field ``eval_id``.

pyribs 0.12 has no file format of its own; archives are saved as data only, never as a
pickle (a run directory may come from elsewhere, and unpickling runs code): ``<stem>.npz``
(the elites' ``index``, ``solution``, ``objective``, ``measures``, ``threshold``,
``eval_id`` arrays, read with ``allow_pickle=False``) and
``archive.data(return_type="pandas")`` CSV, whose column names (``solution_0``,
``objective``, ``measures_0``, ``threshold``, ``index``, ``eval_id``) are pyribs' own.
:func:`load_archive` rebuilds a plain GridArchive over the run's space from the ``.npz``
(same elites, cells, objectives, coverage and QD-score; a CMA-MAE archive's thresholds are
not restored, the search itself is rebuilt from the log on resume).
"""

from __future__ import annotations

import os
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


#: Arrays of an archive's ``.npz`` (pyribs field names).
NPZ_FIELDS = ("index", "solution", "objective", "measures", "threshold", EVAL_ID_FIELD)


def save_archive(archive: GridArchive, directory: str | Path, *, stem: str = "archive") -> None:
    """Write ``<stem>.npz`` (the elites' arrays) and ``<stem>.csv`` (pyribs columns).

    Both are written atomically (temporary file, then ``os.replace``; the temporary file is
    removed if writing fails).
    """
    directory = Path(directory)
    data = archive.data()
    npz = directory / f"{stem}.npz"
    tmp = directory / f"{stem}.npz.tmp"
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, **{k: np.asarray(data[k]) for k in NPZ_FIELDS},
                     dims=np.asarray(archive.dims), lower=np.asarray(archive.lower_bounds),
                     upper=np.asarray(archive.upper_bounds))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, npz)
        csv = directory / f"{stem}.csv"
        tmp = directory / f"{stem}.csv.tmp"
        archive.data(return_type="pandas").to_csv(tmp, index=False)
        os.replace(tmp, csv)
    finally:
        tmp.unlink(missing_ok=True)


def load_archive(path: str | Path, space: BehaviourSpace) -> GridArchive:
    """Rebuild the archive saved by :func:`save_archive` (its ``.npz``) over ``space``.

    Raises:
        ValueError: not an archive npz of this space (damaged, other axes, or an object
            array, which is never unpickled).
    """
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.array(z[k]) for k in (*NPZ_FIELDS, "dims")}
    except (OSError, KeyError, ValueError, EOFError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise ValueError(f"{path}: not a readable archive ({type(exc).__name__}: {exc})") from None
    if list(arrays["dims"]) != list(space.dims):
        raise ValueError(f"{path}: archive dims {list(arrays['dims'])} != the space's {list(space.dims)}")
    archive = make_archive(space, seed=None)
    if len(arrays["index"]):
        archive.add(solution=arrays["solution"], objective=arrays["objective"], measures=arrays["measures"],
                    **{EVAL_ID_FIELD: arrays[EVAL_ID_FIELD]})
    got = np.sort(archive.data("index"))
    if not np.array_equal(got, np.sort(arrays["index"].astype(got.dtype))):
        raise ValueError(f"{path}: the elites do not rebuild the saved cells")
    return archive
