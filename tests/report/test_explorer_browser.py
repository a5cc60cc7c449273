"""The archive explorer page in a real browser (headless Chromium through selenium).

Two small real runs (in-process episodes, coarse archives so that re-running every elite
stays quick) are exported with ``sa-qd explore``; the page is opened from ``file://``.
Skips, saying why, where Chromium, chromedriver or selenium is missing (``scripts/setup.sh``
installs them when run as root with apt).
"""

from __future__ import annotations

import json
import shutil
from collections import Counter

import pytest

from sa_qd_master.cli.main import main as sa_qd_main
from sa_qd_master.runs.config import RunConfig
from sa_qd_master.runs.local_evaluator import InProcessEvaluator
from sa_qd_master.runs.search_loop import run_search
from sa_qd_worker.sim.episode import evaluate_scenario

pytestmark = pytest.mark.slow

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


def _selenium():
    try:
        import selenium  # noqa: F401
    except ImportError:
        pytest.skip("selenium is not installed (it is in the dev extra: scripts/setup.sh)")
    if not CHROMIUM or not DRIVER:
        pytest.skip("Chromium or chromedriver not found (scripts/setup.sh installs Debian's chromium and "
                    "chromium-driver when run as root with apt)")


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """(page of one run, page of two runs side by side, [run data of each run])."""
    _selenium()
    base = tmp_path_factory.mktemp("explore")
    runs = []
    for policy in ("ho", "blend-timid"):
        cfg = RunConfig(algorithm="map-elites", space="distance-variation", goals=2, evaluations=300, seed=5,
                        policy=policy)
        cfg = cfg.with_overrides({"map_elites.n_init": 60, "measures.goal_distance.bins": 6,
                                  "measures.human_variation.bins": 6})
        run_dir = base / policy
        with InProcessEvaluator(evaluate_scenario, n_procs=0) as ev:
            run_search(cfg, ev, run_dir, progress=False, plots=False)
        runs.append(run_dir)
    assert sa_qd_main(["explore", str(runs[0]), "--out", str(base / "one")]) == 0
    assert sa_qd_main(["explore", str(runs[0]), str(runs[1]), "--out", str(base / "two")]) == 0
    page_two = base / "two" / "explore.html"
    text = page_two.read_text()
    start = text.index('<script id="sa-qd-data" type="application/json">') + len(
        '<script id="sa-qd-data" type="application/json">')
    data = json.loads(text[start:text.index("</script>", start)].replace("<\\/", "</"))
    return base / "one" / "explore.html", page_two, data["runs"]


@pytest.fixture(scope="module")
def browser():
    _selenium()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    # no network: every host name fails to resolve
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
              "--host-resolver-rules=MAP * ~NOTFOUND"):
        opts.add_argument(a)
    opts.binary_location = CHROMIUM
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(DRIVER), options=opts)
    yield d
    d.quit()


def _open(browser, page):
    from selenium.webdriver.support.ui import WebDriverWait

    browser.get(page.resolve().as_uri())
    WebDriverWait(browser, 20).until(lambda d: d.execute_script("return document.body.dataset.ready === '1'"))
    return browser


def _marks(browser, i):
    """Cells drawn in run ``i``'s archive (and, when there are any, the heatmap's picture is in the page)."""
    n = browser.execute_script(f"return window.saqdExplorer.marks({i})")
    pictures = browser.execute_script(f"return document.querySelectorAll('#archive-{i} .hm image').length")
    assert pictures == (1 if n else 0)
    return n


def _click_elite(browser, run_index, eval_id):
    """Click the cell of elite ``eval_id`` in run ``run_index`` as a user would (a mouse click
    at the cell's place on the screen)."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.support.ui import WebDriverWait

    cell = browser.execute_script(
        f"return window.saqdExplorer.runs[{run_index}].elites.find((e) => e.id === {eval_id}).cell")
    pos = browser.execute_script(f"return window.saqdExplorer.cellCentre({run_index}, {json.dumps(cell)})")
    div = browser.find_element("id", f"archive-{run_index}")
    size = div.size
    ActionChains(browser).move_to_element_with_offset(
        div, int(pos["x"] - size["width"] / 2), int(pos["y"] - size["height"] / 2)).pause(0.2).click().perform()
    WebDriverWait(browser, 10).until(
        lambda d: d.find_elements("css selector", f".elite-card[data-run='{run_index}'][data-elite-id='{eval_id}']"))


def _errors(browser):
    return [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]


def test_page_is_one_file_that_loads_nothing(pages, browser):
    one, two, _ = pages
    for page in (one, two):
        assert page.read_text().count("plotly.js (cartesian - minified) v") == 1  # the library, embedded once
        _open(browser, page)
        assert browser.execute_script(
            "return document.querySelectorAll('script[src], link[href], iframe, img[src^=\"http\"]').length") == 0
        assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0


def test_one_mark_per_elite_and_no_console_errors(pages, browser):
    one, two, runs = pages
    _open(browser, one)
    assert _marks(browser, 0) == len(runs[0]["elites"]) > 5
    _open(browser, two)
    assert [_marks(browser, i) for i in (0, 1)] == [len(r["elites"]) for r in runs]
    assert _errors(browser) == []


def test_click_shows_the_elite_id_scenario_and_paths(pages, browser):
    _, two, runs = pages
    _open(browser, two)
    elite = max(runs[0]["elites"], key=lambda e: e["a"])  # any one elite; the slowest is well inside a cell
    _click_elite(browser, 0, elite["id"])
    card = browser.find_element("css selector", ".elite-card[data-run='0']")
    assert card.find_element("css selector", ".elite-id").text == f"evaluation {elite['id']}"
    shown = json.loads(card.find_element("css selector", ".scenario-json").get_attribute("textContent"))
    assert shown == elite["scenario"]
    assert "sa-qd evaluate elite-" in card.find_element("css selector", ".commands").get_attribute("textContent")
    # the path and belief plots are drawn from the shipped trace
    n_path = browser.execute_script(
        "const gd = document.querySelector(\".elite-card[data-run='0'] .path-plot\");"
        "return gd && gd.data ? gd.data[gd.data.length - 1].x.length : 0;")
    assert n_path == len(elite["trace"]["ee"]) // 2 > 2
    assert _errors(browser) == []


def test_outcome_filter_hides_the_other_outcomes(pages, browser):
    from selenium.webdriver.common.by import By

    _, two, runs = pages
    _open(browser, two)
    counts = Counter(e["outcome"] for e in runs[0]["elites"])
    assert len(counts) >= 2, f"the small run should have two outcome classes at least: {counts}"
    keep = counts.most_common(1)[0][0]
    for box in browser.find_elements(By.CSS_SELECTOR, "#outcome-filter input"):
        if box.get_attribute("value") != keep:
            box.click()
    assert _marks(browser, 0) == counts[keep]
    shown = browser.execute_script("return window.saqdExplorer.shown(0).map((e) => e.outcome)")
    assert set(shown) == {keep} and len(shown) == counts[keep]
    assert _marks(browser, 1) == sum(e["outcome"] == keep for e in runs[1]["elites"])


def test_side_by_side_highlights_the_same_cell_in_both(pages, browser):
    _, two, runs = pages
    _open(browser, two)
    cells_b = {tuple(e["cell"]): e for e in runs[1]["elites"]}
    both = [e for e in runs[0]["elites"] if tuple(e["cell"]) in cells_b]
    assert both, "the two runs share no cell"
    elite = both[0]
    _click_elite(browser, 0, elite["id"])
    key = ",".join(map(str, elite["cell"]))
    for i in (0, 1):
        assert browser.execute_script(f"return document.getElementById('archive-{i}').dataset.selectedCell") == key
        shapes = browser.execute_script(
            f"return document.getElementById('archive-{i}').layout.shapes.map((s) => [s.x0, s.x1, s.y0, s.y1]);")
        assert len(shapes) == 1
        assert browser.execute_script(f"return document.querySelectorAll('#archive-{i} .shapelayer path').length") >= 1
    shapes = [browser.execute_script(f"return document.getElementById('archive-{i}').layout.shapes[0]") for i in (0, 1)]
    assert [shapes[0][k] for k in ("x0", "x1", "y0", "y1")] == [shapes[1][k] for k in ("x0", "x1", "y0", "y1")]
    card_b = browser.find_element("css selector", ".elite-card[data-run='1']")
    assert card_b.get_attribute("data-elite-id") == str(cells_b[tuple(elite["cell"])]["id"])
    # the difference view: one mark per cell held by both runs
    from selenium.webdriver.support.ui import Select

    Select(browser.find_element("id", "view-select")).select_by_value("difference")
    assert _marks(browser, 1) == len(both)
    assert _errors(browser) == []


def test_curves_are_drawn_once_in_view(pages, browser):
    """The QD-score and coverage curves (drawn after the archives, once their place is in
    view): one line per run, one point per progress row."""
    from selenium.webdriver.support.ui import WebDriverWait

    _, two, runs = pages
    _open(browser, two)
    browser.execute_script("document.getElementById('curves').scrollIntoView()")
    WebDriverWait(browser, 20).until(
        lambda d: d.execute_script("return document.getElementById('curves').dataset.drawn === '1'"))
    for div in ("qd-curve", "coverage-curve"):
        points = browser.execute_script(f"return document.getElementById('{div}').data.map((t) => t.x.length)")
        assert points == [len(r["curves"]["evaluations"]) for r in runs] and all(points)
    assert _errors(browser) == []


def test_collision_layers_of_the_committed_obstacle_summaries(browser, tmp_path):
    """The obstacle study's third axis: the layer selector shows each layer's elites only
    (pages from the committed summaries, without re-running: seconds)."""
    from pathlib import Path

    from selenium.webdriver.support.ui import Select

    root = Path(__file__).resolve().parents[2] / "results" / "paper-budget" / "obstacle" / "obstacle-1g"
    runs = [root / "map-elites-ho" / "trial-0", root / "map-elites-blend-timid" / "trial-0"]
    if not all((r / "summary.json").is_file() for r in runs):
        pytest.skip("the committed obstacle summaries are not in this checkout")
    assert sa_qd_main(["explore", *map(str, runs), "--out", str(tmp_path), "--no-resimulate"]) == 0
    _open(browser, tmp_path / "explore.html")
    data = browser.execute_script("return window.saqdExplorer.runs.map((r) => r.elites.map((e) => e.cell[2]))")
    for layer in (1, 0):
        Select(browser.find_element("id", "layer-select-2")).select_by_value(str(layer))
        assert [_marks(browser, i) for i in (0, 1)] == [sum(c == layer for c in cells) for cells in data]
    assert all(set(cells) <= {0, 1} for cells in data)  # every elite is in one of the two layers
    assert _errors(browser) == []


def test_bench_explorer_prints_its_figures(pages):
    """scripts/benchmarks/bench_explorer.py at a tiny size (one load and click) on the one-run page."""
    import subprocess
    import sys
    from pathlib import Path

    bench = Path(__file__).resolve().parents[2] / "scripts" / "benchmarks" / "bench_explorer.py"
    out = subprocess.run([sys.executable, str(bench), str(pages[0]), "--repeat", "1"], capture_output=True, text=True,
                         timeout=300, check=True).stdout
    assert "first open (fresh browser; navigation start -> archives shown): min" in out
    assert "later opens (same browser): min" in out
    assert "beyond plotly.js (cartesian - minified) v" in out  # the embedded library found and sized
    assert "click (mark -> panel with path drawn): min" in out and "console errors: 0" in out
