"""The evaluator a search command's transport flags select (the flags themselves:
:mod:`sa_qd_worker.cli.shared_flags`).
"""

from __future__ import annotations

import argparse
import os
from typing import Any

__all__ = ["make_evaluator"]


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
