"""Fitting one candidate (or a set of them) on the training windows of a replay.

The replay's windows are re-started from their estimated start states and predicted with the candidate's
parameters; the residual vector runs over the training windows' evaluated samples and every observed channel,
each divided by the channel's noise floor. Each window is given its own error variance (a window in which the
model's error grows large, at a joint limit or in a stick-slip episode, would otherwise outweigh all the others):
the cost is ``L = sum_w n_w log(1 + S_w / n_w)`` over the windows' sums of squares ``S_w`` of ``n_w`` scalars
(``window_cost``), the profile likelihood with one unknown variance per window above the noise floor; it is a sum
of squares of K per-window residuals ``sqrt(L_w)``, whose Jacobian follows from the samples' by the chain rule.
``scipy.optimize.least_squares`` (trust-region reflective, inside the
parameters' bounds, scaled by their typical magnitudes) minimises it. Its Jacobian is a forward finite difference
whose P columns are extra rows of the same engine batch as the residual: one batched rollout of (P + 1) x K rows
per evaluation. Every trial is judged from start states profiled out to first order (``Windowset.judged``,
``diagnose.profile``): from start states fitted under the nominal model, a true parameter can look worse than the
nominal one. Each parameter's std is the larger of two: the Gauss-Newton covariance ``s² (JᵀJ)⁻¹``, with ``s²``
the residual variance and the sample count cut to the effective number of independent samples (the residuals of a
hydraulic window are correlated in time: the lag-one autocorrelation ρ gives ``M (1 - ρ) / (1 + ρ)``), and the
cluster-robust sandwich ``(JᵀJ)⁻¹ (Σ_w g_w g_wᵀ) (JᵀJ)⁻¹`` over the windows' scores ``g_w = J_wᵀ r_w`` (what a
bootstrap over windows estimates, without the refits).
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Sequence

import numpy as np
from scipy.optimize import least_squares

from hyq_mj.compare import estimate
from hyq_mj.compare.replay import Replay
from hyq_mj.compare.simulate import model_effects, simulate
from hyq_mj.compare.stuck import stuck_joints
from hyq_mj.compare.windows import Windows
from hyq_mj.diagnose.candidates import Candidate, applies, model
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.sensors import encoder_offset
from hyq_mj.engine.engine import Engine

if TYPE_CHECKING:
    from hyq_mj.diagnose.lockstep import Lockstep
    from hyq_mj.diagnose.profile import Profile

STEP = 0.05  # finite-difference step, in units of each parameter's typical scale
MAX_EVALUATIONS = 12  # least-squares evaluations per fit (each one batched rollout with its Jacobian)
PENALTY = 10.0  # a trial that the engine refuses or that blows up: this many times the first residual


@dataclasses.dataclass(frozen=True)
class Windowset:
    """The windows a fit or a score runs over: their indices in the replay and their simulation inputs.

    Attributes:
      replay: the nominal replay (its windows' start states are reused).
      index: (K,) window indices.
      observed: (K, n, C) the measured channels on the windows' evaluated samples (NaN past the recording's end).
      sigma: (C,) the channels' noise std.
      x, spool, spool_velocity, commands: start states (K, 9), spools (K, 2), (K, 2) and commands (K, steps, 2).
      evaluated: slice of the simulated steps that the evaluated samples are.
      offset: the encoder offset (rad) of the model the start states were estimated under (their angles are the
        measured ones minus it).
      profile: the first-order profile of the start states that ``judged`` applies, or None.
      simulated: ``(model, channels)``: the channels (K, S, C) that the state fit which found these start states
        predicted from them under ``model`` (``restarted_many``), or None. A rollout of that model from these
        states is those channels (the same engine rows), so ``rollout_many`` takes them instead of simulating again.
    """

    replay: Replay
    index: np.ndarray
    observed: np.ndarray
    sigma: np.ndarray
    x: np.ndarray
    spool: np.ndarray
    spool_velocity: np.ndarray
    commands: np.ndarray
    evaluated: slice
    offset: tuple[float, float] = (0.0, 0.0)
    profile: "Profile | None" = None
    simulated: tuple[tuple[Effect, ...], np.ndarray] | None = dataclasses.field(default=None, compare=False,
                                                                                repr=False)

    @classmethod
    def of(cls, replay: Replay, index: Sequence[int]) -> "Windowset":
        wins, obs = replay.windows, replay.observations
        index = np.asarray(index, dtype=int)
        n = wins.length
        observed = np.full((index.size, n, len(obs.names)), np.nan)
        for i, k in enumerate(index):
            sl = wins.evaluated(int(k))
            observed[i, : sl.stop - sl.start] = obs.values[sl]
        s = replay.starts
        return cls(replay=replay, index=index, observed=observed, sigma=obs.sigma, x=s.x[index],
                   spool=s.spool[index], spool_velocity=s.spool_velocity[index],
                   commands=wins.commands(obs.recording.u)[index], evaluated=slice(wins.head, wins.head + n))

    def __len__(self) -> int:
        return int(self.index.size)

    @property
    def counts(self) -> np.ndarray:
        """(K,) the evaluated scalars of each window (at least 1)."""
        return np.maximum(np.isfinite(self.observed).sum(axis=(1, 2)), 1)

    def subset(self, rows: Sequence[int]) -> "Windowset":
        """The windows at positions ``rows`` of this set (their start states kept)."""
        rows = np.asarray(rows, dtype=int)
        return dataclasses.replace(self, index=self.index[rows], observed=self.observed[rows], x=self.x[rows],
                                   spool=self.spool[rows], spool_velocity=self.spool_velocity[rows],
                                   commands=self.commands[rows],
                                   profile=None if self.profile is None else self.profile.subset(rows),
                                   simulated=None if self.simulated is None else (self.simulated[0],
                                                                                  self.simulated[1][rows]))

    def channels(self, rows: Sequence[tuple[Effect, ...]], *, x: np.ndarray | None = None) -> np.ndarray:
        """(R, K, S, C) every simulated step's channels (head, evaluated part, tail) of every window under each of
        the R models ``rows``, from the start states ``x`` (R K, 9; default these windows' own, tiled)."""
        return rollout_many([(self, rows)], x=None if x is None else [x])[0]

    def predict(self, rows: Sequence[tuple[Effect, ...]]) -> np.ndarray:
        """(R, K, n, C) the channels predicted for every window under each of the R models ``rows``."""
        return self.channels(rows)[:, :, self.evaluated]

    def judged(self, rows: Sequence[tuple[Effect, ...]], *, common: bool = False) -> np.ndarray:
        """(R, K, n, C) the noise-weighted residuals of the models ``rows`` (``residuals``); where these windows
        carry a ``profile``, each window's residual is the smaller (in its sum of squares) of the plain one and
        the one corrected to first order for the start states the model would be fitted (``diagnose.profile``:
        far from the profile's model the linear step can overshoot, and the state fit keeps a step only where it
        helps). With ``common`` every row of a window takes the branch its first row took (the rows of a
        finite-difference Jacobian)."""
        return self.judge(self.channels(rows), common=common)

    def judge(self, channels: np.ndarray, *, common: bool = False) -> np.ndarray:
        """``judged`` of the channels (R, K, S, C) simulated already (``channels``, ``rollout_many``)."""
        plain = self.residuals(channels[:, :, self.evaluated])
        if self.profile is None:
            return plain
        corrected = self.profile.corrected(channels[:, :, : self.evaluated.start], plain)
        better = np.sum(corrected ** 2, axis=(2, 3)) < np.sum(plain ** 2, axis=(2, 3))  # (R, K)
        if common:
            better = np.broadcast_to(better[:1], better.shape)
        return np.where(better[:, :, None, None], corrected, plain)

    def profiled(self, effects: Sequence[Effect]) -> "Windowset":
        """These windows with the first-order profile of their start states (fitted under the model ``effects``),
        which ``judged`` applies (``diagnose.profile``)."""
        from hyq_mj.diagnose.profile import profile

        return dataclasses.replace(self, profile=profile(self, tuple(effects), self.held_states()))

    def windows(self) -> Windows:
        """These windows as the replay's ``Windows`` (their starts, head and length)."""
        wins = self.replay.windows
        return Windows(starts=wins.starts[self.index], head=wins.head, length=wins.length, total=wins.total)

    def held_states(self) -> np.ndarray:
        """(K, 9) the start-state columns a state fit holds: the angle and velocity of a joint that sits on one
        encoder level through the head (``compare.stuck.stuck_joints``)."""
        obs = self.replay.observations
        stuck = stuck_joints(obs.recording.q, self.windows(), obs.floor.encoder.step)
        fixed = np.zeros((len(self), 9), dtype=bool)
        for j in range(2):
            fixed[:, j] = fixed[:, 2 + j] = stuck[:, j]
        return fixed

    def replay_params(self) -> None:
        """The nominal parameters (the effects carry every change)."""
        return None

    def restarted(self, effects: Sequence[Effect]) -> "Windowset":
        """These windows with their start states re-estimated under the model ``effects`` (multiple shooting's
        free initial states fitted to each window's head, ``compare.estimate.fit``, from the current ones): a start
        fitted under the nominal model absorbs part of a missing effect, so every model is judged from its own."""
        return self.restarted_many([effects])[0]

    def restarted_many(self, models: Sequence[Sequence[Effect]], *, batched: bool = True) -> list["Windowset"]:
        """``restarted`` under each of the M ``models``, all in one state fit: its batches hold every model's
        windows (M K rows, each window with its model's effects), so M models cost one fit's Python and far fewer
        engine builds. Each window's fit is its own, so the states equal M separate ``restarted`` calls'; with
        ``batched`` False they are those calls, one state fit per model (the plain reference)."""
        models = [tuple(m) for m in models]
        if not models:
            return []
        if not batched and len(models) > 1:
            return [self.restarted_many([m])[0] for m in models]
        base = self.replay
        obs = base.observations
        k, m = len(self), len(models)
        offsets = [encoder_offset(e) for e in models]
        # a stuck joint's angle is held, so it must start right under each model's offset
        x0 = _under_offsets(np.tile(self.x, (m, 1)), k, models, self.offset)
        wins = self.windows()
        tiled = Windows(starts=np.tile(wins.starts, m), head=wins.head, length=wins.length, total=wins.total,
                        tail=self.replay.windows.tail)  # its prediction then covers every step a rollout does
        prior = None if obs.has_pressures else np.tile(self.x[:, 4:8], (m, 1))
        effects = [model_effects(e) for e in models]

        def engine_of(ids: np.ndarray) -> Engine:
            return Engine(base.scene, len(ids), params=None, effects=[effects[i // k] for i in ids])

        found = estimate.fit(obs, tiled, x0, np.tile(self.spool, (m, 1)), np.tile(self.spool_velocity, (m, 1)),
                             engine_of, prior=prior, fixed=np.tile(self.held_states(), (m, 1)))
        starts, traj = found
        channels = obs.from_trajectory(traj)  # (M K, S, C): the fit's own prediction from the states it found
        return [dataclasses.replace(self, x=starts.x[i * k : (i + 1) * k],
                                    offset=tuple(float(v) for v in offsets[i]), profile=None,
                                    simulated=(models[i], channels[i * k : (i + 1) * k])) for i in range(m)]

    def residuals(self, predicted: np.ndarray) -> np.ndarray:
        """(..., K, n, C) noise-weighted residuals (measured minus predicted over sigma), 0 where unobserved."""
        r = (self.observed - predicted) / self.sigma
        return np.where(np.isfinite(r), r, 0.0)


def _under_offsets(x: np.ndarray, k: int, models: Sequence[Sequence[Effect]], offset: Sequence[float]) -> np.ndarray:
    """``x`` (M K, 9), start states of K windows under each of the M ``models`` in turn, with their angles moved
    (in place) to each model's encoder offset: they were estimated under ``offset`` (the measured angles less it),
    and under a model with another offset the true angles lie off by the difference, rad."""
    for m, effects in enumerate(models):
        x[m * k : (m + 1) * k, 0:2] -= encoder_offset(effects) - np.asarray(offset)
    return x


def rollout_many(requests: Sequence[tuple[Windowset, Sequence[tuple[Effect, ...]]]], *,
                 x: Sequence[np.ndarray] | None = None) -> list[np.ndarray]:
    """``Windowset.channels`` of several window sets of one replay, every row of every request one engine batch.

    Args:
      requests: (windows, rows) pairs: K_i windows, each under the R_i models ``rows``.
      x: per request, the start states (R_i K_i, 9); default each window set's own, tiled.

    Returns:
      per request, (R_i, K_i, S, C) every simulated step's channels.

    A row under the model that a window set's start states were fitted under (``Windowset.simulated``), from those
    states, is that fit's own prediction and is not simulated again.
    """
    if not requests:
        return []
    first = requests[0][0]
    if any(w.replay is not first.replay or w.commands.shape[1:] != first.commands.shape[1:] for w, _ in requests):
        raise ValueError("rollout_many runs window sets of one replay and one window length together")
    effects, xs, spools, speeds, commands = [], [], [], [], []
    plans = []  # per request: which of its rows the state fit simulated already
    for i, (w, rows) in enumerate(requests):
        k, rows = len(w), [tuple(r) for r in rows]
        known = [x is None and w.simulated is not None and r == w.simulated[0] for r in rows]
        plans.append(known)
        todo = [r for r, kn in zip(rows, known) if not kn]
        if not todo:
            continue
        # given start states, every row is simulated (none is known)
        start = np.tile(w.x, (len(todo), 1)) if x is None else np.array(x[i], dtype=float)
        start = _under_offsets(start, k, todo, w.offset)
        effects += [model_effects(r) for r in todo for _ in range(k)]
        xs.append(start)
        spools.append(np.tile(w.spool, (len(todo), 1)))
        speeds.append(np.tile(w.spool_velocity, (len(todo), 1)))
        commands.append(np.tile(w.commands, (len(todo), 1, 1)))
    fresh = None
    if effects:
        engine = Engine(first.replay.scene, len(effects), params=first.replay_params(), effects=effects)
        traj = simulate(engine, np.concatenate(xs), np.concatenate(spools), np.concatenate(speeds),
                        np.concatenate(commands))
        fresh = first.replay.observations.from_trajectory(traj)
    out, at = [], 0
    for (w, _), known in zip(requests, plans):
        k, parts = len(w), []
        for kn in known:
            parts.append(w.simulated[1] if kn else fresh[at : at + k])
            at += 0 if kn else k
        out.append(np.stack(parts) if parts else
                   np.zeros((0, k, w.commands.shape[1], len(w.replay.observations.names))))
    return out


@dataclasses.dataclass(frozen=True)
class Fit:
    """A fitted candidate set.

    Attributes:
      candidates: the candidates fitted together.
      values: their parameters, one (P_i,) array each, SI units.
      std: their standard deviations, same shapes (NaN where not identifiable).
      effects: the effect records of the fit (``candidates.model``).
      cost: the mean squared noise-weighted residual on the training windows, at the start (the null value unless
        ``start``) and after.
      evaluations: batched rollouts run.
      elapsed_s: wall time, s (run side by side, ``diagnose.lockstep``, it includes the waits for the other fits).
      status: ``least_squares``'s message.
    """

    candidates: tuple[Candidate, ...]
    values: tuple[np.ndarray, ...]
    std: tuple[np.ndarray, ...]
    effects: tuple[Effect, ...]
    cost: tuple[float, float]
    evaluations: int
    elapsed_s: float
    status: str

    @property
    def label(self) -> str:
        return " + ".join(c.label for c in self.candidates)


def window_cost(sums: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """(..., K) the per-window cost ``n_w log(1 + S_w / n_w)`` of the windows' sums of squared noise-weighted
    residuals ``sums`` (..., K), with ``counts`` (K,) evaluated scalars per window."""
    return counts * np.log1p(sums / counts)


def equivalent(cost: np.ndarray | float, n: int) -> float:
    """The sum of squares (noise-floor units) whose per-scalar mean has the geometric-mean excess of ``cost``:
    ``n (exp(cost / n) - 1)``, equal to the plain sum when every window errs alike."""
    return float(n * np.expm1(float(np.sum(cost)) / n))


def _effective_samples(r: np.ndarray) -> float:
    """The number of independent samples in the residuals ``r`` (K, n, C), from their lag-one autocorrelation."""
    a, b = r[:, 1:], r[:, :-1]
    rho = float(np.sum(a * b) / max(np.sum(r * r), 1e-300))
    rho = min(max(rho, 0.0), 0.999)
    return r.size * (1.0 - rho) / (1.0 + rho)


RCOND = 1e-10
"""Eigenvalues of the column-scaled normal matrix (unit diagonal) below this times its largest are directions the
residual does not fix: two columns closer than about 1e-5 rad in angle."""


def variances(r3: np.ndarray, jac: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P,), (P,): the Gauss-Newton and the cluster-robust (sandwich) variances of fitted parameters, from the
    residuals ``r3`` (K, n, C) and their Jacobian ``jac`` (K n C, P), each window weighted by its own variance
    (1 + S_w / n_w, noise units). The Gauss-Newton one cuts the sample count to the effective number of independent
    samples (lag-one autocorrelation); the sandwich takes the windows as clusters, which holds when the residual is
    model error that repeats within a window rather than independent noise. Neither sees a bias that all windows
    share. NaN for a parameter that moves no residual (a flat cost: under the paper's loop a valve overlap between
    two of the recorded commands' levels moves nothing, and a pseudo-inverse would call it exact), for one with a
    part in a direction the residual does not fix (two nearly dependent columns), and where the normal matrix
    cannot be inverted. The columns are scaled to unit length first: in SI units a pair's columns can lie 1e10-1e14
    apart (a leak's conductance of about 1e-13 m³/(s·Pa) beside a delay in s or a payload in kg), and a
    pseudo-inverse of the raw normal matrix (cutoff 1e-15 of its largest eigenvalue) dropped the smaller one's
    direction and called that parameter exact: the relative stds of 1e-24 and 1e-30 of fresh blind cases 3146 and
    3170, a leak beside a delay and beside a payload."""
    k, p = r3.shape[0], jac.shape[1]
    m_w = r3[0].size
    weight = np.repeat(1.0 / np.sqrt(1.0 + np.sum(r3 ** 2, axis=(1, 2)) / counts), m_w)
    wres, wjac = r3.reshape(-1) * weight, jac * weight[:, None]
    norms = np.sqrt(np.sum(wjac * wjac, axis=0))  # (P,)
    flat = ~(norms > 0.0)  # (P,) no residual moves with the parameter: not identified
    unit = 1.0 / np.where(flat, 1.0, norms)
    try:
        w, v = np.linalg.eigh((wjac * unit).T @ (wjac * unit))  # unit diagonal where not flat
    except np.linalg.LinAlgError:
        return np.full(p, np.nan), np.full(p, np.nan)
    kept = w > RCOND * max(float(w.max()), 0.0)
    inverse = (v[:, kept] / w[kept]) @ v[:, kept].T * np.outer(unit, unit)
    flat |= np.sum(v[:, ~kept] ** 2, axis=1) > 1e-6  # a part in a dropped direction: not fixed by the residual
    gauss_newton = np.diag(inverse) * float(wres @ wres) / max(_effective_samples(r3) - p, 1.0)
    per_window = np.einsum("kmp,km->kp", wjac.reshape(k, m_w, p), wres.reshape(k, m_w))  # (K, P) score per window
    meat = per_window.T @ per_window * (k / max(k - 1, 1))
    sandwich = np.diag(inverse @ meat @ inverse)
    return np.where(flat, np.nan, gauss_newton), np.where(flat, np.nan, sandwich)


def _std(r3: np.ndarray, jac: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """(P,) the std of fitted parameters: per parameter, the larger of the two ``variances`` (the Gauss-Newton std
    alone was measured 3-10x below the errors on the blind benchmark; the larger of the two did not cover them
    better there, the errors being a bias that all windows share)."""
    gauss_newton, sandwich = variances(r3, jac, counts)
    return np.sqrt(np.maximum(np.maximum(gauss_newton, sandwich), 0.0))


def _trials(v: np.ndarray, steps: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """A forward finite difference's rows at the parameters ``v`` (P,): the steps ``h`` (P,), ``steps`` up or, where
    that would leave the ``upper`` bound, down; and the trials ``[v, v + h_0 e_0, ..., v + h_P-1 e_P-1]``."""
    h = np.where(v + steps <= upper, steps, -steps)
    return h, [v] + [v + h * (np.arange(v.size) == m) for m in range(v.size)]


def fit(windows: Windowset, cands: Sequence[Candidate], *, start: Sequence[np.ndarray] | None = None,
        fixed: Sequence[tuple[Candidate, np.ndarray]] = (), max_evaluations: int = MAX_EVALUATIONS,
        x_scale: float | None = None, lockstep: "Lockstep | None" = None) -> Fit:
    """Fit the candidates ``cands`` together on ``windows`` (see the module's docstring).

    Args:
      windows: the training windows.
      cands: the candidates, their parameters stacked into one vector.
      start: initial values per candidate (default each one's null value nudged into its bounds).
      fixed: candidates held at given values (an effect already selected).
      max_evaluations: the most batched rollouts.
      x_scale: the trust region's scale in typical magnitudes (default 1 from the null value, 0.2 from a given
        ``start``: a refit moves little).
      lockstep: run every rollout through it (``Lockstep.judged``: one batch with the other fits it runs).
    """
    t0 = time.perf_counter()
    cands = tuple(cands)
    sizes = [len(c.keys) for c in cands]
    lower = np.concatenate([c.lower for c in cands])
    upper = np.concatenate([c.upper for c in cands])
    scale = np.concatenate([c.scale for c in cands])
    x0 = np.concatenate(list(start)) if start is not None else np.concatenate([c.null for c in cands])
    x0 = np.clip(x0, lower, upper)
    steps = STEP * scale

    def split(v: np.ndarray) -> list[np.ndarray]:
        return np.split(np.asarray(v, dtype=float), np.cumsum(sizes)[:-1])

    def effects_of(v: np.ndarray) -> tuple[Effect, ...]:
        return model(list(fixed) + list(zip(cands, split(v))))

    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    count = [0]
    first: list[np.ndarray] = []

    def evaluate(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = np.asarray(v, dtype=float).tobytes()
        if key in cache:
            return cache[key]
        h, trials = _trials(v, steps, upper)
        count[0] += 1
        try:
            rows = [effects_of(t) for t in trials]
            res = (windows.judged(rows, common=True) if lockstep is None
                   else lockstep.judged(windows, rows, common=True)).reshape(len(trials), -1)
        except (ValueError, RuntimeError, ArithmeticError):
            size = windows.observed[..., 0].size * windows.observed.shape[-1]
            level = PENALTY * (np.sqrt(np.mean(first[0] ** 2)) if first else 1e3)
            res = np.full((len(trials), size), level)
        if not first:
            first.append(res[0])
        jac = ((res[1:] - res[0]) / h[:, None]).T
        cache.clear()
        cache[key] = (res[0], jac)
        return cache[key]

    k, counts = len(windows), windows.counts
    m_w = windows.observed[0].size

    def robust(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K,) per-window residuals sqrt(L_w) and their (K, P) Jacobian."""
        res, jac = evaluate(v)
        r = res.reshape(k, m_w)
        sw = np.sum(r * r, axis=1)
        g = np.sqrt(window_cost(sw, counts))
        dsw = 2.0 * np.einsum("km,kmp->kp", r, jac.reshape(k, m_w, -1))
        dl = dsw / (1.0 + sw / counts)[:, None]
        return g, dl / (2.0 * np.maximum(g, 1e-12))[:, None]

    null = np.concatenate([c.null for c in cands])
    before = evaluate(null if start is None else x0)[0]
    # least_squares works on z = (x - null) / scale: its strict-feasibility nudge (1e-10 in the variables' own units)
    # would throw a conductance of 1e-13 m³/(s·Pa) to the middle of its bounds
    zlo, zhi = (lower - null) / scale, (upper - null) / scale
    z0 = np.clip((x0 - null) / scale, zlo, zhi)
    # a start on a bound stalls the reflective trust region (its scaling is the distance to the bound): one typical
    # magnitude inside
    z0 = np.where(z0 - zlo < 0.5, np.minimum(zlo + 1.0, 0.5 * (zlo + zhi)), z0)
    z0 = np.where(zhi - z0 < 0.5, np.maximum(zhi - 1.0, 0.5 * (zlo + zhi)), z0)
    result = least_squares(lambda z: robust(null + z * scale)[0],
                           z0, jac=lambda z: robust(null + z * scale)[1] * scale, bounds=(zlo, zhi),
                           x_scale=x_scale if x_scale is not None else (1.0 if start is None else 0.2),
                           method="trf", max_nfev=max_evaluations)
    best = np.clip(null + result.x * scale, lower, upper)
    if start is not None and np.sum(robust(x0)[0] ** 2) < np.sum(robust(best)[0] ** 2):
        best = x0  # the start was better than where the budget of evaluations ended
    if not applies(effects_of(best)):
        best = np.clip(null, lower, upper)  # every trial was refused by a law's own validation: nothing was found
    res, jac = evaluate(best)
    std = _std(res.reshape(k, -1, windows.observed.shape[-1]), jac, counts)
    return Fit(candidates=cands, values=tuple(split(best)), std=tuple(split(std)), effects=effects_of(best),
               cost=(float(np.mean(before ** 2)), float(np.mean(res ** 2))), evaluations=count[0],
               elapsed_s=time.perf_counter() - t0, status=str(result.message))


def fit_at(windows: Windowset, cands: Sequence[Candidate], values: Sequence[np.ndarray]) -> Fit:
    """The ``Fit`` of ``cands`` at ``values`` (one (P_i,) array each, SI units, clipped to the bounds) on
    ``windows``, without fitting: one batched evaluation of the residual and its forward finite-difference Jacobian
    (``STEP`` scales), the std from them as in ``fit``. A model the engine refuses raises, as in ``Windowset.judged``
    (``fit`` instead penalises such a trial)."""
    t0 = time.perf_counter()
    cands = tuple(cands)
    sizes = [len(c.keys) for c in cands]
    lower = np.concatenate([c.lower for c in cands])
    upper = np.concatenate([c.upper for c in cands])
    v = np.clip(np.concatenate([np.asarray(x, dtype=float) for x in values]), lower, upper)
    steps = STEP * np.concatenate([c.scale for c in cands])
    h, trials = _trials(v, steps, upper)

    def split(x: np.ndarray) -> list[np.ndarray]:
        return np.split(np.asarray(x, dtype=float), np.cumsum(sizes)[:-1])

    res = windows.judged([model(list(zip(cands, split(t)))) for t in trials], common=True).reshape(len(trials), -1)
    jac = ((res[1:] - res[0]) / h[:, None]).T
    std = _std(res[0].reshape(len(windows), -1, windows.observed.shape[-1]), jac, windows.counts)
    cost = float(np.mean(res[0] ** 2))
    return Fit(candidates=cands, values=tuple(split(v)), std=tuple(split(std)),
               effects=model(list(zip(cands, split(v)))), cost=(cost, cost), evaluations=1,
               elapsed_s=time.perf_counter() - t0, status="evaluated, not fitted")
