"""``sa-qd study check FILE``: what a study file resolves to, without running it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="study_command", metavar="SUBCOMMAND")
    c = sub.add_parser("check", help="print what a study resolves to and draw one sampled scenario",
                       description="Print the study's parameters and bounds, measures and archive size, "
                                   "assessment and direction, and write one sampled scenario, top-down, to a PNG.")
    c.add_argument("file", metavar="FILE", help="study file (TOML, docs/studies.md)")
    c.add_argument("--png", metavar="OUT.png", default=None,
                   help="where to draw the sampled scenario (default: FILE with .png)")
    c.add_argument("--seed", type=int, default=0, help="seed of the sampled scenario (default 0)")


def run(args: argparse.Namespace) -> int:
    if args.study_command != "check":
        print("sa-qd study: choose check (see --help)", file=sys.stderr)
        return 2
    import numpy as np

    from sa_qd_master.search.study_space import study_summary
    from sa_qd_worker.sim.scenario_plot import plot_layout
    from sa_qd_worker.sim.study import StudyError, load_study
    from sa_qd_worker.sim.study_params import layout_of, study_parameters

    png = Path(args.png) if args.png else Path(args.file).with_suffix(".png")
    try:
        if args.seed < 0:
            raise ValueError(f"--seed: expected >= 0, got {args.seed}")
        if not png.resolve().parent.is_dir():
            raise ValueError(f"--png: directory of {png} does not exist")
        study = load_study(args.file)
    except (StudyError, ValueError) as exc:
        print(f"sa-qd study check: {exc}", file=sys.stderr)
        return 2
    print("\n".join(study_summary(study)))
    params = study_parameters(study)
    rng = np.random.default_rng(args.seed)
    sample = [float(rng.uniform(p.low, p.high)) for p in params]
    layout = layout_of(study, sample)
    plot_layout(layout, png, title=f"{study.name}: one sampled scenario (seed {args.seed})")
    print(f"  sampled scenario (seed {args.seed}): goals {[tuple(round(v, 3) for v in g) for g in layout.goals]}, "
          f"obstacles {[tuple(round(v, 3) for v in o) for o in layout.obstacles]}, "
          f"disturbances {[round(d, 3) for d in layout.disturbances]}")
    print(f"  drawn: {png}")
    return 0
