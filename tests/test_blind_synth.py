"""The blind benchmark's outside-library effect (a valve play), its detectability measure and its kinds."""

import dataclasses

import numpy as np
import pytest

from hyq_mj.blind import __main__ as blind_cli
from hyq_mj.blind.cases import case
from hyq_mj.blind.synth import Synthesis, detectability, synthesise
from hyq_mj.engine import effects as fx

SHORT = Synthesis(excitation="chirp", duration=0.6, fine=False, seed=3, controller="p")


def test_a_valve_play_changes_the_recording_and_is_detectable():
    plain, played = synthesise(SHORT), synthesise(dataclasses.replace(SHORT, hysteresis=0.1))
    np.testing.assert_array_equal(plain.time, played.time)
    assert np.max(np.abs(plain.q - played.q)) > 1e-4  # rad: the play lags the spool behind the command
    assert detectability(dataclasses.replace(SHORT, hysteresis=0.1)) > 1.0


def test_detectability_is_zero_without_hidden_physics_and_grows_with_it():
    bristles = (fx.LuGre(sigma0=(1e7, 1e7), sigma1=(0.0, 0.0)),)
    assert detectability(dataclasses.replace(SHORT, effects=bristles)) == 0.0  # the bristles are in both
    small = detectability(dataclasses.replace(SHORT, effects=bristles + (fx.PayloadMass(mass=0.3),)))
    large = detectability(dataclasses.replace(SHORT, effects=bristles + (fx.PayloadMass(mass=3.0),)))
    assert 0.0 < small < large


def test_kinds_restrict_the_draw_and_bad_kinds_are_refused(capsys):
    assert {case(s, kinds=("none",)).kind for s in range(5)} == {"none"}
    outside = case(0, kinds=("outside",))
    assert outside.truths[0].name == "valve_hysteresis" and 0.03 <= outside.synthesis.hysteresis <= 0.1
    with pytest.raises(ValueError, match="kinds must be some of"):
        case(0, kinds=("several",))
    assert blind_cli.main(["--kinds", "none,several"]) == 2
    assert "--kinds must be some of" in capsys.readouterr().err


def test_a_case_with_an_unknown_lab_loop_is_refused_when_drawn():
    assert case(3, controller="p").synthesis.controller == "p"
    with pytest.raises(ValueError, match="controller must be one of p, paper, got 'pid'"):
        case(3, controller="pid")


def test_angles_only_cases_record_no_pressures():
    job = blind_cli._Job(seed=3, duration=1.0, fast=True, pressures=False)
    c = job.case()
    assert c.synthesis.pressures is False
    assert c.truths == blind_cli._Job(seed=3, duration=1.0, fast=True).case().truths  # the same hidden physics
    recording = synthesise(c.synthesis)
    assert recording.pressures is None and recording.supply_pressure is None


def test_each_truth_of_a_two_effect_case_alone_and_the_detectable_subset():
    from hyq_mj.blind.cases import alone
    from hyq_mj.blind.score import DETECTABLE, Outcome

    two = case(0, kinds=("two",), duration=0.6)
    first, second = two.truths
    only = alone(two, first)
    assert set(map(type, only.effects)) == {type(r) for r in first.records} | {fx.LuGre}
    assert only.hysteresis == 0.0 and only.excitation == two.synthesis.excitation
    with pytest.raises(ValueError, match="is not a hidden effect"):
        alone(case(1, kinds=("one",)), second)
    assert detectability(only) > 0.0
    base = dict(seed=0, kind="two", truth=(first.label, second.label), verdict="none", found=(), ranking=(),
                top1=False, top3=False, both=False, errors={}, nrmse_before=1.0, nrmse_after=1.0, elapsed_s=1.0)
    assert Outcome(**base, detectability=10.0, alone={first.label: 5.0, second.label: 2.0}).seen
    assert not Outcome(**base, detectability=10.0, alone={first.label: 5.0, second.label: DETECTABLE / 2}).seen
    assert not Outcome(**base, detectability=0.5).seen
    assert not Outcome(**base).seen  # no detectability measured
    assert not Outcome(**base, detectability=10.0).seen  # a two-effect case whose effects alone were not measured


def test_a_results_file_loads_back_into_the_outcomes_it_was_written_from(tmp_path):
    import json

    from hyq_mj.blind.score import Outcome, load, table

    one = Outcome(seed=7, kind="one", truth=("friction[knee]",), verdict="found", found=("friction[knee]",),
                  ranking=("friction[knee]", "bulk_modulus"), top1=True, top3=True, both=None,
                  errors={}, nrmse_before=0.5, nrmse_after=0.1, elapsed_s=3.0, detectability=2e5, excitation="walk")
    path = tmp_path / "results.json"
    path.write_text(json.dumps([one.as_dict()]))
    assert load(path) == [one]
    assert "top-1 correct (effect and place), one- and two-effect cases: 100 % (1/1)" in table(load(path))
    row = one.as_dict()
    del row["controller"]  # results stored before the field: all made under the P loop
    path.write_text(json.dumps([row, dict(one.as_dict(), controller="paper")]))
    assert [o.controller for o in load(path)] == ["p", "paper"]
    assert "recordings made under the lab loop(s): p, paper" in table(load(path))
    path.write_text(json.dumps([{"seed": 7}]))
    with pytest.raises(ValueError, match="results.json: not a blind run's results"):
        load(path)


def test_the_papers_lab_loop_opens_the_overlapped_valve_more_than_the_p_loop(capsys):
    from hyq_mj.hydraulics.valve import ValveParams

    closed = min(ValveParams().overlaps)  # below this command the spool has not left the overlap
    spec = Synthesis(excitation="chirp", duration=1.0, fine=False, seed=3, controller="p")
    p_loop, paper = synthesise(spec), synthesise(dataclasses.replace(spec, controller="paper"))
    opened = [float(np.mean(np.abs(r.u) > closed)) for r in (p_loop, paper)]
    assert opened[1] > opened[0] + 0.1, opened
    assert paper.metadata.controller == "pid+deadband"
    with pytest.raises(ValueError, match="controller must be one of p, paper"):
        synthesise(dataclasses.replace(spec, controller="pi"))
    assert blind_cli.main(["--controller", "pi"]) == 2
    assert "--controller must be one of p,paper" in capsys.readouterr().err
    job = blind_cli._Job(seed=3, duration=1.0, fast=True, controller="paper")
    assert job.case().synthesis.controller == "paper"
    assert case(3).synthesis.controller == "paper" and case(3, controller="p").synthesis.controller == "p"
    assert Synthesis().controller == "paper"  # the library's default is the benchmark's loop


def test_a_given_reference_replaces_the_excitation():
    ref = np.tile([-0.5, 1.0], (300, 1))
    r = synthesise(SHORT, ref=ref)
    np.testing.assert_array_equal(r.reference, ref)
    assert r.time.shape == (300,)
    with pytest.raises(ValueError, match=r"ref must be a finite \(T, 2\) array"):
        synthesise(SHORT, ref=np.zeros((10, 3)))


def test_a_case_whose_residual_a_well_modelled_leg_also_leaves_is_counted_apart():
    from hyq_mj.blind.score import WELL_MODELLED, Outcome, table

    def outcome(seed: int, before: float, top1: bool, *, excitation: str = "steps", controller: str = "paper"):
        # one candidate judged from each of the nominal model's two start states: before/n 2x and 1x `before`
        scores = {"friction[knee]": {"score": 10.0, "gain": 0.5, "left": 0.5, "floor": before, "before": 2 * before},
                  "bulk_modulus": {"score": 5.0, "gain": 0.2, "left": 0.8, "floor": 0.8 * before, "before": before},
                  "sensor_delay": {"screen": 0.1}}
        return Outcome(seed=seed, kind="one", truth=("friction[knee]",), verdict="found" if top1 else "none",
                       found=("friction[knee]",) if top1 else (), ranking=tuple(scores)[:2], top1=top1, top3=True,
                       both=None, errors={}, nrmse_before=0.5, nrmse_after=0.1, elapsed_s=1.0, scores=scores,
                       excitation=excitation, controller=controller)

    level = WELL_MODELLED["steps"]
    shown, hidden = outcome(1, 1.5 * level, True), outcome(2, 0.4 * level, False)
    assert shown.residual == pytest.approx(1.5 * level) and shown.visible  # the smaller nominal judgement
    assert hidden.visible is False
    assert outcome(3, level, True, controller="p").visible is None  # the P loop's recordings leave other levels
    assert outcome(4, level, True, excitation="sweep").visible is None
    assert np.isnan(dataclasses.replace(shown, scores={}).residual)
    text = table([shown, hidden, outcome(5, 0.1 * level, True)])
    assert "leaves (blind.score.WELL_MODELLED): top-1 100 % (1/1); where it is not: top-1 50 % (1/2)" in text


def test_seeds_list_cases_and_bad_lists_are_refused_by_name(capsys):
    assert blind_cli.seed_list("1100-1102, 2505") == [1100, 1101, 1102, 2505]
    for bad, message in (("1100-1098", "low <= high"), ("7,x", "got 'x'"), ("3,1-4", "seed 3 more than once"),
                         ("", "got ''")):
        with pytest.raises(ValueError, match=message):
            blind_cli.seed_list(bad)
    assert blind_cli.main(["--seeds", "5,6", "--cases", "2"]) == 2
    assert "give it without --cases and --seed" in capsys.readouterr().err
    assert blind_cli.main(["--seeds", "9-8"]) == 2
    assert "python -m hyq_mj.blind: error: --seeds" in capsys.readouterr().err
