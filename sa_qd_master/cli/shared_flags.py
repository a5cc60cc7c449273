"""Flags shared by several ``sa-qd`` commands, and the evaluator they select.

One vocabulary: ``--transport local|ros`` (``local``: the workers' episode code in local
processes, no ROS; ``ros``: ROS 2 workers found on the domain), ``--procs`` for ``local``,
``--wait-workers`` / ``--wait-timeout`` for ``ros``, ``--rate`` always a control rate [Hz].
"""

from __future__ import annotations

import argparse
import os
from typing import Any

from sa_qd_worker.cli.flag_types import count, seconds

__all__ = ["TRANSPORTS", "add_transport_arguments", "make_evaluator"]

TRANSPORTS = ("local", "ros")


def add_transport_arguments(p: argparse.ArgumentParser, *, default: str) -> None:
    """``--transport``, ``--procs``, ``--wait-workers``, ``--wait-timeout``."""
    other = "ros" if default == "local" else "local"
    p.add_argument("--transport", choices=TRANSPORTS, default=default,
                   help=f"{default} (default) or {other}; local: in-process pool, no ROS; "
                        "ros: ROS 2 workers on this domain")
    p.add_argument("--procs", type=count(0, 1024), default=None,
                   help="local transport: processes (default: cores; 0 = serial)")
    p.add_argument("--wait-workers", type=count(0, 10000), default=1, metavar="N",
                   help="ros transport: wait for N workers before starting (default 1)")
    p.add_argument("--wait-timeout", type=seconds(), default=60.0, metavar="S",
                   help="ros transport: how long to wait for them [s]")


def make_evaluator(args: argparse.Namespace, config: Any) -> Any:
    """The evaluation pool ``args`` select, for a run of ``config`` (a ``RunConfig``).

    Raises:
        RuntimeError: ``ros`` and fewer than ``--wait-workers`` workers appeared in time.
    """
    if args.transport == "local":
        from sa_qd_master.runs.local_evaluator import InProcessEvaluator
        from sa_qd_worker.sim.episode import evaluate_scenario

        procs = args.procs if args.procs is not None else (os.cpu_count() or 1)
        return InProcessEvaluator(evaluate_scenario, n_procs=procs)
    from sa_qd_master.ros.dispatcher import RosDispatcher

    d = config.dispatch
    ev = RosDispatcher(in_flight_per_worker=d.in_flight_per_worker, request_timeout_s=d.request_timeout_s)
    n = ev.wait_for_workers(args.wait_workers, args.wait_timeout)
    if n < args.wait_workers:
        ev.close()
        raise RuntimeError(f"{n} of {args.wait_workers} worker(s) found within {args.wait_timeout:g} s on "
                           f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')} (start some with scripts/worker.sh)")
    return ev
