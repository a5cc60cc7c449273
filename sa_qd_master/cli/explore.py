"""``sa-qd explore RUN [RUN ...] --out DIR``: one offline HTML page to look through the archives."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("runs", nargs="+", metavar="RUN",
                   help="run directories or committed summaries (results/...trial-N), shown side by side")
    p.add_argument("--out", metavar="DIR", required=True, help="output directory for explore.html")
    p.add_argument("--no-resimulate", action="store_true",
                   help="do not re-run the elites: no paths or beliefs, multi-goal time-outs left unclassified")
    p.add_argument("--procs", type=int, default=1, metavar="N", help="re-runs in parallel (default 1)")


def run(args: argparse.Namespace) -> int:
    from sa_qd_master.report.discovery import discover
    from sa_qd_master.report.explorer_page import write_explorer
    from sa_qd_master.runs.run_dir import RunDir

    if not 1 <= args.procs <= (os.cpu_count() or 1) * 4:
        print(f"sa-qd explore: --procs: expected 1..{(os.cpu_count() or 1) * 4}, got {args.procs}", file=sys.stderr)
        return 2
    runs = []
    for d in args.runs:
        if not (Path(d) / RunDir.CONFIG).is_file():
            print(f"sa-qd explore: {d}: not a run directory (no {RunDir.CONFIG})", file=sys.stderr)
            return 2
        found, notes = discover([d])
        if not found:
            print(f"sa-qd explore: {d}: {'; '.join(notes) or 'unreadable run directory'}", file=sys.stderr)
            return 2
        runs += found
    t0 = time.monotonic()
    try:
        path = write_explorer(runs, args.out, resimulate=not args.no_resimulate, procs=args.procs,
                              log=lambda s: print(s, file=sys.stderr))
    except (ValueError, OSError, KeyError) as exc:
        print(f"sa-qd explore: {exc}", file=sys.stderr)
        return 1
    size = path.stat().st_size
    print(f"explorer: {path} ({size / 1e6:.2f} MB, {time.monotonic() - t0:.1f} s)")
    return 0
