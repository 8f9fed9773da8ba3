"""The compiled hydraulic step on its own: blocked ports, the supply, and the plain-Python twin of the kernel."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from hyq_mj import HydraulicParams
from hyq_mj.engine import layout as L
from hyq_mj.engine.kernel import hydraulic_step
from hyq_mj.engine.pack import pack

CLOSED = np.array([0.27665, 0.27675])
X_MID = 0.035


def rig(params: HydraulicParams, *, n_sub: int = 1, h: float = 1e-3):
    """A kernel with both pistons held at mid-stroke (load ports effectively blocked)."""
    packed = pack(params, closed_lengths=CLOSED, substep=h / n_sub)[None]
    state = np.zeros((1, L.STATE_SIZE))
    for j in range(2):
        state[0, j * L.JOINT_STATE + L.PA] = 8e6
        state[0, j * L.JOINT_STATE + L.PB] = 8e6
        state[0, j * L.JOINT_STATE + L.LENGTH] = CLOSED[j] + X_MID
    state[0, L.PS] = params.supply.cracking_pressure
    lengths = (CLOSED + X_MID)[None].copy()
    outs = np.zeros((1, 2)), np.zeros((1, 2))
    warnings = np.zeros((1, 1), dtype=np.int32)

    def step(command, lengths=lengths, kernel=hydraulic_step):
        kernel(state, packed, np.array([command], dtype=float), lengths, h, n_sub, *outs, warnings)

    return state, step


def test_blocked_ports_settle_to_supply_and_tank():
    p = HydraulicParams()
    state, step = rig(p)
    for _ in range(400):
        step([1.0, -1.0])
    s = state[0]
    p_s, p_t = s[L.PS], p.fluid.tank_pressure
    # Hand value: at a blocked port fed by the open edge, the orifice (laminar near zero drop) and the leak P->A
    # balance the leak to tank and the leak across the piston to the other chamber, which sits at tank pressure:
    # (k sqrt(2)/sqrt(dp_t) + G) (p_s - p_a) = (G + C_cp) (p_a - p_t).
    out = p.valve.leakage_conductance + p.cylinder.cross_leakage
    c = p.valve.flow_coefficient * np.sqrt(2) / np.sqrt(p.valve.transition_pressure) + p.valve.leakage_conductance
    drop = out * (p_s - p_t) / (c + out)
    assert p_s - s[L.PA] == pytest.approx(drop, rel=0.02)
    assert s[L.PB] - p_t == pytest.approx(drop, rel=0.02)
    o = L.JOINT_STATE  # knee, spool the other way
    assert p_s - s[o + L.PB] == pytest.approx(drop, rel=0.02)
    assert s[o + L.PA] - p_t == pytest.approx(drop, rel=0.02)
    assert drop < 1e3  # Pa: the ports reach supply and tank pressure


def test_supply_sits_at_the_relief_setting_with_valves_closed():
    p = HydraulicParams()
    state, step = rig(p)
    for _ in range(3000):
        step([0.0, 0.0])
    sup, g, p_t = p.supply, p.valve.leakage_conductance, p.fluid.tank_pressure
    # Hand value (relief well above cracking): Q_P = (P_S - P_Cr)/k_rv + 2 G (P_S - P_T), with the chambers at the
    # leakage balance (P_S + P_T)/2 that 3 s of leakage bring them close to.
    expected = (sup.pump_flow + sup.cracking_pressure / sup.override + 2 * g * p_t) / (1 / sup.override + 2 * g)
    assert state[0, L.PS] == pytest.approx(expected, abs=2e3)
    leak = 2 * g * (state[0, L.PS] - p_t)
    assert state[0, L.RELIEF_FLOW] == pytest.approx(sup.pump_flow - leak, rel=1e-4)


def test_supply_falls_when_demand_exceeds_the_pump():
    """Both pistons driven out at 0.3 m/s with the valves wide open: 1.2e-4 m³/s against a 1.0e-4 m³/s pump."""
    p = HydraulicParams()
    h = 1e-3
    state, step = rig(p)
    for _ in range(200):
        step([0.0, 0.0])
    lengths = (CLOSED + X_MID)[None].copy()
    pressures = []
    for _ in range(60):
        lengths += 0.3 * h
        step([1.0, 1.0], lengths)
        pressures.append(state[0, L.PS])
    assert min(pressures) < p.supply.cracking_pressure - 1e6
    assert state[0, L.RELIEF_FLOW] < 1e-7
    draw = state[0, L.SUPPLY_FLOW] + state[0, L.JOINT_STATE + L.SUPPLY_FLOW]
    assert draw == pytest.approx(2 * 0.3 * p.cylinder.piston_area, rel=0.05)


def _random_drive(kernel_state_path=None):
    """300 steps of random commands and piston motion through the kernel; returns the final state."""
    p = HydraulicParams()
    rng = np.random.default_rng(3)
    state, step = rig(p, n_sub=3)
    lengths = (CLOSED + X_MID)[None].copy()
    for _ in range(300):
        u = rng.uniform(-1, 1, 2)
        lengths += rng.normal(0, 2e-5, (1, 2))
        step(u, lengths.copy())
    return state


def test_compiled_kernel_equals_its_plain_python_twin(tmp_path):
    """The same code run by the interpreter (NUMBA_DISABLE_JIT=1, in a fresh process) gives the same states."""
    compiled = _random_drive()
    out = tmp_path / "plain.npy"
    script = (
        "import sys, numpy as np; sys.path.insert(0, sys.argv[1]); import test_circuit as t; "
        "np.save(sys.argv[2], t._random_drive())"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    done = subprocess.run([sys.executable, "-c", script, str(pathlib.Path(__file__).parent), str(out)], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    np.testing.assert_allclose(compiled, np.load(out), rtol=1e-12, atol=1e-9)
