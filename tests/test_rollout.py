"""``rollout``'s compiled recorder against the engine's own read-outs (the plain reference), step by step."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj.engine import effects as fx
from hyq_mj.engine import layout as L
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rollout import FIELDS, Recorder, _record, rollout


def _readouts(e: Engine) -> dict[str, np.ndarray]:
    """Every field of a trajectory's sample, read from the engine's properties (what the recorder must copy)."""
    return {"time": e.time, "command": e.command, "q": e.q, "dq": e.dq, "pressures": e.chambers(L.PA, L.PB),
            "supply_pressure": e.state[:, L.PS], "spool": e.field(L.Z), "hydraulic_force": e.field(L.FORCE),
            "cylinder_force": e.cylinder_force, "piston_velocity": e.field(L.VELOCITY),
            "chamber_flows": e.chambers(L.FLOW_A, L.FLOW_B), "relief_flow": e.state[:, L.RELIEF_FLOW],
            "qpos": e.qpos}


@pytest.mark.parametrize("scene, nsim", [("fixed", 1), ("slider", 1), ("slider", 3)])
def test_every_recorded_sample_is_the_engines_state_after_that_step(scene, nsim):
    effects = [(), (fx.ExternalLeakage(conductance=((1e-13, 0.0), (0.0, 0.0))),), (fx.PayloadMass(mass=1.0),)]
    e = Engine(scene, nsim, effects=effects[:nsim] if nsim > 1 else ())
    rng = np.random.default_rng(4)
    steps = 40
    rec = Recorder(e, steps)
    expected = []
    for k in range(steps):
        e.step(rng.uniform(-1.0, 1.0, (nsim, 2)))
        rec.record(k)
        expected.append({name: np.array(value) for name, value in _readouts(e).items()})  # copies
    traj = rec.trajectory()
    assert set(FIELDS) == set(traj.__dataclass_fields__)
    for name in FIELDS:
        want = np.stack([x[name] for x in expected], axis=1)
        got = getattr(traj, name)
        assert got.shape == want.shape, name
        np.testing.assert_array_equal(got, want, err_msg=name)
    assert np.ptp(traj.q[:, :, 0]) > 0 and np.ptp(traj.pressures) > 0  # the leg moved: the test compares something


def test_the_compiled_recorder_equals_its_plain_python_form():
    e = Engine("slider", 2)
    commands = np.random.default_rng(5).uniform(-1.0, 1.0, (2, 25, 2))
    fast = rollout(commands, engine=e)
    e.reset()
    rec = Recorder(e, 25)
    for k in range(25):
        e.command[:] = commands[:, k]
        e.advance()
        _record.py_func(k, e._time, e.command, e._qpos, e._qvel, e.state, e._ctrl, rec._qadr, rec._dofadr,
                        *rec._out)
    plain = rec.trajectory()
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(fast, name), getattr(plain, name), err_msg=name)
