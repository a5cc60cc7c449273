"""``sa-qd worker``: serve EvaluateScenario over the teleop nodes until SIGINT/SIGTERM.

The worker process hosts the service and the arm node; the human node and the assistance
node run in the same executor (``--nodes inprocess``, the default: measured faster, see
docs/topics.md) or as child processes (``--nodes processes``) that it starts and ends.
``--policy external`` starts no assistance node: whichever node serves the contract in
the worker's namespace is driven; with ``--contract standard`` that node needs standard
messages only (docs/topics.md, "Plugging in your own node"), stepped on sim time
(``--stepping sim-time``) or at wall-clock pace (``--stepping wall-clock``, not
bit-identical). Everything after ``--ros-args`` goes to every node (and child),
e.g. ``--ros-args -r cmd_vel:=/my_assist/cmd_vel``.

On start it prints one JSON line ``{"event": "ready", "worker_id", "service", "namespace"}``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import socket
import sys
import time
from pathlib import Path
from typing import Any

from sa_qd_worker.cli.flag_types import seconds
from sa_qd_worker.cli.shared_flags import (
    add_bag_flags,
    add_namespace_flag,
    add_policy_flag,
    add_robot_flag,
    add_sim_flag,
    add_wait_timeout,
)
from sa_qd_worker.ros.bag import default_bag_dir
from sa_qd_worker.ros.request_options import ASSIST_CHOICES, CONTRACTS, STEPPING
from sa_qd_worker.sim.robots import DEFAULT_ROBOT, ROBOT_NAMES

NODE_LAYOUTS = ("inprocess", "processes")
DEFAULT_NODES = "inprocess"
EXECUTORS = ("events", "single")
#: rclpy's C++ EventsExecutor: measured 2.3x faster per tick than the SingleThreadedExecutor
#: (docs/topics.md). ``$SA_QD_WORKER_EXECUTOR`` overrides the default.
DEFAULT_EXECUTOR = os.environ.get("SA_QD_WORKER_EXECUTOR", "events")
#: How long a starting worker looks on the graph for another server of its service [s].
DEFAULT_ID_CHECK_S = 2.0


class DuplicateWorkerError(RuntimeError):
    """Another worker already serves this worker's id on the ROS graph."""


#: Fast DDS profile with a short participant lease (a killed worker leaves the graph in ~3 s).
LEASE_PROFILE = Path(__file__).resolve().parents[1] / "config" / "fastdds_lease.xml"
PROFILE_ENVS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def use_short_lease(env: dict | None = None) -> None:
    """Point Fast DDS at :data:`LEASE_PROFILE` unless another RMW or a profile file is chosen
    (before the first node of this process; children inherit it)."""
    env = os.environ if env is None else env
    if env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp").startswith("rmw_fastrtps") and \
            not any(env.get(k) for k in PROFILE_ENVS):
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LEASE_PROFILE)


def default_worker_id(host: str | None = None, pid: int | None = None) -> str:
    """``<hostname>_<pid>`` as a valid ROS name token (unique per host and process, also when
    every container runs the worker as the same pid)."""
    host = re.sub(r"[^A-Za-z0-9_]", "_", (host if host is not None else socket.gethostname()))[:40]
    if not host or not host[0].isalpha():
        host = "w" + host
    return f"{host}_{os.getpid() if pid is None else pid}"


def check_writable_dir(path: Path, flag: str) -> None:
    """Create ``path`` if needed and check that files can be made in it.

    Raises:
        ValueError: it cannot (names the flag and the reason)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".sa-qd-write-check-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ValueError(f"{flag} {path}: not a writable directory ({exc.strerror or exc})") from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--id", dest="worker_id", default=None,
                   help="worker id (letters, digits, _); default <hostname>_<pid>. Service: <namespace>/<id>/evaluate; "
                        "refused when another worker already serves it")
    p.add_argument("--id-check", type=seconds(), default=DEFAULT_ID_CHECK_S, metavar="S",
                   help=f"look this long for another worker with this id before starting [s] "
                        f"(default {DEFAULT_ID_CHECK_S:g}; 0: only the check before serving)")
    add_policy_flag(p, ASSIST_CHOICES, default="ho", old="--assist",
                    help="the policy of the assistance node this worker starts (a request's policy overrides it), "
                         "or external: start none, drive the node serving this worker's namespace (default ho)")
    p.add_argument("--contract", choices=CONTRACTS, default="sa_qd",
                   help="how the arm talks to the assistance node: sa_qd (Scene, Belief per tick) or standard "
                        "(standard messages only, for an unmodified node; needs --policy external)")
    p.add_argument("--stepping", choices=STEPPING, default="sim-time",
                   help="standard contract: sim-time (lockstep on /clock, bit-identical; the node runs with "
                        "use_sim_time:=true) or wall-clock (advance every dt of wall time; not bit-identical)")
    p.add_argument("--user-stamped", action="store_true",
                   help="standard contract: relay the user's command as TwistStamped (default Twist)")
    p.add_argument("--robot-stamped", action="store_true",
                   help="standard contract: take the robot command as TwistStamped (default Twist)")
    p.add_argument("--nodes", choices=NODE_LAYOUTS, default=DEFAULT_NODES,
                   help=f"human/assistance nodes in the worker's executor or as child processes "
                        f"(default {DEFAULT_NODES})")
    add_bag_flags(p, what="never, for any evaluation")
    add_sim_flag(p, help="default simulation mode (a request's options_json.sim overrides it)")
    add_robot_flag(p, help="the simulated robot of this worker's arm")
    add_namespace_flag(p, default=None, old="--prefix",
                       help="namespace of the workers: this one's nodes are in <namespace>/<id> "
                            "(default /sa_qd/workers, where the master looks)")
    p.add_argument("--executor", choices=EXECUTORS, default=DEFAULT_EXECUTOR,
                   help=f"rclpy executor of the worker process (default {DEFAULT_EXECUTOR}: measured faster)")
    add_wait_timeout(p, default=30.0, what="the worker's nodes to connect", old="--startup-timeout")
    p.add_argument("--study", metavar="FILE", default=None,
                   help="serve only requests made under this study file (the master's --study; its SHA-256 "
                        "digest is checked per request). Without it: only requests made without one")
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="ROS arguments for every node (remapping -r, parameters -p)")


def load_worker_study(path: str | None) -> tuple[str | None, str]:
    """``(digest, name)`` of the worker's ``--study`` file, ``(None, "")`` without one.

    Raises:
        ValueError: the file is unreadable or invalid, or the episode cannot run it (one line).
    """
    if path is None:
        return None, ""
    from sa_qd_worker.sim.study import load_study

    study = load_study(path)
    study.check_runnable("ros")
    return study.digest(), study.name


class WorkerStack:
    """The nodes of one worker, in this process (plus child processes with ``nodes='processes'``).

    Args:
        worker_id: the worker id. assist: a policy name or ``external``.
        nodes: ``inprocess`` or ``processes``. bag_dir: None = no bags.
        sim: default simulation mode. robot: the arm's robot (a name of ``sim.robots.ROBOTS``).
        ros_args: extra ROS arguments for every node.
        prefix: namespace prefix; the namespace is ``<prefix>/<worker_id>``.
        contract: ``sa_qd`` or ``standard`` (needs ``assist='external'``). stepping:
            ``sim-time`` or ``wall-clock`` (standard contract). user_stamped, robot_stamped:
            TwistStamped instead of Twist on ``human/cmd_vel`` / ``cmd_vel`` (standard contract).
    """

    def __init__(self, *, worker_id: str, assist: str = "ho", nodes: str = DEFAULT_NODES,
                 bag_dir: Path | None = None, sim: str = "kinematic", ros_args: list[str] | None = None,
                 prefix: str | None = None, executor: str = DEFAULT_EXECUTOR, contract: str = "sa_qd",
                 stepping: str = "sim-time", user_stamped: bool = False, robot_stamped: bool = False,
                 robot: str = DEFAULT_ROBOT, study: str | None = None) -> None:
        from sa_qd_worker.ros.worker_names import DEFAULT_WORKER_NS, worker_namespace

        self.study_digest, self.study_name = load_worker_study(study)

        if assist not in ASSIST_CHOICES:
            raise ValueError(f"assist: expected one of {', '.join(ASSIST_CHOICES)}, got {assist!r}")
        if contract not in CONTRACTS:
            raise ValueError(f"contract: expected one of {', '.join(CONTRACTS)}, got {contract!r}")
        if stepping not in STEPPING:
            raise ValueError(f"stepping: expected one of {', '.join(STEPPING)}, got {stepping!r}")
        if contract == "standard" and assist != "external":
            raise ValueError(f"--contract standard drives your own node: it needs --policy external, got {assist!r}")
        if contract != "standard" and (stepping != "sim-time" or user_stamped or robot_stamped):
            raise ValueError("--stepping, --user-stamped and --robot-stamped need --contract standard")
        self.contract = contract
        self.stepping = stepping
        self.user_stamped = bool(user_stamped)
        self.robot_stamped = bool(robot_stamped)
        if nodes not in NODE_LAYOUTS:
            raise ValueError(f"nodes: expected one of {', '.join(NODE_LAYOUTS)}, got {nodes!r}")
        self.worker_id = worker_id
        self.namespace = worker_namespace(worker_id, prefix or DEFAULT_WORKER_NS)
        self.assist = assist
        self.layout = nodes
        if executor not in EXECUTORS:
            raise ValueError(f"executor: expected one of {', '.join(EXECUTORS)}, got {executor!r}")
        self.executor_kind = executor
        self.bag_dir = bag_dir
        self.sim = sim
        if robot not in ROBOT_NAMES:
            raise ValueError(f"robot: expected one of {', '.join(ROBOT_NAMES)}, got {robot!r}")
        self.robot = robot
        self.ros_args = list(ros_args or [])
        self.nodes: list[Any] = []
        self.group = None
        self.executor = None
        self.worker = None
        self.service_name = ""
        self._param_client = None

    def start(self, *, timeout_s: float = 30.0, id_check_s: float = 0.0) -> str:
        """Init rclpy (if needed), refuse a duplicate id, create the nodes, wait until they are
        connected, serve.

        Returns:
            the service name.
        Raises:
            DuplicateWorkerError: ``<namespace>/evaluate`` already has a server (looked for
                ``id_check_s`` before creating any node, and again just before serving).
            RuntimeError: the nodes did not connect within ``timeout_s``, or a child exited.
        """
        import rclpy
        from rclpy.parameter import Parameter

        from sa_qd_assist.ros.ros_common import lean_node_kwargs, make_executor
        from sa_qd_worker.ros.arm_node import ArmNode, EpisodeConfig
        from sa_qd_worker.ros.worker_service import WorkerNode

        if not rclpy.ok():
            rclpy.init(args=["sa-qd-worker", "--ros-args", *self.ros_args])
        ns = self.namespace
        # Before any node joins the namespace: another worker's nodes there would cross-talk.
        probe = rclpy.create_node(f"sa_qd_id_check_{os.getpid()}", **lean_node_kwargs())
        try:
            self._refuse_duplicate(probe, id_check_s)
        finally:
            probe.destroy_node()
        self.executor = make_executor(self.executor_kind)
        arm = ArmNode(namespace=ns, **lean_node_kwargs([
            Parameter("sim", value=self.sim), Parameter("contract", value=self.contract),
            Parameter("robot", value=self.robot),
            Parameter("user_stamped", value=self.user_stamped), Parameter("robot_stamped", value=self.robot_stamped)]))
        self.nodes.append(arm)
        relayed = self.contract == "standard"
        set_policy = None
        external = self.assist == "external"
        if self.layout == "inprocess":
            from sa_qd_assist.ros.assistance_node import AssistanceNode
            from sa_qd_worker.ros.human_node import HumanNode

            self.nodes.append(HumanNode(namespace=ns, **lean_node_kwargs([Parameter("relayed", value=relayed)])))
            if not external:
                assist = AssistanceNode(namespace=ns, **lean_node_kwargs([
                    Parameter("policy", value=self.assist), Parameter("mode", value="lockstep")]))
                self.nodes.append(assist)

                def set_policy(name: str, done) -> None:
                    result = assist.set_parameters([Parameter("policy", value=name)])[0]
                    done(None if result.successful else result.reason)
        else:
            self._start_children(ns, external, relayed)
        self.worker = WorkerNode(arm, worker_id=self.worker_id, assist=self.assist, set_policy=set_policy,
                                 bag_dir=self.bag_dir, stepping=self.stepping, namespace=ns,
                                 study_digest=self.study_digest, study_name=self.study_name,
                                 **(lean_node_kwargs() if self.layout == "inprocess" or external else {}))
        self.nodes.append(self.worker)
        if self.layout == "processes" and not external:
            self.worker.set_policy = self._remote_policy_setter(ns)
        for node in self.nodes:
            self.executor.add_node(node)
        deadline = time.monotonic() + timeout_s
        while True:
            # An external assistance node may come later: only this worker's own nodes.
            missing = arm.peers_missing(EpisodeConfig(), assist=not external)
            if self._param_client is not None and not self._param_client.services_are_ready():
                missing.append(f"the parameter services of {ns}/assistance")
            if not missing:
                break
            self._check_children()
            if time.monotonic() > deadline:
                raise RuntimeError(f"worker {self.worker_id}: nodes not connected within {timeout_s:g} s: "
                                   f"waiting for {' and '.join(missing)}")
            self.executor.spin_once(timeout_sec=0.05)
        self._refuse_duplicate(self.worker, 0.0)
        self.service_name = self.worker.serve()
        return self.service_name

    def _refuse_duplicate(self, node: Any, wait_s: float) -> None:
        from sa_qd_worker.ros.worker_service import SERVICE_NAME

        service = f"{self.namespace}/{SERVICE_NAME}"
        deadline = time.monotonic() + max(0.0, wait_s)
        while True:
            if node.count_services(service) > 0:
                raise DuplicateWorkerError(
                    f"worker id {self.worker_id!r} is already in use: {service} has a server on this ROS "
                    f"graph (ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}); two workers with one id "
                    f"would cross-talk. Pick another --id, or leave it out (default <hostname>_<pid>)")
            if time.monotonic() >= deadline:
                return
            time.sleep(0.1)

    def _start_children(self, ns: str, external: bool, relayed: bool = False) -> None:
        from sa_qd_assist.ros.ros_common import EXECUTOR_ENV, PARENT_PID_ENV
        from sa_qd_worker.ros.processes import RosProcessGroup

        log_dir = os.environ.get("ROS_LOG_DIR") or str(Path.home() / ".ros" / "log")
        self.group = RosProcessGroup(domain_id=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),
                                     log_dir=log_dir, localhost_only=False,
                                     env={PARENT_PID_ENV: str(os.getpid()), EXECUTOR_ENV: self.executor_kind})
        common = ["--ros-args", *self.ros_args, "-r", f"__ns:={ns}"]
        self.group.python("-m", "sa_qd_worker.ros.human_node", *common, "-p", f"relayed:={str(relayed).lower()}",
                          name="human", stdout=None, stderr=None)
        if not external:
            self.group.python("-m", "sa_qd_assist.ros.assistance_node", *common, "-p", f"policy:={self.assist}",
                              "-p", "mode:=lockstep", name="assistance", stdout=None, stderr=None)

    def _check_children(self) -> None:
        if self.group is None:
            return
        for proc in self.group.processes:
            if proc.poll() is not None:
                raise RuntimeError(f"worker {self.worker_id}: child {proc.args} exited with {proc.returncode}")

    def _remote_policy_setter(self, ns: str):
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient

        from sa_qd_assist.ros.ros_common import steady_clock

        client = AsyncParameterClient(self.worker, f"{ns}/assistance", callback_group=ReentrantCallbackGroup())
        self._param_client = client

        def set_policy(name: str, done) -> None:
            if not client.services_are_ready():
                done("the assistance node's parameter service is not available")
                return
            state = {"done": False}

            def finish(error: str | None) -> None:
                if not state["done"]:
                    state["done"] = True
                    self.worker.destroy_timer(timer)
                    done(error)

            def answered(future) -> None:
                result = future.result().results[0]
                finish(None if result.successful else result.reason)

            timer = self.worker.create_timer(5.0, lambda: finish("no answer within 5 s"), clock=steady_clock())
            client.set_parameters([Parameter("policy", value=name)]).add_done_callback(answered)

        return set_policy

    def spin(self) -> int:
        """Serve until SIGINT/SIGTERM (or shutdown); then clean up (children ended)."""
        from sa_qd_assist.ros.ros_common import spin_until_shutdown

        try:
            return spin_until_shutdown(self.nodes, executor=self.executor, on_exit=self._stop_children)
        finally:
            self._stop_children()

    def _stop_children(self) -> None:
        if self.group is not None:
            self.group.stop()
            self.group = None

    def close(self) -> None:
        """Destroy the nodes and end the children (when not spun through :meth:`spin`)."""
        import rclpy

        self._stop_children()
        if self.executor is not None:
            self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.nodes.clear()
        rclpy.try_shutdown()


def run(args: argparse.Namespace) -> int:
    worker_id = args.worker_id or default_worker_id()
    use_short_lease()
    bag_root = args.bag_dir or os.environ.get("SA_QD_BAG_DIR") or default_bag_dir()
    bag_dir = None if args.no_bags else Path(bag_root).resolve()
    try:
        if bag_dir is not None:
            check_writable_dir(bag_dir, "--bag-dir")
        stack = WorkerStack(worker_id=worker_id, assist=args.policy, nodes=args.nodes, bag_dir=bag_dir,
                            sim=args.sim, ros_args=args.ros_args, prefix=args.namespace, executor=args.executor,
                            contract=args.contract, stepping=args.stepping, user_stamped=args.user_stamped,
                            robot_stamped=args.robot_stamped, robot=args.robot, study=args.study)
    except ValueError as exc:
        print(f"sa-qd worker: {exc}", file=sys.stderr)
        return 2
    try:
        service = stack.start(timeout_s=args.wait_timeout, id_check_s=args.id_check)
    except (RuntimeError, KeyboardInterrupt) as exc:
        print(f"sa-qd worker: {exc}", file=sys.stderr)
        stack.close()
        return 1
    print(json.dumps({"event": "ready", "worker_id": worker_id, "service": service,
                      "namespace": stack.namespace, "assist": args.policy, "nodes": args.nodes,
                      "contract": args.contract, "stepping": args.stepping if args.contract == "standard" else None,
                      "executor": args.executor, "study": stack.study_digest,
                      "bag_dir": str(bag_dir) if bag_dir else None}), flush=True)
    return stack.spin()
