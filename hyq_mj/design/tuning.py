"""PID tuning on the linear model to the paper's step specification (§4.1): rise time to 80 % within 0.3 s, settling
to 5 % within 0.5 s, overshoot at most 10 %.

The loop is the one that runs on the simulator, in discrete time: the plant (``hyq_mj.design.linear.siso``) under a
zero-order hold at the 1 ms control step, and the digital PID of eq. 17-19 exactly,

    C(z) = kp + ki·Ts/2·(z + 1)/(z - 1) + kd·(z - 1)/(Ts·z),

from rest (e_-1 = 0). ``DigitalPID`` takes e_-1 = e_0 on its first sample instead, so it skips the derivative kick
kd·e_0/Ts of a step's first sample; with the tuned kd (about 1e-6 s/rad) that is a command of 1e-3 per rad of step for
1 ms.

The gains are searched (``scipy.optimize.differential_evolution``, seeded) over decades of kp, ki and kd for the most
robust loop that meets the specification on every plant given (say the same point with the valve opening either
way): the smallest peak sensitivity M_s = max |1/(1 + C G)|, Åström and Hägglund's robustness measure. The search
uses a fast step response from the closed loop's eigenvalues; ``step_metrics`` gives python-control's ``step_info``
for the record, and a test checks that the two agree.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import control
import numpy as np
import scipy.optimize

from hyq_mj import _validate
from hyq_mj.control.pid import PIDGains

SAMPLE_TIME = 1e-3  # s, the control step


@dataclasses.dataclass(frozen=True)
class Specification:
    """The step specification (paper §4.1), upper bounds.

    Attributes:
      rise_time: s, from the step to 80 % of the final value (0.3).
      settling_time: s, after which the response stays within 5 % of the final value (0.5).
      overshoot: % of the final value (10).
      horizon: s, the length of the step responses that are checked (3).
    """

    rise_time: float = 0.3
    settling_time: float = 0.5
    overshoot: float = 10.0
    horizon: float = 3.0

    def __post_init__(self) -> None:
        _validate.positive(self, "rise_time", "s")
        _validate.positive(self, "settling_time", "s")
        _validate.positive(self, "overshoot", "%")
        _validate.positive(self, "horizon", "s")
        _validate.less_than(self, "settling_time", "horizon")
        if self.horizon > 60.0:
            raise ValueError(f"Specification.horizon must be at most 60 s (1 ms samples), got {self.horizon!r}")

    def ratios(self, rise: float, settling: float, overshoot: float) -> float:
        """The worst of the three results over its bound: <= 1 meets the specification."""
        return max(rise / self.rise_time, settling / self.settling_time, overshoot / self.overshoot)


@dataclasses.dataclass(frozen=True)
class StepMetrics:
    """A closed-loop unit step: rise time (0-80 %) s, settling time (5 %) s, overshoot %, and M_s."""

    rise_time: float
    settling_time: float
    overshoot: float
    peak_sensitivity: float

    def meets(self, spec: Specification) -> bool:
        return spec.ratios(self.rise_time, self.settling_time, self.overshoot) <= 1.0


def pid_transfer_function(kp: float, ki: float, kd: float, sample_time: float = SAMPLE_TIME) -> control.TransferFunction:
    """The digital PID of eq. 17-19 as a discrete transfer function from error (rad) to command."""
    z = control.tf([1.0, 0.0], [1.0], sample_time)
    return kp + ki * sample_time / 2 * (z + 1) / (z - 1) + kd * (z - 1) / (sample_time * z)


def discretise(plant: control.TransferFunction | control.StateSpace,
               sample_time: float = SAMPLE_TIME) -> control.StateSpace:
    """The SISO plant under a zero-order hold."""
    return control.c2d(control.ss(plant), sample_time, "zoh")


def closed_loop(plant_d: control.StateSpace, gains: tuple[float, float, float]) -> control.StateSpace:
    """Reference to angle, the PID in the forward path and unit feedback (discrete)."""
    return control.feedback(control.ss(pid_transfer_function(*gains, plant_d.dt)) * plant_d, 1)


def step_metrics(plant_d: control.StateSpace, gains: tuple[float, float, float], *,
                 spec: Specification = Specification()) -> StepMetrics:
    """python-control's ``step_info`` of the closed loop (RiseTimeLimits 0-80 %, 5 % settling) and M_s."""
    loop = closed_loop(plant_d, gains)
    if np.any(np.abs(loop.poles()) >= 1.0):
        return StepMetrics(math.inf, math.inf, math.inf, math.inf)
    t = np.arange(0.0, spec.horizon, plant_d.dt)
    response = control.step_response(loop, T=t)
    # against the true final value (the loop's DC gain, 1 with integral action), not the last sample: slow leakage
    # modes may still be creeping at the end of the horizon
    final = float(np.real(loop.dcgain()))
    if not np.any(response.outputs >= 0.8 * final):  # never reaches 80 % within the horizon (step_info would fail)
        return StepMetrics(math.inf, math.inf, 0.0, _FastLoop(plant_d, spec).sensitivity(np.asarray(gains)))
    info = control.step_info(response.outputs, T=t, final_output=final, SettlingTimeThreshold=0.05,
                             RiseTimeLimits=(0.0, 0.8))
    # step_info gives NaN for a response that has not settled within the horizon: that fails the specification
    rise, settling, overshoot = (float(info[k]) for k in ("RiseTime", "SettlingTime", "Overshoot"))
    return StepMetrics(*(v if math.isfinite(v) else math.inf for v in (rise, settling, overshoot)),
                       _FastLoop(plant_d, spec).sensitivity(np.asarray(gains)))


class _FastLoop:
    """Step response and peak sensitivity of the PID loop around one discrete plant, from eigenvalues: fast enough
    for a global search (about 0.1 ms against 10 ms through python-control)."""

    def __init__(self, plant_d: control.StateSpace, spec: Specification) -> None:
        self.a, self.b, self.c = np.asarray(plant_d.A), np.asarray(plant_d.B)[:, 0], np.asarray(plant_d.C)[0]
        self.ts = float(plant_d.dt)
        self.n = int(round(spec.horizon / self.ts))
        self.k = np.arange(self.n)
        lam, vec = np.linalg.eig(self.a)  # the open loop's frequency response, by partial fractions
        w = (self.c @ vec) * np.linalg.solve(vec, self.b)
        self.z = np.exp(1j * np.geomspace(0.1, math.pi / self.ts, 400) * self.ts)
        self.g = (w[None, :] / (self.z[:, None] - lam[None, :])).sum(axis=1)

    def matrices(self, gains: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closed-loop (A, B, C) with states [plant x, integral I, previous error e]."""
        kp, ki, kd = gains
        ts, n = self.ts, len(self.b)
        # e_k = r - C x_k; u_k = kp e_k + I_k + kd (e_k - e_{k-1})/Ts with I_k = I_{k-1} + ki Ts (e_k + e_{k-1})/2
        # write the controller state as (s_k = I_{k-1} + ki Ts e_{k-1}/2, e_{k-1}); u_k = s_k + g e_k - kd/Ts e_{k-1}
        g = kp + ki * ts / 2 + kd / ts
        a = np.zeros((n + 2, n + 2))
        a[:n, :n] = self.a - g * np.outer(self.b, self.c)
        a[:n, n] = self.b
        a[:n, n + 1] = -kd / ts * self.b
        a[n, :n] = -ki * ts * self.c  # s_{k+1} = s_k + ki Ts e_k
        a[n, n] = 1.0
        a[n + 1, :n] = -self.c  # e_k
        b = np.zeros(n + 2)
        b[:n], b[n], b[n + 1] = g * self.b, ki * ts, 1.0
        c = np.zeros(n + 2)
        c[:n] = self.c
        return a, b, c

    def step(self, gains: np.ndarray) -> tuple[np.ndarray, float] | None:
        """(n,) unit-step response of the angle and its final value, or None when the loop is unstable."""
        a, b, c = self.matrices(gains)
        lam, vec = np.linalg.eig(a)
        if np.max(np.abs(lam)) >= 1.0 - 1e-12:
            return None
        w = (c @ vec) * np.linalg.solve(vec, b)
        # y_k = C (I - A)^-1 (I - A^k) B: x starts at rest and the reference holds from k = 0 (as step_response)
        powers = lam[None, :] ** self.k[:, None]
        return ((w / (1.0 - lam))[None, :] * (1.0 - powers)).sum(axis=1).real, float(np.sum(w / (1.0 - lam)).real)

    def sensitivity(self, gains: np.ndarray) -> float:
        """M_s = max over frequency of |1 / (1 + C G)|."""
        kp, ki, kd = gains
        z, ts = self.z, self.ts
        c = kp + ki * ts / 2 * (z + 1) / (z - 1) + kd * (z - 1) / (ts * z)
        return float(np.max(np.abs(1.0 / (1.0 + c * self.g))))


def fast_metrics(y: np.ndarray, ts: float, final: float) -> tuple[float, float, float]:
    """(rise 0-80 % s, settling 5 % s, overshoot %) of a step response sampled every ``ts`` from t = 0 with final
    value ``final``, as python-control's ``step_info`` defines them."""
    if not (math.isfinite(final) and final > 0):
        return math.inf, math.inf, math.inf
    above = np.nonzero(y >= 0.8 * final)[0]
    rise = above[0] * ts if len(above) else math.inf
    outside = np.nonzero(np.abs(y - final) > 0.05 * abs(final))[0]
    settling = (outside[-1] + 1) * ts if len(outside) else 0.0
    overshoot = max(0.0, (y.max() - final) / final * 100.0)
    return rise, settling, overshoot


@dataclasses.dataclass(frozen=True)
class Tuning:
    """A tuned PID for one joint: gains (normalised command per rad), and the step metrics on each plant."""

    kp: float
    ki: float
    kd: float
    metrics: tuple[StepMetrics, ...]

    @property
    def gains(self) -> tuple[float, float, float]:
        return self.kp, self.ki, self.kd


def tune(plants: list[control.TransferFunction | control.StateSpace], *, spec: Specification = Specification(),
         bounds: tuple[tuple[float, float], ...] = ((1e-3, 1.0), (1e-4, 10.0), (1e-7, 1e-2)),
         seed: int = 0, maxiter: int = 60) -> Tuning:
    """The PID (kp 1/rad, ki 1/(rad·s), kd s/rad, on the normalised command) of least M_s that meets ``spec`` on all
    ``plants`` (continuous SISO models of angle over compensated command).

    Raises:
      ValueError: when no gains within ``bounds`` meet the specification on every plant; the message gives the best
        step metrics found.
    """
    if not plants:
        raise ValueError("tune needs at least one plant")
    for g in plants:
        if not (isinstance(g, (control.TransferFunction, control.StateSpace)) and g.ninputs == g.noutputs == 1
                and g.isctime()):
            raise ValueError(f"plants must be continuous SISO python-control systems, got {g!r}")
    if len(bounds) != 3 or not all(len(b) == 2 and all(_validate.number(v) for v in b)
                                   and 0 < b[0] < b[1] for b in bounds):
        raise ValueError(f"bounds must be three (low, high) pairs for kp, ki, kd with 0 < low < high, finite, "
                         f"got {bounds!r}")
    loops = [_FastLoop(discretise(g), spec) for g in plants]

    def cost(x: np.ndarray) -> float:
        gains = 10.0**x
        worst, ms = 0.0, 0.0
        for loop in loops:
            step = loop.step(gains)
            if step is None:
                return 1e3
            worst = max(worst, spec.ratios(*fast_metrics(*step[:1], loop.ts, step[1])))
            ms = max(ms, loop.sensitivity(gains))
        # feasible designs (cost < 10) rank by robustness; 1 % of margin covers the fast metrics' sampling
        return 10.0 + worst if worst > 0.99 else ms

    log_bounds = [(math.log10(lo), math.log10(hi)) for lo, hi in bounds]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # overflow of unstable trial loops, rejected anyway
        result = scipy.optimize.differential_evolution(cost, log_bounds, seed=seed, maxiter=maxiter, popsize=15,
                                                       tol=1e-4, polish=False)
    gains = 10.0**result.x
    metrics = tuple(step_metrics(discretise(g), tuple(gains), spec=spec) for g in plants)
    if result.fun >= 10.0 or not all(m.meets(spec) for m in metrics):
        raise ValueError(f"no PID within {bounds} meets {spec} on every plant; the best found gives "
                         + "; ".join(f"rise {m.rise_time:.3f} s, settling {m.settling_time:.3f} s, overshoot "
                                     f"{m.overshoot:.1f} %" for m in metrics))
    return Tuning(float(gains[0]), float(gains[1]), float(gains[2]), metrics)


def gains_table(tunings: tuple[tuple[Tuning, Tuning], ...]) -> tuple[PIDGains, ...]:
    """Per operating point, the (hip, knee) tunings as ``PIDGains`` (normalised command per rad)."""
    return tuple(PIDGains(kp=(h.kp, k.kp), ki=(h.ki, k.ki), kd=(h.kd, k.kd)) for h, k in tunings)
