import zlib

import mpmath
import numpy as np
import pytest
import sympy as sp

import symsph
from symsph.core.errors import DomainError

from helpers import lattice_mp

KERNEL_SAMPLE = [
    "wendland_c2",
    "wendland_c6",
    "cubic_spline",
    "quartic_spline",
    "quintic_spline",
    "gaussian",
    "wendland_c4_ho4",
    "cubic_spline_ho4",
]


def _points(rng, n, integer):
    phis = []
    for _ in range(n):
        if integer:
            phis.append(1.0 / int(rng.integers(1, 300)))
        else:
            phis.append(float(np.exp(rng.uniform(np.log(3e-3), 0))))
    Ks = [float(np.exp(rng.uniform(np.log(2 * p), np.log(1e4)))) for p in phis]
    return np.array(Ks), np.array(phis)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", symsph.SCHEMES)
@pytest.mark.parametrize("kern", KERNEL_SAMPLE)
@pytest.mark.parametrize("integer", [True, False])
def test_float_evaluator_matches_reference(scheme, kern, integer):
    """M to ~1e-10 and B to ~1e-9 relative against 50-digit lattice sums, K up to 1e4."""
    d = symsph.dispersion(scheme, kern)
    rng = np.random.default_rng(zlib.crc32(f"{scheme}/{kern}/{integer}".encode()))
    Ks, phis = _points(rng, 10, integer)
    M = d.multiplier(Ks, phis)
    B = d.error(Ks, phis)
    for Kv, ph, m, b in zip(Ks, phis, M, B):
        ref = d.multiplier(Kv, ph, precision=50)
        refB = d.error(Kv, ph, precision=50)
        # The direct form is ill-conditioned: O(1) lattice terms times (K/2 pi)^2 cancel
        # down to B, so float64 carries an absolute error ~ eps (K/2 pi)^2 phi there.
        amplification = (Kv / (2 * np.pi)) ** 2 * ph if scheme == "direct" else 0.0
        assert abs(m - float(ref)) <= 1e-10 * abs(float(ref)) + 1e-15 + 1e-14 * amplification, (Kv, ph, m, ref)
        assert abs(b - float(refB)) <= 1e-9 * abs(float(refB)) + 1e-15 + 1e-14 * amplification, (Kv, ph, b, refB)


@pytest.mark.parametrize(
    "scheme,kern",
    [
        ("difference", "wendland_c2"),
        ("nested", "wendland_c4"),
        ("direct", "cubic_spline"),
        ("brookshaw", "wendland_c6"),
        ("difference", "quartic_spline"),
        ("brookshaw", "cubic_spline"),
        ("brookshaw", "cubic_spline_ho4"),
    ],
)
def test_closed_form_equals_direct_sum(scheme, kern):
    """The closed form in N, phi, K is the lattice sum exactly (integer and non-integer 1/phi)."""
    d = symsph.dispersion(scheme, kern)
    for ph, Kv in (
        (sp.Rational(1, 7), sp.Rational(13, 4)),
        (sp.Rational(2, 23), sp.Integer(40)),
        (sp.Rational(10, 37), sp.Rational(3, 5)),
    ):
        with mpmath.workdps(50):
            value = sp.N(d.closed_form(Kv, ph), 50)
            assert abs(sp.im(value)) < 1e-40  # real up to rounding of complex parts
            closed = mpmath.mpf(str(sp.re(value)))
            direct = lattice_mp(d.concrete, mpmath.mpf(Kv.p) / Kv.q, mpmath.mpf(ph.p) / ph.q)
            assert abs(closed - direct) < mpmath.mpf(10) ** -40 * max(1, abs(direct))


def test_error_has_no_cancellation_at_large_K():
    """B stays accurate where M - 1 in double precision has lost every digit."""
    d = symsph.dispersion("difference", "wendland_c4")
    Kv, ph = 1e4, 1.0 / 400
    ref = d.error(Kv, ph, precision=60)
    assert abs(float(ref)) < 1e-7
    assert d.error(Kv, ph) == pytest.approx(float(ref), rel=1e-10)
    naive = d.multiplier(Kv, ph) - 1.0
    assert abs(naive - float(ref)) > 1e-12 * abs(float(ref))  # what the naive form loses


def test_broadcasting_and_scalars():
    d = symsph.dispersion("brookshaw", "cubic_spline")
    Ks = np.array([[5.0], [50.0]])
    phis = np.array([0.1, 0.05, 1 / 30])
    M = d.multiplier(Ks, phis)
    assert M.shape == (2, 3)
    assert M[1, 2] == d.multiplier(50.0, 1 / 30)
    scalar = d.multiplier(50.0, 0.1)  # scalar in, a Python float out (the API convention)
    assert type(scalar) is float
    assert scalar == d.multiplier([50.0], [0.1])[0]
    assert d.multiplier([50.0], [0.1]).shape == (1,)
    assert type(d.multiplier(np.float32(50.0), np.float32(0.1))) is float


@pytest.mark.parametrize(
    "K,phi,message",
    [
        (10.0, 0.0, "phi"),
        (10.0, -0.1, "phi"),
        (10.0, 1.5, "phi"),
        (0.1, 0.1, "resolvable"),
        (float("nan"), 0.1, "finite"),
        (10.0, float("inf"), "finite"),
    ],
)
def test_bad_inputs(K, phi, message):
    d = symsph.dispersion("difference", "wendland_c2")
    for fn in (d.multiplier, d.error):
        with pytest.raises(DomainError) as err:
            fn(K, phi)
        assert message in str(err.value) and "\n" not in str(err.value)


def test_nyquist_is_resolvable():
    d = symsph.dispersion("nested", "wendland_c2")
    assert abs(d.multiplier(0.2, 0.1)) < 1e-14  # sin(j pi) = 0: M vanishes at k dx = pi
    assert np.isfinite(d.error(0.2, 0.1))


def test_float_phi_snaps_to_integer_lattice():
    """phi = 1/49 in floating point is the lattice with N = 49 (the Gaussian's edge jump decides)."""
    d = symsph.dispersion("difference", "gaussian")
    ph = 1 / 49
    exact = lattice_mp(d.concrete, 20, sp.Rational(1, 49))
    assert d.multiplier(20.0, ph) == pytest.approx(float(exact), rel=1e-12)
    assert d.multiplier(20.0, ph, precision=40) == pytest.approx(float(exact), rel=1e-30)
    # a genuinely smaller spacing (1/phi = 49 + 1e-6) keeps the 49th neighbour inside the support
    other = 1 / (49 + 1e-6)
    assert abs(d.multiplier(20.0, other) - d.multiplier(20.0, ph)) > 1e-6


def test_reference_precision_argument():
    d = symsph.dispersion("difference", "wendland_c2")
    m30 = d.multiplier(500.0, 0.01, precision=30)
    m60 = d.multiplier(500.0, 0.01, precision=60)
    assert isinstance(m60, mpmath.mpf)
    assert abs(m30 - m60) < mpmath.mpf(10) ** -28
