"""``sa-qd report DIR... [--out DIR]``: report.md (tables, statistics, figures, replays) from run dirs."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("dirs", nargs="+", metavar="DIR",
                   help="experiment directories (searched for run dirs) or run directories")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory for report.md and figures/ (default: <first DIR>/report)")
    p.add_argument("--no-replays", action="store_true",
                   help="do not re-run elites (skips the timeout classes and the replays)")
    p.add_argument("--classify-max", type=int, default=40, metavar="N",
                   help="elites at the time limit re-run per MAP-Elites archive (default 40)")
    p.add_argument("--study", metavar="FILE", default=None,
                   help="refuse runs not made under this study file (the same resolved study, by SHA-256)")
    p.add_argument("--explore", action="store_true",
                   help="also write an archive explorer page per behaviour space (explore/<space>/explore.html; "
                        "re-runs every elite unless --no-replays)")


def run(args: argparse.Namespace) -> int:
    from sa_qd_master.report.builder import build_report

    out = Path(args.out) if args.out else Path(args.dirs[0]) / "report"
    if args.classify_max < 0:
        print(f"sa-qd report: --classify-max: expected >= 0, got {args.classify_max}", file=sys.stderr)
        return 2
    missing = [d for d in args.dirs if not Path(d).exists()]
    if missing:
        print(f"sa-qd report: no such directory: {', '.join(missing)}", file=sys.stderr)
        return 2
    if args.study is not None:
        from sa_qd_master.report.discovery import discover
        from sa_qd_worker.sim.study import StudyError, load_study

        try:
            want = load_study(args.study).digest()
        except StudyError as exc:
            print(f"sa-qd report: {exc}", file=sys.stderr)
            return 2
        other = [r.path for r in discover(args.dirs)[0]
                 if r.config.study_spec is None or r.config.study_spec.digest() != want]
        if other:
            print(f"sa-qd report: {other[0]}: not made under the study {args.study} "
                  f"({len(other)} such run(s))", file=sys.stderr)
            return 2
    t0 = time.monotonic()
    path = build_report(args.dirs, out, replays=not args.no_replays, classify_max=args.classify_max,
                        explore=args.explore)
    print(f"report: {path} ({time.monotonic() - t0:.1f} s)")
    return 0
