"""Recordings made by the simulator, with sensor noise and, where asked, an effect hidden in them: the cases the
comparison is tested, tuned and benchmarked on.

``simulated(...)`` runs the engine in closed loop under one of two excitations and returns a ``Recording`` as the
sensors report it (encoder quantisation, white pressure-sensor noise, and any sensor effect such as a delay):

- ``"pulses"``: both valves centred most of the time (so the recording has the quiet stretches the noise floor is
  estimated from), with trapezoidal command pulses just past each direction's overlap, each toward a random target
  angle;
- ``"pid"``: the paper's classic PID (Table 2's PID 2 with the scale factors, overlap compensation) tracking sines
  about PID 2's operating point (Fig. 8's), the recording's references and controller named in its metadata.

Hidden effects are engine effect records (``hyq_mj.engine.effects``); an external load is a force at the foot for
a stretch of time (``Load``, through MuJoCo's ``xfrc_applied``).
"""

from __future__ import annotations

import dataclasses
import pathlib
import types
from typing import Callable, Sequence

import numpy as np

from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.control.position import PositionController
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.sensors import SensorNoise
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rest import lever_arms
from hyq_mj.engine.rollout import InitialState, closed_loop, sensed
from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.hydraulics.valve import ValveParams
from hyq_mj.recordings.base import Metadata, Recording

POSTURE = np.radians([-30.0, 60.0])  # rad: where the pulse recordings start
TARGETS = (np.radians([-50.0, 40.0]), np.radians([10.0, 110.0]))  # rad: the pulses' targets lie in this box
SINE_CENTRE = np.radians([-26.0, 64.0])  # rad: PID 2's operating point (64°/64° in the paper's convention)
SINE_AMPLITUDE = np.radians(10.0)  # rad
SINE_FREQUENCY = 0.5  # Hz
PRESSURE_NOISE = 2.0e4  # Pa: the pressure sensors' white noise std
COUNTS = 80_000  # encoder counts per revolution
CSV_COLUMNS = ("time_s", "ref_hip_rad", "ref_knee_rad", "q_hip_rad", "q_knee_rad", "u_hip", "u_knee", "p_hip_A_Pa",
               "p_hip_B_Pa", "p_knee_A_Pa", "p_knee_B_Pa", "p_supply_Pa")


@dataclasses.dataclass(frozen=True)
class Load:
    """An external force on the foot over a stretch of time.

    Attributes:
      start, end: s.
      force: (3,) N in the world frame (x forward, z up), applied at the foot body's centre of mass.
    """

    start: float
    end: float
    force: tuple[float, float, float]


def _pulse_policy(rng: np.random.Generator, polarity: np.ndarray, valves: tuple[ValveParams, ValveParams],
                  *, margin: tuple[float, float] = (0.01, 0.04)) -> Callable[[int, Trajectory], np.ndarray]:
    """Holds with both valves centred, and trapezoidal pulses (30 ms up, 20-90 ms flat, 60 ms down) just past the
    overlap of the direction that moves each joint toward a random target."""
    plan: list[tuple[int, np.ndarray] | None] = [None, None]
    after = [int(rng.integers(100, 300)), int(rng.integers(150, 350))]

    def policy(k: int, measured: Trajectory) -> np.ndarray:
        q = measured.q[0, -1]
        u = np.zeros(2)
        for j in range(2):
            if plan[j] is None and k >= after[j]:
                target = rng.uniform(TARGETS[0][j], TARGETS[1][j])
                direction = np.sign(target - q[j]) * polarity[j] or 1.0
                overlap = valves[j].overlaps[0 if direction > 0 else 1]
                amplitude = direction * (overlap + rng.uniform(*margin))
                profile = np.concatenate([np.linspace(0, 1, 30), np.ones(int(rng.integers(20, 90))),
                                          np.linspace(1, 0, 60)])
                plan[j] = (k, amplitude * profile)
            current = plan[j]
            if current is not None:
                if k - current[0] < current[1].size:
                    u[j] = current[1][k - current[0]]
                else:
                    plan[j] = None
                    after[j] = k + int(rng.integers(150, 400))
        return u

    return policy


def sine_reference(t: np.ndarray) -> np.ndarray:
    """(..., 2) the references of the ``"pid"`` excitation at times ``t`` s: ±10° sines at 0.5 Hz about PID 2's
    operating point, the knee in antiphase, rad."""
    s = SINE_AMPLITUDE * np.sin(2 * np.pi * SINE_FREQUENCY * np.asarray(t, dtype=float))[..., None]
    return SINE_CENTRE + s * np.array([1.0, -1.0])


def pid_gains_volts() -> dict[str, list[float]]:
    """The classic PID's gains as the recording's metadata holds them: V/rad, V/(rad·s), V·s/rad (Table 2's PID 2
    times the scale factors)."""
    gains = scaled_table()[CLASSIC]
    return {name: [float(10.0 * g) for g in getattr(gains, name)] for name in ("kp", "ki", "kd")}


def polarity_of(engine: Engine) -> np.ndarray:
    """(2,) the sign of dq/du of each joint (the sign of its lever arm), from a one-row engine after a reset."""
    return np.sign(lever_arms(engine.model, engine.data, engine.index))


def simulated(
    *,
    excitation: str = "pulses",
    duration: float = 4.0,
    seed: int = 0,
    effects: Sequence[Effect] = (),
    load: Load | None = None,
    pressure_std: float = PRESSURE_NOISE,
    counts: int = COUNTS,
    scene: str = "fixed",
) -> Recording:
    """A recording made by the simulator (see the module's docstring).

    Args:
      excitation: ``"pulses"`` or ``"pid"``.
      duration: s.
      seed: the pulses' draws and the sensor noise.
      effects: effects hidden in the simulation (sensor effects act on what is recorded).
      load: an external force on the foot for a stretch, or None.
      pressure_std: the pressure sensors' noise std, Pa (0: none).
      counts: encoder counts per revolution (0: angles not quantised).
      scene: ``"fixed"`` or ``"slider"``.
    """
    if excitation not in ("pulses", "pid"):
        raise ValueError(f"excitation must be 'pulses' or 'pid', got {excitation!r}")
    n = int(round(duration * 1000))
    noise = SensorNoise(pressure_std=pressure_std, counts=counts, seed=seed + 1)
    engine = Engine(scene, 1, effects=(*effects, noise))
    valves = engine.rows[0].params.valves
    rng = np.random.default_rng(seed)
    start = POSTURE if excitation == "pulses" else sine_reference(0.0)
    InitialState(q=start).apply(engine)
    polarity = polarity_of(engine)
    time = (np.arange(n) + 1) * 1e-3
    if excitation == "pulses":
        inner = _pulse_policy(rng, polarity, valves)
        reference = None
    else:
        view = types.SimpleNamespace(params=engine.rows[0].params, polarity=polarity)
        controller = PositionController(view, scaled_table()[CLASSIC])  # type: ignore[arg-type]
        reference = sine_reference(time)
        controller.reset(sine_reference(0.0))
        seen = sine_reference(time - 1e-3)  # as python -m hyq_mj.run: step k tracks the reference at its start

        def inner(k: int, measured: Trajectory) -> np.ndarray:
            return controller(seen[k], measured.q[0, -1])

    foot = engine.index.foot_body

    def policy(k: int, measured: Trajectory) -> np.ndarray:
        if load is not None:
            t = k * 1e-3
            engine.data.xfrc_applied[foot, :3] = load.force if load.start <= t < load.end else 0.0
        return inner(k, measured)

    truth = closed_loop(policy, n, engine=engine, reset=False)
    measured = sensed(truth, engine)
    metadata = Metadata(
        source=f"simulated ({excitation}, seed {seed})", scene=scene,
        controller="pid" if excitation == "pid" else None,
        gains=pid_gains_volts() if excitation == "pid" else None,
        sensors=(f"pressure noise {pressure_std:g} Pa", f"encoder {counts} counts/rev"),
        notes=tuple(f"hidden effect: {e.NAME} {e.as_dict()['parameters']}" for e in effects)
        + ((f"external load {load.force} N from {load.start:g} to {load.end:g} s",) if load else ()))
    return Recording(time=time, u=truth.command[0], q=measured.q[0],
                     pressures=np.maximum(measured.pressures[0], 0.0),
                     supply_pressure=np.maximum(measured.supply_pressure[0], 0.0), reference=reference,
                     metadata=metadata)


def with_sensor_noise(recording: Recording, *, pressure_std: float = PRESSURE_NOISE, counts: int = COUNTS,
                      seed: int = 1) -> Recording:
    """``recording`` (noise-free, e.g. a CSV ``python -m hyq_mj.run`` wrote) as the leg's sensors would report it:
    angles quantised to ``counts`` per revolution, white noise of ``pressure_std`` Pa on every pressure."""
    rng = np.random.default_rng(seed)
    step = 2.0 * np.pi / counts
    noisy = {"q": np.round(recording.q / step) * step}
    if recording.pressures is not None:
        noisy["pressures"] = np.maximum(recording.pressures + rng.normal(0.0, pressure_std, recording.pressures.shape),
                                        0.0)
    if recording.supply_pressure is not None:
        noisy["supply_pressure"] = np.maximum(
            recording.supply_pressure + rng.normal(0.0, pressure_std, recording.supply_pressure.shape), 0.0)
    notes = (*recording.metadata.notes, f"sensor noise added: {counts} counts/rev, {pressure_std:g} Pa")
    return dataclasses.replace(recording, **noisy, metadata=dataclasses.replace(recording.metadata, notes=notes))


def write_csv(recording: Recording, path: str | pathlib.Path) -> pathlib.Path:
    """Write ``recording`` in the layout ``python -m hyq_mj.run`` writes (references as NaN-free zeros where the
    recording has none are left out with their columns). Returns the path."""
    path = pathlib.Path(path)
    cols = {"time_s": recording.time}
    if recording.reference is not None:
        cols["ref_hip_rad"], cols["ref_knee_rad"] = recording.reference.T
    cols["q_hip_rad"], cols["q_knee_rad"] = recording.q.T
    cols["u_hip"], cols["u_knee"] = recording.u.T
    if recording.pressures is not None:
        flat = recording.pressures.reshape(-1, 4)
        for i, name in enumerate(("p_hip_A_Pa", "p_hip_B_Pa", "p_knee_A_Pa", "p_knee_B_Pa")):
            cols[name] = flat[:, i]
    if recording.supply_pressure is not None:
        cols["p_supply_Pa"] = recording.supply_pressure
    names = [c for c in CSV_COLUMNS if c in cols]
    np.savetxt(path, np.column_stack([cols[c] for c in names]), delimiter=",", header=",".join(names),
               comments="", fmt=["%.3f"] + ["%.12g"] * (len(names) - 1))
    return path
