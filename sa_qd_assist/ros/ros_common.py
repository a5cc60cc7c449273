"""What every sa-qd node shares: topic names, QoS profiles, the spin/shutdown pattern.

Topic names are relative (see docs/topics.md), so a node started in a worker's namespace
(``/sa_qd/workers/<id>``, :mod:`sa_qd_worker.ros.worker_names`) uses
``/sa_qd/workers/<id>/ee_pose`` and ``--ros-args -r`` remaps any of them.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = [
    "EXECUTOR_ENV",
    "LATCHED_QOS",
    "LOCKSTEP_QOS",
    "PARENT_PID_ENV",
    "SERVICE_QOS",
    "TOPICS",
    "lean_node_kwargs",
    "make_executor",
    "publisher",
    "spin_until_shutdown",
    "steady_clock",
    "subscription",
    "watch_parent",
]

#: Relative topic names of the contract (key -> name). Remap with ``-r name:=other``.
TOPICS: dict[str, str] = {
    "clock": "clock",                  # rosgraph_msgs/Clock, sim time (arm)
    "joint_states": "joint_states",    # sensor_msgs/JointState (arm)
    "ee_pose": "ee_pose",              # geometry_msgs/PoseStamped (arm)
    "scene": "scene",                  # sa_qd_msgs/Scene, latched (arm)
    "episode_start": "episode_start",  # sa_qd_msgs/EpisodeStart, latched (arm)
    "episode_ack": "episode_ack",      # sa_qd_msgs/EpisodeAck (human)
    "user_cmd": "human/cmd_vel",       # geometry_msgs/Twist (human or joystick teleop)
    "robot_cmd": "cmd_vel",            # geometry_msgs/Twist (assistance)
    "belief": "belief",                # sa_qd_msgs/Belief (assistance)
    "joy": "joy",                      # sensor_msgs/Joy (joystick driver -> joy teleop)
    "result": "result",                # sa_qd_msgs/EvaluationResult (worker)
    "scenario": "scenario",            # sa_qd_msgs/Scenario (bag only)
    # the standard contract (docs/topics.md, "Plugging in your own node")
    "goals": "goals",                  # geometry_msgs/PoseArray, latched (arm): one pose per goal
    "grasp_poses": "grasp_poses",      # geometry_msgs/PoseArray, latched (arm): every grasp target
    "objects": "objects",              # visualization_msgs/MarkerArray, latched (arm)
    "user_sim": "sim_user/cmd_vel",    # geometry_msgs/Twist (simulated human -> arm, relayed on user_cmd)
}

#: Lockstep topics: reliable, deep history (no command may be dropped).
LOCKSTEP_QOS = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: Scene / EpisodeStart: the last one is delivered to late joiners (transient local).
LATCHED_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: EvaluateScenario, both sides: the default depth 10 drops requests silently.
SERVICE_QOS = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)

#: Environment variable: a child node exits when its parent (this pid) is gone.
PARENT_PID_ENV = "SA_QD_PARENT_PID"


def publisher(node: Node, msg_type: type, key: str, qos: QoSProfile):
    """``node.create_publisher`` on ``TOPICS[key]`` without the default QoS-event handlers
    (two waitables per endpoint that the executor rebuilds into its wait set every
    iteration; a QoS mismatch still shows up as "not connected" in the arm's checks)."""
    return node.create_publisher(msg_type, TOPICS[key], qos,
                                 event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def subscription(node: Node, msg_type: type, key: str, callback: Callable, qos: QoSProfile, *,
                 raw: bool = False):
    """``node.create_subscription`` on ``TOPICS[key]``, lean like :func:`publisher`."""
    return node.create_subscription(msg_type, TOPICS[key], callback, qos, raw=raw,
                                    event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))


def lean_node_kwargs(parameter_overrides: Sequence | None = None) -> dict:
    """Node kwargs for nodes sharing the worker's executor: no parameter services and no
    type-description service (fewer entities in every executor iteration)."""
    from rclpy.parameter import Parameter

    overrides = [Parameter("start_type_description_service", value=False), *(parameter_overrides or [])]
    return {"start_parameter_services": False, "parameter_overrides": overrides}


def steady_clock() -> Clock:
    """A steady (monotonic wall) clock for timeouts and live pacing, whatever use_sim_time is."""
    return Clock(clock_type=ClockType.STEADY_TIME)


def watch_parent(node: Node, period_s: float = 0.5) -> None:
    """If ``$SA_QD_PARENT_PID`` is set, shut the node's context down once that process is
    gone (its worker was killed), so no orphan node keeps publishing."""
    raw = os.environ.get(PARENT_PID_ENV)
    if not raw:
        return
    parent = int(raw)

    def check() -> None:
        if os.getppid() != parent:
            node.get_logger().warning(f"parent process {parent} is gone: shutting down")
            node.context.try_shutdown()

    node.create_timer(period_s, check, clock=steady_clock())


#: Environment variable naming the executor of a node process: ``single`` (rclpy's
#: SingleThreadedExecutor, the default of a standalone node) or ``events`` (rclpy's C++
#: EventsExecutor, what a worker uses and passes to the children it starts).
EXECUTOR_ENV = "SA_QD_EXECUTOR"


def make_executor(kind: str | None = None):
    """An executor by name (``single`` | ``events``; None: ``$SA_QD_EXECUTOR`` or ``single``).

    Raises:
        ValueError: an unknown name.
    """
    kind = kind or os.environ.get(EXECUTOR_ENV) or "single"
    if kind == "single":
        return SingleThreadedExecutor()
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    raise ValueError(f"executor: expected 'single' or 'events', got {kind!r}")


def spin_until_shutdown(nodes: Sequence[Node], *, executor=None,
                        on_exit: Callable[[], None] | None = None) -> int:
    """Spin ``nodes`` in one executor until SIGINT/SIGTERM or shutdown, then clean up
    (the ros2/demos pattern: destroy every node, ``rclpy.try_shutdown()``).

    Returns:
        0.
    """
    executor = executor or make_executor()
    for node in nodes:
        executor.add_node(node)
    try:
        if isinstance(executor, SingleThreadedExecutor):
            executor.spin()
        else:
            # rclpy 7.1's EventsExecutor.spin() ignores shutdown (measured: it hangs, even on
            # SIGTERM); its spin_once() behaves.
            while executor.context.ok() if hasattr(executor, "context") else rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if on_exit is not None:
            on_exit()
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
