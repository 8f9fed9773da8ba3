"""Random valve commands in each scene stay finite, warning-free and within 3.5° of the joint ranges; a parameter
set that blows up is an error at the step it does (``scripts/soak.py`` runs 10⁶ steps)."""

from __future__ import annotations

import importlib.util
import pathlib

import numpy as np
import pytest

from hyq_mj import FluidParams, HydraulicParams, Simulator
from hyq_mj.engine import BlowUpError, coupling

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _soak():
    spec = importlib.util.spec_from_file_location("soak", ROOT / "scripts" / "soak.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("scene", ["fixed", "slider"])
def test_random_commands_stay_finite_and_within_the_ranges(scene):
    worst = _soak().soak(scene, 40_000, seed=1)  # BlowUpError on any MuJoCo warning
    assert worst.max() <= 3.5


def test_a_set_that_blows_up_is_an_error_when_it_does(monkeypatch):
    fluid = FluidParams()
    object.__setattr__(fluid, "bulk_modulus", 3e10)  # past the validation: a set the step cannot follow
    monkeypatch.setattr(coupling, "LIMIT", 100.0)  # and past the construction check
    sim = Simulator(params=HydraulicParams(fluid=fluid))
    rng = np.random.default_rng(1)
    u = np.repeat(rng.uniform(-1, 1, (300, 2)), 20, axis=0)
    last_sane = None
    with pytest.raises(BlowUpError, match=r"blew up at t = \d+\.\d+ s: (hip|knee) (chamber [AB] pressure|piston)"):
        for k in range(len(u)):
            sim.step(u[k])
            last_sane = sim.pressures.copy()
    assert last_sane is not None and np.all(np.abs(last_sane) < 1e9)  # the step before was still finite
