"""The datasheet's law-of-cosines formulas for the triangular cylinder mounting (IROS10 eq. 1-5).

The simulator never uses these: the MJCF's cylinder tendons are the geometry. They are here to check the model
against its source (``tests/test_geometry.py``) and to document it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class Mounting:
    """One cylinder's mounting triangle (THESIS Table 6.1), lengths in m, angles in rad.

    Attributes:
      a: joint axis to the far pin, m.
      b: joint axis to the near pin (the crank), m.
      eps1: ε_1, rad.
      eps2: ε_2, rad.
      law: ``"sin"`` for the hip (c² = a² + b² + 2ab sin(q + ε1 + ε2)), ``"cos"`` for the knee
        (c² = a² + b² + 2ab cos(q + ε1 + ε2)).
    """

    a: float
    b: float
    eps1: float
    eps2: float
    law: str

    def length(self, q: np.ndarray) -> np.ndarray:
        """Pin-to-pin length c(q), m, for joint angles ``q`` in rad (any shape)."""
        return np.sqrt(self.a**2 + self.b**2 + 2 * self.a * self.b * self._trig(q))

    def lever_arm(self, q: np.ndarray) -> np.ndarray:
        """Signed lever arm dc/dq, m/rad; its magnitude is the L of IROS10 eq. 3-5."""
        phase = np.asarray(q) + self.eps1 + self.eps2
        derivative = np.cos(phase) if self.law == "sin" else -np.sin(phase)
        return self.a * self.b * derivative / self.length(q)

    def _trig(self, q: np.ndarray) -> np.ndarray:
        phase = np.asarray(q) + self.eps1 + self.eps2
        return np.sin(phase) if self.law == "sin" else np.cos(phase)


HIP = Mounting(a=0.3044, b=0.0377, eps1=math.radians(6.03), eps2=math.radians(24.0), law="sin")
KNEE = Mounting(a=0.3041, b=0.0390, eps1=math.radians(9.46), eps2=math.radians(-20.0), law="cos")
JOINT_RANGE = np.radians([[-70.0, 50.0], [20.0, 140.0]])  # IROS10 Table I, rad
JOINT_RANGE.flags.writeable = False
