"""Run discovery: the run directories under the given paths and their lazily loaded contents.

A run's ``evaluations.jsonl`` is read with :func:`sa_qd_master.runs.evaluation_record.read_records`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sa_qd_master.report.paper import alg_title, row_title
from sa_qd_master.runs.config import ConfigError, RunConfig
from sa_qd_master.runs.evaluation_record import EvaluationRecord, read_records
from sa_qd_master.runs.experiments import TrialStatus, space_label, trial_status
from sa_qd_master.runs.run_dir import RunDir
from sa_qd_master.runs.summary import is_summary, read_summary

__all__ = ["Run", "discover", "time_limit"]


@dataclass
class Run:
    """A run directory and lazily loaded contents."""

    path: Path
    config: RunConfig
    trial: int
    status: TrialStatus
    _archive: Any = field(default=None, repr=False)
    _records: dict[int, EvaluationRecord] | None = field(default=None, repr=False)
    _space: Any = field(default=None, repr=False)

    @property
    def label(self) -> str:
        return space_label(self.config.space, int(self.config.goals or 0))

    @property
    def finished(self) -> bool:
        return self.status.state == "done"

    @property
    def key(self) -> tuple[str, str, str]:
        """(space label, algorithm, policy): the cell of the run."""
        return self.label, self.config.algorithm, self.config.policy

    @property
    def name(self) -> str:
        c = self.config
        alg = f"{alg_title(c.algorithm)} [{c.policy}]" if c.space == "obstacle" else row_title(c.algorithm, c.policy)
        return f"{self.label} {alg} trial-{self.trial}"

    @property
    def space(self) -> Any:
        if self._space is None:
            self._space = self.config.make_space()
        return self._space

    @property
    def archive(self) -> Any:
        if self._archive is None:  # data only: archive.npz, or the log replayed; never a pickle
            from sa_qd_master.runs.experiments import load_run_archive

            self._archive = load_run_archive(RunDir(self.path), self.config)
        return self._archive

    @property
    def is_summary(self) -> bool:
        """A committed summary of a finished trial (no log; :mod:`sa_qd_master.runs.summary`)."""
        return is_summary(self.path)

    def records(self) -> dict[int, EvaluationRecord]:
        """Log records of the archive's elites by evaluation id (for a summary, rebuilt from
        its elites: scenario from the parameters, the measures that need no episode)."""
        if self._records is None:
            if self.is_summary:
                self._records = _summary_records(self)
            else:
                elite_ids = set(self.archive.data("eval_id").astype(int).tolist())
                self._records = {r.id: r for r in read_records(RunDir(self.path).log_path) if r.id in elite_ids}
        return self._records

    def cell_counts(self) -> np.ndarray:
        """(cells,) evaluations per archive cell (flat grid index), from the log or the summary."""
        if self.is_summary:
            return np.asarray(read_summary(self.path)["cell_counts"], dtype=np.int64)
        from sa_qd_master.search.archive import make_archive

        counts = np.zeros(self.space.cells, dtype=np.int64)
        m = self.all_measures()
        if len(m):
            np.add.at(counts, make_archive(self.space, seed=0).index_of(m), 1)
        return counts

    def all_measures(self) -> np.ndarray:
        """(evaluations, measure dims) measures of every logged evaluation, in log order."""
        names = self.space.measure_names
        rows = [[r.measures[n] for n in names] for r in read_records(RunDir(self.path).log_path)]
        return np.array(rows, dtype=float).reshape(len(rows), len(names))

    def metrics(self) -> dict[str, float]:
        """Coverage [0, 1], QD-score [s], elites, mean elite time [s], timeout share, evaluations."""
        from sa_qd_master.search.archive import coverage, qd_score

        a = self.archive
        obj = a.data("objective")
        limit = time_limit(self.config)
        return {"coverage": coverage(a), "qd_score": qd_score(a), "num_elites": float(len(a)),
                "mean_elite_time": float(np.mean(obj)) if len(obj) else float("nan"),
                "timeout_share": float(np.mean(obj >= limit - 1e-9)) if len(obj) else float("nan"),
                "evaluations": float(self.status.recorded)}

    def progress(self) -> pd.DataFrame:
        path = RunDir(self.path).progress_path
        if not path.exists():
            return pd.DataFrame(columns=["evaluations", "coverage", "qd_score"])
        return pd.read_csv(path).dropna()

    def elites(self) -> pd.DataFrame:
        """One row per elite: eval_id, objective, measures by name, cell grid index."""
        a = self.archive
        data = a.data()
        frame = pd.DataFrame({"eval_id": data["eval_id"].astype(np.int64), "objective": data["objective"]})
        for i, name in enumerate(self.space.measure_names):
            frame[name] = data["measures"][:, i]
        return frame.sort_values("eval_id", kind="stable").reset_index(drop=True)

    def measure_of(self, eval_id: int, name: str) -> float:
        rec = self.records()[int(eval_id)]
        if name in rec.measures:
            return rec.measures[name]
        return rec.other_measures.get(name, float("nan"))


def _summary_records(run: Run) -> dict[int, EvaluationRecord]:
    from sa_qd_assist.core import measures as measures_mod

    space, el = run.space, pd.read_csv(RunDir(run.path).elites_path)
    names = list(space.encoding.names)
    out: dict[int, EvaluationRecord] = {}
    for row in el.to_dict("records"):
        params = tuple(float(row[n]) for n in names)
        sc = space.to_scenario(np.asarray(params))
        other = {"human_variation": measures_mod.human_variation(sc)}
        if sc.n_goals >= 2:
            other["goal_distance"] = measures_mod.goal_distance(sc)
        if sc.obstacle is not None:
            other["objects_x_distance"] = measures_mod.objects_lateral_distance(sc)
        axes = {n: float(row[n]) for n in space.measure_names}
        eid = int(row["eval_id"])
        out[eid] = EvaluationRecord(id=eid, run_id="", issued_before_tell=0, params=params, scenario=sc.to_dict(),
                                    assessment=float(row["objective"]), measures=axes,
                                    other_measures={k: v for k, v in other.items() if k not in axes})
    return out


def time_limit(config: RunConfig) -> float:
    """The episode time limit of the config's space [s] (a study's own)."""
    from sa_qd_worker.sim.episode import TIME_LIMIT_OBSTACLE_S, TIME_LIMIT_S

    if config.study_spec is not None:
        return float(config.study_spec.time_limit_s)
    return TIME_LIMIT_OBSTACLE_S if config.space == "obstacle" else TIME_LIMIT_S


def _trial_number(path: Path, config: RunConfig) -> int:
    m = re.fullmatch(r"trial-(\d+)", path.name)
    return int(m.group(1)) if m else int(config.seed)


def discover(dirs: Iterable[str | Path]) -> tuple[list[Run], list[str]]:
    """Every run directory under ``dirs`` (a dir itself, or any below holding config.toml).

    Returns:
        (runs sorted by path, notes about skipped or duplicate directories).
    """
    notes: list[str] = []
    paths: list[Path] = []
    for d in dirs:
        d = Path(d)
        if not d.exists():
            notes.append(f"`{d}` does not exist")
            continue
        found = [d] if (d / RunDir.CONFIG).is_file() else sorted(p.parent for p in d.rglob(RunDir.CONFIG))
        if not found:
            notes.append(f"`{d}` holds no run directory")
        paths += found
    runs: list[Run] = []
    seen: dict[str, Path] = {}
    for p in sorted(dict.fromkeys(x.resolve() for x in paths)):
        try:
            cfg = RunDir(p).load_config()
        except (ConfigError, OSError) as exc:
            notes.append(f"`{p}`: unreadable config.toml ({exc})")
            continue
        ident = json.dumps({k: v for k, v in cfg.to_dict().items() if k not in ("dispatch", "checkpoint_every")},
                           sort_keys=True)
        if ident in seen:
            notes.append(f"`{p}` has the same configuration as `{seen[ident]}`: counted once")
            continue
        seen[ident] = p
        runs.append(Run(p, cfg, _trial_number(p, cfg), trial_status(p)))
    return runs, notes
