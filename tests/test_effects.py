"""Effects as parameter records: null values, hand-worked laws, per-joint action, stability, bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hyq_mj import HydraulicParams, Simulator
from hyq_mj.engine.batch import BatchSimulator
from hyq_mj.engine import effects as fx
from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.sensors import delayed
from hyq_mj.engine.kernel import hydraulic_step
from hyq_mj.engine.pack import build_row, pack
from hyq_mj.engine.rollout import rollout
from hyq_mj.hydraulics.fluid import entrained_air_bulk_modulus
from hyq_mj.hydraulics.friction import dry_friction_level, lugre_step

from conftest import no_leakage

Q0 = np.radians([-30.0, 60.0])


def _random_commands(steps: int, seed: int, scale: float = 0.6) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-scale, scale, (steps // 20 + 1, 2)), 20, axis=0)[:steps]


def _run(sim: Simulator, u: np.ndarray) -> np.ndarray:
    out = []
    for k in range(len(u)):
        sim.step(u[k])
        out.append(np.concatenate([sim.q, sim.dq, sim.pressures.ravel() * 1e-7, [sim.supply_pressure * 1e-7]]))
    return np.array(out)


@pytest.mark.parametrize("name", sorted(fx.EFFECTS))
def test_every_effect_at_its_null_value_is_the_plain_simulator(name):
    u = _random_commands(400, 5)
    plain, nulled = Simulator(), Simulator(effects=[fx.EFFECTS[name].null()])
    plain.reset(Q0)
    nulled.reset(Q0)
    np.testing.assert_allclose(_run(nulled, u), _run(plain, u), atol=1e-12, rtol=0)


def _effect_sets() -> list[tuple]:
    return [
        (),
        (fx.Friction(coulomb=(40.0, 0.0), static=(60.0, 0.0)),),
        (fx.ExternalLeakage(conductance=((0.0, 0.0), (2e-13, 0.0))),),
        (fx.EntrainedAir(fraction=(0.01, 0.002)), fx.BulkModulus(factor=0.8)),
        (fx.ValveOverlap(size=(0.03, -0.02), asymmetry=(0.0, 0.05)), fx.SpoolBandwidth(frequency=(0.6, 1.2))),
        (fx.SupplyDroop(pump_flow=0.5, relief=-2e6), fx.InternalLeakage(conductance=(1e-12, 0.0))),
        (fx.LuGre(sigma0=(2e5, 2e5), sigma1=(300.0, 300.0)),),
        (fx.PayloadMass(mass=1.2), fx.Friction(viscous=(300.0, 800.0))),
    ]


@pytest.mark.parametrize("scene", ["fixed", "slider"])
def test_rows_with_different_effects_equal_single_runs(scene):
    sets = _effect_sets()
    n = len(sets)
    batch = BatchSimulator(scene, n, effects=sets, nthread=2)
    singles = [Simulator(scene, effects=s) for s in sets]
    batch.reset(Q0)
    for sim in singles:
        sim.reset(Q0)
    rng = np.random.default_rng(2)
    for k in range(500):
        u = rng.uniform(-0.6, 0.6, (n, 2)) if k % 25 == 0 else u
        batch.step(u)
        for i, sim in enumerate(singles):
            sim.step(u[i])
    for i, sim in enumerate(singles):
        np.testing.assert_allclose(batch.q[i], sim.q, atol=1e-12, rtol=0)
        np.testing.assert_allclose(batch.dq[i], sim.dq, atol=1e-12, rtol=0)
        np.testing.assert_allclose(batch.pressures[i], sim.pressures, atol=1e-12 * 1e7, rtol=0)
    assert np.ptp(batch.q[:, 0]) > 1e-3  # the effects made a difference


def test_external_leak_drains_at_the_hand_computed_rate():
    """A leak G from every chamber to tank, valves closed and without internal leakage: the only inflow is the leak,
    so each chamber's cumulative inflow is -G Σ (p - p_T) dt (implicit in the pressure, as the kernel treats it)."""
    g = 2e-13
    sim = Simulator(params=no_leakage(), effects=[fx.ExternalLeakage(conductance=g)])
    sim.reset(Q0)
    p0 = sim.pressures
    leaked = np.zeros((2, 2))
    for _ in range(200):
        sim.step([0.0, 0.0])
        leaked += -g * (sim.pressures - sim.params.fluid.tank_pressure) * 1e-3
    np.testing.assert_allclose(sim.inflow_volumes, leaked, rtol=1e-9)
    assert np.all(sim.pressures < p0 - 1e5)


def test_a_knee_leak_leaves_the_hip_hydraulics_untouched():
    """Per-joint parameters act per joint: the kernel with both pistons held, the hip valve driven, the knee valve
    closed (no valve leakage): a knee leak changes the knee chambers and leaves every hip column equal to 1e-12."""
    params = no_leakage()
    closed = np.array([0.27, 0.28])
    lengths = (closed + 0.035)[None]
    states = []
    for leak in (0.0, 5e-13):
        row = build_row(params, (fx.ExternalLeakage(conductance=((0, 0), (leak, leak))),), closed_lengths=closed,
                        substep=1e-3)
        s = np.zeros((1, L.STATE_SIZE))
        for j in range(2):
            s[0, j * L.JOINT_STATE + L.PA] = s[0, j * L.JOINT_STATE + L.PB] = 8e6
            s[0, j * L.JOINT_STATE + L.LENGTH] = lengths[0, j]
        s[0, L.PS] = 1.6e7
        out = np.zeros((1, 2)), np.zeros((1, 2))
        for k in range(500):
            u = np.array([[0.5 * math.sin(0.02 * k), 0.0]])
            hydraulic_step(s, row.packed[None], u, lengths, 1e-3, 1, *out, np.zeros((1, 1), dtype=np.int32))
        states.append(s[0].copy())
    hip = slice(0, L.JOINT_STATE)
    np.testing.assert_allclose(states[1][hip], states[0][hip], atol=1e-12, rtol=1e-12)
    knee_a = L.JOINT_STATE + L.PA
    assert states[0][knee_a] - states[1][knee_a] > 1e5  # Pa: the knee chambers drained


def test_per_joint_parameters_reach_the_kernel_per_joint():
    params = HydraulicParams()
    changed = fx.ValveOverlap(size=(0.0, 0.05)).apply(params)
    row = pack(changed, closed_lengths=np.array([0.27, 0.28]), substep=1e-3)
    hip, knee = params.valves[0].overlaps, changed.valves[1].overlaps
    assert row[L.OV_POS] == hip[0] and row[L.JOINT_PARAMS + L.OV_POS] == knee[0]
    assert knee[0] == pytest.approx(0.30 * 1.05)  # (0.25 + 0.05)(1 + 0.10/2)
    assert changed.valves[0] == params.valves[0]


def test_friction_levels_and_viscous_change_by_hand():
    p = fx.Friction(coulomb=(10.0, 20.0), static=(30.0, 0.0), stribeck_velocity=(2.0, 1.0),
                    viscous=(100.0, 0.0)).apply(HydraulicParams())
    hip, knee = p.frictions
    assert (hip.coulomb, hip.static, hip.stribeck_velocity, hip.viscous) == (60.0, 105.0, 0.02, 600.0)
    assert (knee.coulomb, knee.static, knee.viscous) == (70.0, 75.0, 500.0)
    sim = Simulator(effects=[fx.Friction(viscous=(100.0, 0.0))])
    assert sim.model.tendon_damping[sim.index.tendon].tolist() == [600.0, 500.0]


def test_entrained_air_law_by_hand():
    # 1 % air at 1 bar, isothermal, oil 1.5 GPa: x = 0.01/0.99 · (1e5/p); β_e = β (1 + x) / (1 + x β / p)
    beta, p = 1.5e9, 1e6
    x = 0.01 / 0.99 * 0.1
    assert entrained_air_bulk_modulus(p, beta, 0.01, 1.0, 1e5) == pytest.approx(beta * (1 + x) / (1 + x * beta / p))
    assert entrained_air_bulk_modulus(p, beta, 0.0, 1.4, 1e5) == beta
    # it stiffens with pressure towards the oil's
    values = [entrained_air_bulk_modulus(q, beta, 0.01, 1.4, 1e5) for q in (2e5, 1e6, 1e7)]
    assert values[0] < values[1] < values[2] < beta


def test_lugre_law_by_hand():
    # sticking (v = 0): the bristle holds its deflection, F = σ0 z
    z, f = lugre_step(1e-5, 0.0, 1e-3, 1e6, 100.0, 50.0, 75.0, 0.01)
    assert (z, f) == (1e-5, 10.0)
    # steady sliding: z → g(v)/σ0, F → g(v) (the Stribeck level)
    z = 0.0
    for _ in range(2000):
        z, f = lugre_step(z, 0.05, 1e-3, 1e6, 100.0, 50.0, 75.0, 0.01)
    assert f == pytest.approx(dry_friction_level(0.05, 50.0, 75.0, 0.01), rel=1e-9)
    # from rest, a small displacement is elastic: z = v dt for a·dt << 1
    z, f = lugre_step(0.0, 1e-6, 1e-3, 1e6, 0.0, 50.0, 75.0, 0.01)
    assert z == pytest.approx(1e-9, rel=1e-6)


@pytest.mark.parametrize("effect", [fx.LuGre(sigma0=(1e6, 1e6), sigma1=(2e3, 2e3)),
                                    fx.EntrainedAir(fraction=(0.05, 0.05), index=1.0)], ids=["lugre", "air"])
def test_dynamic_friction_and_entrained_air_stay_stable_for_10_s_of_random_commands(effect):
    """Full-scale random commands (the plain model too hits the joint limits and 29.5 MPa at the end stops): the
    laws keep everything finite and within the plain model's envelope."""
    u = _random_commands(10_000, 9, scale=1.0)
    traj, plain = rollout(u, effects=[effect]), rollout(u)
    assert np.all(np.isfinite(traj.pressures)) and np.all(np.isfinite(traj.q))
    margin = np.radians(2.0)
    assert np.all(traj.q[0] > plain.q[0].min(axis=0) - margin) and np.all(traj.q[0] < plain.q[0].max(axis=0) + margin)
    assert traj.pressures.max() < 1.1 * plain.pressures.max() and traj.pressures.min() >= 1e3


def test_lugre_replaces_the_static_friction_constraint():
    sim = Simulator(effects=[fx.LuGre(sigma0=(1e6, 0.0), sigma1=(1e3, 0.0))])
    assert sim.model.tendon_frictionloss[sim.index.tendon].tolist() == [0.0, 75.0]
    for _ in range(300):
        sim.step([0.5, 0.0])
    assert sim.dry_friction[0] > 0 and sim.dry_friction[1] == 0.0


def test_payload_adds_mass_at_the_foot():
    plain, loaded = Simulator(), Simulator(effects=[fx.PayloadMass(mass=2.0)])
    foot = plain.index.foot_body
    assert loaded.model.body_mass[foot] == pytest.approx(plain.model.body_mass[foot] + 2.0)


def test_sensor_models_act_on_trajectories():
    u = _random_commands(300, 4)
    truth = rollout(u)
    seen = rollout(u, effects=[fx.SensorDelay(delay=2.5e-3), fx.EncoderOffset(offset=(0.01, -0.02))], sensors=True)
    # a 2.5-step delay: halfway between the samples 2 and 3 steps back
    k = 100
    expect = 0.5 * (truth.q[0, k - 2] + truth.q[0, k - 3]) + np.array([0.01, -0.02])
    np.testing.assert_allclose(seen.q[0, k], expect, atol=1e-15)
    np.testing.assert_array_equal(seen.q[0, 0], truth.q[0, 0] + np.array([0.01, -0.02]))  # before: the first value
    np.testing.assert_array_equal(delayed(truth.q, 0.0), truth.q)
    noisy = rollout(u, effects=[fx.SensorNoise(pressure_std=2e4, counts=80_000, seed=3)], sensors=True)
    step = 2 * np.pi / 80_000
    np.testing.assert_allclose(noisy.q / step, np.round(noisy.q / step), atol=1e-6)
    assert np.std(noisy.pressures - truth.pressures) == pytest.approx(2e4, rel=0.1)


def test_a_fitter_lists_bounds_scales_and_maps_vectors():
    keys = fx.Friction.keys(joints=(1,))
    assert [str(k) for k in keys] == ["friction.coulomb[knee]", "friction.static[knee]", "friction.viscous[knee]"]
    lower, upper = fx.Friction.bounds(keys)
    assert np.all(lower < 0) and np.all(upper > 0) and np.all(fx.Friction.scales(keys) > 0)
    record = fx.Friction.null().with_vector(keys, [10.0, 20.0, 30.0])
    assert record.coulomb == (0.0, 10.0) and record.viscous == (0.0, 30.0)
    np.testing.assert_array_equal(record.vector(keys), [10.0, 20.0, 30.0])
    chamber = fx.ExternalLeakage.keys(joints=(0,))
    assert [str(k) for k in chamber] == ["external_leakage.conductance[hip A]", "external_leakage.conductance[hip B]"]
    assert fx.from_dict(fx.to_dict([record])) == (record,)
    assert fx.Friction.null().is_null and not record.is_null


@pytest.mark.parametrize("make, message", [
    (lambda: fx.Friction(coulomb=(5000.0, 0.0)), r"friction.coulomb = 5000 N is outside its bounds \[-200, 2000\]"),
    (lambda: fx.ExternalLeakage(conductance=1e-3), r"external_leakage.conductance = 0.001 .* check the unit"),
    (lambda: fx.EntrainedAir(fraction=(np.nan, 0.0)), "entrained_air.fraction must be finite"),
    (lambda: fx.ValveOverlap(size=(0.1, 0.1, 0.1)), r"valve_overlap.size must be one number or \(hip, knee\)"),
    (lambda: fx.SensorDelay(delay="2 ms"), "sensor_delay.delay must be numbers in s"),
    (lambda: fx.PayloadMass(mass=True), "payload_mass.mass must be numbers in kg"),
    (lambda: fx.Friction(coulomb=(100.0, 0.0)).apply(HydraulicParams()), "friction on the hip: FrictionParams.static"),
    (lambda: Simulator(effects=[fx.BulkModulus(), fx.BulkModulus()]), "bulk_modulus given twice"),
    (lambda: Simulator(effects=["friction"]), "must hold effect records"),
    (lambda: fx.from_dict([{"name": "magic"}]), "unknown effect 'magic'"),
    (lambda: fx.from_dict([{"name": "friction", "parameters": {"colomb": 1}}]), r"unknown parameters \['colomb'\]"),
])
def test_bad_effect_parameters_are_clear_errors(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_effects_are_frozen_records():
    record = fx.Friction()
    with pytest.raises(dataclasses.FrozenInstanceError):
        record.coulomb = (1.0, 1.0)


def test_effects_saved_as_json_load_into_a_simulator(tmp_path):
    found = (fx.ExternalLeakage(conductance=[[0.0, 0.0], [2e-13, 0.0]]),
             fx.Friction(coulomb=(0.0, 20.0), static=(0.0, 30.0)))
    path = tmp_path / "model.json"
    fx.save(path, found, extra={"source": "test"})
    assert fx.load(path) == found
    with pytest.raises(FileExistsError, match="nothing is overwritten"):
        fx.save(path, found)
    u = _random_commands(200, 1)
    a, b = Simulator(effects=fx.load(path)), Simulator(effects=found)
    np.testing.assert_array_equal(_run(a, u), _run(b, u))
    (tmp_path / "bad.json").write_text('{"effects": [{"name": "friction", "parameters": {"coulomb": 1e9}}]}')
    with pytest.raises(fx.EffectError, match=r"bad.json: friction.coulomb = 1e\+09 N is outside its bounds"):
        fx.load(tmp_path / "bad.json")
    with pytest.raises(fx.EffectError, match="no such file"):
        fx.load(tmp_path / "missing.json")


def test_internal_leak_crosses_the_piston_at_the_hand_computed_rate():
    """Valves closed, no other leakage: chamber A loses exactly what B gains, G Σ (p_A - p_B) dt."""
    g = 3e-13
    sim = Simulator(params=no_leakage(), effects=[fx.InternalLeakage(conductance=(g, 0.0))])
    sim.reset(Q0)
    crossed = 0.0
    for _ in range(200):
        sim.step([0.0, 0.0])
        crossed += g * (sim.pressures[0, 0] - sim.pressures[0, 1]) * 1e-3
    np.testing.assert_allclose(sim.inflow_volumes[0], [-crossed, crossed], rtol=1e-9)
    assert np.abs(sim.inflow_volumes[1]).max() == 0.0  # the knee has none


def test_supply_droop_by_hand():
    """The supply at rest settles where the pump's flow passes the relief: P_Cr + ΔP + k_rv (k Q_P - leakage)."""
    droop = fx.SupplyDroop(pump_flow=0.5, relief=-3e6)
    sim = Simulator(params=no_leakage(), effects=[droop])
    p = sim.hydraulics.supply
    assert (p.pump_flow, p.cracking_pressure) == (0.5e-4, 1.3e7)
    for _ in range(300):
        sim.step([0.0, 0.0])
    assert sim.supply_pressure == pytest.approx(1.3e7 + 1.6e10 * 0.5e-4, rel=1e-3)


def test_spool_bandwidth_and_bulk_modulus_by_hand():
    sim = Simulator(effects=[fx.SpoolBandwidth(frequency=(0.5, 1.0)), fx.BulkModulus(factor=2.0)])
    valves = sim.hydraulics.valves
    assert (valves[0].spool_frequency, valves[1].spool_frequency) == (17.5, 35.0)
    assert sim.hydraulics.fluid.bulk_modulus == 6e8
    phi, gamma = valves[0].spool_transition(1e-3)
    np.testing.assert_array_equal(sim.engine.packed[0, L.PHI:L.PHI + 4], phi.ravel())
    # a command step: the slower spool's rise time (10-90 %) is twice the nominal one's
    rises = []
    for sim in (Simulator(effects=[fx.SpoolBandwidth(frequency=(0.5, 1.0))]), Simulator()):
        z = []
        for _ in range(200):
            sim.step([0.2, 0.0])
            z.append(sim.spool[0])
        z = np.array(z) / z[-1]
        rises.append(np.argmax(z > 0.9) - np.argmax(z > 0.1))
    assert rises[0] / rises[1] == pytest.approx(2.0, abs=0.15)


def test_turbulent_leak_drains_by_the_orifice_law():
    """A turbulent leak k from every chamber to tank, valves closed, nothing else leaking: each chamber's inflow is
    -k sqrt(2) Δp / (Δp² + Δp_t²)^(1/4) summed over the steps (the kernel integrates its linearisation)."""
    from hyq_mj.hydraulics.valve import orifice_flow

    k = 2e-11
    sim = Simulator(params=no_leakage(), effects=[fx.TurbulentLeakage(coefficient=k)])
    sim.reset(Q0)
    p0 = sim.pressures
    leaked = np.zeros((2, 2))
    dpt = sim.params.valve.transition_pressure
    for _ in range(200):
        before = sim.pressures
        sim.step([0.0, 0.0])
        mid = 0.5 * (before + sim.pressures) - sim.params.fluid.tank_pressure
        leaked -= np.vectorize(lambda dp: orifice_flow(k, 1.0, dp, dpt)[0])(mid) * 1e-3
    np.testing.assert_allclose(sim.inflow_volumes, leaked, rtol=2e-3)
    assert np.all(sim.pressures < p0 - 1e5)


def test_air_release_law_by_hand():
    from hyq_mj.hydraulics.fluid import released_air_bulk_modulus

    beta = 3e8
    assert released_air_bulk_modulus(6e5, beta, 0.01, 1.0, 1e5, 5e5) == beta  # dissolved above saturation
    # at 3 bar half of the air is free: the entrained-air law with half the fraction
    assert released_air_bulk_modulus(3e5, beta, 0.01, 1.0, 1e5, 5e5) == entrained_air_bulk_modulus(
        3e5, beta, 0.005, 1.0, 1e5)
    with pytest.raises(fx.EffectError, match="air_release and entrained_air both"):
        Simulator(effects=[fx.EntrainedAir(fraction=(0.01, 0.0)), fx.AirRelease(fraction=(0.01, 0.0))])
    traj = rollout(_random_commands(3000, 2, scale=1.0), effects=[fx.AirRelease(fraction=(0.05, 0.05))])
    assert np.all(np.isfinite(traj.pressures))


def test_a_row_with_air_at_the_1_ms_step_follows_the_fine_step():
    """The air's bulk modulus changes by orders of magnitude within a 1 ms step near tank pressure; held at the
    step's starting pressure for a whole sub-step it took the hip 0.041 rad (RMS) off the 0.1 ms solution on this
    chirp (the kernel's ``AIR_SUBSTEPS`` pressure steps: 0.0036 rad, against 0.0012 rad without air)."""
    from hyq_mj.blind.synth import Synthesis, synthesise

    def angles(effects, fine):
        return synthesise(Synthesis(excitation="chirp", duration=1.0, effects=effects, fine=fine, seed=3,
                                    pressure_std=0.0, counts=0.0, controller="p")).q

    air = (fx.EntrainedAir(fraction=(0.01, 0.0)),)
    error = np.sqrt(np.mean((angles(air, False) - angles(air, True)) ** 2, axis=0))
    plain = np.sqrt(np.mean((angles((), False) - angles((), True)) ** 2, axis=0))
    assert error[0] < 0.01 and error[0] < 5.0 * max(plain[0], 1e-3)
