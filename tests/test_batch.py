"""Batched rollouts against single simulators, with per-simulation parameters."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hyq_mj import FluidParams, FrictionParams, HydraulicParams, Simulator
from hyq_mj.engine.batch import BatchSimulator
from hyq_mj.engine.effects import PayloadMass as Payload


def _variants() -> tuple[list[HydraulicParams], np.ndarray]:
    base = HydraulicParams()
    params = [
        base,
        dataclasses.replace(base, fluid=FluidParams(bulk_modulus=1.0e9)),
        dataclasses.replace(base, friction=FrictionParams(viscous=900.0, coulomb=30.0, static=60.0)),
        dataclasses.replace(base, cylinder=dataclasses.replace(base.cylinder, moving_mass=0.3)),
    ]
    return params, np.array([0.0, 0.5, 0.0, 1.5])


@pytest.mark.parametrize("scene", ["fixed", "slider"])
def test_batch_equals_single_runs_with_their_parameters(scene):
    params, payload = _variants()
    n = len(params)
    q0 = np.radians([[-30.0, 60.0], [-20.0, 70.0], [-40.0, 50.0], [-30.0, 80.0]])
    batch = BatchSimulator(scene, n, params=params, payload=payload, nthread=2)
    batch.reset(q0)
    singles = [Simulator(scene, p, effects=[Payload(m)] if m else ()) for p, m in zip(params, payload)]
    for sim, q in zip(singles, q0):
        sim.reset(q)
    rng = np.random.default_rng(11)
    for k in range(600):
        u = rng.uniform(-0.6, 0.6, (n, 2)) if k % 20 == 0 else u
        batch.step(u)
        for i, sim in enumerate(singles):
            sim.step(u[i])
    for i, sim in enumerate(singles):
        np.testing.assert_allclose(batch.q[i], sim.q, atol=1e-12, rtol=0)
        np.testing.assert_allclose(batch.dq[i], sim.dq, atol=1e-12, rtol=0)
        np.testing.assert_allclose(batch.pressures[i], sim.pressures, atol=1e-12 * 1e7, rtol=0)  # Pa: 1e-12 relative
        np.testing.assert_allclose(batch.supply_pressure[i], sim.supply_pressure, atol=1e-5, rtol=0)
    # the parameters made a difference
    assert np.ptp(batch.q[:, 0]) > 1e-3


def test_batch_equals_single_runs_after_a_second_reset_with_velocities():
    params, payload = _variants()
    batch = BatchSimulator("slider", 4, params=params, payload=payload, nthread=1)
    singles = [Simulator("slider", p, effects=[Payload(m)] if m else ()) for p, m in zip(params, payload)]
    for _ in range(300):  # a first episode, so that the second starts from a used state
        batch.step([0.4, -0.4])
        for sim in singles:
            sim.step([0.4, -0.4])
    q0, dq0 = np.radians([-25.0, 65.0]), np.array([0.3, -0.2])
    batch.reset(q0, dq0)
    for sim in singles:
        sim.reset(q0, dq0)
    for _ in range(400):
        batch.step([0.3, 0.2])  # one command broadcast to all
        for sim in singles:
            sim.step([0.3, 0.2])
    for i, sim in enumerate(singles):
        np.testing.assert_allclose(batch.q[i], sim.q, atol=1e-12, rtol=0)
        np.testing.assert_allclose(batch.pressures[i], sim.pressures, atol=1e-5, rtol=0)


def test_one_command_for_all_and_bad_commands():
    batch = BatchSimulator(nsim=3, nthread=1)
    batch.step([0.5, -0.5])
    assert np.ptp(batch.q, axis=0).max() == 0.0  # identical simulations, identical commands
    with pytest.raises(ValueError, match="finite valve commands"):
        batch.step(np.full((3, 2), np.nan))
    with pytest.raises(ValueError, match=r"shape \(2,\) or \(3, 2\)"):
        batch.step(np.zeros((2, 2)))


def test_bad_batch_arguments():
    with pytest.raises(ValueError, match="nsim"):
        BatchSimulator(nsim=0)
    with pytest.raises(ValueError, match="sequence of nsim = 2"):
        BatchSimulator(nsim=2, params=[HydraulicParams()])
    with pytest.raises(ValueError, match="payload"):
        BatchSimulator(nsim=2, payload=[-1.0, 0.0])
    with pytest.raises(ValueError, match="nthread"):
        BatchSimulator(nsim=2, nthread=1.5)
    batch = BatchSimulator(nsim=2, nthread=1)
    with pytest.raises(ValueError, match=r"q must be finite numbers of shape \(2,\) or \(2, 2\)"):
        batch.reset(np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"q\[1\] \(knee\) of row 1"):
        batch.reset(np.radians([[-30.0, 60.0], [-30.0, 0.0]]))


def test_reset_per_row_with_pressures_and_spools_equals_single_runs():
    q0 = np.radians([[-30.0, 60.0], [-10.0, 90.0]])
    p0 = np.array([[[6e6, 9e6], [7e6, 8e6]], [[5e6, 1e7], [8e6, 6e6]]])
    z0 = np.array([[0.3, -0.2], [-0.4, 0.1]])
    zd0 = np.array([[5.0, 0.0], [0.0, -3.0]])
    batch = BatchSimulator(nsim=2, nthread=1)
    batch.reset(q0, pressures=p0, spool=z0, spool_velocity=zd0)
    singles = []
    for i in range(2):
        sim = Simulator()
        sim.engine.reset(q0[i], pressures=p0[i], spool=z0[i], spool_velocity=zd0[i])
        singles.append(sim)
    np.testing.assert_array_equal(batch.pressures, p0)
    np.testing.assert_array_equal(batch.spool, z0)
    for _ in range(300):
        batch.step([0.2, -0.2])
        for sim in singles:
            sim.step([0.2, -0.2])
    for i, sim in enumerate(singles):
        np.testing.assert_allclose(batch.q[i], sim.q, atol=1e-12, rtol=0)
        np.testing.assert_allclose(batch.pressures[i], sim.pressures, atol=1e-5, rtol=0)
    with pytest.raises(ValueError, match="spool must lie within"):
        batch.reset(spool=[[0.0, 0.0], [2.0, 0.0]])


def test_every_read_out_of_the_single_simulator_with_a_leading_axis():
    names = [n for n in dir(Simulator) if isinstance(getattr(Simulator, n), property)]
    batch = BatchSimulator(nsim=2, nthread=1)
    sims = [Simulator(), Simulator()]
    q0 = np.radians([[-30.0, 60.0], [-10.0, 80.0]])
    batch.reset(q0)
    for sim, q in zip(sims, q0):
        sim.reset(q)
    for _ in range(50):
        batch.step([[0.3, -0.2], [-0.3, 0.4]])
        sims[0].step([0.3, -0.2])
        sims[1].step([-0.3, 0.4])
    missing = [n for n in names if not hasattr(BatchSimulator, n)]
    assert not missing, missing
    assert batch.hydraulics == (sims[0].hydraulics, sims[1].hydraulics)
    for name in names:
        if name == "hydraulics":
            continue
        for i, sim in enumerate(sims):
            np.testing.assert_allclose(np.asarray(getattr(batch, name))[i], getattr(sim, name), rtol=1e-12,
                                       atol=1e-9, err_msg=name)
