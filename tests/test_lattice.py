import numpy as np
import pytest
import sympy as sp

import symsph
from symsph.core.errors import SchemeError
from symsph.derivation.lattice import SEED_FORMULAS, derive, seed_agreement
from symsph.definitions.schemes import NeighbourSum, Scheme, dW, dx, h, u_a, u_b, x_ab

from helpers import brute_force_multiplier


@pytest.mark.parametrize("name", ["difference", "brookshaw"])
def test_seed_formulas_reproduced(name):
    """The seed's dispersion relations (1) and (2) follow from the operator declarations."""
    assert seed_agreement(name) == 0
    assert name in SEED_FORMULAS


def test_derived_forms_are_canonical():
    """Differences of neighbour values appear as sin^2 (no 1 - cos)."""
    for name in ("difference", "brookshaw"):
        F = derive(name).sums[0].integrand
        assert F.has(sp.sin) and not F.has(sp.cos)
    assert derive("nested").combination == derive("nested").symbols[0] * derive("nested").symbols[1]


CASES = [
    ("direct", "wendland_c2", 0.1, 80, 1),
    ("direct", "cubic_spline", 1 / 7.3, 73, 2),
    ("difference", "wendland_c4", 0.125, 64, 1),
    ("difference", "quartic_spline", 1 / 6.5, 65, 3),
    ("nested", "wendland_c2", 0.1, 60, 1),
    ("nested", "wendland_c4_ho4", 1 / 5.5, 55, 4),
    ("brookshaw", "cubic_spline", 0.2, 50, 2),
    ("brookshaw", "gaussian", 1 / 8.5, 85, 1),
    ("difference", "super_gaussian", 0.1, 90, 7),
]


@pytest.mark.parametrize("scheme,kern,phi,n,periods", CASES)
def test_multiplier_matches_brute_force_operator(scheme, kern, phi, n, periods):
    """The derived M equals the operator applied to exp(ikx) on a periodic lattice."""
    K, M_brute = brute_force_multiplier(scheme, symsph.kernel(kern), phi, periods=periods, n_particles=n)
    assert abs(M_brute.imag) < 1e-11
    d = symsph.dispersion(scheme, kern)
    M = d.multiplier(K, phi)
    assert M == pytest.approx(M_brute.real, rel=1e-10, abs=1e-12)


def _morris(eta):
    return Scheme(f"morris_{eta}", NeighbourSum(2 * dx * (u_a - u_b) * x_ab * dW(1) / (x_ab**2 + (eta * h) ** 2)))


def test_fifth_scheme_is_a_declaration():
    """Morris' regularised Brookshaw form: declared in one line, derived by the same code."""
    morris = _morris(sp.Rational(1, 10))
    m = derive(morris)
    assert len(m.sums) == 1
    # eta = 0 recovers Brookshaw exactly
    assert sp.simplify(derive(_morris(0)).sums[0].integrand - derive("brookshaw").sums[0].integrand) == 0
    # and the multiplier agrees with a brute-force application of the operator
    d = symsph.dispersion(morris, "wendland_c2")
    phi, n = 0.1, 70
    dx_ = phi
    x = np.arange(n) * dx_
    k = 2 * np.pi / (n * dx_)
    kern = symsph.kernel("wendland_c2")
    r = -x
    r = r - n * dx_ * np.round(r / (n * dx_))
    mask = (np.abs(r) < 1) & (r != 0)
    L = np.sum(2 * dx_ * (1 - np.exp(1j * k * x[mask])) * r[mask] * kern.value(r[mask], 1) / (r[mask] ** 2 + 0.01))
    M_brute = -L / k**2
    assert d.multiplier(n * dx_, phi) == pytest.approx(M_brute.real, rel=1e-10)


def test_gradient_variants_give_the_same_nested_multiplier():
    """Nesting the plain SPH gradient sum_b dx u_b W' is the same on a uniform lattice."""
    plain = NeighbourSum(dx * u_b * dW(1))
    variant = Scheme("nested_plain", NeighbourSum(dx * (u_b - u_a) * dW(1), operand=plain))
    a = symsph.dispersion(variant, "wendland_c4")
    b = symsph.dispersion("nested", "wendland_c4")
    for K, phi in ((3.0, 0.2), (40.0, 1 / 9)):
        assert a.multiplier(K, phi) == pytest.approx(b.multiplier(K, phi), rel=1e-13)


@pytest.mark.parametrize(
    "summand,self_term,message",
    [
        (dx * u_b**2 * dW(2), False, "not linear"),
        (dx * u_b * dW(2) / x_ab, True, "self term"),
        (dx * (u_b - u_a) * sp.Symbol("c") * dW(2), False, "unknown symbols"),
        (dx * (u_b - u_a) * dW(1), False, "second derivative"),
        (dx * (u_b - u_a), False, "does not use the kernel"),
    ],
)
def test_bad_declarations(summand, self_term, message):
    with pytest.raises(SchemeError) as err:
        derive(Scheme("bad", NeighbourSum(summand, self_term=self_term)))
    assert message in str(err.value)


def test_unknown_scheme_lists_valid_names():
    with pytest.raises(symsph.UnknownNameError) as err:
        symsph.scheme("laplace")
    assert "brookshaw" in str(err.value)
