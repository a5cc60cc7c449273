"""The archive explorer: one self-contained HTML page for one or more runs.

:func:`write_explorer` re-runs every elite of the runs (for the paths and the outcome
classes, :mod:`sa_qd_master.report.explorer_data`), embeds the data as JSON, plotly.js
(once: the cartesian partial bundle vendored in ``assets/plotly-cartesian/``, the same
plotly.js release as the ``plotly`` wheel's full bundle, a third of its size; see its
README) and the page's own script (``explorer.js``), and writes the page atomically. The
page needs no network: it opens from ``file://``.
"""

from __future__ import annotations

import hashlib
import html
import json
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sa_qd_assist.core.bounded_json import load_file_bounded
from sa_qd_master.report.discovery import Run
from sa_qd_master.report.explorer_data import OUTCOME_CLASSES, resimulate_elites, run_data

__all__ = ["PAGE_NAME", "PLOTLY_JS", "page_html", "write_explorer"]

PAGE_NAME = "explore.html"
CACHE_NAME = "explore-cache.json"
_CACHE_FORMAT = "sa-qd-explore-cache-2"
_CACHE_MAX_BYTES = 512 * 1024 * 1024
#: plotly.js as embedded: npm's plotly.js-cartesian-dist-min (heatmap and scatter among its traces).
PLOTLY_JS = Path(__file__).with_name("assets") / "plotly-cartesian" / "plotly-cartesian.min.js"

_CSS = """
body { font-family: system-ui, sans-serif; margin: 12px 18px; color: #222; }
header h1 { font-size: 20px; margin: 4px 0; }
#controls { display: flex; flex-wrap: wrap; gap: 14px; align-items: center; margin: 8px 0 12px; }
#controls label.outcome { border-left: 6px solid; padding-left: 4px; margin-right: 6px; }
#archives { display: grid; grid-template-columns: repeat(auto-fit, minmax(420px, 1fr)); gap: 12px; }
.run h2, .elite-card h3 { font-size: 15px; margin: 4px 0; }
.sub { font-size: 12px; color: #555; word-break: break-all; }
#panel { margin-top: 14px; border-top: 2px solid #ccc; }
#panel h2 { font-size: 16px; }
.cards { display: grid; grid-template-columns: repeat(auto-fit, minmax(420px, 1fr)); gap: 12px; }
.elite-card { border: 1px solid #ccc; border-radius: 4px; padding: 8px; }
.elite-id { font-weight: bold; }
.plots { display: grid; grid-template-columns: 1fr 1fr; gap: 4px; }
.code { position: relative; }
.code button { position: absolute; right: 4px; top: 4px; }
pre { background: #f6f6f6; padding: 6px; font-size: 11px; overflow: auto; max-height: 220px; }
.ok { color: #2a7a2a; font-size: 12px; } .warn { color: #b00; font-weight: bold; } .empty { color: #777; }
.bag { font-size: 12px; word-break: break-all; }
img.gif { max-width: 100%; }
#curves { display: grid; grid-template-columns: 1fr 1fr; gap: 12px; margin-top: 14px; }
"""


def _plotly_js() -> str:
    return PLOTLY_JS.read_text(encoding="utf-8")


def _script_safe(text: str) -> str:
    """Text that cannot close the <script> element it is put in."""
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def page_html(runs_data: Sequence[dict[str, Any]], *, title: str = "sa-qd archive explorer") -> str:
    """The page for the runs' data (:func:`sa_qd_master.report.explorer_data.run_data`)."""
    payload = json.dumps({"runs": list(runs_data), "outcome_classes": list(OUTCOME_CLASSES)},
                         separators=(",", ":"), allow_nan=False)
    script = (Path(__file__).with_name("explorer.js")).read_text()
    return "".join([
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">",
        f"<title>{html.escape(title)}</title><style>{_CSS}</style>",
        f"<script>{_script_safe(_plotly_js())}</script>",
        f"<script id=\"sa-qd-data\" type=\"application/json\">{_script_safe(payload)}</script>",
        "</head><body>",
        f"<header><h1>{html.escape(title)}</h1>",
        "<div class=\"sub\">Each mark is the elite of one archive cell. Click a cell: its elite in every run, "
        "with its path, belief, scenario and the commands that re-run it.</div>",
        "<div id=\"controls\"></div></header>",
        "<div id=\"archives\"></div><div id=\"panel\"></div>",
        "<div id=\"curves\"><div id=\"qd-curve\"></div><div id=\"coverage-curve\"></div></div>",
        f"<script>{_script_safe(script)}</script>",
        "</body></html>\n",
    ])


class ReRunCache:
    """Re-runs of earlier exports (``<out>/explore-cache.json``), keyed by everything a re-run
    depends on (scenario, policy, sim mode, rate, the user's advance rule): a second export
    of the same runs re-runs nothing. A damaged or foreign file is ignored and rewritten."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.entries: dict[str, list] = {}
        if path.is_file():
            try:
                d = load_file_bounded(path, what=str(path), max_bytes=_CACHE_MAX_BYTES)
            except (ValueError, OSError):
                d = None
            if isinstance(d, dict) and d.get("format") == _CACHE_FORMAT and isinstance(d.get("entries"), dict):
                self.entries = {k: v for k, v in d["entries"].items() if _valid_entry(v)}

    @staticmethod
    def _key(run: Run, eval_id: int) -> str:
        c = run.config
        sc = run.records()[int(eval_id)].scenario
        ident = json.dumps([dict(sc), c.policy, c.sim, c.rate_hz, c.advance_rule], sort_keys=True)
        return hashlib.sha256(ident.encode()).hexdigest()

    def get(self, run: Run, ids: Sequence[int]) -> dict[int, tuple[float, str, dict]]:
        out = {}
        for i in ids:
            e = self.entries.get(self._key(run, i))
            if e is not None:
                out[int(i)] = (float(e[0]), str(e[1]), e[2])
        return out

    def put(self, run: Run, traces: dict[int, tuple[float, str, dict]]) -> None:
        for i, (a, outcome, tr) in traces.items():
            self.entries[self._key(run, i)] = [a, outcome, tr]

    def save(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"format": _CACHE_FORMAT, "entries": self.entries}, separators=(",", ":"))
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, suffix=".json.tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, self.path)


def _valid_entry(v: Any) -> bool:
    from sa_qd_master.report.explorer_data import outcome_class

    if not (isinstance(v, list) and len(v) == 3 and isinstance(v[0], (int, float)) and isinstance(v[1], str)
            and isinstance(v[2], dict)):
        return False
    try:
        outcome_class(v[1])
    except ValueError:
        return False
    tr = v[2]
    return all(isinstance(tr.get(k), list) and all(isinstance(x, int) for x in tr[k])
               for k in ("t", "ee")) and all(
        isinstance(tr[k], list) and all(isinstance(x, int) for x in tr[k]) for k in ("wp", "belief") if k in tr)


def write_explorer(runs: Sequence[Run], out_dir: str | Path, *, resimulate: bool = True, procs: int = 1,
                   log: Callable[[str], None] | None = None) -> Path:
    """Write ``<out_dir>/explore.html`` for ``runs`` (side by side, in the given order).

    Args:
        runs: the runs (run directories or committed summaries).
        out_dir: created if missing.
        resimulate: re-run every elite for its path, belief and outcome class.
        procs: re-runs in parallel.
        log: where progress lines go (None: nowhere).
    Returns:
        the page's path.
    """
    if not runs:
        raise ValueError("no runs to explore")
    out = Path(out_dir)
    cache = ReRunCache(out / CACHE_NAME)
    datas = []
    for run in runs:
        traces = None
        if resimulate:
            ids = [int(i) for i in run.elites()["eval_id"]]
            known = cache.get(run, ids)
            todo = [i for i in ids if i not in known]
            if log:
                log(f"{run.path}: {len(ids)} elites, re-running {len(todo)} ({len(known)} from {cache.path.name})")
            traces = {**known, **resimulate_elites(run, todo, procs=procs)}
            cache.put(run, traces)
            if todo:
                cache.save()  # each run's re-runs kept as soon as they are made
        datas.append(run_data(run, traces=traces))
    page = page_html(datas, title="sa-qd explorer: " + " | ".join(r.name for r in runs))
    out.mkdir(parents=True, exist_ok=True)
    path = out / PAGE_NAME
    fd, tmp = tempfile.mkstemp(dir=out, suffix=".html.tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(page)
        os.chmod(tmp, 0o644)  # a page to share, not mkstemp's 0600
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
