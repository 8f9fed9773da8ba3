"""ROS 1 bags (``.bag``) and ROS 2 bags (a folder with ``metadata.yaml``, sqlite3 or MCAP storage), read with the
``rosbags`` package.

A topic map (``hyq_mj.recordings.columns.DEFAULT_TOPICS``, overridden by the column map's ``topics`` or the
``topics`` argument of ``load``) says which topic carries which role: ``joint_states`` (sensor_msgs/JointState, the
positions of the joints named ``joint_names``), ``command`` ([hip, knee]), ``pressures`` ([hip A, hip B, knee A,
knee B]), ``supply``, ``reference`` ([hip, knee], or a JointState), ``slider``; arrays as std_msgs Float64MultiArray
or Float32MultiArray, scalars as Float64 or Float32. ``joint_states`` and ``command`` are required, the others are
read where the bag has them (and required where the map names them). Each message is timed by its header stamp
where it has a non-zero one, else by the time it was logged. Times are counted from the whole second before the
first message (noted where that is not 0); topics on different clocks or rates are resampled to 1 kHz.
"""

from __future__ import annotations

import pathlib

import numpy as np

from hyq_mj.recordings.assemble import recording
from hyq_mj.recordings.base import Recording
from hyq_mj.recordings.columns import ROLES, ColumnMap
from hyq_mj.recordings.errors import RecordingError
from hyq_mj.recordings.table import Column, Stream

REQUIRED_ROLES = ("joint_states", "command")


def storage(path: pathlib.Path) -> str:
    """The format name of the bag at ``path``: ``rosbag1``, ``rosbag2-sqlite3`` or ``rosbag2-mcap``."""
    if path.is_file():
        return "rosbag1"
    return "rosbag2-mcap" if any(path.glob("*.mcap")) else "rosbag2-sqlite3"


def read(path: pathlib.Path, colmap: ColumnMap, notes: list[str]) -> Recording:
    """The recording in the bag at ``path``, read with ``colmap``'s topic map; notes are appended to ``notes``."""
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover - a dependency of the package
        raise RecordingError(str(path), "reading bags needs the rosbags package (pip install rosbags)") from None
    file = str(path)
    fmt = storage(path)
    typestore = get_typestore(Stores.ROS1_NOETIC if fmt == "rosbag1" else Stores.ROS2_HUMBLE)
    try:
        with AnyReader([path], default_typestore=typestore) as reader:
            topics = sorted({c.topic for c in reader.connections})
            wanted: dict[str, str] = {}
            for role, topic in colmap.topics.items():
                if topic in topics:
                    wanted[topic] = role
                elif role in REQUIRED_ROLES or role in colmap.named_topics:
                    have = ", ".join(topics) or "no topics"
                    raise RecordingError(file, f"the {role} topic is missing (the bag has: {have}); name the topics "
                                               "in a sidecar or the topics argument", column=topic)
            samples: dict[str, tuple[list[int], list[np.ndarray]]] = {t: ([], []) for t in wanted}
            connections = [c for c in reader.connections if c.topic in wanted]
            for connection, logged, raw in reader.messages(connections=connections):
                role = wanted[connection.topic]
                stamps, values = samples[connection.topic]
                message = reader.deserialize(raw, connection.msgtype)
                values.append(_values(file, connection.topic, role, message, connection.msgtype, len(stamps), colmap))
                stamps.append(_stamp(message, logged))
    except RecordingError:
        raise
    except Exception as error:  # rosbags raises its own errors, plus OSError and sqlite errors on broken files
        raise RecordingError(file, f"cannot be read as a {fmt} bag ({type(error).__name__}: {error})") from None
    starts = [ns[0] for ns, _ in samples.values() if ns]
    if not starts:
        raise RecordingError(file, "the bag holds no messages on the topics of the map", column=colmap.topics[
            "joint_states"])
    origin = (min(starts) // 1_000_000_000) * 1_000_000_000
    if origin:
        notes.append(f"time counted from {origin // 1_000_000_000} s (the whole second before the first message)")
    streams = []
    for topic, (ns, values) in sorted(samples.items(), key=lambda item: list(ROLES).index(wanted[item[0]])):
        role = wanted[topic]
        time_raw = (np.array(ns, dtype=np.int64) - origin) / 1e9
        array = np.array(values, dtype=float).reshape(len(ns), len(ROLES[role]))
        columns = []
        for k, key in enumerate(ROLES[role]):
            label = _label(topic, role, k, colmap)
            columns.append(Column(key=key, label=label, raw=array[:, k], unit=colmap.unit(key),
                                  values=colmap.to_si(key, array[:, k])))
        time = Column(key="time_s", label=f"{topic} stamp", raw=time_raw, unit="s", values=time_raw)
        streams.append(Stream(file=file, time=time, columns=tuple(columns), rows="message", name=topic))
    return recording(file, fmt, streams, colmap, notes)


def _label(topic: str, role: str, k: int, colmap: ColumnMap) -> str:
    if role == "joint_states":
        return f"{topic} {colmap.joint_names[k]} position"
    return f"{topic} data[{k}]"


def _stamp(message: object, logged: int) -> int:
    header = getattr(message, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is not None:
        sec = getattr(stamp, "sec", getattr(stamp, "secs", 0))
        nanosec = getattr(stamp, "nanosec", getattr(stamp, "nsecs", 0))
        ns = int(sec) * 1_000_000_000 + int(nanosec)
        if ns:
            return ns
    return int(logged)


def _values(file: str, topic: str, role: str, message: object, msgtype: str, index: int, colmap: ColumnMap
            ) -> np.ndarray:
    width = len(ROLES[role])
    if hasattr(message, "position") and hasattr(message, "name"):
        if width != 2:
            raise RecordingError(file, f"a {msgtype} cannot carry the {role} ({width} values)", column=topic)
        names = list(message.name)  # type: ignore[attr-defined]
        position = np.asarray(message.position, dtype=float)  # type: ignore[attr-defined]
        out = []
        for joint in colmap.joint_names:
            if joint not in names or names.index(joint) >= position.shape[0]:
                raise RecordingError(file, f"joint {joint!r} has no position (the message names {names}); give "
                                           "the names as joint_names in the column map", column=topic,
                                     row=f"message {index + 1}")
            out.append(position[names.index(joint)])
        return np.array(out)
    if hasattr(message, "data"):
        try:
            data = np.atleast_1d(np.asarray(message.data, dtype=float)).ravel()  # type: ignore[attr-defined]
        except (TypeError, ValueError):
            raise RecordingError(file, f"{msgtype} data are not numbers", column=topic,
                                 row=f"message {index + 1}") from None
        if data.shape[0] != width:
            raise RecordingError(file, f"{data.shape[0]} values, the {role} needs {width}", column=topic,
                                 row=f"message {index + 1}")
        return data
    raise RecordingError(file, f"message type {msgtype} is not read (sensor_msgs/JointState for angles; "
                               "std_msgs Float64MultiArray, Float32MultiArray, Float64 or Float32 for the others)",
                         column=topic)
