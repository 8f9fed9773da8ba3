"""Integral criteria against analytic integrals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hyq_mj.experiments.metrics import criteria


def test_sine_error_over_one_period():
    amplitude_deg, period = 10.0, 2.0
    t = np.linspace(0.0, period, 20001)
    e = np.radians(amplitude_deg) * np.sin(2 * np.pi * t / period)
    c = criteria(t, e)
    assert c.IE == pytest.approx(0.0, abs=1e-9)
    assert c.IAE == pytest.approx(2 * amplitude_deg * period / math.pi, rel=1e-6)
    assert c.ISE == pytest.approx(amplitude_deg**2 * period / 2, rel=1e-6)
    assert c.RMS == pytest.approx(amplitude_deg / math.sqrt(2), rel=1e-6)
    assert c.max == pytest.approx(amplitude_deg, rel=1e-6)


def test_constant_error_and_sign():
    t = np.linspace(1.0, 3.0, 11)
    c = criteria(t, np.full(11, np.radians(-2.0)))
    assert c.IE == pytest.approx(-4.0) and c.IAE == pytest.approx(4.0) and c.ISE == pytest.approx(8.0)


def test_bad_samples_are_clear_errors():
    with pytest.raises(ValueError, match="same length"):
        criteria(np.arange(3.0), np.zeros(4))
    with pytest.raises(ValueError, match="increasing"):
        criteria(np.array([0.0, 2.0, 1.0]), np.zeros(3))
