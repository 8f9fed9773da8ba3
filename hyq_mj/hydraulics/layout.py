"""Column layout of the packed arrays that the compiled kernel works on.

The kernel sees plain float64 arrays, one row per simulation: ``state`` (N, STATE_SIZE), ``params``
(N, PARAM_SIZE). Per-joint blocks repeat for the hip (joint 0) and the knee (joint 1): column
``joint * JOINT_STATE + Z`` is the spool position of that joint. These names are the only place the layout is
written down.
"""

from __future__ import annotations

# --- state, per joint -----------------------------------------------------------------------------------------
Z = 0  # spool position, normalised (1 = nominal opening)
ZD = 1  # spool velocity, 1/s
PA = 2  # piston-side chamber pressure, Pa absolute
PB = 3  # rod-side chamber pressure, Pa absolute
LENGTH = 4  # cylinder (tendon) length at the last hydraulic update, m
VELOCITY = 5  # mean piston speed over the last MuJoCo step, m/s (positive extending)
FLOW_A = 6  # mean net inflow into chamber A over the last step (valve, cross-piston, extra), m³/s
FLOW_B = 7  # the same for chamber B, m³/s
VOLUME_A = 8  # cumulative net inflow volume into chamber A since reset, m³
VOLUME_B = 9  # the same for chamber B, m³
FORCE = 10  # hydraulic force of eq. 12 at the current pressures, N (positive extending)
SUPPLY_FLOW = 11  # mean flow drawn from the supply by this valve over the last step, m³/s
JOINT_STATE = 12

# --- state, shared --------------------------------------------------------------------------------------------
PS = 2 * JOINT_STATE  # supply pressure, Pa absolute
RELIEF_FLOW = PS + 1  # mean relief-valve flow over the last step, m³/s
STATE_SIZE = PS + 2

# --- params, per joint ----------------------------------------------------------------------------------------
KV = 0  # orifice flow coefficient, m³/(s·Pa^0.5)
LEAK = 1  # leakage conductance of each of the four valve paths, m³/(s·Pa)
DP_T = 2  # orifice laminar/turbulent transition pressure, Pa
OV_POS = 3  # overlap, positive spool direction
OV_NEG = 4  # overlap, negative spool direction
PHI = 5  # 4 entries: spool transition matrix over one hydraulic sub-step, row-major
GAMMA = 9  # 2 entries: spool input vector over one hydraulic sub-step
AREA_A = 11  # piston area, m²
AREA_B = 12  # ring area, m²
V0 = 13  # hose + dead volume of each chamber, m³
STROKE = 14  # m
CLOSED_LENGTH = 15  # pin-to-pin length at x = 0, m
CROSS_LEAK = 16  # cross-piston conductance, m³/(s·Pa)
F_COULOMB = 17  # N
F_STATIC = 18  # N
V_STRIBECK = 19  # m/s
JOINT_PARAMS = 20

# --- params, shared -------------------------------------------------------------------------------------------
BETA = 2 * JOINT_PARAMS  # effective bulk modulus, Pa
P_TANK = BETA + 1  # Pa absolute, also the ambient pressure on the rod
P_VAPOUR = BETA + 2  # cavitation clamp, Pa absolute
Q_PUMP = BETA + 3  # m³/s
P_CRACK = BETA + 4  # Pa absolute
K_RELIEF = BETA + 5  # Pa·s/m³
W_RELIEF = BETA + 6  # Pa
V_SUPPLY = BETA + 7  # m³
PARAM_SIZE = BETA + 8
