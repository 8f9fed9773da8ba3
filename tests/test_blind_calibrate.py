"""The thresholds' calibration re-derives the run's own verdicts from the stored scores, and picks thresholds that
keep the none cases none."""

import dataclasses
import json
import math

import pytest

from hyq_mj.blind.calibrate import (REPORTED, calibrate, explained, main, partners_for, rates, rederive, spurious,
                                   structure_for, tighter_for, walk)
from hyq_mj.diagnose.select import Thresholds


def _case(kind, truth, scores, ranking):
    return {"seed": 1, "kind": kind, "truth": truth, "ranking": ranking, "scores": scores}


def _s(score, before, floor):
    return {"score": score, "before": before, "floor": floor, "gain": (before - floor) / before,
            "left": floor / before}


FOUND = _case("one", ["friction[knee]"], {"friction[knee]": _s(5000.0, 100.0, 5.0), "bulk_modulus": _s(10.0, 100.0, 90.0)},
              ["friction[knee]", "bulk_modulus"])
WEAK = _case("none", [], {"bulk_modulus": _s(800.0, 10.0, 4.5)}, ["bulk_modulus"])  # gain 0.55
PAIR = _case("two", ["friction[knee]", "bulk_modulus"],
             {"friction[knee]": _s(5000.0, 100.0, 20.0), "friction[knee] + bulk_modulus": _s(6000.0, 100.0, 8.0)},
             ["friction[knee]"])


def test_rederive_follows_select():
    t = Thresholds(minimum=0.6, partners=(), tighter=(), stricter=(), pair=0.3, leftover=0.3, floor=4.0, structure=1e4)
    assert rederive(FOUND, t) == ("found", ("friction[knee]",))
    assert rederive(WEAK, t) == ("none", ())
    assert rederive(PAIR, t) == ("found", ("friction[knee]", "bulk_modulus"))
    assert rederive(PAIR, Thresholds(pair=0.7)) == ("found", ("friction[knee]",))  # the pair removes 60 % of the rest
    assert rederive(PAIR, Thresholds(pair=0.7, leftover=0.1)) == ("unexplained", ())  # the single leaves 20 %
    loose = Thresholds(minimum=0.5, leftover=0.2, stricter=(), partners=(), tighter=())
    assert rederive(WEAK, loose) == ("unexplained", ())  # significant, but leaves 45 %
    assert rederive(WEAK, dataclasses.replace(loose, leftover=0.5)) == ("found", ("bulk_modulus",))
    strict = dataclasses.replace(loose, leftover=0.5, stricter=(("bulk_modulus", 0.9),))
    assert rederive(WEAK, strict) == ("none", ())  # held to 0.9, and a residual of 10 floors is no structure


def test_a_stricter_candidate_does_not_hide_a_finding_below_it():
    both = _case("one", ["friction[knee]"], {"bulk_modulus": _s(9000.0, 100.0, 15.0),
                                              "friction[knee]": _s(5000.0, 100.0, 30.0)},
                 ["bulk_modulus", "friction[knee]"])
    loose = Thresholds(minimum=0.6, leftover=0.4, stricter=(), partners=(), tighter=())
    assert rederive(both, loose) == ("found", ("bulk_modulus",))
    strict = dataclasses.replace(loose, stricter=(("bulk_modulus", 0.9),))
    assert strict.minimum_for("bulk_modulus") == 0.9 and strict.minimum_for("friction[knee]") == 0.6
    assert strict.minimum_for("bulk_modulus + friction[hip]") == 0.9
    assert rederive(both, strict) == ("found", ("friction[knee]",))


def test_structure_is_twice_the_most_a_none_case_left():
    loud = _case("none", [], {"bulk_modulus": _s(800.0, 1189.3, 600.0), "friction[hip]": _s(-5.0, 1180.9, 1179.0)},
                 ["bulk_modulus", "friction[hip]"])
    assert structure_for([FOUND, WEAK, PAIR]) == 20.0  # WEAK's nominal residual, 10 floors, twice
    assert structure_for([FOUND, WEAK, loud]) == 2400.0  # 2378.6, rounded up to two figures
    assert structure_for([FOUND, WEAK, loud], 1.0) == 1200.0
    assert structure_for([FOUND, PAIR]) is None  # no none case: the grid's default stands
    # the calibration sets it from its cases where its grid leaves it out, and a grid that names it is obeyed
    grid = {"minimum": (0.4,), "pair": (0.5,), "leftover": (0.6,), "ceiling": (3e4,)}
    assert {t.structure for t, _, _ in walk([FOUND, WEAK, PAIR], grid)} == {20.0}
    assert {t.structure for t, _, _ in walk([FOUND, PAIR], grid)} == {Thresholds().structure}
    assert {t.structure for t, _, _ in walk([FOUND, WEAK], dict(grid, structure=(1e3, 1e9)))} == {1e3, 1e9}
    # a recording whose nominal residual is above that level is unexplained, though no candidate is significant
    big = _case("one", ["friction[knee]"], {"friction[knee]": _s(-1.0, 30.0, 29.9)}, ["friction[knee]"])
    assert rederive(big, dataclasses.replace(Thresholds(), structure=structure_for([WEAK]))) == ("unexplained", ())
    assert rederive(big, dataclasses.replace(Thresholds(), structure=100.0)) == ("none", ())


@pytest.mark.parametrize("kwargs", [dict(minimum=1.5), dict(leftover=-0.1), dict(structure=0.0),
                                    dict(stricter=(("bulk_modulus", 2.0),)), dict(stricter=("bulk_modulus",)),
                                    dict(partners=(("friction", -0.1),)), dict(tighter=(("friction", "0.2"),))])
def test_thresholds_refuse_values_out_of_range(kwargs):
    with pytest.raises(ValueError, match="Thresholds"):
        Thresholds(**kwargs)


@pytest.mark.slow
def test_calibration_keeps_none_cases_none():
    t, r = calibrate([FOUND, WEAK, PAIR], none_rate=1.0)
    assert r.none == (1, 1)
    assert r.top1 == (2, 2)
    assert t.minimum_for("bulk_modulus") > 0.55  # WEAK's bulk modulus removes 0.55 of a none case's residual
    assert rates([FOUND, WEAK, PAIR], t) == r


@pytest.mark.slow
def test_cli_refuses_reported_seeds_and_bad_files(tmp_path, capsys):
    bad = tmp_path / "r.json"
    bad.write_text(json.dumps([dict(FOUND, seed=REPORTED)]))
    assert main([str(bad)]) == 2
    assert "reported range" in capsys.readouterr().err
    bad.write_text("{")
    assert main([str(bad)]) == 2
    assert "r.json" in capsys.readouterr().err
    bad.write_text(json.dumps([{"seed": 1, "scores": {}}]))
    assert main([str(bad)]) == 2
    assert "case 0 has no kind, truth, ranking" in capsys.readouterr().err
    good = tmp_path / "g.json"
    good.write_text(json.dumps([FOUND, WEAK, PAIR]))
    assert main([str(good)]) == 0
    out = capsys.readouterr().out
    assert "chosen minimum=" in out and "under the p loop" in out
    paper = tmp_path / "paper.json"
    paper.write_text(json.dumps([dict(c, controller="paper") for c in (FOUND, WEAK, PAIR)]))
    assert main([str(good), str(paper)]) == 2  # a file without the field was made under the P loop
    assert "mix lab loops (p in " in capsys.readouterr().err
    assert main([str(paper)]) == 0
    assert "under the paper loop" in capsys.readouterr().out


def test_a_stricter_partner_needs_its_own_minimum_of_what_the_first_left():
    # PAIR: the bulk modulus removes 60 % of what the friction left
    loose = Thresholds(minimum=0.6, pair=0.5, leftover=0.3, stricter=(), partners=(), tighter=())
    assert rederive(PAIR, loose) == ("found", ("friction[knee]", "bulk_modulus"))
    strict = dataclasses.replace(loose, stricter=(("bulk_modulus", 0.9),))
    assert strict.pair_for("bulk_modulus") == 0.9 and strict.pair_for("friction[hip]") == 0.5
    assert rederive(PAIR, strict) == ("found", ("friction[knee]",))


@pytest.mark.slow
def test_the_default_thresholds_are_what_the_stored_tuning_runs_give():
    # benchmarks/blind/tuning-*.json: the blind runs on the tuning seeds that the defaults were calibrated on
    import pathlib

    stored = sorted((pathlib.Path(__file__).parent.parent / "benchmarks" / "blind").glob("tuning-*.json"))
    assert len(stored) == 5
    cases = [c for path in stored for c in json.loads(path.read_text(encoding="utf-8"))]
    assert len(cases) == 270 and max(c["seed"] for c in cases) < 2700
    assert {c["controller"] for c in cases} == {"paper"}  # the blind benchmark's default loop
    t, r = calibrate(cases)
    assert t == Thresholds()
    assert r.none == (60, 60)


def test_the_walk_s_arrays_give_what_the_plain_rule_gives_at_every_grid_point():
    # the stored tuning cases under a small grid that reaches every branch: each table set and left out, a floor of
    # 4 and of 1e4 (found by the floor alone), a structure high and low, an infinite ceiling
    import pathlib

    stored = sorted((pathlib.Path(__file__).parent.parent / "benchmarks" / "blind").glob("tuning-*.json"))
    cases = [c for path in stored for c in json.loads(path.read_text(encoding="utf-8"))][::3]
    grid = {"minimum": (0.3, 0.6), "margin": (None, 0.0), "pair": (0.3, 0.6), "leftover": (0.4, 0.6),
            "structure": (1e3, 1e9), "floor": (4.0, 1e4), "ceiling": (3e4, math.inf), "partner_margin": (None, 0.0),
            "leftover_factor": (None, 3.0)}
    walked = list(walk(cases, grid))
    assert len(walked) == 2 ** 9
    assert len({r for _, r, _ in walked}) > 10  # the grid changes the answers
    for t, r, _ in walked:
        assert rates(cases, t) == r, t


def test_a_second_effect_that_absorbs_what_a_right_finding_leaves_needs_more():
    # a one-effect case found first, whose friction partner (not hidden) removed 60 % of what it left: a friction
    # partner is then held to 0.61 + margin, and PAIR's (which removes 60 %) is no longer accepted
    spur = _case("one", ["payload_mass"], {"payload_mass": _s(5000.0, 100.0, 10.0),
                                           "payload_mass + bulk_modulus": _s(6000.0, 100.0, 4.0)},
                 ["payload_mass"])
    assert spurious([spur]) == pytest.approx({"bulk_modulus": 0.6})
    table = partners_for(spurious([spur]), 0.5, 0.0)
    assert table == (("bulk_modulus", 0.61),)
    t = Thresholds(minimum=0.6, pair=0.5, leftover=0.3, stricter=(), partners=table)
    assert t.pair_for("bulk_modulus") == 0.61 and t.pair_for("friction[hip]") == 0.5
    assert rederive(PAIR, dataclasses.replace(t, partners=())) == ("found", ("friction[knee]", "bulk_modulus"))
    assert rederive(PAIR, t) == ("found", ("friction[knee]",))
    assert partners_for(spurious([spur]), 0.7, 0.0) == ()  # below pair: no entry


def test_a_finding_that_leaves_more_than_its_candidate_did_when_hidden_is_unexplained():
    # FOUND: the hidden friction, found first, left 5 %; twice that is friction's own leftover
    assert explained([FOUND, WEAK, PAIR]) == pytest.approx({"friction": 0.05})
    table = tighter_for(explained([FOUND]), 0.6, 2.0)
    assert table == (("friction", 0.11),)
    t = Thresholds(minimum=0.5, leftover=0.6, stricter=(), tighter=table)
    assert t.leftover_for("friction[knee]") == 0.11 and t.leftover_for("bulk_modulus") == 0.6
    assert t.leftover_for("friction[knee] + bulk_modulus") == 0.6  # a pair: the loosest of its effects'
    play = _case("outside", ["valve_hysteresis"], {"friction[knee]": _s(5000.0, 100.0, 40.0)}, ["friction[knee]"])
    assert rederive(play, dataclasses.replace(t, tighter=())) == ("found", ("friction[knee]",))
    assert rederive(play, t) == ("unexplained", ())
    assert rederive(FOUND, t) == ("found", ("friction[knee]",))
    assert tighter_for(explained([FOUND]), 0.1, 2.0) == ()  # at or above leftover: no entry


def test_a_finding_that_leaves_more_than_the_ceiling_is_unexplained():
    # a valve overlap fitted to a valve's play: removes 80 % of 1e5 noise units and leaves 2e4
    play = _case("outside", [], {"valve_overlap[knee]": _s(9000.0, 1e5, 2e4)}, ["valve_overlap[knee]"])
    open_ = Thresholds(minimum=0.4, stricter=(), tighter=(), ceiling=float("inf"))
    assert rederive(play, open_) == ("found", ("valve_overlap[knee]",))
    assert rederive(play, dataclasses.replace(open_, ceiling=1e4)) == ("unexplained", ())
    assert rederive(play, dataclasses.replace(open_, ceiling=3e4)) == ("found", ("valve_overlap[knee]",))
    # the floor rule does not override it: a residual near the floor is always below any sensible ceiling
    assert rederive(FOUND, dataclasses.replace(open_, ceiling=1e4)) == ("found", ("friction[knee]",))
    with pytest.raises(ValueError, match="Thresholds.ceiling"):
        Thresholds(ceiling=0.0)


def test_the_well_modelled_levels_are_the_most_the_none_tuning_cases_leave():
    # score.WELL_MODELLED: per excitation, the largest nominal held-out residual of the stored none tuning cases
    import pathlib

    from hyq_mj.blind.score import WELL_MODELLED, load

    stored = sorted((pathlib.Path(__file__).parent.parent / "benchmarks" / "blind").glob("tuning-paper-*.json"))
    most: dict[str, float] = {}
    for o in (o for path in stored for o in load(path) if o.kind == "none"):
        most[o.excitation] = max(most.get(o.excitation, 0.0), o.residual)
    assert set(most) == set(WELL_MODELLED)
    for excitation, level in WELL_MODELLED.items():
        assert most[excitation] <= level <= 1.01 * most[excitation], (excitation, most[excitation], level)
