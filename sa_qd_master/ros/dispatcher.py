"""The master's :class:`~sa_qd_master.runs.search_loop.Evaluator` over ROS 2 services.

Workers are found on the ROS graph (``.../<id>/evaluate`` services of type
``sa_qd_msgs/srv/EvaluateScenario``, see :mod:`sa_qd_worker.ros.ros_client`) and may join or
leave at any time. Each worker gets at most ``in_flight_per_worker`` requests at once (the
least loaded worker first). Every request has a timeout; a request lost to a worker that
left the graph, timed out (dead or hung) or answered with a transport-level failure is sent
again, with the same evaluation id and scenario, to another worker (a timed-out worker is
benched for ``bench_s`` before it gets work again). Answers from another run id, for an id
not in flight, or arriving after their request was re-sent are dropped.

A worker is dropped (its requests re-sent) as soon as the graph shows it gone: its service
left the graph, or its client, once ready, stayed not ready for ``gone_after_s`` (both read
every ``discovery_period_s``). A killed worker leaves the graph when its DDS lease expires
(workers use a 3 s lease, ``sa_qd_worker/config/fastdds_lease.xml``), long before
``request_timeout_s``.

Everything runs on a private rclpy context spun from :meth:`poll` (no background thread).
:meth:`rosout` / :meth:`rosout_handler` publish the master's messages on ``/rosout``.
"""

from __future__ import annotations

import logging
import os
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from sa_qd_master.runs.evaluator import EvalOptions, EvalOutcome

_LOG = logging.getLogger(__name__)

__all__ = ["RosDispatcher"]


@dataclass
class _Flight:
    eval_id: int
    scenario: Any
    options: EvalOptions
    worker: str = ""
    future: Any = None
    sent_at: float = 0.0
    attempts: int = 0


@dataclass
class _Worker:
    worker_id: str
    service: str
    client: Any
    in_flight: set[int] = field(default_factory=set)
    benched_until: float = 0.0
    answered: int = 0
    was_ready: bool = False
    unready_since: float | None = None


class RosDispatcher:
    """Asynchronous pool of the ROS workers on this domain.

    Args:
        in_flight_per_worker: requests outstanding per worker (>= 1).
        request_timeout_s: a request unanswered after this long is re-sent elsewhere [s].
        bench_s: how long a timed-out worker gets no new work [s].
        max_attempts: sends of one evaluation before it is reported failed (ok=False).
        discovery_period_s: how often the graph is re-read [s].
        node_name: name of the master's node.
        gone_after_s: a worker whose service was ready and is not for this long is dropped [s].
    """

    def __init__(self, *, in_flight_per_worker: int = 2, request_timeout_s: float = 60.0,
                 bench_s: float | None = None, max_attempts: int = 5,
                 discovery_period_s: float = 0.5, node_name: str = "sa_qd_master",
                 gone_after_s: float = 1.0) -> None:
        if in_flight_per_worker < 1:
            raise ValueError(f"in_flight_per_worker: expected >= 1, got {in_flight_per_worker}")
        if request_timeout_s <= 0:
            raise ValueError(f"request_timeout_s: expected > 0, got {request_timeout_s}")
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from sa_qd_msgs.srv import EvaluateScenario

        self._srv_type = EvaluateScenario
        self.in_flight_per_worker = int(in_flight_per_worker)
        self.request_timeout_s = float(request_timeout_s)
        self.bench_s = float(bench_s if bench_s is not None else 2 * request_timeout_s)
        self.max_attempts = int(max_attempts)
        self.discovery_period_s = float(discovery_period_s)
        self.gone_after_s = float(gone_after_s)
        self._ctx = Context()
        rclpy.init(context=self._ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f"{node_name}_{os.getpid()}", context=self._ctx)
        self.executor = SingleThreadedExecutor(context=self._ctx)
        self.executor.add_node(self.node)
        self.workers: dict[str, _Worker] = {}
        self._flights: dict[int, _Flight] = {}
        self._resend: deque[_Flight] = deque()
        self._ready: list[EvalOutcome] = []
        self._last_discovery = 0.0
        self.resent = 0
        self.dropped = 0
        self._rosout = None

    # -- discovery -------------------------------------------------------------------
    def _discover(self, *, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_discovery < self.discovery_period_s:
            return
        self._last_discovery = now
        from sa_qd_assist.ros.ros_common import SERVICE_QOS
        from sa_qd_worker.ros.ros_client import discover_workers

        found = discover_workers(self.node)
        for wid, service in found.items():
            w = self.workers.get(wid)
            if w is None or w.service != service:
                if w is not None:
                    self._drop_worker(w, "re-registered")
                client = self.node.create_client(self._srv_type, service, qos_profile=SERVICE_QOS)
                self.workers[wid] = _Worker(wid, service, client)
                _LOG.info("worker %s joined (%s)", wid, service)
                if self.node.count_services(service) > 1:
                    _LOG.warning("worker id %s is served by %d servers: two workers with one id cross-talk",
                                 wid, self.node.count_services(service))
        for wid in [w for w in self.workers if w not in found]:
            self._drop_worker(self.workers[wid], "left the graph")
        for w in list(self.workers.values()):
            if w.client.service_is_ready():
                w.was_ready, w.unready_since = True, None
            elif w.was_ready:
                w.unready_since = w.unready_since or now
                if now - w.unready_since >= self.gone_after_s:
                    self._drop_worker(w, f"not ready for {now - w.unready_since:.1f} s")

    def _drop_worker(self, w: _Worker, why: str) -> None:
        _LOG.warning("worker %s %s; re-sending its %d request(s)", w.worker_id, why, len(w.in_flight))
        for eid in list(w.in_flight):
            self._lose(eid, f"worker {w.worker_id} {why}")
        self.node.destroy_client(w.client)
        del self.workers[w.worker_id]

    def _lose(self, eval_id: int, why: str) -> None:
        """The request of ``eval_id`` is lost: re-send it elsewhere or give up."""
        f = self._flights.get(eval_id)
        if f is None:
            return
        w = self.workers.get(f.worker)
        if w is not None:
            w.in_flight.discard(eval_id)
            if f.future is not None:
                w.client.remove_pending_request(f.future)
        f.future = None
        if f.attempts >= self.max_attempts:
            del self._flights[eval_id]
            self._ready.append(EvalOutcome.failure(eval_id, f.options.run_id,
                                                   f"{why}; gave up after {f.attempts} attempts"))
            return
        self.resent += 1
        self._resend.append(f)

    # -- Evaluator protocol ----------------------------------------------------------
    def _free_slots(self) -> dict[str, int]:
        now = time.monotonic()
        return {wid: self.in_flight_per_worker - len(w.in_flight) for wid, w in self.workers.items()
                if w.benched_until <= now and w.client.service_is_ready()
                and len(w.in_flight) < self.in_flight_per_worker}

    def capacity(self) -> int:
        self._discover()
        return max(0, sum(self._free_slots().values()) - len(self._resend))

    def submit(self, eval_id: int, scenario: Any, options: EvalOptions) -> None:
        if eval_id in self._flights:
            raise ValueError(f"eval_id {eval_id} is already in flight")
        f = _Flight(eval_id, scenario, options)
        self._flights[eval_id] = f
        if not self._send(f):
            self._resend.append(f)

    def _send(self, f: _Flight) -> bool:
        free = self._free_slots()
        if not free:
            return False
        wid = max(free, key=lambda k: (free[k], -self.workers[k].answered, k))
        w = self.workers[wid]
        from sa_qd_worker.ros.ros_client import make_request

        req = make_request(f.scenario, policy=f.options.policy, options=f.options.request_options(),
                           run_id=f.options.run_id, evaluation_id=f.eval_id)
        f.worker, f.sent_at, f.attempts = wid, time.monotonic(), f.attempts + 1
        f.future = w.client.call_async(req)
        w.in_flight.add(f.eval_id)
        return True

    def _collect(self) -> None:
        now = time.monotonic()
        for eid, f in list(self._flights.items()):
            if f.future is None:
                continue
            if f.future.done():
                w = self.workers.get(f.worker)
                if w is not None:
                    w.in_flight.discard(eid)
                    w.answered += 1
                try:
                    res = f.future.result().result
                except Exception as exc:  # transport failure: send again
                    f.future = None
                    self._lose(eid, f"call failed: {exc}")
                    continue
                f.future = None
                if res is None or res.run_id != f.options.run_id or res.evaluation_id != eid:
                    self.dropped += 1
                    self._lose(eid, "answer for another run or id")
                    continue
                del self._flights[eid]
                self._ready.append(_outcome(res, eid, f.options.run_id))
            elif now - f.sent_at > self.request_timeout_s:
                w = self.workers.get(f.worker)
                if w is not None:
                    w.benched_until = now + self.bench_s
                self._lose(eid, f"no answer from worker {f.worker} within {self.request_timeout_s:g} s")
        while self._resend and self._send(self._resend[0]):
            self._resend.popleft()

    def poll(self, timeout_s: float) -> list[EvalOutcome]:
        deadline = time.monotonic() + max(0.0, timeout_s)
        while True:
            self._discover()
            self.executor.spin_once(timeout_sec=0.005)
            self._collect()
            if self._ready or time.monotonic() >= deadline:
                out, self._ready = self._ready, []
                return out

    def wait_for_workers(self, n: int = 1, timeout_s: float = 30.0) -> int:
        """Spin until ``n`` workers are ready (or the timeout); returns how many are."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._discover(force=True)
            self.executor.spin_once(timeout_sec=0.05)
            if len(self._free_slots()) >= n:
                break
        return len(self._free_slots())

    def rosout(self, text: str, level: int = logging.INFO, *, name: str = "") -> None:
        """Publish ``text`` on ``/rosout`` (rcl_interfaces/msg/Log) as the master's node."""
        from rcl_interfaces.msg import Log
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        if self._rosout is None:
            self._rosout = self.node.create_publisher(Log, "/rosout", QoSProfile(
                depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        msg = Log(level=max(10, min(50, 10 * (int(level) // 10))), name=name or self.node.get_name(), msg=text)
        msg.stamp = self.node.get_clock().now().to_msg()
        self._rosout.publish(msg)

    def rosout_handler(self, level: int = logging.INFO) -> logging.Handler:
        """A logging handler publishing every record on ``/rosout`` (see :meth:`rosout`)."""
        dispatcher = self

        class _Rosout(logging.Handler):
            def emit(self, record: logging.LogRecord) -> None:
                try:
                    dispatcher.rosout(self.format(record), record.levelno)
                except Exception:  # the context may be shut down; never fail the search for a log line
                    self.handleError(record)

        return _Rosout(level)

    def close(self) -> None:
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            self._ctx.try_shutdown()

    def __enter__(self) -> RosDispatcher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _outcome(res: Any, eval_id: int, run_id: str) -> EvalOutcome:
    from sa_qd_assist.ros.conversions import stepping_dict

    if not res.ok:
        return EvalOutcome.failure(eval_id, run_id, res.error or "worker reported failure",
                                   worker_id=res.worker_id, wall_time=res.wall_time)
    measures = dict(zip(list(res.measures.names), [float(v) for v in res.measures.values], strict=True))
    return EvalOutcome(eval_id=eval_id, run_id=run_id, ok=True, assessment=float(res.assessment),
                       measures=measures, reached=bool(res.reached),
                       collided=bool(res.collided), bag_path=res.bag_path or None,
                       worker_id=res.worker_id, wall_time=float(res.wall_time), outcome=str(res.outcome),
                       stepping=stepping_dict(res.stepping))
