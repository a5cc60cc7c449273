"""``sa-qd live SCENARIO.json``: one episode with a real user at wall-clock pace.

The simulated human is replaced by a joystick: a joy teleop node maps ``sensor_msgs/Joy``
from ``--joy-topic`` (default ``/joy``) to the human Twist, or any node publishes that Twist
on ``--twist-topic`` (``--twist-stamped`` for a ``TwistStamped``, e.g. Jazzy's
``teleop_twist_keyboard`` with ``-p stamped:=true``); that input is recorded in the bag
on its own topic. Either way the user's input goes
through the user input node (:mod:`sa_qd_worker.ros.user_input_node`), which clips the
translation to ``--max-speed`` (default 0.05 m/s, the simulated user's top speed: a
keyboard teleop's 0.5 m/s would drive the arm past the objects). The arm node runs at
``--rate`` Hz of wall-clock time and the
assistance node pairs each pose with the latest human Twist (sample-and-hold). Before
tick 0 it waits for the assistance node only (no acknowledgement is asked of a
joystick). The result is printed as JSON and written, with every topic, into a bag
as for a search evaluation.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from sa_qd_assist.policies.registry import POLICY_NAMES
from sa_qd_worker.cli.shared_flags import (
    add_bag_flags,
    add_namespace_flag,
    add_policy_flag,
    add_sim_flag,
    add_study_flag,
    add_wait_timeout,
    apply_study,
)

DEFAULT_NS = "/sa_qd/live"
CONFIG = Path(__file__).resolve().parents[1] / "config" / "joy_teleop.yaml"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario JSON file (see README)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--joy-topic", default=None, help="sensor_msgs/Joy input (default /joy)")
    src.add_argument("--twist-topic", default=None, help="take the human's geometry_msgs/Twist from this topic")
    p.add_argument("--twist-stamped", action="store_true",
                   help="--twist-topic carries geometry_msgs/TwistStamped (default: Twist)")
    p.add_argument("--max-speed", type=float, default=None, metavar="M_S",
                   help="clip the user's translation to this norm [m/s] (default 0.05, the simulated user's)")
    p.add_argument("--joy-config", default=str(CONFIG), help="joy teleop parameter YAML (default: the shipped one)")
    add_policy_flag(p, POLICY_NAMES, default="ho", help="assistance policy (default ho)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ", help="control rate [Hz] (default 40)")
    add_study_flag(p, what="the episode (the scenario must be one the study can make; you are its user)")
    add_sim_flag(p)
    add_namespace_flag(p, default=DEFAULT_NS, help=f"namespace of the nodes (default {DEFAULT_NS})")
    add_bag_flags(p, what="of this episode", old_no_bags="--no-bag")
    add_wait_timeout(p, default=10.0, what="the assistance node", old="--ready-timeout")
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="ROS arguments for every node")


def run(args: argparse.Namespace) -> int:
    from sa_qd_assist.core.scenario import ScenarioError, load_scenario
    from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ

    try:
        scenario = load_scenario(args.scenario)
        study = apply_study(args, {"policy": "ho", "rate": None})
        if study is not None:
            from sa_qd_worker.sim.study_params import check_scenario_fits

            check_scenario_fits(study, scenario)
        rate = DEFAULT_RATE_HZ if args.rate is None else float(args.rate)
        if not 1.0 <= rate <= 1000.0:
            raise ValueError(f"--rate: expected a rate in [1, 1000] Hz, got {rate}")
        from sa_qd_worker.sim.joy_mapping import USER_MAX_SPEED

        max_speed = USER_MAX_SPEED if args.max_speed is None else float(args.max_speed)
        if not 0.0 <= max_speed <= 1.0:
            raise ValueError(f"--max-speed: expected a speed in [0, 1] m/s, got {max_speed}")
        if args.twist_stamped and args.twist_topic is None:
            raise ValueError("--twist-stamped: needs --twist-topic")
        if args.twist_topic is None and not Path(args.joy_config).is_file():
            raise ValueError(f"--joy-config: {args.joy_config} not found")
    except (ScenarioError, ValueError) as exc:
        print(f"sa-qd live: {exc}", file=sys.stderr)
        return 2

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from sa_qd_assist.ros import conversions as cv
    from sa_qd_assist.ros.assistance_node import AssistanceNode
    from sa_qd_assist.ros.ros_common import TOPICS, spin_until_shutdown
    from sa_qd_worker.ros.arm_node import ArmNode, EpisodeConfig
    from sa_qd_worker.ros.bag import EvaluationBag, default_bag_dir, msgtype_name
    from sa_qd_worker.ros.joy_teleop_node import JoyTeleopNode
    from sa_qd_worker.ros.user_input_node import INPUT_TOPIC, UserInputNode

    rclpy.init(args=["sa-qd-live", "--ros-args", *args.ros_args])
    ns = args.namespace
    arm = ArmNode(namespace=ns, parameter_overrides=[Parameter("sim", value=args.sim)])
    assist = AssistanceNode(namespace=ns, parameter_overrides=[
        Parameter("policy", value=args.policy), Parameter("mode", value="live")])
    # the user's raw twist (a teleop's topic, or the joy teleop's output) -> clipped human/cmd_vel
    user = UserInputNode(namespace=ns,
                         cli_args=["--ros-args", "-r", f"{INPUT_TOPIC}:={args.twist_topic or INPUT_TOPIC}"],
                         parameter_overrides=[Parameter("stamped", value=bool(args.twist_stamped)),
                                              Parameter("max_speed", value=max_speed)])
    nodes: list[Any] = [arm, assist, user]
    joy = None
    if args.twist_topic is None:
        joy = JoyTeleopNode(namespace=ns, cli_args=["--ros-args", "--params-file", args.joy_config,
                                                    "-r", f"{TOPICS['joy']}:={args.joy_topic or '/joy'}",
                                                    "-r", f"{TOPICS['user_cmd']}:={INPUT_TOPIC}"])
        nodes.append(joy)
    executor = SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)

    bag = recorder = None
    if not args.no_bags:
        bag_dir = args.bag_dir or os.environ.get("SA_QD_BAG_DIR") or default_bag_dir()
        bag = EvaluationBag(bag_dir, run_id="live", evaluation_id=int(time.time()), worker_id="live",
                            scenario=scenario, scenario_topic=arm.resolve_topic_name(TOPICS["scenario"]),
                            result_topic=arm.resolve_topic_name(TOPICS["result"]),
                            custom_data={"sa_qd.policy": args.policy, "sa_qd.mode": "live"})
        recorder = bag.recorder

    if recorder is not None:
        # The user's raw input is part of the episode too: record it as it arrives (the
        # joystick's Joy, or the teleop's Twist / TwistStamped, subscribed best effort like
        # the user input node, so a best-effort publisher is recorded as well).
        from geometry_msgs.msg import Twist, TwistStamped
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Joy

        if joy is not None:
            in_type, in_topic, in_qos = Joy, joy.resolve_topic_name(TOPICS["joy"]), QoSProfile(depth=100)
        else:
            in_type = TwistStamped if args.twist_stamped else Twist
            in_topic = arm.resolve_topic_name(args.twist_topic)
            in_qos = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                                reliability=ReliabilityPolicy.BEST_EFFORT)
        recorder.add_topic(in_topic, msgtype_name(in_type))

        def tap(data: bytes) -> None:
            if arm.busy and not recorder.closed:
                recorder.write(in_topic, arm.now_ns, data)

        arm.create_subscription(in_type, in_topic, tap, in_qos, raw=True)

    outcome: dict[str, Any] = {}
    t0 = time.perf_counter()

    def done(result: dict | None, error: str) -> None:
        outcome["result"], outcome["error"] = result, error
        rclpy.try_shutdown()

    config = EpisodeConfig(rate_hz=rate, lockstep=False, wait_human=False, wait_assist=True,
                           need_belief=False, ready_timeout_s=args.wait_timeout, sim=args.sim)
    arm.start_episode(scenario, config, on_done=done, recorder=recorder)
    print(json.dumps({"event": "started", "namespace": ns, "episode": arm.episode_id,
                      "human_input": args.twist_topic or (args.joy_topic or "/joy"),
                      "stamped": bool(args.twist_stamped), "max_speed": max_speed}), flush=True)

    def on_exit() -> None:
        if joy is not None and rclpy.ok():
            joy.stop()
        if rclpy.ok():
            user.stop()

    spin_until_shutdown(nodes, executor=executor, on_exit=on_exit)
    result, error = outcome.get("result"), outcome.get("error", "interrupted")
    if result is not None:
        result["policy"] = args.policy
        result["wall_time"] = time.perf_counter() - t0
    msg = cv.result_msg(result, ok=result is not None, error=error or "", run_id="live", worker_id="live")
    out: dict[str, Any] = dict(result) if result is not None else {"ok": False, "error": error}
    if bag is not None:
        if result is None and error == "interrupted":
            bag.abort()  # stays *.partial: the episode never finished
        else:
            out["bag_path"] = str(bag.finish(msg, arm.now_ns))
    print(json.dumps(out))
    return 0 if result is not None else 1
