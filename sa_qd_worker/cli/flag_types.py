"""argparse ``type=`` checks of the numeric flags: a bad value is argparse's one-line
usage error (exit 2), never a traceback nor a silently odd run (a negative count, a NaN
or infinite timeout)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["count", "seconds"]


def count(lo: int = 0, hi: int = 10**6) -> Callable[[str], int]:
    """An integer in [lo, hi]."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer in [{lo}, {hi}], got {v}")
        return v

    return parse


def seconds(lo: float = 0.0, hi: float = 7 * 86400.0, *, lo_open: bool = False) -> Callable[[str], float]:
    """A finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(v) or v > hi or v < lo or (lo_open and v == lo):
            raise argparse.ArgumentTypeError(f"expected a finite number in {'(' if lo_open else '['}{lo:g}, "
                                             f"{hi:g}], got {text}")
        return v

    return parse
