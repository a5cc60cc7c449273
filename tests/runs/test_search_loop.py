"""run_search end to end with a cheap deterministic stand-in evaluate function."""

from __future__ import annotations

import io
import json
from dataclasses import replace

import numpy as np
import pytest
from toy_evaluators import fails_on_odd, toy_evaluate  # stdlib-only: spawned workers import it

from sa_qd_master.runs.config import RunConfig
from sa_qd_master.runs.evaluator import EvalOutcome, Evaluator
from sa_qd_master.runs.local_evaluator import InProcessEvaluator
from sa_qd_master.runs.run_dir import RunDir
from sa_qd_master.runs.search_loop import run_search

ALGORITHMS = ["map-elites", "cma-es", "random", "cma-me", "cma-mae"]


def config(alg="map-elites", n=60, **kw) -> RunConfig:
    c = RunConfig(algorithm=alg, evaluations=n, seed=11, checkpoint_every=kw.pop("every", 10))
    return c.with_overrides({"map_elites.n_init": 15, **kw})


def log_ids(run_dir) -> list[int]:
    return [json.loads(line)["id"] for line in (run_dir / "evaluations.jsonl").read_text().splitlines()]


def archive_rows(run_dir) -> list[tuple]:
    with np.load(run_dir / "archive.npz", allow_pickle=False) as z:
        d = {k: z[k] for k in ("index", "eval_id", "objective")}
    order = np.argsort(d["index"])
    return [(int(d["index"][i]), int(d["eval_id"][i]), float(d["objective"][i])) for i in order]


def serial() -> InProcessEvaluator:
    return InProcessEvaluator(toy_evaluate, n_procs=0)


def pool(n=2, fn=toy_evaluate) -> InProcessEvaluator:
    return InProcessEvaluator(fn, n_procs=n, mp_context="fork", in_flight_per_proc=2)


class CrashAfter:
    """Delivers ``n`` outcomes, then raises KeyboardInterrupt (a simulated crash); the
    outcomes of one poll beyond ``n`` are dropped, as if lost with the process."""

    def __init__(self, inner: Evaluator, n: int) -> None:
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


class Noisy:
    """Wraps an evaluator; echoes every outcome with a foreign run id, then a duplicate,
    and invents an outcome for an id that was never issued."""

    def __init__(self, inner: Evaluator) -> None:
        self.inner = inner

    def capacity(self) -> int:
        return self.inner.capacity()

    def submit(self, eval_id, scenario, options) -> None:
        self.inner.submit(eval_id, scenario, options)

    def poll(self, timeout_s):
        out = []
        for o in self.inner.poll(timeout_s):
            out += [replace(o, run_id="someone-else"), o, o,
                    replace(o, eval_id=10**6, assessment=99.0)]
        return out


class FailFirstAttempt:
    """Every id's first outcome is a transport failure (ok=False)."""

    def __init__(self, inner: Evaluator) -> None:
        self.inner, self.seen = inner, set()

    def capacity(self) -> int:
        return self.inner.capacity()

    def submit(self, eval_id, scenario, options) -> None:
        self.inner.submit(eval_id, scenario, options)

    def poll(self, timeout_s):
        out = []
        for o in self.inner.poll(timeout_s):
            if o.eval_id not in self.seen:
                self.seen.add(o.eval_id)
                o = EvalOutcome.failure(o.eval_id, o.run_id, "lost in transport", worker_id="w9")
            out.append(o)
        return out


@pytest.mark.parametrize("alg", ALGORITHMS)
def test_every_algorithm_exactly_k_unique(tmp_path, alg):
    with pool() as ev:
        s = run_search(config(alg, n=75), ev, tmp_path / "run", progress=False, plots=False)
    assert s.evaluations == 75
    ids = log_ids(tmp_path / "run")
    assert sorted(ids) == list(range(75)) and len(ids) == 75
    rd = RunDir(tmp_path / "run")
    assert rd.load_config() == config(alg, n=75)
    assert rd.read_progress()[-1]["evaluations"] == 75
    assert (tmp_path / "run" / "archive.csv").exists() and (tmp_path / "run" / "elites.csv").exists()


@pytest.mark.parametrize("alg", ["cma-es", "random", "cma-me", "cma-mae"])
def test_sync_same_seed_same_archive_with_pool(tmp_path, alg):
    runs = []
    for k in range(2):
        with pool(n=2) as ev:
            run_search(config(alg, n=90), ev, tmp_path / f"r{k}", progress=False, plots=False)
        runs.append(archive_rows(tmp_path / f"r{k}"))
    assert runs[0] == runs[1]


def test_map_elites_same_seed_same_archive_serial(tmp_path):
    for k in range(2):
        run_search(config(n=90), serial(), tmp_path / f"r{k}", progress=False, plots=False)
    assert archive_rows(tmp_path / "r0") == archive_rows(tmp_path / "r1")
    lines = [(tmp_path / f"r{k}" / "evaluations.jsonl").read_text().splitlines() for k in range(2)]
    params = [[json.loads(x)["params"] for x in ls] for ls in lines]
    assert params[0] == params[1]


@pytest.mark.parametrize("alg, every, crash_at, evaluator", [
    ("map-elites", 10, 37, "serial"),
    ("map-elites", 1000, 23, "serial"),  # only the initial checkpoint: replay everything
    ("cma-es", 7, 41, "pool"),
    ("cma-me", 9, 30, "pool"),
    ("cma-mae", 9, 30, "serial"),
    ("random", 5, 33, "pool"),
], ids=["me-ckpt10", "me-no-ckpt", "cmaes", "cmame", "cmamae", "random"])
def test_resume_after_crash(tmp_path, alg, every, crash_at, evaluator):
    make = serial if evaluator == "serial" else pool
    cfg = config(alg, n=80, every=every)
    run = tmp_path / "run"
    with make() as ev, pytest.raises(KeyboardInterrupt):
        run_search(cfg, CrashAfter(ev, crash_at), run, progress=False, plots=False)
    assert len(log_ids(run)) == crash_at
    with make() as ev:
        s = run_search(cfg, ev, run, resume=True, progress=False, plots=False)
    ids = log_ids(run)
    assert len(ids) == len(set(ids)) == 80 and sorted(ids) == list(range(80))
    assert s.evaluations == 80 and s.resumed
    assert s.replayed == crash_at  # the search is rebuilt from the whole log (no pickled search)
    progress = RunDir(run).read_progress()
    assert [r["evaluations"] for r in progress] == list(range(1, 81))
    # Resuming gives the very archive of an uninterrupted run (serial MAP-Elites: same
    # ask/tell interleaving; synchronous algorithms: any interleaving).
    with make() as ev:
        run_search(cfg, ev, tmp_path / "ref", progress=False, plots=False)
    assert archive_rows(run) == archive_rows(tmp_path / "ref")


def test_resume_repairs_torn_log_line(tmp_path):
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_search(config(n=40, every=100), CrashAfter(serial(), 12), run, progress=False,
                   plots=False)
    with open(run / "evaluations.jsonl", "a") as fh:
        fh.write('{"id": 12, "run_id": "x", "assess')  # crash mid-write
    s = run_search(None, serial(), run, resume=True, progress=False, plots=False)
    ids = log_ids(run)
    assert s.evaluations == 40 and sorted(ids) == list(range(40))


def test_foreign_duplicate_and_unknown_outcomes_ignored(tmp_path):
    s = run_search(config(n=30), Noisy(serial()), tmp_path / "run", progress=False, plots=False)
    ids = log_ids(tmp_path / "run")
    assert sorted(ids) == list(range(30))
    assert s.ignored == 3 * 30  # foreign run id, duplicate, unknown id, per evaluation
    assert max(json.loads(x)["assessment"] for x in
               (tmp_path / "run" / "evaluations.jsonl").read_text().splitlines()) < 99.0


def test_failed_outcomes_resubmitted_same_id_and_params(tmp_path):
    s = run_search(config(n=25).with_overrides({"dispatch.max_retries": 1}),
                   FailFirstAttempt(serial()), tmp_path / "run", progress=False, plots=False)
    assert s.retries == 25 and s.evaluations == 25
    recs = [json.loads(x) for x in (tmp_path / "run" / "evaluations.jsonl").read_text().splitlines()]
    assert sorted(r["id"] for r in recs) == list(range(25))
    assert all(r["attempts"] == 2 for r in recs)


def test_too_many_failures_abort_then_resume(tmp_path):
    run = tmp_path / "run"
    cfg = config("random", n=30).with_overrides({"dispatch.max_retries": 2})
    with pytest.raises(RuntimeError, match=r"evaluation \d+ failed 3 times.*simulated worker bug"):
        run_search(cfg, InProcessEvaluator(fails_on_odd, n_procs=0), run, progress=False,
                   plots=False)
    assert RunDir(run).read_checkpoint()["n_recorded"] == len(log_ids(run))
    s = run_search(cfg, serial(), run, resume=True, progress=False, plots=False)
    assert sorted(log_ids(run)) == list(range(30)) and s.evaluations == 30


def test_malformed_outcome_is_a_failure(tmp_path):
    def fn(scenario, options):  # serial mode: no pickling needed
        return {"assessment": 3.0, "measures": {"goal_distance": 0.1}}

    with pytest.raises(RuntimeError, match="missing"):
        run_search(config(n=5).with_overrides({"dispatch.max_retries": 0}),
                   InProcessEvaluator(fn, n_procs=0), tmp_path / "run", progress=False,
                   plots=False)


def test_run_dir_guard_and_resume_config_check(tmp_path):
    run = tmp_path / "run"
    run_search(config(n=10), serial(), run, progress=False, plots=False)
    with pytest.raises(FileExistsError):
        run_search(config(n=10), serial(), run, progress=False, plots=False)
    with pytest.raises(ValueError, match="evaluations"):
        run_search(config(n=20), serial(), run, resume=True, progress=False, plots=False)
    # Finished run: resume is a no-op that still reports the summary.
    s = run_search(config(n=10).with_overrides({"dispatch.max_retries": 7}), serial(), run,
                   resume=True, progress=False, plots=False)
    assert s.evaluations == 10 and sorted(log_ids(run)) == list(range(10))


def test_log_record_fields(tmp_path):
    run_search(config(n=5), serial(), tmp_path / "run", progress=False, plots=False)
    rec = json.loads((tmp_path / "run" / "evaluations.jsonl").read_text().splitlines()[0])
    assert set(rec) >= {"id", "run_id", "issued_before_tell", "params", "scenario", "assessment",
                        "measures", "clipped", "reached", "collided", "worker", "bag_path",
                        "timings"}
    assert set(rec["measures"]) == {"goal_distance", "human_variation"}
    assert rec["scenario"]["human_goal"] == 0 and len(rec["params"]) == 9


def test_summary_line_and_plots(tmp_path):
    out = io.StringIO()
    s = run_search(config("map-elites", n=40).with_overrides({"space": "obstacle"}), serial(),
                   tmp_path / "run", progress=True, stream=out, plots=True)
    assert "40 evaluations" in out.getvalue() and "coverage" in out.getvalue()
    assert s.space == "obstacle"
    assert (tmp_path / "run" / "heatmap.png").stat().st_size > 0
    assert (tmp_path / "run" / "qd_score.png").stat().st_size > 0


def test_spawn_pool_default_context(tmp_path):
    with InProcessEvaluator(toy_evaluate, n_procs=2) as ev:
        assert ev.mp_context == "spawn"
        s = run_search(config("random", n=12), ev, tmp_path / "run", progress=False, plots=False)
    assert s.evaluations == 12


def test_core_imports_no_rclpy_and_light_worker_module():
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    code = (
        "import sys\n"
        "import sa_qd_master.runs.local_evaluator\n"
        "assert 'ribs' not in sys.modules, 'local_evaluator must stay light for spawned workers'\n"
        "import sa_qd_master.runs.search_loop, sa_qd_master.runs.run_dir, sa_qd_master.runs.plots, "
        "sa_qd_master.search.map_elites, sa_qd_master.search.cma_es, sa_qd_master.search.random_search, "
        "sa_qd_master.search.pyribs_emitters\n"
        "assert 'rclpy' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=root,
                   env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"})
