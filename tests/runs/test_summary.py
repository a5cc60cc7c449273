"""A finished trial's summary reads like its run directory (real episodes, a tiny search)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sa_qd_master.report.discovery import discover
from sa_qd_master.runs.config import RunConfig
from sa_qd_master.runs.local_evaluator import InProcessEvaluator
from sa_qd_master.runs.search_loop import run_search
from sa_qd_master.runs.summary import SUMMARY_FILE, is_summary, read_summary, write_summary
from sa_qd_worker.sim.episode import evaluate_scenario


@pytest.fixture(scope="module")
def run_and_summary(tmp_path_factory):
    base = tmp_path_factory.mktemp("summary")
    run_dir = base / "runs" / "map-elites" / "trial-0"
    cfg = RunConfig(algorithm="map-elites", space="distance-variation", goals=2, evaluations=40, seed=3)
    cfg = cfg.with_overrides({"map_elites.n_init": 20})
    with InProcessEvaluator(evaluate_scenario, n_procs=0) as ev:
        run_search(cfg, ev, run_dir, progress=False, plots=False)
    out = write_summary(run_dir, base / "summaries" / "map-elites" / "trial-0")
    return run_dir, out


def test_summary_holds_data_only_and_no_log(run_and_summary):
    _, out = run_and_summary
    names = sorted(p.name for p in out.iterdir())
    assert names == ["archive.csv", "archive.npz", "config.toml", "elites.csv", "progress.csv", "provenance.json",
                     SUMMARY_FILE]
    sessions = json.loads((out / "provenance.json").read_text())["sessions"]
    assert [s["kind"] for s in sessions] == ["new"] and sessions[0]["libraries"]["ribs"]
    assert is_summary(out)
    s = read_summary(out)
    assert s["evaluations"] == 40 and sum(s["cell_counts"]) == 40


def test_report_discovery_reads_a_summary_like_the_run(run_and_summary):
    run_dir, out = run_and_summary
    (full,), _ = discover([run_dir])
    (summ,), _ = discover([out])
    assert summ.finished and summ.status.recorded == 40
    assert summ.metrics() == full.metrics()
    np.testing.assert_array_equal(summ.cell_counts(), full.cell_counts())
    recs, full_recs = summ.records(), full.records()
    assert sorted(recs) == sorted(full_recs)
    for i, r in recs.items():  # scenarios rebuilt from the parameters are the logged ones
        assert r.scenario == full_recs[i].scenario and r.assessment == full_recs[i].assessment
        assert r.measures == pytest.approx(full_recs[i].measures)  # the axes, as the archive holds them


def test_damaged_summary_is_refused_with_its_name(run_and_summary, tmp_path):
    import shutil

    _, out = run_and_summary
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    (bad / SUMMARY_FILE).write_text('{"format": "other"}')
    with pytest.raises(ValueError, match="summary"):
        read_summary(bad)


def test_report_gives_each_summary_its_wall_time_and_rate(run_and_summary, tmp_path):
    """The provenance table reads the wall time from the summary's progress.csv."""
    import csv
    import re

    from sa_qd_master.report.builder import build_report

    _, out = run_and_summary
    with (out / "progress.csv").open() as f:
        last = list(csv.DictReader(f))[-1]
    wall = float(last["elapsed_s"])
    text = build_report([out], tmp_path / "rep", replays=False).read_text()
    row = next(line for line in text.splitlines() if "trial-0" in line and "finished" in line and "| 40/40 |" in line)
    m = re.search(r"\| (\d+) s \| ([\d.]+) \| ([0-9a-f]{7}(\+dirty)?|sa-qd [^|]+) \| finished", row)
    assert m and int(m.group(1)) == round(wall) and float(m.group(2)) == pytest.approx(40 / wall, rel=0.05, abs=0.06)
    assert "Finished runs: 1, 40 evaluations" in text
