"""The markdown document of the report and the formatting of its numbers."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Doc", "fmt_f", "fmt_p", "format_cell", "json_default", "p_relation", "shown"]


class Doc:
    """Lines of markdown; ``doc(*lines)`` appends them."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def __call__(self, *lines: str) -> None:
        self.lines.extend(lines)

    def table(self, header: Sequence[str], rows: Iterable[Sequence[str]]) -> None:
        """A markdown table (empty cells shown as ``-``, ``|`` in a cell as ``/``) and a blank line."""
        self.lines.append("| " + " | ".join(header) + " |")
        self.lines.append("|" + "|".join("---" for _ in header) + "|")
        for r in rows:
            cells = [str(c) if str(c).strip() else "-" for c in r]
            self.lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
        self.lines.append("")

    def text(self) -> str:
        return "\n".join(self.lines).rstrip() + "\n"


def fmt_p(p: float) -> str:
    """A p-value: ``'0.012'``, ``'< 0.001'`` or ``'n/a'``."""
    if p is None or not math.isfinite(p):
        return "n/a"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def p_relation(p: float) -> str:
    """``'= 0.012'`` or ``'< 0.001'``: a p-value after the letter p."""
    text = fmt_p(p)
    return text if text.startswith("<") else f"= {text}"


def fmt_f(x: float, nd: int = 2) -> str:
    """``x`` with ``nd`` decimals, or ``'n/a'``."""
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{x:.{nd}f}"


def shown(path: Path) -> str:
    """A run directory as the report shows it: relative to the working directory when inside it."""
    try:
        return str(Path(path).relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _mean_sd(values: Sequence[float]) -> tuple[float, float | None]:
    arr = np.asarray(values, float)
    return float(arr.mean()), (float(arr.std(ddof=1)) if len(arr) > 1 else None)


def format_cell(coverages: Sequence[float], qds: Sequence[float]) -> str:
    """``"12.34 ± 0.56% / 123.4 ± 5.6 (n=2)"`` from coverages in [0, 1] and QD-scores."""
    cm, cs = _mean_sd([100 * c for c in coverages])
    qm, qs = _mean_sd(qds)
    cov = f"{cm:.2f}%" if cs is None else f"{cm:.2f} ± {cs:.2f}%"
    qd = f"{qm:.1f}" if qs is None else f"{qm:.1f} ± {qs:.1f}"
    return f"{cov} / {qd} (n={len(coverages)})"


def json_default(o: Any) -> Any:
    """report.json's encoding of numpy scalars and arrays (anything else as ``str``)."""
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)
