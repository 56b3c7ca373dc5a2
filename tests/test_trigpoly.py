"""Certified extrema of trigonometric polynomials and exact lattice values (numeric.trigpoly)."""

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest

import symsph
from symsph.analysis.stability import TOLERANCE, _lattice_polynomial
from symsph.definitions.kernels import kernel
from symsph.definitions.schemes import scheme
from symsph.numeric.trigpoly import CosinePolynomial, _alternating_power_sum, _power_sum, exact_sign


def cosine_coefficients(func, degree):
    """Exact-to-rounding cosine coefficients of an even trigonometric polynomial."""
    n = 4 * (degree + 1)
    theta = 2 * math.pi * np.arange(n) / n
    c = np.fft.rfft(func(theta)).real / n
    a = np.empty(degree + 1)
    a[0], a[1:] = c[0], 2 * c[1 : degree + 1]
    return a


def touching(eta, scale=1e-2):
    """``f = s (1 - cos t) [(1 - cos 4t)^2 + (1 + cos 2t)^2] - eta (1 - cos t)(1 - cos 2t)``:
    for ``eta = 0``, ``f >= 0`` with an exact fourth-order zero at ``t = pi/2`` (the kind of
    zero the spline kernels give); ``M = f/t^2`` dips to about ``-8 eta/pi^2`` there.  The
    scale ``s`` keeps the float rounding of ``f`` (about ``1e-14 sum |a_m|``) well below
    ``TOLERANCE t^2``, as it is for the lattice multipliers."""
    return CosinePolynomial(
        cosine_coefficients(
            lambda t: (
                scale * (1 - np.cos(t)) * ((1 - np.cos(4 * t)) ** 2 + (1 + np.cos(2 * t)) ** 2)
                - eta * (1 - np.cos(t)) * (1 - np.cos(2 * t))
            ),
            9,
        )
    )


def test_fourth_order_zero_is_certified_nonnegative():
    f = touching(0.0)
    assert f.rounding(0) * 10 < TOLERANCE
    res = f.minimum_of_ratio(True, TOLERANCE)
    assert res.sign == 1
    assert abs(res.M_min) <= 1e-15 and res.theta == pytest.approx(math.pi / 2, abs=1e-3)


@pytest.mark.parametrize("depth, sign", [(1e-12, -1), (1e-14, 1), (-1e-14, 1)])
def test_a_dip_is_decided_on_the_right_side_of_the_tolerance(depth, sign):
    """A dip of -1e-12 (ten times TOLERANCE) is found; one of -1e-14 is within it and certified."""
    res = touching(depth * math.pi**2 / 8).minimum_of_ratio(True, TOLERANCE)
    assert res.sign == sign
    if depth > 0:
        assert res.M_min == pytest.approx(-depth, rel=1e-3)


def test_power_sums_are_exact_integers():
    for i in range(14):
        for lo, hi in [(0, 0), (1, 1), (1, 10), (3, 17), (2, 3), (5, 1001)]:
            assert _power_sum(i, lo, hi) == sum(j**i for j in range(lo, hi + 1))
            assert _alternating_power_sum(i, lo, hi) == sum((-1) ** j * j**i for j in range(lo, hi + 1))


def test_exact_sign_resolves_close_cancellation():
    assert exact_sign({}) == 0
    pi_50 = Fraction(int(mpmath.nstr(mpmath.pi * 10**50, 60).split(".")[0]), 10**50)  # pi rounded down
    # pi - pi_50 is about 1e-51: 30 digits cannot tell, the rising precision must
    assert exact_sign({0: -pi_50, 1: Fraction(1)}) == 1
    assert exact_sign({0: pi_50, 1: Fraction(-1)}) == -1
    assert exact_sign({2: Fraction(1, 3)}) == 1


@pytest.mark.parametrize("name", symsph.SCHEMES)
def test_exact_endpoint_values_match_the_float_polynomial(name):
    """``f(0)`` and ``f(pi)`` from exact power sums agree with the float cosine polynomial to
    its rounding bound (the bound the certification relies on), on integer lattices and at
    spacings that are not (there the float's binary value is the exact spacing)."""
    checked = 0
    for kern in symsph.KERNELS:
        lp = _lattice_polynomial(scheme(name), kernel(kern))
        if not lp.exact_capable:
            continue
        for ph in (1.0, 0.5, 1 / 3, 0.25, 1 / 7, 0.1, 1 / 37, 1 / 64, 1 / 101, 0.37, 0.0137, 0.6):
            f = lp.cosine(ph)
            for kind, theta in (("zero", 0.0), ("nyquist", math.pi)):
                exact = lp.exact_value(ph, kind)
                with mpmath.workdps(40):
                    value = mpmath.fsum(
                        mpmath.mpf(c.numerator) / c.denominator * mpmath.pi**p for p, c in exact.items()
                    )
                assert abs(float(value) - float(f(np.array([theta]))[0])) <= f.rounding(0), (kern, ph, kind)
                checked += 1
    assert checked >= 3 * 12 * 2
