"""The run directory: configuration, evaluation log, archive, progress, checkpoint.

Layout::

    config.toml         the run's RunConfig (written once, read on --resume)
    evaluations.jsonl   append-only, one JSON object per recorded evaluation, in the
                        order results were told to the search; each line flushed and
                        fsynced before the search sees the result
    checkpoint.pkl      {"format", "run_id", "search", "n_recorded", "attempts", ...},
                        written atomically (tmp file + fsync + os.replace)
    progress.csv        evaluations, coverage, qd_score, num_elites, elapsed_s
    archive.pkl         the pickled pyribs GridArchive (pyribs 0.12 has no own format)
    archive.csv         archive.data(return_type="pandas") with pyribs' column names
    elites.csv          index, eval_id, objective, <measures>, <params>, bag_path

Log lines: :class:`~sa_qd_master.runs.evaluation_record.EvaluationRecord` (its module is the one
reader and writer of ``evaluations.jsonl``).
"""

from __future__ import annotations

import csv
import logging
import os
import pickle
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import IO, Any

from sa_qd_master.runs.config import RunConfig, load_config
from sa_qd_master.runs.evaluation_record import EvaluationRecord, read_records, write_line
from sa_qd_master.search.archive import elites_frame, save_archive

__all__ = ["CHECKPOINT_FORMAT", "PROGRESS_COLUMNS", "RunDir"]

_LOG = logging.getLogger(__name__)

CHECKPOINT_FORMAT = 1
PROGRESS_COLUMNS = ("evaluations", "coverage", "qd_score", "num_elites", "elapsed_s")


def _fsync_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    try:  # make the rename durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:  # pragma: no cover - platform without directory fsync
        pass


class RunDir:
    """Files of one run.

    Args:
        path: The run directory (created by :meth:`init`).
    """

    CONFIG = "config.toml"
    LOG = "evaluations.jsonl"
    CHECKPOINT = "checkpoint.pkl"
    PROGRESS = "progress.csv"
    ELITES = "elites.csv"
    ARCHIVE_STEM = "archive"

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._log_fh: IO[str] | None = None
        self._progress_fh: IO[str] | None = None

    # --- paths ---------------------------------------------------------------------

    @property
    def config_path(self) -> Path:
        return self.path / self.CONFIG

    @property
    def log_path(self) -> Path:
        return self.path / self.LOG

    @property
    def checkpoint_path(self) -> Path:
        return self.path / self.CHECKPOINT

    @property
    def progress_path(self) -> Path:
        return self.path / self.PROGRESS

    @property
    def elites_path(self) -> Path:
        return self.path / self.ELITES

    @property
    def archive_path(self) -> Path:
        return self.path / f"{self.ARCHIVE_STEM}.pkl"

    def has_run(self) -> bool:
        """Whether a run was started here (config, log or checkpoint present)."""
        return any(p.exists() for p in (self.config_path, self.log_path, self.checkpoint_path))

    # --- config --------------------------------------------------------------------

    def init(self, config: RunConfig) -> None:
        """Create the directory and write ``config.toml``.

        Raises:
            FileExistsError: A run already exists here (use resume).
        """
        if self.has_run():
            raise FileExistsError(
                f"{self.path}: a run already exists here (resume it, or choose a new directory)"
            )
        self.path.mkdir(parents=True, exist_ok=True)
        _fsync_write(self.config_path, config.to_toml().encode())

    def load_config(self) -> RunConfig:
        """Read ``config.toml`` (raises ConfigError / FileNotFoundError)."""
        return load_config(self.config_path)

    # --- evaluation log ------------------------------------------------------------

    def append_evaluation(self, record: EvaluationRecord) -> None:
        """Append one record's line, flushed and fsynced before returning."""
        if self._log_fh is None:
            self._log_fh = open(self.log_path, "a", encoding="utf-8")
        write_line(self._log_fh, record)

    def read_evaluations(self, *, repair: bool = False) -> list[EvaluationRecord]:
        """All complete records of the log, in order (see :func:`read_records`; a torn last
        line is skipped, and with ``repair=True`` truncated).

        Raises:
            RecordError: A line other than the last is not a valid record.
        """
        return list(read_records(self.log_path, repair=repair))

    # --- checkpoint ----------------------------------------------------------------

    def write_checkpoint(self, state: Mapping[str, Any]) -> None:
        """Pickle ``state`` to ``checkpoint.pkl`` atomically."""
        payload = {"format": CHECKPOINT_FORMAT, **state}
        _fsync_write(self.checkpoint_path, pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))

    def read_checkpoint(self) -> dict[str, Any]:
        """Load ``checkpoint.pkl``.

        Raises:
            FileNotFoundError: No checkpoint.
            ValueError: Unknown checkpoint format.
        """
        with open(self.checkpoint_path, "rb") as fh:
            state = pickle.load(fh)
        if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(
                f"{self.checkpoint_path}: expected checkpoint format {CHECKPOINT_FORMAT}, "
                f"got {state.get('format') if isinstance(state, dict) else type(state).__name__}"
            )
        return state

    # --- progress ------------------------------------------------------------------

    def read_progress(self) -> list[dict[str, float]]:
        """Rows of ``progress.csv`` as dicts of floats (evaluations as int)."""
        if not self.progress_path.exists():
            return []
        rows = []
        with open(self.progress_path, newline="") as fh:
            for row in csv.DictReader(fh):
                try:
                    rows.append({k: (int(v) if k == "evaluations" else float(v))
                                 for k, v in row.items()})
                except (TypeError, ValueError):
                    break  # torn last row
        return rows

    def reset_progress(self, rows: Iterable[Mapping[str, float]] = ()) -> None:
        """Rewrite ``progress.csv`` with ``rows`` (atomically) and reopen for appends."""
        self._close_progress()
        lines = [",".join(PROGRESS_COLUMNS)]
        lines += [",".join(_fmt(r[c]) for c in PROGRESS_COLUMNS) for r in rows]
        _fsync_write(self.progress_path, ("\n".join(lines) + "\n").encode())

    def append_progress(self, row: Mapping[str, float]) -> None:
        """Append one progress row (buffered; made durable by :meth:`flush`)."""
        if self._progress_fh is None:
            if not self.progress_path.exists():
                self.reset_progress()
            self._progress_fh = open(self.progress_path, "a", encoding="utf-8", newline="")
        self._progress_fh.write(",".join(_fmt(row[c]) for c in PROGRESS_COLUMNS) + "\n")

    def flush(self) -> None:
        """Make buffered progress rows durable."""
        if self._progress_fh is not None:
            self._progress_fh.flush()
            os.fsync(self._progress_fh.fileno())

    # --- archive -------------------------------------------------------------------

    def save_archive(self, archive: Any, space: Any,
                     bag_paths: Mapping[int, str | None] | None = None) -> None:
        """Write ``archive.pkl``, ``archive.csv`` and ``elites.csv`` (with bag paths)."""
        save_archive(archive, self.path, stem=self.ARCHIVE_STEM)
        frame = elites_frame(archive, space)
        bag_paths = bag_paths or {}
        frame["bag_path"] = [bag_paths.get(int(i)) or "" for i in frame["eval_id"]]
        tmp = self.elites_path.with_name(self.ELITES + ".tmp")
        frame.to_csv(tmp, index=False)
        os.replace(tmp, self.elites_path)

    # --- lifecycle -----------------------------------------------------------------

    def _close_progress(self) -> None:
        if self._progress_fh is not None:
            self._progress_fh.flush()
            os.fsync(self._progress_fh.fileno())
            self._progress_fh.close()
            self._progress_fh = None

    def close(self) -> None:
        """Flush and close open files."""
        self._close_progress()
        if self._log_fh is not None:
            self._log_fh.close()
            self._log_fh = None

    def __enter__(self) -> RunDir:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _fmt(value: float) -> str:
    if isinstance(value, int):
        return str(value)
    return repr(float(value))
