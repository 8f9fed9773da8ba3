"""Parameter records: defaults from the paper's Table 1, validation that names the field."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hyq_mj import CylinderParams, FluidParams, FrictionParams, HydraulicParams, SupplyParams, ValveParams


def test_table_1_areas_and_volumes():
    c = CylinderParams()
    assert c.piston_area == pytest.approx(2.01e-4, rel=2e-3)
    assert c.ring_area == pytest.approx(1.23e-4, rel=5e-3)  # Table 1 rounds 1.2252e-4
    # 3/16 in hose, 0.8 m long
    assert c.hose_volume == pytest.approx(math.pi / 4 * (0.1875 * 0.0254) ** 2 * 0.8)
    v_a, v_b = c.chamber_volumes(0.0)
    assert v_a == pytest.approx(c.hose_volume + c.dead_volume)
    assert v_b == pytest.approx(c.hose_volume + c.dead_volume + c.ring_area * c.stroke)


def test_valve_coefficient_from_eq_6():
    v = ValveParams()
    # eq. 6 per metering edge: Q_n at half the two-edge nominal drop
    assert v.flow_coefficient * math.sqrt(2 * 0.5e6) == pytest.approx(8.33e-5)
    lo, hi = v.overlaps[1], v.overlaps[0]
    assert (lo + hi) / 2 == pytest.approx(0.25)
    assert hi / lo - 1 == pytest.approx(0.105, abs=0.01)


@pytest.mark.parametrize(
    "record, field, value",
    [
        (FluidParams, "bulk_modulus", -3e8),
        (CylinderParams, "piston_diameter", 0.0),
        (CylinderParams, "rod_diameter", 0.02),
        (ValveParams, "overlap", 1.5),
        (ValveParams, "spool_frequency", float("nan")),
        (SupplyParams, "pump_flow", -1e-4),
        (SupplyParams, "override", 0.0),
        (FrictionParams, "viscous", -1.0),
    ],
)
def test_bad_value_names_the_field(record, field, value):
    with pytest.raises(ValueError, match=f"{record.__name__}.{field}"):
        record(**{field: value})


def test_static_below_coulomb_is_an_error():
    with pytest.raises(ValueError, match="FrictionParams.static"):
        FrictionParams(coulomb=60.0, static=40.0)


def test_hydraulic_params_checks_types_and_pressures():
    with pytest.raises(TypeError, match="HydraulicParams.valve"):
        HydraulicParams(valve=CylinderParams())
    with pytest.raises(ValueError, match="cracking_pressure"):
        HydraulicParams(supply=SupplyParams(cracking_pressure=5e4))


def test_records_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        FluidParams().bulk_modulus = 1.0


def test_full_force_is_derived_from_the_parameters():
    p = HydraulicParams()
    assert p.full_force(0) == pytest.approx((1.6e7 - 1e5) * math.pi * 0.016**2 / 4)
    knee_bigger = p.with_joint(1, cylinder=CylinderParams(piston_diameter=0.02))
    assert knee_bigger.full_force(1) > knee_bigger.full_force(0) == p.full_force(0)
    lower = dataclasses.replace(p, supply=SupplyParams(cracking_pressure=8e6))
    assert lower.full_force(0) < 0.51 * p.full_force(0)
