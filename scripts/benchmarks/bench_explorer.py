#!/usr/bin/env python3
"""Page size, first-open, later-open and click times of ``sa-qd explore`` pages in headless Chromium.

    .venv/bin/sa-qd explore RUN [RUN ...] --out x/
    .venv/bin/python scripts/benchmarks/bench_explorer.py x/explore.html [y/explore.html ...] [--cold 3] [--repeat 3] \
        [--screenshots docs/results/figures]

Open: the browser's navigation start to the first frame after the page's ready flag (every
archive drawn) has been produced and the page's thread takes the next task: what a person sees
and when the page takes a click. "First" is the page's first open in a fresh browser (nothing
of plotly.js compiled yet), ``--cold`` times in as many fresh browsers; "later" are the
``--repeat`` opens after it in the same browser (its in-memory code cache holds plotly.js).
Click: a real click (selenium ActionChains) on an elite's cell until its panel is in the page
and its path plot drawn. Several pages are measured side by side: each round opens every page
in turn, each in a fresh browser. ``--screenshots DIR`` (first page) also saves one PNG per view
(archives, elite panel, third-axis layer, outcome filter, difference view, curves) as explorer_*.png.
Needs Debian's chromium and chromium-driver and selenium (the dev extra).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import time
from pathlib import Path


def chromium(width: int = 1500, height: int = 1000):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    binary, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not binary or not driver:
        sys.exit("bench_explorer: chromium / chromedriver not found (apt-get install chromium chromium-driver)")
    opts = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", f"--window-size={width},{height}",
              "--host-resolver-rules=MAP * ~NOTFOUND"):
        opts.add_argument(a)
    opts.binary_location = binary
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=opts)


#: Run before any script of a page: once the page sets its ready flag, note the time of the
#: first frame after it (requestAnimationFrame, then the next task).
_SHOWN = """new MutationObserver((ms, mo) => {
  if (!document.body || document.body.dataset.ready !== '1') return;
  mo.disconnect();
  requestAnimationFrame(() => setTimeout(() => { window.__benchShown = performance.now(); }, 0));
}).observe(document, {subtree: true, attributes: true, attributeFilter: ['data-ready']});"""


def watch_ready(d) -> None:
    """Install :data:`_SHOWN` in every page this browser opens from now on."""
    d.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": _SHOWN})


def load(d, page: Path) -> tuple[float, dict]:
    """(seconds from navigation start to the archives shown, the page's own timings [ms])."""
    from selenium.webdriver.support.ui import WebDriverWait

    d.get("about:blank")
    d.get(page.resolve().as_uri())
    shown = WebDriverWait(d, 120, poll_frequency=0.01).until(
        lambda x: x.execute_script("return window.__benchShown"))
    timings = d.execute_script("return Object.assign({}, (window.saqdExplorer || {}).timings)")
    return shown / 1000, timings


def click(d, run_index: int = 0) -> tuple[float, int]:
    """Seconds from a real click on an elite's cell to its panel drawn; returns (s, elite id)."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.support.ui import WebDriverWait

    elites = d.execute_script(f"return window.saqdExplorer.shown({run_index}).map((e) => [e.id, e.cell])")
    eid, cell = elites[len(elites) // 2]
    pos = d.execute_script(f"return window.saqdExplorer.cellCentre({run_index}, {cell!r})")
    div = d.find_element("id", f"archive-{run_index}")
    ActionChains(d).move_to_element_with_offset(
        div, int(pos["x"] - div.size["width"] / 2), int(pos["y"] - div.size["height"] / 2)).perform()
    t0 = time.perf_counter()
    ActionChains(d).click().perform()
    WebDriverWait(d, 30, poll_frequency=0.005).until(lambda x: x.execute_script(
        f"const c = document.querySelector(\".elite-card[data-run='{run_index}'][data-elite-id='{eid}']\");"
        "if (!c) return false; const p = c.querySelector('.path-plot');"
        "return !p || (p.data !== undefined);"))
    return time.perf_counter() - t0, int(eid)


def screenshots(d, page: Path, out: Path) -> list[Path]:
    from selenium.webdriver.support.ui import Select

    out.mkdir(parents=True, exist_ok=True)
    shots = []

    def shot(name: str, element_id: str | None = None) -> None:
        p = out / f"explorer_{name}.png"
        if element_id:
            d.find_element("id", element_id).screenshot(str(p))
        else:
            d.save_screenshot(str(p))
        shots.append(p)

    load(d, page)
    shot("archives", "archives")
    click(d, 0)
    time.sleep(0.5)
    d.execute_script("document.getElementById('panel').scrollIntoView()")
    shot("elite", "panel")
    layers = d.find_elements("css selector", "select[id^=layer-select-]")
    if layers:  # the last bin of the third axis (the obstacle study: the collision layer)
        sel = Select(layers[0])
        sel.select_by_index(len(sel.options) - 1)
        shot("layer", "archives")
    boxes = d.find_elements("css selector", "#outcome-filter input")
    counts = d.execute_script("const c = {}; for (const r of window.saqdExplorer.runs) for (const e of r.elites)"
                              " c[e.outcome] = (c[e.outcome] || 0) + 1; return c;")
    rare = min(counts, key=counts.get)
    for b in boxes:
        if b.get_attribute("value") != rare:
            b.click()
    d.execute_script("window.scrollTo(0, 0)")
    shot("filter")  # the whole window: the controls with the filter too
    for b in boxes:
        if not b.is_selected():
            b.click()
    if layers:
        Select(layers[0]).select_by_index(0)
    if d.find_elements("id", "view-select"):
        Select(d.find_element("id", "view-select")).select_by_value("difference")
        shot("difference", "archives")
        Select(d.find_element("id", "view-select")).select_by_value("archives")
    from selenium.webdriver.support.ui import WebDriverWait

    d.execute_script("document.getElementById('curves').scrollIntoView()")  # drawn once in view
    WebDriverWait(d, 30).until(lambda x: x.execute_script(
        "const c = document.getElementById('coverage-curve'); return !!(c && c.data);"))
    shot("curves", "curves")
    return shots


def library_bytes(text: str) -> tuple[int, str]:
    """(bytes, banner) of the plotly.js embedded in a page's text: the script element that opens
    with plotly.js's banner comment (the full bundle or a partial one); (0, "none") if none does."""
    start = text.find("<script>/**\n* plotly.js")
    if start < 0:
        return 0, "none"
    start += len("<script>")
    end = text.index("</script>", start)
    return len(text[start:end].encode()), text[start:end].split("\n", 2)[1].lstrip("* ")


def _spread(xs: list[float]) -> str:
    return (f"min {min(xs):.3f} s, median {statistics.median(xs):.3f} s, max {max(xs):.3f} s over {len(xs)}"
            if xs else "none")


def measure(page: Path, repeat: int) -> dict:
    """One fresh browser: the first open, then ``repeat`` later opens, each with a click."""
    d = chromium()
    try:
        watch_ready(d)
        first, timings = load(d, page)
        out = {"first": first, "timings": timings, "later": [], "clicks": [], "curves": []}
        for _ in range(repeat):
            out["later"].append(load(d, page)[0])
            out["clicks"].append(click(d)[0])
        out["errors"] = [e for e in d.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        out["elites"] = d.execute_script("return window.saqdExplorer.runs.map((r) => r.elites.length)")
        return out
    finally:
        d.quit()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("pages", type=Path, nargs="+", metavar="PAGE")
    ap.add_argument("--cold", type=int, default=3, help="fresh browsers per page (default 3)")
    ap.add_argument("--repeat", type=int, default=3, help="later opens (and clicks) per browser (default 3)")
    ap.add_argument("--screenshots", type=Path, default=None, metavar="DIR")
    args = ap.parse_args()
    for p in args.pages:
        if not p.is_file():
            sys.exit(f"bench_explorer: {p}: no such file")
    if not 1 <= args.cold <= 50:
        sys.exit("bench_explorer: --cold: expected 1..50")
    if not 1 <= args.repeat <= 100:
        sys.exit("bench_explorer: --repeat: expected 1..100")
    results: dict[Path, list[dict]] = {p: [] for p in args.pages}
    for _ in range(args.cold):  # the pages side by side: every round opens each in turn
        for p in args.pages:
            results[p].append(measure(p, args.repeat))
    print(f"load average at the end: {os.getloadavg()[0]:.1f} ({os.cpu_count()} cores)")
    def page_s(rs: list[dict], key: str) -> list[float]:
        return [r["timings"][key] / 1000 for r in rs if key in r["timings"]]

    for p, rs in results.items():
        size = p.stat().st_size
        lib, banner = library_bytes(p.read_text(encoding="utf-8"))
        print(f"page: {p} {size / 1e6:.2f} MB ({(size - lib) / 1e6:.2f} MB beyond {banner} "
              f"{lib / 1e6:.2f} MB); elites per run {rs[0]['elites']}")
        print(f"  first open (fresh browser; navigation start -> archives shown): {_spread([r['first'] for r in rs])}")
        print(f"    of which plotly.js and the page parsed: {_spread(page_s(rs, 'script_start'))}; "
              f"archives drawn at {_spread(page_s(rs, 'archives_drawn'))}")
        print(f"  later opens (same browser): {_spread([x for r in rs for x in r['later']])}")
        print(f"  click (mark -> panel with path drawn): {_spread([x for r in rs for x in r['clicks']])}")
        print(f"  console errors: {sum(len(r['errors']) for r in rs)}")
    if args.screenshots:
        d = chromium()
        try:
            watch_ready(d)
            for shot in screenshots(d, args.pages[0], args.screenshots):
                print(f"screenshot: {shot}")
        finally:
            d.quit()
    return 0


if __name__ == "__main__":
    sys.exit(main())
