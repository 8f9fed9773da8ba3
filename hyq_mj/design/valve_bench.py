"""The valve bench tests of the paper's §5, in simulation: load ports blocked, a sine sweep of the command for the
pressure/command frequency response (Fig. 7) with a fitted third-order lag, and a slow sine for the pressure gain,
which shows the overlap.

The bench is the valve with its two valve-to-cylinder hoses (Table 1) closed at the cylinder end: each port sees its
hose volume. The signal is the load pressure p_A - p_B. With an overlapped spool and blocked ports the pressure
switches between tank and supply as the spool crosses the overlap, so the response is a large-signal one: its cut-off
depends on the command amplitude (the default, ±10 V, is the full-scale sweep of a bench test).
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import scipy.optimize

from hyq_mj.engine import layout as L
from hyq_mj.engine.kernel import hydraulic_step
from hyq_mj.engine.pack import pack
from hyq_mj.hydraulics.params import HydraulicParams

STEP = 1e-4  # s: the bench's integration step (fine enough for 100 Hz)


class Bench:
    """One valve with blocked load ports, stepped at ``STEP`` with the simulator's kernel (the other valve closed).

    Args:
      params: the hydraulic parameters (the valve, the hoses, the supply).
    """

    def __init__(self, params: HydraulicParams | None = None) -> None:
        self.params = params or HydraulicParams()
        closed = np.array([0.3, 0.3])  # any closed length: the pistons never move, only the volumes matter
        self._packed = pack(self.params, closed_lengths=closed, substep=STEP)[None]
        self._length = (closed + 0.5 * np.array([c.stroke for c in self.params.cylinders]))[None]
        self._warnings = np.zeros((1, 1), dtype=np.int32)
        self._out = np.zeros((1, 2)), np.zeros((1, 2))
        self.state = np.zeros((1, L.STATE_SIZE))
        mid = 0.5 * (self.params.supply.cracking_pressure + self.params.fluid.tank_pressure)
        for j in range(2):
            o = j * L.JOINT_STATE
            self.state[0, o + L.PA] = self.state[0, o + L.PB] = mid
            self.state[0, o + L.LENGTH] = self._length[0, j]
        self.state[0, L.PS] = self.params.supply.cracking_pressure
        self._command = np.zeros((1, 2))

    def run(self, command: np.ndarray) -> np.ndarray:
        """Load pressure p_A - p_B (Pa) after each step for the command samples (normalised, one per ``STEP``)."""
        out = np.empty(len(command))
        for k, u in enumerate(command):
            self._command[0, 0] = u
            hydraulic_step(self.state, self._packed, self._command, self._length, STEP, 1, *self._out, self._warnings)
            out[k] = self.state[0, L.PA] - self.state[0, L.PB]
        return out


@dataclasses.dataclass(frozen=True)
class FrequencyResponse:
    """Load pressure over command, first harmonic, normalised to its value at the lowest frequency.

    Attributes:
      frequency: (F,) Hz.
      response: (F,) complex gain (magnitude 1 at the lowest frequency).
      amplitude: the command amplitude, normalised (1 = ±10 V).
      lag: the fitted third-order lag, (f_2, ζ, f_1): a second-order lag of natural frequency f_2 (Hz) and damping
        ζ in series with a first-order lag of corner f_1 (Hz), fitted to the complex response (magnitude and phase
        together). f_1 may end on its bound, 1 kHz: at ±5 V the response is that of a second-order lag.
      cutoff: the fitted lag's -3 dB frequency, Hz.
    """

    frequency: np.ndarray
    response: np.ndarray
    amplitude: float
    lag: tuple[float, float, float]
    cutoff: float

    def fitted(self, frequency: np.ndarray) -> np.ndarray:
        """The fitted third-order lag at ``frequency`` (Hz), complex."""
        return third_order_lag(np.asarray(frequency, dtype=float), *self.lag)

    def transfer_function(self) -> control.TransferFunction:
        """The fitted third-order lag as a python-control transfer function (unit DC gain), the paper's linear
        valve model (§5)."""
        f2, zeta, f1 = self.lag
        w2, w1 = 2 * math.pi * f2, 2 * math.pi * f1
        return control.tf([w2 * w2], [1.0, 2 * zeta * w2, w2 * w2]) * control.tf([w1], [1.0, w1])


def third_order_lag(frequency: np.ndarray, f2: float, zeta: float, f1: float) -> np.ndarray:
    """1 / ((s/ω₂)² + 2ζ s/ω₂ + 1) / (s/ω₁ + 1) at s = j 2π ``frequency``."""
    s = 2j * np.pi * frequency
    w2, w1 = 2 * np.pi * f2, 2 * np.pi * f1
    return 1.0 / ((s / w2) ** 2 + 2 * zeta * s / w2 + 1.0) / (s / w1 + 1.0)


LAG_BOUNDS = ((1.0, 0.05, 1.0), (1000.0, 5.0, 1000.0))  # (f_2 Hz, ζ, f_1 Hz): lower, upper


def fit_third_order_lag(frequency: np.ndarray, response: np.ndarray) -> tuple[float, float, float]:
    """(f_2, ζ, f_1) of the third-order lag nearest to the complex ``response`` at ``frequency`` (Hz): least squares
    on the real and imaginary parts, so magnitude and phase are fitted together, each point weighted by its size
    (the points where the response has collapsed, far down the roll-off, count little). A magnitude-only fit
    matched the ±5 V magnitudes but missed their phases by up to 74°. A few starts; the best is kept."""
    frequency = np.asarray(frequency, dtype=float)
    response = np.asarray(response, dtype=complex)

    def residuals(x: np.ndarray) -> np.ndarray:
        miss = third_order_lag(frequency, *np.exp(x)) - response
        return np.concatenate([miss.real, miss.imag])

    bounds = np.log(LAG_BOUNDS)
    best = None
    for start in ((40.0, 0.5, 100.0), (30.0, 0.3, 20.0), (20.0, 0.5, 50.0), (40.0, 1.0, 30.0)):
        fit = scipy.optimize.least_squares(residuals, np.log(start), bounds=bounds, xtol=1e-12, ftol=1e-12)
        if best is None or fit.cost < best.cost:
            best = fit
    return tuple(float(v) for v in np.exp(best.x))


def frequency_response(
    frequencies: np.ndarray = np.array([1, 2, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 60, 70]),
    *,
    amplitude: float = 1.0,
    params: HydraulicParams | None = None,
) -> FrequencyResponse:
    """Sine sweep of the command with blocked ports; the first harmonic of the load pressure at each frequency."""
    if not 0 < amplitude <= 1:
        raise ValueError(f"amplitude must lie in (0, 1] (normalised command), got {amplitude!r}")
    gains = []
    for f in np.asarray(frequencies, dtype=float):
        periods = max(6, int(np.ceil(0.3 * f)))  # at least 0.3 s, at least 6 periods
        t = np.arange(int(round(periods / f / STEP))) * STEP
        pressure = Bench(params).run(amplitude * np.sin(2 * np.pi * f * t))
        last = t >= t[-1] - 3.0 / f  # the last three periods, after the transient
        gains.append(2.0 * np.mean(pressure[last] * np.exp(-2j * np.pi * f * t[last])))
    h = np.array(gains) / gains[0]
    freq = np.asarray(frequencies, dtype=float)
    lag = fit_third_order_lag(freq, h)
    grid = np.linspace(0.1, 500.0, 50000)
    cutoff = float(grid[np.argmax(np.abs(third_order_lag(grid, *lag)) < 1 / np.sqrt(2))])
    return FrequencyResponse(freq, h, float(amplitude), lag, cutoff)


@dataclasses.dataclass(frozen=True)
class PressureGain:
    """The slow-sine pressure-gain test.

    Attributes:
      command: (T,) normalised command samples.
      load_pressure: (T,) p_A - p_B, Pa.
      overlap: (positive, negative) overlaps read off the curve: the commands at which the load pressure starts to
        change fast (its rate passes 5 % of its peak), as fractions of the full command.
    """

    command: np.ndarray
    load_pressure: np.ndarray
    overlap: tuple[float, float]


def pressure_gain(*, amplitude: float = 0.5, frequency: float = 0.1,
                  params: HydraulicParams | None = None) -> PressureGain:
    """A slow sine of the command with blocked ports; the overlap is where the load pressure starts to change fast,
    on either side."""
    t = np.arange(int(round(1.0 / frequency / STEP))) * STEP
    command = amplitude * np.sin(2 * np.pi * frequency * t)
    bench = Bench(params)
    bench.run(command)  # a first period brings the blocked pressures to the cycle they repeat
    pressure = bench.run(command)
    # In each quarter period where the command leaves zero, the pressure holds (the valve is closed, the ports are
    # blocked; leakage moves it only slowly) until the spool passes the overlap, where it starts to change fast: the
    # overlap is the command at which its rate first exceeds 5 % of the quarter's largest rate.
    n = len(t)
    rate = np.gradient(pressure, STEP)
    edges = []
    for start, sign in ((0, 1.0), (n // 2, -1.0)):
        quarter = sign * rate[start : start + n // 4]
        fast = np.flatnonzero(quarter > 0.05 * quarter.max())
        if quarter.max() <= 0 or not fast.size:
            raise ValueError("the load pressure never moves: the command amplitude does not reach past the overlap")
        edges.append(float(sign * command[start + fast[0]]))
    return PressureGain(command, pressure, (edges[0], edges[1]))
