"""Progress without a terminal: a line every interval with rate, coverage, QD-score, ETA; a sink
gets the same lines (the master passes /rosout); on a TTY the live line, no periodic lines."""

from __future__ import annotations

import io

from sa_qd_master.runs.progress import ProgressLine


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_periodic_lines_without_tty():
    out, seen = io.StringIO(), []
    bar = ProgressLine(total=100, stream=out, interval_s=0.0, sink=seen.append)
    bar.update(10, 0.05, 12.5)
    bar.update(20, 0.10, 30.0)
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in out.getvalue()
    assert lines[-1].startswith("progress: 20/100 (20%), ") and "eval/s" in lines[-1]
    assert "coverage 10.0%" in lines[-1] and "QD-score 30.0" in lines[-1] and "ETA " in lines[-1]
    assert seen == lines


def test_interval_and_tty():
    out = io.StringIO()
    bar = ProgressLine(total=10, stream=out, interval_s=3600)
    bar.update(1, 0.0, 0.0)
    assert out.getvalue() == ""
    tty, seen = _Tty(), []
    live = ProgressLine(total=10, stream=tty, interval_s=0.0, sink=seen.append)
    live.update(5, 0.5, 1.0, force=True)
    live.close()
    assert tty.getvalue().startswith("\r[") and "progress:" not in tty.getvalue()
    assert len(seen) == 1 and seen[0].startswith("progress: 5/10")
    assert ProgressLine(total=10, stream=io.StringIO(), enabled=False).enabled is False
