#!/usr/bin/env python3
"""Write the summary (sa_qd_master.runs.summary) of every finished trial under an experiment
directory into DST, mirroring the trials' relative paths; prints one line per summary written.

Usage: scripts/export_summaries.py EXPERIMENT_DIR DST [--force]
A summary is (re)written when it is missing or older than its trial's archive.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sa_qd_master.runs.experiments import trial_status
from sa_qd_master.runs.run_dir import RunDir
from sa_qd_master.runs.summary import SUMMARY_FILE, write_summary


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("experiment_dir", type=Path)
    p.add_argument("dst", type=Path)
    p.add_argument("--force", action="store_true", help="rewrite every summary")
    args = p.parse_args()
    if not args.experiment_dir.is_dir():
        print(f"export_summaries: {args.experiment_dir}: not a directory", file=sys.stderr)
        return 2
    for config in sorted(args.experiment_dir.rglob(RunDir.CONFIG)):
        run = config.parent
        if trial_status(run).state != "done":
            continue
        dst = args.dst / run.relative_to(args.experiment_dir)
        marker = dst / SUMMARY_FILE
        archive = max((run / n).stat().st_mtime for n in ("archive.npz", "archive.pkl", "archive.csv")
                      if (run / n).exists())
        if not args.force and marker.exists() and marker.stat().st_mtime >= archive:
            continue
        write_summary(run, dst)
        print(dst)
    return 0


if __name__ == "__main__":
    sys.exit(main())
