"""The default 1 kHz scheme against a reference with a 10× finer MuJoCo step and a 20× finer hydraulic step."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj import Simulator
from hyq_mj.experiments import accuracy as v
from hyq_mj.experiments.metrics import nrmse


@pytest.mark.parametrize("scenario", [v.closed_loop_sine, v.open_loop], ids=["closed_loop_sine", "open_loop"])
def test_default_run_matches_the_fine_reference(scenario):
    fast = scenario(Simulator())
    ref = scenario(v.reference_simulator())
    assert nrmse(fast.q, ref.q).max() < 0.01
    assert nrmse(fast.pressures.reshape(-1, 4), ref.pressures.reshape(-1, 4)).max() < 0.02
    # the scenarios really move (more than 17° on each joint) without reaching the joint stops
    assert (ref.q.max(axis=0) - ref.q.min(axis=0)).min() > 0.3
    sim = Simulator()
    assert np.all(ref.q.min(axis=0) > sim.index.joint_range[:, 0] + 0.05)
    assert np.all(ref.q.max(axis=0) < sim.index.joint_range[:, 1] - 0.05)


def test_reference_is_converged():
    """The reference itself moves little when refined again (so it is a fair yardstick)."""
    ref = v.closed_loop_sine(v.reference_simulator(), duration=1.5)
    finer = v.closed_loop_sine(Simulator(timestep=5e-5, hydraulic_substeps=4), duration=1.5)
    assert nrmse(ref.q, finer.q).max() < 0.002
    assert nrmse(ref.pressures.reshape(-1, 4), finer.pressures.reshape(-1, 4)).max() < 0.01  # half the target


def test_nrmse_is_rms_over_range():
    ref = np.array([[0.0], [1.0], [2.0], [3.0]])
    assert nrmse(ref + 0.3, ref)[0] == pytest.approx(0.1)
