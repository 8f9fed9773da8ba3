"""Replay a recording in the simulator without drift: multiple shooting over windows, all in one engine batch.

``replay(recording)`` cuts the recording into windows (``windows.Windows``, 0.25 s by default), estimates the state
at the start of every window (``estimate``: fitted to the window's head by default), re-starts the simulation there
and predicts the window, every window a row of one engine batch; the prediction of each sample comes from the one
window whose evaluated part holds it, which never saw it. ``free_run`` is the single open-loop simulation from the
first sample for comparison, and ``closed_loop_replay`` runs the recorded controller on the recorded references.
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Mapping
from typing import Callable, Sequence

import numpy as np

from hyq_mj.compare import estimate
from hyq_mj.compare.blas import one_thread
from hyq_mj.compare.channels import Observations
from hyq_mj.compare.guess import pressure_guess, pressure_history, supply_guess
from hyq_mj.compare.signals import spool_history
from hyq_mj.compare.simulate import make_engine, simulate
from hyq_mj.compare.simulate import start as start_rows
from hyq_mj.compare.stuck import chain, stuck_joints
from hyq_mj.compare.windows import Windows
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.position import PositionController
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rest import lever_arms
from hyq_mj.engine.rollout import closed_loop
from hyq_mj.engine.pack import build_row
from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.leg.scenes import CONTROL_TIMESTEP
from hyq_mj.recordings.base import Recording
from hyq_mj.recordings.noise import NoiseFloor, noise_floor

WINDOW = 0.25  # s: evaluated samples per window
HEAD = 0.2  # s: samples fitted after each start (2.5 periods of the hip's oil column at rest, 12.6 Hz)
TAIL = 12  # samples simulated past each window, for the equations' smoothing filter (half its 21 samples, and one)


@dataclasses.dataclass(frozen=True)
class Prediction:
    """A simulation of a recording, channel by channel, on the recording's samples.

    Attributes:
      kind: ``"replay"`` (multiple shooting), ``"free"`` (one open-loop run) or ``"closed_loop"``.
      names: the C channels (``Observations.names``).
      values: (T, C) predicted values, NaN where not predicted (the first head of a replay).
      spool: (T, 2) the simulated spools, normalised (NaN where not predicted).
      dq: (T, 2) the simulated joint velocities, rad/s (NaN where not predicted).
      command: (T, 2) the commands the simulation applied (the recorded ones, or the controller's).
    """

    kind: str
    names: tuple[str, ...]
    values: np.ndarray
    spool: np.ndarray
    dq: np.ndarray
    command: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        """(T,) the predicted samples."""
        return np.all(np.isfinite(self.values), axis=1)

    def channel(self, name: str) -> np.ndarray:
        return self.values[:, self.names.index(name)]


@dataclasses.dataclass(frozen=True)
class Replay:
    """A multiple-shooting replay.

    Attributes:
      observations: the measured channels and their noise floor.
      windows: the windows.
      starts: the windows' estimated start states.
      trajectory: (K, steps, ...) the simulated windows, head included.
      prediction: the evaluated samples stitched into one ``Prediction``.
      params, effects: the model replayed.
      scene: its scene.
    """

    observations: Observations
    windows: Windows
    starts: estimate.StartStates
    trajectory: Trajectory
    prediction: Prediction
    params: HydraulicParams
    effects: tuple[Effect, ...]
    scene: str

    @property
    def residual(self) -> np.ndarray:
        """(T, C) measured minus predicted, NaN where not predicted."""
        return self.observations.values - self.prediction.values

    def nrmse(self) -> dict[str, float]:
        """Per channel, RMS(residual) / std(measured) over the predicted samples (MATLAB's ``goodnessOfFit``
        normalisation, as ``NoiseFloor.nrmse``)."""
        return nrmse(self.observations, self.prediction)


def nrmse(obs: Observations, prediction: Prediction) -> dict[str, float]:
    """Per channel, RMS(measured - predicted) / std(measured) over the predicted samples."""
    mask = prediction.mask
    r = obs.values[mask] - prediction.values[mask]
    out = {}
    for c, name in enumerate(obs.names):
        spread = float(np.std(obs.values[:, c]))
        out[name] = float(np.sqrt(np.mean(r[:, c] ** 2)) / spread) if spread > 0 else math.inf
    return out


def _params_after(params: HydraulicParams | None, effects: Sequence[Effect]) -> HydraulicParams:
    """The parameters the engine integrates (the effects' changes applied)."""
    row = build_row(params or HydraulicParams(), tuple(effects), closed_lengths=np.zeros(2), substep=CONTROL_TIMESTEP)
    return row.params


def _scene(recording: Recording, scene: str | None) -> str:
    if scene is not None:
        return scene
    return recording.metadata.scene or "fixed"


def samples(duration: float, name: str) -> int:
    """``duration`` s as a whole number of 1 kHz samples (at least 0); a ``ValueError`` naming ``name``."""
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration) \
            or duration < 0:
        raise ValueError(f"{name} must be a finite number of seconds >= 0, got {duration!r}")
    return int(round(duration / CONTROL_TIMESTEP))


def replay(
    recording: Recording,
    *,
    window: float = WINDOW,
    head: float = HEAD,
    start: str = "fit",
    schedule: Sequence[str] = estimate.SCHEDULE,
    params: HydraulicParams | None = None,
    effects: Sequence[Effect] = (),
    scene: str | None = None,
    floor: NoiseFloor | None = None,
    chained: bool = True,
    progress: Callable[[int], None] | None = None,
) -> Replay:
    """Replay ``recording`` by multiple shooting (see the module's docstring).

    Args:
      recording: a 1 kHz recording (as ``hyq_mj.recordings.load`` returns).
      window: evaluated length of each window, s.
      head: the samples after each start that the start state is fitted to, s (also used by ``"smooth"`` and
        ``"raw"``, which predict them without fitting, so that every method is judged on the same samples).
      start: how the start states are estimated: ``"fit"``, ``"smooth"`` or ``"raw"`` (``estimate``).
      schedule: the iterations of ``"fit"`` (``estimate.fit``).
      params, effects: the model replayed (default the nominal one).
      scene: ``"fixed"`` or ``"slider"``; default the recording's, else ``"fixed"``.
      floor: the noise floor (default ``noise_floor(recording)``).
      chained: move the start angles of joints stuck through a head to where the window before predicted them
        (``stuck``).
      progress: called with the number of batched rollouts done (``len(schedule) + 1`` for ``"fit"``, 1 else).
    """
    if start not in estimate.METHODS:
        raise ValueError(f"start must be one of {', '.join(estimate.METHODS)}, got {start!r}")
    with one_thread():
        return _replay(recording, window=window, head=head, start=start, schedule=schedule, params=params,
                       effects=effects, scene=scene, floor=floor, chained=chained, progress=progress)


def _replay(recording: Recording, *, window: float, head: float, start: str, schedule: Sequence[str],
            params: HydraulicParams | None, effects: Sequence[Effect], scene: str | None, floor: NoiseFloor | None,
            chained: bool, progress: Callable[[int], None] | None) -> Replay:
    floor = noise_floor(recording) if floor is None else floor
    obs = Observations.of(recording, floor)
    scene = _scene(recording, scene)
    length = samples(window, "window")
    if length < 1:
        raise ValueError(f"window must be at least 1 ms, got {window!r} s")
    wins = Windows.plan(len(recording), length=length, head=samples(head, "head"), tail=TAIL)
    effects = tuple(effects)
    nominal = _params_after(params, effects)
    z, zd = spool_history(recording.u, nominal.valves)
    s = wins.starts

    def engine_of(n: int) -> Engine:
        return make_engine(scene, n, params, effects)

    pressures = recording.pressures if obs.has_pressures else pressure_history(recording, nominal, scene, z, zd,
                                                                                 engine_of)
    supply = recording.supply_pressure if obs.has_supply else supply_guess(recording, nominal)
    x0 = estimate.initial_guess(obs, wins, method="raw" if start == "raw" else "smooth", pressures=pressures,
                                supply=supply)

    step = floor.encoder.step
    stuck = stuck_joints(recording.q, wins, step) if start == "fit" else np.zeros((len(wins), 2), dtype=bool)
    if start == "fit":
        fixed = np.zeros((len(wins), 9), dtype=bool)
        for j in range(2):
            x0[stuck[:, j], j] = recording.q[s[stuck[:, j]], j]
            x0[stuck[:, j], 2 + j] = 0.0
            fixed[:, j] = fixed[:, 2 + j] = stuck[:, j]
        prior = None if obs.has_pressures else pressures[s].reshape(-1, 4)
        starts, traj = estimate.fit(obs, wins, x0, z[s], zd[s], lambda ids: engine_of(len(ids)), schedule=schedule,
                                    prior=prior, fixed=fixed, progress=progress)
    else:
        starts = estimate.StartStates(method=start, x=x0, spool=z[s], spool_velocity=zd[s])
        traj = simulate(engine_of(len(wins)), starts.x, starts.spool, starts.spool_velocity, wins.commands(recording.u))
        if progress is not None:
            progress(1)
    commands = wins.commands(recording.u)
    prediction = stitch(obs, wins, traj)
    if stuck.any() and chained:
        x, changed = chain(starts.x, wins, stuck, prediction.values[:, :2], prediction.dq, recording.q, step)
        if changed.any():
            again = simulate(engine_of(int(changed.sum())), x[changed], starts.spool[changed],
                             starts.spool_velocity[changed], commands[changed])
            traj = estimate.replace_rows(traj, changed, again)
            starts = dataclasses.replace(starts, x=x)
            prediction = stitch(obs, wins, traj)
    return Replay(observations=obs, windows=wins, starts=starts, trajectory=traj, prediction=prediction,
                  params=nominal, effects=effects, scene=scene)


def stitch(obs: Observations, wins: Windows, traj: Trajectory) -> Prediction:
    """The evaluated part of every window in one (T, C) prediction."""
    n = wins.total
    values = np.full((n, len(obs.names)), np.nan)
    spool = np.full((n, 2), np.nan)
    dq = np.full((n, 2), np.nan)
    command = np.array(obs.recording.u, dtype=float)
    channels = obs.from_trajectory(traj)
    for k, start in enumerate(wins.starts):
        sl = wins.evaluated(k)
        i = slice(sl.start - start - 1, sl.stop - start - 1)
        values[sl] = channels[k, i]
        spool[sl] = traj.spool[k, i]
        dq[sl] = traj.dq[k, i]
    return Prediction(kind="replay", names=obs.names, values=values, spool=spool, dq=dq, command=command)


def _one_run(recording: Recording, params: HydraulicParams | None, effects: Sequence[Effect], scene: str | None,
             floor: NoiseFloor | None, start: np.ndarray | None
             ) -> tuple[Observations, str, HydraulicParams, np.ndarray, np.ndarray, np.ndarray]:
    """What a single run from the first sample needs: the observations, the scene, the parameters the engine
    integrates, the spool history (T, 2) and its rate, and the (9,) start state (``start``, or the smoothed first
    sample)."""
    floor = noise_floor(recording) if floor is None else floor
    obs = Observations.of(recording, floor)
    scene = _scene(recording, scene)
    nominal = _params_after(params, effects)
    z, zd = spool_history(recording.u, nominal.valves)
    x = _start_state(recording, obs, nominal, scene, z, zd) if start is None else np.asarray(start, float)
    return obs, scene, nominal, z, zd, x


def _start_state(recording: Recording, obs: Observations, nominal: HydraulicParams, scene: str,
                 z: np.ndarray, zd: np.ndarray) -> np.ndarray:
    """(9,) the smoothed state at the recording's first sample (pressures guessed where unmeasured)."""
    one = Windows.plan(len(recording), length=1, head=0)
    pressures = recording.pressures if obs.has_pressures else pressure_guess(recording, nominal, scene, z)
    supply = recording.supply_pressure if obs.has_supply else supply_guess(recording, nominal)
    return estimate.initial_guess(obs, one, method="smooth", pressures=pressures, supply=supply)[0]


def free_run(
    recording: Recording,
    *,
    params: HydraulicParams | None = None,
    effects: Sequence[Effect] = (),
    scene: str | None = None,
    floor: NoiseFloor | None = None,
    start: np.ndarray | None = None,
) -> Prediction:
    """One open-loop simulation of the whole recording under its commands, from its first sample: what drift
    looks like (the comparison the multiple-shooting replay is made to avoid).

    Args:
      start: (9,) the start state (``simulate.STATE``), e.g. a replay's first fitted start; default the smoothed
        first sample.
    """
    with one_thread():
        obs, scene, nominal, z, zd, x = _one_run(recording, params, effects, scene, floor, start)
        traj = simulate(make_engine(scene, 1, params, effects), x[None], z[:1], zd[:1],
                        np.asarray(recording.u, dtype=float)[None, 1:])
    return _whole(obs, traj, "free", np.asarray(recording.u, dtype=float))


def _whole(obs: Observations, traj: Trajectory, kind: str, command: np.ndarray) -> Prediction:
    """A one-row simulation from sample 0 as a ``Prediction`` of samples 1 on."""
    n = obs.values.shape[0]
    values = np.full((n, len(obs.names)), np.nan)
    spool = np.full((n, 2), np.nan)
    dq = np.full((n, 2), np.nan)
    values[1:] = obs.from_trajectory(traj)[0]
    spool[1:], dq[1:] = traj.spool[0], traj.dq[0]
    return Prediction(kind=kind, names=obs.names, values=values, spool=spool, dq=dq, command=command)


CONTROLLERS = ("pid", "gain_scheduled")


def controller_of(recording: Recording, params: HydraulicParams, polarity: np.ndarray) -> PositionController:
    """The controller the recording's metadata names, as ``python -m hyq_mj.run`` runs it.

    ``metadata.controller`` is ``"pid"`` with ``metadata.gains`` ``{"kp": [hip, knee], "ki": [...], "kd": [...]}``
    in V/rad, V/(rad·s), V·s/rad on the valve's full-scale voltage (as ``--gains`` files), or
    ``"gain_scheduled"`` (the paper's workspaces, with ``gains["gain_scheduled"]`` three such objects, PID 1 to
    PID 3, if given). A ``ValueError`` says what is missing.
    """
    meta = recording.metadata
    if meta.controller not in CONTROLLERS:
        raise ValueError(f"{meta.source}: a closed-loop replay needs metadata.controller "
                         f"{' or '.join(CONTROLLERS)}, got {meta.controller!r}")
    if recording.reference is None:
        raise ValueError(f"{meta.source}: a closed-loop replay needs the recorded references")
    volts = params.valves[0].full_scale_voltage
    view = types.SimpleNamespace(params=params, polarity=polarity)

    def gains(entry: object, where: str) -> PIDGains:
        if not isinstance(entry, Mapping) or not {"kp", "ki", "kd"} <= set(entry):
            raise ValueError(f"{meta.source}: metadata gains{where} need kp, ki and kd, each [hip, knee] in V/rad")
        try:
            return PIDGains(**{k: tuple(float(v) / volts for v in entry[k]) for k in ("kp", "ki", "kd")})
        except (TypeError, ValueError) as error:
            raise ValueError(f"{meta.source}: metadata gains{where}: {error}") from None

    if meta.controller == "pid":
        return PositionController(view, gains(meta.gains, ""))  # type: ignore[arg-type]
    rows = None if meta.gains is None else meta.gains.get("gain_scheduled")
    table = None if rows is None else tuple(gains(r, f"[gain_scheduled][{i}]") for i, r in enumerate(rows))
    return PositionController(view, Workspaces.paper(table))  # type: ignore[arg-type]


def closed_loop_replay(
    recording: Recording,
    *,
    params: HydraulicParams | None = None,
    effects: Sequence[Effect] = (),
    scene: str | None = None,
    floor: NoiseFloor | None = None,
    start: np.ndarray | None = None,
) -> Prediction:
    """The recorded controller run on the recorded references in the simulator, from the first sample: how the
    model's closed loop compares with the leg's (``controller_of`` reads the controller; step k tracks the
    reference of the sample before, as ``python -m hyq_mj.run`` records it). ``start`` as ``free_run``."""
    with one_thread():
        obs, scene, nominal, z, zd, x = _one_run(recording, params, effects, scene, floor, start)
        engine = make_engine(scene, 1, params, effects)
        start_rows(engine, x[None], z[:1], zd[:1])
        polarity = np.sign(lever_arms(engine.model, engine.data, engine.index))
        controller = controller_of(recording, nominal, polarity)
        reference = np.asarray(recording.reference, dtype=float)
        controller.reset(reference[0])
        traj = closed_loop(lambda k, measured: controller(reference[k], measured.q[0, -1]), len(recording) - 1,
                           engine=engine, reset=False)
    return _whole(obs, traj, "closed_loop", np.concatenate([recording.u[:1], traj.command[0]]))
