"""The 4-way proportional valve: spool dynamics, overlap, orifice flows (paper eq. 5-9) and internal leakage."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from hyq_mj import _validate
from hyq_mj._jit import jit


@dataclasses.dataclass(frozen=True)
class ValveParams:
    """Wandfluh WDP-F-A03 4-way proportional valve, SI units.

    The command ``u`` in [-1, 1] is the solenoid input voltage divided by ``full_scale_voltage``; the spool position
    ``z`` is normalised so that ``|z| = 1`` is the nominal opening z_n of eq. 8-9. ``z > 0`` connects P to A (piston
    side, the cylinder extends) and B to T.

    Attributes:
      nominal_flow: Q_n in m³/s through one metering edge at ``nominal_pressure_drop`` (paper Table 1: 8.33e-5,
        i.e. 5 l/min, the datasheet's nominal flow).
      nominal_pressure_drop: pressure drop in Pa over the *two* metering edges (P->A->B->T) at which
        ``nominal_flow`` is rated (paper Table 1: 1.0e6). Each edge takes half of it.
      spool_frequency: natural frequency of the spool-solenoid second-order model in Hz (paper Table 1: 35).
      spool_damping: its damping ratio (estimate: 0.7, which puts the -3 dB point of the spool at its natural
        frequency, as the measured 35 Hz pressure cut-off of paper §5 suggests).
      overlap: spool overlap as a fraction of the spool travel (JSCE11 §6: 25 %); the valve is closed for
        ``|z| < overlap``.
      overlap_asymmetry: relative difference between the overlaps of the two spool directions (ICRA10 Fig. 4:
        about 10 %; negative where the negative direction's is the larger). The positive direction gets ``overlap * (1 + asymmetry/2)``, the negative
        ``overlap * (1 - asymmetry/2)``.
      leakage_flow: internal leakage P->T of the centred valve, m³/s, at ``leakage_pressure`` (estimate: 5 cm³/min,
        a fifth of THESIS Table 4.7's bound of 25 cm³/min at 21 MPa; see the model README).
      leakage_pressure: the pressure difference in Pa at which ``leakage_flow`` is rated (THESIS Table 4.7: 2.1e7).
      transition_pressure: pressure drop in Pa below which the orifice law turns from turbulent (square root) to
        laminar (linear), keeping the flow derivative finite at zero pressure drop (estimate: 5.0e4).
      full_scale_voltage: solenoid input in V that corresponds to ``u = 1`` (datasheet: a ±10 V input).
    """

    nominal_flow: float = 8.33e-5
    nominal_pressure_drop: float = 1.0e6
    spool_frequency: float = 35.0
    spool_damping: float = 0.7
    overlap: float = 0.25
    overlap_asymmetry: float = 0.10
    leakage_flow: float = 5e-6 / 60.0
    leakage_pressure: float = 2.1e7
    transition_pressure: float = 5.0e4
    full_scale_voltage: float = 10.0

    def __post_init__(self) -> None:
        _validate.positive(self, "nominal_flow", "m³/s")
        _validate.positive(self, "nominal_pressure_drop", "Pa")
        _validate.positive(self, "spool_frequency", "Hz")
        _validate.positive(self, "spool_damping", "(damping ratio)")
        _validate.in_range(self, "overlap", 0.0, 0.9, "(fraction of spool travel)")
        _validate.in_range(self, "overlap_asymmetry", -0.999, 1.0, "(relative)")
        if max(self.overlaps) >= 1.0:
            raise ValueError(
                f"ValveParams.overlap ({self.overlap!r}) with ValveParams.overlap_asymmetry "
                f"({self.overlap_asymmetry!r}) puts one direction's overlap at or beyond the full spool travel"
            )
        _validate.non_negative(self, "leakage_flow", "m³/s")
        _validate.positive(self, "leakage_pressure", "Pa")
        _validate.positive(self, "transition_pressure", "Pa")
        _validate.positive(self, "full_scale_voltage", "V")

    @property
    def flow_coefficient(self) -> float:
        """k_vp of eq. 6 for one metering edge, m³/(s·Pa^0.5): Q_n / sqrt(2 · ΔP_n/2)."""
        return self.nominal_flow / math.sqrt(2.0 * 0.5 * self.nominal_pressure_drop)

    @property
    def leakage_conductance(self) -> float:
        """Laminar conductance of each of the four leakage paths (P->A, A->T, P->B, B->T), m³/(s·Pa).

        With all four equal, the centred valve with blocked ports leaks ``G · ΔP`` from P to T.
        """
        return self.leakage_flow / self.leakage_pressure

    @property
    def overlaps(self) -> tuple[float, float]:
        """(positive-direction, negative-direction) overlap as fractions of the spool travel."""
        half = 0.5 * self.overlap_asymmetry
        return self.overlap * (1.0 + half), self.overlap * (1.0 - half)

    def spool_transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order-hold discretisation of the spool over ``dt`` seconds.

        Returns ``(phi, gamma)``, shapes (2, 2) and (2,), with ``[z, dz/dt](t+dt) = phi @ [z, dz/dt](t) + gamma * u``
        for a command ``u`` held over the interval.
        """
        w = 2.0 * math.pi * self.spool_frequency
        a = np.array([[0.0, 1.0], [-w * w, -2.0 * self.spool_damping * w]])
        b = np.array([0.0, w * w])
        aug = np.zeros((3, 3))
        aug[:2, :2] = a * dt
        aug[:2, 2] = b * dt
        result = scipy.linalg.expm(aug)
        return result[:2, :2].copy(), result[:2, 2].copy()


@jit
def openings(z: float, overlap_pos: float, overlap_neg: float) -> tuple[float, float]:
    """Metering-edge openings for spool position ``z``: ``(a_pos, a_neg)``, each in [0, 1].

    ``a_pos`` opens P->A and B->T, ``a_neg`` opens P->B and A->T. Inside the overlap both are zero; beyond it the
    opening grows linearly and reaches 1 at ``|z| = 1`` (the nominal opening); the flow saturates there.
    """
    a_pos = (z - overlap_pos) / (1.0 - overlap_pos)
    a_neg = (-z - overlap_neg) / (1.0 - overlap_neg)
    return min(max(a_pos, 0.0), 1.0), min(max(a_neg, 0.0), 1.0)


@jit
def orifice_flow(k: float, opening: float, dp: float, dp_transition: float) -> tuple[float, float]:
    """Flow through one metering edge (eq. 8-9) and its derivative with respect to the pressure drop.

    ``Q = k · opening · sqrt(2) · dp / (dp² + dp_t²)^(1/4)``: ``k · opening · sqrt(2|dp|) · sign(dp)`` for
    ``|dp| >> dp_t`` (turbulent, eq. 8-9), linear in ``dp`` for ``|dp| << dp_t`` (laminar), smooth everywhere.

    Args:
      k: flow coefficient k_vp in m³/(s·Pa^0.5).
      opening: normalised opening z/z_n in [0, 1].
      dp: pressure drop across the edge in Pa (upstream minus downstream).
      dp_transition: the transition pressure dp_t in Pa.

    Returns:
      ``(Q, dQ/d(dp))`` in m³/s and m³/(s·Pa). ``Q`` has the sign of ``dp``: an edge never pumps.
    """
    s = dp * dp + dp_transition * dp_transition
    root = math.sqrt(math.sqrt(s))  # s^(1/4)
    c = k * opening * math.sqrt(2.0)
    return c * dp / root, c * (0.5 * dp * dp + dp_transition * dp_transition) / (s * root)


@jit
def valve_flows(k: float, leak: float, dp_transition: float, a_pos: float, a_neg: float, p_s: float, p_a: float,
                p_b: float, p_t: float) -> tuple[float, float, float, float, float, float, float, float]:
    """The four metering edges of the 4-way valve: each a turbulent orifice (``orifice_flow``) in parallel with the
    laminar leakage ``leak`` of its path, the one statement of the valve's flows for the kernel and the linear model.

    Args:
      k: flow coefficient, m³/(s·Pa^0.5); leak: leakage conductance of each path, m³/(s·Pa);
      dp_transition: Pa; a_pos, a_neg: edge openings (``openings``); p_s, p_a, p_b, p_t: supply, chamber A,
      chamber B and tank pressures, Pa absolute.

    Returns:
      ``(q_PA, q_AT, q_PB, q_BT, g_PA, g_AT, g_PB, g_BT)``: the flows P->A, A->T, P->B, B->T (m³/s, positive in
      that direction) and their derivatives with respect to each edge's pressure drop (m³/(s·Pa)). Chamber A gains
      ``q_PA - q_AT``, chamber B ``q_PB - q_BT``, the supply loses ``q_PA + q_PB``.
    """
    q_pa, g_pa = orifice_flow(k, a_pos, p_s - p_a, dp_transition)
    q_at, g_at = orifice_flow(k, a_neg, p_a - p_t, dp_transition)
    q_pb, g_pb = orifice_flow(k, a_neg, p_s - p_b, dp_transition)
    q_bt, g_bt = orifice_flow(k, a_pos, p_b - p_t, dp_transition)
    return (q_pa + leak * (p_s - p_a), q_at + leak * (p_a - p_t), q_pb + leak * (p_s - p_b), q_bt + leak * (p_b - p_t),
            g_pa + leak, g_at + leak, g_pb + leak, g_bt + leak)
