"""The side-by-side comparison of issue 11: four models of the leg judged by their open-loop angle error.

The models, each built from the same training recording:

1. ``nominal``: the model with no effects;
2. ``named``: the effects the diagnosis selects (``diagnose(recording).effects``; none when its verdict is not
   ``found``, when it equals the nominal model);
3. ``every``: every candidate parameter of ``diagnose.candidates.candidates()`` fitted at once on the diagnosis's
   training windows, without selection (``diagnose.fit.fit``, as ``mujoco.sysid`` would);
4. ``network``: the actuator network of ``actuator_net``, run inside MuJoCo in place of the hydraulics.

The metric (``horizon_errors``): from start samples spread over a test recording, every model is started from the
state the recording measures there, and run open loop under the recorded valve commands for the longest horizon.
The start state is the same for every model: the angles and velocities of the project's Savitzky-Golay smoother
(``compare.signals.smooth``: the angles smoothed, their derivative), the smoothed chamber and supply pressures, the
spools the recorded commands give through the nominal valves (``compare.signals.spool_history``), and for the
network the history of the recorded commands and the smoothed angles and velocities before the start. The error of
one start at horizon h is the RMS over both joints and the h s after the start of the simulated minus the measured
angles, rad; a model's error is the mean over the starts (a start whose simulation fails is left out and counted).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Sequence, Union

import numpy as np

from hyq_mj.baselines import actuator_net
from hyq_mj.baselines.actuator_net import ActuatorNet, NetOptions
from hyq_mj.compare.replay import replay
from hyq_mj.compare.signals import smooth, spool_history
from hyq_mj.compare.simulate import make_engine, simulate
from hyq_mj.diagnose.candidates import candidates
from hyq_mj.diagnose.fit import Windowset, fit
from hyq_mj.diagnose.run import Options as DiagnoseOptions
from hyq_mj.diagnose.run import diagnose, split, spread
from hyq_mj.engine.blowup import BlowUpError
from hyq_mj.engine.effects import merged
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.sensors import encoder_offset
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.recordings.base import Recording

HORIZONS = (0.5, 2.0)  # s
SPACING = 0.1  # s between start samples
DT = 1e-3  # s: the recordings' and the model's step


@dataclasses.dataclass(frozen=True)
class HorizonOptions:
    """Where the open-loop predictions start and how long they run.

    Attributes:
      horizons: the prediction horizons, s (each > 0); every start runs the longest.
      spacing: time between start samples, s.
      margin: time kept free at the recording's start (the network's history, the smoother's ends), s.
    """

    horizons: tuple[float, ...] = HORIZONS
    spacing: float = SPACING
    margin: float = 0.05

    def __post_init__(self) -> None:
        if not self.horizons or any(not np.isfinite(h) or h <= 0 for h in self.horizons):
            raise ValueError(f"HorizonOptions.horizons must be durations > 0 s, got {self.horizons!r}")
        if not (np.isfinite(self.spacing) and self.spacing > 0):
            raise ValueError(f"HorizonOptions.spacing must be > 0 s, got {self.spacing!r}")
        if not (np.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f"HorizonOptions.margin must be >= 0 s, got {self.margin!r}")
        object.__setattr__(self, "horizons", tuple(float(h) for h in self.horizons))


@dataclasses.dataclass(frozen=True)
class PhysicsModel:
    """A physics model: the engine with these effects.

    Attributes:
      name: its label in the tables.
      effects: the effect records (``hyq_mj.engine.effects``).
      note: how it was obtained (the diagnosis's verdict, the fit's status).
      elapsed_s: the wall time it took to build, s.
      error: why no model came out (the diagnosis or the fit raised), else None; its errors are then NaN.
    """

    name: str
    effects: tuple[Effect, ...] = ()
    note: str = ""
    elapsed_s: float = 0.0
    error: str | None = None


@dataclasses.dataclass(frozen=True)
class NetworkModel:
    """The actuator network in MuJoCo (``actuator_net.simulate``).

    Attributes:
      name: its label in the tables.
      net: the trained network.
      note: what it was trained on.
      elapsed_s: the training wall time, s.
    """

    name: str
    net: ActuatorNet
    note: str = ""
    elapsed_s: float = 0.0


@dataclasses.dataclass(frozen=True)
class RecordedForces:
    """Not a model but the network's floor: the MuJoCo path the network drives, under the test recording's own
    measured cylinder forces (``actuator_net.apply_forces``): the error a perfect force prediction would leave.

    Attributes:
      name: its label in the tables.
    """

    name: str = "recorded forces"
    note: str = "the network's MuJoCo path under the measured forces"
    elapsed_s: float = 0.0


Model = Union[PhysicsModel, NetworkModel, RecordedForces]


@dataclasses.dataclass(frozen=True)
class HorizonError:
    """One model's open-loop angle errors on one test recording.

    Attributes:
      model: the model's name.
      horizons: s.
      starts: (K,) the start samples.
      errors: (K, len(horizons)) RMS angle error per start and horizon, rad (NaN where the simulation failed).
    """

    model: str
    horizons: tuple[float, ...]
    starts: np.ndarray
    errors: np.ndarray

    @property
    def mean(self) -> np.ndarray:
        """(len(horizons),) the mean RMS angle error over the starts that ran, rad."""
        ok = np.isfinite(self.errors)
        return np.array([float(np.mean(self.errors[ok[:, i], i])) if ok[:, i].any() else float("nan")
                         for i in range(len(self.horizons))])

    @property
    def failed(self) -> int:
        """Starts whose simulation failed (blew up, or a state the engine refused)."""
        return int(np.sum(~np.all(np.isfinite(self.errors), axis=1)))


def sliced(recording: Recording, fraction: float) -> Recording:
    """The first ``fraction`` (0, 1] of ``recording``'s samples as a recording."""
    if not (0.0 < fraction <= 1.0):
        raise ValueError(f"fraction must lie in (0, 1], got {fraction!r}")
    n = max(2, int(round(fraction * len(recording))))
    if n >= len(recording):
        return recording
    cut = lambda a: None if a is None else a[:n]  # noqa: E731
    return Recording(time=recording.time[:n], u=recording.u[:n], q=recording.q[:n],
                     pressures=cut(recording.pressures), supply_pressure=cut(recording.supply_pressure),
                     reference=cut(recording.reference), slider_height=cut(recording.slider_height),
                     metadata=recording.metadata)


def with_condition(effects: Sequence[Effect], condition: Sequence[Effect]) -> tuple[Effect, ...]:
    """``effects`` with the known condition's records added; a record of an effect already there is merged into
    it, the changes from the null value added (a fitted payload of 0.1 kg and a known 2 kg give 2.1 kg)."""
    return merged(tuple(effects) + tuple(condition))


def start_samples(recording: Recording, options: HorizonOptions = HorizonOptions(), *, depth: int = 1
                  ) -> np.ndarray:
    """(K,) the start samples: every ``spacing`` s from ``margin`` s (and ``depth - 1`` samples) on, each with the
    longest horizon inside the recording; a recording too short for one start is a ``ValueError``."""
    steps = int(round(max(options.horizons) / DT))
    first = max(int(round(options.margin / DT)), depth - 1)
    last = len(recording) - 1 - steps
    if last < first:
        raise ValueError(f"the recording is {recording.duration:.2f} s long: a {max(options.horizons):g} s horizon "
                         f"after a {options.margin:g} s margin needs at least {(first + steps + 1) * DT:.2f} s")
    return np.arange(first, last + 1, max(1, int(round(options.spacing / DT))))


def measured_states(recording: Recording, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The start states the recording measures: ``(x, spool, spool_velocity)``, x (K, 9) in
    ``compare.simulate.STATE`` order (rad, rad/s, Pa), the spools (K, 2) normalised and (K, 2) 1/s."""
    if recording.pressures is None or recording.supply_pressure is None:
        raise ValueError("the recording has no chamber or supply pressures: the comparison starts every model from "
                         "the measured state")
    x = np.empty((starts.size, 9))
    x[:, 0:2] = smooth(recording.q)[starts]
    x[:, 2:4] = smooth(recording.q, deriv=1)[starts]
    x[:, 4:8] = smooth(recording.pressures.reshape(-1, 4))[starts]
    x[:, 8] = smooth(recording.supply_pressure)[starts]
    z, zd = spool_history(recording.u, HydraulicParams().valves)
    return x, z[starts], zd[starts]


def _commands(recording: Recording, starts: np.ndarray, steps: int) -> np.ndarray:
    return np.stack([recording.u[s + 1 : s + 1 + steps] for s in starts])


def physics_angles(recording: Recording, effects: Sequence[Effect], starts: np.ndarray, steps: int) -> np.ndarray:
    """(K, steps, 2) the angles (rad, as the model's sensors report them) the engine with ``effects`` predicts
    after each start sample (one batch; if it fails, row by row, NaN where a row fails)."""
    x, z, zd = measured_states(recording, starts)
    x[:, 0:2] -= encoder_offset(effects)  # the measured angles less the model's encoder offset are its true ones
    cmd = _commands(recording, starts, steps)
    scene = recording.metadata.scene or "fixed"
    try:
        return simulate(make_engine(scene, starts.size, None, effects), x, z, zd, cmd).q
    except (BlowUpError, ValueError, ArithmeticError):
        out = np.full((starts.size, steps, 2), np.nan)
        for i in range(starts.size):
            one = slice(i, i + 1)
            try:
                out[i] = simulate(make_engine(scene, 1, None, effects), x[one], z[one], zd[one], cmd[one]).q[0]
            except (BlowUpError, ValueError, ArithmeticError):
                pass
        return out


def network_angles(recording: Recording, net: ActuatorNet, starts: np.ndarray, steps: int,
                   condition: Sequence[Effect] = ()) -> np.ndarray:
    """(K, steps, 2) the angles (rad) the network in MuJoCo predicts after each start sample (``condition``'s
    payload enters its rigid bodies; see ``actuator_net.simulate``)."""
    past = actuator_net.start_history(recording, starts, net.options.depth)
    x, _, _ = measured_states(recording, starts)
    scene = recording.metadata.scene or "fixed"
    return actuator_net.simulate(net, x[:, 0:2], x[:, 2:4], past, _commands(recording, starts, steps),
                                 effects=condition, scene=scene)


def horizon_errors(recording: Recording, model: Model, *, condition: Sequence[Effect] = (),
                   options: HorizonOptions = HorizonOptions()) -> HorizonError:
    """The open-loop angle errors of ``model`` on ``recording`` (see the module's docstring).

    Args:
      recording: the test recording, with pressures.
      model: a ``PhysicsModel`` or a ``NetworkModel``.
      condition: a known change of the test's condition (``PayloadMass``, ``SupplyDroop``): added to a physics
        model's effects (``with_condition``); the network has no input for it (only a payload, a rigid-body
        change, enters its MuJoCo model).
      options: the start samples and horizons.
    """
    depth = model.net.options.depth if isinstance(model, NetworkModel) else 1
    # one set of starts for every model: the deeper of this model's history and the default network's
    starts = start_samples(recording, options, depth=max(depth, NetOptions().depth))
    steps = int(round(max(options.horizons) / DT))
    if isinstance(model, NetworkModel):
        q = network_angles(recording, model.net, starts, steps, condition)
    elif isinstance(model, RecordedForces):
        x, _, _ = measured_states(recording, starts)
        forces = actuator_net.cylinder_forces(recording)
        q = actuator_net.apply_forces(x[:, 0:2], x[:, 2:4], np.stack([forces[s : s + steps] for s in starts]),
                                      effects=condition, scene=recording.metadata.scene or "fixed")
    elif isinstance(model, PhysicsModel) and model.error is not None:
        q = np.full((starts.size, steps, 2), np.nan)
    elif isinstance(model, PhysicsModel):
        q = physics_angles(recording, with_condition(model.effects, condition), starts, steps)
    else:
        raise ValueError(f"model must be a PhysicsModel, a NetworkModel or RecordedForces, got "
                         f"{type(model).__name__}")
    measured = _commands_q(recording, starts, steps)
    e2 = (q - measured) ** 2
    errors = np.column_stack([np.sqrt(np.mean(e2[:, : int(round(h / DT))], axis=(1, 2))) for h in options.horizons])
    return HorizonError(model=model.name, horizons=options.horizons, starts=starts, errors=errors)


def _commands_q(recording: Recording, starts: np.ndarray, steps: int) -> np.ndarray:
    return np.stack([recording.q[s + 1 : s + 1 + steps] for s in starts])


def named_physics(recording: Recording, *, name: str = "named physics",
                  options: DiagnoseOptions = DiagnoseOptions()) -> PhysicsModel:
    """The effects the diagnosis of ``recording`` selects (``diagnose``), as a model."""
    t0 = time.perf_counter()
    try:
        d = diagnose(recording, options=options)
    except (ValueError, RuntimeError, ArithmeticError) as failed:  # a diagnosis that fails is reported, not hidden
        return PhysicsModel(name=name, note=f"the diagnosis failed: {type(failed).__name__}: {failed}",
                            elapsed_s=time.perf_counter() - t0, error=str(failed))
    label = d.selected.fit.label if d.selected is not None else "-"
    note = f"verdict {d.verdict}" + (f": {label}" if d.verdict == "found" else "")
    return PhysicsModel(name=name, effects=tuple(d.effects), note=note, elapsed_s=time.perf_counter() - t0)


def every_candidate(recording: Recording, *, name: str = "every candidate", max_evaluations: int = 8,
                    max_train: int = 10) -> PhysicsModel:
    """Every candidate's parameters fitted at once on the recording's training windows (the diagnosis's:
    ``diagnose.run.split``, at most ``max_train`` spread evenly), from their null values, ``max_evaluations``
    batched rollouts at most, without selection."""
    if max_evaluations < 1 or max_train < 1:
        raise ValueError(f"max_evaluations and max_train must be >= 1, got {max_evaluations} and {max_train}")
    t0 = time.perf_counter()
    base = replay(recording)
    k = spread(split(len(base.windows))[0], max_train)
    cands = candidates()
    try:
        result = fit(Windowset.of(base, k), cands, max_evaluations=max_evaluations)
    except (ValueError, RuntimeError, ArithmeticError) as failed:
        return PhysicsModel(name=name, note=f"the fit failed: {type(failed).__name__}: {failed}",
                            elapsed_s=time.perf_counter() - t0, error=str(failed))
    note = (f"{sum(len(c.keys) for c in cands)} parameters of {len(cands)} candidates on {k.size} windows, "
            f"{result.evaluations} evaluations")
    try:
        make_engine(base.scene, 1, None, result.effects)
    except ValueError as refused:  # the fit can end on a parameter set the engine does not accept
        note += f"; the engine refuses the fitted model: {refused}"
    return PhysicsModel(name=name, effects=tuple(result.effects), note=note, elapsed_s=time.perf_counter() - t0)


def network(recordings: Sequence[Recording] | Recording, *, name: str = "actuator network",
            options: NetOptions = NetOptions()) -> NetworkModel:
    """The actuator network trained on ``recordings``."""
    t0 = time.perf_counter()
    net = actuator_net.train(recordings, options=options)
    note = f"{net.samples} samples, train RMS force error {net.train_rmse[0]:.0f} / {net.train_rmse[1]:.0f} N"
    return NetworkModel(name=name, net=net, note=note, elapsed_s=time.perf_counter() - t0)
