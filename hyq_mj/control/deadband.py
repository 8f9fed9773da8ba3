"""Compensation of the valve's spool overlap by an inverse dead band (paper §5)."""

from __future__ import annotations

import numpy as np

from hyq_mj.hydraulics.valve import ValveParams


class InverseDeadband:
    """Maps a desired opening ``c`` in [-1, 1] to the valve command that produces it in steady state.

    Outside a small band ``|c| > width`` the command is ``±(overlap + (1 - overlap) |c|)``, with each direction's own
    overlap, so that the metering edge opens by ``|c|``. Inside the band the command is linear through zero and
    continuous, which avoids the valve chatter that a jump of ±overlap at ``c = 0`` would cause.

    Args:
      valve: the valve whose overlaps are compensated (use the overlaps you believe, e.g. identified ones).
      width: the linear band around zero, in units of ``c``.
    """

    def __init__(self, valve: ValveParams, *, width: float = 0.02) -> None:
        if not 0 < width < 1:
            raise ValueError(f"width must lie in (0, 1), got {width!r}")
        self.overlap_pos, self.overlap_neg = valve.overlaps
        self.width = float(width)

    def __call__(self, c: np.ndarray) -> np.ndarray:
        """Valve commands for desired openings ``c`` (any shape), saturated to [-1, 1]."""
        c = np.clip(np.asarray(c, dtype=float), -1.0, 1.0)
        overlap = np.where(c >= 0, self.overlap_pos, self.overlap_neg)
        outside = np.sign(c) * (overlap + (1.0 - overlap) * np.abs(c))
        edge = overlap + (1.0 - overlap) * self.width
        inside = c * edge / self.width
        return np.where(np.abs(c) > self.width, outside, inside)
