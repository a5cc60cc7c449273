"""``report.md`` from experiment run directories: tables, statistics, figures and replays.

:func:`build_report` finds every run directory (a directory with ``config.toml``) under
the given paths, keeps the finished ones (the whole budget logged, ``archive.pkl``
written), and writes ``<out>/report.md`` with PNGs in ``<out>/figures/`` (embedded by
relative path) and the computed numbers in ``<out>/report.json``:

1. coverage and QD-score per algorithm x behaviour space (mean ± sd over trials), beside
   the paper's published numbers (labelled as such);
2. a two-way ANOVA (algorithm x space, statsmodels ``ols`` + ``anova_lm`` type II), simple
   main effects of the algorithm within each space (one-way ANOVA) and pairwise t-tests on
   the two-way model's pooled error with a Bonferroni correction;
3. QD-score and coverage over evaluations (mean, min-max band over trials);
4. one archive heatmap per algorithm and space (the lowest trial number);
5. the behaviour-space distortion: evaluations per cell for random search and MAP-Elites;
6. the obstacle study (HO vs blending): coverage, collisions, time to completion, heatmaps
   split by collision;
7. why elites time out: their re-run outcome classes;
8. replays of elites picked from the archives by stated rules (noisy human, column
   formation, a blending collision), re-run in-process with a trace and drawn with
   :func:`sa_qd_worker.sim.scenario_plot.plot_episode`;
9. provenance (every run directory, its state and the code that made it);
10. coverage and QD-score at the surrogate-assisted search paper's checkpoints, beside its
    published means, with the coverage ceiling (reachable cells) and wall time per trial.

Every number is computed from the run directories except the paper's, which are
constants of :mod:`sa_qd_master.report.paper` marked "paper".
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

from sa_qd_master.report.context import ReportContext
from sa_qd_master.report.discovery import discover
from sa_qd_master.report.document import json_default
from sa_qd_master.report.sections_explore import section_explore
from sa_qd_master.report.sections_main import (
    section_archives,
    section_distortion,
    section_header,
    section_progress,
    section_provenance,
    section_table,
)
from sa_qd_master.report.sections_obstacle import section_obstacle
from sa_qd_master.report.sections_replays import section_replays, section_timeouts
from sa_qd_master.report.sections_statistics import section_stats
from sa_qd_master.report.sections_surrogate import section_surrogate

__all__ = ["SECTIONS", "build_report"]

#: Section headings of report.md, in order (the tests check they are all there).
SECTIONS = (
    "## 1. Coverage and QD-score",
    "## 2. Statistical analysis",
    "## 3. QD-score over evaluations",
    "## 4. Archives",
    "## 5. Behaviour-space distortion",
    "## 6. Obstacle study: hindsight optimisation vs blending",
    "## 7. Why elites time out",
    "## 8. Replays of chosen elites",
    "## 9. Provenance",
    "## 10. Surrogate-assisted search and the lab's numbers",
)
#: The function writing each section's body, in the order of :data:`SECTIONS`.
_WRITERS: tuple[Callable[[ReportContext], None], ...] = (
    section_table, section_stats, section_progress, section_archives, section_distortion, section_obstacle,
    section_timeouts, section_replays, section_provenance, section_surrogate,
)


def _section_studies(ctx: ReportContext) -> None:
    """The study files the runs were made under (sa-qd study check's summary of each), if any.

    A study whose assessment is not the time: the report's objective columns (QD-score, best,
    the elites' "time") hold the archive's objective of that assessment (``Study.objective``)."""
    from sa_qd_master.search.study_space import study_summary

    studies = {}
    for run in ctx.runs:
        study = run.config.study_spec
        if study is not None:
            studies.setdefault(study.digest(), (study, []))[1].append(run)
    if not studies:
        return
    ctx.doc("## Studies", "")
    for study, runs in studies.values():
        ctx.doc("```", *study_summary(study), "```", "")
        if study.assessment.name != "time" or study.assessment.direction != "minimise":
            lo, hi = study.assessment_range()
            ctx.doc(f"The archive's objective is {study.assessment.direction} {study.assessment.name} mapped "
                    f"onto [0, {hi - lo:g}] (`Study.objective`): below, QD-scores and elite objectives are of "
                    "that objective, not seconds.", "")
        ctx.doc(f"Runs: {', '.join(f'`{r.path.name}`' for r in runs)}.", "")


def build_report(dirs: Sequence[str | Path], out: str | Path, *, replays: bool = True,
                 classify_max: int = 40, explore: bool = False) -> Path:
    """Write ``<out>/report.md`` (+ ``figures/*.png``, ``report.json``) from the run
    directories under ``dirs``; returns the report's path.

    Args:
        dirs: Experiment or run directories.
        out: Output directory (created).
        replays: Re-run elites (sections 7 and 8); False skips them (faster).
        classify_max: Most elites re-run per archive in section 7.
        explore: Also write the archive explorer pages (``explore/<space>/explore.html``,
            every elite re-run unless ``replays`` is False) and link them.
    """
    runs, notes = discover(dirs)
    ctx = ReportContext(runs, notes, Path(out), replays=replays, classify_max=classify_max)
    ctx.explore = explore
    section_header(ctx)
    _section_studies(ctx)
    section_explore(ctx)
    for heading, write in zip(SECTIONS, _WRITERS, strict=True):
        ctx.doc(heading, "")
        write(ctx)
    path = ctx.out / "report.md"
    path.write_text(ctx.doc.text())
    (ctx.out / "report.json").write_text(json.dumps(ctx.data, indent=1, default=json_default))
    return path
