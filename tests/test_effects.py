"""The extension point: effects that add forces, flows and sensor models."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj import Simulator
from hyq_mj.effects import ChamberLeak, Effect, SensorDelay

from conftest import no_leakage


class ConstantForce(Effect):
    def __init__(self, force):
        self.value = np.asarray(force, dtype=float)

    def force(self, sim):
        return self.value


def test_force_hook_acts_like_an_external_load():
    """A cylinder force F through the hook moves the leg exactly as a joint torque F·dc/dq applied in MuJoCo."""
    with_hook = Simulator(effects=[ConstantForce([200.0, 0.0])])
    by_hand = Simulator()
    for _ in range(300):
        by_hand.data.qfrc_applied[by_hand.index.dof[0]] = 200.0 * by_hand.lever_arm[0]
        with_hook.step([0.0, 0.0])
        by_hand.step([0.0, 0.0])
    np.testing.assert_allclose(with_hook.q, by_hand.q, atol=1e-9)
    assert abs(with_hook.q[0] - Simulator().q[0]) > 1e-5  # it did push


def test_chamber_leak_drains_at_the_hand_computed_rate():
    """A leak G from every chamber to tank, valves closed and without internal leakage: the only inflow is the leak,
    so each chamber's cumulative inflow is -G Σ (p - p_T) dt (implicit in the pressure, as the kernel treats it),
    and all four pressures fall while the leg sags onto the softened oil columns."""
    g = 2e-13
    sim = Simulator(params=no_leakage(), effects=[ChamberLeak(g)])
    sim.reset(np.radians([-30.0, 60.0]))
    p0 = sim.pressures
    leaked = np.zeros((2, 2))
    for _ in range(200):
        sim.step([0.0, 0.0])
        leaked += -g * (sim.pressures - sim.params.fluid.tank_pressure) * 1e-3
    np.testing.assert_allclose(sim.inflow_volumes, leaked, rtol=1e-9)
    assert np.all(sim.pressures < p0 - 1e5)
    base = Simulator(params=no_leakage())
    base.reset(np.radians([-30.0, 60.0]))
    for _ in range(200):
        base.step([0.0, 0.0])
    assert np.abs(base.inflow_volumes).max() == 0.0  # without the effect nothing flows


def test_effect_outputs_are_checked():
    class Wrong(Effect):
        def force(self, sim):
            return [1.0, 2.0, 3.0]

    with pytest.raises(ValueError, match=r"Wrong.force must be finite numbers of shape \(2,\) in N"):
        Simulator(effects=[Wrong()])

    class Bad(Effect):
        def flow(self, sim):
            return np.zeros((2, 2)), np.full((2, 2), np.nan)

    sim = Simulator(effects=[Bad()])
    with pytest.raises(ValueError, match="Bad.flow dq_dp"):
        sim.step([0.0, 0.0])


def test_sensor_delay_must_come_first():
    class Noise(Effect):
        def sense(self, sim, readings):
            return readings

    with pytest.raises(ValueError, match="SensorDelay must come before the sensor effect Noise"):
        Simulator(effects=[Noise(), SensorDelay(3)])
    Simulator(effects=[SensorDelay(3), Noise()])


def test_chamber_leak_rejects_negative_conductance():
    with pytest.raises(ValueError, match="conductance"):
        ChamberLeak(-1.0)


def test_sensor_delay_reports_the_past():
    delay = SensorDelay(5)
    sim = Simulator(effects=[delay])
    truth = []
    for k in range(20):
        sim.step([0.6, -0.6])
        truth.append(sim.truth().q)
        r = sim.readings()
        assert r.time == pytest.approx(sim.time)
        if k >= 5:
            np.testing.assert_array_equal(r.q, truth[k - 5])
    sim.reset()
    np.testing.assert_array_equal(sim.readings().q, sim.q)


def test_effects_must_be_effects():
    with pytest.raises(TypeError, match="Effect"):
        Simulator(effects=[object()])


def test_unused_hooks_are_not_called():
    class OnlySense(Effect):
        def sense(self, sim, readings):
            return readings

    sim = Simulator(effects=[OnlySense()])
    sim.step([0.0, 0.0])  # force/flow raise NotImplementedError if called
