"""Operating conditions of a recording, sample by sample: where the residuals are mapped.

Each condition is a (T,) mask from the measured signals (smoothed with ``signals.smooth``) and the spool from the
command history: per joint a velocity reversal, the valve inside its overlap, a hold at rest, low chamber
pressure, high flow demand, high acceleration; for the leg, low supply pressure. Joint position and supply pressure
are mapped in bins instead (``bins``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hyq_mj.compare.signals import smooth
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.recordings.base import Recording

JOINTS = ("hip", "knee")
REVERSAL_SPEED = 0.05  # rad/s: a reversal is a sign change between speeds above this on both sides ...
REVERSAL_SPAN = 0.03  # s: ... within this long, marked over this long around the crossing
REST_SPEED = 0.01  # rad/s: a joint slower than this with its valve closed holds at rest
LOW_PRESSURE = 1.0e6  # Pa absolute: a chamber below this is at low pressure (air release, cavitation near)
FLOW_DEMAND = 0.25  # the piston's displacement flow above this fraction of the valve's nominal flow is high demand
HIGH_ACCELERATION = 50.0  # rad/s²
LOW_SUPPLY = 0.9  # the supply below this fraction of the relief valve's cracking pressure is low


@dataclasses.dataclass(frozen=True)
class Conditions:
    """The operating conditions of a recording.

    Attributes:
      masks: name -> (T,) bool, e.g. ``"knee: valve inside its overlap"``.
      position: (T, 2) smoothed joint angles, rad (mapped in bins).
      supply: (T,) supply pressure, Pa (measured, or the replay's), or None.
    """

    masks: dict[str, np.ndarray]
    position: np.ndarray
    supply: np.ndarray | None

    def present(self, sl: slice, *, at_least: float = 0.1) -> dict[str, float]:
        """The conditions holding over at least ``at_least`` of the samples ``sl``, with their fractions."""
        out = {}
        for name, mask in self.masks.items():
            fraction = float(np.mean(mask[sl])) if mask[sl].size else 0.0
            if fraction >= at_least:
                out[name] = fraction
        return out


def reversals(dq: np.ndarray, *, speed: float = REVERSAL_SPEED, span: int = 30) -> np.ndarray:
    """(T,) samples within ``span`` samples of a velocity reversal of ``dq`` (T,): a sign change between speeds
    above ``speed`` on either side within ``span`` samples."""
    out = np.zeros(dq.size, dtype=bool)
    sign = np.sign(dq)
    for k in np.flatnonzero(sign[1:] * sign[:-1] < 0) + 1:
        before = dq[max(0, k - span) : k]
        after = dq[k : k + span]
        if before.size and after.size and np.max(np.abs(before)) > speed and np.max(np.abs(after)) > speed:
            out[max(0, k - span // 2) : k + span // 2] = True
    return out


def conditions(recording: Recording, params: HydraulicParams, spool: np.ndarray, lever: np.ndarray, *,
               pressures: np.ndarray | None = None, supply: np.ndarray | None = None) -> Conditions:
    """The operating conditions of ``recording``.

    Args:
      recording: the recording.
      params: the model's parameters (overlaps, areas, nominal flow, relief setting).
      spool: (T, 2) spool positions from the command history, normalised.
      lever: (T, 2) the cylinders' lever arms, m/rad.
      pressures: (T, 2, 2) chamber pressures to judge low pressure by where the recording has none (the replay's).
      supply: (T,) supply pressure where the recording has none (the replay's), Pa.
    """
    dt = float(np.median(np.diff(recording.time)))
    q = smooth(recording.q)
    dq = smooth(recording.q, deriv=1)
    ddq = smooth(recording.q, deriv=2)
    p = recording.pressures if recording.pressures is not None else pressures
    ps = recording.supply_pressure if recording.supply_pressure is not None else supply
    span = max(2, int(round(REVERSAL_SPAN / dt)))
    masks: dict[str, np.ndarray] = {}
    for j, joint in enumerate(JOINTS):
        valve, cyl = params.valves[j], params.cylinders[j]
        ov_pos, ov_neg = valve.overlaps
        z = spool[:, j]
        closed = (z <= ov_pos) & (z >= -ov_neg)
        masks[f"{joint}: velocity reversal"] = reversals(dq[:, j], span=span)
        masks[f"{joint}: valve inside its overlap"] = closed
        masks[f"{joint}: hold at rest"] = closed & (np.abs(dq[:, j]) < REST_SPEED)
        if p is not None:
            masks[f"{joint}: low chamber pressure"] = np.min(p[:, j], axis=1) < LOW_PRESSURE
        demand = np.abs(lever[:, j] * dq[:, j]) * cyl.piston_area
        masks[f"{joint}: high flow demand"] = demand > FLOW_DEMAND * valve.nominal_flow
        masks[f"{joint}: high acceleration"] = np.abs(ddq[:, j]) > HIGH_ACCELERATION
    if ps is not None:
        masks["low supply pressure"] = ps < LOW_SUPPLY * params.supply.cracking_pressure
    return Conditions(masks=masks, position=q, supply=None if ps is None else np.asarray(ps, dtype=float))


def bins(values: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(edges (count + 1,), index (T,)) of ``count`` equal bins over the range of ``values`` (T,)."""
    lo, hi = float(np.min(values)), float(np.max(values))
    if hi <= lo:
        hi = lo + 1e-12
    edges = np.linspace(lo, hi, count + 1)
    return edges, np.clip(np.digitize(values, edges[1:-1]), 0, count - 1)
