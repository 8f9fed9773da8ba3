"""Synthetic recordings of the leg for the blind benchmark and the tests: lab excitations under a position loop,
simulated at a finer step than the model (0.1 ms, two hydraulic substeps), with hidden effects and real sensors."""

from __future__ import annotations

import dataclasses

import numpy as np

from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.sensors import SensorNoise
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rollout import InitialState, closed_loop, sensed
from hyq_mj.experiments.gait import CycloidGait
from hyq_mj.leg.scenes import CONTROL_TIMESTEP
from hyq_mj.recordings.base import Metadata, Recording

EXCITATIONS = ("hold", "walk", "chirp", "steps")
POLARITY = np.array([1.0, -1.0])  # sign of dq/du (hip, knee): Simulator.polarity
GAIN = np.array([2.0, 2.0])  # normalised command per rad of error
HOME = np.radians([-30.0, 60.0])  # rad: a pose in both joints' ranges, the middle of the lab excitations
CONTROLLERS = ("p", "paper")
"""The lab loops: ``"paper"``, the paper's PID 2 (Table 2 with §5's scale factors, ``control.paper``) through the
inverse dead band of the nominal overlaps (§5, ``control.deadband``), the blind benchmark's loop, on which the
diagnosis' thresholds are calibrated; and ``"p"``, a P loop of ``GAIN`` on the command (the benchmark's loop before:
behind the valve's 25 % overlap it leaves the valve closed on holds and through most of every motion)."""


@dataclasses.dataclass(frozen=True)
class Synthesis:
    """How a synthetic recording is made.

    Attributes:
      excitation: one of ``EXCITATIONS``, or ``"mix"`` (hold, steps, chirp and walk in turn).
      duration: s.
      effects: the hidden physics (any records, also ones the library's candidates lack).
      dead_time: a valve dead time, s (the commands reach the valve this much later). Seen from the recorded
        commands and readings it is the same as a sensor delay (both delay the response to the commands).
      hysteresis: the width of a play (backlash) between the command and the valve's spool, in normalised command
        units (a proportional valve's hysteresis, 0.03-0.1 of full scale on a worn one): physics outside the
        library.
      pressure_std: pressure-sensor noise std, Pa.
      counts: encoder counts per revolution (0: no quantisation).
      seed: the noise seed and the excitation's phase.
      fine: simulate at 0.1 ms with two hydraulic substeps (else at the model's 1 ms).
      pressures: record the chamber and supply pressures (else angles only).
      controller: the lab loop, one of ``CONTROLLERS``.
    """

    excitation: str = "mix"
    duration: float = 4.0
    effects: tuple[Effect, ...] = ()
    dead_time: float = 0.0
    hysteresis: float = 0.0
    pressure_std: float = 2e4
    counts: float = 80000.0
    seed: int = 0
    fine: bool = True
    pressures: bool = True
    controller: str = "paper"


def reference(excitation: str, t: np.ndarray, *, seed: int = 0) -> np.ndarray:
    """(T, 2) joint references, rad, for the lab excitation ``excitation`` at times ``t`` (T,) s."""
    rng = np.random.default_rng(seed)
    n = t.size
    if excitation == "hold":
        return np.tile(HOME + rng.uniform(-0.1, 0.1, 2), (n, 1))
    if excitation == "walk":
        return CycloidGait().joint_angles(t + rng.uniform(0.0, 2.0))
    if excitation == "chirp":
        f0, f1 = 0.2, 3.0
        span = max(float(t[-1] - t[0]), 1e-3)
        phase = 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / span * t ** 2)
        amp = np.array([0.15, 0.2])
        return HOME + amp * np.column_stack([np.sin(phase), np.sin(phase + 1.0)])
    if excitation == "steps":
        count = max(2, int(np.ceil(t[-1] / 0.5)) + 1)
        levels = HOME + rng.uniform(-0.25, 0.25, (count, 2))
        return levels[np.minimum((t / 0.5).astype(int), len(levels) - 1)]
    if excitation == "mix":
        out = np.empty((n, 2))
        parts = np.array_split(np.arange(n), 4)
        for part, kind in zip(parts, ("hold", "steps", "chirp", "walk")):
            if part.size == 0:
                continue
            local = t[part] - t[part[0]]
            out[part] = reference(kind, local, seed=seed + 1)
        return _smoothed(out)
    raise ValueError(f"excitation must be one of {', '.join(EXCITATIONS + ('mix',))}, got {excitation!r}")


def _smoothed(ref: np.ndarray, width: int = 60) -> np.ndarray:
    """A moving average (``width`` samples) that rounds the joins of the excitation's parts."""
    kernel = np.ones(width) / width
    pad = np.concatenate([np.repeat(ref[:1], width, 0), ref, np.repeat(ref[-1:], width, 0)])
    out = np.column_stack([np.convolve(pad[:, j], kernel, mode="same") for j in range(2)])
    return out[width:-width]


def synthesise(spec: Synthesis, *, ref: np.ndarray | None = None) -> Recording:
    """The recording ``spec`` describes (a ``Recording`` with time, commands, angles, references and, unless
    ``spec.pressures`` is False, the chamber and supply pressures); with ``ref`` (T, 2) rad, that reference instead
    of ``spec``'s excitation and duration."""
    if spec.controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {spec.controller!r}")
    if ref is not None:
        ref = np.asarray(ref, dtype=float)
        if ref.ndim != 2 or ref.shape[1] != 2 or ref.shape[0] < 1 or not np.all(np.isfinite(ref)):
            raise ValueError(f"ref must be a finite (T, 2) array of joint angles in rad, got shape {ref.shape}")
    n = int(round(spec.duration / CONTROL_TIMESTEP)) if ref is None else ref.shape[0]
    t = np.arange(1, n + 1) * CONTROL_TIMESTEP
    ref = reference(spec.excitation, t, seed=spec.seed) if ref is None else ref
    delay = int(round(spec.dead_time / CONTROL_TIMESTEP))
    kwargs = dict(timestep=1e-4, hydraulic_substeps=2) if spec.fine else {}
    noise = SensorNoise(pressure_std=spec.pressure_std, counts=spec.counts, seed=spec.seed)
    engine = Engine("fixed", 1, effects=tuple(spec.effects) + (noise,), **kwargs)
    issued = np.zeros((n, 2))  # what the controller commanded (the recording's u)
    played = np.zeros(2)  # the output of the valve's play
    half = 0.5 * spec.hysteresis
    loop = _loop(spec.controller)

    def policy(k: int, measured) -> np.ndarray:
        u = loop(ref[k] - measured.q[0, -1])
        issued[k] = u
        reach = issued[k - delay] if k >= delay else np.zeros(2)
        played[:] = np.clip(played, reach - half, reach + half)
        return played.copy()

    traj = closed_loop(policy, n, engine=engine, initial=InitialState(q=ref[0]), history=2)
    seen = sensed(traj, engine)
    return Recording(
        time=t, u=issued, q=seen.q[0],
        pressures=np.maximum(seen.pressures[0], 0.0) if spec.pressures else None,  # a sensor reads no less than 0
        supply_pressure=np.maximum(seen.supply_pressure[0], 0.0) if spec.pressures else None,
        reference=ref,
        metadata=Metadata(scene="fixed", controller="p" if spec.controller == "p" else "pid+deadband",
                          sensors=("synthetic",)))


def _loop(controller: str):
    """The lab loop ``controller``: a function of the measured error (2,) rad to the valve commands (2,)."""
    if controller == "p":
        return lambda error: np.clip(POLARITY * GAIN * error, -1.0, 1.0)
    from hyq_mj.control.deadband import InverseDeadband
    from hyq_mj.control.paper import CLASSIC, scaled_table
    from hyq_mj.control.pid import DigitalPID
    from hyq_mj.hydraulics.valve import ValveParams

    pid = DigitalPID(scaled_table()[CLASSIC], CONTROL_TIMESTEP, limit=1.0)
    compensate = InverseDeadband(ValveParams())
    return lambda error: compensate(POLARITY * pid(error))


ANGLE_STD = 2 * np.pi / Synthesis.counts / np.sqrt(12.0)  # rad: the default encoder's quantisation noise std


def detectability(spec: Synthesis) -> float:
    """How far the hidden physics of ``spec`` moves the recording, in noise units: the mean over samples and
    channels (angles, chamber and supply pressures) of ((with - without) / noise std)², where ``with`` and
    ``without`` are noise-free recordings at the model's step with and without the hidden effects, the valve's
    play and its dead time (the LuGre bristles, a part of every case, stay in both). Below about 1 the effect moves
    the signals less than the sensors' own noise: no method can be asked to find it."""
    from hyq_mj.engine.effects.friction import LuGre

    quiet = dataclasses.replace(spec, fine=False, pressure_std=0.0, counts=0.0, pressures=True)
    bare = dataclasses.replace(quiet, effects=tuple(e for e in spec.effects if isinstance(e, LuGre)),
                               hysteresis=0.0, dead_time=0.0)
    a, b = synthesise(quiet), synthesise(bare)
    sigma = np.array([ANGLE_STD, ANGLE_STD] + [spec.pressure_std] * 5)

    def channels(r: Recording) -> np.ndarray:
        return np.column_stack([r.q, r.pressures.reshape(len(r.q), 4), r.supply_pressure])

    return float(np.mean(((channels(a) - channels(b)) / sigma) ** 2))


def write_csv(recording: Recording, path) -> None:
    """``recording`` as the canonical CSV (``python -m hyq_mj.run``'s columns; pressures where recorded)."""
    cols = {"time_s": recording.time}
    if recording.reference is not None:
        cols.update(ref_hip_rad=recording.reference[:, 0], ref_knee_rad=recording.reference[:, 1])
    cols.update(q_hip_rad=recording.q[:, 0], q_knee_rad=recording.q[:, 1], u_hip=recording.u[:, 0],
                u_knee=recording.u[:, 1])
    if recording.pressures is not None:
        for j, joint in enumerate(("hip", "knee")):
            for c, chamber in enumerate("AB"):
                cols[f"p_{joint}_{chamber}_Pa"] = recording.pressures[:, j, c]
    if recording.supply_pressure is not None:
        cols["p_supply_Pa"] = recording.supply_pressure
    table = np.column_stack(list(cols.values()))
    np.savetxt(path, table, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
