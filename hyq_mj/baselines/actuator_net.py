"""A learned actuator network in the style of Hwangbo et al. 2019 (Science Robotics 4, eaau5872), for the
hydraulic leg, run inside MuJoCo in place of the hydraulics.

The network is a small MLP (scikit-learn's ``MLPRegressor``) from the history of the valve commands and the joint
states to the two cylinder forces. Its input at sample t is, for every lag l of ``NetOptions.lags`` (samples), the
commands ``u[t - l]`` (normalised), the angles ``q[t - l]`` (rad) and the velocities ``dq[t - l]`` (rad/s) of both
joints; its output is the force of each cylinder at sample t, N, positive extending: eq. 12's
``(p_A - p_T) A_1 - (p_B - p_T) A_2`` from the recording's measured chamber pressures, with the piston and ring
areas of ``CylinderParams`` per joint and the tank pressure of ``FluidParams`` (the force a torque estimate from
pressure sensors gives). The training velocities are the recording's angles differentiated by the project's
Savitzky-Golay smoother (``compare.signals.smooth``).

Inside the simulator (``simulate``) the network replaces the valve, the oil and the supply: at every 1 ms step it
predicts the force from the simulated history (the recorded commands, the simulated angles and velocities), and the
force is the cylinder motor's control (``MjData.ctrl``, a force on the cylinder's tendon, which reaches the joint
through the tendon's lever arm, as the engine applies it). The rest of the nominal model stays: the rigid bodies,
the cylinder's moving mass (tendon armature), its viscous seal friction (tendon damping) and the dry seal friction
as MuJoCo's tendon friction loss at the nominal Stribeck level of the piston speed. The force at sample t acts over
the step after it, the engine's timing: the network's target is the force the pressures of sample t give, from the
history up to and including sample t.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from typing import Callable, Sequence

import mujoco
import numpy as np

from hyq_mj.compare.signals import smooth
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.payload import PayloadMass
from hyq_mj.engine.engine import Engine
from hyq_mj.hydraulics.friction import dry_friction_level
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.recordings.base import Recording

LAGS = (0, 1, 2, 3, 5, 10, 20)  # samples (1 ms each) of history the network sees
HIDDEN = (64, 64)  # neurons per hidden layer
CHANNELS = 6  # per history sample: u_hip, u_knee, q_hip, q_knee, dq_hip, dq_knee


@dataclasses.dataclass(frozen=True)
class NetOptions:
    """How the actuator network is built and trained.

    Attributes:
      lags: the history samples the input holds, samples before the current one (0 = the current one), >= 0.
      hidden: neurons per hidden layer.
      activation: scikit-learn's activation (``"tanh"``, ``"relu"``, ``"logistic"``).
      alpha: L2 penalty.
      max_iter: training epochs at most (Adam, early stopping on a tenth of the samples).
      max_samples: the most training samples (evenly thinned beyond), to bound the training time.
      seed: the weights' and the split's seed.
    """

    lags: tuple[int, ...] = LAGS
    hidden: tuple[int, ...] = HIDDEN
    activation: str = "relu"
    alpha: float = 1e-4
    max_iter: int = 100
    max_samples: int = 20000
    seed: int = 0

    def __post_init__(self) -> None:
        lags = tuple(self.lags)
        if not lags or any(not isinstance(l, (int, np.integer)) or l < 0 for l in lags):
            raise ValueError(f"NetOptions.lags must be whole numbers of samples >= 0, got {self.lags!r}")
        if not self.hidden or any(not isinstance(h, (int, np.integer)) or h < 1 for h in self.hidden):
            raise ValueError(f"NetOptions.hidden must be neuron counts >= 1, got {self.hidden!r}")
        if self.activation not in ("tanh", "relu", "logistic"):
            raise ValueError(f"NetOptions.activation must be 'tanh', 'relu' or 'logistic', got {self.activation!r}")
        if self.max_iter < 1 or self.max_samples < 10:
            raise ValueError(f"NetOptions.max_iter must be >= 1 and max_samples >= 10, got {self.max_iter} and "
                             f"{self.max_samples}")
        object.__setattr__(self, "lags", tuple(int(l) for l in lags))
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))

    @property
    def depth(self) -> int:
        """The history samples the network needs before its first prediction: the largest lag plus one."""
        return max(self.lags) + 1


@dataclasses.dataclass(frozen=True, eq=False)
class ActuatorNet:
    """A trained actuator network: its input and output standardisation and the MLP's weights.

    Attributes:
      options: how it was built.
      mean, std: (F,) the inputs' standardisation (F = 6 x len(lags), in ``features`` order).
      force_mean, force_std: (2,) the forces' standardisation, N.
      weights, biases: the layers' weights (in, out) and biases (out,), scikit-learn's ``coefs_`` and
        ``intercepts_``.
      samples: training samples used.
      train_rmse: (2,) the training RMS force error per joint, N.
      elapsed_s: training wall time, s.
    """

    options: NetOptions
    mean: np.ndarray
    std: np.ndarray
    force_mean: np.ndarray
    force_std: np.ndarray
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    samples: int
    train_rmse: np.ndarray
    elapsed_s: float

    def predict(self, inputs: np.ndarray) -> np.ndarray:
        """(N, 2) cylinder forces, N, from inputs (N, F) in ``features`` order (the MLP's forward pass in numpy,
        the same arithmetic as ``MLPRegressor.predict``)."""
        h = (np.asarray(inputs, dtype=float) - self.mean) / self.std
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = h @ w + b
            if i < last:
                h = _activate(h, self.options.activation)
        return h * self.force_std + self.force_mean

    def force_at(self, history: np.ndarray) -> np.ndarray:
        """(K, 2) forces, N, from histories (K, depth, 6) whose last sample is the current one (``CHANNELS``)."""
        lags = np.asarray(self.options.lags)
        picked = history[:, history.shape[1] - 1 - lags, :]  # (K, len(lags), 6)
        return self.predict(picked.reshape(history.shape[0], -1))


def _activate(h: np.ndarray, name: str) -> np.ndarray:
    if name == "tanh":
        return np.tanh(h)
    if name == "relu":
        return np.maximum(h, 0.0)
    return 1.0 / (1.0 + np.exp(-h))


def cylinder_forces(recording: Recording, params: HydraulicParams | None = None) -> np.ndarray:
    """(T, 2) the cylinder forces, N, positive extending, from the recording's chamber pressures (eq. 12 with
    ``params``' piston and ring areas per joint and tank pressure; default the nominal ones)."""
    if recording.pressures is None:
        raise ValueError("the recording has no chamber pressures: the actuator network's target is the cylinder "
                         "force computed from them")
    params = params or HydraulicParams()
    p_t = params.fluid.tank_pressure
    p = recording.pressures
    return np.column_stack([(p[:, j, 0] - p_t) * c.piston_area - (p[:, j, 1] - p_t) * c.ring_area
                            for j, c in enumerate(params.cylinders)])


def history(recording: Recording) -> np.ndarray:
    """(T, 6) the recording's per-sample network channels: u (normalised, saturated to [-1, 1]), q (rad) and dq
    (rad/s, the smoothed derivative of q)."""
    return np.column_stack([np.clip(recording.u, -1.0, 1.0), recording.q, smooth(recording.q, deriv=1)])


def features(recording: Recording, lags: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """The network's inputs at every sample with a full history: ``(X, index)``, X (N, 6 x len(lags)) and the
    samples they belong to (N,)."""
    h = history(recording)
    depth = max(lags) + 1
    index = np.arange(depth - 1, len(recording))
    x = np.stack([h[index - l] for l in lags], axis=1)  # (N, len(lags), 6)
    return x.reshape(index.size, -1), index


def train(recordings: Sequence[Recording], *, options: NetOptions = NetOptions(),
          params: HydraulicParams | None = None) -> ActuatorNet:
    """Train the network on the recordings (each with chamber pressures and longer than its history).

    Args:
      recordings: training recordings (1 kHz, as the loaders and the synthesiser return them).
      options: the network and its training.
      params: the cylinder areas and tank pressure the target force is computed with (default nominal).
    """
    from sklearn.neural_network import MLPRegressor

    if isinstance(recordings, Recording):
        recordings = (recordings,)
    recordings = tuple(recordings)
    if not recordings:
        raise ValueError("train needs at least one recording")
    xs, ys = [], []
    for i, r in enumerate(recordings):
        if not isinstance(r, Recording):
            raise ValueError(f"recording {i} is a {type(r).__name__}, not a Recording")
        if r.pressures is None:
            raise ValueError(f"recording {i} has no chamber pressures: the actuator network's target is the "
                             "cylinder force computed from them")
        if len(r) < options.depth + 10:
            raise ValueError(f"recording {i} has {len(r)} samples: the network needs more than its history of "
                             f"{options.depth} samples plus 10")
        x, index = features(r, options.lags)
        xs.append(x)
        ys.append(cylinder_forces(r, params)[index])
    x, y = np.concatenate(xs), np.concatenate(ys)
    if x.shape[0] > options.max_samples:
        keep = np.unique(np.round(np.linspace(0, x.shape[0] - 1, options.max_samples)).astype(int))
        x, y = x[keep], y[keep]
    t0 = time.perf_counter()
    mean, std = x.mean(axis=0), x.std(axis=0)
    std = np.where(std > 1e-12, std, 1.0)
    fmean, fstd = y.mean(axis=0), y.std(axis=0)
    fstd = np.where(fstd > 1e-9, fstd, 1.0)
    mlp = MLPRegressor(hidden_layer_sizes=options.hidden, activation=options.activation, alpha=options.alpha,
                       max_iter=options.max_iter, early_stopping=x.shape[0] >= 200, n_iter_no_change=10,
                       random_state=options.seed, learning_rate_init=1e-3)
    import warnings

    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        mlp.fit((x - mean) / std, (y - fmean) / fstd)
    net = ActuatorNet(options=options, mean=mean, std=std, force_mean=fmean, force_std=fstd,
                      weights=tuple(np.array(w) for w in mlp.coefs_),
                      biases=tuple(np.array(b) for b in mlp.intercepts_),
                      samples=int(x.shape[0]), train_rmse=np.zeros(2), elapsed_s=0.0)
    rmse = np.sqrt(np.mean((net.predict(x) - y) ** 2, axis=0))
    return dataclasses.replace(net, train_rmse=rmse, elapsed_s=time.perf_counter() - t0)


def simulate(net: ActuatorNet, q0: np.ndarray, dq0: np.ndarray, past: np.ndarray, commands: np.ndarray, *,
             effects: Sequence[Effect] = (), params: HydraulicParams | None = None, scene: str = "fixed"
             ) -> np.ndarray:
    """Run K open-loop simulations of the leg with the network as its actuators.

    Args:
      net: the trained network.
      q0, dq0: (K, 2) start angles (rad) and velocities (rad/s).
      past: (K, depth, 6) the history before and at the start (``CHANNELS`` per sample, the last one the start's),
        e.g. ``start_history``.
      commands: (K, H, 2) the normalised valve commands of the H steps after the start.
      effects: the condition's records; only a ``PayloadMass`` (a rigid-body change) enters the network's model,
        every other effect acts on the hydraulics the network replaces and is ignored.
      params: the nominal friction and moving mass of the rigid-body side (default nominal).
      scene: the MuJoCo scene.

    Returns:
      (K, H, 2) the simulated angles after each step, rad; a row whose MuJoCo step went unstable is NaN from then.
    """
    q0, dq0 = np.atleast_2d(np.asarray(q0, float)), np.atleast_2d(np.asarray(dq0, float))
    commands = np.asarray(commands, dtype=float)
    past = np.asarray(past, dtype=float)
    k = q0.shape[0]
    depth = net.options.depth
    if q0.shape != (k, 2) or dq0.shape != (k, 2):
        raise ValueError(f"q0 and dq0 must have shape (K, 2), got {q0.shape} and {dq0.shape}")
    if commands.ndim != 3 or commands.shape[0] != k or commands.shape[2] != 2:
        raise ValueError(f"commands must have shape ({k}, H, 2), got {commands.shape}")
    if past.shape != (k, depth, CHANNELS):
        raise ValueError(f"past must have shape ({k}, {depth}, {CHANNELS}) (the network's history), got {past.shape}")
    if not (np.all(np.isfinite(commands)) and np.all(np.isfinite(past)) and np.all(np.isfinite(q0))
            and np.all(np.isfinite(dq0))):
        raise ValueError("q0, dq0, past and commands must be finite")
    buffer = past.copy()
    u = np.clip(commands, -1.0, 1.0)

    def shift(n: int, state: np.ndarray) -> None:
        buffer[:, :-1] = buffer[:, 1:]
        buffer[:, -1, :2] = u[:, n]
        buffer[:, -1, 2:] = state

    return _rollout(q0, dq0, commands.shape[1], lambda n: net.force_at(buffer), shift, effects=effects,
                    params=params, scene=scene)


def apply_forces(q0: np.ndarray, dq0: np.ndarray, forces: np.ndarray, *, effects: Sequence[Effect] = (),
                 params: HydraulicParams | None = None, scene: str = "fixed") -> np.ndarray:
    """(K, H, 2) the angles (rad) of K open-loop runs of the network's MuJoCo model under given cylinder forces
    (K, H, 2), N: ``forces[:, n]`` acts over step n, from sample s + n to s + n + 1 after the start sample s (from
    a recording, ``cylinder_forces(recording)[s + n]``). It is the path ``simulate`` drives, without the network:
    the recorded forces applied from a recorded start reproduce the recorded angles, which checks that path.
    ``q0``, ``dq0``: (K, 2) rad, rad/s; ``effects``, ``params``, ``scene`` as for ``simulate``."""
    q0, dq0 = np.atleast_2d(np.asarray(q0, float)), np.atleast_2d(np.asarray(dq0, float))
    forces = np.asarray(forces, dtype=float)
    if forces.ndim != 3 or forces.shape[0] != q0.shape[0] or forces.shape[2] != 2 or q0.shape != dq0.shape:
        raise ValueError(f"forces must have shape (K, H, 2) with q0 and dq0 (K, 2), got {forces.shape}, {q0.shape} "
                         f"and {dq0.shape}")
    if not np.all(np.isfinite(forces)):
        raise ValueError("forces must be finite")
    return _rollout(q0, dq0, forces.shape[1], lambda n: forces[:, n], lambda n, state: None, effects=effects,
                    params=params, scene=scene)


def _rollout(q0: np.ndarray, dq0: np.ndarray, steps: int, force_of: Callable[[int], np.ndarray],
             after: Callable[[int, np.ndarray], None], *, effects: Sequence[Effect], params: HydraulicParams | None,
             scene: str) -> np.ndarray:
    """K rows of the rigid-body model stepped ``steps`` times: before step n the cylinder forces are
    ``force_of(n)`` (K, 2) N; after it ``after(n, state)`` sees the rows' (K, 4) angles and velocities."""
    k = q0.shape[0]
    params = params or HydraulicParams()
    payload = tuple(e for e in effects if isinstance(e, PayloadMass))
    engine = Engine(scene, 1, params=params, effects=payload)  # the model with the nominal rows' MuJoCo fields
    base, index = engine.model, engine.index
    frictions = params.frictions
    bad_qacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
    models, datas = [], []
    for i in range(k):
        m = copy.copy(base)  # each row its own friction loss level
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        d.qpos[index.qpos] = q0[i]
        d.qvel[index.dof] = dq0[i]
        mujoco.mj_forward(m, d)
        models.append(m)
        datas.append(d)
    out = np.full((k, steps, 2), np.nan)
    alive = np.ones(k, dtype=bool)
    state = np.concatenate([q0, dq0], axis=1)
    tendon, actuator = index.tendon, index.actuator
    for n in range(steps):
        force = force_of(n)
        for i in range(k):
            if not alive[i]:
                continue
            m, d = models[i], datas[i]
            speed = d.ten_velocity[tendon]
            for j in range(2):
                f = frictions[j]
                m.tendon_frictionloss[tendon[j]] = dry_friction_level(abs(speed[j]), f.coulomb, f.static,
                                                                      f.stribeck_velocity)
            d.ctrl[actuator] = force[i]
            mujoco.mj_step(m, d)
            qn, dqn = d.qpos[index.qpos], d.qvel[index.dof]
            if d.warning[bad_qacc].number > 0 or not (np.all(np.isfinite(qn)) and np.all(np.isfinite(dqn))):
                alive[i] = False  # the row keeps its last good state in the history, NaN angles from here
                continue
            state[i, :2], state[i, 2:] = qn, dqn
            out[i, n] = qn
        after(n, state)
    return out


def start_history(recording: Recording, starts: np.ndarray, depth: int) -> np.ndarray:
    """(K, depth, 6) the recording's network channels (``history``) over the ``depth`` samples up to and including
    each start sample; every start must be at least ``depth - 1``."""
    starts = np.asarray(starts, dtype=int)
    if starts.size and (starts.min() < depth - 1 or starts.max() >= len(recording)):
        raise ValueError(f"start samples must lie in [{depth - 1}, {len(recording) - 1}] for a history of {depth} "
                         f"samples, got {starts.min()}..{starts.max()}")
    h = history(recording)
    offsets = np.arange(-depth + 1, 1)
    return h[starts[:, None] + offsets[None, :]]
