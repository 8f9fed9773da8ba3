"""The diagnosis on synthetic recordings (finer step, sensor noise, quantised angles): a hidden knee leak is found
with its conductance, a clean recording is ``none``, a valve dead time is not given a confident wrong name."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hyq_mj.blind.synth import Synthesis, synthesise
from hyq_mj.compare.replay import replay
from hyq_mj.diagnose.candidates import NAMES, candidates, model
from hyq_mj.diagnose.fit import Windowset
from hyq_mj.diagnose.run import Options, diagnose, split
from hyq_mj.engine import effects as fx

LEAK = 3e-13  # m³/(s·Pa), knee chamber A to tank
TOLERANCE = 0.25  # relative: measured 0.13 low at the 1e-4 s truth step (the 1 ms model's own error is in it)
BRISTLES = (fx.LuGre(sigma0=(1e7, 1e7), sigma1=(0.0, 0.0)),)
FAST = Options(names=("external_leakage", "friction"), fit_top=2, refine_top=1, pair_top=1)


def _recording(effects, *, dead_time: float = 0.0):
    return synthesise(Synthesis(duration=2.0, effects=tuple(effects) + BRISTLES, dead_time=dead_time, seed=5,
                                controller="p"))


def _judged(labels: str | tuple[str, ...], after: float, *, before: float = 1000.0, n: int = 1000):
    """A held-out ``select.Score`` of the candidates ``labels`` at their null values (no rollout): ``before`` and
    ``after`` are the nominal's and the fit's S over ``n`` scalars."""
    from hyq_mj.diagnose.fit import Fit
    from hyq_mj.diagnose.select import Score

    by = {c.label: c for c in candidates()}
    cs = tuple(by[x] for x in ((labels,) if isinstance(labels, str) else labels))
    f = Fit(candidates=cs, values=tuple(c.null.copy() for c in cs), std=tuple(np.zeros_like(c.null) for c in cs),
            effects=(), cost=(1.0, 1.0), evaluations=0, elapsed_s=0.0, status="")
    return Score(fit=f, before=before, after=after, n=n, per_channel=np.zeros((1, 2)), per_window=np.zeros((1, 2)))


@pytest.fixture(scope="module")
def leak():
    return diagnose(_recording((fx.ExternalLeakage(conductance=((0.0, 0.0), (LEAK, 0.0))),)), options=FAST)


def test_candidates_are_the_issue_names_per_place() -> None:
    labels = [c.label for c in candidates()]
    assert set(c.name for c in candidates()) == set(NAMES) and len(NAMES) == 11
    assert "external_leakage[knee A]" in labels and "friction[hip]" in labels and "bulk_modulus" in labels
    with pytest.raises(ValueError, match="unknown candidate 'leak'"):
        candidates(["leak"])
    friction = [c for c in candidates(["friction"]) if c.joints == ("knee",)][0]
    record = model([(friction, np.array([100.0, 0.0]))])[0]
    assert record.coulomb == (0.0, 100.0) and record.static == (0.0, 100.0)  # one dry level


def test_the_split_trains_one_window_of_each_pair_and_has_no_period() -> None:
    for count in (0, 1, 2, 7, 16, 80):
        train, held = split(count)
        assert np.array_equal(np.sort(np.concatenate([train, held])), np.arange(count))
        assert train.size == (count + 1) // 2 and held.size == count // 2
        assert np.array_equal(train[: count // 2] // 2, np.arange(count // 2))  # one of each pair, in order
        assert np.array_equal(held // 2, np.arange(count // 2))
    # an even/odd split aliases with a period of two windows (steps every 0.5 s: every transition held out)
    train, held = split(80)
    for side in (train, held):
        assert 0.4 <= np.mean(side % 2) <= 0.6
        assert 0.4 <= np.mean(side % 4 < 2) <= 0.6
    with pytest.raises(ValueError, match="window count"):
        split(-1)


def test_unusable_options_are_refused_by_name() -> None:
    for bad, name in ((dict(fit_top=0), "fit_top"), (dict(pair_top=-2), "pair_top"),
                      (dict(refine_top=-1), "refine_top"), (dict(max_held=2.5), "max_held"),
                      (dict(evaluations=True), "evaluations")):
        with pytest.raises(ValueError, match=f"Options.{name} must be a whole number"):
            Options(**bad)
    with pytest.raises(ValueError, match="unknown candidate 'leak'"):
        Options(names=("friction", "leak"))
    assert Options(pair_top=0, refine_top=0).pair_top == 0


@pytest.mark.slow
def test_hidden_knee_leak_is_found_with_its_conductance(leak) -> None:
    assert leak.verdict == "found"
    first = leak.selected.fit.candidates[0]
    assert first.label == "external_leakage[knee A]"
    value, std = leak.selected.fit.values[0][0], leak.selected.fit.std[0][0]
    assert abs(value - LEAK) / LEAK < TOLERANCE
    assert 0 < std < 0.2 * value
    assert leak.selected.gain > 0.8
    before, after = leak.nrmse(0), leak.nrmse(1)
    assert after["q_knee"] < 0.5 * before["q_knee"]


def test_a_blind_outcome_keeps_each_scores_channels_windows_and_values(leak) -> None:
    import json

    from hyq_mj.blind.cases import Case, Truth
    from hyq_mj.blind.score import judge

    hidden = Truth("external_leakage", "knee", "A", LEAK, (), True)
    c = Case(seed=0, kind="one", truths=(hidden,), synthesis=Synthesis(duration=2.0, seed=5, controller="p"))
    stored = json.loads(json.dumps(judge(c, leak).as_dict()))["scores"]  # as results.json holds it
    judged = list(leak.ranking) + list(leak.pairs)
    assert judged and all(s.fit.label in stored for s in judged)
    for s in judged:
        row = stored[s.fit.label]
        np.testing.assert_allclose(row["channels"], s.per_channel)
        np.testing.assert_allclose(row["windows"], s.per_window)
        assert np.shape(row["windows"]) == (len(leak.held), 2)
        np.testing.assert_allclose(row["values"], np.concatenate([np.ravel(v) for v in s.fit.values]))
        assert len(row["stds"]) == len(row["values"]) == s.parameters
    assert abs(stored["external_leakage[knee A]"]["values"][0] - LEAK) / LEAK < TOLERANCE


@pytest.mark.slow
def test_a_diagnosis_batched_equals_its_plain_reference(leak) -> None:
    # batched (fits side by side, start states of many models in one fit) against every fit alone: the same
    # diagnosis to the last bit
    plain = diagnose(leak.recording, options=dataclasses.replace(FAST, batched=False))
    assert plain.verdict == leak.verdict and len(plain.pairs) == len(leak.pairs) > 0
    for a, b in zip(leak.ranking + leak.pairs, plain.ranking + plain.pairs):
        assert (a.fit.label, a.before, a.after) == (b.fit.label, b.before, b.after)
        for x, y, sx, sy in zip(a.fit.values, b.fit.values, a.fit.std, b.fit.std):
            np.testing.assert_array_equal(x, y)
            np.testing.assert_array_equal(sx, sy)
    np.testing.assert_array_equal(leak.predicted, plain.predicted)


@pytest.mark.slow
def test_clean_recording_is_none() -> None:
    d = diagnose(_recording(()), options=FAST)
    assert d.verdict == "none"
    assert d.effects == ()
    # the final model of a none is the nominal one: its predictions and NRMSE are the nominal model's, not those of
    # the best fit the verdict turned down
    assert d.selected is not None and d.selected.fit.effects
    np.testing.assert_array_equal(d.predicted[1], d.predicted[0])
    assert d.nrmse(1) == d.nrmse(0)


@pytest.mark.slow
def test_valve_dead_time_gets_no_confident_wrong_name() -> None:
    # outside the library: measured, the best candidates remove little of it (held-out gain below the minimum)
    d = diagnose(_recording((), dead_time=0.015), options=FAST)
    assert d.verdict in ("unexplained", "none")
    assert d.effects == ()


def test_start_states_under_an_encoder_offset_start_from_the_true_angles() -> None:
    # a held joint's start angle is fixed at its measured level: under an offset it must be shifted by it, or the
    # model with the true offset predicts readings off by the whole offset (it did: a hidden offset scored < 0)
    offset = 0.02  # rad
    model = (fx.EncoderOffset(offset=(offset, 0.0)),)
    rec = synthesise(Synthesis(excitation="hold", duration=2.0, effects=model, seed=5, fine=False, controller="p"))
    base = replay(rec)
    held = Windowset.of(base, np.arange(len(base.windows)))
    own = held.restarted(model)
    np.testing.assert_allclose(own.x[:, 0], held.x[:, 0] - offset, atol=2e-3)
    hip = base.observations.names.index("q_hip")
    rms = np.sqrt(np.mean(own.residuals(own.predict([model]))[0, :, :, hip] ** 2))
    assert rms < 20.0  # noise units; the offset itself is 0.02 / 2.3e-5 = 870


def test_start_states_of_many_models_fitted_at_once_equal_each_fitted_alone() -> None:
    # restarted_many puts every model's windows in one state fit (per-row effects): each window's fit is its own,
    # so the states must be those of separate restarts, an encoder offset's shifted angles included
    offset = (fx.EncoderOffset(offset=(0.02, 0.0)),)
    rec = synthesise(Synthesis(excitation="hold", duration=2.0, effects=offset, seed=5, fine=False, controller="p"))
    base = replay(rec)
    held = Windowset.of(base, np.arange(len(base.windows)))
    models = [(), offset, (fx.ExternalLeakage(conductance=((0.0, 0.0), (LEAK, 0.0))),)]
    many = held.restarted_many(models)
    assert len(many) == 3 and held.restarted_many([]) == []
    for m, fast in zip(models, many):
        plain = held.restarted(m)  # a fit of its own windows alone
        np.testing.assert_array_equal(fast.x, plain.x)
        assert fast.offset == plain.offset and fast.profile is None
    assert many[1].offset == (0.02, 0.0) and not np.allclose(many[0].x, many[2].x)


def test_a_state_fits_own_prediction_equals_a_fresh_rollout_from_its_states() -> None:
    # restarted_many keeps the state fit's prediction under each model, and rollout_many takes it for that model's
    # rows instead of simulating them again: it must be what a fresh rollout from the states gives, to the bit
    from hyq_mj.diagnose.fit import rollout_many

    offset = (fx.EncoderOffset(offset=(0.02, 0.0)),)
    leak = (fx.ExternalLeakage(conductance=((0.0, 0.0), (LEAK, 0.0))),)
    rec = synthesise(Synthesis(excitation="steps", duration=2.0, effects=offset + leak, seed=6, fine=False,
                               controller="p"))
    base = replay(rec)
    held = Windowset.of(base, np.arange(len(base.windows)))
    models = [(), offset, leak]
    for m, own in zip(models, held.restarted_many(models)):
        assert own.simulated is not None and own.simulated[0] == m
        bare = dataclasses.replace(own, simulated=None)
        rows = [m, offset + leak, m]  # cached, simulated, cached
        np.testing.assert_array_equal(own.channels(rows), bare.channels(rows))
        np.testing.assert_array_equal(own.subset([1, 0]).predict([m]), bare.subset([1, 0]).predict([m]))
        # with start states of its own a row is simulated, whatever its model
        x = own.x + 1e-3
        np.testing.assert_array_equal(rollout_many([(own, [m])], x=[x])[0], rollout_many([(bare, [m])], x=[x])[0])
    assert rollout_many([(own, [])])[0].shape == (0, len(own)) + own.simulated[1].shape[1:]


def test_fits_run_side_by_side_equal_fits_run_one_after_another() -> None:
    # Lockstep gathers the fits' rollouts into one batch: each fit must end exactly where it ends alone, and a model
    # the engine refuses (a negative payload fails its validation) must fail only its own fit's rows
    from hyq_mj.diagnose.fit import fit
    from hyq_mj.diagnose.lockstep import Lockstep

    base = replay(_recording((fx.ExternalLeakage(conductance=((0.0, 0.0), (LEAK, 0.0))),)))
    train = Windowset.of(base, np.arange(0, len(base.windows), 2)).profiled(())
    cands = [c for c in candidates(("external_leakage", "friction")) if c.joints == ("knee",)][:3]
    alone = [fit(train, [c], max_evaluations=3) for c in cands]
    step = Lockstep()
    together = step.run([lambda ls, c=c: fit(train, [c], max_evaluations=3, lockstep=ls) for c in cands])
    for a, b in zip(alone, together):
        assert a.label == b.label and a.evaluations == b.evaluations
        np.testing.assert_array_equal(a.values[0], b.values[0])
    assert step.requests > step.batches  # gathered: fewer rollouts than requests
    friction = [c for c in candidates(("friction",)) if c.joints == ("knee",)][0]
    refused = model([(friction, friction.lower.copy())])  # a dry level below zero: the friction law refuses it

    def ask(rows):
        def task(ls):
            try:
                return ls.judged(train, rows)
            except ValueError as e:
                return e
        return task

    good, bad = step.run([ask([()]), ask([refused])])
    np.testing.assert_array_equal(good, train.judged([()]))
    assert isinstance(bad, ValueError) and "friction on the knee" in str(bad)


def test_a_parameters_std_covers_model_error_shared_within_windows() -> None:
    # a linear model r = J dx: with independent noise the std is the iid one; when the parameter itself is off by a
    # different amount in every window (model error that a window shares), the fitted value spreads by that amount
    # over the root of the window count, and the windows-as-clusters sandwich sees it where Gauss-Newton does not
    from hyq_mj.diagnose.fit import _std

    rng = np.random.default_rng(0)
    k, n, c, p = 40, 100, 2, 2
    jac = rng.normal(size=(k * n * c, p))
    counts = np.full(k, n * c)
    white = rng.normal(size=(k, n, c))
    iid = np.sqrt(np.diag(np.linalg.pinv(jac.T @ jac)))
    np.testing.assert_allclose(_std(white, jac, counts), iid, rtol=0.5)
    wander = 0.3  # the parameter's std from window to window
    per_window = (jac.reshape(k, n * c, p) @ rng.normal(0.0, wander, (k, p, 1))).reshape(k, n, c)
    np.testing.assert_allclose(_std(white + per_window, jac, counts), wander / np.sqrt(k), rtol=0.5)
    assert np.all(wander / np.sqrt(k) > 3 * iid)  # what the Gauss-Newton std alone would have missed


def test_profiled_start_states_judge_a_slower_spool_as_a_restart_would() -> None:
    # from start states fitted under the nominal model the true spool looked no better than the nominal one (the
    # starts absorbed the slower spool in the heads): the fit stopped near the nominal. The first-order profile
    # of the start states judges it near what a restart under it gives
    from hyq_mj.diagnose.fit import equivalent, window_cost

    truth = (fx.SpoolBandwidth(frequency=(1.0, 0.65)),)
    rec = synthesise(Synthesis(excitation="chirp", duration=2.0, effects=truth, seed=3, fine=False, controller="p"))
    base = replay(rec)
    plain = Windowset.of(base, np.arange(0, len(base.windows), 2))
    profiled = plain.profiled(())
    n = int(np.isfinite(plain.observed).sum())

    def cost(r):
        return equivalent(window_cost((r ** 2).sum(axis=(2, 3)), plain.counts)[0], n)

    np.testing.assert_array_equal(profiled.judged([()]), plain.residuals(plain.predict([()])))
    nominal = cost(plain.residuals(plain.predict([()])))
    own = plain.restarted(truth)
    restarted = cost(own.residuals(own.predict([truth])))
    assert cost(plain.residuals(plain.predict([truth]))) > 0.5 * nominal  # measured 1.03x: the bias
    assert cost(profiled.judged([truth])) < 0.05 * nominal  # measured 0.021x
    assert cost(profiled.judged([truth])) < 10 * restarted  # measured 4x
    assert profiled.restarted(truth).profile is None and profiled.subset([0]).profile.gain.shape[0] == 1


def test_a_parameter_that_moves_no_residual_has_no_std() -> None:
    # a flat cost (a valve overlap between two of the recorded commands' levels): a zero Jacobian column is not an
    # exact parameter, and its std is NaN; the other parameter keeps its own
    from hyq_mj.diagnose.fit import _std, variances

    rng = np.random.default_rng(1)
    k, n, c = 10, 50, 2
    jac = np.column_stack([rng.normal(size=k * n * c), np.zeros(k * n * c)])
    counts = np.full(k, n * c)
    r3 = rng.normal(size=(k, n, c))
    std = _std(r3, jac, counts)
    assert np.isfinite(std[0]) and std[0] > 0 and np.isnan(std[1])
    assert all(np.isnan(v[1]) for v in variances(r3, jac, counts))
    np.testing.assert_allclose(std[0], _std(r3, jac[:, :1], counts)[0])


def test_the_verdict_sentence_says_when_a_parameter_is_not_identified() -> None:
    from hyq_mj.diagnose.report import sentence

    data = {"verdict": "found", "effects": [{"label": "valve_overlap[hip]", "gain": 0.9, "parameters": {
        "size": {"value": 0.04, "std": None, "unit": "1"},
        "asymmetry": {"value": 0.1, "std": 0.02, "unit": "1"}}}]}
    text = sentence(None, data)
    assert "size = 0.04 1 (not identified by this recording)" in text and "asymmetry = 0.1 ± 0.02 1" in text


def _refit_for_scan(seed: int, name: str, excitation: str):
    """Blind case ``seed`` (one hidden ``name`` under ``excitation``): its truth, training windows (profiled under
    the nominal model), the candidate, and the diagnosis's refit of it from start states restarted under a first
    fit from the null value, with the windows of that refit."""
    from hyq_mj.blind.cases import case
    from hyq_mj.diagnose.fit import fit
    from hyq_mj.diagnose.run import MAX_TRAIN, _refit, spread

    c = case(seed)
    (truth,) = c.truths
    assert (truth.name, c.synthesis.excitation) == (name, excitation)
    base = replay(synthesise(c.synthesis))
    train = Windowset.of(base, spread(np.arange(0, len(base.windows), 2), MAX_TRAIN)).profiled(())
    (cand,) = candidates((name,))
    first = fit(train, [cand], max_evaluations=Options().evaluations, x_scale=1.0)
    refit_windows = train.restarted(first.effects).profiled(first.effects)
    refit = _refit(refit_windows, (cand,), first.values, Options())
    return truth, train, cand, refit, refit_windows


@pytest.mark.slow  # end to end, and long: the first CI pass runs it, the floors pass does not
def test_a_delay_on_steps_is_scanned_from_start_states_refitted_under_each_value() -> None:
    # a delay trades with the start states beyond first order: on the steps of tuning seed 325 (5.57 ms hidden) a
    # first fit from the nominal start states reaches 6.5 ms, and least squares on the windows restarted and
    # profiled under it falls back to 4.5 ms; the scan, judging each value from start states refitted under it,
    # lands within 15 %
    from hyq_mj.diagnose.fit import fit_at
    from hyq_mj.diagnose.scan import restarted_costs, scan

    truth, train, cand, refit, refit_windows = _refit_for_scan(325, "sensor_delay", "steps")
    same = fit_at(refit_windows, (cand,), refit.values)  # the fit's own std, evaluated where it ended
    np.testing.assert_allclose(same.values[0], refit.values[0])
    np.testing.assert_allclose(same.std[0], refit.std[0], rtol=1e-9)
    scanned, own = scan(train, refit)
    assert abs(refit.values[0][0] - truth.value) > 0.15 * truth.value  # measured 0.20 short
    assert abs(scanned.values[0][0] - truth.value) < 0.15 * truth.value  # measured 0.09 over
    assert own is not None and own.profile is not None
    (after, _), (before, _) = restarted_costs(train, [scanned.effects, refit.effects])
    assert after < before
    assert np.isfinite(scanned.std[0][0]) and scanned.std[0][0] > 0
    for other in (candidates(("bulk_modulus",)), (cand, cand)):
        with pytest.raises(ValueError, match="scan refines one-parameter fits of sensor_delay, payload_mass"):
            scan(train, dataclasses.replace(refit, candidates=tuple(other)))


@pytest.mark.slow  # end to end, and long: the first CI pass runs it, the floors pass does not
def test_a_payload_on_a_hold_is_scanned_on_a_grid_relative_to_its_fit() -> None:
    # on a hold a payload's load is taken up by start states fitted to each head: on development seed 532 (2.35 kg
    # hidden) the refit from start states restarted under the first fit stops well short; the scan over 0.9-1.7
    # times it, each value judged from start states refitted under it, lands within 15 %
    from hyq_mj.diagnose.scan import SCANNED, restarted_costs, scan

    truth, train, cand, refit, _ = _refit_for_scan(532, "payload_mass", "hold")
    scanned, own = scan(train, refit)
    assert refit.values[0][0] < 0.85 * truth.value
    assert abs(scanned.values[0][0] - truth.value) < 0.15 * truth.value
    (after, _), (before, _) = restarted_costs(train, [scanned.effects, refit.effects])
    assert own is not None and after < before
    v = float(refit.values[0][0])
    grid = SCANNED["payload_mass"].values(cand, v)
    assert any(np.isclose(g, 0.9 * v) for g in grid) and any(np.isclose(g, 1.7 * v) for g in grid)


def test_a_scan_grid_must_hold_the_fitted_value() -> None:
    from hyq_mj.diagnose.scan import Grid

    with pytest.raises(ValueError, match="at least three"):
        Grid((0.0, 1.0))
    with pytest.raises(ValueError, match="fitted value itself"):
        Grid((0.5, 1.5, 2.0), relative=False)
    with pytest.raises(ValueError, match="positive"):
        Grid((-1.0, 1.0, 2.0), relative=True)
    (cand,) = candidates(("sensor_delay",))
    assert Grid((-1.0, 0.0, 1.0)).values(cand, 0.0005) == [0.0, 0.0005, 0.0015]  # clipped at the bound, sorted
    # absolute probes: typical scales from the null value, judged wherever the fit stopped, apart from the steps
    probed = Grid((-1.0, 0.0, 1.0), absolute=(3.0, 0.5, 1.5))
    assert probed.values(cand, 0.0005) == [0.0, 0.0005, 0.0015] and probed.probes(cand, 0.0005) == [0.003]


def test_a_scan_that_jumps_to_an_absolute_probe_is_scanned_again_around_it() -> None:
    # a payload refitted to 0.32 kg, whose scan's least is a probe at 1 kg, beyond 1.7 times the fit: the refit's
    # start had been on a plateau of the cost, and the grid is judged again around the scanned value
    from hyq_mj.diagnose.run import jumped
    from hyq_mj.diagnose.scan import SCANNED

    (payload,) = candidates(("payload_mass",))
    grid = SCANNED["payload_mass"]
    np.testing.assert_allclose(grid.probes(payload, 0.32), [0.2, 0.4, 0.6, 1.0, 2.0])  # 1-10 typical scales (0.2 kg)

    def at(c, value):
        f = _judged(c.label, 1.0)
        return dataclasses.replace(f.fit, values=(np.array([value]),))

    assert jumped(at(payload, 0.32), at(payload, 1.0))
    assert not jumped(at(payload, 0.32), at(payload, 1.7 * 0.32))  # the relative grid's own edge
    assert not jumped(at(payload, 0.32), at(payload, 0.9 * 0.32))
    assert jumped(at(payload, 0.32), at(payload, 0.2))
    (delay,) = candidates(("sensor_delay",))  # an additive grid: -1 to +4 typical scales (1 ms)
    assert not jumped(at(delay, 0.004), at(delay, 0.008)) and jumped(at(delay, 0.004), at(delay, 0.0095))


def test_every_significant_fit_of_a_scanned_candidate_is_refined() -> None:
    # The best ``top`` first fits are refined, and below them only a single delay's or payload's fit whose held-out
    # score is positive: a payload ranked fourth on a hold is refitted and scanned, an insignificant one is not.
    from hyq_mj.diagnose.run import to_refine

    first = [_judged("friction[knee]", 50.0), _judged("internal_leakage[knee]", 300.0),
             _judged("external_leakage[knee B]", 450.0), _judged("payload_mass", 280.0),
             _judged("bulk_modulus", 500.0), _judged("sensor_delay", 1100.0)]
    assert first[3].score > 0 > first[5].score
    assert [s.label for s in to_refine(first, 3)] == [
        "friction[knee]", "internal_leakage[knee]", "external_leakage[knee B]", "payload_mass"]
    assert [s.label for s in to_refine(first, 1)] == ["friction[knee]", "payload_mass"]
    assert [s.label for s in to_refine(first, 6)] == [s.label for s in first]


def test_a_parameters_std_does_not_depend_on_its_units_beside_another() -> None:
    # a pair in SI units: a conductance's column is ~1e13 times a payload's; the raw normal matrix's pseudo-inverse
    # dropped the payload's direction and gave it a std of ~0. Scaled columns give each the std it has in any units,
    # and two nearly dependent columns give NaN, not an exact parameter
    from hyq_mj.diagnose.fit import _std

    rng = np.random.default_rng(2)
    k, n, c = 10, 50, 2
    jac = rng.normal(size=(k * n * c, 2))
    counts = np.full(k, n * c)
    r3 = rng.normal(size=(k, n, c))
    plain = _std(r3, jac, counts)
    units = np.array([1.0, 1e13])
    np.testing.assert_allclose(_std(r3, jac * units, counts), plain / units, rtol=1e-6)
    assert np.all(np.isfinite(plain)) and np.all(plain > 0)
    twins = np.column_stack([jac[:, 0], jac[:, 0] * (1.0 + 1e-9 * rng.normal(size=k * n * c))])
    assert np.all(np.isnan(_std(r3, twins, counts)))


@pytest.mark.slow  # end to end, and long: the first CI pass runs it, the floors pass does not
def test_a_payload_beside_a_first_effect_is_screened_from_start_states_restarted_under_it() -> None:
    # development two-effect seeds: on 260 (a hold, a hip friction of 63.7 N and a 1.02 kg payload hidden) the
    # payload removes 0.11 of the true friction's training cost from start states refitted under each probe, at the
    # 1 kg probe; on 262 (a hold, a knee valve overlap and a sensor delay hidden) the best probe adds 0.23
    from hyq_mj.blind.cases import case
    from hyq_mj.diagnose.run import MAX_SCREEN, MAX_TRAIN, RESTARTED_GAIN, restarted_screen, spread

    by = {c.label: c for c in candidates()}
    got = {}
    for seed in (260, 262):
        c = case(seed, kinds=("two",))
        (truth,) = [t for t in c.truths if t.name != "payload_mass" and t.name != "sensor_delay"]
        base = replay(synthesise(c.synthesis))
        train = Windowset.of(base, spread(np.arange(0, len(base.windows), 2), MAX_TRAIN))
        windows = train.subset(spread(np.arange(len(train)), MAX_SCREEN))
        first = (by[truth.label], np.array([truth.value, 0.0] if truth.name == "friction" else [truth.value]))
        got[seed] = restarted_screen(windows.restarted(model([first])), [by["payload_mass"], by["sensor_delay"]],
                                     first, also=[np.array([0.7])])
    (value, gain), (delay, _) = got[260]
    assert value[0] == pytest.approx(1.0) and gain >= RESTARTED_GAIN
    assert got[262][0][1] < 0.0 and delay.shape == (1,)
    assert restarted_screen(windows, [], first) == []


def test_a_hold_leaves_the_effects_it_cannot_show_weak_and_the_sentence_says_so() -> None:
    import types as _types

    from hyq_mj.diagnose.report import sentence
    from hyq_mj.diagnose.run import HOLD_SPAN, HOLD_WEAK, holds_still, identifiable

    t = np.arange(2000) * 1e-3
    hold = _types.SimpleNamespace(q=np.column_stack([0.3 + 0.004 * np.sin(9 * t), -0.8 + 0.002 * np.cos(5 * t)]))
    steps = _types.SimpleNamespace(q=hold.q + np.column_stack([np.zeros_like(t), 0.2 * (t > 1.0)]))
    assert holds_still(hold) and not holds_still(steps)
    creep = _types.SimpleNamespace(q=hold.q + np.column_stack([0.6 * HOLD_SPAN * t, np.zeros_like(t)]))  # 1.2 spans
    assert not holds_still(creep)
    tried = [_types.SimpleNamespace(candidate=c) for c in candidates()]
    on_hold = identifiable(_types.SimpleNamespace(recording=hold, tried=tried, angles_only=False))
    moving = identifiable(_types.SimpleNamespace(recording=steps, tried=tried, angles_only=True))
    assert {k for k, v in on_hold.items() if v.startswith("weak")} == set(HOLD_WEAK)
    assert on_hold["internal_leakage"] == on_hold["supply_droop"] == "identifiable"
    assert "play" in on_hold["valve_overlap"] and moving["valve_overlap"] == "identifiable"
    assert moving["bulk_modulus"].startswith("weak") and "no pressures" in moving["bulk_modulus"]
    none = sentence(None, {"verdict": "none", "holds_still": True, "identifiable": on_hold})
    assert "held still" in none and "sensor_delay" in none and "internal_leakage" not in none
    assert "held still" not in sentence(None, {"verdict": "none", "holds_still": False, "identifiable": moving})
    no_pressures = identifiable(_types.SimpleNamespace(recording=hold, tried=tried, angles_only=True))
    assert "no pressures" in no_pressures["internal_leakage"] and "no pressures" in no_pressures["bulk_modulus"]
    assert "internal_leakage" not in sentence(None, {"verdict": "none", "holds_still": True,
                                                     "identifiable": no_pressures})
    found = sentence(None, {"verdict": "found", "identifiable": on_hold, "effects": [
        {"name": "valve_overlap", "label": "valve_overlap[knee]", "gain": 0.7,
         "parameters": {"size": {"value": 0.01, "std": 0.01, "unit": "1"}}}]})
    assert "identifies valve_overlap weakly" in found and "play" in found


def test_a_finding_names_the_single_fits_that_explain_nearly_as_much_as_its_rivals() -> None:
    # rivals are the other single findings that leave at most RIVAL times what the named first effect leaves alone:
    # not the named effects themselves, not pairs, not fits under their own minimum, and none past the factor
    import types as _types

    from hyq_mj.diagnose.report import sentence
    from hyq_mj.diagnose.select import RIVAL, Thresholds, rivals

    friction = _judged(("friction[knee]",), 60.0)
    payload = _judged(("payload_mass",), RIVAL * 60.0 - 1.0)  # just inside the factor
    leak = _judged(("internal_leakage[knee]",), RIVAL * 60.0 + 1.0)  # just past it
    bulk = _judged(("bulk_modulus",), 100.0)  # removes 0.9: above its stricter minimum (0.62), below a stricter 0.95
    weak = _judged(("sensor_delay",), 700.0)  # removes 0.3, a finding, but leaves far more than RIVAL times 60
    pair = _judged(("friction[knee]", "payload_mass"), 30.0)
    ranked = [friction, payload, bulk, leak, weak]
    t = Thresholds()
    assert [s.label for s in rivals(ranked, friction, t)] == ["payload_mass", "bulk_modulus"]
    strict = Thresholds(stricter=(("bulk_modulus", 0.95),))
    assert [s.label for s in rivals(ranked, friction, strict)] == ["payload_mass"]
    assert [s.label for s in rivals(ranked, pair, t)] == ["bulk_modulus"]  # the pair's partner is named
    assert rivals([payload, bulk], friction, t) == []  # the first effect's own single score is not there
    assert rivals(ranked, friction, t, factor=1.0) == []
    data = {"verdict": "found", "identifiable": {}, "rivals": [{"label": "payload_mass", "gain": 0.88,
                                                                 "times_left": 1.5}],
            "effects": [{"name": "friction", "label": "friction[knee]", "gain": 0.94,
                         "parameters": {"coulomb": {"value": 40.0, "std": 2.0, "unit": "N"}}}]}
    said = sentence(_types.SimpleNamespace(), data)
    assert "payload_mass alone removes 88 % and leaves 1.5 times what friction[knee] alone leaves" in said
    assert "only weakly" in said and "adding it removes 94 %" in said
    assert "only weakly" not in sentence(_types.SimpleNamespace(), dict(data, rivals=[]))


def test_forward_selection_starts_from_a_partial_best_only_where_the_residual_is_large() -> None:
    # a best single fit that is not a finding starts a pair search only where it removes at least PARTIAL[0] of a
    # nominal residual above PARTIAL[1] noise units: never on a recording a well-modelled leg could have made
    from hyq_mj.diagnose.run import PARTIAL, looks_further
    from hyq_mj.blind.score import WELL_MODELLED

    def best_of(per_scalar: float, gain: float):
        return _judged("payload_mass", (1.0 - gain) * per_scalar * 1000, before=per_scalar * 1000)

    assert PARTIAL[1] >= 2 * max(WELL_MODELLED.values())
    assert looks_further(best_of(2 * PARTIAL[1], 0.3))
    assert not looks_further(best_of(0.9 * PARTIAL[1], 0.3))  # the residual a well-modelled leg can leave
    assert not looks_further(best_of(2 * PARTIAL[1], 0.9 * PARTIAL[0]))  # removes too little
    assert not looks_further(best_of(2 * PARTIAL[1], -0.1))


def test_a_hold_names_none_of_what_it_cannot_attribute() -> None:
    # on a hold the HOLD_WEAK candidates are not findings: a finding ranked below one is named instead, a residual
    # only one of them removes is unexplained (not none), and a recording with motion names them as before
    import types as _types

    from hyq_mj.diagnose.report import sentence
    from hyq_mj.diagnose.run import HOLD_WEAK, unattributable
    from hyq_mj.diagnose.select import Thresholds, finding, first_finding, rivals, verdict

    t = Thresholds()
    overlap, leak = _judged("valve_overlap[knee]", 300.0), _judged("external_leakage[knee A]", 320.0)
    small = _judged("friction[knee]", 990.0)  # removes 1 %: not significant
    weak = frozenset(HOLD_WEAK)
    assert finding(overlap, t) and not finding(overlap, t, weak) and finding(leak, t, weak)
    assert first_finding([overlap, leak], t, weak) is leak and first_finding([overlap, leak], t) is overlap
    assert verdict(leak, leak, t, weak) == "found"
    assert first_finding([small, overlap], t, weak) is overlap  # the structure it removes is not overlooked
    assert verdict(overlap, overlap, t) == "found" and verdict(overlap, overlap, t, weak) == "unexplained"
    assert verdict(small, small, t, weak) == "none"
    assert rivals([leak, overlap], leak, t) == [overlap] and rivals([leak, overlap], leak, t, weak=weak) == []
    t_ = np.arange(2000) * 1e-3
    hold = _types.SimpleNamespace(q=np.column_stack([0.3 + 0.004 * np.sin(9 * t_), -0.8 + 0 * t_]))
    steps = _types.SimpleNamespace(q=hold.q + np.column_stack([np.zeros_like(t_), 0.2 * (t_ > 1.0)]))
    assert unattributable(hold) == weak and unattributable(steps) == frozenset()
    said = sentence(None, {"verdict": "unexplained", "unexplained": [
        {"windows": [[0.0, 0.5]], "channels": ["q_knee"], "best_partial": "valve_overlap[knee]", "residual_left": 0.3,
         "floors_left": 2.0, "unattributed": {"label": "valve_overlap[knee]", "gain": 0.7,
                                              "why": HOLD_WEAK["valve_overlap"]}}]})
    assert "cannot attribute" in said and "removes 70 %" in said and "held still" in said and "play" in said


def test_calibration_applies_the_hold_rule_to_stored_cases() -> None:
    from hyq_mj.blind.calibrate import rederive, weak
    from hyq_mj.diagnose.run import HOLD_WEAK
    from hyq_mj.diagnose.select import Thresholds

    def s(score, before, floor):
        return {"score": score, "before": before, "floor": floor}

    assert weak({"excitation": "hold"}) == frozenset(HOLD_WEAK) == weak({"excitation": "walk", "holds_still": True})
    assert weak({"excitation": "hold", "holds_still": False}) == frozenset() == weak({"excitation": "steps"})
    scores = {"valve_overlap[knee]": s(900.0, 10.0, 3.0), "external_leakage[knee A]": s(800.0, 10.0, 3.2),
              "external_leakage[knee A] + bulk_modulus": s(950.0, 10.0, 1.0)}
    case = {"kind": "one", "truth": ["external_leakage[knee A]"], "scores": scores,
            "ranking": ["valve_overlap[knee]", "external_leakage[knee A]"]}
    t = Thresholds()
    assert rederive(dict(case, excitation="walk"), t) == ("found", ("valve_overlap[knee]",))
    # on a hold the leak is named, and the bulk modulus is not added beside it
    assert rederive(dict(case, excitation="hold"), t) == ("found", ("external_leakage[knee A]",))
    alone = dict(case, excitation="hold", scores={"valve_overlap[knee]": scores["valve_overlap[knee]"]},
                 ranking=["valve_overlap[knee]"])
    assert rederive(alone, t) == ("unexplained", ())


@pytest.mark.slow  # end to end: 9 s
def test_a_valves_play_on_a_hold_is_unexplained_not_an_overlap() -> None:
    # tuning case 1113's recording (a hold, a play of 0.032 outside the library): the overlap fitted to it removes
    # 54 % of the held-out residual, but on a hold an overlap is not named (run.HOLD_WEAK). (Case 2725 served here
    # until run.split: its sag past the play at 3.4 s now falls in training windows, and it is answered none.)
    from hyq_mj.blind.cases import case
    from hyq_mj.diagnose.report import sentence, summary

    rec = synthesise(case(1113).synthesis)
    d = diagnose(rec, options=Options(names=("valve_overlap", "friction", "external_leakage"), fit_top=3,
                                      refine_top=1, pair_top=1))
    assert d.verdict == "unexplained" and d.effects == ()
    assert d.selected is not None and d.selected.label == "valve_overlap[knee]" and d.selected.gain > 0.4
    data = summary(d, source="case 1113")
    assert data["unexplained"][0]["unattributed"]["label"] == "valve_overlap[knee]"
    assert not any(c["finding"] for c in data["candidates"])
    assert "cannot attribute" in sentence(d, data)


def test_a_none_on_a_residual_no_well_modelled_leg_leaves_is_unexplained() -> None:
    # no candidate is significant, but the nominal model leaves more than Thresholds.structure noise units per scalar:
    # the verdict is unexplained, and the sentence says by how much the model misses the recording
    import types as _types

    from hyq_mj.diagnose.report import sentence
    from hyq_mj.diagnose.select import Thresholds, significant, verdict

    t = Thresholds()
    n = 1000
    loud = _judged("entrained_air[hip]", 0.88 * 1.5 * t.structure * n, before=1.5 * t.structure * n, n=n)
    quiet = _judged("entrained_air[hip]", 0.88 * 0.5 * t.structure * n, before=0.5 * t.structure * n, n=n)
    assert not significant(loud, t) and not significant(quiet, t)  # removes 12 %: under the minimum
    assert verdict(loud, loud, t) == "unexplained" and verdict(quiet, quiet, t) == "none"
    said = sentence(_types.SimpleNamespace(thresholds=t), {"verdict": "unexplained", "unexplained": [
        {"windows": [[2.45, 2.7]], "channels": ["q_knee"], "best_partial": "entrained_air[hip]", "residual_left": 0.88,
         "floors_left": 0.88 * 1.5 * t.structure, "nominal_floors": 1.5 * t.structure, "structure": True,
         "unattributed": None}]})
    assert said.startswith(f"The model misses this recording by {1.5 * t.structure:.3g} times the noise floor")
    assert "entrained_air[hip], leaves 88 %" in said and "[[2.45, 2.7]]" in said
