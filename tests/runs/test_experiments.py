"""``sa-qd experiment`` and ``sa-qd report``: a CI-sized smoke run of both experiments.

One module fixture runs, with the local transport and tiny budgets at 10 Hz:
an interrupted table1 trial (KeyboardInterrupt after 17 of 30 evaluations), then
``experiment table1`` (2 trials x MAP-Elites, random, CMA-ES x 2 spaces; resumes the
interrupted trial), the same command again (everything skipped), ``experiment obstacle``
(30 evaluations per policy) and ``report`` over both directories.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sa_qd_master.cli import main as cli
from sa_qd_master.report import builder as rp
from sa_qd_master.runs import experiments as ex
from sa_qd_master.runs.config import load_config
from sa_qd_master.runs.local_evaluator import InProcessEvaluator
from sa_qd_worker.sim.episode import evaluate_scenario

pytestmark = pytest.mark.slow

ALGS = ["map-elites", "random", "cma-es"]
SPACES = ["distance-variation-2g", "distance-rationality-2g"]
N = 30
CRASH_AT = 17
TABLE1 = ["experiment", "table1", "--trials", "2", "--evaluations", str(N), "--algorithms", *ALGS,
          "--spaces", *SPACES, "--procs", "1", "--rate", "10", "--set", "map_elites.n_init=10", "--no-plots"]
OBSTACLE = ["experiment", "obstacle", "--evaluations", str(N), "--procs", "1", "--rate", "10",
            "--set", "map_elites.n_init=10"]


class CrashAfter:
    """Delivers ``n`` outcomes, then raises KeyboardInterrupt (a simulated Ctrl-C)."""

    def __init__(self, inner, n: int) -> None:
        self.inner, self.n, self.delivered = inner, n, 0

    def capacity(self) -> int:
        return self.inner.capacity()

    def submit(self, eval_id, scenario, options) -> None:
        self.inner.submit(eval_id, scenario, options)

    def poll(self, timeout_s):
        if self.delivered >= self.n:
            raise KeyboardInterrupt
        out = self.inner.poll(timeout_s)[: self.n - self.delivered]
        self.delivered += len(out)
        return out


def sa_qd(*argv: str) -> tuple[int, str]:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = cli.main(list(argv))
    return rc, buf.getvalue()


def file_state(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(root.rglob("*")) if p.name in ("evaluations.jsonl", "archive.npz", "checkpoint.json")}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    root = tmp_path_factory.mktemp("exp")
    t1, ob, out = root / "table1", root / "obstacle", root / "report"
    s = {"root": root, "t1": t1, "ob": ob, "out": out}
    # 1. An interrupted trial: the first of the plan, killed after CRASH_AT evaluations.
    plan = ex.plan_table1(out=t1, trials=1, evaluations=N, algorithms=["map-elites"], spaces=SPACES[:1],
                          rate_hz=10.0, overrides=["map_elites.n_init=10"])
    crashed = plan.run_dir(plan.trials[0])
    with InProcessEvaluator(evaluate_scenario, n_procs=0) as ev, pytest.raises(KeyboardInterrupt):
        ex.run_plan(plan, lambda: CrashAfter(ev, CRASH_AT), stream=io.StringIO(), plots=False)
    s["crashed"] = crashed
    s["crashed_status"] = ex.trial_status(crashed, plan.trials[0].config)
    # 2. The experiment; 3. the same command again; 4. the obstacle study; 5. the report.
    s["run1"] = sa_qd(*TABLE1, "--out", str(t1))
    s["state1"] = file_state(t1)
    s["run2"] = sa_qd(*TABLE1, "--out", str(t1))
    s["state2"] = file_state(t1)
    s["obstacle"] = sa_qd(*OBSTACLE, "--out", str(ob))
    s["report"] = sa_qd("report", str(t1), str(ob), "--out", str(out), "--classify-max", "10")
    s["md"] = (out / "report.md").read_text()
    return s


# --- experiment --------------------------------------------------------------------------

def test_interrupted_trial_resumes(smoke):
    st = smoke["crashed_status"]
    assert st.state == "unfinished" and st.recorded == CRASH_AT
    rc, text = smoke["run1"]
    assert rc == 0, text
    assert f"resumed at {CRASH_AT}/{N}" in text
    ids = [json.loads(x)["id"] for x in (smoke["crashed"] / "evaluations.jsonl").read_text().splitlines()]
    assert sorted(ids) == list(range(N))


def test_table1_runs_every_trial_with_seed_per_trial(smoke):
    _, text = smoke["run1"]
    lines = [x for x in text.splitlines() if re.match(r"\[\s*\d+/12\]", x)]
    assert len(lines) == 12  # one line per trial
    for space in SPACES:
        for alg in ALGS:
            for i in range(2):
                run = smoke["t1"] / space / alg / f"trial-{i}"
                cfg = load_config(run / "config.toml")
                assert cfg.seed == i and cfg.algorithm == alg and cfg.evaluations == N and cfg.rate_hz == 10.0
                assert ex.trial_status(run, cfg).state == "done"
    assert "coverage [%]" in text and "QD-score [s]" in text  # the final table
    plan = ex.read_plan_file(smoke["t1"])["table1"]
    assert len(plan["trial"]) == 12 and plan["evaluations"] == N and plan["set"] == ["map_elites.n_init=10"]


def test_finished_trials_are_not_redone(smoke):
    rc, text = smoke["run2"]
    assert rc == 0, text
    lines = [x for x in text.splitlines() if re.match(r"\[\s*\d+/12\]", x)]
    assert len(lines) == 12 and all("finished before, skipped" in x for x in lines)
    assert smoke["state1"] == smoke["state2"] and smoke["state1"]


def test_resume_dry_run_and_conflicting_plan(smoke):
    rc, text = sa_qd("experiment", "resume", str(smoke["t1"]), "--dry-run")
    assert rc == 0 and text.count("finished: would be skipped") == 12
    assert "evaluations still to run: 0" in text
    buf = io.StringIO()
    with contextlib.redirect_stderr(buf):
        rc, _ = sa_qd(*TABLE1[:5], str(N + 1), *TABLE1[6:], "--out", str(smoke["t1"]))
    assert rc == 2 and "evaluations" in buf.getvalue()


def test_obstacle_one_run_per_policy(smoke):
    rc, text = smoke["obstacle"]
    assert rc == 0, text
    for policy in ex.OBSTACLE_POLICIES:
        run = smoke["ob"] / "obstacle-1g" / f"map-elites-{policy}" / "trial-0"
        assert "obstacle" in (run / "config.toml").read_text()
        assert f'policy = "{policy}"' in (run / "config.toml").read_text()
        assert len((run / "evaluations.jsonl").read_text().splitlines()) == N


def test_labels_and_plan_errors():
    assert ex.parse_space_label("distance-variation-3g") == ("distance-variation", 3)
    assert ex.parse_space_label("obstacle") == ("obstacle", 1)
    with pytest.raises(ex.ConfigError, match="goals"):
        ex.parse_space_label("distance-variation-1g")
    with pytest.raises(ex.ConfigError, match="algorithms"):
        ex.plan_table1(out="x", algorithms=["nope"])
    with pytest.raises(ex.ConfigError, match="--set seed"):
        ex.plan_table1(out="x", overrides=["seed=3"])
    plan = ex.plan_table1(out="x", first_trial=3, trials=2)
    assert len(plan.trials) == 2 * 3 * 5 and {t.config.seed for t in plan.trials} == {3, 4}


# --- report ------------------------------------------------------------------------------

def _tables(md: str) -> list[list[list[str]]]:
    tables, cur = [], []
    for line in [*md.splitlines(), ""]:
        if line.startswith("|"):
            cur.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif cur:
            tables.append(cur)
            cur = []
    return tables


def test_report_complete(smoke):
    rc, text = smoke["report"]
    assert rc == 0, text
    md = smoke["md"]
    positions = [md.find(h) for h in rp.SECTIONS]
    assert all(p >= 0 for p in positions) and positions == sorted(positions)
    for table in _tables(md):
        width = len(table[0])
        for row in table:
            assert len(row) == width and all(c for c in row), row
    assert "Two-way ANOVA (QD-score" in md and "Simple main effects" in md and "Bonferroni" in md
    assert "### (a)" in md and "### (b)" in md and "### (c)" in md
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(images) >= 2 + 6 + 2 + 2  # progress, 6 archives, 2 distortion, 2 obstacle
    from matplotlib import image

    for rel in images:
        assert not Path(rel).is_absolute()
        path = smoke["out"] / rel
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert min(image.imread(path).shape[:2]) > 100


def _cell(md: str, row: str, column_prefix: str) -> str:
    for table in _tables(md):
        header = table[0]
        cols = [i for i, h in enumerate(header) if h.startswith(column_prefix)]
        for r in table[2:]:
            if cols and r[0] == row:
                return r[cols[0]]
    raise AssertionError(f"no cell {row!r} / {column_prefix!r}")


def _archive(run: Path) -> pd.DataFrame:
    return pd.read_csv(run / "archive.csv")


def test_report_numbers_match_run_dirs(smoke):
    md = smoke["md"]
    for space, cells, title in (("distance-variation-2g", 25 * 100, "BC1 & BC2, 2 goals: this"),
                                ("distance-rationality-2g", 25 * 101, "BC1 & BC3, 2 goals: this")):
        for alg, row in (("map-elites", "MAP-Elites"), ("random", "Random")):
            cell = _cell(md, row, title)
            m = re.fullmatch(r"([\d.]+) ± ([\d.]+)% / ([\d.]+) ± ([\d.]+) \(n=2\)", cell)
            assert m, cell
            frames = [_archive(smoke["t1"] / space / alg / f"trial-{i}") for i in range(2)]
            cov = np.array([100 * len(f) / cells for f in frames])
            qd = np.array([f["objective"].sum() for f in frames])
            assert abs(float(m.group(1)) - cov.mean()) < 0.006
            assert abs(float(m.group(2)) - cov.std(ddof=1)) < 0.006
            assert abs(float(m.group(3)) - qd.mean()) < 0.051
            assert abs(float(m.group(4)) - qd.std(ddof=1)) < 0.051
    assert "62.8% / 10128" in md  # the paper's number, beside ours
    assert "not directly comparable" in md  # budget 30, not 10,000
    # Obstacle study: coverage per policy from its archive (10 x 100 x 2 cells).
    for policy in ex.OBSTACLE_POLICIES:
        run = smoke["ob"] / "obstacle-1g" / f"map-elites-{policy}" / "trial-0"
        frame = _archive(run)
        cov = _cell(md, policy, "coverage")
        assert abs(float(cov.rstrip("%")) - 100 * len(frame) / 2000) < 0.006
        coll = frame["measures_2"] >= 0.5
        free = frame.loc[~coll, "objective"]
        if len(free):
            t = _cell(md, policy, "mean time to completion")
            assert abs(float(t.split()[0]) - free.mean()) < 0.006


def test_report_replays_name_their_elite(smoke):
    md = smoke["md"]
    data = json.loads((smoke["out"] / "report.json").read_text())
    for tag in ("a-noisy-human", "b-column", "c-blend-collision"):
        assert tag in data["replays"]
        picked = data["replays"][tag]
        if picked is None:
            continue
        assert f"Evaluation id **{picked['eval_id']}** of `{picked['run']}`" in md
        assert (smoke["out"] / "figures" / f"replay_{tag}.png").exists()
        rec = {json.loads(x)["id"]: json.loads(x) for x in (Path(picked["run"]) / "evaluations.jsonl")
               .read_text().splitlines()}[picked["eval_id"]]
        assert rec["assessment"] == pytest.approx(picked["assessment"])  # the re-run reproduces the log
    assert md.count("No elite qualifies") == sum(v is None for k, v in data["replays"].items()
                                                 if k in ("a-noisy-human", "b-column", "c-blend-collision"))


def test_report_with_too_few_trials(tmp_path, smoke):
    one = smoke["t1"] / "distance-variation-2g" / "map-elites" / "trial-0"
    path = rp.build_report([one], tmp_path / "r", replays=False)
    md = path.read_text()
    assert all(h in md for h in rp.SECTIONS)
    assert "not enough groups for a two-way ANOVA" in md


def test_locked_trial_is_left_alone(tmp_path):
    plan = ex.plan_table1(out=tmp_path, trials=1, evaluations=5, algorithms=["random"], spaces=SPACES[:1])
    run_dir = plan.run_dir(plan.trials[0])

    def no_evaluator():
        raise AssertionError("a busy trial must not start an evaluator")

    holder = hold_lock(run_dir)
    try:
        results = ex.run_plan(plan, no_evaluator, stream=io.StringIO())
    finally:
        holder.kill()
        holder.wait()
    assert [r.action for r in results] == ["busy"]
    assert f"in use by pid {holder.pid}" in results[0].detail
    assert ex.trial_status(run_dir, plan.trials[0].config).state == "new"


def hold_lock(run_dir):
    """A child process holding ``run_dir``'s lock (RunDir.lock) until killed."""
    import subprocess
    import sys

    code = ("import sys, time\nfrom sa_qd_master.runs.run_dir import RunDir\n"
            "with RunDir(sys.argv[1]).lock():\n    print('held', flush=True)\n    time.sleep(600)\n")
    proc = subprocess.Popen([sys.executable, "-c", code, str(run_dir)], stdout=subprocess.PIPE)
    assert proc.stdout.readline().strip() == b"held"
    return proc
