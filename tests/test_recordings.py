"""Recordings: the same data in every format loads to equal Recordings; column and unit maps; resampling; the run
CSV as a recording; the input left untouched; the noise floor recovers injected noise and the encoder step."""

from __future__ import annotations

import hashlib
import json
import math
import pathlib

import numpy as np
import pytest

from hyq_mj.recordings import Metadata, Recording, RecordingError, load, noise_floor
from test_recordings_data import columns, write_csv, write_npz, write_ros1, write_ros2


@pytest.fixture(scope="module")
def data() -> dict[str, np.ndarray]:
    return columns()


@pytest.fixture(scope="module")
def files(tmp_path_factory, data) -> dict[str, pathlib.Path]:
    d = tmp_path_factory.mktemp("formats")
    return {
        "csv": write_csv(d / "run.csv", data),
        "npz": write_npz(d / "run.npz", data),
        "rosbag1": write_ros1(d / "run.bag", data),
        "rosbag2-sqlite3": write_ros2(d / "run_sqlite", data),
        "rosbag2-mcap": write_ros2(d / "run_mcap", data, storage="mcap"),
    }


def test_every_format_loads_to_the_same_recording(files, data):
    recordings = {fmt: load(path) for fmt, path in files.items()}
    reference = recordings["csv"]
    assert len(reference) == 300 and reference.rate == pytest.approx(1000.0)
    np.testing.assert_array_equal(reference.time, data["time_s"])
    np.testing.assert_array_equal(reference.q, np.column_stack([data["q_hip_rad"], data["q_knee_rad"]]))
    np.testing.assert_array_equal(reference.pressures[:, 1, 0], data["p_knee_A_Pa"])
    np.testing.assert_array_equal(reference.supply_pressure, data["p_supply_Pa"])
    for fmt, recording in recordings.items():
        assert recording.metadata.format == fmt
        assert recording.differences(reference) == (), fmt
        assert recording == reference, fmt
        assert recording.metadata.resampled_from_hz is None


def test_a_bag_with_an_epoch_clock_counts_time_from_its_whole_second(tmp_path, data):
    bag = write_ros2(tmp_path / "epoch", data, every={"offset_ns": 1_760_000_000 * 10**9})
    recording = load(bag)
    np.testing.assert_array_equal(recording.time, data["time_s"])
    assert any("time counted from 1760000000 s" in note for note in recording.metadata.notes)


def _lab_layout(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The same data as another lab writes it: ms, degrees, bar gauge, volts, other names, another order."""
    bar_gauge = {k: (data[k] - 1.0e5) / 1e5 for k in data if k.startswith("p_")}
    return {
        "t_ms": data["time_s"] * 1e3,
        "hip_deg": np.degrees(data["q_hip_rad"]), "knee_deg": np.degrees(data["q_knee_rad"]),
        "hip_valve_V": data["u_hip"] * 10, "knee_valve_V": data["u_knee"] * 10,
        "hip_A_bar": bar_gauge["p_hip_A_Pa"], "hip_B_bar": bar_gauge["p_hip_B_Pa"],
        "knee_A_bar": bar_gauge["p_knee_A_Pa"], "knee_B_bar": bar_gauge["p_knee_B_Pa"],
        "supply_MPa_abs": data["p_supply_Pa"] / 1e6,
        "hip_ref_deg": np.degrees(data["ref_hip_rad"]), "knee_ref_deg": np.degrees(data["ref_knee_rad"]),
    }


LAB_MAP = {
    "columns": {"time_s": "t_ms", "q_hip_rad": "hip_deg", "q_knee_rad": "knee_deg", "u_hip": "hip_valve_V",
                "u_knee": "knee_valve_V", "p_hip_A_Pa": "hip_A_bar", "p_hip_B_Pa": "hip_B_bar",
                "p_knee_A_Pa": "knee_A_bar", "p_knee_B_Pa": "knee_B_bar",
                "p_supply_Pa": {"name": "supply_MPa_abs", "unit": "MPa", "reference": "absolute"},
                "ref_hip_rad": "hip_ref_deg", "ref_knee_rad": "knee_ref_deg"},
    "units": {"time": "ms", "angle": "deg", "pressure": "bar", "command": "V"},
    "pressure_reference": "gauge", "atmospheric_pressure_Pa": 1.0e5, "command_full_scale_V": 10.0,
    "delimiter": ";",
    "metadata": {"scene": "fixed", "controller": "pid", "gains": {"kp": [3.0, 8.0]}, "sensors": ["gauge, 250 bar"]},
}


def _write_lab(path: pathlib.Path, lab: dict[str, np.ndarray]) -> pathlib.Path:
    names = list(lab)
    lines = [";".join(names)] + [";".join(f"{lab[n][i]:.17g}" for n in names) for i in range(len(lab["t_ms"]))]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_a_sidecar_with_degrees_bar_gauge_volts_and_ms_loads_to_the_same_si_recording(tmp_path, files, data):
    path = _write_lab(tmp_path / "lab.csv", _lab_layout(data))
    (tmp_path / "lab.csv.json").write_text(json.dumps(LAB_MAP), encoding="utf-8")
    recording = load(path)
    reference = load(files["csv"])
    assert recording.differences(reference, rtol=1e-12, atol=1e-12) == ()
    assert recording.metadata.scene == "fixed" and recording.metadata.controller == "pid"
    assert recording.metadata.gains["kp"] == (3.0, 8.0) and recording.metadata.sensors == ("gauge, 250 bar",)
    assert any("sidecar lab.csv.json" in note for note in recording.metadata.notes)
    np.testing.assert_allclose(recording.pressures[:, 0, 0], data["p_hip_A_Pa"], rtol=1e-12)


def test_the_columns_argument_overrides_the_sidecar(tmp_path, files, data):
    path = _write_lab(tmp_path / "lab.csv", _lab_layout(data))
    (tmp_path / "lab.csv.json").write_text("{not json", encoding="utf-8")
    recording = load(path, columns=LAB_MAP)
    assert recording.differences(load(files["csv"]), rtol=1e-12, atol=1e-12) == ()
    assert any("not read" in note for note in recording.metadata.notes)


def test_hip_angles_in_the_papers_convention(tmp_path, data):
    cols = dict(data)
    cols["q_hip_rad"] = data["q_hip_rad"] + math.pi / 2
    cols["ref_hip_rad"] = data["ref_hip_rad"] + math.pi / 2
    path = write_csv(tmp_path / "paper.csv", cols)
    recording = load(path, columns={"angle_convention": "paper"})
    np.testing.assert_allclose(recording.q[:, 0], data["q_hip_rad"], atol=1e-8)  # %.9g of q + 90°
    np.testing.assert_allclose(recording.reference[:, 0], data["ref_hip_rad"], atol=1e-8)


def test_an_irregular_file_is_resampled_to_1_khz_and_the_notes_say_so(tmp_path, data):
    rng = np.random.default_rng(3)
    n = 150
    t = 0.002 * np.arange(n) + rng.uniform(-3e-4, 3e-4, n)
    t[0] = 0.0
    cols = {k: v[:n] for k, v in data.items()}
    cols["time_s"] = t
    path = tmp_path / "irregular.npz"
    write_npz(path, cols)
    recording = load(path)
    assert recording.rate == pytest.approx(1000.0)
    assert recording.time[0] == 0.0 and recording.time[-1] <= t[-1] + 1e-9
    np.testing.assert_allclose(np.diff(recording.time), 1e-3, atol=1e-12)
    assert recording.metadata.resampled_from_hz == pytest.approx(500.0, rel=0.05)
    note = next(n for n in recording.metadata.notes if n.startswith("resampled to 1 kHz"))
    assert "irregular" in note and "commands held" in note and "interpolated linearly" in note
    np.testing.assert_allclose(recording.q[:, 0], np.interp(recording.time, t, cols["q_hip_rad"]))
    held = cols["u_hip"][np.searchsorted(t, recording.time + 1e-9, side="right") - 1]
    np.testing.assert_array_equal(recording.u[:, 0], held)


def test_bag_topics_at_other_rates_and_names_are_resampled(tmp_path, data):
    rename = {"/joint_states": "/leg/joints", "/hyq/chamber_pressures": "/leg/p"}
    bag = write_ros1(tmp_path / "lab.bag", data, joint_names=("lf_hfe", "lf_kfe"), every={"pressures": 2},
                     rename=rename)
    with pytest.raises(RecordingError, match="joint_states topic is missing"):
        load(bag)
    recording = load(bag, columns={"joint_names": ["lf_hfe", "lf_kfe"]},
                     topics={"joint_states": "/leg/joints", "pressures": "/leg/p"})
    assert any(n.startswith("resampled to 1 kHz") and "/leg/p: 500 Hz" in n for n in recording.metadata.notes)
    assert len(recording) == 299  # the common span ends with the last pressure message, at the 299th sample
    np.testing.assert_array_equal(recording.q[:, 1], data["q_knee_rad"][:299])
    np.testing.assert_allclose(recording.pressures[::2, 0, 1], data["p_hip_B_Pa"][:299:2])


def test_short_runs_of_missing_values_are_filled_and_noted(tmp_path, data):
    cols = {k: v.copy() for k, v in data.items()}
    cols["p_hip_A_Pa"][10:12] = np.nan
    cols["u_knee"][20] = np.nan
    recording = load(write_csv(tmp_path / "gaps.csv", cols))
    np.testing.assert_allclose(recording.pressures[10:12, 0, 0],
                               np.interp([10, 11], [9, 12], data["p_hip_A_Pa"][[9, 12]]))
    assert recording.u[20, 1] == data["u_knee"][19]
    notes = " | ".join(recording.metadata.notes)
    assert "p_hip_A_Pa: 2 missing value(s)" in notes and "u_knee: 1 missing value(s)" in notes


def test_loading_never_modifies_the_input(tmp_path, files, data):
    path = _write_lab(tmp_path / "lab.csv", _lab_layout(data))
    sidecar = tmp_path / "lab.csv.json"
    sidecar.write_text(json.dumps(LAB_MAP), encoding="utf-8")
    watched = [path, sidecar, files["csv"], files["npz"], files["rosbag1"],
               *sorted(files["rosbag2-sqlite3"].iterdir()), *sorted(files["rosbag2-mcap"].iterdir())]

    def digest() -> dict[str, tuple[str, int]]:
        return {str(p): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns) for p in watched}

    before = digest()
    for target in (path, files["csv"], files["npz"], files["rosbag1"], files["rosbag2-sqlite3"],
                   files["rosbag2-mcap"]):
        load(target)
    assert digest() == before
    assert sorted(p.name for p in files["rosbag2-mcap"].iterdir()) == sorted(
        pathlib.Path(p).name for p in before if pathlib.Path(p).parent == files["rosbag2-mcap"])


def test_npz_carries_its_metadata(tmp_path, data):
    meta = {"scene": "slider", "controller": "gain_scheduled", "sensors": "encoders 80000 counts/rev"}
    recording = load(write_npz(tmp_path / "meta.npz", data, metadata=meta))
    assert recording.metadata.scene == "slider" and recording.metadata.controller == "gain_scheduled"
    assert recording.metadata.sensors == ("encoders 80000 counts/rev",)


def test_a_run_csv_written_by_the_experiment_is_a_valid_recording(tmp_path):
    from hyq_mj.experiments.tracking import walking
    from hyq_mj.experiments.outputs import write_csv as write_run_csv

    run = walking("gain_scheduled", cycles=1)
    path = tmp_path / "gain_scheduled.csv"
    write_run_csv(run, path)
    recording = load(path)
    assert len(recording) == len(run.time) and recording.metadata.resampled_from_hz is None
    np.testing.assert_allclose(recording.q, run.q, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(recording.pressures, run.pressures, rtol=1e-8)
    np.testing.assert_allclose(recording.u, run.command, rtol=1e-8, atol=1e-12)
    np.testing.assert_array_equal(recording.metadata.extras["workspace_hip"], run.workspace[:, 0])


def test_a_recording_checks_itself_on_construction():
    t = np.arange(5) * 1e-3
    with pytest.raises(RecordingError, match=r"Recording.q must have shape \(5, 2\)"):
        Recording(time=t, u=np.zeros((5, 2)), q=np.zeros((4, 2)))
    with pytest.raises(RecordingError, match="must increase"):
        Recording(time=t[::-1], u=np.zeros((5, 2)), q=np.zeros((5, 2)))
    with pytest.raises(RecordingError, match="scene"):
        Metadata(scene="table")
    recording = Recording(time=t, u=np.zeros((5, 2)), q=np.zeros((5, 2)))
    with pytest.raises(ValueError):
        recording.q[0, 0] = 1.0


# --- the noise floor -------------------------------------------------------------------------------------------

STEP = 2 * math.pi / 80_000
NOISE = 2.0e4  # Pa: injected pressure-sensor noise std


@pytest.fixture(scope="module")
def simulated() -> np.ndarray:
    """Rows (time, u hip, u knee, q hip, q knee, 4 chamber pressures, supply) of the simulator: holds, a move of
    both joints, a hold, a move back, a hold (1.7 s)."""
    from hyq_mj import Simulator

    sim = Simulator()
    sim.reset(q=np.radians([-30.0, 60.0]))
    rows = []
    for duration, u in ((0.4, [0.0, 0.0]), (0.1, [0.3, 0.3]), (0.6, [0.0, 0.0]), (0.1, [-0.3, -0.3]),
                        (0.5, [0.0, 0.0])):
        for _ in range(int(round(duration * 1000))):
            sim.step(u)
            rows.append((sim.time, *u, *sim.q, *sim.pressures.ravel(), sim.supply_pressure))
    return np.array(rows)


def _noisy(rows: np.ndarray, *, seed: int = 1) -> Recording:
    rng = np.random.default_rng(seed)
    q = np.round(rows[:, 3:5] / STEP) * STEP + np.array([0.0, 0.25 * STEP])  # the knee's zero off by 1/4 count
    p = rows[:, 5:9] + rng.normal(0.0, NOISE, (len(rows), 4))
    ps = rows[:, 9] + rng.normal(0.0, NOISE, len(rows))
    return Recording(time=rows[:, 0], u=rows[:, 1:3], q=q, pressures=p.reshape(-1, 2, 2), supply_pressure=ps)


def test_the_noise_floor_recovers_injected_pressure_noise_and_the_encoder_step(simulated):
    recording = _noisy(simulated)
    floor = noise_floor(recording)
    assert floor.quiet_duration > 0.8
    for name in ("p_hip_A", "p_hip_B", "p_knee_A", "p_knee_B", "p_supply"):
        channel = floor.channel(name)
        assert channel.std == pytest.approx(NOISE, rel=0.2), name
        assert "quiet stretch" in channel.method and channel.unit == "Pa"
        assert channel.nrmse == pytest.approx(channel.std / np.std(recording.channels()[name]))
    assert floor.encoder.step == pytest.approx(STEP) and floor.encoder.on_grid == (True, True)
    assert floor.encoder.offset[1] == pytest.approx(0.25, abs=1e-3)
    for name in ("q_hip", "q_knee"):
        assert floor.std(name) == pytest.approx(STEP / math.sqrt(12))
        assert "sit on the grid" in floor.channel(name).method
    assert json.loads(json.dumps(floor.as_dict()))["channels"]["p_hip_A"]["unit"] == "Pa"


def test_the_noise_floor_of_noise_free_simulated_data_is_tiny_and_its_angles_are_off_the_grid(simulated):
    rows = simulated
    recording = Recording(time=rows[:, 0], u=rows[:, 1:3], q=rows[:, 3:5], pressures=rows[:, 5:9].reshape(-1, 2, 2),
                          supply_pressure=rows[:, 9])
    floor = noise_floor(recording)
    assert floor.encoder.on_grid == (False, False)
    assert floor.std("q_hip") == pytest.approx(STEP / math.sqrt(12))
    assert max(floor.std(c) for c in ("p_hip_A", "p_hip_B", "p_knee_A", "p_knee_B", "p_supply")) < 1.0


def test_without_quiet_stretches_the_noise_floor_is_an_upper_bound(data):
    rng = np.random.default_rng(5)
    t = np.arange(2000) * 1e-3
    p = 8e6 + 1e6 * np.sin(2 * np.pi * 1.5 * t) + rng.normal(0, NOISE, t.size)
    moving = Recording(time=t, u=np.full((t.size, 2), 0.4), q=np.column_stack([0.3 * np.sin(t), 1.0 + 0.2 * t]),
                       pressures=np.repeat(p[:, None, None], 2, axis=1).repeat(2, axis=2))
    floor = noise_floor(moving)
    assert floor.quiet == ()
    assert floor.std("p_hip_A") == pytest.approx(NOISE, rel=0.2)
    assert "upper bound" in floor.channel("p_hip_A").method
