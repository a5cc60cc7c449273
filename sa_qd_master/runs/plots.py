"""Archive heatmaps and QD-score curves (matplotlib, Agg canvas; no pyplot state).

- :func:`plot_archive_heatmap`: a cell grid (``pcolormesh`` over the archive's
  boundaries, as pyribs' ``grid_archive_heatmap`` draws it; ``ribs.visualize`` itself
  cannot be imported here because it needs seaborn) coloured by the elites' time to
  completion [s]; for the 3-D obstacle space one panel per collision value (as in the
  paper's obstacle figure).
- :func:`plot_qd_curves`: QD-score against evaluations from one or more
  ``progress.csv`` files.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from ribs.archives import GridArchive

from sa_qd_master.search.spaces import BehaviourSpace

__all__ = ["plot_archive_heatmap", "plot_qd_curves", "plot_run"]

_UNITS = {
    "goal_distance": "m",
    "human_variation": "m",
    "objects_x_distance": "m",
    "rationality": "beta",
}
_CMAP = "RdYlBu_r"  # high time to completion (a failure of the assistance) in red


def _label(name: str) -> str:
    unit = _UNITS.get(name)
    return f"{name} [{unit}]" if unit else name


def _grid_values(archive: GridArchive, axis_value: int | None) -> np.ndarray:
    """(dims[0], dims[1]) objectives [s] of the elites, NaN for empty cells; for a 3-D
    archive only the elites whose third grid index is ``axis_value``."""
    values = np.full(tuple(int(d) for d in archive.dims[:2]), np.nan)
    data = archive.data(["index", "objective"])
    if len(data["index"]):
        grid = archive.int_to_grid_index(data["index"])
        keep = np.ones(len(grid), bool) if axis_value is None else grid[:, 2] == axis_value
        values[grid[keep, 0], grid[keep, 1]] = data["objective"][keep]
    return values


def plot_archive_heatmap(archive: GridArchive, space: BehaviourSpace, path: str | Path, *,
                         vmin: float | None = 0.0, vmax: float | None = None,
                         title: str | None = None) -> Path:
    """Write a PNG heatmap of ``archive`` (2-D, or 3-D with a 2-bin third axis).

    Args:
        archive: Archive over ``space``'s axes; objective = time to completion [s].
        space: Its behaviour space (axis names).
        path: Output PNG.
        vmin, vmax: Colour range [s]; vmax None = the largest objective.
        title: Figure title.

    Raises:
        ValueError: The archive is neither 2-D nor 3-D.
    """
    path = Path(path)
    names = space.measure_names
    objectives = archive.data("objective")
    if vmax is None:
        vmax = float(objectives.max()) if len(objectives) else 1.0
    if vmin is not None and vmax <= vmin:
        vmax = vmin + 1.0
    if archive.measure_dim == 2:
        panels: list[int | None] = [None]
    elif archive.measure_dim == 3:
        panels = list(range(int(archive.dims[2])))
    else:
        raise ValueError(f"archive: expected 2 or 3 measure dims, got {archive.measure_dim}")
    fig = Figure(figsize=(6.0 * len(panels), 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    bx, by = archive.boundaries[0], archive.boundaries[1]
    for k, value in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        mesh = ax.pcolormesh(bx, by, np.ma.masked_invalid(_grid_values(archive, value).T),
                             cmap=_CMAP, vmin=vmin, vmax=vmax)
        ax.set_xlim(bx[0], bx[-1])
        ax.set_ylim(by[0], by[-1])
        fig.colorbar(mesh, ax=ax, label="time to completion [s]")
        ax.set_xlabel(_label(names[0]))
        ax.set_ylabel(_label(names[1]))
        if value is not None:
            if int(archive.dims[2]) == 2:
                ax.set_title(f"{names[2]} = {'True' if value else 'False'}")
            else:
                edges = archive.boundaries[2]
                ax.set_title(f"{names[2]} in [{edges[value]:g}, {edges[value + 1]:g}]")
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=120)
    return path


def _read_progress(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    xs, ys = [], []
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            try:
                xs.append(int(row["evaluations"]))
                ys.append(float(row["qd_score"]))
            except (KeyError, TypeError, ValueError):
                break
    return np.array(xs), np.array(ys)


def plot_qd_curves(progress: Mapping[str, str | Path] | str | Path, path: str | Path, *,
                   title: str | None = None) -> Path:
    """Write a PNG of QD-score vs evaluations.

    Args:
        progress: A ``progress.csv`` path, or ``{label: progress.csv path}``.
        path: Output PNG.
        title: Axes title.
    """
    path = Path(path)
    series = progress if isinstance(progress, Mapping) else {"": progress}
    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for label, csv_path in series.items():
        x, y = _read_progress(csv_path)
        ax.plot(x, y, label=label or None)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("QD-score [s]")
    ax.grid(True, alpha=0.3)
    if any(series):
        ax.legend()
    if title:
        ax.set_title(title)
    fig.savefig(path, dpi=120)
    return path


def plot_run(run_dir: str | Path, *, archive: GridArchive, space: BehaviourSpace) -> list[Path]:
    """Write ``heatmap.png`` and ``qd_score.png`` into ``run_dir``."""
    run_dir = Path(run_dir)
    out = [plot_archive_heatmap(archive, space, run_dir / "heatmap.png", title=space.name)]
    progress = run_dir / "progress.csv"
    if progress.exists():
        out.append(plot_qd_curves(progress, run_dir / "qd_score.png", title=space.name))
    return out
