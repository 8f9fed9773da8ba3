"""Helpers for the recording tests (no tests here): one small recording as columns, written as CSV, NPZ and bags."""

from __future__ import annotations

import json
import pathlib

import numpy as np

from hyq_mj.recordings.columns import DEFAULT_TOPICS

CANONICAL = ("time_s", "ref_hip_rad", "ref_knee_rad", "q_hip_rad", "q_knee_rad", "u_hip", "u_knee",
             "p_hip_A_Pa", "p_hip_B_Pa", "p_knee_A_Pa", "p_knee_B_Pa", "p_supply_Pa")


def _g9(values: np.ndarray) -> np.ndarray:
    """The values as ``%.9g`` writes and reads them, so that CSV and binary formats hold the same floats."""
    return np.array([float(f"{v:.9g}") for v in np.ravel(values)]).reshape(np.shape(values))


def columns(n: int = 300, *, seed: int = 0) -> dict[str, np.ndarray]:
    """A small 1 kHz recording in the canonical columns (SI, model convention), exact at CSV precision."""
    rng = np.random.default_rng(seed)
    k = np.arange(1, n + 1)
    t = np.array([float(f"{i / 1000:.3f}") for i in k])
    phase = 2 * np.pi * 2.0 * t
    out = {
        "time_s": t,
        "ref_hip_rad": -0.3 + 0.4 * np.sin(phase), "ref_knee_rad": 1.2 + 0.3 * np.cos(phase),
        "q_hip_rad": -0.3 + 0.38 * np.sin(phase - 0.1), "q_knee_rad": 1.2 + 0.29 * np.cos(phase - 0.1),
        "u_hip": np.clip(0.5 * np.cos(phase) + 0.05 * rng.normal(size=n), -1, 1),
        "u_knee": np.clip(-0.4 * np.sin(phase) + 0.05 * rng.normal(size=n), -1, 1),
        "p_hip_A_Pa": 6e6 + 2e6 * np.sin(phase) + 1e4 * rng.normal(size=n),
        "p_hip_B_Pa": 9e6 - 2e6 * np.sin(phase) + 1e4 * rng.normal(size=n),
        "p_knee_A_Pa": 6.5e6 + 1e6 * np.cos(phase) + 1e4 * rng.normal(size=n),
        "p_knee_B_Pa": 1.0e7 - 1e6 * np.cos(phase) + 1e4 * rng.normal(size=n),
        "p_supply_Pa": 1.72e7 + 2e5 * np.sin(2 * phase) + 1e4 * rng.normal(size=n),
    }
    return {name: (values if name == "time_s" else _g9(values)) for name, values in out.items()}


def write_csv(path: pathlib.Path, cols: dict[str, np.ndarray], *, delimiter: str = ",") -> pathlib.Path:
    """``cols`` as a CSV in the layout of ``hyq_mj.experiments.outputs.write_csv``."""
    names = list(cols)
    lines = [delimiter.join(names)]
    for i in range(len(next(iter(cols.values())))):
        lines.append(delimiter.join(f"{cols[n][i]:.3f}" if n == "time_s" else f"{cols[n][i]:.9g}" for n in names))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def write_rows(path: pathlib.Path, header: list[str], rows: list[list[str]]) -> pathlib.Path:
    """A CSV from strings, for malformed files."""
    path.write_text("\n".join([",".join(header)] + [",".join(r) for r in rows]) + "\n", encoding="utf-8")
    return path


def string_rows(cols: dict[str, np.ndarray]) -> tuple[list[str], list[list[str]]]:
    """``cols`` as a header and rows of strings (as ``write_csv`` formats them), for editing cells."""
    names = list(cols)
    rows = [[f"{cols[n][i]:.3f}" if n == "time_s" else f"{cols[n][i]:.9g}" for n in names]
            for i in range(len(cols["time_s"]))]
    return names, rows


def write_npz(path: pathlib.Path, cols: dict[str, np.ndarray], *, metadata: dict | None = None) -> pathlib.Path:
    extra = {"metadata": np.array(json.dumps(metadata))} if metadata is not None else {}
    np.savez(path, **cols, **extra)
    return path


def _messages(ts, cols: dict[str, np.ndarray], ros1: bool, joint_names: tuple[str, str], every: dict[str, int]):
    """(topic, msgtype, [(ns, message), ...]) for every role present in ``cols``."""
    types = ts.types
    time_cls, header_cls = types["builtin_interfaces/msg/Time"], types["std_msgs/msg/Header"]
    layout_cls, array_cls = types["std_msgs/msg/MultiArrayLayout"], types["std_msgs/msg/Float64MultiArray"]
    ns = np.rint(cols["time_s"] * 1e9).astype(np.int64) + every.get("offset_ns", 0)

    def header(i: int):
        stamp = time_cls(sec=int(ns[i] // 1_000_000_000), nanosec=int(ns[i] % 1_000_000_000))
        return header_cls(seq=i, stamp=stamp, frame_id="") if ros1 else header_cls(stamp=stamp, frame_id="")

    def array(values: list[float]):
        return array_cls(layout=layout_cls(dim=[], data_offset=0), data=np.array(values, dtype=np.float64))

    out = []
    n = len(ns)
    joint = types["sensor_msgs/msg/JointState"]
    out.append((DEFAULT_TOPICS["joint_states"], "sensor_msgs/msg/JointState", [
        (int(ns[i]), joint(header=header(i), name=list(joint_names),
                           position=np.array([cols["q_hip_rad"][i], cols["q_knee_rad"][i]]),
                           velocity=np.array([], dtype=np.float64), effort=np.array([], dtype=np.float64)))
        for i in range(n)]))
    roles = {"command": ("u_hip", "u_knee"), "reference": ("ref_hip_rad", "ref_knee_rad"),
             "pressures": ("p_hip_A_Pa", "p_hip_B_Pa", "p_knee_A_Pa", "p_knee_B_Pa")}
    for role, names in roles.items():
        if names[0] in cols:
            step = every.get(role, 1)
            out.append((DEFAULT_TOPICS[role], "std_msgs/msg/Float64MultiArray",
                        [(int(ns[i]), array([cols[c][i] for c in names])) for i in range(0, n, step)]))
    if "p_supply_Pa" in cols:
        scalar = types["std_msgs/msg/Float64"]
        out.append((DEFAULT_TOPICS["supply"], "std_msgs/msg/Float64",
                    [(int(ns[i]), scalar(data=float(cols["p_supply_Pa"][i]))) for i in range(n)]))
    return out


def write_ros1(path: pathlib.Path, cols: dict[str, np.ndarray], *, joint_names: tuple[str, str] = ("hip", "knee"),
               every: dict[str, int] | None = None, rename: dict[str, str] | None = None) -> pathlib.Path:
    """``cols`` as a ROS 1 bag on the default topics (``rename``: default topic -> another)."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    with Writer(path) as writer:
        for topic, msgtype, messages in _messages(ts, cols, True, joint_names, every or {}):
            connection = writer.add_connection((rename or {}).get(topic, topic), msgtype, typestore=ts)
            for ns, message in messages:
                writer.write(connection, ns, ts.serialize_ros1(message, msgtype))
    return path


def write_ros2(path: pathlib.Path, cols: dict[str, np.ndarray], *, storage: str = "sqlite3",
               joint_names: tuple[str, str] = ("hip", "knee"), every: dict[str, int] | None = None,
               rename: dict[str, str] | None = None) -> pathlib.Path:
    """``cols`` as a ROS 2 bag (``storage`` ``"sqlite3"`` or ``"mcap"``) on the default topics."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        for topic, msgtype, messages in _messages(ts, cols, False, joint_names, every or {}):
            connection = writer.add_connection((rename or {}).get(topic, topic), msgtype, typestore=ts)
            for ns, message in messages:
                writer.write(connection, ns, ts.serialize_cdr(message, msgtype))
    return path
