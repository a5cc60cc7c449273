"""Progress of a running search on a terminal: one ``\\r``-rewritten line."""

from __future__ import annotations

import sys
import time
from collections import deque
from typing import IO

__all__ = ["ProgressLine"]


class ProgressLine:
    """A one-line progress display on a TTY (``\\r``-rewritten); silent otherwise.

    Args:
        total: Budget (evaluations).
        stream: Where to write (default stderr).
        enabled: None = only if ``stream`` is a TTY.
        min_interval_s: Minimum time between redraws [s].
    """

    def __init__(self, *, total: int, stream: IO[str] | None = None, enabled: bool | None = None,
                 min_interval_s: float = 0.25) -> None:
        self.total = int(total)
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.enabled = bool(isatty()) if enabled is None else enabled
        self.min_interval_s = float(min_interval_s)
        self._last_draw = 0.0
        self._window: deque[tuple[float, int]] = deque(maxlen=50)
        self._width = 0

    def update(self, done: int, cov: float, qd: float, *, force: bool = False) -> None:
        """Redraw with ``done`` evaluations, coverage in [0, 1] and QD-score."""
        now = time.monotonic()
        self._window.append((now, done))
        if not self.enabled or (not force and now - self._last_draw < self.min_interval_s):
            return
        self._last_draw = now
        (t0, n0), (t1, n1) = self._window[0], self._window[-1]
        rate = (n1 - n0) / (t1 - t0) if t1 > t0 else 0.0
        frac = done / self.total if self.total else 1.0
        bar = "#" * int(20 * frac) + "-" * (20 - int(20 * frac))
        text = (f"[{bar}] {done}/{self.total} {rate:6.1f} eval/s  coverage {100 * cov:5.1f}%  "
                f"QD {qd:10.1f}")
        pad = max(0, self._width - len(text))
        self._width = len(text)
        self.stream.write("\r" + text + " " * pad)
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled and self._width:
            self.stream.write("\n")
            self.stream.flush()
            self._width = 0


