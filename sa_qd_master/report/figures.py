"""The report's matplotlib figures (Agg canvas, no pyplot state), saved as PNG at 100 dpi."""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sa_qd_master.report.discovery import Run
from sa_qd_master.report.paper import SPACE_TITLES, alg_title, row_title
from sa_qd_master.report.statistics import cell_counts

if TYPE_CHECKING:
    from sa_qd_master.report.resimulation import Replay

__all__ = ["ALG_COLOURS", "plot_against_lab", "plot_distortion", "plot_progress", "plot_replay"]


def _figure(w: float, h: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _curves(runs: Sequence[Run], column: str) -> tuple[np.ndarray, np.ndarray]:
    """(evaluations (N,), values (trials, N)) aligned on the evaluation count, NaN-padded."""
    frames = [r.progress() for r in runs]
    n = max((int(f["evaluations"].max()) for f in frames if len(f)), default=0)
    x = np.arange(1, n + 1)
    ys = np.full((len(frames), n), np.nan)
    for i, f in enumerate(frames):
        if len(f):
            e = f["evaluations"].to_numpy(int)
            ys[i, e - 1] = f[column].to_numpy(float)
    return x, ys


#: One colour per algorithm in every figure.
ALG_COLOURS = {"map-elites": "tab:red", "cma-es": "tab:blue", "random": "tab:gray", "cma-me": "tab:orange",
               "cma-mae": "tab:purple", "cma-mae-lab": "tab:pink", "surrogate": "tab:green"}


def _plot_groups(ax: Any, groups: Mapping[tuple[str, str], Sequence[Run]], column: str, scale: float) -> None:
    """Per (algorithm, policy): the mean of ``column`` x ``scale`` over its runs' progress,
    and the min-max band."""
    for (alg, policy), runs in groups.items():
        x, ys = _curves(runs, column)
        if not len(x):
            continue
        ys = ys * scale
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mean, lo, hi = np.nanmean(ys, 0), np.nanmin(ys, 0), np.nanmax(ys, 0)
        c = ALG_COLOURS.get(alg)
        ax.plot(x, mean, color=c, lw=1.4, label=f"{row_title(alg, policy)} (n={len(runs)})")
        ax.fill_between(x, lo, hi, color=c, alpha=0.2, lw=0)


def plot_progress(groups: Mapping[str, Mapping[tuple[str, str], Sequence[Run]]], path: Path) -> Path:
    """QD-score (top) and coverage (bottom) over evaluations, one column per space; per
    algorithm the mean over trials and the min-max band."""
    labels = list(groups)
    fig = _figure(4.8 * len(labels), 7.2)
    for j, label in enumerate(labels):
        for i, (column, ylabel, scale) in enumerate((("qd_score", "QD-score [s]", 1.0),
                                                     ("coverage", "coverage [%]", 100.0))):
            ax = fig.add_subplot(2, len(labels), i * len(labels) + j + 1)
            _plot_groups(ax, groups[label], column, scale)
            ax.set_xlabel("evaluations")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(SPACE_TITLES.get(label, label), fontsize=10)
                ax.legend(fontsize=7)
    fig.savefig(path, dpi=100)
    return path


def plot_distortion(runs: Sequence[Run], path: Path) -> Path:
    """Evaluations per cell (log colour), one panel per run (2-D spaces)."""
    from matplotlib.colors import LogNorm

    fig = _figure(5.6 * len(runs), 4.6)
    for k, run in enumerate(runs):
        counts = cell_counts(run).astype(float)
        ax = fig.add_subplot(1, len(runs), k + 1)
        b = run.archive.boundaries
        vmax = max(1.0, float(counts.max()))
        mesh = ax.pcolormesh(b[0], b[1], np.ma.masked_less(counts.T, 1), cmap="viridis",
                             norm=LogNorm(vmin=1, vmax=max(vmax, 1.0001)))
        fig.colorbar(mesh, ax=ax, label="evaluations in the cell")
        names = run.space.measure_names
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.set_xlim(b[0][0], b[0][-1])
        ax.set_ylim(b[1][0], b[1][-1])
        ax.set_title(f"{alg_title(run.config.algorithm)}, trial-{run.trial}: {int(counts.sum())} evaluations",
                     fontsize=9)
    fig.savefig(path, dpi=100)
    return path


def plot_replay(rep: Replay, path: Path, title: str) -> Path:
    """A re-run episode drawn by :func:`sa_qd_worker.sim.scenario_plot.plot_episode`."""
    from sa_qd_worker.sim.scenario_plot import plot_episode

    result = {**rep.result.to_dict(), "policy": rep.policy}
    return plot_episode(rep.scenario, rep.result.trace, result, path, title=title)


def plot_against_lab(groups: Mapping[tuple[str, str], Sequence[Run]],
                     lab: Mapping[str, tuple[int, Mapping[int, tuple[float, float]]]], path: Path,
                     *, title: str, ceiling: float | None = None) -> Path:
    """Coverage and QD-score over real evaluations (mean over trials, min-max band) for one
    space, with the lab's published means at their checkpoints as markers; ``ceiling`` is
    the reachable share of the cells (a dashed line on the coverage panel)."""
    fig = _figure(11.0, 4.4)
    markers = "osD^v<>"
    for i, (column, ylabel, scale, k) in enumerate((("coverage", "coverage [%]", 100.0, 0),
                                                    ("qd_score", "QD-score [s]", 1.0, 1))):
        ax = fig.add_subplot(1, 2, i + 1)
        _plot_groups(ax, groups, column, scale)
        for j, (name, (n_runs, points)) in enumerate(lab.items()):
            xs = sorted(points)
            ax.plot(xs, [points[e][k] for e in xs], ls=":", marker=markers[j % len(markers)], color="black",
                    alpha=0.35 + 0.1 * j, ms=5, lw=0.8, label=f"lab: {name} (n={n_runs})")
        if column == "coverage" and ceiling is not None:
            ax.axhline(100.0 * ceiling, color="black", ls="--", lw=0.8, label="reachable cells")
        ax.set_xlabel("real evaluations")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if i == 0:
            ax.legend(fontsize=6.5, loc="lower right")
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=100)
    return path
