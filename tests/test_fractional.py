"""Fractional-order tools through the Python binding, against independent formulas."""

import math

import numpy as np
import pytest

from flagellum.fractional import (
    GlDerivative,
    OustaloupFilter,
    gl_derivative,
    mittag_leffler,
    mittag_leffler_complex,
    oustaloup,
)


@pytest.mark.parametrize("z", [0.0, 0.3, 1.0, 2.5, 4.0])
def test_mittag_leffler_half_is_scaled_erfc(z):
    assert mittag_leffler(0.5, 1.0, -z) == pytest.approx(math.exp(z * z) * math.erfc(z), rel=1e-13)


def test_mittag_leffler_exp_cos_and_complex():
    assert mittag_leffler(1.0, 1.0, -3.0) == pytest.approx(math.exp(-3.0), rel=1e-14)
    assert mittag_leffler(2.0, 1.0, -4.0) == pytest.approx(math.cos(2.0), abs=1e-14)
    assert mittag_leffler_complex(1.0, 1.0, 0.7j) == pytest.approx(np.exp(0.7j), abs=1e-14)
    with pytest.raises(ValueError, match="alpha"):
        mittag_leffler(0.0, 1.0, 1.0)


def test_gl_of_power_law_and_streaming():
    mu, p, n = 0.5, 2.0, 2000
    h = 1.0 / n
    t = np.arange(n + 1) * h
    d = gl_derivative(mu, h, t**p)
    exact = math.gamma(p + 1) / math.gamma(p + 1 - mu)  # at t = 1
    assert d[-1] == pytest.approx(exact, rel=1e-3)
    s = GlDerivative(mu, h, n + 1)
    streamed = [s.step(x) for x in t**p]
    np.testing.assert_allclose(streamed, d, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="mu"):
        GlDerivative(3.0, h, 10)


def test_oustaloup_band_and_tustin_sine():
    o = oustaloup(0.5, 1e-2, 1e3, 10)
    w = np.logspace(-1, 2, 50)
    s = 1j * w[:, None]
    g = o["gain"] * np.prod((s + o["zeros"]) / (s + o["poles"]), axis=1)
    np.testing.assert_allclose(np.abs(g), w**0.5, rtol=5e-3)
    np.testing.assert_allclose(np.angle(g), 0.5 * np.pi / 2, atol=math.radians(3.0))
    # polynomials agree with the factored form
    ratio = np.polyval(o["num"], 3.0j) / np.polyval(o["den"], 3.0j)
    factored = o["gain"] * np.prod((3.0j + o["zeros"]) / (3.0j + o["poles"]))
    assert ratio == pytest.approx(factored, rel=1e-10)
    # discrete filter: steady-state sine gain and phase equal the continuous response
    ts, wf = 1e-4, 30.0
    f = OustaloupFilter(0.5, 1.0, 1e3, 6, ts)
    t = np.arange(int(15.0 / ts)) * ts
    y = f.filter(np.sin(wf * t))
    tail = slice(-int(2.0 / ts), None)
    basis = np.column_stack([np.sin(wf * t[tail]), np.cos(wf * t[tail])])
    a, b = np.linalg.lstsq(basis, y[tail], rcond=None)[0]
    assert complex(a, b) == pytest.approx(f.freq_response(wf), rel=2e-3)
    with pytest.raises(ValueError, match="w_h"):
        OustaloupFilter(0.5, 10.0, 1.0, 4, ts)


def test_ipmc_link_model_table_6_3():
    from flagellum._core import IpmcLink

    link = IpmcLink(3)
    a0, b2, b1 = 376.09e-3, 2.13e-3, 23.31e-3  # [6.9]
    assert link.params == pytest.approx((a0, b2, b1))
    for w in (0.2, 1.0, 5.0, 50.0):
        s = 1j * w
        assert link.freq_response(w) == pytest.approx(s**-0.5 * a0 / (b2 * s * s + b1 * s + 1))
    # discrete step response grows as a0 sqrt(t) / Gamma(1.5) inside the Oustaloup band
    first = IpmcLink(1)
    f = first.discretize(ts=1e-3, w_b=1e-4, w_h=1e3, n=14)
    y = f.filter(np.ones(4000))
    t = 3.999
    assert y[-1] == pytest.approx(first.params[0] * math.sqrt(t) / math.gamma(1.5), rel=0.02)
    with pytest.raises(ValueError, match="link"):
        IpmcLink(4)
