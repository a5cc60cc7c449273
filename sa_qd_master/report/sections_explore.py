"""The report's link to the archive explorer (``sa-qd explore``): one page per behaviour space
with the lowest trial of each algorithm and policy side by side, written when asked for."""

from __future__ import annotations

from sa_qd_master.report.context import ReportContext
from sa_qd_master.report.discovery import Run

__all__ = ["explore_groups", "section_explore"]


def explore_groups(runs: list[Run]) -> dict[str, list[Run]]:
    """{space label: the lowest-trial run of each (algorithm, policy)}, in path order."""
    best: dict[tuple[str, str, str], Run] = {}
    for r in sorted(runs, key=lambda r: (r.trial, str(r.path))):
        best.setdefault(r.key, r)
    groups: dict[str, list[Run]] = {}
    for r in sorted(best.values(), key=lambda r: str(r.path)):
        groups.setdefault(r.label, []).append(r)
    return groups


def section_explore(ctx: ReportContext) -> None:
    """Write ``<out>/explore/<space>/explore.html`` (when ``ctx.explore``) and link them."""
    from sa_qd_master.report.explorer_page import write_explorer

    d = ctx.doc
    groups = explore_groups(ctx.runs)
    if not groups:
        return
    if not ctx.explore:
        d("Click through the archives (each elite's path, belief, scenario and re-run commands): "
          "`sa-qd report ... --explore` writes one explorer page per behaviour space, or "
          "`sa-qd explore RUN [RUN ...] --out DIR` one for the runs you choose.", "")
        return
    links = []
    for label, runs in groups.items():
        page = write_explorer(runs, ctx.out / "explore" / label, resimulate=ctx.do_replays)
        links.append(f"[{label}]({page.relative_to(ctx.out).as_posix()}) ({len(runs)} runs)")
    d("Archive explorer pages (offline HTML; click a cell for its elite in every run): " + ", ".join(links) + ".", "")
