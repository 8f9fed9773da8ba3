"""Sweeps on Dask (issue 12): a LocalCluster of 2 worker processes on the loopback address gives the rows of a
serial run bit for bit, also when a worker dies mid-sweep; a resumed sweep runs only the chunks it lacks; a bad
spec, option or address is a one-line error before any work."""

from __future__ import annotations

import functools
import json
import logging
import os
import pathlib
import re
import shutil
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from hyq_mj.experiments.tracking import walking
from hyq_mj.sweep import ClusterOption, SweepError, TaskError, from_dict, run_chunk, sweep
from hyq_mj.sweep.__main__ import main
from hyq_mj.sweep.plan import Plan, build_rows
from hyq_mj.sweep.runner import Interrupted
from hyq_mj.sweep.tasks import ChunkResult, ChunkTask

SERIAL = ClusterOption(workers=0)
SPEC = {  # 8 rows of 0.2 s sines, 4 chunks of 2
    "experiment": "sine", "duration": 0.2, "design": "grid", "chunk": 2, "time_series": True,
    "parameters": {"supply.cracking_pressure": [1.2e7, 1.6e7], "friction.coulomb[knee]": [0.0, 20.0],
                   "controller": ["pid", "gain_scheduled"]},
}


def _spec(**changes: object) -> object:
    return from_dict({**SPEC, **changes})


# ------------------------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def scheduler() -> str:
    """The address of a LocalCluster of 2 worker processes, one thread each, on 127.0.0.1, no dashboard."""
    import cloudpickle
    from dask.distributed import LocalCluster

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    yield cluster.scheduler_address
    cluster.close()


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """The folder of the spec's sweep run serially in this process."""
    out = tmp_path_factory.mktemp("serial") / "out"
    sweep(_spec(), out=str(out), cluster=SERIAL, figure_file=False)
    return out


def _table(folder: pathlib.Path) -> pd.DataFrame:
    return pd.read_parquet(folder / "results.parquet")


def _series(folder: pathlib.Path) -> pd.DataFrame:
    return pd.read_parquet(folder / "timeseries.parquet")


def kill_once(task: ChunkTask, *, marker: str) -> ChunkResult:
    """Chunk 1 kills its worker process the first time it runs (the marker file says it did); then the chunk."""
    if task.chunk == 1 and not os.path.exists(marker):
        pathlib.Path(marker).touch()
        os._exit(1)
    return run_chunk(task)


# ------------------------------------------------------------------------------------------------ the cluster
def test_dask_rows_equal_the_serial_rows_bit_for_bit(scheduler: str, serial: pathlib.Path,
                                                     tmp_path: pathlib.Path) -> None:
    outcome = sweep(_spec(), out=str(tmp_path / "dask"), cluster=ClusterOption(address=scheduler))
    assert outcome.where.startswith(f"the Dask cluster at {scheduler}") and outcome.computed == (0, 1, 2, 3)
    table = _table(tmp_path / "dask")
    assert table["row"].tolist() == list(range(8)) and (table["error"] == "").all()
    pd.testing.assert_frame_equal(table, _table(serial), check_exact=True)
    pd.testing.assert_frame_equal(_series(tmp_path / "dask"), _series(serial), check_exact=True)
    assert (tmp_path / "dask" / "summary.png").stat().st_size > 10_000
    # the rows differ where the hydraulic parameters do (over 0.2 s the schedule stays in PID 2's workspace)
    assert table["IAE_hip"].nunique() == 4


def test_a_worker_killed_mid_sweep_leaves_the_table_complete_and_equal(scheduler: str, serial: pathlib.Path,
                                                                       tmp_path: pathlib.Path) -> None:
    marker = tmp_path / "killed"
    task = functools.partial(kill_once, marker=str(marker))
    outcome = sweep(_spec(), out=str(tmp_path / "out"), cluster=ClusterOption(address=scheduler), task=task,
                    figure_file=False)
    assert marker.exists()  # a worker process did die running chunk 1
    assert outcome.computed == (0, 1, 2, 3)
    table = _table(tmp_path / "out")
    assert table["row"].tolist() == list(range(8))  # every row exactly once
    pd.testing.assert_frame_equal(table, _table(serial), check_exact=True)
    pd.testing.assert_frame_equal(_series(tmp_path / "out"), _series(serial), check_exact=True)


def test_an_unreachable_scheduler_is_one_line_before_any_work(tmp_path: pathlib.Path) -> None:
    with socket.socket() as s:  # a port on the loopback address that nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    ran = []
    with pytest.raises(SweepError, match=rf"cannot reach a Dask scheduler at tcp://127.0.0.1:{port} within 1 s") as e:
        sweep(_spec(), out=str(tmp_path / "out"), cluster=ClusterOption(address=f"127.0.0.1:{port}", timeout=1.0),
              task=lambda t: ran.append(t))
    assert "\n" not in str(e.value) and not ran and not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------------------ resume
def test_a_resumed_sweep_runs_only_the_missing_chunks(serial: pathlib.Path, tmp_path: pathlib.Path) -> None:
    out = tmp_path / "out"
    shutil.copytree(serial, out)
    for chunk in (1, 3):
        (out / "parts" / f"chunk-{chunk:05d}.parquet").unlink()
    for name in ("results.parquet", "results.csv", "results.json", "timeseries.parquet"):
        (out / name).unlink()
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "parts").iterdir()}
    ran: list[int] = []

    def counting(task: ChunkTask) -> ChunkResult:
        ran.append(task.chunk)
        return run_chunk(task)

    outcome = sweep(_spec(), out=str(out), cluster=SERIAL, resume=True, task=counting, figure_file=False)
    assert ran == [1, 3] and outcome.computed == (1, 3)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "parts").iterdir() if p.name in kept} == kept
    pd.testing.assert_frame_equal(_table(out), _table(serial), check_exact=True)
    pd.testing.assert_frame_equal(_series(out), _series(serial), check_exact=True)
    assert len(pd.read_csv(out / "results.csv")) == 8


def test_ctrl_c_keeps_the_finished_chunks_and_resume_goes_on(serial: pathlib.Path, tmp_path: pathlib.Path) -> None:
    out = tmp_path / "out"
    ran: list[int] = []

    def stopped_at_2(task: ChunkTask) -> ChunkResult:
        if task.chunk == 2:
            raise KeyboardInterrupt
        ran.append(task.chunk)
        return run_chunk(task)

    with pytest.raises(Interrupted) as stop:
        sweep(_spec(), out=str(out), cluster=SERIAL, task=stopped_at_2)
    assert (stop.value.written, stop.value.chunks) == (2, 4)
    assert sorted(p.name for p in (out / "parts").iterdir()) == ["chunk-00000.parquet", "chunk-00001.parquet"]
    assert not (out / "results.parquet").exists()
    ran.clear()
    outcome = sweep(_spec(), out=str(out), cluster=SERIAL, resume=True, task=lambda t: ran.append(t.chunk)
                    or run_chunk(t), figure_file=False)
    assert ran == [2, 3] and outcome.computed == (2, 3)
    pd.testing.assert_frame_equal(_table(out), _table(serial), check_exact=True)


@pytest.mark.slow
def test_ctrl_c_on_the_embedded_cluster_is_one_line_and_resumable(tmp_path: pathlib.Path) -> None:
    """A real SIGINT to the command's process group (as a terminal sends it, workers included) while it runs."""
    doc = {**SPEC, "duration": 1.0, "chunk": 1, "time_series": False}
    (tmp_path / "spec.json").write_text(json.dumps(doc))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "hyq_mj.sweep", str(tmp_path / "spec.json"), "--out", str(out), "--workers",
               "2", "--quiet"]
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not list((out / "parts").glob("chunk-*.parquet")) and time.monotonic() < deadline and run.poll() is None:
        time.sleep(0.05)
    os.killpg(run.pid, signal.SIGINT)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130, err
    assert err.startswith("interrupted: ") and err.count("\n") == 1 and "--resume" in err, err  # no traceback
    kept = len(list((out / "parts").glob("chunk-*.parquet")))
    assert 1 <= kept < 8
    outcome = sweep(from_dict(doc), out=str(out), cluster=SERIAL, resume=True, figure_file=False)
    assert len(outcome.computed) == 8 - kept and outcome.table["row"].tolist() == list(range(8))


def test_resume_refuses_another_sweep_and_another_chunking(serial: pathlib.Path, tmp_path: pathlib.Path) -> None:
    out = tmp_path / "out"
    shutil.copytree(serial, out)
    with pytest.raises(SweepError, match="holds another sweep"):
        sweep(_spec(duration=0.3), out=str(out), cluster=SERIAL, resume=True)
    with pytest.raises(SweepError, match="keeps its chunking"):
        sweep(_spec(), out=str(out), cluster=SERIAL, resume=True, chunk=3)
    with pytest.raises(SweepError, match="no plan.json there"):
        sweep(_spec(), out=str(tmp_path / "nothing"), cluster=SERIAL, resume=True)


# ------------------------------------------------------------------------------------------------ the rows
def test_a_walking_row_is_the_walking_experiment_bit_for_bit(tmp_path: pathlib.Path) -> None:
    spec = from_dict({"experiment": "walking", "cycles": 1, "parameters": {"controller": ["pid"]}})
    table = sweep(spec, out=str(tmp_path / "out"), cluster=SERIAL, figure_file=False).table
    run = walking("pid", cycles=1)
    for joint in ("hip", "knee"):
        for name, value in run.metrics[joint].as_dict().items():
            assert table.loc[0, f"{name}_{joint}"] == value


def test_a_recording_replay_fits_its_own_parameters_best(tmp_path: pathlib.Path) -> None:
    from hyq_mj import Simulator

    sim = Simulator("fixed")
    sim.reset()
    lines = ["time_s,q_hip_rad,q_knee_rad,u_hip,u_knee"]
    for k in range(300):
        u = (0.0, 0.0) if k < 20 else (0.35 * np.sin(2 * np.pi * 3 * k / 1000), -0.3)
        sim.step(u)
        lines.append(",".join(repr(float(v)) for v in (sim.time, *sim.q, *u)))
    (tmp_path / "rec.csv").write_text("\n".join(lines) + "\n")
    spec = {"experiment": "recording", "recording": "rec.csv", "parameters": {"payload_mass.mass": [0.0, 2.0]}}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    assert main([str(tmp_path / "spec.json"), "--out", str(tmp_path / "out"), "--workers", "0", "--quiet"]) == 0
    table = _table(tmp_path / "out")
    assert table.loc[0, "IAE_hip"] < 0.05 * table.loc[1, "IAE_hip"]
    assert 0 <= table.loc[0, "nrmse_hip"] < 0.01 < table.loc[1, "nrmse_hip"]


def test_a_chunk_is_the_same_on_any_number_of_mujoco_threads() -> None:
    spec = _spec()
    plan = Plan.of(spec, build_rows(spec), 4)
    one, many = run_chunk(plan.task(1, nthread=1)), run_chunk(plan.task(1, nthread=None))
    pd.testing.assert_frame_equal(one.metrics, many.metrics, check_exact=True)
    pd.testing.assert_frame_equal(one.series, many.series, check_exact=True)


def test_a_random_design_is_seeded_and_within_its_ranges() -> None:
    doc = {"experiment": "sine", "duration": 0.2, "design": "random", "samples": 20, "seed": 7,
           "parameters": {"payload_mass.mass": {"low": 0.5, "high": 2.0},
                          "fluid.bulk_modulus": {"low": 2e8, "high": 8e8, "log": True},
                          "controller": ["pid", "gain_scheduled"]}}
    a, b = from_dict(doc).rows(), from_dict(doc).rows()
    assert a == b and len(a) == 20
    c = from_dict({**doc, "seed": 8}).rows()
    assert a != c
    masses = [next(v for t, v in row.items() if t.name == "payload_mass.mass") for row in a]
    assert all(0.5 <= m <= 2.0 for m in masses) and len(set(masses)) == 20


# ------------------------------------------------------------------------------------------------ bad specs
BAD = [
    ({"parameters": {"supply.cracking_presure": [1e7]}}, "SupplyParams has no field 'cracking_presure'"),
    ({"parameters": {"gearbox.ratio": [1.0]}}, "unknown parameter 'gearbox.ratio'"),
    ({"parameters": {"friction.coulomb[knee]": [0.0, 5000.0]}},
     r"parameters\['friction.coulomb\[knee\]'\]\[1\] = 5000.0: friction.coulomb = 5000 N is outside its bounds"),
    ({"parameters": {"payload_mass.mass": {"low": -1.0, "high": 2.0, "num": 3}}},
     "low = -1.0: payload_mass.mass = -1 kg is outside its bounds"),
    ({"parameters": {"valve.overlap[hip]": [0.2, 1.5]}}, r"\[1\] = 1.5: ValveParams.overlap must lie in"),
    ({"parameters": {"supply.cracking_pressure": [5e4]}}, "must exceed FluidParams.tank_pressure"),
    ({"parameters": {"payload_mass.mass[hip]": [1.0]}}, "is one number and takes no"),
    ({"parameters": {"controller": ["pid", "lqr"]}}, "controller must be one of pid, gain_scheduled, got 'lqr'"),
    ({"parameters": {"valve.overlap": [0.2], "valve.overlap[hip]": [0.1]}}, "set the same quantity"),
    ({"parameters": {"gains.scale": [20.0]}}, r"gains.scale = 20 is outside its bounds \[0, 10\]"),
    ({"scheduler": "not an address"}, "the scheduler address must look like tcp://host:8786"),
    ({"experiment": "walk"}, "experiment must be one of walking, sine, recording"),
    ({"colour": "red"}, "unknown key 'colour'"),
    ({"cycles": 2}, "cycles does not apply to the sine experiment"),
    ({"experiment": "recording", "recording": "missing.csv"}, "recording: "),
]


@pytest.mark.parametrize("changes, message", BAD, ids=[m[:40] for _, m in BAD])
def test_a_bad_spec_is_one_line_before_any_work(changes: dict, message: str, tmp_path: pathlib.Path,
                                                capsys: pytest.CaptureFixture) -> None:
    doc = {**SPEC, **changes}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    assert main([str(path), "--out", str(tmp_path / "out"), "--workers", "0", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: bad.json: ") and err.count("\n") == 1, err
    assert re.search(message, err), err
    assert not (tmp_path / "out").exists()


def test_bad_options_are_one_line(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(SPEC))
    cases = [
        (["--scheduler", "tcp://localhost", "--out", str(tmp_path / "a")], "the scheduler address must look like"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"], "give one or the other"),
        (["--resume"], "--resume needs --out DIR"),
        (["--out", str(path)], "exists and is not an empty folder"),
    ]
    for argv, message in cases:
        assert main([str(path), "--quiet", *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err and err.count("\n") == 1, err
    (tmp_path / "broken.json").write_text("{")
    assert main([str(tmp_path / "broken.json")]) == 2
    assert "not valid JSON (line 1" in capsys.readouterr().err


@pytest.mark.slow
def test_the_command_line_on_the_cluster(scheduler: str, serial: pathlib.Path, tmp_path: pathlib.Path,
                                         capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(SPEC))
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--scheduler", scheduler, "--quiet"]) == 0
    said = capsys.readouterr().out
    assert said.startswith(f"wrote {out}/") and "8 rows in 4 chunks" in said
    pd.testing.assert_frame_equal(_table(out), _table(serial), check_exact=True)
    doc = json.loads((out / "results.json").read_text())
    assert doc["spec"] == SPEC and doc["rows"] == 8
    assert set(doc["versions"]) >= {"hyq_mj", "mujoco", "numpy", "dask"}
    assert doc["columns"]["IAE_hip"] == "deg·s" and doc["columns"]["friction.coulomb[knee]"] == "N"
    csv = pd.read_csv(out / "results.csv", keep_default_na=False, dtype=str)  # parsed below by Python: exact
    assert csv["row"].tolist() == [str(i) for i in range(8)]
    np.testing.assert_array_equal(csv["IAE_knee"].map(float).to_numpy(), _table(serial)["IAE_knee"].to_numpy())
    # a finished sweep resumed runs nothing and rewrites the same table
    assert main([str(path), "--out", str(out), "--resume", "--workers", "0", "--quiet"]) == 0
    assert "0 run now" in capsys.readouterr().out
    pd.testing.assert_frame_equal(_table(out), _table(serial), check_exact=True)


def test_a_failing_task_is_one_line_and_keeps_the_finished_chunks(tmp_path: pathlib.Path) -> None:
    def failing(task: ChunkTask) -> ChunkResult:
        if task.chunk == 1:
            raise RuntimeError("no oil")
        return run_chunk(task)

    with pytest.raises(TaskError, match=r"chunk-00001 failed: RuntimeError: no oil; 1 of 4 chunks are kept") as e:
        sweep(_spec(), out=str(tmp_path / "out"), cluster=SERIAL, task=failing)
    assert "\n" not in str(e.value)
