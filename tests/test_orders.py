"""Every derived order confirmed by 50-digit lattice sums (an independent evaluation path).

``M - M_0`` is computed as a direct mpmath sum of the derived lattice integrands
minus an mpmath quadrature of the same integrands; the slope of its log-log
fit against ``phi`` must equal the derived order, for ``1/phi`` integer (per
residue class of ``N`` where the order depends on it) and not.
"""

import mpmath
import numpy as np
import pytest
import sympy as sp

import symsph
from symsph.core.symbols import K as Ksym, N as Nsym, phi as phisym

from helpers import continuum_mp, lattice_mp, loglog_slope

PAIRS = [(s, k) for s in symsph.SCHEMES for k in symsph.KERNELS]
K_TEST = 10


def _N_values(modulus, residue, base=(24, 48, 96, 192)):
    return [modulus * ((b - residue) // modulus) + residue for b in base]


def _disc_error(d, K, ph):
    return lattice_mp(d.concrete, K, ph) - continuum_mp(d.concrete, K)


@pytest.mark.slow
@pytest.mark.parametrize("scheme,kern", PAIRS)
def test_order_phi_integer(scheme, kern):
    d = symsph.dispersion(scheme, kern)
    o = d.orders
    L = o.residue_modulus
    with mpmath.workdps(50):
        for rho in range(L):
            expected = o.order_phi_by_residue[rho]
            Ns = _N_values(L, rho)
            phis = [mpmath.mpf(1) / n for n in Ns]
            errs = [_disc_error(d, K_TEST, p) for p in phis]
            slope = loglog_slope(phis, errs)
            assert slope == pytest.approx(expected, abs=0.25), (rho, slope, expected)
    assert o.order_phi == min(o.order_phi_by_residue.values())


def _generic_n_values(modulus, residue, base=(96, 192, 288, 384)):
    step = modulus * max(1, 96 // modulus)
    return [residue + step * max(1, round(b / step)) for b in base]


@pytest.mark.slow
@pytest.mark.parametrize("scheme,kern", PAIRS)
def test_order_phi_generic(scheme, kern):
    """Non-integer 1/phi = n + 0.37: slope and exact generic leading coefficient."""
    d = symsph.dispersion(scheme, kern)
    o = d.orders
    L = o.residue_modulus
    p = o.order_phi_generic
    generic = sp.sympify(o.leading_term_generic, locals={"K": Ksym, "phi": phisym})
    f = sp.Rational(37, 100)
    slopes = []
    for rho in sorted({0, 1 % L}):
        ns = _generic_n_values(L, rho)
        with mpmath.workdps(50):
            phis = [1 / (mpmath.mpf(n) + mpmath.mpf(37) / 100) for n in ns]
            errs = [_disc_error(d, K_TEST, ph) for ph in phis]
        slope = loglog_slope(phis[-2:], errs[-2:])
        slopes.append(slope)
        if abs(slope - p) < 0.3:
            # D / phi^p = C + c1 phi + c2 phi^2 + c3 phi^3, C from the derived formula
            A = np.vander([float(x) for x in phis], 4, increasing=True)
            fitted = np.linalg.lstsq(A, np.array([float(e / x**p) for e, x in zip(errs, phis)]), rcond=None)[0][0]
            exact = float(sp.N((generic / phisym**p).subs({phisym: 1 / (ns[0] + f), Ksym: K_TEST}), 20))
            assert fitted == pytest.approx(exact, rel=2e-3, abs=1e-9), (rho, fitted, exact)
    assert min(slopes) == pytest.approx(p, abs=0.3), slopes
    assert all(sl > p - 0.3 for sl in slopes), slopes


def _leading_coefficient_numeric(d, K, Ns, p):
    """Fit (M - M_0)/phi^p = C + c1 phi + c2 phi^2 + c3 phi^3 and return C."""
    with mpmath.workdps(50):
        phis = [mpmath.mpf(1) / n for n in Ns]
        ys = [_disc_error(d, K, ph) / ph**p for ph in phis]
    A = np.vander([float(x) for x in phis], 4, increasing=True)
    return float(np.linalg.lstsq(A, np.array([float(y) for y in ys]), rcond=None)[0][0])


@pytest.mark.slow
@pytest.mark.parametrize(
    "scheme,kern",
    [
        ("difference", "wendland_c2"),
        ("brookshaw", "wendland_c4"),
        ("nested", "wendland_c2"),
        ("direct", "wendland_c4"),
        ("difference", "cubic_spline"),
        ("brookshaw", "quintic_spline"),
    ],
)
def test_leading_term_value(scheme, kern):
    """The exact K-dependent leading coefficient matches the lattice sums at K = 10."""
    d = symsph.dispersion(scheme, kern)
    o = d.orders
    lead = sp.sympify(o.leading_term, locals={"N": Nsym, "K": Ksym, "phi": phisym})
    L = o.residue_modulus
    for rho in range(L):
        if o.order_phi_by_residue[rho] != o.order_phi:
            continue
        Ns = _N_values(L, rho, base=(60, 90, 120, 180, 240))
        coeff = lead.subs({Nsym: Ns[0], Ksym: K_TEST}) / phisym**o.order_phi
        exact = float(sp.N(sp.simplify(coeff), 20))
        numeric = _leading_coefficient_numeric(d, K_TEST, Ns, o.order_phi)
        assert numeric == pytest.approx(exact, rel=1e-4, abs=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", symsph.SCHEMES)
def test_conditional_or_unconditional(scheme):
    """(M - M_0) at fixed phi grows like K^2 for a conditional scheme and stays bounded otherwise."""
    d = symsph.dispersion(scheme, "wendland_c2")
    ph = mpmath.mpf(1) / 40
    with mpmath.workdps(60):
        e1 = _disc_error(d, 100, ph)
        e2 = _disc_error(d, 10000, ph)
    ratio = float(abs(e2 / e1))
    if d.unconditional:
        assert 0.8 < ratio < 1.25
    else:
        assert d.condition == Ksym**2 * phisym**d.order_phi
        assert d.orders.verdict == f"K**2*phi**{d.order_phi} -> 0"
        assert 0.5e4 < ratio < 2e4


@pytest.mark.slow
@pytest.mark.parametrize("scheme,kern", PAIRS)
def test_order_K(scheme, kern):
    """M_0(K) - 1 from quadrature decays with the derived order_K and leading term."""
    d = symsph.dispersion(scheme, kern)
    o = d.orders
    with mpmath.workdps(50):
        lead = sp.lambdify(Ksym, sp.sympify(o.leading_term_K, locals={"K": Ksym}), "mpmath")
        if o.order_K == 0:
            # a bias: M_0 - 1 -> const, and the rest decays like K^-2 (the untruncated order)
            Ks = [1000, 2000, 4000]
            vals = [continuum_mp(d.concrete, Kv) - 1 for Kv in Ks]
            assert float(vals[-1] / lead(Ks[-1])) == pytest.approx(1.0, rel=5e-4)
            rest = [v - lead(Kv) for v, Kv in zip(vals, Ks)]
            assert loglog_slope(Ks, rest) == pytest.approx(-2, abs=0.1)
        else:
            Ks = [40, 80, 160, 320]
            vals = [continuum_mp(d.concrete, Kv) - 1 for Kv in Ks]
            assert loglog_slope(Ks, vals) == pytest.approx(-o.order_K, abs=0.1)
            assert float(vals[-1] / lead(320)) == pytest.approx(1.0, rel=2e-3)


@pytest.mark.slow
def test_truncated_gaussian_bias():
    """Truncation leaves M_0(K -> oo) - 1 = w'(1) - 2 w(1) for the difference form."""
    d = symsph.dispersion("difference", "gaussian")
    kern = symsph.kernel("gaussian")
    expected = kern.value(1 - 1e-15, 1) - 2 * kern.value(1 - 1e-15)
    with mpmath.workdps(40):
        bias = continuum_mp(d.concrete, 10**5) - 1
    assert float(bias) == pytest.approx(expected, rel=1e-6)
    assert not d.orders.converges and d.order_K == 0


def test_seed_claim_smoothness_for_difference():
    """For the difference form the order in phi equals the kernel smoothness (Wendland)."""
    for kern in ("wendland_c2", "wendland_c4", "wendland_c6"):
        d = symsph.dispersion("difference", kern)
        assert d.order_phi == symsph.kernel(kern).smoothness
