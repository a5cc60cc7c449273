"""JSON from untrusted sources, parsed within bounds (pure, no ROS).

``json.loads`` recurses once per nesting level (a 100,000-deep ``[[[...`` is a
RecursionError traceback), builds arbitrarily large integers (``10**400`` overflows every
float conversion later) and reads files of any size into memory. :func:`loads_bounded`
checks the size, the nesting depth (with a linear scan before parsing) and the length of
integer literals first, and raises ``ValueError`` with a readable message instead.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["MAX_DEPTH", "MAX_INT_DIGITS", "load_file_bounded", "loads_bounded"]

#: Deepest nesting accepted (scenarios and options nest 3 levels).
MAX_DEPTH = 32
#: Longest integer literal accepted (int64 has 19 digits).
MAX_INT_DIGITS = 30

_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)


def nesting_depth(text: str) -> int:
    """Deepest ``[`` / ``{`` nesting of a JSON text (brackets inside strings not counted)."""
    b = np.frombuffer(_STRING.sub('""', text).encode("utf-8", "replace"), dtype=np.uint8)
    step = np.isin(b, (ord("["), ord("{"))).astype(np.int64) - np.isin(b, (ord("]"), ord("}")))
    return int(np.cumsum(step).max()) if step.size else 0


def _parse_int(token: str) -> int:
    if len(token.lstrip("-")) > MAX_INT_DIGITS:
        raise ValueError(f"an integer of {len(token.lstrip('-'))} digits (at most {MAX_INT_DIGITS})")
    return int(token)


def loads_bounded(text: str, *, what: str, max_chars: int, max_depth: int = MAX_DEPTH) -> Any:
    """``json.loads(text)`` within bounds.

    Raises:
        ValueError: longer than ``max_chars``, nested deeper than ``max_depth``, an integer
            literal longer than :data:`MAX_INT_DIGITS`, or invalid JSON; the message starts
            with ``what``. (NaN / Infinity literals parse; the fields' own checks refuse them
            by name.)
    """
    if len(text) > max_chars:
        raise ValueError(f"{what}: {len(text)} characters (at most {max_chars})")
    depth = nesting_depth(text)
    if depth > max_depth:
        raise ValueError(f"{what}: nested {depth} levels deep (at most {max_depth})")
    try:
        return json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{what}: invalid JSON: {exc}") from None
    except (ValueError, RecursionError) as exc:
        raise ValueError(f"{what}: {exc}") from None


def load_file_bounded(path: str | os.PathLike[str], *, what: str, max_bytes: int,
                      max_depth: int = MAX_DEPTH) -> Any:
    """Read and parse a JSON file, refusing it by its size before reading it.

    Raises:
        OSError: cannot be read. ValueError: see :func:`loads_bounded` (or larger than
            ``max_bytes``, not UTF-8).
    """
    size = os.path.getsize(path)
    if size > max_bytes:
        raise ValueError(f"{what}: {size} bytes (at most {max_bytes})")
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what}: not UTF-8 text: {exc}") from None
    return loads_bounded(text, what=what, max_chars=max_bytes, max_depth=max_depth)
