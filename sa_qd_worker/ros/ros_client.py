"""Client side of the worker contract: discover workers, call EvaluateScenario.

Discovery: a worker serves ``/sa_qd/workers/<id>/evaluate`` (type
``sa_qd_msgs/srv/EvaluateScenario``); :func:`discover_workers` lists every service of that
type on the graph whose name ends in ``/evaluate`` (any prefix), the id being the name's
second-to-last token. Calls are driven by ``executor.spin_once`` (never
``spin_until_future_complete``), on a private rclpy context, with a deep service QoS.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Mapping
from typing import Any

__all__ = ["SERVICE_TYPE", "WorkerClient", "discover_workers", "evaluate_over_ros", "make_request"]

SERVICE_TYPE = "sa_qd_msgs/srv/EvaluateScenario"


def discover_workers(node: Any) -> dict[str, str]:
    """``{worker_id: service_name}`` of every EvaluateScenario ``.../<id>/evaluate`` service."""
    out = {}
    for name, types in node.get_service_names_and_types():
        if SERVICE_TYPE in types and name.endswith("/evaluate"):
            parts = name.strip("/").split("/")
            if len(parts) >= 2:
                out[parts[-2]] = name
    return dict(sorted(out.items()))


def make_request(scenario: Any, *, policy: str = "", options: Mapping[str, Any] | None = None,
                 run_id: str = "adhoc", evaluation_id: int = 0) -> Any:
    """An ``EvaluateScenario.Request`` for a :class:`Scenario` or its dict (validated)."""
    import json

    from sa_qd_assist.ros import conversions as cv
    from sa_qd_msgs.srv import EvaluateScenario

    req = EvaluateScenario.Request()
    req.run_id = run_id
    req.evaluation_id = int(evaluation_id)
    req.scenario = cv.scenario_msg(scenario.to_dict() if hasattr(scenario, "to_dict") else scenario)
    req.policy = policy or ""
    opts = dict(options or {})
    if "policy" in opts and not req.policy:
        req.policy = str(opts.pop("policy"))
    opts.pop("policy", None)
    from sa_qd_worker.ros.request_options import env_token

    token = env_token()
    if token and "token" not in opts:  # the run token of this master / client ($SA_QD_RUN_TOKEN)
        opts["token"] = token
    req.options_json = json.dumps(opts) if opts else ""
    return req


class WorkerClient:
    """A node that calls one worker (or the first discovered one).

    Args:
        worker_id: the worker to use; None: the first discovered (sorted by id).
        discover_timeout_s: how long to look for it [s].
    Raises:
        TimeoutError: no (matching) worker discovered in time.
    """

    def __init__(self, *, worker_id: str | None = None, discover_timeout_s: float = 5.0) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from sa_qd_assist.ros.ros_common import SERVICE_QOS
        from sa_qd_msgs.srv import EvaluateScenario

        self._ctx = Context()
        rclpy.init(context=self._ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f"sa_qd_client_{os.getpid()}_{time.monotonic_ns() % 100000}",
                                      context=self._ctx)
        self.executor = SingleThreadedExecutor(context=self._ctx)
        self.executor.add_node(self.node)
        try:
            deadline = time.monotonic() + discover_timeout_s
            service = None
            while service is None:
                found = discover_workers(self.node)
                if worker_id is None and found:
                    worker_id, service = next(iter(found.items()))
                elif worker_id is not None and worker_id in found:
                    service = found[worker_id]
                elif time.monotonic() > deadline:
                    want = f"worker {worker_id!r}" if worker_id else "any worker"
                    raise TimeoutError(f"{want} not found within {discover_timeout_s:g} s "
                                       f"(services of type {SERVICE_TYPE}: {found or 'none'}; "
                                       f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')})")
                else:
                    self.executor.spin_once(timeout_sec=0.05)
            self.worker_id = worker_id
            self.service = service
            self.client = self.node.create_client(EvaluateScenario, service, qos_profile=SERVICE_QOS)
            while not self.client.service_is_ready():
                if time.monotonic() > deadline + 5.0:
                    raise TimeoutError(f"service {service} discovered but not ready")
                self.executor.spin_once(timeout_sec=0.02)
        except BaseException:
            self.close()
            raise

    def call(self, request: Any, *, timeout_s: float) -> Any:
        """Send one request; returns the ``EvaluateScenario.Response`` (the answer is its ``result``).

        Raises:
            TimeoutError: no answer within ``timeout_s``.
        """
        future = self.client.call_async(request)
        deadline = time.monotonic() + timeout_s
        while not future.done():
            if time.monotonic() > deadline:
                self.client.remove_pending_request(future)
                raise TimeoutError(f"worker {self.worker_id}: no answer from {self.service} within {timeout_s:g} s")
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def evaluate(self, scenario: Any, *, policy: str = "", options: Mapping[str, Any] | None = None,
                 timeout_s: float = 120.0, run_id: str = "adhoc", evaluation_id: int = 0) -> dict[str, Any]:
        """One evaluation; the result dict (the in-process keys, then ``bag_path``, ``worker_id``).

        Raises:
            RuntimeError: the worker refused the request or the evaluation failed (its reason).
            TimeoutError: no answer in time.
        """
        from sa_qd_assist.ros import conversions as cv

        req = make_request(scenario, policy=policy, options=options, run_id=run_id, evaluation_id=evaluation_id)
        res = self.call(req, timeout_s=timeout_s).result
        if not res.ok:
            raise RuntimeError(f"worker {res.worker_id or self.worker_id}: {res.error}")
        return cv.result_dict_from_msg(res)

    def close(self) -> None:
        """Destroy the node and shut the private context down."""
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            self._ctx.try_shutdown()

    def __enter__(self) -> WorkerClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _start_temporary_worker(policy: str, startup_timeout_s: float):
    """Start ``sa-qd worker`` in a child process on this process's ROS domain, its bags in
    ``$SA_QD_BAG_DIR`` or :func:`~sa_qd_worker.ros.bag.default_bag_dir` (never the current
    directory); returns (group, worker_id)."""
    from sa_qd_worker.ros.bag import default_bag_dir
    from sa_qd_worker.ros.processes import RosProcessGroup

    worker_id = f"tmp{os.getpid()}"
    group = RosProcessGroup(domain_id=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),
                            log_dir=os.environ.get("ROS_LOG_DIR") or None, localhost_only=False)
    group.python("-m", "sa_qd_master.cli.main", "worker", "--id", worker_id,
                 "--policy", policy if policy and policy != "external" else "ho",
                 "--bag-dir", os.environ.get("SA_QD_BAG_DIR") or str(default_bag_dir()),
                 "--wait-timeout", str(startup_timeout_s), stdout=subprocess.DEVNULL, stderr=None)
    return group, worker_id


def evaluate_over_ros(scenario: Any, *, policy: str, options: Mapping[str, Any] | None, timeout_s: float,
                      worker_id: str | None = None, start_worker: bool = True,
                      discover_timeout_s: float = 5.0) -> dict[str, Any]:
    """One evaluation through a worker; the same keys as the in-process result dict
    (``EpisodeResult.to_dict()`` + ``policy`` + ``wall_time``), then ``bag_path`` and
    ``worker_id``.

    Args:
        scenario: a :class:`Scenario` or its JSON-contract dict.
        policy: policy name (``""``: the worker's default).
        options: ``options_json`` keys (rate_hz, sim, record, ...).
        timeout_s: max time for the answer [s].
        worker_id: a specific worker; None: the first discovered.
        start_worker: when no worker is found (and ``worker_id`` is None), start a temporary
            one in a child process for this call (about 2 s) and end it afterwards.
    Raises:
        RuntimeError: refused or failed evaluation (the worker's reason).
        TimeoutError: no worker, or no answer in time.
    """
    group = None
    try:
        try:
            client = WorkerClient(worker_id=worker_id, discover_timeout_s=discover_timeout_s)
        except TimeoutError:
            if worker_id is not None or not start_worker:
                raise
            print("sa-qd: no worker found: starting a temporary one", file=sys.stderr)
            group, worker_id = _start_temporary_worker(policy, 30.0)
            client = WorkerClient(worker_id=worker_id, discover_timeout_s=40.0)
        with client:
            return client.evaluate(scenario, policy=policy, options=options, timeout_s=timeout_s)
    finally:
        if group is not None:
            group.stop()
