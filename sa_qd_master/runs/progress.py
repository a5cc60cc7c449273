"""Progress of a running search: on a terminal one ``\\r``-rewritten line; elsewhere (compose
logs, nohup, CI) a line every few seconds with rate, coverage, QD-score and ETA. Display only:
nothing here feeds back into the search."""

from __future__ import annotations

import sys
import time
from collections import deque
from collections.abc import Callable
from typing import IO

__all__ = ["ProgressLine"]


class ProgressLine:
    """Progress: a one-line display on a TTY (``\\r``-rewritten); elsewhere (compose logs,
    nohup, CI) one line every ``interval_s``. Either way ``sink`` (e.g. ``/rosout``) gets
    that periodic line.

    Args:
        total: Budget (evaluations).
        stream: Where to write (default stderr).
        enabled: None = on (live line if ``stream`` is a TTY, periodic lines otherwise).
        min_interval_s: Minimum time between redraws of the live line [s].
        interval_s: Time between periodic lines [s].
        sink: Called with every periodic line.
    """

    def __init__(self, *, total: int, stream: IO[str] | None = None, enabled: bool | None = None,
                 min_interval_s: float = 0.25, interval_s: float = 10.0,
                 sink: Callable[[str], None] | None = None) -> None:
        self.total = int(total)
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.tty = bool(isatty())
        self.enabled = True if enabled is None else enabled
        self.min_interval_s = float(min_interval_s)
        self.interval_s = float(interval_s)
        self.sink = sink
        self._last_draw = 0.0
        self._last_line = time.monotonic()
        self._window: deque[tuple[float, int]] = deque(maxlen=50)
        self._width = 0

    def update(self, done: int, cov: float, qd: float, *, force: bool = False) -> None:
        """Redraw with ``done`` evaluations, coverage in [0, 1] and QD-score."""
        now = time.monotonic()
        self._window.append((now, done))
        if not self.enabled:
            return
        (t0, n0), (t1, n1) = self._window[0], self._window[-1]
        rate = (n1 - n0) / (t1 - t0) if t1 > t0 else 0.0
        frac = done / self.total if self.total else 1.0
        if now - self._last_line >= self.interval_s:
            self._last_line = now
            left = max(0, self.total - done)
            eta = "?" if rate <= 0 else time.strftime("%H:%M:%S", time.gmtime(left / rate))
            line = (f"progress: {done}/{self.total} ({100 * frac:.0f}%), {rate:.2f} eval/s, coverage "
                    f"{100 * cov:.1f}%, QD-score {qd:.1f}, ETA {eta}")
            if self.sink is not None:
                self.sink(line)
            if not self.tty:
                self.stream.write(line + "\n")
                self.stream.flush()
        if not self.tty or (not force and now - self._last_draw < self.min_interval_s):
            return
        self._last_draw = now
        bar = "#" * int(20 * frac) + "-" * (20 - int(20 * frac))
        text = (f"[{bar}] {done}/{self.total} {rate:6.1f} eval/s  coverage {100 * cov:5.1f}%  "
                f"QD {qd:10.1f}")
        pad = max(0, self._width - len(text))
        self._width = len(text)
        self.stream.write("\r" + text + " " * pad)
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled and self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()
            self._width = 0
