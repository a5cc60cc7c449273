"""The paper's scenario figure: top view of goals, waypoints and end-effector path, and the
assistance belief over time."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import Scenario


def plot_episode(scenario: Scenario, trace: dict[str, Any], result: dict[str, Any],
                 out_path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Draw the episode to a PNG at ``out_path`` (written atomically).

    Args:
        scenario: the scenario (paper frame).
        trace: per-tick trace from :func:`sa_qd_worker.sim.episode.run_episode` (``ee_pos``
            (T,3) base frame [m], ``belief`` (T,n), ``t`` (T,), ``waypoints`` (7,3)).
        result: the result dict (assessment, outcome, ...), shown in the title.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.6), gridspec_kw={"width_ratios": [1.1, 1]})
    colours = ["tab:green", "tab:orange", "tab:purple"]
    ee = frame.base_to_paper(np.asarray(trace["ee_pos"] + trace.get("final_ee_pos", []), dtype=float))
    ax.add_patch(plt.Rectangle((0, 0), 0.25, 0.2, fill=False, ls=":", color="grey", label="goal region"))
    for i, (gx, gy) in enumerate(scenario.goals):
        human = i == scenario.human_goal
        ax.add_patch(plt.Circle((gx, gy), frame.BOTTLE_RADIUS, color=colours[i % 3],
                                alpha=0.9 if human else 0.45))
        ax.annotate(f"g{i}{' (human)' if human else ''}", (gx, gy + 0.035), ha="center", fontsize=8)
    if scenario.obstacle is not None:
        ob = scenario.obstacle
        ax.add_patch(plt.Circle((ob.x, ob.y), ob.radius, color="tab:red", alpha=0.35, label="obstacle"))
    if "waypoints" in trace:
        wp = frame.base_to_paper(np.asarray(trace["waypoints"], dtype=float))
        ax.plot(wp[:, 0], wp[:, 1], "k--", lw=0.8, marker="x", ms=6, label="human waypoints")
    ax.plot(ee[:, 0], ee[:, 1], "b-", lw=1.6, label="end effector")
    ax.plot(ee[:1, 0], ee[:1, 1], "bo", ms=5)
    ax.set_xlim(-0.06, 0.31)
    ax.set_ylim(frame.START_Y - 0.04, 0.26)
    ax.set_aspect("equal")
    ax.set_xlabel("x, lateral [m]")
    ax.set_ylabel("y, depth [m]")
    ax.legend(fontsize=7, loc="lower left")
    beliefs = [b for b in trace["belief"] if b is not None]
    if beliefs:
        b = np.asarray(beliefs, dtype=float)
        t = np.asarray(trace["t"][-len(b):], dtype=float)
        for i in range(b.shape[1]):
            bx.plot(t, b[:, i], color=colours[i % 3], label=f"P(g{i})")
    bx.set_ylim(-0.02, 1.02)
    bx.set_xlabel("time [s]")
    bx.set_ylabel("belief")
    bx.legend(fontsize=8)
    fig.suptitle(title or f"{result.get('policy', '')}: {result.get('outcome', '')}, "
                 f"time {result.get('assessment', float('nan')):.2f} s", fontsize=10)
    fig.tight_layout()
    return _save_png(fig, out_path)


def plot_layout(layout: Any, out_path: str | os.PathLike[str], *, title: str = "") -> Path:
    """Draw a study's sampled layout top-down to a PNG at ``out_path`` (written atomically).

    Args:
        layout: a :class:`sa_qd_worker.sim.study_params.Layout` (goals (x, y, z), obstacles
            (x, y, radius), paper frame [m]); each goal's height is written beside it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.8))
    colours = ["tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive"]
    ax.add_patch(plt.Rectangle((0, 0), 0.25, 0.2, fill=False, ls=":", color="grey", label="goal region"))
    for i, (gx, gy, gz) in enumerate(layout.goals):
        human = i == layout.user_goal
        ax.add_patch(plt.Circle((gx, gy), frame.BOTTLE_RADIUS, color=colours[i % len(colours)],
                                alpha=0.9 if human else 0.45))
        ax.annotate(f"g{i}{' (user)' if human else ''} z={gz:.2f}", (gx, gy + 0.035), ha="center", fontsize=7)
    for j, (ox, oy, r) in enumerate(layout.obstacles):
        ax.add_patch(plt.Circle((ox, oy), r, color="tab:red", alpha=0.35, label="obstacle" if j == 0 else None))
    ax.plot([frame.START_X], [frame.START_Y], "bo", ms=5, label="end-effector start")
    ax.set_xlim(-0.1, 0.35)
    ax.set_ylim(min(frame.START_Y - 0.04, -0.15), 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x, lateral [m]")
    ax.set_ylabel("y, depth [m]")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(title or "sampled scenario", fontsize=9)
    fig.tight_layout()
    return _save_png(fig, out_path)


def _save_png(fig: Any, out_path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``out_path`` as a PNG atomically (a temporary file, then a rename) and close it."""
    import matplotlib.pyplot as plt

    out = Path(out_path)
    fd, tmp = tempfile.mkstemp(dir=out.parent or ".", suffix=".png.tmp")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110, format="png")
        os.replace(tmp, out)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out
