"""Evaluation bags: rosbag2 folders with MCAP storage, written with ``rosbags``.

Layout: ``<bag_dir>/<run_id>/eval_<evaluation_id>_<worker_id>/`` holding ``metadata.yaml``
and one ``.mcap`` file (the name is built by :func:`choose_bag_path` only; ``sa-qd live``
uses run id ``live``, worker id ``live`` and the Unix time as evaluation id). The default
``bag_dir`` is :func:`default_bag_dir`, a data directory, never the current directory.

:class:`EvaluationBag` is the one writer of an evaluation's bag, used by the worker service
and by ``sa-qd live``: the scenario first (latched), then every episode message (the arm
node writes through :attr:`EvaluationBag.recorder`), the ``EvaluationResult`` last.

While the episode runs the bag lives in ``<final>.partial/<name>/``; only once the result
is written and the writer closed is it renamed to ``<final>`` (an atomic rename on the
same file system) and the empty ``.partial`` folder removed. A worker that dies mid-episode therefore leaves a
``*.partial`` folder, never a bag that looks complete (the rosbag2 ``metadata.yaml`` is also
only written on close).

Log times: ``start_wall_ns + sim time of the tick`` [ns], so a bag replays at sim pace
and still says when it was recorded. Header stamps inside the messages are pure sim time.

Messages are written as the CDR bytes that went over (or would go over) the wire;
custom types are registered in a rosbags typestore from the installed ``.msg`` texts, so
the definitions travel in the bag and any MCAP reader can decode them.
"""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

__all__ = [
    "BAG_FORMAT",
    "COMPRESSIONS",
    "BagRecorder",
    "EvaluationBag",
    "choose_bag_path",
    "default_bag_dir",
    "joint_state_cdr",
    "msg_dir",
    "msgtype_name",
    "read_messages",
    "typestore",
]

#: Chunk compression choices: zstd (default: measured smallest at a negligible cost) or none.
COMPRESSIONS: tuple[str, ...] = ("zstd", "none")

PARTIAL_SUFFIX = ".partial"
#: Name tag of the bag of a failed attempt (``eval_<id>_<worker>-failed``, ``-failed-2``, ...).
FAILED_TAG = "failed"
#: ``metadata.yaml`` custom_data key ``sa_qd.format`` of an evaluation bag.
BAG_FORMAT = "sa-qd-evaluation-2"


def default_bag_dir() -> Path:
    """Where evaluation bags go by default: ``$SA_QD_DATA_DIR/bags``, else
    ``$XDG_DATA_HOME/sa-qd/bags``, else ``~/.local/share/sa-qd/bags`` (never relative to the
    current directory; a relative ``$SA_QD_DATA_DIR`` / ``$XDG_DATA_HOME`` is made absolute)."""
    data = os.environ.get("SA_QD_DATA_DIR")
    if not data:
        xdg = os.environ.get("XDG_DATA_HOME")
        data = os.path.join(xdg, "sa-qd") if xdg else os.path.join(os.path.expanduser("~"), ".local", "share", "sa-qd")
    return Path(data).expanduser().absolute() / "bags"


def msgtype_name(cls: type) -> str:
    """``geometry_msgs/msg/Twist`` for the generated class ``Twist``."""
    module = cls.__module__.split(".")
    return f"{module[0]}/msg/{cls.__name__}"


def msg_dir() -> Path:
    """Directory of the installed ``sa_qd_msgs`` ``.msg`` files (falls back to the source tree).

    Raises:
        FileNotFoundError: neither exists.
    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("sa_qd_msgs")) / "msg")
    except Exception:  # any lookup failure: fall back to the source tree
        pass
    import sys

    candidates.append(Path(sys.prefix) / "share" / "sa_qd_msgs" / "msg")
    candidates.append(Path(__file__).resolve().parents[2] / "sa_qd_msgs" / "msg")
    for c in candidates:
        if c.is_dir() and any(c.glob("*.msg")):
            return c
    raise FileNotFoundError(f"sa_qd_msgs .msg files not found in {[str(c) for c in candidates]}")


@functools.lru_cache(maxsize=1)
def typestore():
    """A ROS 2 Jazzy rosbags typestore with every ``sa_qd_msgs/msg/*`` type registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for path in sorted(msg_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"sa_qd_msgs/msg/{path.stem}"))
    store.register(types)
    return store


class _LibYaml:
    """Stand-in for ruamel's ``YAML(typ='safe')`` inside rosbags' writer: PyYAML's libyaml
    emitter writes the same block-style YAML about 10x faster (measured: the metadata and
    QoS dumps were ~55 of the ~60 ms a bag cost; see docs/topics.md), and :func:`_dumper`
    represents and resolves its plain scalars faster still (the same text, tested). A topic's
    QoS profiles (a list, a few distinct ones per process) are dumped once each."""

    def __init__(self, typ: str = "safe", **_: Any) -> None:
        self.default_flow_style = False

    def dump(self, data: Any, stream: Any) -> None:
        import yaml

        key = (repr(data), self.default_flow_style) if isinstance(data, list) else None
        text = _DUMPED.get(key) if key is not None else None
        if text is None:
            text = yaml.dump(data, Dumper=_dumper(), default_flow_style=self.default_flow_style, sort_keys=False,
                             allow_unicode=True)
            if key is not None and len(_DUMPED) < 64:
                _DUMPED[key] = text
        stream.write(text)


#: repr of a dumped list -> its YAML text (see _LibYaml.dump).
_DUMPED: dict[tuple[str, bool], str] = {}


@functools.cache
def _dumper() -> type:
    """PyYAML's (C) safe dumper, with its str / int / bool / None scalars represented directly
    (the nodes SafeRepresenter makes for them) and the implicit-tag resolution of a scalar
    memoised (a function of the value alone): the same text, a fraction of the Python calls
    (a bag's metadata is ~1,400 scalars, most of them repeated per topic)."""
    import yaml
    from yaml.nodes import ScalarNode

    base = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    resolved: dict[tuple[str, tuple[bool, bool]], str] = {}

    class Dumper(base):  # type: ignore[misc, valid-type]
        def represent_data(self, data: Any) -> Any:
            kind = type(data)
            if kind is str:
                return ScalarNode("tag:yaml.org,2002:str", data)
            if kind is bool:
                return ScalarNode("tag:yaml.org,2002:bool", "true" if data else "false")
            if kind is int:
                return ScalarNode("tag:yaml.org,2002:int", str(data))
            if data is None:
                return ScalarNode("tag:yaml.org,2002:null", "null")
            return super().represent_data(data)

        def resolve(self, kind: Any, value: Any, implicit: Any) -> str:
            if kind is not ScalarNode:
                return super().resolve(kind, value, implicit)
            key = (value, tuple(implicit))
            tag = resolved.get(key)
            if tag is None:
                tag = resolved[key] = super().resolve(kind, value, implicit)
                if len(resolved) > 100_000:
                    resolved.clear()
            return tag

    return Dumper


@contextlib.contextmanager
def _fast_yaml() -> Iterator[None]:
    import rosbags.rosbag2.writer as writer_module

    saved = writer_module.YAML
    writer_module.YAML = _LibYaml
    try:
        yield
    finally:
        writer_module.YAML = saved


@functools.cache
def _msgdef(msgtype: str) -> tuple[str, str]:
    """(message definition text, RIHS01 hash) of ``msgtype`` (cached: computing them is
    most of the cost of declaring a topic)."""
    store = typestore()
    return store.generate_msgdef(msgtype, ros_version=2)[0], store.hash_rihs01(msgtype)


def _qos(latched: bool) -> list[Qos]:
    zero = QosTime(0, 0)
    return [Qos(
        history=QosHistory.KEEP_LAST, depth=1 if latched else 1000,
        reliability=QosReliability.RELIABLE,
        durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        deadline=zero, lifespan=zero, liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=zero, avoid_ros_namespace_conventions=False,
    )]


def _safe(token: str) -> str:
    out = "".join(c if c.isalnum() or c in "-_." else "_" for c in str(token))
    return out.strip(".") or "_"


def choose_bag_path(bag_dir: str | os.PathLike[str], run_id: str, evaluation_id: int,
                    worker_id: str, *, tag: str = "") -> Path:
    """A fresh ``<bag_dir>/<run_id>/eval_<evaluation_id>_<worker_id>[-<tag>]`` path (``-2``,
    ``-3``, ... appended when it, or its ``.partial`` folder, already exists). Failed attempts
    get tag ``failed`` (:data:`FAILED_TAG`), so the plain name is the evaluation's success."""
    parent = Path(bag_dir) / _safe(run_id or "adhoc")
    base = f"eval_{int(evaluation_id)}_{_safe(worker_id)}" + (f"-{_safe(tag)}" if tag else "")
    n = 1
    while True:
        name = base if n == 1 else f"{base}-{n}"
        path = parent / name
        if not path.exists() and not path.with_name(name + PARTIAL_SUFFIX).exists():
            return path
        n += 1


class BagRecorder:
    """One evaluation's bag.

    Args:
        path: final bag folder (must not exist).
        start_wall_ns: wall-clock time of the episode start [ns since the epoch]; log time
            of a message = ``start_wall_ns + sim_ns``.
        compression: ``'zstd'`` (MCAP chunk compression) or ``'none'``.
        custom_data: string metadata stored in ``metadata.yaml`` (policy, options, ...).

    Raises:
        ValueError: unknown compression.
        rosbags.rosbag2.WriterError: the path exists.
    """

    def __init__(self, path: str | os.PathLike[str], *, start_wall_ns: int, compression: str = "zstd",
                 custom_data: Mapping[str, str] | None = None) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression: expected one of {', '.join(COMPRESSIONS)}, got {compression!r}")
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"{self.path} exists already")
        self.partial_root = self.path.with_name(self.path.name + PARTIAL_SUFFIX)
        self.partial_root.mkdir(parents=True, exist_ok=False)
        self._inner = self.partial_root / self.path.name
        self.start_wall_ns = int(start_wall_ns)
        self._writer = Writer(self._inner, version=9, storage_plugin=StoragePlugin.MCAP)
        if compression == "zstd":
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for k, v in (custom_data or {}).items():
            self._writer.set_custom_data(str(k), str(v))
        self._writer.open()
        self._conns: dict[str, Any] = {}
        self.closed = False
        self.count = 0

    def add_topic(self, topic: str, msgtype: str, *, latched: bool = False) -> None:
        """Declare ``topic`` (fully-qualified name) of ``msgtype`` (e.g. ``geometry_msgs/msg/Twist``)."""
        if topic in self._conns:
            return
        msgdef, digest = _msgdef(msgtype)
        with _fast_yaml():
            self._conns[topic] = self._writer.add_connection(
                topic, msgtype, msgdef=msgdef, rihs01=digest, offered_qos_profiles=_qos(latched))

    def set_custom_data(self, key: str, value: str) -> None:
        """Add a ``metadata.yaml`` custom_data entry (before :meth:`close`)."""
        self._writer.set_custom_data(str(key), str(value))

    def write(self, topic: str, sim_ns: int, data: bytes | memoryview) -> None:
        """Write one serialized (CDR) message at sim time ``sim_ns`` [ns].

        Raises:
            KeyError: ``topic`` was not declared with :meth:`add_topic`.
        """
        self._writer.write(self._conns[topic], self.start_wall_ns + int(sim_ns), data)
        self.count += 1

    def close(self) -> Path:
        """Close the writer and move the bag to its final path; returns that path."""
        if self.closed:
            return self.path
        with _fast_yaml():
            self._writer.close()
        os.rename(self._inner, self.path)
        self.partial_root.rmdir()
        self.closed = True
        return self.path

    def abort(self, *, remove: bool = False) -> None:
        """Stop writing without finalising: the ``.partial`` folder stays (or is removed)."""
        if self.closed:
            return
        self.closed = True
        try:
            self._writer.close()
        except Exception:  # best effort: the folder stays marked partial
            pass
        if remove:
            shutil.rmtree(self.partial_root, ignore_errors=True)

    @property
    def size_bytes(self) -> int:
        """Bytes on disk of the (closed) bag folder."""
        root = self.path if self.closed and self.path.exists() else self.partial_root
        return sum(p.stat().st_size for p in root.rglob("*") if p.is_file())


class EvaluationBag:
    """The bag of one evaluation: a fresh :func:`choose_bag_path` folder under ``bag_dir``,
    the scenario written first, the ``EvaluationResult`` last (:meth:`finish`).

    Args:
        bag_dir: root folder of the bags (resolved to an absolute path).
        run_id, evaluation_id, worker_id: name the folder (see :func:`choose_bag_path`).
        scenario: the :class:`~sa_qd_assist.core.scenario.Scenario`; stored as the first
            message of ``scenario_topic`` and as custom data ``sa_qd.scenario``.
        scenario_topic, result_topic: fully-qualified topic names (both latched).
        custom_data: more ``metadata.yaml`` custom data, between ``sa_qd.format`` and
            ``sa_qd.scenario`` (e.g. ``sa_qd.policy``).
        compression: see :data:`COMPRESSIONS`.

    Attributes:
        recorder (BagRecorder): the writer; the arm node writes the episode's messages with it.
        open_s (float): wall time spent opening the bag [s].
    """

    def __init__(self, bag_dir: str | os.PathLike[str], *, run_id: str, evaluation_id: int, worker_id: str,
                 scenario: Any, scenario_topic: str, result_topic: str,
                 custom_data: Mapping[str, str] | None = None, compression: str = "zstd") -> None:
        from rclpy.serialization import serialize_message

        from sa_qd_assist.ros import conversions as cv
        from sa_qd_msgs.msg import EvaluationResult
        from sa_qd_msgs.msg import Scenario as ScenarioMsg

        t0 = time.perf_counter()
        custom = {"sa_qd.format": BAG_FORMAT, **dict(custom_data or {}), "sa_qd.scenario": scenario.to_json()}
        self._name_args = (Path(bag_dir).resolve(), run_id, evaluation_id, worker_id)
        path = choose_bag_path(*self._name_args)
        self.recorder = BagRecorder(path, start_wall_ns=time.time_ns(), compression=compression,
                                    custom_data=custom)
        self.result_topic = result_topic
        self.recorder.add_topic(scenario_topic, msgtype_name(ScenarioMsg), latched=True)
        self.recorder.add_topic(result_topic, msgtype_name(EvaluationResult), latched=True)
        self.recorder.write(scenario_topic, 0, serialize_message(cv.scenario_msg(scenario)))
        self.open_s = time.perf_counter() - t0

    @property
    def path(self) -> Path:
        """The final bag folder."""
        return self.recorder.path

    def finish(self, result: Any, sim_ns: int, custom_data: Mapping[str, str] | None = None) -> Path:
        """Set ``result.bag_path`` (an ``EvaluationResult``) to :attr:`path`, write it at sim
        time ``sim_ns`` [ns], add ``custom_data``, close and rename; returns the final path.
        A failed result (``ok`` false) goes to a ``-failed`` name (:data:`FAILED_TAG`), so a
        retry's bag never shadows it. The result is stored as serialized by rosbags (see
        :func:`rosbags_cdr`)."""
        if not result.ok:
            self.recorder.path = choose_bag_path(*self._name_args, tag=FAILED_TAG)
        result.bag_path = str(self.path)
        self.recorder.write(self.result_topic, sim_ns, rosbags_cdr(result))
        for k, v in (custom_data or {}).items():
            self.recorder.set_custom_data(k, v)
        return self.recorder.close()

    def abort(self, *, remove: bool = False) -> None:
        """Stop without a result: the ``.partial`` folder stays (or is removed)."""
        self.recorder.abort(remove=remove)


def rosbags_cdr(msg: Any) -> bytes:
    """CDR bytes of an rclpy message as rosbags serializes it (same content).

    Fast CDR aligns the (absent) elements of an *empty* float64 sequence to 8 bytes, rosbags
    does not: an ``EvaluationResult`` with an empty ``final_belief`` (every ``ok: false``
    result) then carries padding that shifts the following strings, and rosbags' strict
    deserializer rejects the whole message ("CDR message size mismatch"). Stored this way
    both rosbags and rclpy / the mcap ROS 2 decoder read it.
    """
    store = typestore()
    msgtype = msgtype_name(type(msg))
    return bytes(store.serialize_cdr(_to_rosbags(msg, store), msgtype))


def _to_rosbags(msg: Any, store: Any) -> Any:
    """The rosbags-typestore twin of an rclpy message (recursively; arrays as numpy)."""
    import array

    import numpy as np

    cls = store.types[msgtype_name(type(msg))]
    kwargs = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, "get_fields_and_field_types"):
            kwargs[name] = _to_rosbags(value, store)
        elif isinstance(value, (list, tuple)) and value and hasattr(value[0], "get_fields_and_field_types"):
            kwargs[name] = [_to_rosbags(v, store) for v in value]
        elif isinstance(value, (array.array, np.ndarray)):  # rclpy's primitive sequences / arrays
            kwargs[name] = np.asarray(value)
        elif isinstance(value, (list, tuple)):
            kwargs[name] = list(value)
        else:
            kwargs[name] = value
    return cls(**kwargs)


def joint_state_cdr(names: tuple[str, ...], q: Any, qd: Any, ns: int, frame_id: str) -> bytes:
    """CDR bytes of a ``sensor_msgs/JointState`` (empty ``effort``) serialized by rosbags.

    Fast CDR (rclpy) aligns an *empty* float64 sequence at the end of a message, leaving 4
    trailing padding bytes that rosbags' strict deserializer rejects ("CDR message size
    mismatch"); the bag therefore stores this, identical in content, form.
    """
    import numpy as np

    store = typestore()
    t = store.types
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    msg = t["sensor_msgs/msg/JointState"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                        frame_id=frame_id),
        name=list(names), position=np.asarray(q, dtype=np.float64), velocity=np.asarray(qd, dtype=np.float64),
        effort=np.zeros(0, dtype=np.float64))
    return bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def read_messages(path: str | os.PathLike[str], *, deserialize: bool = True,
                  topics: set[str] | None = None) -> Iterator[tuple[str, str, int, Any]]:
    """Messages of a bag in log-time order with rosbags' AnyReader.

    Yields:
        ``(topic, msgtype, log_time_ns, message)``: the rosbags-deserialized message, or the
        raw CDR bytes with ``deserialize=False``.
    """
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(path)], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, t, raw in reader.messages(connections=conns):
            yield conn.topic, conn.msgtype, t, (reader.deserialize(raw, conn.msgtype) if deserialize else raw)
