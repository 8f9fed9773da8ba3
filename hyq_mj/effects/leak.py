"""External leakage from the cylinder chambers to tank (worn rod seal, a bleed)."""

from __future__ import annotations

import numpy as np

from typing import TYPE_CHECKING

from hyq_mj.effects.base import Effect

if TYPE_CHECKING:
    from hyq_mj.simulator import Simulator


class ChamberLeak(Effect):
    """Laminar leakage from each chamber to tank: ``q = -G (p - p_T)``.

    Args:
      conductance: (2, 2) conductances [joint, chamber A/B] in m³/(s·Pa), or one number for all four; >= 0.
    """

    def __init__(self, conductance: float | np.ndarray) -> None:
        try:
            g = np.broadcast_to(np.asarray(conductance, dtype=float), (2, 2)).copy()
        except (TypeError, ValueError):
            g = np.full((2, 2), np.nan)
        if not np.all(np.isfinite(g)) or np.any(g < 0):
            raise ValueError(f"ChamberLeak conductance must be one number or a (2, 2) array [joint, A/B], finite and "
                             f">= 0 m³/(s·Pa), got {conductance!r}")
        self.conductance = g

    def flow(self, sim: "Simulator") -> tuple[np.ndarray, np.ndarray]:
        p_t = sim.params.fluid.tank_pressure
        return -self.conductance * (sim.pressures - p_t), -self.conductance
