"""The run directory: configuration, evaluation log, archive, progress, checkpoint.

Layout::

    config.toml         the run's RunConfig (written once, read on --resume)
    evaluations.jsonl   append-only, one JSON object per recorded evaluation, in the
                        order results were told to the search; each line flushed and
                        fsynced before the search sees the result
    checkpoint.json     {"format", "run_id", "n_recorded", "attempts", "elapsed_s", "saved_at"},
                        JSON, written atomically (tmp file + fsync + os.replace); the
                        search itself is rebuilt on resume by replaying the log
    progress.csv        evaluations, coverage, qd_score, num_elites, elapsed_s
    archive.npz         the archive's elites as arrays (np.load(allow_pickle=False))
    archive.csv         archive.data(return_type="pandas") with pyribs' column names
    elites.csv          index, eval_id, objective, <measures>, <params>, bag_path, outcome
    .run.lock           flock held by the one process writing here (its host and pid inside)

Nothing in a run directory is unpickled (it may come from elsewhere): an older version's
``checkpoint.pkl`` / ``archive.pkl`` is ignored, the run rebuilt from the log.

Log lines: :class:`~sa_qd_master.runs.evaluation_record.EvaluationRecord` (its module is the one
reader and writer of ``evaluations.jsonl``).
"""

from __future__ import annotations

import contextlib
import csv
import errno
import fcntl
import json
import logging
import os
import socket
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

from sa_qd_master.runs.config import RunConfig, load_config
from sa_qd_master.runs.evaluation_record import EvaluationRecord, read_records, write_line
from sa_qd_master.search.archive import elites_frame, save_archive

__all__ = ["CHECKPOINT_FORMAT", "PROGRESS_COLUMNS", "RunDir", "RunDirLockedError", "RunDirWriteError"]

_LOG = logging.getLogger(__name__)

#: 1: pickled search (never read any more); 2: JSON, the search replayed from the log.
CHECKPOINT_FORMAT = 2
#: Largest checkpoint.json read (attempts of in-flight ids only: a few kB).
MAX_CHECKPOINT_BYTES = 1 << 20


class RunDirLockedError(RuntimeError):
    """Another process writes this run directory (the message names it)."""


class RunDirWriteError(OSError):
    """A write to the run directory failed (disk full, ...); the message says what is kept."""


#: Locks this process holds: resolved run dir -> [fd, depth] (re-entrant within a process).
_HELD: dict[str, list[int]] = {}
PROGRESS_COLUMNS = ("evaluations", "coverage", "qd_score", "num_elites", "elapsed_s")


def _fsync_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise RunDirWriteError(exc.errno, f"cannot write {path}: {exc.strerror or exc}"
                               f"{_free_space_hint(exc)}") from None
    try:  # make the rename durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:  # pragma: no cover - platform without directory fsync
        pass


def _free_space_hint(exc: OSError) -> str:
    return " (free some space, then resume)" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else ""


class RunDir:
    """Files of one run.

    Args:
        path: The run directory (created by :meth:`init`).
    """

    CONFIG = "config.toml"
    STUDY = "study.toml"
    LOG = "evaluations.jsonl"
    CHECKPOINT = "checkpoint.json"
    LEGACY_PICKLES = ("checkpoint.pkl", "archive.pkl")
    LOCK = ".run.lock"
    PROGRESS = "progress.csv"
    ELITES = "elites.csv"
    ARCHIVE_STEM = "archive"

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._log_fh: IO[str] | None = None
        self._progress_fh: IO[str] | None = None
        self._outcomes: dict[int, str] | None = None  # eval id -> outcome class (elites.csv)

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
        return self.path / f"{self.ARCHIVE_STEM}.npz"

    @property
    def legacy_pickles(self) -> list[Path]:
        """An older version's pickles present here (never read)."""
        return [self.path / n for n in self.LEGACY_PICKLES if (self.path / n).exists()]

    def has_run(self) -> bool:
        """Whether a run was started here (config, log or checkpoint present)."""
        return any(p.exists() for p in (self.config_path, self.log_path, self.checkpoint_path,
                                        self.path / "checkpoint.pkl"))

    # --- lock ----------------------------------------------------------------------

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the directory's exclusive ``flock`` (``.run.lock``, created with the directory
        if needed) while writing; re-entrant within one process. The kernel drops it when the
        holder dies, so a stale lock file of a dead process never blocks.

        Raises:
            RunDirLockedError: another process holds it (the message names its host and pid).
        """
        key = str(self.path.resolve())
        held = _HELD.get(key)
        if held is not None:
            held[1] += 1
            try:
                yield
            finally:
                held[1] -= 1
            return
        self.path.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path / self.LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "another process"
                raise RunDirLockedError(f"{self.path}: in use by {holder} (lock {self.path / self.LOCK}); "
                                   "wait for it to end, or stop it") from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
            _HELD[key] = [fd, 1]
            try:
                yield
            finally:
                del _HELD[key]
                fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)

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
        if config.study is not None:  # the run keeps the study file it ran (config.toml names the copy)
            _fsync_write(self.path / self.STUDY, Path(config.study).read_bytes())
            _fsync_write(self.config_path, config.to_toml(study_path=self.STUDY).encode())
            return
        _fsync_write(self.config_path, config.to_toml().encode())

    def load_config(self) -> RunConfig:
        """Read ``config.toml`` (raises ConfigError / FileNotFoundError)."""
        return load_config(self.config_path)

    # --- evaluation log ------------------------------------------------------------

    def append_evaluation(self, record: EvaluationRecord) -> None:
        """Append one record's line, flushed and fsynced before returning.

        Raises:
            RunDirWriteError: the write failed (disk full, ...); the log is cut back to its
                last complete line (if that fails too, the torn line has no newline and
                every reader skips it), so the run resumes from the lines before.
        """
        if self._log_fh is None:
            self._log_fh = open(self.log_path, "a", encoding="utf-8")
        if self._outcomes is not None:
            self._outcomes[record.id] = record.outcome
        size = self._log_fh.tell()
        try:
            write_line(self._log_fh, record)
        except OSError as exc:
            fh, self._log_fh = self._log_fh, None
            with contextlib.suppress(OSError):
                fh.close()
            with contextlib.suppress(OSError):
                os.truncate(self.log_path, size)
            raise RunDirWriteError(exc.errno, f"cannot write {self.log_path} (evaluation {record.id}): "
                                   f"{exc.strerror or exc}{_free_space_hint(exc)}") from None

    def read_evaluations(self, *, repair: bool = False) -> list[EvaluationRecord]:
        """All complete records of the log, in order (see :func:`read_records`; a torn last
        line is skipped, and with ``repair=True`` truncated).

        Raises:
            RecordError: A line other than the last is not a valid record.
        """
        return list(read_records(self.log_path, repair=repair))

    # --- checkpoint ----------------------------------------------------------------

    @property
    def search_stats_path(self) -> Path:
        """``search_stats.json``: what the algorithm reports of itself (e.g. the surrogate
        search's time per round), written at the end of a run."""
        return self.path / "search_stats.json"

    def write_search_stats(self, stats: Mapping[str, Any]) -> None:
        """Write ``search_stats.json`` (JSON, atomically)."""
        _fsync_write(self.search_stats_path, (json.dumps(stats, indent=1) + "\n").encode())

    def write_checkpoint(self, state: Mapping[str, Any]) -> None:
        """Write ``state`` (JSON-ready) to ``checkpoint.json`` atomically (no temp file left)."""
        payload = {"format": CHECKPOINT_FORMAT, **state}
        _fsync_write(self.checkpoint_path, json.dumps(payload, allow_nan=False).encode())

    def read_checkpoint(self) -> dict[str, Any]:
        """Load ``checkpoint.json`` (data only; never a pickle).

        Raises:
            FileNotFoundError: No checkpoint.
            ValueError: Damaged, or another checkpoint format.
        """
        from sa_qd_assist.core.bounded_json import load_file_bounded

        state = load_file_bounded(self.checkpoint_path, what=str(self.checkpoint_path),
                                  max_bytes=MAX_CHECKPOINT_BYTES)
        if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(
                f"{self.checkpoint_path}: expected checkpoint format {CHECKPOINT_FORMAT}, "
                f"got {state.get('format') if isinstance(state, dict) else type(state).__name__}"
            )
        try:
            state["run_id"] = str(state["run_id"])
            state["n_recorded"] = int(state["n_recorded"])
            state["attempts"] = {int(k): int(v) for k, v in dict(state.get("attempts") or {}).items()}
            state["elapsed_s"] = float(state.get("elapsed_s", 0.0))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{self.checkpoint_path}: damaged ({type(exc).__name__}: {exc})") from None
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
        try:
            self._progress_fh.write(",".join(_fmt(row[c]) for c in PROGRESS_COLUMNS) + "\n")
        except OSError as exc:
            self._drop_progress()
            raise RunDirWriteError(exc.errno, f"cannot write {self.progress_path}: {exc.strerror or exc}"
                                   f"{_free_space_hint(exc)}") from None

    def flush(self) -> None:
        """Make buffered progress rows durable."""
        if self._progress_fh is not None:
            try:
                self._progress_fh.flush()
                os.fsync(self._progress_fh.fileno())
            except OSError as exc:
                self._drop_progress()
                raise RunDirWriteError(exc.errno, f"cannot write {self.progress_path}: {exc.strerror or exc}"
                                       f"{_free_space_hint(exc)}") from None

    def _drop_progress(self) -> None:
        """Forget a progress file that failed a write (resume rewrites progress.csv; a torn
        last row is skipped by :meth:`read_progress`)."""
        fh, self._progress_fh = self._progress_fh, None
        if fh is not None:
            with contextlib.suppress(OSError):
                fh.close()

    # --- archive -------------------------------------------------------------------

    def save_archive(self, archive: Any, space: Any,
                     bag_paths: Mapping[int, str | None] | None = None) -> None:
        """Write ``archive.npz``, ``archive.csv`` and ``elites.csv`` (with bag paths)."""
        frame = elites_frame(archive, space)
        bag_paths = bag_paths or {}
        frame["bag_path"] = [bag_paths.get(int(i)) or "" for i in frame["eval_id"]]
        if self._outcomes is None:  # once per process: the log's, then kept by append_evaluation
            self._outcomes = {r.id: r.outcome for r in read_records(self.log_path)}
        frame["outcome"] = [self._outcomes.get(int(i), "") for i in frame["eval_id"]]
        tmp = self.elites_path.with_name(self.ELITES + ".tmp")
        try:
            frame.to_csv(tmp, index=False)
            os.replace(tmp, self.elites_path)
            save_archive(archive, self.path, stem=self.ARCHIVE_STEM)  # last: its mtime marks the end
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise RunDirWriteError(exc.errno, f"cannot write the archive in {self.path}: "
                                   f"{exc.strerror or exc}{_free_space_hint(exc)}") from None

    # --- lifecycle -----------------------------------------------------------------

    def _close_progress(self) -> None:
        if self._progress_fh is not None:
            self._progress_fh.flush()
            os.fsync(self._progress_fh.fileno())
            self._progress_fh.close()
            self._progress_fh = None

    def close(self) -> None:
        """Flush and close open files."""
        try:
            self._close_progress()
        except OSError:
            self._drop_progress()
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
