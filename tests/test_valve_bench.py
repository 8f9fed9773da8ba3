"""The simulated valve bench tests of the paper's §5."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hyq_mj import HydraulicParams, ValveParams
from hyq_mj.design.valve_bench import frequency_response, pressure_gain


def test_blocked_port_frequency_response_has_the_papers_cut_off():
    r = frequency_response()
    assert 30.0 <= r.cutoff <= 40.0  # Hz, paper §5: about 35 Hz
    mag = np.abs(r.response)
    assert mag[0] == pytest.approx(1.0) and mag[-1] < 0.1  # flat, then rolled off
    assert np.abs(np.abs(r.fitted(r.frequency)) - mag).max() < 0.15  # the third-order lag fits
    assert np.all(np.diff(np.unwrap(np.angle(r.response[mag > 0.05]))) < 0.05)  # phase lags grow


def test_the_cut_off_depends_on_the_amplitude_with_an_overlapped_spool():
    """Half the command swing crosses the overlap later in each period: a lower apparent bandwidth."""
    assert frequency_response(amplitude=0.5).cutoff < 0.75 * frequency_response().cutoff


@pytest.mark.parametrize("valve", [ValveParams(), ValveParams(overlap=0.15, overlap_asymmetry=0.2)])
def test_pressure_gain_test_recovers_the_overlap(valve):
    params = dataclasses.replace(HydraulicParams(), valve=valve)
    estimate = pressure_gain(params=params).overlap
    np.testing.assert_allclose(estimate, valve.overlaps, rtol=0.10)


def test_bad_bench_inputs():
    with pytest.raises(ValueError, match="amplitude"):
        frequency_response(amplitude=0.0)
    with pytest.raises(ValueError, match="never moves"):
        pressure_gain(amplitude=0.1)
