"""Issue 15.2-4, 15.6: run directories from elsewhere run no code, the log alone resumes a
run, one writer per run directory, a full disk leaves a consistent, resumable run."""

from __future__ import annotations

import errno
import io
import json
import os
import pickle
import subprocess
import sys
import time

import pytest
from test_search_loop import CrashAfter, archive_rows, config, log_ids, serial

from sa_qd_master.cli.main import main
from sa_qd_master.runs.run_dir import RunDir, RunDirLockedError, RunDirWriteError
from sa_qd_master.runs.search_loop import run_search


class Boom:
    """Unpickling this creates a file: the proof that something was unpickled."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def crashed_run(tmp_path, n=60, crash_at=25, alg="map-elites"):
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_search(config(alg, n=n, every=10), CrashAfter(serial(), crash_at), run, progress=False, plots=False)
    return run


def finish(run, alg="map-elites", n=60):
    return run_search(config(alg, n=n, every=10), serial(), run, resume=True, progress=False, plots=False)


@pytest.mark.parametrize("damage", ["missing", "garbage", "other-format", "legacy-pickle-only"])
def test_resume_rebuilds_from_the_log_alone(tmp_path, caplog, damage):
    run = crashed_run(tmp_path)
    ckpt = RunDir(run).checkpoint_path
    marker = tmp_path / "unpickled"
    if damage == "missing":
        ckpt.unlink()
    elif damage == "garbage":
        ckpt.write_bytes(b"\x00\xff{not json")
    elif damage == "other-format":
        ckpt.write_text(json.dumps({"format": 1, "run_id": "x"}))
    else:
        ckpt.unlink()
        (run / "checkpoint.pkl").write_bytes(pickle.dumps(Boom(marker)))
    with caplog.at_level("WARNING"):
        s = finish(run)
    assert "rebuilding the run from evaluations.jsonl alone" in caplog.text
    assert s.evaluations == 60 and sorted(log_ids(run)) == list(range(60))
    assert not marker.exists()
    run_search(config(n=60, every=10), serial(), tmp_path / "ref", progress=False, plots=False)
    assert archive_rows(run) == archive_rows(tmp_path / "ref")
    assert not list(run.glob("*.tmp"))


def test_report_and_experiment_never_unpickle(tmp_path, capsys):
    run = crashed_run(tmp_path)
    finish(run)
    ref = archive_rows(run)
    marker = tmp_path / "unpickled"
    (run / "archive.npz").unlink()
    (run / "archive.pkl").write_bytes(pickle.dumps(Boom(marker)))  # an old run dir, or a hostile one
    os.utime(run / "archive.pkl")
    from sa_qd_master.runs.experiments import trial_metrics

    m = trial_metrics(run)
    assert m["evaluations"] == 60 and not marker.exists()
    from sa_qd_master.report.discovery import discover

    runs, _ = discover([run])
    assert runs[0].finished and len(runs[0].archive) == len(ref) and not marker.exists()
    assert main(["report", str(run), "--out", str(tmp_path / "report")]) in (0, 1, 2)
    assert not marker.exists()


def test_second_writer_refused_with_the_holders_pid(tmp_path, capsys):
    run = crashed_run(tmp_path)
    code = ("import sys, time\nfrom sa_qd_master.runs.run_dir import RunDir\n"
            "with RunDir(sys.argv[1]).lock():\n    print('held', flush=True)\n    time.sleep(600)\n")
    holder = subprocess.Popen([sys.executable, "-c", code, str(run)], stdout=subprocess.PIPE,
                              env={**os.environ, "PYTHONPATH": os.getcwd()})
    try:
        assert holder.stdout.readline().strip() == b"held"
        before = (run / "evaluations.jsonl").read_bytes()
        with pytest.raises(RunDirLockedError, match=f"in use by pid {holder.pid} on "):
            finish(run)
        rc = main(["master", "--resume", str(run), "--transport", "local", "--procs", "0", "--no-progress"])
        assert rc == 2 and f"in use by pid {holder.pid}" in capsys.readouterr().err
        assert (run / "evaluations.jsonl").read_bytes() == before
    finally:
        holder.kill()
        holder.wait()
    assert finish(run).evaluations == 60  # the dead holder's lock is gone with it (flock)


def _full_disk_after(monkeypatch, target: str, n_ok: int):
    """Make writes of files whose name ends with ``target`` fail with ENOSPC after ``n_ok``
    (half of the failing write reaching the file first, like a real partial write)."""
    import sa_qd_master.runs.evaluation_record as er
    import sa_qd_master.runs.run_dir as rdm

    calls = {"n": 0}
    real_write_line = er.write_line

    def write_line(fh, record):
        calls["n"] += 1
        if calls["n"] > n_ok:
            fh.write(record.to_line()[:40])
            fh.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_write_line(fh, record)

    real_fsync_write = rdm._fsync_write.__wrapped__ if hasattr(rdm._fsync_write, "__wrapped__") else None
    if target == "evaluations.jsonl":
        monkeypatch.setattr(rdm, "write_line", write_line)
    else:
        real_fsync = os.fsync

        def fsync(fd):
            name = os.readlink(f"/proc/self/fd/{fd}")
            if name.endswith(target):
                calls["n"] += 1
                if calls["n"] > n_ok:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            real_fsync(fd)

        monkeypatch.setattr(rdm.os, "fsync", fsync)
    return real_fsync_write


@pytest.mark.parametrize("target,n_ok", [("evaluations.jsonl", 17), ("checkpoint.json.tmp", 0),
                                         ("checkpoint.json.tmp", 2)],
                         ids=["log", "first-checkpoint", "later-checkpoint"])
def test_disk_full_is_a_message_and_resumable(tmp_path, monkeypatch, capsys, target, n_ok):
    run = tmp_path / "run"
    with monkeypatch.context() as m:
        _full_disk_after(m, target, n_ok)
        with pytest.raises(RunDirWriteError, match=r"No space left on device.*free some space, then resume"):
            run_search(config(n=60, every=10), serial(), run, progress=False, plots=False)
    assert not list(run.glob("*.tmp"))
    log = (run / "evaluations.jsonl").read_bytes() if (run / "evaluations.jsonl").exists() else b""
    assert log == b"" or log.endswith(b"\n")  # cut back to the last complete line
    if target == "evaluations.jsonl":
        assert len(log_ids(run)) == n_ok
    s = finish(run)
    assert s.evaluations == 60 and sorted(log_ids(run)) == list(range(60))


def test_disk_full_on_the_cli_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    _full_disk_after(monkeypatch, "evaluations.jsonl", 5)
    rc = main(["master", "--algorithm", "random", "--evaluations", "20", "--out", str(tmp_path / "run"),
               "--transport", "local", "--procs", "0", "--no-progress", "--no-plots"])
    err = capsys.readouterr().err
    assert rc == 2 and "No space left on device" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_rebuild_from_log_time_10k(tmp_path):
    """Measured: rebuilding a 10,000-record run from its log alone (printed with -s)."""
    from sa_qd_master.runs.evaluation_record import read_records
    from sa_qd_master.runs.search_loop import rebuild_search

    cfg = config("map-elites", n=10_000, every=5000)
    run = tmp_path / "run"
    run_search(cfg, serial(), run, progress=False, plots=False)
    t0 = time.perf_counter()
    search = rebuild_search(cfg, read_records(run / "evaluations.jsonl"))
    dt = time.perf_counter() - t0
    print(f"\nrebuild of {search.n_told} records from the log: {dt:.2f} s")
    assert search.n_told == 10_000 and dt < 60
    io.StringIO()
