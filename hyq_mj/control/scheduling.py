"""Gain scheduling on joint position (paper §4.2): three workspaces, borders with hysteresis, switch counts."""

from __future__ import annotations

import dataclasses

import numpy as np

from hyq_mj.control.paper import OPERATING_POINTS, scaled_table
from hyq_mj.control.pid import PIDGains
from hyq_mj.leg.conventions import model_from_paper


@dataclasses.dataclass(frozen=True)
class Workspaces:
    """Three workspaces along the joint angles, model convention, rad.

    Workspace ``w`` holds while the scheduling angle lies between ``borders[joint][w-1]`` and
    ``borders[joint][w]``; workspaces are numbered as Table 2's rows (0 = PID 1 at the highest angles, 2 = PID 3 at
    the lowest), so each joint's borders are listed in decreasing order. The workspace is left only once the angle has
    passed a border by ``hysteresis``, so a trajectory dithering across a border does not make the gains chatter.

    With ``selector`` a joint index, that joint's angle picks one workspace for both joints (the phase of the cycle,
    the paper's shared areas of Fig. 5); with ``selector=None`` each joint follows its own angle.

    Attributes:
      borders: per joint (hip, knee), the two borders in rad, decreasing.
      gains: per workspace, the PID gains (normalised command per rad), each for (hip, knee).
      hysteresis: rad beyond a border before a switch.
      selector: 0 (hip), 1 (knee) or None.
    """

    borders: tuple[tuple[float, float], tuple[float, float]]
    gains: tuple[PIDGains, PIDGains, PIDGains]
    hysteresis: float = np.radians(2.0)
    selector: int | None = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.hysteresis, (int, float)) and np.isfinite(self.hysteresis) and self.hysteresis >= 0):
            raise ValueError(f"Workspaces.hysteresis must be a finite number >= 0 rad, got {self.hysteresis!r}")
        try:
            borders = np.asarray(self.borders, dtype=float)
        except (TypeError, ValueError):
            borders = np.zeros(0)
        if borders.shape != (2, 2) or not np.all(np.isfinite(borders)):
            raise ValueError(f"Workspaces.borders must be two angles (rad) for each of hip and knee, got {self.borders!r}")
        for j, pair in enumerate(borders):
            if not pair[0] > pair[1]:
                raise ValueError(f"Workspaces.borders[{j}] must be in decreasing order (rad), got {pair.tolist()}")
            if not pair[0] - pair[1] > 2 * self.hysteresis:
                raise ValueError(f"Workspaces.borders[{j}]: the middle workspace is narrower than the hysteresis band")
        object.__setattr__(self, "borders", tuple(tuple(float(b) for b in pair) for pair in borders))
        if len(self.gains) != 3 or not all(isinstance(g, PIDGains) for g in self.gains):
            raise ValueError("Workspaces.gains must be three PIDGains, one per workspace")
        if self.selector not in (0, 1, None):
            raise ValueError(f"Workspaces.selector must be 0 (hip), 1 (knee) or None, got {self.selector!r}")

    @classmethod
    def paper(
        cls,
        gains: tuple[PIDGains, PIDGains, PIDGains] | None = None,
        *,
        hysteresis_deg: float = 2.0,
        selector: int | None = 0,
    ) -> "Workspaces":
        """The paper's three workspaces: borders halfway between Table 2's operating points.

        Hip borders at 75.5° and 53.5°, knee borders at 72.5° and 55° (paper convention). By default the hip angle
        picks the workspace of both joints: along the walking cycle it crosses each border twice. The knee's own
        angle would cross its lower border four times (it flexes to 66° in mid-stance as well as in the swing).
        ``gains`` default to Table 2 times the scale factors.
        """
        points = np.array([model_from_paper(p) for p in OPERATING_POINTS])  # (workspace, joint)
        borders = tuple(tuple(float(b) for b in 0.5 * (points[:-1, j] + points[1:, j])) for j in range(2))
        return cls(borders=borders, gains=scaled_table() if gains is None else gains,
                   hysteresis=float(np.radians(hysteresis_deg)), selector=selector)

    def classify(self, q: np.ndarray) -> np.ndarray:
        """Workspace of each joint (2,) for angles ``q`` (2,) in rad, without hysteresis."""
        own = np.array([int(np.sum(q[j] < np.array(self.borders[j]))) for j in range(2)])
        return own if self.selector is None else np.full(2, own[self.selector])


class GainScheduler:
    """Tracks each joint's workspace with hysteresis and counts the switches across every border.

    Args:
      workspaces: the workspace layout and gains.
    """

    def __init__(self, workspaces: Workspaces) -> None:
        self.workspaces = workspaces
        self.current: np.ndarray | None = None
        self.switches = np.zeros((2, 2), dtype=int)  # [joint, border]

    def reset(self, q: np.ndarray) -> None:
        """Start in the workspaces of ``q`` (rad) and clear the counts."""
        self.current = self.workspaces.classify(np.asarray(q, dtype=float))
        self.switches[:] = 0

    def update(self, q: np.ndarray) -> bool:
        """Move to the workspaces of ``q`` (rad) where a border has been passed by the hysteresis; True on a change."""
        q = np.asarray(q, dtype=float)
        if self.current is None:
            self.reset(q)
            return True
        changed = False
        band = self.workspaces.hysteresis
        selector = self.workspaces.selector
        for j in range(2):
            k = j if selector is None else selector  # the joint whose angle and borders decide
            borders = self.workspaces.borders[k]
            w = self.current[j]
            # borders of workspace w: above it borders[w-1] (if w > 0), below it borders[w] (if w < 2)
            while w > 0 and q[k] > borders[w - 1] + band:
                self.switches[j, w - 1] += 1
                w -= 1
            while w < 2 and q[k] < borders[w] - band:
                self.switches[j, w] += 1
                w += 1
            if w != self.current[j]:
                self.current[j] = w
                changed = True
        return changed

    def gains(self) -> PIDGains:
        """The gains of each joint's current workspace (hip from its workspace, knee from its own)."""
        hip, knee = (self.workspaces.gains[w] for w in self.current)
        return PIDGains(kp=(hip.kp[0], knee.kp[1]), ki=(hip.ki[0], knee.ki[1]), kd=(hip.kd[0], knee.kd[1]))
