"""The worker's EvaluateScenario service (``<ns>/evaluate``) over an :class:`ArmNode`.

Each request, one at a time (later ones wait in the service's deep queue): validate the
scenario, policy and options (a bad request is answered ``ok=false`` with the reason and
the worker keeps serving), switch the assistance node's policy if needed, open the bag,
run the episode over the topics, write the scenario and the result into the bag, close
and rename it, answer.

The service is held by a small node of its own that is *not* added to the executor: the
worker takes a request itself (a 5 ms steady timer, only while idle) and answers it with
``send_response`` when the episode is done. So no callback blocks or awaits, and the
same code runs under rclpy's SingleThreadedExecutor and its C++ EventsExecutor (which
does not run coroutine service callbacks).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rclpy.node import Node

from sa_qd_assist.core.scenario import Scenario, ScenarioError
from sa_qd_assist.ros import conversions as cv
from sa_qd_assist.ros.ros_common import (
    LOCKSTEP_QOS,
    SERVICE_QOS,
    TOPICS,
    lean_node_kwargs,
    publisher,
    steady_clock,
)
from sa_qd_msgs.msg import EvaluationResult
from sa_qd_msgs.srv import EvaluateScenario
from sa_qd_worker.ros.arm_node import ArmNode, EpisodeConfig
from sa_qd_worker.ros.bag import BAG_FORMAT, EvaluationBag
from sa_qd_worker.ros.request_options import (
    STEPPING,
    EvaluationOptions,
    check_run_id,
    check_study,
    check_token,
    env_token,
    parse_options,
    resolve_policy,
)

__all__ = ["BAG_FORMAT", "SERVICE_NAME", "PolicySetter", "WorkerNode", "latency_stats"]

#: Relative name of the service; with the worker namespace ``/sa_qd/workers/<id>/evaluate``.
SERVICE_NAME = "evaluate"
#: Poll period for new requests while idle [s].
POLL_PERIOD_S = 0.005
#: Back-pressure: at most this many requests taken (answered or refused) per poll; the
#: rest stay in the service's queue (``SERVICE_QOS`` depth) for the next tick.
MAX_REQUESTS_PER_POLL = 200

#: ``set_policy(name, done)``: switch the assistance node to ``name``, then call
#: ``done(None)`` or ``done(reason)`` (possibly from a later callback).
PolicySetter = Callable[[str, Callable[[str | None], None]], None]


@dataclass
class _Job:
    request: Any
    header: Any
    t0: float
    response: Any = field(default_factory=EvaluateScenario.Response)
    policy: str = ""
    opts: EvaluationOptions | None = None
    scenario: Scenario | None = None
    config: EpisodeConfig | None = None
    bag: EvaluationBag | None = None


class WorkerNode(Node):
    """Serves EvaluateScenario for one arm node.

    Args:
        arm: the arm node (same process and executor).
        worker_id: reported in every answer and bag name.
        assist: the worker's ``--policy`` (a policy name, or ``external``).
        set_policy: see :data:`PolicySetter`; None for ``external``.
        bag_dir: where bags go (``<bag_dir>/<run_id>/eval_<id>_<worker>``); None: no bags.
        stepping: standard contract (the arm's ``contract``): ``sim-time`` (lockstep) or
            ``wall-clock``; the sa-qd contract always steps in lockstep.
    """

    def __init__(self, arm: ArmNode, *, worker_id: str, assist: str, set_policy: PolicySetter | None,
                 bag_dir: Path | None, stepping: str = "sim-time", node_name: str = "worker",
                 study_digest: str | None = None, study_name: str = "", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        if stepping not in STEPPING:
            raise ValueError(f"stepping: expected one of {', '.join(STEPPING)}, got {stepping!r}")
        self.stepping = stepping if arm.standard else "sim-time"
        self.arm = arm
        self.worker_id = worker_id
        self.assist = assist
        self._token = env_token()  # $SA_QD_RUN_TOKEN at start-up: serve only requests carrying it
        #: the digest of the worker's --study (None: started without one; request_options.check_study)
        self.study_digest = study_digest
        self.study_name = study_name
        self.set_policy = set_policy
        self._current_policy = assist
        self.bag_dir = bag_dir
        self._result_pub = publisher(self, EvaluationResult, "result", LOCKSTEP_QOS)
        self._result_topic = self._result_pub.topic_name
        self._scenario_topic = self.resolve_topic_name(TOPICS["scenario"])
        self._srv_node: Node | None = None
        self.service = None
        # Created here, before the node joins an executor (the EventsExecutor only sees the
        # entities a node has when it is added).
        self._timer = self.create_timer(POLL_PERIOD_S, self._poll, clock=steady_clock())
        self._job: _Job | None = None
        self._polling = False
        self.evaluations = 0
        self.last_bag_stats: dict[str, float] = {}

    def serve(self) -> str:
        """Create the service (call once the nodes are connected); returns its name."""
        self._srv_node = Node(f"{self.get_name()}_service", namespace=self.get_namespace(), context=self.context,
                              **lean_node_kwargs())
        self.service = self._srv_node.create_service(EvaluateScenario, SERVICE_NAME, _never_called,
                                                     qos_profile=SERVICE_QOS)
        return self._srv_node.resolve_service_name(SERVICE_NAME)

    def destroy_node(self) -> None:
        if self._srv_node is not None:
            self._srv_node.destroy_node()
            self._srv_node = None
        super().destroy_node()

    # --- request cycle: poll -> validate -> [policy] -> episode -> reply --------------------
    def _poll(self) -> None:
        """Take queued requests until one starts an episode, the queue is empty, or
        :data:`MAX_REQUESTS_PER_POLL` were handled (the rest wait for the next tick, so the
        executor keeps serving the episode topics under a flood). Iterative: a refusal
        answers its request and the loop takes the next one, never by recursion."""
        if self._polling:
            return  # called from inside the loop (a synchronous reply): the loop goes on
        self._polling = True
        try:
            for _ in range(MAX_REQUESTS_PER_POLL):
                if self._job is not None or self.service is None:
                    return
                try:
                    with self.service.handle:
                        request, header = self.service.handle.service_take_request(self.service.srv_type.Request)
                except Exception as exc:  # a request that cannot be deserialised: drop it, keep serving
                    self.get_logger().error(f"cannot take a request: {exc!r}")
                    continue
                if header is None:
                    return
                self._timer.cancel()
                self._job = job = _Job(request, header, time.perf_counter())
                try:
                    self._validate(job)
                except Exception as exc:  # one bad evaluation must never take the service down
                    self._fail(job, f"internal worker error: {exc!r}")
        finally:
            self._polling = False
            if self._job is None:
                self._timer.reset()

    def _validate(self, job: _Job) -> None:
        req = job.request
        try:
            check_run_id(req.run_id)
            job.opts = opts = parse_options(req.options_json)
            check_token(opts.token, self._token)
            check_study(opts.study_digest, self.study_digest, study_name=self.study_name)
            job.policy = resolve_policy(req.policy or opts.policy, worker_assist=self.assist)
            job.scenario = Scenario.from_dict(cv.scenario_dict_from_msg(req.scenario))
            job.config = EpisodeConfig(rate_hz=opts.rate_hz, sim=opts.sim, lockstep=self.stepping == "sim-time",
                                       wait_assist=not self.arm.standard, need_belief=not self.arm.standard,
                                       tick_timeout_s=opts.tick_timeout_s, ready_timeout_s=opts.ready_timeout_s,
                                       advance_rule=opts.advance_rule, record_viz=opts.record_viz,
                                       extra_measures=opts.measures)
        except ScenarioError as exc:
            self._refuse(job, cv.request_field(str(exc)))
            return
        except ValueError as exc:
            self._refuse(job, str(exc))
            return
        if job.policy != self._current_policy and self.set_policy is not None:
            self.set_policy(job.policy, lambda error: self._guarded(job, self._policy_done, job, error))
        else:
            self._start(job)

    def _guarded(self, job: _Job, fn: Callable, *args: Any) -> None:
        try:
            fn(*args)
        except Exception as exc:
            self._fail(job, f"internal worker error: {exc!r}")

    def _policy_done(self, job: _Job, error: str | None) -> None:
        if error:
            self._refuse(job, f"policy: cannot switch the assistance node to {job.policy!r}: {error}")
            return
        self._current_policy = job.policy
        self._start(job)

    def _start(self, job: _Job) -> None:
        req, opts, scenario = job.request, job.opts, job.scenario
        if opts.record and self.bag_dir is not None:
            job.bag = EvaluationBag(
                self.bag_dir, run_id=req.run_id, evaluation_id=req.evaluation_id, worker_id=self.worker_id,
                scenario=scenario, scenario_topic=self._scenario_topic, result_topic=self._result_topic,
                compression=opts.compression, custom_data={
                    "sa_qd.policy": job.policy, "sa_qd.worker_id": self.worker_id, "sa_qd.run_id": req.run_id,
                    "sa_qd.evaluation_id": str(req.evaluation_id), "sa_qd.options": json.dumps(opts.to_dict()),
                    "sa_qd.contract": self.arm.contract, "sa_qd.stepping": self.stepping,
                    "sa_qd.bit_identical": "false",  # until the episode shows it (see _episode_done)
                })
        try:
            self.arm.start_episode(scenario, job.config, recorder=job.bag.recorder if job.bag else None,
                                   on_done=lambda result, error: self._guarded(job, self._episode_done, job,
                                                                              result, error))
        except (RuntimeError, ValueError) as exc:
            if job.bag is not None:
                job.bag.abort(remove=True)
                job.bag = None
            self._refuse(job, f"cannot start the episode: {exc}")

    def _episode_done(self, job: _Job, result: dict | None, error: str) -> None:
        req, opts = job.request, job.opts
        if result is not None:
            result["policy"] = job.policy
            result["wall_time"] = time.perf_counter() - job.t0
        ok = result is not None
        record = self.arm.stepping
        if ok:
            result["stepping"] = record.to_dict()
        # One EvaluationResult: the bag's last message, the published result and the answer.
        msg = cv.result_msg(result, ok=ok, error=error, run_id=req.run_id, evaluation_id=req.evaluation_id,
                            worker_id=self.worker_id, policy=job.policy, sim=opts.sim, rate_hz=opts.rate_hz,
                            stepping=record.to_dict())
        if self.stepping == "wall-clock" and (record.ticks_without_command or record.late_commands):
            self.get_logger().warning(
                f"evaluation {req.evaluation_id} (wall-clock stepping): your node's commands missed "
                f"{record.ticks_without_command} of {record.ticks} ticks (the arm held the last one; largest gap "
                f"{record.largest_gap} ticks), {record.late_commands} late; {record.commands} commands")
        # Repeatable only on sim time, and only if one commander answered every tick on it.
        identical = ok and self.stepping == "sim-time" and record.clean and not self.arm.stepping_error
        bag = job.bag
        if bag is not None:
            t_bag = time.perf_counter()
            bag.finish(msg, self.arm.now_ns,
                       {"sa_qd.tick_latency_ms": json.dumps(latency_stats(self.arm.tick_latencies)),
                        "sa_qd.stepping_record": json.dumps(record.to_dict()),
                        "sa_qd.bit_identical": "true" if identical else "false"})
            job.bag = None
            self.last_bag_stats = {"write_s": bag.open_s + time.perf_counter() - t_bag,
                                   "bytes": bag.recorder.size_bytes, "messages": bag.recorder.count}
        self._result_pub.publish(msg)
        job.response.result = msg
        if not ok:
            self.get_logger().warning(f"evaluation {req.evaluation_id} failed: {error}")
        self._reply(job)

    def _refuse(self, job: _Job, error: str) -> None:
        self.get_logger().warning(f"request refused: {error}")
        job.response.result.ok = False
        job.response.result.error = error
        self._reply(job)

    def _fail(self, job: _Job, error: str) -> None:
        self.get_logger().error(f"evaluation {job.request.evaluation_id}: {error}")
        if job.bag is not None:
            job.bag.abort()
            job.bag = None
        self.arm.abort(error)
        job.response.result.ok = False
        job.response.result.error = error
        self._reply(job)

    def _reply(self, job: _Job) -> None:
        if self._job is not job:
            return  # already answered
        res = job.response.result
        res.run_id = job.request.run_id
        res.evaluation_id = job.request.evaluation_id
        res.worker_id = self.worker_id
        res.wall_time = time.perf_counter() - job.t0
        try:
            self.service.send_response(job.response, job.header)
        except Exception as exc:  # the client is gone, or the answer cannot be sent: keep serving
            self.get_logger().error(f"cannot answer evaluation {job.request.evaluation_id}: {exc!r}")
        finally:
            self.evaluations += 1
            self._job = None
            self._timer.reset()
        self._poll()  # the next queued request without waiting for the timer (a no-op inside the loop)


def latency_stats(latencies_s: list[float]) -> dict[str, float]:
    """Median, 95th percentile and max [ms] of per-tick latencies [s] (observation published
    -> every input of that tick received); empty dict without ticks."""
    if not latencies_s:
        return {}
    xs = sorted(latencies_s)

    def pick(q: float) -> float:
        return 1e3 * xs[min(len(xs) - 1, int(q * (len(xs) - 1) + 0.5))]

    return {"median": pick(0.5), "p95": pick(0.95), "max": 1e3 * xs[-1], "ticks": len(xs)}


def _never_called(request: Any, response: Any) -> Any:  # the service node is never spun
    raise RuntimeError("the EvaluateScenario service is polled by WorkerNode, not executed")
