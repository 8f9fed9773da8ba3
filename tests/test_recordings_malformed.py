"""Malformed recordings: each is refused with a one-line RecordingError that names the file, the column where one
applies, and the problem."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

from hyq_mj.recordings import RecordingError, load
from test_recordings_data import (columns, string_rows, write_csv, write_npz, write_ros1, write_ros2,
                                  write_rows)

DATA = columns(120)


def _edit(tmp: pathlib.Path, name: str, row: int, value: str, file: str = "bad.csv") -> pathlib.Path:
    header, rows = string_rows(DATA)
    rows[row][header.index(name)] = value
    return write_rows(tmp / file, header, rows)


def _scaled(tmp: pathlib.Path, name: str, factor: float, offset: float = 0.0) -> pathlib.Path:
    cols = dict(DATA)
    cols[name] = DATA[name] * factor + offset
    return write_csv(tmp / "bad.csv", cols)


def _without(tmp: pathlib.Path, *names: str) -> pathlib.Path:
    return write_csv(tmp / "bad.csv", {k: v for k, v in DATA.items() if k not in names})


def _time(tmp: pathlib.Path, change) -> pathlib.Path:
    cols = dict(DATA)
    cols["time_s"] = change(DATA["time_s"].copy())
    return write_csv(tmp / "bad.csv", cols)


def _set(array: np.ndarray, index: object, value: float) -> np.ndarray:
    array[index] = value
    return array


def _sidecar(tmp: pathlib.Path, text: str) -> pathlib.Path:
    path = write_csv(tmp / "bad.csv", DATA)
    (tmp / "bad.csv.json").write_text(text, encoding="utf-8")
    return path


def _npz(tmp: pathlib.Path, **changes: object) -> pathlib.Path:
    cols: dict[str, object] = dict(DATA)
    cols.update(changes)
    np.savez(tmp / "bad.npz", **cols)
    return tmp / "bad.npz"


def _binary(tmp: pathlib.Path) -> pathlib.Path:
    path = tmp / "bad.csv"
    path.write_bytes(b"time_s,q\xff\xfe\x00\x01")
    return path


# (case id, make the file, expected column or None, expected words of the problem, where the file name is)
CASES = [
    ("empty file", lambda t: (t / "bad.csv").write_text("") and None or t / "bad.csv", None, "empty"),
    ("header only", lambda t: write_rows(t / "bad.csv", list(DATA), []), None, "no data row"),
    ("one data row", lambda t: write_csv(t / "bad.csv", {k: v[:1] for k, v in DATA.items()}), None, "only one"),
    ("no header", lambda t: write_rows(t / "bad.csv", string_rows(DATA)[1][0], string_rows(DATA)[1][1:]), None,
     "numbers, not column names"),
    ("missing column", lambda t: _without(t, "q_knee_rad"), "q_knee_rad", "missing"),
    ("duplicated column", lambda t: write_rows(t / "bad.csv", list(DATA) + ["u_hip"],
                                               [r + [r[5]] for r in string_rows(DATA)[1]]), "u_hip", "appears twice"),
    ("incomplete pressures", lambda t: _without(t, "p_knee_A_Pa", "p_knee_B_Pa"), "p_knee_A_Pa",
     "all or none"),
    ("non-numeric cell", lambda t: _edit(t, "p_hip_A_Pa", 4, "abc"), "p_hip_A_Pa", "not a number"),
    ("ragged row", lambda t: write_rows(t / "bad.csv", *_ragged()), None, "fields, the header has"),
    ("time goes back", lambda t: _time(t, lambda x: _set(x, 50, 0.040)), "time_s", "time goes back"),
    ("time repeats", lambda t: _time(t, lambda x: _set(x, 50, x[49])), "time_s", "time repeats"),
    ("gap in time", lambda t: _time(t, lambda x: _set(x, slice(60, None), x[60:] + 0.5)), "time_s", "gap of"),
    ("time in ms", lambda t: _time(t, lambda x: x * 1000), "time_s", "time unit"),
    ("NaN run", lambda t: write_csv(t / "bad.csv", {**DATA, "q_hip_rad": _set(DATA["q_hip_rad"].copy(),
                                                                               slice(30, 40), np.nan)}),
     "q_hip_rad", "10 missing"),
    ("all NaN column", lambda t: write_csv(t / "bad.csv", {**DATA, "u_knee": np.full(120, np.nan)}), "u_knee",
     "no numbers"),
    ("infinite value", lambda t: _edit(t, "p_supply_Pa", 7, "inf"), "p_supply_Pa", "not finite"),
    ("negative absolute pressure", lambda t: _edit(t, "p_knee_B_Pa", 9, "-3e6"), "p_knee_B_Pa",
     "negative absolute pressure"),
    ("gauge pressure read as absolute", lambda t: _scaled(t, "p_hip_B_Pa", 0.0, -5e4), "p_hip_B_Pa",
     "gauge sensor"),
    ("pressure in bar", lambda t: _scaled(t, "p_hip_A_Pa", 1e-5), "p_hip_A_Pa", "looks like bar"),
    ("pressure beyond 1000 bar", lambda t: _edit(t, "p_supply_Pa", 3, "3e9"), "p_supply_Pa", "above 1000 bar"),
    ("angle far outside the range", lambda t: _edit(t, "q_knee_rad", 11, "4.5"), "q_knee_rad",
     "far outside the knee range"),
    ("degrees where radians are expected", lambda t: _scaled(t, "q_hip_rad", 180 / np.pi), "q_hip_rad",
     "looks like degrees"),
    ("paper degrees where model radians are expected", lambda t: _scaled(t, "q_hip_rad", 180 / np.pi, 90.0),
     "q_hip_rad", "paper's convention"),
    ("reference in degrees", lambda t: _scaled(t, "ref_knee_rad", 180 / np.pi), "ref_knee_rad",
     "looks like degrees"),
    ("commands in volts", lambda t: _scaled(t, "u_hip", 10.0), "u_hip", "looks like volts"),
    ("not UTF-8", _binary, None, "not a text file"),
    ("sidecar not JSON", lambda t: _sidecar(t, "{units: deg}"), None, "not valid JSON"),
    ("sidecar unknown unit", lambda t: _sidecar(t, json.dumps({"units": {"angle": "grad"}})), None,
     "unknown angle unit 'grad'"),
    ("sidecar unknown key", lambda t: _sidecar(t, json.dumps({"colums": {}})), None, "unknown keys ['colums']"),
    ("sidecar with an unknown scene", lambda t: _sidecar(t, json.dumps({"metadata": {"scene": "table"}})), None,
     "metadata scene must be one of ['fixed', 'slider']"),
    ("sidecar names an absent column", lambda t: _sidecar(t, json.dumps({"columns": {"q_hip_rad": "hip"}})),
     "hip", "missing"),
    ("npz two-dimensional array", lambda t: _npz(t, q_hip_rad=np.zeros((120, 2))), "q_hip_rad",
     "one-dimensional"),
    ("npz arrays of different lengths", lambda t: _npz(t, u_knee=DATA["u_knee"][:100]), "u_knee",
     "has 100 values"),
    ("npz pickled objects", lambda t: _npz(t, p_hip_A_Pa=np.array([object()] * 120, dtype=object)), "p_hip_A_Pa",
     "pickled"),
    ("npz text array", lambda t: _npz(t, u_hip=np.array(["a"] * 120)), "u_hip", "not numeric"),
    ("npz not an archive", lambda t: (t / "bad.npz").write_bytes(b"time_s,u_hip") and t / "bad.npz", None,
     "not an NPZ archive"),
    ("npz truncated", lambda t: (t / "bad.npz").write_bytes(_npz(t).read_bytes()[:200]) and t / "bad.npz", None,
     "damaged or truncated"),
    ("unknown extension", lambda t: (t / "bad.xlsx").write_bytes(b"x") and t / "bad.xlsx", None,
     "unknown format '.xlsx'"),
    ("no such file", lambda t: t / "bad.csv", None, "no such file"),
    ("folder that is not a bag", lambda t: (t / "bad").mkdir() or t / "bad", None, "not a ROS 2 bag"),
    ("bag without the command topic", lambda t: write_ros2(t / "bad", {k: v for k, v in DATA.items()
                                                                       if not k.startswith("u_")}),
     "/hyq/valve_command", "command topic is missing"),
    ("bag joint names differ", lambda t: write_ros1(t / "bad.bag", DATA, joint_names=("j1", "j2")),
     "/joint_states", "joint 'hip' has no position"),
    ("bag not a bag", lambda t: (t / "bad.bag").write_bytes(b"#ROSBAG V9\nnonsense") and t / "bad.bag", None,
     "cannot be read as a rosbag1 bag"),
]


def _ragged() -> tuple[list[str], list[list[str]]]:
    header, rows = string_rows(DATA)
    rows[12] = rows[12][:-2]
    return header, rows


def test_there_are_at_least_fifteen_cases():
    assert len(CASES) >= 15


@pytest.mark.parametrize("make, column, problem", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_malformed_recording_is_refused_with_a_one_line_message(tmp_path, make, column, problem):
    path = make(tmp_path)
    with pytest.raises(RecordingError) as info:
        load(path)
    message = str(info.value)
    assert "\n" not in message and "Traceback" not in message
    assert "bad" in message, message  # the file (or its sidecar) by name
    assert problem in message, message
    if column is not None:
        assert f"column {column!r}" in message, message
        assert info.value.column == column


def test_row_and_line_and_value_and_unit_are_named(tmp_path):
    path = _edit(tmp_path, "q_knee_rad", 11, "4.5")
    with pytest.raises(RecordingError) as info:
        load(path)
    assert str(info.value).startswith(f"{path}: column 'q_knee_rad', row 12 (line 13), value 4.5 rad: far outside")
    assert (info.value.row, info.value.value, info.value.unit) == ("row 12 (line 13)", 4.5, "rad")
    header, rows = string_rows({**DATA, "p_hip_B_Pa": (DATA["p_hip_B_Pa"] - 1e5) / 1e5})
    rows[3][header.index("p_hip_B_Pa")] = "-12"
    path = write_rows(tmp_path / "bar.csv", header, rows)
    gauge = {"columns": {"p_hip_B_Pa": {"name": "p_hip_B_Pa", "unit": "bar", "reference": "gauge"}}}
    with pytest.raises(RecordingError, match=r"bar.csv: column 'p_hip_B_Pa', row 4 \(line 5\), value -12 bar gauge: "
                                             "below vacuum"):
        load(path, columns=gauge)
