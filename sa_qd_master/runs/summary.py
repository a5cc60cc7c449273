"""A finished trial's summary: the small, data-only files that stand for its run directory.

A summary directory holds ``config.toml``, ``progress.csv``, ``archive.npz`` and
``archive.csv`` (the elites), ``elites.csv`` and ``summary.json``: the number of recorded
evaluations and how many fell in each archive cell (what the report's distortion figures
need from the log). No log, no bags, no checkpoint: a few hundred kB instead of megabytes,
small enough to commit as trials finish, and readable by ``sa-qd report`` like a run
directory (``sa_qd_master.report.discovery``; the replays of elites re-simulate their
scenarios from the archive's parameters).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from sa_qd_assist.core.bounded_json import load_file_bounded
from sa_qd_master.runs.evaluation_record import read_records
from sa_qd_master.runs.run_dir import RunDir

__all__ = ["SUMMARY_FILE", "SUMMARY_FORMAT", "is_summary", "read_summary", "write_summary"]

SUMMARY_FILE = "summary.json"
SUMMARY_FORMAT = "sa-qd-summary-1"
_COPIED = ("config.toml", "progress.csv", "elites.csv")
#: Written by newer versions only: the code and libraries that made the run, the study file (a study run),
#: algorithm's own figures.
_COPIED_IF_PRESENT = ("provenance.json", "search_stats.json", "study.toml")
_MAX_BYTES = 4 * 1024 * 1024


def is_summary(path: str | Path) -> bool:
    """Whether ``path`` is a summary directory (a ``summary.json`` and no log)."""
    p = Path(path)
    return (p / SUMMARY_FILE).is_file() and not (p / RunDir.LOG).exists()


def read_summary(path: str | Path) -> dict[str, Any]:
    """``summary.json`` of a summary directory, checked.

    Raises:
        ValueError: not a summary of this format, or malformed.
    """
    f = Path(path) / SUMMARY_FILE
    d = load_file_bounded(f, what=str(f), max_bytes=_MAX_BYTES)
    if not isinstance(d, dict) or d.get("format") != SUMMARY_FORMAT:
        raise ValueError(f"{f}: not an {SUMMARY_FORMAT} file")
    n, counts = d.get("evaluations"), d.get("cell_counts")
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ValueError(f"{f}: evaluations: expected an integer >= 0, got {n!r}")
    if not isinstance(counts, list) or not all(isinstance(c, int) and c >= 0 for c in counts):
        raise ValueError(f"{f}: cell_counts: expected a list of integers >= 0")
    return d


def write_summary(run_dir: str | Path, out: str | Path) -> Path:
    """Write the summary of the finished run in ``run_dir`` into ``out`` (created; files
    replaced). Returns ``out``.

    Raises:
        FileNotFoundError: ``run_dir`` has no config or log.
        ValueError: the log is damaged.
    """
    from sa_qd_master.runs.run_archive import load_run_archive
    from sa_qd_master.search.archive import make_archive, save_archive

    rd = RunDir(run_dir)
    config = rd.load_config()
    space = config.make_space()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name in _COPIED:
        shutil.copyfile(rd.path / name, out / name)
    for name in _COPIED_IF_PRESENT:
        if (rd.path / name).is_file():
            shutil.copyfile(rd.path / name, out / name)
    save_archive(load_run_archive(rd, config), out)  # archive.npz + archive.csv, data only
    index = make_archive(space, seed=0)
    counts = np.zeros(space.cells, dtype=np.int64)
    ids: set[int] = set()
    for rec in read_records(rd.log_path):
        if rec.id in ids:
            continue
        ids.add(rec.id)
        counts[int(index.index_of_single(space.measures_array(rec.measures)))] += 1
    tmp = out / (SUMMARY_FILE + ".tmp")
    tmp.write_text(json.dumps({"format": SUMMARY_FORMAT, "evaluations": len(ids),
                               "cell_counts": counts.tolist()}, separators=(",", ":")) + "\n")
    os.replace(tmp, out / SUMMARY_FILE)
    return out
