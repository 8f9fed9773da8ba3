"""Start states of the replay windows: from the raw samples, from a smoother, or fitted to each window's head.

A hydraulic joint integrates flow, so where a window starts matters for the whole window. The samples at the start
are noisy (pressure-sensor noise, quantised angles, a differentiated velocity), and a restart from them leaves even
a perfect model far above the noise floor. Three estimates:

- ``"raw"``: the angles and pressures of the start sample, the velocity from the smoothing differentiator;
- ``"smooth"``: all of them from the Savitzky-Golay smoother centred on the start (``signals.smooth``);
- ``"fit"`` (``fit``): multiple shooting's free initial states. The angles, velocities and chamber pressures of
  every window (and its supply pressure if asked) are fitted by Levenberg-Marquardt to the start sample and the
  ``head`` samples after it, weighted by the noise floor (``Observations.weight``), from the smoother's guess. The
  finite-difference Jacobian's columns are extra rows of the same engine batch as the residual, so one iteration
  is one batched rollout over the heads for all windows; a Broyden update replaces some of them, and windows whose
  fit stays poor get more iterations in a batch of their own.

On simulated recordings with encoder quantisation and 20 kPa of pressure noise, a perfect model restarted from
``"raw"`` or ``"smooth"`` states leaves the angles 5-30x above their noise floor over 0.25 s windows; ``"fit"``
leaves them within 1.2x (numbers in the README). The spools come from the command history in all three
(``signals.spool_history``).
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np

from hyq_mj.compare.channels import Observations
from hyq_mj.compare.signals import smooth
from hyq_mj.compare.simulate import STATE, clip_states, simulate
from hyq_mj.compare.windows import Windows
from hyq_mj.engine.effects.sensors import encoder_offset
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.trajectory import Trajectory

METHODS = ("raw", "smooth", "fit")
STEPS = np.array([1e-5, 1e-5, 2e-3, 2e-3, 1e4, 1e4, 1e4, 1e4, 1e4])
"""Finite-difference steps of the start-state columns (rad, rad/s, Pa): a fraction of the noise floor."""
PRIOR_PRESSURE = 1e6  # Pa: the spread of an unmeasured chamber pressure's guess from the command history


@dataclasses.dataclass(frozen=True)
class StartStates:
    """The start state of every window.

    Attributes:
      method: ``"raw"``, ``"smooth"`` or ``"fit"``.
      x: (K, 9) states in ``simulate.STATE`` order: angles rad, velocities rad/s, pressures Pa absolute.
      spool, spool_velocity: (K, 2) normalised and 1/s, from the command history.
      free: the columns that were fitted (empty unless ``"fit"``).
      iterations: Levenberg-Marquardt iterations run.
      cost: (K,) the mean squared noise-weighted residual over each window's head at the final states (1 is the
        noise floor), or None.
    """

    method: str
    x: np.ndarray
    spool: np.ndarray
    spool_velocity: np.ndarray
    free: tuple[str, ...] = ()
    iterations: int = 0
    cost: np.ndarray | None = None


def initial_guess(obs: Observations, windows: Windows, *, method: str, pressures: np.ndarray,
                  supply: np.ndarray) -> np.ndarray:
    """(K, 9) start states from the samples (``"raw"``) or from the smoother (``"smooth"``, ``"fit"``).

    ``pressures`` (T, 2, 2) and ``supply`` (T,) Pa are the measured ones or the model's guesses where unmeasured.
    """
    s = windows.starts
    q = obs.recording.q
    x = np.empty((len(windows), 9))
    x[:, 2:4] = smooth(q, deriv=1)[s]
    if method == "raw":
        x[:, 0:2] = q[s]
        x[:, 4:8] = pressures[s].reshape(-1, 4)
        x[:, 8] = supply[s]
    else:
        x[:, 0:2] = smooth(q)[s]
        x[:, 4:8] = (smooth(pressures.reshape(-1, 4)) if obs.has_pressures else pressures.reshape(-1, 4))[s]
        x[:, 8] = smooth(supply)[s] if obs.has_supply else supply[s]
    return x


def _head_residuals(obs: Observations, windows: Windows, x: np.ndarray, predicted: np.ndarray,
                    prior: np.ndarray | None, ids: np.ndarray | None = None, offset: np.ndarray | None = None
                    ) -> np.ndarray:
    """(R, M) noise-weighted residuals over the heads: the start sample (the state itself, as the encoders read it)
    and the head samples (the prediction), every observed channel, each sample with its weight
    (``Observations.weight``); plus the pressure priors where the pressures are unmeasured.

    ``x`` (R, 9) and ``predicted`` (R, head, C) belong to windows ``ids`` (R,) (default: every window in order);
    ``offset`` (K, 2) is each window's model's encoder offset, rad (its readings are the state's angles plus it).
    """
    k = np.arange(x.shape[0]) if ids is None else np.asarray(ids)
    idx = windows.starts[k][:, None] + np.arange(predicted.shape[1] + 1)[None, :]
    inside = idx < windows.total
    at = np.minimum(idx, windows.total - 1)
    start = obs.from_state(x)
    if offset is not None:
        start[:, 0:2] += offset[k]
    e = np.concatenate([start[:, None, :], predicted], axis=1) - obs.values[at]
    r = (e / obs.sigma * obs.weight[at] * inside[..., None]).reshape(x.shape[0], -1)
    if prior is not None:
        r = np.concatenate([r, (x[:, 4:8] - prior[k]) / PRIOR_PRESSURE], axis=1)
    return r


SCHEDULE = ("J", "B", "B")
"""The default fit: one Levenberg-Marquardt iteration with a finite-difference Jacobian, then two with Broyden
updates (see ``fit``). On eight held-out simulated recordings it left the angles at 1.04x their noise floor on
average (at most 1.19x), as two finite-difference iterations and a Broyden one did, at 60 % of the cost; one
finite-difference and one Broyden iteration left them at 1.07x (at most 1.27x)."""


REFINE_ABOVE = 1.3  # a window whose head cost stays above this after the schedule gets more "J" iterations
REFINE = 3  # at most this many, in a batch of those windows alone


@dataclasses.dataclass
class _Problem:
    """The fit's working state, per window: the best states so far, their residuals, Jacobian and damping."""

    x: np.ndarray  # (K, 9) best states
    cost: np.ndarray  # (K,)
    r: np.ndarray | None = None  # (K, M)
    jac: np.ndarray | None = None  # (K, M, P) in units of the steps
    lam: np.ndarray | None = None  # (K,)
    delta: np.ndarray | None = None  # (K, P) the last proposed steps, in units of the steps

    def take(self, ids: np.ndarray, trial: np.ndarray, r: np.ndarray, jac: np.ndarray | None) -> np.ndarray:
        """Windows ``ids`` keep their ``trial`` states (len(ids), 9) where they lower the cost, with the Jacobian
        ``jac`` there (or a Broyden update of the old one where ``jac`` is None); returns which improved."""
        cost = np.mean(r * r, axis=1)
        if self.r is None:
            k, m = self.x.shape[0], r.shape[1]
            self.r, self.jac = np.zeros((k, m)), np.zeros((k, m, jac.shape[2]))
            self.lam = np.full(k, 1e-3)
        if jac is None:
            self.jac[ids] = _broyden(self.jac[ids], self.r[ids], r, self.delta[ids])
        better = cost < self.cost[ids]
        if jac is not None:
            self.jac[ids[better]] = jac[better]
        self.x[ids[better]] = trial[better]
        self.r[ids[better]] = r[better]
        self.cost[ids[better]] = cost[better]
        self.lam[ids] = np.where(better, self.lam[ids] / 3.0, self.lam[ids] * 4.0)
        return better

    def propose(self, ids: np.ndarray, free: list[int], steps: np.ndarray, held: np.ndarray) -> np.ndarray:
        """The next trial states (len(ids), 9) of windows ``ids``."""
        if self.delta is None:
            self.delta = np.zeros((self.x.shape[0], len(free)))
        self.delta[ids] = _steps(self.jac[ids] * ~held[ids][:, None, :], self.r[ids], self.lam[ids])
        trial = self.x[ids].copy()
        trial[:, free] += self.delta[ids] * steps
        return trial


def fit(obs: Observations, windows: Windows, x0: np.ndarray, spool: np.ndarray, spool_velocity: np.ndarray,
        make_engine: Callable[[np.ndarray], Engine], *, schedule: Sequence[str] = SCHEDULE,
        prior: np.ndarray | None = None, fit_supply: bool = False, fixed: np.ndarray | None = None,
        progress: Callable[[int], None] | None = None) -> tuple[StartStates, Trajectory]:
    """Levenberg-Marquardt over the free start states of every window at once, and the prediction of every window
    from the states found.

    Each entry of ``schedule`` is one batched rollout over the heads: ``"J"`` evaluates the trial states and their
    finite-difference Jacobian (one extra row per free state, all windows in one batch), ``"B"`` the trial states
    alone, updating the Jacobian by Broyden's rank-one secant formula (a tenth of the rows). A window keeps a trial
    only if it lowers the window's cost (then its damping falls, else it rises). Windows whose head cost is still
    above ``REFINE_ABOVE`` get up to ``REFINE`` more ``"J"`` iterations in a batch of their own. The last trial is
    evaluated by the prediction run itself (over head and window); a window it made worse is predicted again from
    its best states.

    Args:
      obs: the observed channels and their noise floor.
      windows: the windows; the fit uses each one's start sample and head.
      x0: (K, 9) initial guesses.
      spool, spool_velocity: (K, 2) spools at the starts.
      make_engine: builds an engine whose rows replay the windows ``ids`` (R,) it is given, in order (the model
        replayed: one for all, or each window's own, so that one fit estimates the states of many models at once).
      schedule: the iterations, ``"J"`` or ``"B"`` each (the first must be ``"J"``).
      prior: (K, 4) load-balance guesses of unmeasured chamber pressures (a weak prior), or None.
      fit_supply: fit the supply pressure too where it is measured (else it starts at its smoothed measurement:
        measured, fitting it changed no channel's NRMSE by more than 0.01 of the floor, and costs a row per window).
      fixed: (K, 9) bool, the columns held at ``x0`` per window (a joint stuck through the head: its angle and
        velocity), or None.
      progress: called with 1 after each batched rollout.

    Returns:
      the ``StartStates`` and the predicted windows, a ``Trajectory`` (K, head + length, ...).
    """
    if not schedule or schedule[0] != "J" or set(schedule) - {"J", "B"}:
        raise ValueError(f"schedule must start with 'J' and hold only 'J' and 'B', got {schedule!r}")
    free = [i for i, name in enumerate(STATE) if name != "p_supply" or (obs.has_supply and fit_supply)]
    nk, nf = len(windows), len(free)
    steps = STEPS[free]
    held = np.zeros((nk, nf), dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool)[:, free]
    every = np.arange(nk)
    small = make_engine(every)
    # the start sample is read through the model's encoders: under an offset the true angle is the reading less it
    # (held to the reading itself, a 0.036 rad offset on a hold made the true offset's held-out residual 17 times
    # the nominal model's, where it should be the same); (K, 2), each window's model's own
    offset = np.stack([encoder_offset(row.sensors) for row in small.rows])
    commands = windows.commands(obs.recording.u)
    head = commands[:, : windows.head]
    problem = _Problem(x=clip_states(small, x0), cost=np.full(nk, np.inf))

    def jacobian_step(ids: np.ndarray, trial: np.ndarray, engine: Engine) -> None:
        n = len(ids)
        rows = np.tile(trial, (nf + 1, 1))
        for m, col in enumerate(free):
            rows[(m + 1) * n : (m + 2) * n, col] += steps[m]
        tile = np.tile(ids, nf + 1)
        traj = simulate(engine, rows, spool[tile], spool_velocity[tile], head[tile])
        res = _head_residuals(obs, windows, rows, obs.from_trajectory(traj), prior, tile, offset)
        base = res[:n]
        problem.take(ids, trial, base, np.stack([res[(m + 1) * n : (m + 2) * n] - base for m in range(nf)], axis=2))
        if progress is not None:
            progress(1)

    big = make_engine(np.tile(every, nf + 1)) if "J" in schedule else None
    trial = problem.x.copy()
    for kind in schedule:
        if kind == "J":
            jacobian_step(every, trial, big)
        else:
            traj = simulate(small, trial, spool, spool_velocity, head)
            problem.take(every, trial, _head_residuals(obs, windows, trial, obs.from_trajectory(traj), prior,
                                                      offset=offset), None)
            if progress is not None:
                progress(1)
        trial = clip_states(small, problem.propose(every, free, steps, held))
    bad = np.flatnonzero(problem.cost > REFINE_ABOVE)
    if bad.size:
        engine = make_engine(np.tile(bad, nf + 1))
        for _ in range(REFINE):
            jacobian_step(bad, clip_states(small, problem.propose(bad, free, steps, held)), engine)
        trial[bad] = clip_states(small, problem.propose(bad, free, steps, held))
    # the prediction run evaluates the last trial; windows it made worse are predicted from their best states
    traj = simulate(small, trial, spool, spool_velocity, commands)
    r = _head_residuals(obs, windows, trial, obs.from_trajectory(traj)[:, : windows.head], prior, offset=offset)
    worse = ~problem.take(every, trial, r, None)
    if progress is not None:
        progress(1)
    if worse.any():
        again = simulate(make_engine(np.flatnonzero(worse)), problem.x[worse], spool[worse], spool_velocity[worse],
                         commands[worse])
        traj = replace_rows(traj, worse, again)
    states = StartStates(method="fit", x=problem.x, spool=spool, spool_velocity=spool_velocity,
                         free=tuple(STATE[i] for i in free), iterations=len(schedule), cost=problem.cost)
    return states, traj


def replace_rows(traj: Trajectory, rows: np.ndarray, new: Trajectory) -> Trajectory:
    """``traj`` with the rows where ``rows`` (bool) is set replaced by ``new``'s, in order."""
    fields = {}
    for f in dataclasses.fields(Trajectory):
        value = np.array(getattr(traj, f.name))
        value[rows] = getattr(new, f.name)
        fields[f.name] = value
    return Trajectory(**fields)


def _broyden(jac: np.ndarray, r0: np.ndarray, r1: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Broyden's rank-one update of Jacobians (K, M, P) from the steps ``delta`` (K, P) that changed the residuals
    from ``r0`` to ``r1`` (K, M)."""
    dd = np.einsum("kp,kp->k", delta, delta)
    miss = r1 - r0 - np.einsum("kmp,kp->km", jac, delta)
    ok = dd > 0
    out = jac.copy()
    out[ok] += miss[ok][:, :, None] * delta[ok][:, None, :] / dd[ok][:, None, None]
    return out


def _steps(jac: np.ndarray, r: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """(K, P) Levenberg-Marquardt steps of K independent problems: Jacobians (K, M, P) and residuals (K, M), damping
    (K,) on Marquardt's diagonal scaling; a column of zeros (a held state) gets no step. No BLAS call per
    window: small matrix products are slow through a threaded BLAS on a busy machine.
    """
    a = np.einsum("kmi,kmj->kij", jac, jac)
    g = np.einsum("kmi,km->ki", jac, r)
    d = np.einsum("kii->ki", a)
    scale = np.maximum(d.max(axis=1), 1.0)
    n = a.shape[1]
    eye = np.eye(n)
    m = a + (lam[:, None] * d + 1e-12 * scale[:, None] + (d == 0))[:, :, None] * eye
    try:
        return -np.linalg.solve(m, g[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.zeros_like(g)
        for k in range(a.shape[0]):
            try:
                out[k] = -np.linalg.solve(m[k], g[k])
            except np.linalg.LinAlgError:
                pass
        return out
