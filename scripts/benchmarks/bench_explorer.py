#!/usr/bin/env python3
"""Page size, load time and click time of an ``sa-qd explore`` page in headless Chromium.

    .venv/bin/sa-qd explore RUN [RUN ...] --out x/
    .venv/bin/python scripts/benchmarks/bench_explorer.py x/explore.html [--repeat 5] \
        [--screenshots docs/results/figures]

Load: the browser's navigation start to the page's ready flag (every archive drawn), for the
first load in a fresh browser and for the later ones (median, max). Click: a real click (selenium ActionChains)
on an elite's cell until its panel is in the page and its path plot drawn. Prints the
figures over ``--repeat`` runs. ``--screenshots DIR`` also saves one PNG per view
(archives, elite panel, third-axis layer, outcome filter, difference view, curves) as explorer_*.png.
Needs Debian's chromium and chromium-driver and selenium (the dev extra).
"""

from __future__ import annotations

import argparse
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


def load(d, page: Path) -> float:
    """Seconds from navigation start to every archive drawn."""
    from selenium.webdriver.support.ui import WebDriverWait

    d.get("about:blank")
    d.get(page.resolve().as_uri())
    WebDriverWait(d, 60, poll_frequency=0.01).until(
        lambda x: x.execute_script("return document.body.dataset.ready === '1'"))
    return d.execute_script("return (performance.now()) / 1000")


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
    shot("curves", "curves")
    return shots


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("page", type=Path)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--screenshots", type=Path, default=None, metavar="DIR")
    args = ap.parse_args()
    if not args.page.is_file():
        sys.exit(f"bench_explorer: {args.page}: no such file")
    if not 1 <= args.repeat <= 100:
        sys.exit("bench_explorer: --repeat: expected 1..100")
    d = chromium()
    try:
        loads, clicks = [], []
        for _ in range(args.repeat):
            loads.append(load(d, args.page))
            clicks.append(click(d)[0])
        errors = [e for e in d.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        elites = d.execute_script("return window.saqdExplorer.runs.map((r) => r.elites.length)")
        size = args.page.stat().st_size
        lib = len(__import__("plotly.offline", fromlist=["get_plotlyjs"]).get_plotlyjs().encode())
        print(f"page: {args.page} {size / 1e6:.2f} MB ({(size - lib) / 1e6:.2f} MB beyond plotly.js "
              f"{lib / 1e6:.2f} MB); elites per run {elites}")
        warm = loads[1:] or loads
        print(f"load (navigation start -> archives drawn): first (fresh browser) {loads[0]:.3f} s; "
              f"then median {statistics.median(warm):.3f} s, max {max(warm):.3f} s over {len(warm)}")
        print(f"click (mark -> panel with path drawn): median {statistics.median(clicks):.3f} s, "
              f"max {max(clicks):.3f} s over {len(clicks)}")
        print(f"console errors: {len(errors)}")
        if args.screenshots:
            for p in screenshots(d, args.page, args.screenshots):
                print(f"screenshot: {p}")
    finally:
        d.quit()
    return 0


if __name__ == "__main__":
    sys.exit(main())
