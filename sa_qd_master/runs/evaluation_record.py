"""The evaluation record: one line of a run's ``evaluations.jsonl``, typed, with its one
writer and its one reader.

Every consumer (the search loop writing, resume, experiments counting trials, the report)
goes through :class:`EvaluationRecord`, :func:`write_line` and :func:`read_records`; nothing
else parses the log. Lines are compact JSON objects with the fields below in this order.
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import IO, Any

__all__ = ["EvaluationRecord", "RecordError", "Timings", "read_ids", "read_records", "write_line"]

_LOG = logging.getLogger(__name__)


class RecordError(ValueError):
    """A log line that is not a valid evaluation record (the message names the line)."""


@dataclass(frozen=True)
class Timings:
    """Wall-clock timings of one evaluation.

    Attributes:
        wall_time_s: Duration on the worker [s].
        latency_s: From submission to recording on the master [s].
        submitted_at, recorded_at: Unix times [s].
    """

    wall_time_s: float
    latency_s: float
    submitted_at: float
    recorded_at: float


@dataclass(frozen=True)
class EvaluationRecord:
    """One recorded evaluation.

    Attributes:
        id: Evaluation id (unique in the run).
        run_id: The run it belongs to.
        issued_before_tell: Ids issued when the result was told (lets resume replay asks).
        params: (dim,) search parameters.
        scenario: The scenario as ``Scenario.to_dict()``.
        assessment: Time to completion [s] (the objective).
        measures: ``{name: value}`` of the space's axes, clipped into the run's ranges.
        other_measures: Further measures the worker reported, clipped into their default ranges.
        clipped: Names of the measures that were clipped.
        reached, collided: Outcome flags.
        worker: Id of the worker that answered.
        bag_path: The evaluation's bag, or None.
        attempts: Dispatches it took (1 = first try).
        timings: :class:`Timings`.
        outcome: The outcome class: ``reached``, ``collision``, ``timeout``,
            ``timeout-wrong-goal``, ``timeout-stall``, ``timeout-deadlock`` (``EpisodeResult.outcome``;
            "" in logs written before it was recorded).
        stepping: The worker's stepping record over ROS (ticks, commands,
            ticks_without_command, late_commands, largest_gap, extra_commands, publishers,
            last_command_tick; docs/topics.md); empty in-process.
    """

    id: int
    run_id: str
    issued_before_tell: int
    params: tuple[float, ...]
    scenario: Mapping[str, Any]
    assessment: float
    measures: Mapping[str, float]
    other_measures: Mapping[str, float] = field(default_factory=dict)
    clipped: tuple[str, ...] = ()
    reached: bool = False
    collided: bool = False
    worker: str = ""
    bag_path: str | None = None
    attempts: int = 1
    timings: Timings = field(default_factory=lambda: Timings(0.0, 0.0, 0.0, 0.0))
    outcome: str = ""
    stepping: Mapping[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of the log line (field order as declared)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["params"] = list(self.params)
        out["scenario"] = dict(self.scenario)
        out["measures"] = dict(self.measures)
        out["other_measures"] = dict(self.other_measures)
        out["clipped"] = list(self.clipped)
        out["timings"] = {f.name: getattr(self.timings, f.name) for f in fields(Timings)}
        out["stepping"] = dict(self.stepping)
        return out

    def to_line(self) -> str:
        """The log line, newline included."""
        return json.dumps(self.to_dict(), separators=(",", ":"), allow_nan=False) + "\n"

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> EvaluationRecord:
        """Parse and check one decoded log line.

        Raises:
            RecordError: A missing field or a value of the wrong type.
        """
        try:
            t = d.get("timings") or {}
            rec = cls(
                id=_int(d["id"]), run_id=str(d["run_id"]), issued_before_tell=_int(d["issued_before_tell"]),
                params=tuple(_num(v) for v in d["params"]), scenario=dict(d["scenario"]),
                assessment=_num(d["assessment"]),
                measures={str(k): _num(v) for k, v in dict(d["measures"]).items()},
                other_measures={str(k): _num(v) for k, v in dict(d.get("other_measures") or {}).items()},
                clipped=tuple(str(c) for c in d.get("clipped") or ()),
                reached=bool(d.get("reached", False)), collided=bool(d.get("collided", False)),
                worker=str(d.get("worker", "")),
                bag_path=None if d.get("bag_path") is None else str(d["bag_path"]),
                attempts=_int(d.get("attempts", 1)),
                timings=Timings(*(float(t.get(f.name, 0.0)) for f in fields(Timings))),
                outcome=str(d.get("outcome", "")),
                stepping={str(k): _int(v) for k, v in dict(d.get("stepping") or {}).items()},
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise RecordError(f"not an evaluation record ({type(exc).__name__}: {exc})") from None
        return rec


def _int(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise TypeError(f"expected an integer, got {v!r}")
    return v


def _num(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise TypeError(f"expected a finite number, got {v!r}")
    return float(v)


def write_line(fh: IO[str], record: EvaluationRecord) -> None:
    """Append ``record`` to an open log, flushed and fsynced before returning."""
    fh.write(record.to_line())
    fh.flush()
    os.fsync(fh.fileno())


def read_records(path: str | Path, *, repair: bool = False) -> Iterator[EvaluationRecord]:
    """The records of a log, streamed in order; none when the file does not exist.

    A torn last line (a crash mid-write: no newline) is skipped with a warning; with
    ``repair=True`` the file is truncated to the last complete line so later appends
    stay well-formed.

    Raises:
        RecordError: A complete line that is not valid JSON or not a record (names the line).
    """
    path = Path(path)
    if not path.exists():
        return
    good = 0
    with open(path, "rb") as fh:
        for i, raw in enumerate(fh, start=1):
            if not raw.endswith(b"\n"):
                _LOG.warning("%s: ignoring torn last line (%d bytes, no newline)", path, len(raw))
                if repair:
                    with open(path, "r+b") as out:
                        out.truncate(good)
                        out.flush()
                        os.fsync(out.fileno())
                return
            good += len(raw)
            if not raw.strip():
                continue
            try:
                decoded = json.loads(raw)
            except ValueError as exc:
                raise RecordError(f"{path}: line {i} is not valid JSON: {exc}") from None
            if not isinstance(decoded, dict):
                raise RecordError(f"{path}: line {i} is not a JSON object")
            try:
                yield EvaluationRecord.from_dict(decoded)
            except RecordError as exc:
                raise RecordError(f"{path}: line {i}: {exc}") from None


def read_ids(path: str | Path) -> set[int]:
    """Distinct evaluation ids of the complete lines of a log."""
    return {r.id for r in read_records(path)}
