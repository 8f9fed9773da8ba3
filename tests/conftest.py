"""Shared fixtures: simulators are cheap to build (the model compiles in milliseconds once the kernel is cached)."""

from __future__ import annotations

import dataclasses

import pytest

from hyq_mj import HydraulicParams, Simulator


@pytest.fixture
def sim() -> Simulator:
    return Simulator("fixed")


def no_leakage() -> HydraulicParams:
    """Default parameters with the valve's and the piston's leakage switched off."""
    p = HydraulicParams()
    return dataclasses.replace(
        p, valve=dataclasses.replace(p.valve, leakage_flow=0.0), cylinder=dataclasses.replace(p.cylinder, cross_leakage=0.0)
    )
