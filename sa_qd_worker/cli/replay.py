"""``sa-qd replay BAG``: play an evaluation bag back on ROS 2, re-simulate it, or plot it.

* default: publish every recorded message on its recorded topic (fully-qualified names,
  remappable with ``--ros-args -r /old:=/new``) with its recorded type and QoS (latched
  topics stay latched), at the recorded pace (log-time gaps divided by ``--rate``), like
  ``ros2 bag play``. Bags are stamped in sim time, so ``--rate 1`` replays at sim pace.
* ``--resimulate``: run the stored scenario again in-process with the stored policy, sim
  mode and rate, and report whether the result is identical to the stored one (exit 0 if
  identical, 1 if not).
* ``--plot OUT.png``: draw the recorded episode (top view and belief over time).
* ``--video OUT.gif|OUT.mp4|OUT.png``: render the arm (from the recorded joint states),
  bottles, obstacle and the user's waypoints with PyBullet's CPU renderer, the belief as
  bars, at ``--fps`` frames per second of sim time (MP4 needs ffmpeg; PNG = the last frame).

``--resimulate`` / ``--plot`` / ``--video`` replace the playback unless ``--play`` is also
given. Playback publishes the visualization topics (``/tf``, ``/scene_markers``, ...) only
where their Python message packages (``tf2_msgs``, ``visualization_msgs``) are installed;
it skips (and reports) topics of any type it cannot import.
Prints one JSON object with what was done.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from pathlib import Path
from typing import Any


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="rosbag2 folder written by a worker (sa-qd worker / sa-qd live)")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed factor (default 1 = recorded pace)")
    p.add_argument("--delay", type=float, default=0.5, help="wait before the first message [s] (discovery)")
    p.add_argument("--wait-for", action="append", default=[], metavar="TOPIC",
                   help="before playing, wait (max 30 s) until TOPIC has a subscriber (repeatable)")
    p.add_argument("--resimulate", action="store_true",
                   help="re-run the stored scenario in-process and report whether the result is identical")
    p.add_argument("--plot", metavar="OUT.png", help="draw the recorded episode")
    p.add_argument("--video", metavar="OUT.gif", help="render the episode: .gif, .mp4 (needs ffmpeg) or .png")
    p.add_argument("--fps", type=float, default=10.0, help="--video: frames per second of sim time (default 10)")
    p.add_argument("--size", default="320x240", metavar="WxH", help="--video: image size (default 320x240)")
    p.add_argument("--play", action="store_true", help="also play back with --resimulate / --plot / --video")
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="ROS arguments of the replay node (e.g. -r /old/topic:=/new/topic)")


def _msg_class(msgtype: str) -> type:
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _importable(msgtype: str) -> bool:
    try:
        _msg_class(msgtype)
    except (ImportError, AttributeError):
        return False
    return True


def _load(bag: Path) -> tuple[list[tuple[str, str, int, bytes]], dict[str, bool]]:
    """(messages as (topic, msgtype, log_ns, raw) in log order, {topic: latched})."""
    from rosbags.highlevel import AnyReader

    from sa_qd_worker.ros.bag import typestore

    with AnyReader([bag], default_typestore=typestore()) as reader:
        latched = {}
        for c in reader.connections:
            qos = getattr(c.ext, "offered_qos_profiles", []) or []
            latched[c.topic] = any(getattr(q.durability, "name", "") == "TRANSIENT_LOCAL" for q in qos)
        msgs = [(c.topic, c.msgtype, t, bytes(raw)) for c, t, raw in reader.messages()]
    return msgs, latched


def _only(msgs: list, suffix: str, msgtype: str) -> list[Any]:
    from rclpy.serialization import deserialize_message

    cls = _msg_class(msgtype)
    return [deserialize_message(raw, cls) for topic, mt, _, raw in msgs
            if mt == msgtype and topic.rsplit("/", 1)[-1] == suffix]


def play(msgs: list[tuple[str, str, int, bytes]], latched: dict[str, bool], *, rate: float, delay: float,
         ros_args: list[str], wait_for: list[str] = ()) -> dict[str, Any]:
    """Publish ``msgs`` at the recorded pace / ``rate``; returns {topic: count}, duration."""
    import rclpy

    from sa_qd_assist.ros.ros_common import LATCHED_QOS, LOCKSTEP_QOS

    rclpy.init(args=["sa-qd-replay", "--ros-args", *ros_args])
    node = rclpy.create_node("sa_qd_replay")
    counts: dict[str, int] = {}
    skipped = sorted({f"{topic} ({msgtype})" for topic, msgtype, _, _ in msgs if not _importable(msgtype)})
    msgs = [m for m in msgs if _importable(m[1])]
    try:
        pubs = {}
        for topic, msgtype, _, _ in msgs:
            if topic not in pubs:
                pubs[topic] = node.create_publisher(_msg_class(msgtype), topic,
                                                    LATCHED_QOS if latched.get(topic) else LOCKSTEP_QOS)
        t_wait = time.monotonic()
        by_name = {p.topic_name: p for p in pubs.values()}
        unknown = [t for t in wait_for if t not in by_name]
        if unknown:
            raise ValueError(f"--wait-for: not a (remapped) topic of the bag: {', '.join(unknown)}")
        while any(by_name[t].get_subscription_count() < 1 for t in wait_for):
            if time.monotonic() - t_wait > 30.0:
                raise ValueError(f"--wait-for: no subscriber within 30 s on {', '.join(wait_for)}")
            time.sleep(0.02)
        waited = time.monotonic() - t_wait
        time.sleep(max(0.0, delay))
        matched = {p.topic_name: p.get_subscription_count() for p in pubs.values()}
        t_first = msgs[0][2] if msgs else 0
        start = time.monotonic()
        for topic, _, t, raw in msgs:
            if not rclpy.ok():
                break
            due = start + (t - t_first) / 1e9 / rate
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            pubs[topic].publish(raw)
            counts[pubs[topic].topic_name] = counts.get(pubs[topic].topic_name, 0) + 1
        duration = time.monotonic() - start
        time.sleep(0.2)  # let reliable deliveries finish before the publishers go away
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return {"published": sum(counts.values()), "topics": counts, "duration_s": duration,
            "subscribers_at_start": matched, "waited_s": waited, "skipped": skipped}


def resimulate(msgs: list) -> dict[str, Any]:
    """Re-run the stored scenario in-process; compare with the stored result."""
    from sa_qd_assist.ros import conversions as cv
    from sa_qd_worker.sim.episode import evaluate_scenario

    scenarios = _only(msgs, "scenario", "sa_qd_msgs/msg/Scenario")
    results = _only(msgs, "result", "sa_qd_msgs/msg/EvaluationResult")
    if not scenarios or not results:
        raise ValueError("the bag holds no scenario or no result message (not an evaluation bag?)")
    stored_msg = results[-1]
    if not stored_msg.ok:
        raise ValueError(f"the stored evaluation failed ({stored_msg.error}): nothing to compare")
    if stored_msg.policy == "external":
        raise ValueError("the bag was recorded with an external assistance node: it cannot be re-simulated")
    stored = cv.result_dict_from_msg(stored_msg)
    scenario = cv.scenario_dict_from_msg(scenarios[0])
    fresh = evaluate_scenario(scenario, {"policy": stored["policy"], "sim": stored["sim"],
                                         "rate_hz": stored["rate_hz"], "robot": _robot(msgs)})
    keys = [k for k in fresh if k not in ("wall_time",)]
    diff = {k: {"stored": stored.get(k), "resimulated": fresh[k]} for k in keys if stored.get(k) != fresh[k]}
    return {"identical": not diff, "differences": diff, "policy": stored["policy"],
            "assessment": fresh["assessment"], "outcome": fresh.get("outcome")}


def _robot(msgs: list) -> str | None:
    """The built-in robot the bag's ``joint_states`` name (None: the default, jaco2)."""
    from sa_qd_worker.sim.robots import robot_for_joints

    states = _only(msgs, "joint_states", "sensor_msgs/msg/JointState")
    return robot_for_joints(states[0].name) if states else None


def plot(msgs: list, out: str) -> None:
    """Top view of the recorded end-effector path and the belief over time."""
    from sa_qd_assist.core.scenario import Scenario, build_scene
    from sa_qd_assist.ros import conversions as cv
    from sa_qd_worker.sim.human_model import SimulatedHuman
    from sa_qd_worker.sim.scenario_plot import plot_episode

    scenario = Scenario.from_dict(cv.scenario_dict_from_msg(_only(msgs, "scenario", "sa_qd_msgs/msg/Scenario")[0]))
    poses = _only(msgs, "ee_pose", "geometry_msgs/msg/PoseStamped")
    beliefs = _only(msgs, "belief", "sa_qd_msgs/msg/Belief")[1:]  # the first is the ready signal
    results = _only(msgs, "result", "sa_qd_msgs/msg/EvaluationResult")
    trace = {
        "t": [cv.stamp_ns(p) / 1e9 for p in poses],
        "ee_pos": [cv.pose_from_msg(p)[0].tolist() for p in poses],
        "belief": [list(b.probabilities) for b in beliefs],
        "waypoints": SimulatedHuman(scenario, build_scene(scenario)).waypoints.tolist(),
    }
    result = cv.result_dict_from_msg(results[-1]) if results else {}
    plot_episode(scenario, trace, result, out)


def video(msgs: list, out: str, *, fps: float, size: str) -> dict[str, Any]:
    """Render the recorded joint states at ``fps`` frames per second of sim time."""
    from sa_qd_assist.core.scenario import Scenario, build_scene
    from sa_qd_assist.ros import conversions as cv
    from sa_qd_worker.sim.human_model import SimulatedHuman
    from sa_qd_worker.sim.render import EpisodeRenderer, VideoError, write_video

    if not fps > 0:
        raise VideoError(f"--fps: expected a value > 0, got {fps}")
    try:
        width, height = (int(v) for v in size.lower().split("x"))
        if not (16 <= width <= 4096 and 16 <= height <= 4096):
            raise ValueError
    except ValueError:
        raise VideoError(f"--size: expected WxH in pixels (16..4096), got {size!r}") from None
    t0 = time.perf_counter()
    scenarios = _only(msgs, "scenario", "sa_qd_msgs/msg/Scenario")
    if not scenarios:
        raise VideoError("the bag holds no scenario message (not an evaluation bag?)")
    scenario = Scenario.from_dict(cv.scenario_dict_from_msg(scenarios[0]))
    scene = build_scene(scenario)
    states = _only(msgs, "joint_states", "sensor_msgs/msg/JointState")
    beliefs = [(cv.stamp_ns(b), list(b.probabilities)) for b in _only(msgs, "belief", "sa_qd_msgs/msg/Belief")]
    results = _only(msgs, "result", "sa_qd_msgs/msg/EvaluationResult")
    outcome = results[-1].outcome if results else ""
    starts = _only(msgs, "episode_start", "sa_qd_msgs/msg/EpisodeStart")
    rule = starts[0].advance_rule if starts and starts[0].advance_rule else None
    kwargs = {"advance_rule": rule} if rule else {}
    waypoints = SimulatedHuman(scenario, scene, **kwargs).waypoints
    step_ns = 1e9 / fps
    picked, next_t = [], 0.0
    for i, st in enumerate(states):  # one state per frame period, and always the last one
        t = cv.stamp_ns(st)
        if t >= next_t or i == len(states) - 1:
            picked.append(st)
            next_t = t + step_ns
    if Path(out).suffix.lower() == ".png":  # one picture: the last state only
        picked = picked[-1:]
    frames = []
    with EpisodeRenderer(scene, waypoints=waypoints, human_goal=scenario.human_goal,
                         width=width, height=height, robot=_robot(msgs)) as renderer:
        bi, belief = 0, None
        for n, st in enumerate(picked):
            t = cv.stamp_ns(st)
            while bi < len(beliefs) and beliefs[bi][0] <= t:
                belief = beliefs[bi][1]
                bi += 1
            caption = f"t = {t / 1e9:5.2f} s" + (f"  {outcome}" if n == len(picked) - 1 and outcome else "")
            frames.append(renderer.render(dict(zip(st.name, st.position, strict=True)), belief=belief,
                                          caption=caption))
    path = write_video(frames, out, fps=fps)
    return {"path": str(path), "frames": len(frames), "bytes": path.stat().st_size,
            "seconds": round(time.perf_counter() - t0, 3)}


def run(args: argparse.Namespace) -> int:
    bag = Path(args.bag)
    if bag.name.endswith(".partial") or not (bag / "metadata.yaml").is_file():
        print(f"sa-qd replay: {bag} is not a complete rosbag2 folder (no metadata.yaml; a *.partial "
              f"folder is an evaluation that never finished)", file=sys.stderr)
        return 2
    if not args.speed > 0:
        print(f"sa-qd replay: --speed: expected a value > 0, got {args.speed}", file=sys.stderr)
        return 2
    try:
        msgs, latched = _load(bag)
    except Exception as exc:  # an untrusted file: any reader failure is a message, never a traceback
        first = (str(exc).strip().splitlines() or [""])[0][:300]
        print(f"sa-qd replay: {bag}: cannot read the bag ({type(exc).__name__}: {first}); a truncated, empty or "
              "missing .mcap, or a damaged metadata.yaml", file=sys.stderr)
        return 2
    out: dict[str, Any] = {"bag": str(bag), "messages": len(msgs)}
    rc = 0
    try:
        if args.resimulate:
            out["resimulate"] = resimulate(msgs)
            rc = 0 if out["resimulate"]["identical"] else 1
        if args.plot:
            plot(msgs, args.plot)
            out["plot"] = args.plot
        if args.video:
            out["video"] = video(msgs, args.video, fps=args.fps, size=args.size)
    except ValueError as exc:
        print(f"sa-qd replay: {exc}", file=sys.stderr)
        return 2
    if args.play or not (args.resimulate or args.plot or args.video):
        try:
            out["play"] = play(msgs, latched, rate=args.speed, delay=args.delay, ros_args=args.ros_args,
                               wait_for=args.wait_for)
        except ValueError as exc:
            print(f"sa-qd replay: {exc}", file=sys.stderr)
            return 2
    print(json.dumps(out))
    return rc
