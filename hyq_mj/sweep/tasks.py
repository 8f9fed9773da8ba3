"""One task of a sweep: a chunk of rows run together in one batched ``Engine``, each row under its own controller.

A task is a pure function of its ``ChunkTask``: the same chunk gives the same rows, bit for bit, wherever and
however often it runs (a worker that died, a resumed sweep). It returns the metrics per row as a pandas DataFrame,
and the time series on request.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pandas as pd

from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.position import PositionController
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.engine import BlowUpError, Engine
from hyq_mj.engine.rest import lever_arms
from hyq_mj.engine.rollout import InitialState, closed_loop, rollout
from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.experiments.gait import CycloidGait
from hyq_mj.experiments.metrics import criteria, nrmse
from hyq_mj.experiments.outputs import CSV_COLUMNS
from hyq_mj.experiments.tracking import JOINTS, SINE_AMPLITUDE, SINE_CENTRE, SINE_FREQUENCY
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.leg.scenes import CONTROL_TIMESTEP
from hyq_mj.sweep.parameters import Settings
from hyq_mj.sweep.spec import METRICS, Experiment

SERIES = CSV_COLUMNS  # the time series' columns: those of ``python -m hyq_mj.run``'s CSV files (a recording's)
UNITS = {"IE": "deg·s", "IAE": "deg·s", "ISE": "deg²·s", "RMS": "deg", "max": "deg", "nrmse": "1",
         "p_supply_min_Pa": "Pa"}


@dataclasses.dataclass(frozen=True, eq=False)
class Replay:
    """A recording's samples for the open-loop replay, 1 kHz.

    Attributes:
      time: (T,) s.
      u: (T, 2) normalised valve commands, each applied over the step that ends at its sample.
      q: (T, 2) recorded joint angles, rad; the replay starts at rest in ``q[0]``.
    """

    time: np.ndarray
    u: np.ndarray
    q: np.ndarray


@dataclasses.dataclass(frozen=True)
class RowSpec:
    """One row: its number in the design, its values for the table, and what it runs.

    Attributes:
      row: the row's number in the design, 0...rows-1.
      values: (column, value) for the table: the fixed and swept parameters, controller and scene.
      settings: the records the row runs.
    """

    row: int
    values: tuple[tuple[str, object], ...]
    settings: Settings


@dataclasses.dataclass(frozen=True, eq=False)
class ChunkTask:
    """A chunk of rows of one scene, run in one engine.

    Attributes:
      chunk: the chunk's number (its key on the cluster and its part's name).
      scene: the rows' scene.
      experiment: what every row runs.
      rows: the rows, in order.
      replay: the recording's samples (the recording experiment only).
      time_series: also return every row's time series.
      nthread: MuJoCo batch threads (None: one per CPU).
    """

    chunk: int
    scene: str
    experiment: Experiment
    rows: tuple[RowSpec, ...]
    replay: Replay | None = None
    time_series: bool = False
    nthread: int | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class ChunkResult:
    """What a task returns: ``metrics`` (one line per row: ``row``, ``chunk``, the row's values, then the
    criteria per joint, ``p_supply_min_Pa`` and ``error``), and ``series`` (``row`` then ``SERIES`` per sample) or
    None."""

    chunk: int
    metrics: pd.DataFrame
    series: pd.DataFrame | None


@dataclasses.dataclass(frozen=True)
class _Plant:
    """What a ``PositionController`` reads of its simulator: the nominal parameters the overlap compensation knows
    and the valve polarity (2,)."""

    params: HydraulicParams
    polarity: np.ndarray


def metric_columns(experiment: Experiment) -> tuple[str, ...]:
    """The metric columns of a table, in order."""
    names = [f"{m}_{j}" for m in METRICS for j in JOINTS]
    if experiment.kind == "recording":
        names += [f"nrmse_{j}" for j in JOINTS]
    return (*names, "p_supply_min_Pa", "error")


def run_chunk(task: ChunkTask) -> ChunkResult:
    """Run a chunk; a row that blows up makes the chunk run row by row, that row with NaN metrics and the
    ``BlowUpError``'s message in ``error``."""
    try:
        outcomes = [(*_simulate(task, task.rows), "")]
    except BlowUpError:
        outcomes = []
        for row in task.rows:
            try:
                outcomes.append((*_simulate(task, (row,)), ""))
            except BlowUpError as error:
                outcomes.append(((row,), None, None, str(error).splitlines()[0]))
    lines, series = [], []
    for rows, traj, reference, error in outcomes:
        for i, row in enumerate(rows):
            line = {"row": row.row, "chunk": task.chunk, **dict(row.values)}
            line.update(_metrics(task, traj, reference, i))
            line["error"] = error
            lines.append(line)
            if task.time_series and traj is not None:
                series.append(_series(row.row, traj, reference, i))
    metrics = pd.DataFrame(lines, columns=["row", "chunk", *(n for n, _ in task.rows[0].values),
                                           *metric_columns(task.experiment)])
    metrics = metrics.sort_values("row", kind="stable").reset_index(drop=True)
    out = None
    if task.time_series:
        out = (pd.concat(series, ignore_index=True) if series
               else pd.DataFrame(columns=["row", *SERIES])).sort_values(["row", "time_s"], kind="stable")
        out = out.reset_index(drop=True)
    return ChunkResult(task.chunk, metrics, out)


def _simulate(task: ChunkTask, rows: tuple[RowSpec, ...]) -> tuple[tuple[RowSpec, ...], Trajectory, np.ndarray]:
    """The rows' trajectory and the reference (T+1, 2) rad at t = 0 and after every step (the recorded angles for a
    replay)."""
    settings = [r.settings for r in rows]
    engine = Engine(task.scene, len(rows), params=[s.params for s in settings],
                    effects=[s.effects for s in settings], nthread=task.nthread)
    if task.experiment.kind == "recording":
        replay = task.replay
        assert replay is not None
        n = len(replay.time) - 1 if task.experiment.duration is None else round(task.experiment.duration
                                                                                 / CONTROL_TIMESTEP)
        commands = np.broadcast_to(replay.u[1 : n + 1], (len(rows), n, 2))
        traj = rollout(commands, engine=engine, initial=InitialState(q=replay.q[0]))
        return rows, traj, replay.q[: n + 1]
    n, reference = _reference(task.experiment)
    engine.reset(reference[0])
    polarity = _polarity(engine)
    controllers = [PositionController(_Plant(s.params, polarity), _gains(s)) for s in settings]
    for c in controllers:
        c.reset(reference[0])
    u = np.empty((len(rows), 2))

    def policy(k: int, measured: Trajectory) -> np.ndarray:
        q = measured.q[:, -1]
        for i, controller in enumerate(controllers):
            u[i] = controller(reference[k], q[i])
        return u

    return rows, closed_loop(policy, n, nsim=len(rows), engine=engine, reset=False), reference


def _reference(experiment: Experiment) -> tuple[int, np.ndarray]:
    """Steps and the references (steps + 1, 2) rad at t = 0 and after every step."""
    if experiment.kind == "walking":
        gait = CycloidGait()
        n = round(experiment.cycles * gait.period / CONTROL_TIMESTEP)
        return n, gait.joint_angles(np.arange(n + 1) * CONTROL_TIMESTEP)
    assert experiment.duration is not None
    n = round(experiment.duration / CONTROL_TIMESTEP)
    t = np.arange(n + 1) * CONTROL_TIMESTEP
    s = SINE_AMPLITUDE * np.sin(2 * np.pi * SINE_FREQUENCY * t)[:, None]
    return n, SINE_CENTRE + s * np.array([1.0, -1.0])


def window_steps(experiment: Experiment, nstep: int) -> int:
    """Steps the metrics cover: the last walking cycle or sine period (all of a shorter run, all of a replay)."""
    if experiment.kind == "walking":
        return round(CycloidGait().period / CONTROL_TIMESTEP)
    if experiment.kind == "sine":
        return min(nstep, round(1.0 / SINE_FREQUENCY / CONTROL_TIMESTEP))
    return nstep


def _polarity(engine: Engine) -> np.ndarray:
    """(2,) the sign of dq/du, from the cylinders' lever arms at the rows' start."""
    data = mujoco.MjData(engine.model)
    data.qpos[:] = engine.qpos[0]
    mujoco.mj_forward(engine.model, data)
    return np.sign(lever_arms(engine.model, data, engine.index))


def _gains(settings: Settings) -> PIDGains | Workspaces:
    table = scaled_table()
    if settings.controller == "pid":
        return table[CLASSIC].scaled(settings.gains_scale)
    return Workspaces.paper(tuple(g.scaled(settings.gains_scale) for g in table))


def _metrics(task: ChunkTask, traj: Trajectory | None, reference: np.ndarray | None, i: int) -> dict[str, float]:
    """Row ``i``'s criteria over the window, per joint (degrees), the lowest supply pressure there (Pa), and for a
    replay the NRMSE of the angles against the recording's range."""
    names = metric_columns(task.experiment)[:-1]
    if traj is None or reference is None:
        return {name: float("nan") for name in names}
    n = traj.nstep
    start = n - window_steps(task.experiment, n)
    t_all = np.arange(n + 1) * CONTROL_TIMESTEP
    # every row starts at rest on the reference: the closed loop on its first value, a replay on the first angles
    q_all = np.concatenate([reference[:1], traj.q[i]])
    error = reference - q_all
    out: dict[str, float] = {}
    for j, joint in enumerate(JOINTS):
        c = criteria(t_all[start:], error[start:, j]).as_dict()
        out.update({f"{m}_{joint}": float(c[m]) for m in METRICS})
    if task.experiment.kind == "recording":
        score = nrmse(q_all[1:], reference[1:])
        out.update({f"nrmse_{joint}": float(score[j]) for j, joint in enumerate(JOINTS)})
    out["p_supply_min_Pa"] = float(np.min(traj.supply_pressure[i, max(start - 1, 0):]))
    return {name: out[name] for name in names}


def _series(row: int, traj: Trajectory, reference: np.ndarray, i: int) -> pd.DataFrame:
    p = traj.pressures[i]
    columns = {
        "row": np.full(traj.nstep, row, dtype=np.int64), "time_s": np.arange(1, traj.nstep + 1) * CONTROL_TIMESTEP,
        "ref_hip_rad": reference[1:, 0], "ref_knee_rad": reference[1:, 1],
        "q_hip_rad": traj.q[i, :, 0], "q_knee_rad": traj.q[i, :, 1],
        "u_hip": traj.command[i, :, 0], "u_knee": traj.command[i, :, 1],
        "p_hip_A_Pa": p[:, 0, 0], "p_hip_B_Pa": p[:, 0, 1], "p_knee_A_Pa": p[:, 1, 0], "p_knee_B_Pa": p[:, 1, 1],
        "p_supply_Pa": traj.supply_pressure[i],
    }
    return pd.DataFrame(columns)
