"""Ten seconds of random valve commands in both scenes: no MuJoCo warning, no NaN, pressures in range, and the
same seed gives the same trajectory bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj import Simulator
from hyq_mj.leg import scenes as model


def random_run(scene: str, seed: int, seconds: float = 10.0) -> tuple[Simulator, np.ndarray]:
    """Commands uniform in [-1.2, 1.2] (beyond ±1 saturates), held for 20 ms; returns the state trace."""
    sim = Simulator(scene)
    rng = np.random.default_rng(seed)
    trace = np.empty((int(seconds * 1000), sim.model.nq + 5))
    u = np.zeros(2)
    for k in range(trace.shape[0]):
        if k % 20 == 0:
            u = rng.uniform(-1.2, 1.2, 2)
        sim.step(u)
        trace[k, : sim.model.nq] = sim.data.qpos
        trace[k, sim.model.nq : sim.model.nq + 4] = sim.pressures.ravel()
        trace[k, -1] = sim.supply_pressure
    return sim, trace


@pytest.mark.parametrize("scene", model.SCENES)
def test_random_commands_are_stable_and_deterministic(scene):
    sim, trace = random_run(scene, seed=7)
    warnings = {mujocoWarning: w.number for mujocoWarning, w in enumerate(sim.data.warning) if w.number}
    assert not warnings, f"MuJoCo warnings (index: count): {warnings}"
    assert np.all(np.isfinite(trace))
    pressures = trace[:, sim.model.nq :]
    assert pressures.min() >= sim.params.fluid.vapour_pressure
    assert pressures.max() < 3 * sim.params.supply.cracking_pressure  # inertial spikes stay bounded
    lo, hi = sim.index.joint_range[:, 0], sim.index.joint_range[:, 1]
    q = trace[:, sim.index.qpos]
    # the stops hold (soft constraints: a fast impact penetrates a few degrees, see models/hyq_leg/README.md)
    assert np.all(q > lo - np.radians(4)) and np.all(q < hi + np.radians(4))
    _, again = random_run(scene, seed=7)
    assert np.array_equal(trace, again)  # bit for bit
