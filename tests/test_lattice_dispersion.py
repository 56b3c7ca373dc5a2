"""Laplacians on 2D and 3D lattices: the lattice multiplier against the 1D analysis, its own
50-digit sum, an independent particle code, the lattice symmetries and the continuum."""

import itertools

import mpmath
import numpy as np
import pytest
import sympy as sp

import symsph
from symsph.analysis.lattice_dispersion import LatticeDispersion
from symsph.definitions.radial import member, validate_normalised
from symsph.simulate.diffusion_nd import mode_decay

LATTICES_ND = ("square", "hexagonal", "cubic", "bcc", "fcc")
KERNELS_ND = (
    "wendland_c2",
    "wendland_c4",
    "wendland_c6",
    "cubic_spline",
    "quartic_spline",
    "quintic_spline",
    "gaussian",
    "super_gaussian",
)


@pytest.mark.parametrize("kernel", KERNELS_ND)
@pytest.mark.parametrize("d", (1, 2, 3))
def test_every_member_is_normalised_in_its_dimension(kernel, d):
    m = validate_normalised(member(kernel, d))
    assert m.dimension == d and m.radial(1.0) == 0 and np.isfinite(m.radial(0.999999, 2))


def test_the_codes_constants():
    # Wendland (1995) and Dehnen & Aly (2012), Table 1; Monaghan (1992) for M4, in support radii
    expected = {
        ("wendland_c2", 2): 7 / sp.pi,
        ("wendland_c2", 3): 21 / (2 * sp.pi),
        ("wendland_c4", 2): 9 / sp.pi,
        ("wendland_c4", 3): 495 / (32 * sp.pi),
        ("wendland_c6", 2): 78 / (7 * sp.pi),
        ("wendland_c6", 3): 1365 / (64 * sp.pi),
        ("cubic_spline", 2): 40 / (7 * sp.pi),
        ("cubic_spline", 3): 8 / sp.pi,
    }
    for (k, d), c in expected.items():
        assert sp.simplify(member(k, d).constant - c) == 0, (k, d)


@pytest.mark.parametrize("scheme", symsph.SCHEMES)
def test_the_line_lattice_is_the_1d_analysis(scheme):
    for kernel in ("wendland_c4", "quintic_spline", "gaussian"):
        one_d = symsph.dispersion(scheme, kernel)
        line = LatticeDispersion(scheme, kernel, "line")
        for K, phi in ((20.0, 0.1), (7.3, 0.137), (3.0, 0.5)):
            # the same finite sum in another order: a few ulps times the number of terms
            assert line.multiplier(K, phi) == pytest.approx(one_d.multiplier(K, phi), rel=1e-13), (kernel, K, phi)


#: the 3D lattices' 50-digit sums and particle runs take tens of seconds: the full tier
SLOW_3D = [
    pytest.param(name, marks=pytest.mark.slow) if name in ("cubic", "bcc", "fcc") else name for name in LATTICES_ND
]


@pytest.mark.parametrize("lattice", SLOW_3D)
def test_float_sum_against_the_50_digit_sum(lattice):
    rng = np.random.default_rng(7)
    for scheme in symsph.SCHEMES:
        for kernel in KERNELS_ND:
            d = symsph.dispersion(scheme, kernel, lattice=lattice)
            dim = d.dimension
            phi = float(rng.uniform(0.3, 0.55))
            K = float(rng.uniform(2.2 * phi, 30.0))
            direction = rng.normal(size=dim)
            exact = d.multiplier(K, phi, direction, precision=50)
            value = d.multiplier(K, phi, direction)
            # float64 lattice sums of O(100) terms of size O(1/phi^2) cancelling to O(1):
            # the 1e-12 relative is the guarantee
            assert abs(value - exact) <= 1e-12 * abs(exact), (scheme, kernel, phi, K)


CHECKS = [
    ("square", 24, 0.25, (2, 1)),
    ("hexagonal", 24, 0.25, (1, 2)),
    pytest.param("cubic", 9, 0.34, (1, 1, 0), marks=pytest.mark.slow),
    pytest.param("bcc", 10, 0.3, (1, 0, 2), marks=pytest.mark.slow),
    pytest.param("fcc", 10, 0.3, (1, 1, 1), marks=pytest.mark.slow),
]


@pytest.mark.parametrize("lattice,cells,phi,mode", CHECKS)
def test_the_particle_code_measures_the_multiplier(lattice, cells, phi, mode):
    for scheme in symsph.SCHEMES:
        for kernel in ("wendland_c4", "quintic_spline"):
            res = mode_decay(scheme, kernel, lattice, cells, phi, mode)
            assert res.residual < 1e-11  # the mode is an eigenvector of the code
            M = symsph.dispersion(scheme, kernel, lattice=lattice).multiplier(res.K, res.phi, res.direction)
            assert abs(res.M - M) <= 1e-8 * abs(M), (scheme, kernel, res.M, M)


def _point_group_samples(lattice):
    if lattice == "square":
        return [np.array([[0, 1], [1, 0]]), np.array([[-1, 0], [0, 1]]), np.array([[0, -1], [1, 0]])]
    if lattice == "hexagonal":
        c, s = np.cos(np.pi / 3), np.sin(np.pi / 3)
        return [np.array([[c, -s], [s, c]]), np.array([[1, 0], [0, -1]])]
    perms = [np.eye(3)[list(p)] for p in itertools.permutations(range(3))]
    return perms + [np.diag([-1, 1, 1]), np.diag([1, -1, -1])]


@pytest.mark.parametrize("lattice", LATTICES_ND)
def test_the_multiplier_has_the_lattice_symmetry(lattice):
    d = symsph.dispersion("nested", "wendland_c4", lattice=lattice)
    rng = np.random.default_rng(3)
    e = rng.normal(size=d.dimension)
    M = d.multiplier(6.0, 0.3, e)
    for R in _point_group_samples(lattice):
        assert d.multiplier(6.0, 0.3, R @ e) == pytest.approx(M, rel=1e-13)
    # not every rotation is a symmetry: a generic direction differs from the first axis
    assert abs(d.multiplier(6.0, 0.3) - M) > 1e-9


@pytest.mark.parametrize("lattice,transform", [("square", "J0"), ("hexagonal", "J0"), ("cubic", "sinc")])
def test_the_difference_form_tends_to_the_kernels_transform(lattice, transform):
    m = member("wendland_c4", 2 if transform == "J0" else 3)
    K = 10.0
    k = 2 * mpmath.pi / K
    with mpmath.workdps(30):
        if transform == "J0":
            ft = 2 * mpmath.pi * mpmath.quad(lambda r: m.radial_mp(r) * mpmath.besselj(0, k * r) * r, [0, 1])
        else:
            ft = 4 * mpmath.pi * mpmath.quad(lambda r: m.radial_mp(r) * mpmath.sinc(k * r) * r * r, [0, 1])
    d = symsph.dispersion("difference", "wendland_c4", lattice=lattice)
    errors = [abs(d.multiplier(K, phi) - float(ft)) for phi in (0.2, 0.05)]
    # measured: 5e-4 at phi = 0.2 and at most 2.1e-7 at 0.05 on these lattices (an envelope
    # ~phi^5 with lattice-dependent oscillation); the bound says "tends to", with room
    assert errors[0] < 1e-3 and errors[1] < 1e-6 and errors[1] < errors[0] / 100


def test_anisotropy_is_spread_over_directions():
    sq = symsph.dispersion("difference", "cubic_spline", lattice="square")
    lo, hi, e_lo, e_hi = sq.anisotropy(8.0, 0.25)
    assert lo < sq.multiplier(8.0, 0.25, e_lo) + 1e-15 and hi == pytest.approx(sq.multiplier(8.0, 0.25, e_hi))
    assert lo <= sq.multiplier(8.0, 0.25) <= hi and hi - lo > 1e-6
    hexagonal = symsph.dispersion("difference", "cubic_spline", lattice="hexagonal")
    lo_h, hi_h, _, _ = hexagonal.anisotropy(8.0, 0.25)
    assert hi_h - lo_h < (hi - lo) / 10  # six-fold: isotropic to higher order


def test_bad_input_is_one_line():
    d = symsph.dispersion("brookshaw", "wendland_c2", lattice="square")
    with pytest.raises(symsph.DomainError, match="direction must have 2 components"):
        d.multiplier(10.0, 0.2, (1.0, 0.0, 0.0))
    with pytest.raises(symsph.DomainError, match="zero vector"):
        d.multiplier(10.0, 0.2, (0.0, 0.0))
    with pytest.raises(symsph.UnknownNameError, match="did you mean 'square'"):
        symsph.dispersion("brookshaw", "wendland_c2", lattice="squar")
    with pytest.raises(symsph.KernelError, match="no 2-dimensional member"):
        symsph.dispersion("brookshaw", "wendland_c2_ho4", lattice="square")
    with pytest.raises(symsph.DomainError, match="resolvable"):
        d.multiplier(0.1, 0.2)
    with pytest.raises(symsph.DomainError, match="too few"):
        mode_decay("brookshaw", "wendland_c2", "square", 4, 0.25, (1, 0))


def test_the_guide_snippet_runs_as_pasted():
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "guide" / "lattices.md").read_text()
    blocks = [b.split("```")[0] for b in text.split("```python\n")[1:]]
    assert len(blocks) == 3
    space = {}
    for block in blocks:  # in order, one namespace, as a reader pastes them
        exec(compile(block, "lattices.md", "exec"), space)
    # what the comments say
    assert (space["d"].order_phi, space["d"].order_K, space["d"].unconditional) == (sp.Rational(9, 2), 2, True)
    assert space["z"].verdict == "unstable" and all(abs(c) > 1e-3 for c in space["z"].worst_wave_vector)
    hexagonal = symsph.dispersion("brookshaw", "wendland_c4", lattice="hexagonal")
    b, naive = hexagonal.error(1e6, 0.02), hexagonal.multiplier(1e6, 0.02) - 1
    assert 1e-5 < abs(naive - b) / abs(b) < 1e-4  # "multiplier - 1 keeps 4 digits here"


@pytest.mark.parametrize("scheme", symsph.SCHEMES)
def test_the_continuum_on_the_line_is_the_1d_continuum(scheme):
    for kernel in ("wendland_c4", "cubic_spline"):
        one_d = 1 + symsph.dispersion(scheme, kernel).continuum_error(10.0)
        # 30-digit quadrature against the 1D closed form: both exact to double rounding
        assert LatticeDispersion(scheme, kernel, "line").continuum(10.0) == pytest.approx(one_d, rel=1e-14)


@pytest.mark.parametrize("lattice", ("square", "hexagonal", "cubic"))
def test_every_scheme_tends_to_its_continuum(lattice):
    d3 = lattice == "cubic"
    for scheme in ("difference", "nested", "brookshaw"):
        d = symsph.dispersion(scheme, "wendland_c4", lattice=lattice)
        M0 = d.continuum(10.0)
        coarse, fine = (abs(d.multiplier(10.0, phi) - M0) for phi in ((0.2, 0.05) if d3 else (0.2, 0.04)))
        # measured: 3e-4 .. 1e-3 at phi = 0.2 and below 3e-7 at the finer spacing
        assert fine < 1e-6 and fine < coarse / 100, (scheme, coarse, fine)
    # the float value is the 30-digit quadrature rounded: the 40-digit one agrees to rounding
    assert abs(d.continuum(10.0, precision=40) - d.continuum(10.0)) <= 2e-16 * abs(d.continuum(10.0))
