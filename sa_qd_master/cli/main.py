"""The ``sa-qd`` command: one entry point, subcommands imported lazily."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

#: subcommand -> (module with ``add_arguments(parser)`` and ``run(args) -> int``, help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "evaluate": ("sa_qd_worker.cli.evaluate", "evaluate one scenario file and print the result"),
    "bench": ("sa_qd_worker.cli.bench_eval", "benchmarks: sa-qd bench eval (in-process speed per mode and rate)"),
    "master": ("sa_qd_master.cli.master", "run or resume a QD search over the workers (the main job)"),
}
# ROS 2 worker side (sa_qd_worker/*_cli.py).
SUBCOMMANDS["worker"] = ("sa_qd_worker.cli.worker", "serve EvaluateScenario over the ROS 2 teleop nodes")
SUBCOMMANDS["replay"] = ("sa_qd_worker.cli.replay", "play an evaluation bag back on ROS 2 (or re-simulate it)")
SUBCOMMANDS["live"] = ("sa_qd_worker.cli.live", "run one scenario live with a real joystick or Twist source")
# Experiments and their report (sa_qd_master/experiments.py, sa_qd_master/report.py).
SUBCOMMANDS["experiment"] = ("sa_qd_master.cli.experiment", "run the paper's experiments as resumable trials")
SUBCOMMANDS["report"] = ("sa_qd_master.cli.report", "report.md (tables, statistics, figures, replays) from run dirs")
SUBCOMMANDS["study"] = ("sa_qd_master.cli.study", "study files: sa-qd study check FILE (what it resolves to, a PNG)")
SUBCOMMANDS["explore"] = ("sa_qd_master.cli.explore", "one offline HTML page to click through the archives of runs")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sa-qd",
        description="Quality-diversity search for failure scenarios of shared-autonomy assistance.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
    return parser


#: ROS discovery of every sa-qd command: this host only, unless the user sets the variable
#: (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``, plus ``ROS_STATIC_PEERS`` without multicast).
DISCOVERY_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"


def localhost_discovery_by_default(environ=os.environ) -> str:
    """Set ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` when unset (ROS's own default is the
    whole subnet); returns the range in effect."""
    return environ.setdefault(DISCOVERY_ENV, "LOCALHOST")


def main(argv: list[str] | None = None) -> int:
    localhost_discovery_by_default()
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    module, _ = SUBCOMMANDS[args.command]
    return int(importlib.import_module(module).run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
