"""The paper's controller data: Table 2's gains, their operating points, and the scale factors of §5.

Units. Table 2 prints no units. The gains are read as volts of the ±10 V valve input per radian of error (kp in
V/rad, ki in V/(rad·s), kd in V·s/rad): the datasheet's order-of-magnitude check (valve flow gain, lever arm, a 0.3 s
rise time) fits that reading, and an error in degrees would make the loops 57× weaker. The simulator's command is
normalised (u = V / 10 V), so ``normalised`` divides by 10.
"""

from __future__ import annotations

import numpy as np

from hyq_mj.control.pid import PIDGains
from hyq_mj.hydraulics.valve import ValveParams

FULL_SCALE = ValveParams().full_scale_voltage  # V per unit command
SCALE = (0.30, 0.80)  # hip, knee: the factors applied to Table 2 for the non-linear model and the leg (§5)

# Table 2, in V/rad, V/(rad·s), V·s/rad, rows PID 1, PID 2, PID 3; each gain is (hip, knee)
TABLE_2 = (
    PIDGains(kp=(3.4, 4.0), ki=(2.0, 2.0), kd=(0.0034, 0.002)),
    PIDGains(kp=(4.0, 3.4), ki=(2.0, 2.0), kd=(0.004, 0.002)),
    PIDGains(kp=(5.0, 3.0), ki=(2.0, 2.0), kd=(0.006, 0.002)),
)
# operating points of the linearisations, paper convention (θ_H from the horizontal, θ_K flexion), rad
OPERATING_POINTS = tuple(np.radians(p) for p in ((87.0, 81.0), (64.0, 64.0), (43.0, 46.0)))
CLASSIC = 1  # the row the classic PID uses: PID 2, tuned with the viscous friction (§4.1)

# Table 3: one period of the walking cycle, read as deg, deg·s, deg²·s
TABLE_3 = {
    "pid": {"hip": {"IE": 0.91, "IAE": 17.69, "ISE": 193.07}, "knee": {"IE": -0.38, "IAE": 9.58, "ISE": 63.80}},
    "gain_scheduled": {
        "hip": {"IE": -0.29, "IAE": 16.77, "ISE": 181.18},
        "knee": {"IE": -0.34, "IAE": 9.83, "ISE": 67.15},
    },
}


def normalised(gains: PIDGains, scale: tuple[float, float] = (1.0, 1.0)) -> PIDGains:
    """Gains in volts (V/rad ...) times ``scale`` per joint, as gains on the normalised command (1/rad ...)."""
    return gains.scaled(np.asarray(scale, dtype=float) / FULL_SCALE)


def scaled_table() -> tuple[PIDGains, ...]:
    """Table 2 times the paper's scale factors, normalised: the gains of the paper's experiment."""
    return tuple(normalised(g, SCALE) for g in TABLE_2)

