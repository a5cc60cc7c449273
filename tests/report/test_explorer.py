"""``sa-qd explore`` without a browser: the page's data, bad input, the report's link (real episodes)."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import pytest

from sa_qd_master.cli.main import main as sa_qd_main
from sa_qd_master.report.builder import build_report
from sa_qd_master.report.discovery import discover
from sa_qd_master.report.explorer_data import OUTCOME_CLASSES, resimulate_elites, run_data
from sa_qd_master.report.explorer_page import PLOTLY_JS
from sa_qd_master.runs.config import RunConfig
from sa_qd_master.runs.local_evaluator import InProcessEvaluator
from sa_qd_master.runs.search_loop import run_search
from sa_qd_worker.sim.episode import evaluate_scenario


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("explore") / "runs" / "map-elites" / "trial-0"
    cfg = RunConfig(algorithm="map-elites", space="distance-variation", goals=2, evaluations=40, seed=3)
    cfg = cfg.with_overrides({"map_elites.n_init": 20, "measures.goal_distance.bins": 4,
                              "measures.human_variation.bins": 4})
    with InProcessEvaluator(evaluate_scenario, n_procs=0) as ev:
        run_search(cfg, ev, d, progress=False, plots=False)
    return d


def _page_data(path):
    text = path.read_text()
    tag = '<script id="sa-qd-data" type="application/json">'
    start = text.index(tag) + len(tag)
    return json.loads(text[start:text.index("</script>", start)].replace("<\\/", "</"))


def test_rerun_gives_every_elite_its_logged_outcome_and_a_path(run_dir):
    (run,), _ = discover([run_dir])
    ids = [int(i) for i in run.elites()["eval_id"]]
    data = run_data(run, traces=resimulate_elites(run, ids))
    assert data["rerun"] == {"count": len(ids), "mismatches": 0}
    recs = run.records()
    for e in data["elites"]:
        assert e["outcome"] in OUTCOME_CLASSES
        assert (e["outcome"] == "reached") == recs[e["id"]].reached
        assert len(e["trace"]["ee"]) >= 4 and len(e["trace"]["belief"]) == 2 * len(e["trace"]["t"])
        assert e["scenario"] == dict(recs[e["id"]].scenario)


def test_second_export_reuses_the_cache_and_a_damaged_cache_is_ignored(run_dir, tmp_path, capsys):
    out = tmp_path / "page"
    assert sa_qd_main(["explore", str(run_dir), "--out", str(out)]) == 0
    first = _page_data(out / "explore.html")
    capsys.readouterr()
    assert sa_qd_main(["explore", str(run_dir), "--out", str(out)]) == 0
    assert "re-running 0 " in capsys.readouterr().err
    assert _page_data(out / "explore.html") == first
    (out / "explore-cache.json").write_text('{"format": "sa-qd-explore-cache-2", "entries": {"x": [1, "bogus", {}]}}')
    assert sa_qd_main(["explore", str(run_dir), "--out", str(out)]) == 0
    assert _page_data(out / "explore.html") == first


def test_bad_runs_get_one_line_errors(tmp_path, capsys):
    assert sa_qd_main(["explore", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sa-qd explore:") and "not a run directory" in err and "\n" not in err
    assert not (tmp_path / "o").exists()


def test_report_links_its_explorer_page(run_dir, tmp_path):
    path = build_report([run_dir], tmp_path / "report", replays=False, explore=True)
    text = path.read_text()
    assert "](explore/" in text
    page = tmp_path / "report" / "explore" / "distance-variation-2g" / "explore.html"
    assert page.is_file()
    assert len(_page_data(page)["runs"]) == 1


def test_a_summary_pages_like_its_run_and_gifs_named_after_an_elite_are_embedded(run_dir, tmp_path):
    import base64
    import shutil

    from sa_qd_master.runs.summary import write_summary

    summary = write_summary(run_dir, tmp_path / "summary" / "trial-0")
    (run,), _ = discover([run_dir])
    (srun,), _ = discover([summary])
    assert srun.is_summary
    ids = [int(i) for i in run.elites()["eval_id"]]
    full, short = run_data(run, traces=resimulate_elites(run, ids)), run_data(srun, traces=resimulate_elites(srun, ids))
    assert short["rerun"]["mismatches"] == 0
    assert [(e["id"], e["cell"], e["outcome"], e["trace"]) for e in short["elites"]] == \
        [(e["id"], e["cell"], e["outcome"], e["trace"]) for e in full["elites"]]
    # a GIF named after an elite, as `sa-qd replay BAG --video` would write next to the run
    copy = tmp_path / "copy"
    shutil.copytree(run_dir, copy)
    gif = base64.b64decode("R0lGODlhAQABAIAAAAAAAP///yH5BAEAAAAALAAAAAABAAEAAAIBRAA7")
    (copy / "videos").mkdir()
    (copy / "videos" / f"eval_{ids[0]}_w1.gif").write_bytes(gif)
    (crun,), _ = discover([copy])
    entry = next(e for e in run_data(crun)["elites"] if e["id"] == ids[0])
    assert entry["gif"]["data"] == "data:image/gif;base64," + base64.b64encode(gif).decode()
    assert all("gif" not in e for e in run_data(crun)["elites"] if e["id"] != ids[0])


def _banner_version(js: str) -> str:
    """The plotly.js version in a bundle's first comment ("* plotly.js [(...)] v4.1.1")."""
    m = re.match(r"/\*\*\s*\*\s*plotly\.js (?:\([^)]*\) )?v(\d+\.\d+\.\d+)\s", js)
    assert m, js[:120]
    return m.group(1)


def test_vendored_plotly_is_the_recorded_file_of_the_wheels_plotly_js_release():
    readme = (PLOTLY_JS.parent / "README.md").read_text()
    recorded = re.findall(r"^sha256: ([0-9a-f]{64})$", readme, flags=re.M)
    assert len(recorded) == 1
    data = PLOTLY_JS.read_bytes()
    assert hashlib.sha256(data).hexdigest() == recorded[0]
    import plotly

    wheel_js = (Path(plotly.__file__).parent / "package_data" / "plotly.min.js").read_text(encoding="utf-8")
    assert _banner_version(data.decode()) == _banner_version(wheel_js)  # same plotly.js release as the wheel
    assert f"version {_banner_version(wheel_js)} " in readme
    assert data.decode().startswith("/**\n* plotly.js (cartesian - minified) v")
    assert (PLOTLY_JS.parent / "LICENSE").read_text().startswith("MIT License")


def test_page_embeds_the_cartesian_bundle_once(run_dir, tmp_path):
    out = tmp_path / "page"
    assert sa_qd_main(["explore", str(run_dir), "--out", str(out), "--no-resimulate"]) == 0
    text = (out / "explore.html").read_text()
    assert text.count("plotly.js (cartesian - minified) v") == 1
    assert text.count("* plotly.js v") == 0  # not the full bundle as well
