"""Run directory files, archive helpers and plots."""

from __future__ import annotations

import dataclasses
import json
import pickle

import numpy as np
import pandas as pd
import pytest

from sa_qd_master.runs.config import RunConfig
from sa_qd_master.runs.evaluation_record import EvaluationRecord, RecordError
from sa_qd_master.runs.plots import plot_archive_heatmap, plot_qd_curves
from sa_qd_master.runs.run_dir import RunDir
from sa_qd_master.search.archive import archive_add, coverage, elites_frame, load_archive, make_archive, qd_score
from sa_qd_master.search.spaces import make_space


def filled_archive(space_name="distance-variation"):
    space = make_space(space_name)
    a = make_archive(space, seed=0)
    rng = np.random.default_rng(0)
    for i in range(50):
        p = rng.uniform(space.encoding.lower, space.encoding.upper)
        m = rng.uniform([lo for lo, _ in space.ranges], [hi for _, hi in space.ranges])
        archive_add(a, i, p, float(rng.uniform(2, 10)), m)
    return space, a


def test_metrics_qd_score_is_sum_of_elites():
    _, a = filled_archive()
    assert qd_score(a) == pytest.approx(a.data("objective").sum())
    assert coverage(a) == pytest.approx(len(a) / (25 * 100))


def record(i: int) -> EvaluationRecord:
    return EvaluationRecord(id=i, run_id="r", issued_before_tell=i + 1, params=(1.0, 2.5),
                            scenario={"goals": [[0.1, 0.1]]}, assessment=3.5, measures={"m": 0.1})


def test_record_line_round_trip_and_field_order():
    rec = record(4)
    line = rec.to_line()
    assert line.startswith('{"id":4,"run_id":"r","issued_before_tell":5,"params":[1.0,2.5],')
    assert EvaluationRecord.from_dict(json.loads(line)) == rec


@pytest.mark.parametrize(("key", "value", "match"), [
    ("id", "7", "expected an integer"), ("assessment", None, "expected a finite number"),
    ("measures", {"m": "x"}, "expected a finite number"), ("params", 3, "not iterable"),
])
def test_record_rejects_bad_fields(key, value, match):
    d = record(0).to_dict()
    d[key] = value
    with pytest.raises(RecordError, match=match):
        EvaluationRecord.from_dict(d)


def test_record_missing_field_is_named():
    d = record(0).to_dict()
    del d["scenario"]
    with pytest.raises(RecordError, match="scenario"):
        EvaluationRecord.from_dict(d)


def test_log_append_and_torn_line(tmp_path):
    rd = RunDir(tmp_path)
    rd.init(RunConfig(evaluations=5))
    for i in range(3):
        rd.append_evaluation(record(i))
    rd.close()
    with open(rd.log_path, "a") as fh:
        fh.write('{"id":3,"run_id"')
    assert [r.id for r in rd.read_evaluations()] == [0, 1, 2]
    assert rd.log_path.read_text().endswith('"run_id"')  # not repaired yet
    rd.read_evaluations(repair=True)
    assert rd.log_path.read_text().endswith("\n")
    rd.append_evaluation(record(3))
    assert [r.id for r in rd.read_evaluations()] == [0, 1, 2, 3]
    assert rd.read_evaluations()[1] == record(1)
    rd.close()


def test_corrupt_middle_line_raises(tmp_path):
    rd = RunDir(tmp_path)
    rd.log_path.write_text(record(0).to_line() + '{bad\n' + record(2).to_line())
    with pytest.raises(ValueError, match="line 2"):
        rd.read_evaluations()


def test_init_refuses_existing_run(tmp_path):
    rd = RunDir(tmp_path / "r")
    rd.init(RunConfig())
    with pytest.raises(FileExistsError):
        rd.init(RunConfig())
    assert rd.load_config() == RunConfig()


def test_checkpoint_atomic_and_versioned(tmp_path):
    rd = RunDir(tmp_path)
    rd.write_checkpoint({"run_id": "r", "n_recorded": 3})
    assert rd.read_checkpoint()["n_recorded"] == 3
    assert not list(tmp_path.glob("*.tmp"))
    rd.checkpoint_path.write_text(json.dumps({"format": 999}))
    with pytest.raises(ValueError, match="format"):
        rd.read_checkpoint()
    rd.checkpoint_path.write_bytes(pickle.dumps({"format": 2}))  # a pickle is never loaded
    with pytest.raises(ValueError, match=r"not UTF-8|invalid JSON"):
        rd.read_checkpoint()


def test_save_archive_files(tmp_path):
    space, a = filled_archive()
    rd = RunDir(tmp_path)
    rd.save_archive(a, space, {0: "/bags/0", 7: None})
    assert not (tmp_path / "archive.pkl").exists() and not list(tmp_path.glob("*.tmp"))
    b = load_archive(tmp_path / "archive.npz", space)
    for key in ("index", "eval_id", "objective", "measures", "solution"):
        order_a, order_b = np.argsort(a.data("index")), np.argsort(b.data("index"))
        np.testing.assert_array_equal(b.data(key)[order_b], a.data(key)[order_a])
    assert coverage(b) == coverage(a) and qd_score(b) == qd_score(a)
    csv = pd.read_csv(tmp_path / "archive.csv")
    assert {"solution_0", "objective", "measures_0", "measures_1", "index", "eval_id"} <= set(csv.columns)
    elites = pd.read_csv(tmp_path / "elites.csv", keep_default_na=False)
    assert list(elites.columns[:5]) == ["index", "eval_id", "objective", "goal_distance", "human_variation"]
    assert len(elites) == len(a) == len(elites_frame(a, space))
    assert set(elites["bag_path"]) <= {"", "/bags/0"}


def test_progress_rows(tmp_path):
    rd = RunDir(tmp_path)
    rd.reset_progress()
    for n in range(1, 4):
        rd.append_progress({"evaluations": n, "coverage": 0.1 * n, "qd_score": 2.0 * n,
                            "num_elites": n, "elapsed_s": 0.5})
    rd.flush()
    rows = rd.read_progress()
    assert [r["evaluations"] for r in rows] == [1, 2, 3] and rows[2]["qd_score"] == 6.0
    rd.reset_progress(rows[:1])
    assert len(rd.read_progress()) == 1
    rd.close()


@pytest.mark.parametrize("space_name", ["distance-rationality", "obstacle"])
def test_heatmap_png(tmp_path, space_name):
    space, a = filled_archive(space_name)
    out = plot_archive_heatmap(a, space, tmp_path / "h.png", title=space_name)
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_qd_curves_png(tmp_path):
    rd = RunDir(tmp_path)
    rd.reset_progress([{"evaluations": n, "coverage": 0.0, "qd_score": float(n), "num_elites": n,
                        "elapsed_s": 0.0} for n in range(1, 20)])
    out = plot_qd_curves({"a": rd.progress_path, "b": rd.progress_path}, tmp_path / "q.png")
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_record_outcome_and_stepping_round_trip():
    rec = dataclasses.replace(record(3), outcome="timeout-wrong-goal",
                              stepping={"ticks": 400, "commands": 317, "ticks_without_command": 83})
    back = EvaluationRecord.from_dict(json.loads(rec.to_line()))
    assert back == rec
    old = json.loads(record(3).to_line())
    del old["outcome"], old["stepping"]  # a line written before these fields
    assert EvaluationRecord.from_dict(old).outcome == "" and EvaluationRecord.from_dict(old).stepping == {}


def test_elites_csv_has_the_outcome(tmp_path):
    space, a = filled_archive()
    rd = RunDir(tmp_path)
    ids = [int(i) for i in a.data("eval_id")]
    classes = ("reached", "collision", "timeout-stall")
    for i in ids[:3]:
        rd.append_evaluation(dataclasses.replace(record(i), outcome=classes[i % 3]))
    rd.save_archive(a, space, {})
    for i in ids[3:5]:  # after the first save: kept by append_evaluation
        rd.append_evaluation(dataclasses.replace(record(i), outcome="timeout"))
    rd.save_archive(a, space, {})
    rd.close()
    elites = pd.read_csv(tmp_path / "elites.csv", keep_default_na=False)
    got = dict(zip(elites["eval_id"], elites["outcome"], strict=True))
    assert [got[i] for i in ids[:5]] == [classes[i % 3] for i in ids[:3]] + ["timeout", "timeout"]
    assert all(got[i] == "" for i in ids[5:])
