"""The mirror-folded lattice sums (:mod:`symsph.numeric.folded`) against the term-by-term sum
and the 30-digit sum: every lattice and scheme, long waves (where ``1 - cos`` would lose every
digit), waves at the zone's edge, and a lattice without a grid (the term-by-term fallback)."""

import numpy as np
import pytest
import sympy as sp

import symsph
from symsph.analysis.lattice_dispersion import LatticeDispersion, unit_direction
from symsph.numeric.folded import EvenTable, OddTable, mirror_symmetric

LATTICES_ND = ("square", "hexagonal", "cubic", "bcc", "fcc")


def _random_symmetric_set(rng, d, count=40, span=6):
    g = rng.integers(-span, span + 1, size=(count, d))
    images = [g * np.array(s) for s in np.ndindex(*(2,) * d) for s in [2 * np.array(s) - 1]]
    return np.unique(np.vstack(images), axis=0)


@pytest.mark.parametrize("d", (1, 2, 3))
def test_tables_are_the_term_by_term_sums(d):
    rng = np.random.default_rng(d)
    g = _random_symmetric_set(rng, d)
    r = np.linalg.norm(g, axis=1)
    c = np.cos(r) + 0.3  # weights that depend on |g| only: even under every mirror
    b = (np.sin(r) / np.where(r > 0, r, 1))[:, None] * g  # odd in g_a, even in the rest
    t = rng.normal(size=(700, d))  # more than one chunk of waves
    theta = t @ g.T
    # sums of ~300 terms of size O(1): a few ulps times the number of terms
    assert np.allclose(EvenTable(g, c).sin2(t), np.sin(theta / 2) ** 2 @ c, rtol=0, atol=1e-12)
    assert np.allclose(OddTable(g, b).sin(t), np.sin(theta) @ b, rtol=0, atol=1e-12)


def test_long_waves_keep_their_digits():
    # sum over the 8 neighbours of the square of sin^2(theta/2) at t = 1e-9: 1 - cos would give 0
    g = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [-1, -1], [1, -1], [-1, 1]])
    t = np.array([[1e-9, 2e-9]])
    exact = sum(np.sin(0.5 * (t[0] @ gi)) ** 2 for gi in g)
    assert EvenTable(g, np.ones(8)).sin2(t)[0] == pytest.approx(exact, rel=1e-15)


def test_mirror_symmetry_is_checked():
    assert mirror_symmetric(np.array([[1, 2], [-1, 2], [1, -2], [-1, -2]]))
    assert not mirror_symmetric(np.array([[1, 2], [-1, -2]]))  # inversion-symmetric only


@pytest.mark.slow
@pytest.mark.parametrize("lattice", LATTICES_ND)
def test_folded_equals_term_by_term_at_many_neighbours(lattice):
    """h/dx = 30 in 2D (about 3000 neighbours), 10 in 3D (about 4000), 400 random waves."""
    rng = np.random.default_rng(11)
    for scheme in symsph.SCHEMES:
        d = symsph.dispersion(scheme, "wendland_c4", lattice=lattice)
        phi = 1 / 30 if d.dimension == 2 else 1 / 10
        assert d._tables(phi) is not None  # every built-in lattice folds
        e = unit_direction(rng.normal(size=(400, d.dimension)), d.dimension)
        K = np.exp(rng.uniform(np.log(1.05 * d.nyquist(e) * phi), np.log(1e4)))
        folded, direct = d.multiplier(K, phi, e), d._multiplier_direct(K, phi, e)
        # both are float sums of a few thousand terms, rounded differently: each within a few
        # hundred ulps of the terms' size, |M| (K/2 pi)^2 sum |c|/sum c x^2 ~ 1e-4 at the
        # shortest waves.  So 1e-12 relative where M >= 1e-4 and 1e-16 absolute below, where
        # the kernel has filtered the wave out (measured against the 30-digit sum: both paths
        # 1e-13 to 2e-12 relative at M = 1e-6 to 1e-5)
        assert np.all(np.abs(folded - direct) <= 1e-12 * np.maximum(np.abs(direct), 1e-4)), (lattice, scheme)


@pytest.mark.slow
@pytest.mark.parametrize("lattice", LATTICES_ND)
def test_extreme_waves_against_the_30_digit_sum(lattice):
    """K = 1e8 (the sin^2 products carry the long wave) and K just above the zone's edge."""
    for scheme in symsph.SCHEMES:
        d = symsph.dispersion(scheme, "wendland_c2", lattice=lattice)
        phi = 0.2 if d.dimension == 2 else 0.35
        e = unit_direction(np.arange(1, d.dimension + 1, dtype=float), d.dimension)
        for K in (1e8, 1e4, 1.02 * d.nyquist(e) * phi):
            exact = float(d.multiplier(K, phi, e, precision=30))
            # a hundred terms, each accurate to an ulp: 1e-13 relative (the 1e-12 guarantee
            # with the margin the short wave's smaller M needs)
            assert abs(d.multiplier(K, phi, e) - exact) <= 1e-13 * abs(exact) + 1e-18, (scheme, K)


def test_a_lattice_without_a_grid_sums_term_by_term():
    a = sp.atan(sp.sqrt(2))  # rotated square: tan a = sqrt 2, so no Cartesian grid holds it
    rotated = symsph.Lattice("rotated", ((sp.cos(a), sp.sin(a)), (-sp.sin(a), sp.cos(a))), 8)
    assert rotated.grid is None
    d = LatticeDispersion("difference", "wendland_c2", rotated)
    assert d._tables(0.2) is None
    square = LatticeDispersion("difference", "wendland_c2", "square")
    # the rotated lattice along its own axis is the square lattice along x
    along = (float(sp.cos(a)), float(sp.sin(a)))
    assert d.multiplier(5.0, 0.2, along) == pytest.approx(square.multiplier(5.0, 0.2), rel=1e-13)


def test_the_grids_of_the_built_in_lattices():
    s3, s2 = sp.sqrt(3), sp.sqrt(2)
    expected = {"square": (1, 1), "hexagonal": (sp.Rational(1, 2), s3 / 2), "cubic": (1, 1, 1)}
    expected |= {"bcc": (1 / s3,) * 3, "fcc": (1 / s2,) * 3}
    for name, spacings in expected.items():
        lat = symsph.lattice(name)
        got, T = lat.grid
        assert all(sp.simplify(a - b) == 0 for a, b in zip(got, spacings)), name
        # T maps integer lattice coordinates onto the grid: g s = n A
        A = lat.matrix
        assert np.allclose(T * np.array([float(s) for s in got]), A, atol=1e-15), name


@pytest.mark.slow
@pytest.mark.parametrize("lattice", LATTICES_ND)
def test_the_error_keeps_its_digits_where_m_minus_one_loses_them(lattice):
    """B = M - 1 at long waves on a fine lattice, where ``multiplier - 1`` has lost five or more
    of its digits: against the 45-digit lattice sum minus one."""
    import mpmath

    lost = 0.0
    for scheme in symsph.SCHEMES:
        d = symsph.dispersion(scheme, "wendland_c6", lattice=lattice)
        phi = 1 / 16 if d.dimension == 2 else 1 / 6
        e = np.array([1.0, 0.4, 0.3][: d.dimension])
        Ks = np.array([1e7, 1e3, 1.2 * d.nyquist(e) * phi])
        B = d.error(Ks, phi, e)
        for K, b in zip(Ks, B):
            with mpmath.workdps(45):
                exact = float(d.multiplier(K, phi, e, precision=45) - 1)
            # the leading parts are summed at 30 digits; the float remainders carry a few
            # ulps times the kernel's sign changes (measured: at most 6e-15)
            assert abs(b - exact) <= 1e-13 * abs(exact), (scheme, K)
            lost = max(lost, abs(d.multiplier(K, phi, e) - 1 - exact) / abs(exact))
    assert lost > 1e-11  # the test is where the naive difference has lost digits (measured 6e-11 to 1e-3)


def test_the_error_is_the_multiplier_minus_one_without_the_symmetries():
    rectangular = symsph.Lattice("rectangular", ((1, 0), (0, 2)), 4)
    d = LatticeDispersion("difference", "wendland_c2", rectangular)
    K = np.array([3.0, 30.0])
    assert np.array_equal(d.error(K, 0.25), np.asarray(d.multiplier(K, 0.25)) - 1)
    square = symsph.dispersion("nested", "wendland_c2", lattice="square")
    assert isinstance(square.error(20.0, 0.2), float) and square.error(np.ones((2, 3)) * 20, 0.2).shape == (2, 3)
    # where nothing cancels, the two agree to rounding
    assert square.error(5.0, 0.3) == pytest.approx(square.multiplier(5.0, 0.3) - 1, rel=1e-13)


@pytest.mark.parametrize("lattice", LATTICES_ND)
def test_the_compiled_common_call_is_the_checked_path(lattice):
    """One float phi, a 1-D array of K and one direction per wave (or one for all) run in one
    compiled pass; it gives the checked path's numbers and leaves every refusal to it."""
    from symsph.core.errors import DomainError

    rng = np.random.default_rng(5)
    for scheme in symsph.SCHEMES:
        d = symsph.dispersion(scheme, "wendland_c4", lattice=lattice)
        phi = 0.5
        raw = rng.normal(size=(50, d.dimension))
        e = unit_direction(raw, d.dimension)
        K = np.exp(rng.uniform(np.log(1.05 * d.nyquist(e) * phi), np.log(1e6)))
        fused = d._fused(K, phi, raw)
        assert fused is not None  # every built-in form has the compiled pass at this spacing
        checked = d._multiplier_float(K, phi, e)
        # the same sums; only the direction's normalisation is rounded differently (a few ulps)
        assert np.allclose(fused, checked, rtol=1e-14, atol=0), scheme
        along = np.maximum(K, 1.05 * d.nyquist() * phi)  # the default direction: the first axis
        assert np.allclose(
            d.multiplier(along, phi), d._multiplier_float(along, phi, np.tile(d._axis, (50, 1))), rtol=1e-14
        )
        short, zero, nan = K.copy(), raw.copy(), K.copy()
        short[7] = 0.9 * d.nyquist(e[7]) * phi
        zero[3] = 0.0
        nan[11] = np.nan
        for args, text in (
            ((short, phi, raw), "resolvable limit"),
            ((K, phi, zero), "zero vector"),
            ((nan, phi, raw), "finite"),
        ):
            assert d._fused(*args) is None
            with pytest.raises(DomainError, match=text):
                d.multiplier(*args)
