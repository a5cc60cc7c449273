"""The worker's EvaluateScenario service (``<ns>/evaluate``) over an :class:`ArmNode`.

Each request, one at a time (later ones queue; the service QoS is deep): validate the
scenario, policy and options (a bad request is answered ``ok=false`` with the reason and
the worker keeps serving), switch the assistance node's policy if needed, open the bag,
run the episode over the topics, write the scenario and the result into the bag, close
and rename it, answer. The handler is a coroutine: the executor keeps running the arm's
and the other nodes' callbacks while it waits for the episode.
"""

from __future__ import annotations

import json
import time
from collections import deque
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.serialization import serialize_message
from rclpy.task import Future

from sa_qd_msgs.msg import EvaluationResult
from sa_qd_msgs.msg import Scenario as ScenarioMsg
from sa_qd_msgs.srv import EvaluateScenario
from sa_qd_worker import conversions as cv
from sa_qd_worker.arm_node import ArmNode, EpisodeConfig, msgtype_name
from sa_qd_worker.bag import BagRecorder, choose_bag_path
from sa_qd_worker.request_options import parse_options, resolve_policy
from sa_qd_worker.ros_common import LOCKSTEP_QOS, SERVICE_QOS, TOPICS, publisher
from sa_qd_worker.scenario import Scenario, ScenarioError

__all__ = ["BAG_FORMAT", "SERVICE_NAME", "WorkerNode"]

#: Relative name of the service; with the worker namespace ``/sa_qd/workers/<id>/evaluate``.
SERVICE_NAME = "evaluate"
#: ``metadata.yaml`` custom_data key ``sa_qd.format``.
BAG_FORMAT = "sa-qd-evaluation-1"


class WorkerNode(Node):
    """Serves EvaluateScenario for one arm node.

    Args:
        arm: the arm node (same process and executor).
        worker_id: reported in every answer and bag name.
        assist: the worker's ``--assist`` (a policy name, or ``external``).
        set_policy: ``async (name) -> None`` switching the assistance node's policy (raises
            RuntimeError on failure); None for ``external``.
        bag_dir: where bags go (``<bag_dir>/<run_id>/eval_<id>_<worker>``); None: no bags.
    """

    def __init__(self, arm: ArmNode, *, worker_id: str, assist: str,
                 set_policy: Callable[[str], Awaitable[None]] | None, bag_dir: Path | None,
                 node_name: str = "worker", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        self.arm = arm
        self.worker_id = worker_id
        self.assist = assist
        self._set_policy = set_policy
        self._current_policy = assist
        self.bag_dir = bag_dir
        self._queue: deque[Future] = deque()
        self._result_pub = publisher(self, EvaluationResult, "result", LOCKSTEP_QOS)
        self._result_topic = self._result_pub.topic_name
        self._scenario_topic = self.resolve_topic_name(TOPICS["scenario"])
        self.service = None
        self.evaluations = 0
        self.last_bag_stats: dict[str, float] = {}

    def serve(self) -> str:
        """Create the service (call once the nodes are connected); returns its name."""
        self.service = self.create_service(EvaluateScenario, SERVICE_NAME, self._handle, qos_profile=SERVICE_QOS)
        return self.resolve_service_name(SERVICE_NAME)

    # --- request queue (one evaluation at a time) -------------------------------------------
    async def _turn(self) -> None:
        fut = Future()
        self._queue.append(fut)
        if len(self._queue) == 1:
            fut.set_result(True)
        await fut

    def _release(self) -> None:
        self._queue.popleft()
        if self._queue:
            self._queue[0].set_result(True)

    async def _handle(self, request: EvaluateScenario.Request,
                      response: EvaluateScenario.Response) -> EvaluateScenario.Response:
        await self._turn()
        t0 = time.perf_counter()
        try:
            await self._evaluate(request, response, t0)
        except Exception as exc:  # one bad evaluation must never take the service down
            self.get_logger().error(f"evaluation {request.evaluation_id} failed: {exc!r}")
            response.ok = False
            response.error = f"internal worker error: {exc!r}"
        finally:
            self._release()
        response.run_id = request.run_id
        response.evaluation_id = request.evaluation_id
        response.worker_id = self.worker_id
        response.wall_time = time.perf_counter() - t0
        self.evaluations += 1
        return response

    def _refuse(self, response: EvaluateScenario.Response, error: str) -> None:
        self.get_logger().warning(f"request refused: {error}")
        response.ok = False
        response.error = error

    async def _evaluate(self, request: EvaluateScenario.Request, response: EvaluateScenario.Response,
                        t0: float) -> None:
        try:
            opts = parse_options(request.options_json)
            policy = resolve_policy(request.policy or opts.policy, worker_assist=self.assist)
            scenario = Scenario.from_dict(cv.scenario_dict_from_msg(request.scenario))
            config = EpisodeConfig(rate_hz=opts.rate_hz, sim=opts.sim, lockstep=True,
                                   tick_timeout_s=opts.tick_timeout_s, ready_timeout_s=opts.ready_timeout_s)
        except ScenarioError as exc:
            self._refuse(response, cv.request_field(str(exc)))
            return
        except ValueError as exc:
            self._refuse(response, str(exc))
            return
        if policy != self._current_policy and self._set_policy is not None:
            try:
                await self._set_policy(policy)
            except (RuntimeError, TimeoutError) as exc:
                self._refuse(response, f"policy: cannot switch the assistance node to {policy!r}: {exc}")
                return
            self._current_policy = policy

        recorder = None
        if opts.record and self.bag_dir is not None:
            t_bag = time.perf_counter()
            custom = {
                "sa_qd.format": BAG_FORMAT, "sa_qd.policy": policy, "sa_qd.worker_id": self.worker_id,
                "sa_qd.run_id": request.run_id, "sa_qd.evaluation_id": str(request.evaluation_id),
                "sa_qd.options": json.dumps(opts.to_dict()), "sa_qd.scenario": scenario.to_json(),
            }
            path = choose_bag_path(self.bag_dir, request.run_id, request.evaluation_id, self.worker_id)
            recorder = BagRecorder(path, start_wall_ns=time.time_ns(), compression=opts.compression,
                                   custom_data=custom)
            recorder.add_topic(self._scenario_topic, msgtype_name(ScenarioMsg), latched=True)
            recorder.add_topic(self._result_topic, msgtype_name(EvaluationResult), latched=True)
            recorder.write(self._scenario_topic, 0, serialize_message(cv.scenario_msg(scenario)))
            bag_open_s = time.perf_counter() - t_bag

        done: Future = Future()
        try:
            self.arm.start_episode(scenario, config, recorder=recorder,
                                   on_done=lambda result, error: done.set_result((result, error)))
        except (RuntimeError, ValueError) as exc:
            if recorder is not None:
                recorder.abort(remove=True)
            self._refuse(response, f"cannot start the episode: {exc}")
            return
        result, error = await done
        if result is not None:
            result["policy"] = policy
            result["wall_time"] = time.perf_counter() - t0
        ok = result is not None
        bag_path = ""
        msg = cv.result_msg(result, ok=ok, error=error, run_id=request.run_id,
                            evaluation_id=request.evaluation_id, worker_id=self.worker_id)
        if not ok:
            msg.policy, msg.sim, msg.rate_hz = policy, opts.sim, opts.rate_hz
        if recorder is not None:
            t_bag = time.perf_counter()
            msg.bag_path = str(recorder.path)
            recorder.write(self._result_topic, self.arm.now_ns, serialize_message(msg))
            bag_path = str(recorder.close())
            self.last_bag_stats = {"write_s": bag_open_s + time.perf_counter() - t_bag,
                                   "bytes": recorder.size_bytes, "messages": recorder.count}
        self._result_pub.publish(msg)
        cv.result_msg(result, ok=ok, error=error, run_id=request.run_id, evaluation_id=request.evaluation_id,
                      bag_path=bag_path, worker_id=self.worker_id, target=response)
        if not ok:
            response.policy, response.sim, response.rate_hz = policy, opts.sim, opts.rate_hz
            self.get_logger().warning(f"evaluation {request.evaluation_id} failed: {error}")
