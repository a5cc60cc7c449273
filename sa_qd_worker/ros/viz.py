"""What a 3-D viewer needs in an evaluation bag: ``/tf``, ``/tf_static``, ``/robot_description``
and ``/scene_markers`` (docs/topics.md, "Visualization topics").

These messages are built and serialized (CDR) with **rosbags' type store**
(``Stores.ROS2_JAZZY`` ships their standard definitions), not with rclpy (``tf2_msgs`` has no
wheel; scripts/setup.sh builds it, but bags do not need it). The bytes go into the bag with
the full message definitions, read by ``ros2 bag``, rosbags, the ``mcap`` ROS 2 decoder,
Foxglove and RViz (via ``ros2 bag play``) like any other topic; the standard contract's arm
also publishes the same bytes live (:func:`tf_cdr`, :func:`tf_static_cdr`, :func:`objects_cdr`).

* ``/tf`` (tf2_msgs/TFMessage), one per tick: every moving link of the arm, its PyBullet
  link state (:meth:`sa_qd_worker.sim.arm.JacoArm.link_poses`) as a transform from
  ``base_link``.
* ``/tf_static`` (tf2_msgs/TFMessage, latched), once: ``base_link`` -> the URDF root
  (JACO2 ``base``, Panda ``panda_link0``; the robot's base pose, identity for both) and every
  fixed joint (JACO2: link base, end effector, grasp point).
* ``/robot_description`` (std_msgs/String, latched), once: the arm's URDF with a visual
  copy of each collision hull of a link without visuals, meshes as ``file://`` URIs of this
  installation (:func:`sa_qd_worker.sim.robot_description.visual_urdf`).
* ``/scene_markers`` (visualization_msgs/MarkerArray), all in ``base_link``: at the start
  the table, the goal bottles (cylinders), the grasp targets (arrows along the approach
  direction), the obstacle (sphere), the simulated user's waypoints (line strip and
  spheres) and the belief; then, for each belief the arm receives, the bottles coloured
  by it (grey -> green, more opaque with more belief) and a text label with the value.

Absolute names (``/tf`` is global in every ROS tool), resolved by the arm node so
``--ros-args -r /tf:=...`` remaps them. Deterministic: everything comes from the
simulation and the scenario; the wall clock only enters the bag's log times.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Sequence
from typing import Any

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_worker.ros.bag import typestore
from sa_qd_worker.sim import arm as arm_module
from sa_qd_worker.sim.robot_description import visual_urdf

__all__ = ["VIZ_TOPICS", "VizRecorder", "belief_colour", "objects_cdr", "tf_cdr", "tf_message_cdr", "tf_static_cdr",
           "tf_tree_problems"]

#: key -> (absolute topic name, message type, latched) of the visualization topics.
VIZ_TOPICS: dict[str, tuple[str, str, bool]] = {
    "tf": ("/tf", "tf2_msgs/msg/TFMessage", False),
    "tf_static": ("/tf_static", "tf2_msgs/msg/TFMessage", True),
    "robot_description": ("/robot_description", "std_msgs/msg/String", True),
    "markers": ("/scene_markers", "visualization_msgs/msg/MarkerArray", False),
}

_IDENTITY = (0.0, 0.0, 0.0, 1.0)


def belief_colour(p: float) -> tuple[float, float, float, float]:
    """RGBA of a goal with belief ``p`` in [0, 1]: grey (0) to green (1), alpha 0.35..1."""
    p = min(1.0, max(0.0, float(p)))
    return (0.6 - 0.5 * p, 0.6 + 0.3 * p, 0.6 - 0.4 * p, 0.35 + 0.65 * p)


class _Msgs:
    """Builders of the type store's message objects (one store, looked up once)."""

    def __init__(self) -> None:
        self.store = typestore()
        t = self.store.types
        self.Time = t["builtin_interfaces/msg/Time"]
        self.Duration = t["builtin_interfaces/msg/Duration"]
        self.Header = t["std_msgs/msg/Header"]
        self.Vector3 = t["geometry_msgs/msg/Vector3"]
        self.Quaternion = t["geometry_msgs/msg/Quaternion"]
        self.Point = t["geometry_msgs/msg/Point"]
        self.Pose = t["geometry_msgs/msg/Pose"]
        self.Transform = t["geometry_msgs/msg/Transform"]
        self.TransformStamped = t["geometry_msgs/msg/TransformStamped"]
        self.TFMessage = t["tf2_msgs/msg/TFMessage"]
        self.String = t["std_msgs/msg/String"]
        self.ColorRGBA = t["std_msgs/msg/ColorRGBA"]
        self.Marker = t["visualization_msgs/msg/Marker"]
        self.MarkerArray = t["visualization_msgs/msg/MarkerArray"]
        self.UVCoordinate = t["visualization_msgs/msg/UVCoordinate"]
        self.CompressedImage = t["sensor_msgs/msg/CompressedImage"]
        self.MeshFile = t["visualization_msgs/msg/MeshFile"]

    def header(self, ns: int, frame_id: str) -> Any:
        sec, nanosec = divmod(int(ns), 1_000_000_000)
        return self.Header(stamp=self.Time(sec=sec, nanosec=nanosec), frame_id=frame_id)

    def transform(self, ns: int, parent: str, child: str, pos: Sequence[float], quat: Sequence[float]) -> Any:
        return self.TransformStamped(
            header=self.header(ns, parent), child_frame_id=child,
            transform=self.Transform(translation=self.Vector3(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                                     rotation=self.Quaternion(x=float(quat[0]), y=float(quat[1]),
                                                              z=float(quat[2]), w=float(quat[3]))))

    def cdr(self, msg: Any, msgtype: str) -> bytes:
        return bytes(self.store.serialize_cdr(msg, msgtype))

    def marker(self, ns: int, frame_id: str, name: str, mid: int, kind: int, *,
               pos: Sequence[float] = (0.0, 0.0, 0.0), quat: Sequence[float] = _IDENTITY,
               scale: Sequence[float] = (1.0, 1.0, 1.0), rgba: Sequence[float] = (1.0, 1.0, 1.0, 1.0),
               points: Sequence[Sequence[float]] = (), text: str = "") -> Any:
        M = self.Marker
        return M(
            header=self.header(ns, frame_id), ns=name, id=int(mid), type=kind, action=M.ADD,
            pose=self.Pose(position=self.Point(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                           orientation=self.Quaternion(x=float(quat[0]), y=float(quat[1]), z=float(quat[2]),
                                                       w=float(quat[3]))),
            scale=self.Vector3(x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
            color=self.ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3])),
            lifetime=self.Duration(sec=0, nanosec=0), frame_locked=False,
            points=[self.Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points], colors=[],
            texture_resource="", texture=self.CompressedImage(header=self.header(0, ""), format="",
                                                               data=np.zeros(0, dtype=np.uint8)),
            uv_coordinates=[], text=text, mesh_resource="",
            mesh_file=self.MeshFile(filename="", data=np.zeros(0, dtype=np.uint8)),
            mesh_use_embedded_materials=False)


def tf_message_cdr(ns: int, transforms: Sequence[tuple[str, str, Sequence[float], Sequence[float]]]) -> bytes:
    """CDR bytes of a ``tf2_msgs/TFMessage`` of ``(parent, child, (x, y, z), (x, y, z, w))``
    transforms stamped ``ns`` [ns], packed directly (the same bytes as rosbags'
    ``serialize_cdr``, tested; ``/tf`` is written every tick): one ``struct`` per list of
    frames (:func:`_tf_layout`), so one pack call per message."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    layout, names = _tf_layout(tuple((parent, child) for parent, child, _, _ in transforms))
    args: list[Any] = [b"\x00\x01\x00\x00", len(transforms)]
    for (_, _, pos, quat), frames in zip(transforms, names, strict=True):
        args += (sec, nanosec, *frames, pos[0], pos[1], pos[2], quat[0], quat[1], quat[2], quat[3])
    return layout.pack(*args)


@functools.lru_cache(maxsize=64)
def _tf_layout(frames: tuple[tuple[str, str], ...]) -> tuple[struct.Struct, list[tuple[int, bytes, int, bytes]]]:
    """The ``struct`` of a TFMessage whose transforms go between ``frames`` ((parent, child),
    ...), and per transform the (length, NUL-terminated bytes) of its two frame names. CDR
    alignment counts from the end of the 4-byte encapsulation header."""
    fmt, off = ["<4sI"], 4

    def align(n: int) -> None:
        nonlocal off
        if -off % n:
            fmt.append(f"{-off % n}x")
            off += -off % n

    names = []
    for parent, child in frames:
        align(4)
        fmt.append("iI")
        off += 8
        row: list[Any] = []
        for name in (parent, child):
            data = name.encode() + b"\0"
            align(4)
            fmt.append(f"I{len(data)}s")
            off += 4 + len(data)
            row += (len(data), data)
        align(8)
        fmt.append("7d")
        off += 56
        names.append(tuple(row))
    return struct.Struct("".join(fmt)), names


def _approach(quat: Sequence[float]) -> np.ndarray:
    """The z axis (approach direction of the grasp-point frame) of an xyzw quaternion."""
    x, y, z, w = (float(v) for v in quat)
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


class VizRecorder:
    """Writes the visualization topics of one episode into its bag.

    Args:
        recorder: the episode's :class:`sa_qd_worker.ros.bag.BagRecorder`.
        arm: the :class:`sa_qd_worker.sim.arm.JacoArm` of the episode.
        scene: the episode's :class:`sa_qd_assist.core.scene.Scene`.
        waypoints: (k, 3) the simulated user's waypoints [m] (None: not drawn).
        human_goal: index of the user's goal (labelled), or None.
        topics: key -> resolved topic name (default: :data:`VIZ_TOPICS`' names).
        frame_id: the base frame (``base_link``).
        stamp_offset_ns: added to every header stamp [ns] (the standard contract's monotonic
            sim time); bag log times stay the episode's own sim time.
    """

    def __init__(self, recorder: Any, arm: Any, scene: Any, *, waypoints: Any = None,
                 human_goal: int | None = None, topics: dict[str, str] | None = None,
                 frame_id: str = "base_link", stamp_offset_ns: int = 0) -> None:
        self.rec = recorder
        self.offset_ns = int(stamp_offset_ns)
        self.arm = arm
        self.scene = scene
        self.waypoints = None if waypoints is None else np.asarray(waypoints, dtype=np.float64)
        self.human_goal = human_goal
        self.frame_id = frame_id
        self.topics = {k: (topics or {}).get(k, name) for k, (name, _, _) in VIZ_TOPICS.items()}
        self.m = _Msgs()
        for key, (_, mtype, latched) in VIZ_TOPICS.items():
            recorder.add_topic(self.topics[key], mtype, latched=latched)
        self._last_belief: tuple[float, ...] | None = None

    # --- per episode ----------------------------------------------------------------------
    def start(self, ns: int, belief: Sequence[float] | None = None) -> None:
        """Write ``/tf_static``, ``/robot_description`` and the full marker set at sim time ``ns``."""
        m, stamp = self.m, ns + self.offset_ns
        self.rec.write(self.topics["tf_static"], ns, tf_static_cdr(self.arm, stamp, self.frame_id, m))
        self.rec.write(self.topics["robot_description"], ns,
                       _robot_description_cdr(getattr(self.arm, "robot", None)))
        n = self.scene.n_goals
        probs = [1.0 / n] * n if belief is None else [float(p) for p in belief]
        markers = self._scene_markers(stamp) + self._belief_markers(stamp, probs)
        self._write_markers(ns, markers)
        self._last_belief = tuple(probs)

    def tick(self, ns: int) -> None:
        """Write the tick's ``/tf`` (every moving link of the arm) at sim time ``ns``."""
        self.rec.write(self.topics["tf"], ns, tf_cdr(self.arm, ns + self.offset_ns, self.frame_id))

    def belief(self, ns: int, probs: Sequence[float]) -> None:
        """Write the bottles coloured by ``probs``, when it differs from the last one written
        by 0.01 or more (the labels' precision; a belief moves slowly, so this writes a
        fraction of the ticks)."""
        key = tuple(float(p) for p in probs)
        last = self._last_belief
        if last is not None and max(abs(a - b) for a, b in zip(key, last, strict=True)) < 0.01:
            return
        self._last_belief = key
        self._write_markers(ns, self._belief_markers(ns + self.offset_ns, key))

    # --- markers --------------------------------------------------------------------------
    def _write_markers(self, ns: int, markers: list[Any]) -> None:
        m = self.m
        self.rec.write(self.topics["markers"], ns,
                       m.cdr(m.MarkerArray(markers=markers), VIZ_TOPICS["markers"][1]))

    def _belief_markers(self, ns: int, probs: Sequence[float]) -> list[Any]:
        m, fid, M = self.m, self.frame_id, self.m.Marker
        r, h = frame.BOTTLE_RADIUS, frame.BOTTLE_HEIGHT
        out = []
        for i, (goal, p) in enumerate(zip(self.scene.goals, probs, strict=True)):
            x, y, z = (float(v) for v in goal.position)
            out.append(m.marker(ns, fid, "goals", i, M.CYLINDER, pos=(x, y, z + 0.5 * h), scale=(2 * r, 2 * r, h),
                                rgba=belief_colour(p)))
            label = f"goal {i}: {p:.2f}" + (" (user's)" if i == self.human_goal else "")
            out.append(m.marker(ns, fid, "belief", i, M.TEXT_VIEW_FACING, pos=(x, y, z + h + 0.03),
                                scale=(0.0, 0.0, 0.025), rgba=(1.0, 1.0, 1.0, 1.0), text=label))
        return out

    def _scene_markers(self, ns: int) -> list[Any]:
        m, fid, M = self.m, self.frame_id, self.m.Marker
        hx, hy, hz = arm_module.TABLE_HALF_EXTENTS
        out = [m.marker(ns, fid, "table", 0, M.CUBE, pos=arm_module.TABLE_CENTER, scale=(2 * hx, 2 * hy, 2 * hz),
                        rgba=(0.55, 0.42, 0.3, 1.0))]
        k = 0
        for goal in self.scene.goals:
            for target, quat in zip(goal.targets, goal.target_quats, strict=True):
                a = _approach(quat)
                tail = np.asarray(target) - 0.06 * a
                out.append(m.marker(ns, fid, "grasp_targets", k, M.ARROW, scale=(0.006, 0.012, 0.015),
                                    rgba=(0.2, 0.5, 1.0, 1.0), points=[tail.tolist(), list(target)]))
                k += 1
        if self.scene.obstacle_center is not None:
            d = 2.0 * self.scene.obstacle_radius
            out.append(m.marker(ns, fid, "obstacle", 0, M.SPHERE, pos=self.scene.obstacle_center, scale=(d, d, d),
                                rgba=(0.9, 0.15, 0.1, 0.6)))
        if self.waypoints is not None and len(self.waypoints):
            pts = self.waypoints.tolist()
            out.append(m.marker(ns, fid, "user_waypoints", 0, M.LINE_STRIP, scale=(0.003, 0.0, 0.0),
                                rgba=(1.0, 0.8, 0.1, 1.0), points=pts))
            out.append(m.marker(ns, fid, "user_waypoints", 1, M.SPHERE_LIST, scale=(0.012, 0.012, 0.012),
                                rgba=(1.0, 0.8, 0.1, 1.0), points=pts))
        return out


def tf_cdr(arm: Any, stamp_ns: int, frame_id: str = "base_link") -> bytes:
    """CDR of one ``/tf`` message: every moving link of ``arm`` from ``frame_id``, stamp [ns]."""
    return tf_message_cdr(stamp_ns, [(frame_id, name, pos, quat) for name, pos, quat in arm.link_poses()])


def tf_static_cdr(arm: Any, stamp_ns: int, frame_id: str = "base_link", msgs: Any = None) -> bytes:
    """CDR of the ``/tf_static`` message: ``frame_id`` -> the URDF root (the arm's base pose)
    and every fixed joint of ``arm``, stamp [ns]."""
    m = msgs or _msgs()
    base_pos, base_quat = getattr(arm, "base_pose", ((0.0, 0.0, 0.0), _IDENTITY))
    static = [m.transform(stamp_ns, frame_id, arm.root_link, base_pos, base_quat)]
    static += [m.transform(stamp_ns, parent, child, pos, quat) for parent, child, pos, quat in arm.fixed_links()]
    return m.cdr(m.TFMessage(transforms=static), VIZ_TOPICS["tf_static"][1])


def objects_cdr(scene: Any, stamp_ns: int, frame_id: str = "base_link") -> bytes:
    """CDR of a ``visualization_msgs/MarkerArray`` of what a perception stack would report:
    the table (ns ``table``), one cylinder per goal bottle (ns ``objects``, id = goal index,
    scenario order) and the obstacle sphere (ns ``obstacle``), all in ``frame_id``, stamp [ns].
    No grasp targets, user waypoints or belief (the standard contract's ``objects`` topic)."""
    m = _msgs()
    M = m.Marker
    hx, hy, hz = arm_module.TABLE_HALF_EXTENTS
    r, h = frame.BOTTLE_RADIUS, frame.BOTTLE_HEIGHT
    out = [m.marker(stamp_ns, frame_id, "table", 0, M.CUBE, pos=arm_module.TABLE_CENTER,
                    scale=(2 * hx, 2 * hy, 2 * hz), rgba=(0.55, 0.42, 0.3, 1.0))]
    for i, goal in enumerate(scene.goals):
        x, y, z = (float(v) for v in goal.position)
        out.append(m.marker(stamp_ns, frame_id, "objects", i, M.CYLINDER, pos=(x, y, z + 0.5 * h),
                            scale=(2 * r, 2 * r, h), rgba=(0.3, 0.6, 0.9, 1.0)))
    if scene.obstacle_center is not None:
        d = 2.0 * scene.obstacle_radius
        out.append(m.marker(stamp_ns, frame_id, "obstacle", 0, M.SPHERE, pos=scene.obstacle_center,
                            scale=(d, d, d), rgba=(0.9, 0.15, 0.1, 0.6)))
    return m.cdr(m.MarkerArray(markers=out), VIZ_TOPICS["markers"][1])


@functools.cache
def _robot_description_cdr(robot: Any = None) -> bytes:
    """CDR of the ``/robot_description`` String of ``robot`` (a RobotSpec, a name or None =
    jaco2): the visual URDF, the same every episode, so built once per robot and process."""
    m = _msgs()
    return m.cdr(m.String(data=visual_urdf(robot=robot)), VIZ_TOPICS["robot_description"][1])


_MSGS: _Msgs | None = None


def _msgs() -> _Msgs:
    global _MSGS
    if _MSGS is None:
        _MSGS = _Msgs()
    return _MSGS


def tf_tree_problems(path: Any, *, root: str = "base_link") -> list[str]:
    """What is wrong with a bag's TF tree (empty: nothing): every frame of ``/tf`` and
    ``/tf_static`` must have one parent and reach ``root``, every marker's frame and every
    link of ``/robot_description`` must be such a frame (or ``root``)."""
    import xml.etree.ElementTree as ET

    from sa_qd_worker.ros.bag import read_messages

    parent: dict[str, str] = {}
    problems: list[str] = []
    marker_frames: set[str] = set()
    links: set[str] = set()
    names = {k: v[0] for k, v in VIZ_TOPICS.items()}
    for topic, _, _, msg in read_messages(path, topics=set(names.values())):
        if topic in (names["tf"], names["tf_static"]):
            for tf in msg.transforms:
                old = parent.setdefault(tf.child_frame_id, tf.header.frame_id)
                if old != tf.header.frame_id:
                    problems.append(f"{tf.child_frame_id}: two parents {old} and {tf.header.frame_id}")
        elif topic == names["markers"]:
            marker_frames.update(mk.header.frame_id for mk in msg.markers)
        elif topic == names["robot_description"]:
            links.update(link.get("name") for link in ET.fromstring(msg.data).iter("link"))
    if not parent:
        problems.append("no /tf or /tf_static transforms")
    for frame_id in sorted(set(parent) | marker_frames | links):
        seen, f = [], frame_id
        while f != root:
            if f in seen or f not in parent:
                problems.append(f"frame {frame_id!r} does not reach {root!r} (stops at {f!r})")
                break
            seen.append(f)
            f = parent[f]
    return problems
