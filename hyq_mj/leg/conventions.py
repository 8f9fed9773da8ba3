"""Joint-angle conventions: the model's and the paper's.

Model (``Simulator.q``, the MJCF, the datasheet's cylinder formulas): hip 0 with the femur straight down, positive
swinging back; knee 0 with the leg straight, positive flexing.

Paper (Fig. 3 and 5, Table 2): the hip angle is measured from the horizontal, so the femur hangs straight down at 90°
and the walking cycle of Fig. 5 runs from 31° (femur reaching forward) to 99°; the knee angle is the flexion, as in
the model. Both conventions turn the same way, so tracking errors are the same in both.
"""

from __future__ import annotations

import numpy as np

HIP_OFFSET = np.pi / 2  # rad: paper hip angle minus model hip angle


def paper_from_model(q: np.ndarray) -> np.ndarray:
    """Paper angles (θ_H, θ_K) in rad from model angles (hip, knee) in rad; last axis of size 2."""
    q = np.asarray(q, dtype=float)
    return q + np.array([HIP_OFFSET, 0.0])


def model_from_paper(theta: np.ndarray) -> np.ndarray:
    """Model angles (hip, knee) in rad from paper angles (θ_H, θ_K) in rad; last axis of size 2."""
    theta = np.asarray(theta, dtype=float)
    return theta - np.array([HIP_OFFSET, 0.0])
