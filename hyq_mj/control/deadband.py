"""Compensation of the valve's spool overlap by an inverse dead band (paper §5)."""

from __future__ import annotations

import numpy as np

from hyq_mj.hydraulics.valve import ValveParams


class InverseDeadband:
    """Maps a desired opening ``c`` in [-1, 1] to a valve command that cancels the spool overlap.

    For ``|c| > width`` the command is ``±(overlap + (1 - overlap) (|c| - width) / (1 - width))``, with each
    direction's own overlap: the metering edge opens by ``(|c| - width) / (1 - width)``, a slope of about 1. Inside
    ``|c| <= width`` the command runs linearly from 0 to ``±overlap``, i.e. through the closed region only, so the
    map is continuous and the flow gain never exceeds that slope: a jump of ±overlap at ``c = 0`` would make the
    spool chatter, and a band that spreads the opening over a few per cent of ``c`` would make the flow gain steep.

    Args:
      valve: the valve whose overlaps are compensated (use the overlaps you believe, e.g. identified ones), or a
        (hip, knee) pair, for openings of shape (..., 2).
      width: the band around zero, in units of ``c``, where the command only crosses the overlap.
    """

    def __init__(self, valve: ValveParams | tuple[ValveParams, ValveParams], *, width: float = 0.005) -> None:
        if not (isinstance(width, (int, float)) and 0 < width < 1):
            raise ValueError(f"InverseDeadband width must be a number in (0, 1), got {width!r}")
        if isinstance(valve, ValveParams):
            self.overlap_pos, self.overlap_neg = valve.overlaps
        else:  # one valve per joint: openings of shape (..., 2)
            self.overlap_pos, self.overlap_neg = (np.array(o) for o in zip(*(v.overlaps for v in valve)))
        self.width = float(width)

    def __call__(self, c: np.ndarray) -> np.ndarray:
        """Valve commands for desired openings ``c`` (any shape), saturated to [-1, 1]."""
        c = np.clip(np.asarray(c, dtype=float), -1.0, 1.0)
        overlap = np.where(c >= 0, self.overlap_pos, self.overlap_neg)
        magnitude = np.abs(c)
        opening = (magnitude - self.width) / (1.0 - self.width)
        outside = np.sign(c) * (overlap + (1.0 - overlap) * opening)
        return np.where(magnitude > self.width, outside, c * overlap / self.width)
