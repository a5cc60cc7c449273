#!/usr/bin/env python3
"""The real ``teleop_twist_keyboard`` node drives ``sa-qd live``; its Twist is in the bag.

    scripts/checks/keyboard_check.py /path/to/teleop_twist_keyboard.py [--stamped] [--both]
    SA_QD_TELEOP_KEYBOARD=/path/to/teleop_twist_keyboard.py scripts/checks/keyboard_check.py

The file is ros2/teleop_twist_keyboard's node, unmodified and not shipped with sa-qd (BSD
licence; it has no wheel on the package indexes). The check:

1. starts it with ``python FILE --ros-args -r cmd_vel:=/cmd_vel`` (``--stamped``: also
   ``-p stamped:=true -p frame_id:=base_link``, Jazzy's 2.4.0+) with a pseudo-terminal as its
   stdin, stdout and stderr (it reads single keys from its tty with termios);
2. starts ``sa-qd live SCENARIO --twist-topic /cmd_vel [--twist-stamped]``;
3. types keys like a person: every 0.1 s the holonomic key (``i`` forward, ``,`` back,
   ``J``/``L`` strafe left/right, ``U``/``O``/``M``/``>`` diagonals; the key table is read from
   the file's own ``moveBindings``) whose direction is nearest to the direction from the end
   effector (``ee_pose``) to the nearest target pose of the scenario's ``human_goal``
   (``scene``), typed only when it changes, each one while the node waits in raw mode, and
   confirmed by its message on the topic and its clipped value on ``human/cmd_vel`` (typed
   again, up to 3 times, if not); ``k`` (stop) first (so that no driving key is lost while
   the node's publisher is still matching) and within 2 mm;
4. waits for the episode to end, types Ctrl-C (the node's quit key) and ends every process;
5. opens the episode's bag with rosbags and checks: the input topic is recorded with the
   node's type; every recorded input equals ``binding * 0.5`` (the node's default speed) of
   a typed key, in the order typed (a key typed again counted once), missing at most the
   first and the last (typed after the goal was reached); stamped:
   ``header.frame_id`` and non-decreasing, non-zero stamps; every ``human/cmd_vel`` is one
   recorded input clipped to sa-qd live's ``--max-speed`` (0.05 m/s; rotation zeroed) or zero, and each
   recorded input's clipped value is there; one ``ee_pose`` per tick; the end effector ended
   at most half as far from the goal as it started.

Exit 0: passed (a JSON summary on stdout with ``--json``); 1: a check failed (the message
says which); 2: bad arguments or no file; 3: ``--stamped`` asked of a file without the
``stamped`` parameter (ros2/teleop_twist_keyboard < 2.4.0). Every ROS process runs with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, its own ``ROS_DOMAIN_ID`` (``--domain-id``, default
a fresh one) and a temporary ``ROS_LOG_DIR``; each is ended by its process id.
tests/ros/test_teleop_keyboard.py runs this with ``SA_QD_TELEOP_KEYBOARD`` set and skips without.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import os
import select
import sys
import tempfile
import termios
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]

ENV_VAR = "SA_QD_TELEOP_KEYBOARD"
DEFAULT_SCENARIO = ROOT / "examples" / "scenarios" / "separated.json"
NAMESPACE = "/sa_qd/live"
#: The node's default speeds (``speed = 0.5``, ``turn = 1.0`` in 2.x).
SPEED, TURN = 0.5, 1.0
STOP_KEY = "k"  # not bound: "anything else : stop"
QUIT_KEY = "\x03"  # Ctrl-C, read as a character in raw mode
#: Preferred key per direction (x, y) (the first one found in moveBindings is used otherwise).
PREFERRED = {(1, 0): "i", (-1, 0): ",", (0, 1): "J", (0, -1): "L",
             (1, 1): "U", (1, -1): "O", (-1, 1): "M", (-1, -1): ">"}
EXIT_FAIL, EXIT_USAGE, EXIT_UNSUPPORTED = 1, 2, 3


class CheckError(Exception):
    """A check failed (exit 1)."""


class UnsupportedError(Exception):
    """The file cannot do what was asked (exit 3)."""


# --- the node's file -------------------------------------------------------------------------


def read_bindings(path: Path) -> tuple[dict[str, tuple[float, ...]], bool]:
    """(``moveBindings`` of the file, parsed without running it; whether it declares ``stamped``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    bindings = None
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "moveBindings"
                                                for t in node.targets):
            bindings = ast.literal_eval(node.value)
    if not isinstance(bindings, dict) or not bindings:
        raise CheckError(f"{path}: no moveBindings table: not a teleop_twist_keyboard.py")
    stamped = any(isinstance(n, ast.Call) and getattr(n.func, "attr", "") == "declare_parameter"
                  and n.args and isinstance(n.args[0], ast.Constant) and n.args[0].value == "stamped"
                  for n in ast.walk(tree))
    return {k: tuple(float(v) for v in b) for k, b in bindings.items()}, stamped


def expected_twist(bindings: dict[str, tuple[float, ...]], key: str) -> tuple[float, ...]:
    """The Twist (linear x y z, angular x y z) the node publishes for ``key`` at its default speeds."""
    if key not in bindings:
        return (0.0,) * 6
    x, y, z, th = bindings[key]
    return (x * SPEED, y * SPEED, z * SPEED, 0.0, 0.0, th * TURN)


def direction_keys(bindings: dict[str, tuple[float, ...]]) -> dict[tuple[int, int], str]:
    """Direction (x, y) in {-1, 0, 1}^2 -> a key whose binding is that translation, no z, no turn."""
    out: dict[tuple[int, int], str] = {}
    for key, (x, y, z, th) in bindings.items():
        d = (int(x), int(y))
        if z == 0 and th == 0 and d != (0, 0) and d not in out:
            out[d] = key
    for d, key in PREFERRED.items():
        if bindings.get(key, (None,))[:4] == (float(d[0]), float(d[1]), 0.0, 0.0):
            out[d] = key
    missing = [d for d in PREFERRED if d not in out]
    if missing:
        raise CheckError(f"moveBindings has no key for the directions {missing} (no holonomic keys?)")
    return out


# --- processes --------------------------------------------------------------------------------


class Pty:
    """A pseudo-terminal: the slave is the node's stdin/stdout/stderr; a thread drains the master."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        self.output = bytearray()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()

    def _drain(self) -> None:
        while not self._stop.is_set():
            r, _, _ = select.select([self.master], [], [], 0.1)
            if r:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    return
                if not data:
                    return
                self.output += data

    def raw(self) -> bool:
        """Whether the node has the tty in raw mode (it does so only while it waits for a key)."""
        return not termios.tcgetattr(self.slave)[3] & termios.ICANON

    def type(self, key: str, timeout_s: float = 3.0) -> None:
        """Write ``key`` once the node waits for it (a key typed in cooked mode is flushed by
        the node's next ``tty.setraw``, ``TCSAFLUSH``, as a too-fast typist's would be)."""
        deadline = time.monotonic() + timeout_s
        while not self.raw():
            if time.monotonic() > deadline:
                raise CheckError(f"the keyboard node never put its terminal in raw mode within {timeout_s} s")
            time.sleep(0.005)
        os.write(self.master, key.encode())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        for fd in (self.slave, self.master):
            try:
                os.close(fd)
            except OSError:
                pass


def _last_json(text: str) -> dict[str, Any] | None:
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except ValueError:
                continue
    return None


# --- the check --------------------------------------------------------------------------------


def run_check(teleop: Path, *, stamped: bool = False, frame_id: str = "base_link",
              scenario: Path = DEFAULT_SCENARIO, policy: str = "ho", topic: str = "/cmd_vel",
              max_speed: float = 0.05, out_dir: Path | None = None, domain_id: int | None = None,
              timeout_s: float = 120.0, log=print) -> dict[str, Any]:
    """Run the check once; returns the summary. Raises CheckError / UnsupportedError."""
    bindings, has_stamped = read_bindings(teleop)
    if stamped and not has_stamped:
        raise UnsupportedError(f"{teleop}: no 'stamped' parameter (ros2/teleop_twist_keyboard 2.4.0+, Jazzy, has it)")
    dirs = direction_keys(bindings)
    human_goal = int(json.loads(scenario.read_text())["human_goal"])
    out_dir = Path(out_dir or tempfile.mkdtemp(prefix="sa-qd-keyboard-"))
    out_dir.mkdir(parents=True, exist_ok=True)
    bag_dir = out_dir / "bags"

    from sa_qd_worker.ros.processes import RosProcessGroup

    group = RosProcessGroup(domain_id=domain_id, log_dir=out_dir / "roslog")
    group.apply_to_current_process()
    pty = Pty()
    typed: list[dict[str, Any]] = []
    ctx = None
    try:
        import rclpy
        from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
        from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from sa_qd_msgs.msg import Scene

        ctx = rclpy.Context()
        rclpy.init(context=ctx, args=[])
        node = rclpy.create_node("keyboard_check", context=ctx)
        state: dict[str, Any] = {"scene": None, "ee": None, "echo": [], "human": []}
        lock = threading.Lock()
        in_type = TwistStamped if stamped else Twist

        def on_scene(msg: Any) -> None:
            state["scene"] = msg

        def on_pose(msg: Any) -> None:
            p = msg.pose.position
            state["ee"] = (p.x, p.y, p.z)

        def on_input(msg: Any) -> None:
            t = msg.twist if stamped else msg
            with lock:
                state["echo"].append((time.monotonic(), (t.linear.x, t.linear.y, t.linear.z,
                                                         t.angular.x, t.angular.y, t.angular.z)))

        def on_human(t: Any) -> None:
            with lock:
                state["human"].append((t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z))

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(Scene, f"{NAMESPACE}/scene", on_scene, latched)
        node.create_subscription(PoseStamped, f"{NAMESPACE}/ee_pose", on_pose, 100)
        node.create_subscription(in_type, topic, on_input,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
        node.create_subscription(Twist, f"{NAMESPACE}/human/cmd_vel", on_human, 100)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)

        def spin() -> None:
            try:
                executor.spin()
            except ExternalShutdownException:
                pass

        spinner = threading.Thread(target=spin, daemon=True)
        spinner.start()

        params = ["-p", "stamped:=true", "-p", f"frame_id:={frame_id}"] if stamped else []
        kb = group.start([sys.executable, str(teleop), "--ros-args", "-r", f"cmd_vel:={topic}", *params],
                         name="teleop_twist_keyboard", stdin=pty.slave, stdout=pty.slave, stderr=pty.slave)
        deadline = time.monotonic() + 60
        while not (node.count_publishers(topic) >= 1 and pty.raw()):
            if kb.poll() is not None:
                raise CheckError(f"the keyboard node exited ({kb.returncode}):\n{pty.output.decode(errors='replace')}")
            if time.monotonic() > deadline:
                raise CheckError(f"the keyboard node has no publisher on {topic} after 60 s:\n"
                                 f"{pty.output.decode(errors='replace')}")
            time.sleep(0.05)
        log(f"[keyboard] {teleop.name} (pid {kb.pid}) publishes {in_type.__name__} on {topic}; "
            f"domain {group.domain_id}")

        live_log = out_dir / "live.log"
        live_args = ["-m", "sa_qd_master.cli.main", "live", str(scenario), "--twist-topic", topic,
                     "--policy", policy, "--max-speed", str(max_speed), "--bag-dir", str(bag_dir),
                     *(["--twist-stamped"] if stamped else [])]
        live = group.python(*live_args, name="live", stdout=live_log.open("wb"), cwd=str(ROOT))
        log(f"[keyboard] sa-qd live {scenario.name} --twist-topic {topic}{' --twist-stamped' if stamped else ''} "
            f"(pid {live.pid})")

        def live_text() -> str:
            return live_log.read_text(errors="replace") if live_log.exists() else ""

        deadline = time.monotonic() + 60
        # started; the scene is latched; the user input node's subscription is seen (with this one's)
        while not ('"event": "started"' in live_text() and state["scene"] is not None
                   and node.count_subscribers(topic) >= 2):
            if live.poll() is not None:
                raise CheckError(f"sa-qd live exited ({live.returncode}) before starting:\n{live_text()[-3000:]}")
            if time.monotonic() > deadline:
                raise CheckError(f"sa-qd live not started within 60 s:\n{live_text()[-3000:]}")
            time.sleep(0.02)
        t_wait = time.monotonic() + 2.0  # the bag's subscription (sa-qd live records the input)
        while node.count_subscribers(topic) < 3 and time.monotonic() < t_wait:
            time.sleep(0.02)
        time.sleep(0.3)  # let the keyboard's publisher match them too
        scene = state["scene"]
        targets = [(p.position.x, p.position.y, p.position.z) for p in scene.goals[human_goal].target_poses]
        t_started = time.monotonic()

        def error() -> tuple[float, float, float]:
            ee = state["ee"]
            tx, ty, _ = min(targets, key=lambda t: math.hypot(t[0] - ee[0], t[1] - ee[1]))
            ex, ey = tx - ee[0], ty - ee[1]
            return ex, ey, math.hypot(ex, ey)

        def press(key: str) -> bool:
            """Type ``key``; True once the node published it and the user input node passed it on
            (its clipped value on human/cmd_vel); typed again otherwise (3 keystrokes at most: the
            first key can go before the node's publisher has matched sa-qd's subscriptions)."""
            want = expected_twist(bindings, key)
            clipped = _clip(want, max_speed)
            for attempt in range(3):
                with lock:
                    n0, h0 = len(state["echo"]), len(state["human"])
                pty.type(key)
                t0 = time.monotonic()
                typed.append({"key": key, "t": round(t0 - t_started, 3), "try": attempt + 1, "confirmed": False})
                while time.monotonic() - t0 < 1.0 and live.poll() is None:
                    with lock:
                        sent = want in [v for _, v in state["echo"][n0:]]
                        passed = any(_close(h, clipped) for h in state["human"][h0:])
                    if sent and passed:
                        typed[-1]["confirmed"] = True
                        return True
                    time.sleep(0.005)
                if live.poll() is not None:
                    return True  # the episode ended meanwhile
            return False

        # first a stop key, typed until it came through: then the node's publisher has matched
        # sa-qd's subscriptions, and no driving key is lost to discovery
        if not press(STOP_KEY):
            raise CheckError(f"key {STOP_KEY!r} typed 3 times: no message on {topic} passed on to "
                             f"{NAMESPACE}/human/cmd_vel")
        current = STOP_KEY
        deadline = time.monotonic() + timeout_s
        while live.poll() is None:
            if time.monotonic() > deadline:
                raise CheckError(f"the episode did not end within {timeout_s} s")
            if state["ee"] is not None:
                ex, ey, dist = error()
                if dist < 0.002:
                    key = STOP_KEY
                else:
                    sector = round(math.atan2(ey, ex) / (math.pi / 4)) % 8
                    d = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)][sector]
                    key = dirs[d]
                if key != current and live.poll() is None:
                    if not press(key):
                        raise CheckError(f"key {key!r} typed 3 times: no message on {topic} passed on to "
                                         f"{NAMESPACE}/human/cmd_vel")
                    current = key
            time.sleep(0.1)
        live.wait(timeout=30)
        text = live_text()
        result = _last_json(text)
        if live.returncode != 0 or not result or "bag_path" not in result:
            raise CheckError(f"sa-qd live exited {live.returncode} without a result and bag:\n{text[-3000:]}")
        # quit the node as a person would (Ctrl-C is a character in raw mode), then check it left
        try:
            pty.type(QUIT_KEY, timeout_s=5.0)
            kb_rc = kb.wait(timeout=15)
        except Exception:  # ended below by the group anyway
            kb_rc = None
        log(f"[keyboard] episode over: {result.get('outcome')} after {result.get('assessment'):.3f} s "
            f"(sim); keyboard node exit {kb_rc}")
        summary = analyse_bag(Path(result["bag_path"]), topic=topic, stamped=stamped, frame_id=frame_id,
                              bindings=bindings, typed=[t["key"] for t in typed],
                              ns=NAMESPACE, max_speed=max_speed, ticks=int(result["ticks"]), targets=targets)
        summary.update(teleop=str(teleop), stamped=stamped, scenario=str(scenario), policy=policy,
                       domain_id=group.domain_id, outcome=result.get("outcome"), reached=result.get("reached"),
                       assessment=result.get("assessment"), ticks=result.get("ticks"),
                       keystrokes="".join(t["key"] for t in typed), retyped=sum(t["try"] > 1 for t in typed),
                       keyboard_exit=kb_rc)
        return summary
    finally:
        if ctx is not None:
            try:
                rclpy.shutdown(context=ctx)
            except Exception:  # already shut down
                pass
        group.stop()
        pty.close()


def _clip(v: tuple[float, ...], max_speed: float) -> tuple[float, ...]:
    """teleop -> human/cmd_vel as the user input node does it (written out here, not imported)."""
    n = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    s = max_speed / n if n > max_speed else 1.0
    return (v[0] * s, v[1] * s, v[2] * s, 0.0, 0.0, 0.0)


def _close(a: tuple[float, ...], b: tuple[float, ...], tol: float = 1e-12) -> bool:
    return all(abs(x - y) <= tol for x, y in zip(a, b, strict=True))


def _contiguous_in(seq: list, sub: list) -> bool:
    n = len(sub)
    return any(seq[i:i + n] == sub for i in range(len(seq) - n + 1))


def _runs(seq: list) -> list:
    """``seq`` with consecutive repeats merged (a key typed again is the same message again)."""
    return [v for i, v in enumerate(seq) if i == 0 or v != seq[i - 1]]


def analyse_bag(bag: Path, *, topic: str, stamped: bool, frame_id: str, bindings: dict, typed: list[str],
                ns: str, max_speed: float, ticks: int,
                targets: list[tuple[float, float, float]]) -> dict[str, Any]:
    """Open ``bag`` with rosbags and check it (see the module docstring); returns the facts."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    want_type = "geometry_msgs/msg/TwistStamped" if stamped else "geometry_msgs/msg/Twist"
    human_topic = f"{ns}/human/cmd_vel"
    inputs: list[tuple[float, ...]] = []
    headers: list[tuple[int, str]] = []
    human: list[tuple[float, ...]] = []
    poses: list[tuple[float, float, float]] = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        counts: dict[str, int] = {}
        types = {c.topic: c.msgtype for c in reader.connections}
        for c in reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        if topic not in types:
            raise CheckError(f"{bag}: no {topic} topic (the keyboard's input); topics: {sorted(types)}")
        if types[topic] != want_type:
            raise CheckError(f"{bag}: {topic} is {types[topic]}, expected {want_type}")
        wanted = [c for c in reader.connections if c.topic in (topic, human_topic, f"{ns}/ee_pose")]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == f"{ns}/ee_pose":
                poses.append((msg.pose.position.x, msg.pose.position.y, msg.pose.position.z))
                continue
            t = msg.twist if conn.msgtype.endswith("TwistStamped") else msg
            v = (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)
            if conn.topic == topic:
                inputs.append(v)
                if stamped:
                    headers.append((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, msg.header.frame_id))
            else:
                human.append(v)
    if not inputs:
        raise CheckError(f"{bag}: {topic} is declared but has no message")
    typed_values = [expected_twist(bindings, k) for k in typed]
    strays = [v for v in inputs if v not in typed_values]
    if strays:
        raise CheckError(f"{bag}: {len(strays)} {topic} message(s) match no typed key, e.g. {strays[0]}")
    # in the order typed; at most the first keystroke (typed before the episode's first tick
    # or before discovery) and the last (after the goal was reached) missing
    recorded, keyed = _runs(inputs), _runs(typed_values)
    if not _contiguous_in(keyed, recorded) or len(recorded) < len(keyed) - 2:
        raise CheckError(f"{bag}: the {topic} messages {inputs} are not the typed keys {typed!r} in order")
    if stamped:
        frames = {f for _, f in headers}
        if frames != {frame_id}:
            raise CheckError(f"{bag}: TwistStamped frame_id {sorted(frames)}, expected {frame_id!r}")
        stamps = [s for s, _ in headers]
        if min(stamps) <= 0 or stamps != sorted(stamps):
            raise CheckError(f"{bag}: TwistStamped stamps not positive and non-decreasing: {stamps[:5]}...")
    clipped = [_clip(v, max_speed) for v in inputs]
    zero = (0.0,) * 6
    for h in human:
        if not (_close(h, zero) or any(_close(h, c) for c in clipped)):
            raise CheckError(f"{bag}: {human_topic} {h} is no recorded input clipped to {max_speed} m/s")
        if math.sqrt(h[0] ** 2 + h[1] ** 2 + h[2] ** 2) > max_speed + 1e-12 or any(h[3:]):
            raise CheckError(f"{bag}: {human_topic} {h} exceeds {max_speed} m/s or rotates")
    for v, c in zip(inputs, clipped, strict=True):
        if not any(_close(h, c) for h in human):
            raise CheckError(f"{bag}: input {v} has no clipped counterpart {c} on {human_topic}")
    if len(poses) != ticks:
        raise CheckError(f"{bag}: {len(poses)} ee_pose messages for {ticks} ticks")

    def dist(p: tuple[float, float, float]) -> float:
        return min(math.dist(p, t) for t in targets)

    d0, d1 = dist(poses[0]), dist(poses[-1])
    if not d1 <= 0.5 * d0:
        raise CheckError(f"{bag}: the end effector did not get towards the goal: {d0:.3f} m -> {d1:.3f} m")
    nonzero = [i for i, v in enumerate(inputs) if any(v)]
    first = nonzero[0] if nonzero else 0
    example = {"input": inputs[first], "human_cmd_vel": clipped[first]}
    if stamped:
        example["header"] = {"stamp_ns": headers[first][0], "frame_id": headers[first][1]}
    return {"bag": str(bag), "topics": dict(sorted(counts.items())), "types": {topic: types[topic]},
            "input_messages": len(inputs), "human_cmd_vel_messages": len(human),
            "distinct_inputs": sorted({tuple(round(x, 6) for x in v) for v in inputs}),
            "example": example, "goal_distance_start": round(d0, 4), "goal_distance_end": round(d1, 4)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("teleop", nargs="?", default=os.environ.get(ENV_VAR),
                    help=f"path to an unmodified teleop_twist_keyboard.py (default ${ENV_VAR})")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--stamped", action="store_true", help="-p stamped:=true (TwistStamped; 2.4.0+)")
    mode.add_argument("--both", action="store_true", help="Twist, then TwistStamped (skipped if unsupported)")
    ap.add_argument("--frame-id", default="base_link", help="-p frame_id:= with --stamped (default base_link)")
    ap.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO, help="scenario JSON (default separated.json)")
    ap.add_argument("--policy", default="ho", help="assistance policy of sa-qd live (default ho)")
    ap.add_argument("--topic", default="/cmd_vel", help="the keyboard's topic = --twist-topic (default /cmd_vel)")
    ap.add_argument("--out-dir", type=Path, default=None, help="bags, logs (default: a new temporary directory)")
    ap.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: a fresh one)")
    ap.add_argument("--timeout", type=float, default=120.0, help="[s] for the episode (default 120)")
    ap.add_argument("--json", action="store_true", help="print the summaries as JSON")
    a = ap.parse_args(argv)
    if not a.teleop:
        print(f"keyboard_check: give the path of teleop_twist_keyboard.py (argument or ${ENV_VAR})", file=sys.stderr)
        return EXIT_USAGE
    teleop = Path(a.teleop).expanduser().resolve()
    if not teleop.is_file():
        print(f"keyboard_check: {teleop}: no such file", file=sys.stderr)
        return EXIT_USAGE
    if not a.scenario.is_file():
        print(f"keyboard_check: {a.scenario}: no such scenario", file=sys.stderr)
        return EXIT_USAGE
    modes = [False, True] if a.both else [a.stamped]
    summaries, rc = [], 0
    for stamped in modes:
        out = None if a.out_dir is None else a.out_dir / ("stamped" if stamped else "twist")

        def log(s: str) -> None:
            print(s, file=sys.stderr if a.json else sys.stdout, flush=True)

        try:
            s = run_check(teleop, stamped=stamped, frame_id=a.frame_id, scenario=a.scenario.resolve(),
                          policy=a.policy, topic=a.topic, out_dir=out, domain_id=a.domain_id,
                          timeout_s=a.timeout, log=log)
        except UnsupportedError as exc:
            log(f"[keyboard] SKIP stamped={stamped}: {exc}")
            summaries.append({"stamped": stamped, "skipped": str(exc)})
            if not a.both:
                rc = EXIT_UNSUPPORTED
            continue
        except CheckError as exc:
            print(f"[keyboard] FAIL stamped={stamped}: {exc}", file=sys.stderr, flush=True)
            return EXIT_FAIL
        summaries.append(s)
        log(f"[keyboard] PASS stamped={stamped}: {s['input_messages']} {a.topic} ({s['types'][a.topic]}) and "
            f"{s['human_cmd_vel_messages']} human/cmd_vel messages in {s['bag']}; keystrokes {s['keystrokes']!r}; "
            f"{s['outcome']} after {s['assessment']:.3f} s; goal distance {s['goal_distance_start']} -> "
            f"{s['goal_distance_end']} m")
    if a.json:
        print(json.dumps(summaries if a.both else summaries[0], indent=1, default=list))
    return rc


if __name__ == "__main__":
    sys.exit(main())
