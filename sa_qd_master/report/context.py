"""The state the report's sections share: the runs by cell, the document, report.json's data."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from sa_qd_master.report.discovery import Run
from sa_qd_master.report.document import Doc
from sa_qd_master.report.resimulation import Replayer
from sa_qd_master.runs.experiments import TABLE1_ALGORITHMS, TABLE1_SPACES

__all__ = ["ReportContext"]


def _ordered_labels(labels: Iterable[str]) -> list[str]:
    labels = set(labels)
    return [lab for lab in TABLE1_SPACES if lab in labels] + sorted(labels - set(TABLE1_SPACES))


def _ordered_rows(keys: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    keys = set(keys)
    rank = {a: i for i, a in enumerate(TABLE1_ALGORITHMS)}
    return sorted(keys, key=lambda k: (rank.get(k[0], 99), k[0], k[1] != "ho", k[1]))


class ReportContext:
    """Runs (all, finished, main experiment, obstacle study), the main experiment's cells
    ``(space label, algorithm, policy) -> runs`` by trial, each finished run's metrics by
    path, and the outputs: ``doc`` (report.md), ``data`` (report.json), ``fig_dir``."""

    def __init__(self, runs: list[Run], notes: list[str], out: Path, *, replays: bool, classify_max: int) -> None:
        self.all_runs = runs
        self.notes = notes
        self.out = out
        self.fig_dir = out / "figures"
        self.fig_dir.mkdir(parents=True, exist_ok=True)
        self.do_replays = replays
        self.classify_max = int(classify_max)
        self.explore = False  # write the archive explorer pages (sections_explore)
        self.doc = Doc()
        self.data: dict[str, Any] = {}
        self.replayer = Replayer()
        self.runs = [r for r in runs if r.finished]
        self.table_runs = [r for r in self.runs if r.config.space != "obstacle"]
        self.obstacle_runs = [r for r in self.runs if r.config.space == "obstacle"]
        self.cells: dict[tuple[str, str, str], list[Run]] = {}
        for r in sorted(self.table_runs, key=lambda r: (r.trial, str(r.path))):
            self.cells.setdefault(r.key, []).append(r)
        self.labels = _ordered_labels(k[0] for k in self.cells)
        self.rows = _ordered_rows((k[1], k[2]) for k in self.cells)
        self.metrics: dict[str, dict[str, float]] = {str(r.path): r.metrics() for r in self.runs}

    def fig(self, name: str) -> tuple[Path, str]:
        """(path to write, path relative to report.md) of the figure ``name``."""
        return self.fig_dir / name, f"figures/{name}"

    def first(self, label: str, alg: str, policy: str = "ho") -> Run | None:
        """The run with the lowest trial number of a cell, or None."""
        rs = self.cells.get((label, alg, policy))
        return rs[0] if rs else None
