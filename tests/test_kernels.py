import numpy as np
import pytest
import sympy as sp

import symsph
from symsph.core.errors import KernelError, UnknownNameError
from symsph.definitions.kernels import Kernel, kernel, pysph_to_symsph, symsph_to_pysph
from symsph.core.symbols import q


@pytest.mark.parametrize("name", symsph.KERNELS)
def test_builtins_pass_validation(name):
    """Built-ins skip validation at run time; here they must pass it."""
    kern = kernel(name)
    Kernel(name, [tuple(p) for p in kern.pieces])


@pytest.mark.parametrize("name", symsph.KERNELS)
def test_normalised_exactly(name):
    kern = kernel(name)
    total = kern.moment(0)
    if kern.is_polynomial:
        assert total == 1
    else:
        assert abs(sp.N(total - 1, 40)) < 1e-35


@pytest.mark.parametrize("name", symsph.KERNELS)
def test_numeric_normalisation_and_second_moment(name):
    """value() integrated numerically agrees with the exact moments."""
    kern = kernel(name)
    x, w = np.polynomial.legendre.leggauss(40)
    total, second = 0.0, 0.0
    for a, b in zip(kern.breakpoints[:-1], kern.breakpoints[1:]):
        a, b = float(a), float(b)
        xs = 0.5 * (b - a) * x + 0.5 * (a + b)
        vals = kern.value(xs)
        total += 0.5 * (b - a) * np.dot(w, vals)
        second += 0.5 * (b - a) * np.dot(w, vals * xs**2)
    assert 2 * total == pytest.approx(1.0, abs=1e-13)
    assert 2 * second == pytest.approx(float(kern.moment(2)), abs=1e-13)


def test_seed_constants():
    """The seed states W_C2 = (5/4)(1-q)^3(1+3q) and W_C4 = (3/2)(1-q)^5(1+5q+8q^2)."""
    c2 = kernel("wendland_c2").pieces[0].expr
    c4 = kernel("wendland_c4").pieces[0].expr
    assert sp.expand(c2 - sp.Rational(5, 4) * (1 - q) ** 3 * (1 + 3 * q)) == 0
    assert sp.expand(c4 - sp.Rational(3, 2) * (1 - q) ** 5 * (1 + 5 * q + 8 * q**2)) == 0


@pytest.mark.parametrize(
    "name,expected",
    [
        ("wendland_c2", 2),
        ("wendland_c4", 4),
        ("wendland_c6", 6),
        ("cubic_spline", 2),
        ("quartic_spline", 3),
        ("quintic_spline", 4),  # M_n is C^(n-2)
        ("wendland_c2_ho4", 2),
        ("wendland_c4_ho4", 4),
        ("cubic_spline_ho4", 2),
        ("gaussian", -1),
        ("super_gaussian", -1),  # truncation jump
    ],
)
def test_smoothness(name, expected):
    assert kernel(name).smoothness == expected


def test_smoothness_against_finite_differences():
    """The first discontinuous derivative seen numerically matches the exact smoothness."""
    for name in ("wendland_c4", "quartic_spline"):
        kern = kernel(name)
        s = kern.smoothness
        d = 1e-7
        for b in kern.breakpoints[1:]:
            b = float(b)
            jump_s1 = kern.value(b + d, s + 1) - kern.value(b - d, s + 1)
            jump_s = kern.value(b + d, s) - kern.value(b - d, s)
            if kern.smoothness_at(sp.nsimplify(b)) == s:
                assert abs(jump_s1) > 1e-3
            # continuity: the jump of w^(s) shrinks like d * |w^(s+1)|
            slope = abs(kern.value(b + d, s + 1)) + abs(kern.value(b - d, s + 1))
            assert abs(jump_s) <= 4 * d * slope + 1e-9


def test_bspline_partition_of_unity():
    """sum_j M_n(x - j) = 1 for the cardinal B-splines (independent property)."""
    for name, n in (("cubic_spline", 4), ("quartic_spline", 5), ("quintic_spline", 6)):
        kern = kernel(name)
        for x in (0.0, 0.17, 0.5, 0.73):
            js = np.arange(-10, 11)
            total = np.sum(kern.value((x - js) * 2.0 / n)) * 2.0 / n
            assert total == pytest.approx(1.0, abs=1e-13)


@pytest.mark.parametrize("base", ["wendland_c2", "wendland_c4", "cubic_spline"])
def test_high_order_construction(base):
    w = kernel(base)
    w4 = kernel(base + "_ho4")
    xs = np.linspace(-1.2, 1.2, 97)
    assert np.allclose(w4.value(xs), (8 * w.value(2 * xs) - w.value(xs)) / 3, atol=1e-13)
    assert w4.moment(2) == 0 and w4.moment(4) != 0
    assert w4.order == 4 and w.order == 2


@pytest.mark.parametrize("name", symsph.KERNELS)
def test_value_matches_expression(name):
    kern = kernel(name)
    rng = np.random.default_rng(1)
    xs = rng.uniform(-1.1, 1.1, 25)
    for n in range(4):
        expr = kern.derivative_expression(n)
        f = sp.lambdify(q, expr, "mpmath")
        for x in xs:
            exact = float(f(abs(x))) * (np.sign(x) ** n if n % 2 else 1.0)
            assert kern.value(x, n) == pytest.approx(exact, rel=1e-11, abs=1e-11)
    # even kernel, odd first derivative
    assert np.allclose(kern.value(xs), kern.value(-xs))
    assert np.allclose(kern.value(xs, 1), -kern.value(-xs, 1))


def test_support_is_half_open():
    for name in symsph.KERNELS:
        assert kernel(name).value(1.0) == 0.0
        assert kernel(name).value(1.5, 2) == 0.0


def test_user_kernel_from_expression_pieces_and_piecewise():
    e = sp.Rational(5, 4) * (1 - q) ** 3 * (1 + 3 * q)
    a = Kernel("mine", e)
    b = Kernel("mine", [(0, 1, e)])
    c = Kernel("mine", sp.Piecewise((e, q < 1), (0, True)))
    assert a == b == c == kernel("wendland_c2")
    spline = kernel("cubic_spline")
    d = Kernel("split", spline.expression)
    assert d.breakpoints == spline.breakpoints
    t = sp.Symbol("t")
    assert Kernel("other-symbol", e.subs(q, t)) == a


def test_user_kernel_normalise():
    k = Kernel("unnormalised", (1 - q) ** 3 * (1 + 3 * q), normalise=True)
    assert k == kernel("wendland_c2")


@pytest.mark.parametrize(
    "pieces,message",
    [
        ((1 - q**2) ** 2, "not normalised"),
        ([(0, sp.Rational(1, 2), 1)], "support must end at q=1"),
        ([(sp.Rational(1, 4), 1, 1)], "contiguous"),
        (sp.sqrt(1 - q) * sp.Rational(3, 4), "not finite"),
        ((1 - q) ** 2 * sp.Rational(3, 2) * 0 + (1 - q) * 1, "w'(0)"),
        (sp.Symbol("a") * q, "depends on"),
        ([(0, 1, 1), (1, 1, 2)], "empty"),
    ],
)
def test_bad_user_kernels(pieces, message):
    with pytest.raises(KernelError) as err:
        Kernel("bad", pieces)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_unknown_kernel_lists_valid_names():
    with pytest.raises(UnknownNameError) as err:
        kernel("quartic")
    assert "wendland_c2" in str(err.value) and "\n" not in str(err.value)


def test_pysph_conversion_roundtrip():
    for name in ("cubic_spline", "quintic_spline", "wendland_c4", "gaussian"):
        res = pysph_to_symsph(name, 1.3, 20.0)
        back = symsph_to_pysph(name, res.K, res.phi)
        assert back.h_over_dx == pytest.approx(1.3) and back.wavelength_over_h == pytest.approx(20.0)
    # cubic spline: support 2h, so h/dx = 1.3 means 2.6 particles per support radius
    assert pysph_to_symsph("cubic_spline", 1.3, 20.0).phi == pytest.approx(1 / 2.6)
    assert pysph_to_symsph("quintic_spline", 1.0, 30.0).K == pytest.approx(10.0)
    with pytest.raises(KernelError):
        pysph_to_symsph(Kernel("x", kernel("wendland_c2").pieces), 1.3, 20.0)
