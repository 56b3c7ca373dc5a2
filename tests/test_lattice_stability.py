"""Stability and time steps over the whole Brillouin zone (symsph.analysis.lattice_stability):
the line against the independent 1D certificate, unstable wave vectors confirmed by the
particle code, stable verdicts against dense samples of the exact multiplier."""

import numpy as np
import pytest

import symsph
from symsph.analysis.lattice_dispersion import LatticeDispersion
from symsph.analysis.lattice_stability import MAX_RELATIVE, zone_stability
from symsph.analysis.stability import dt_coefficient, stability_margin
from symsph.simulate.diffusion_nd import mode_decay

LINE_CASES = [
    ("difference", "wendland_c2", 0.25),
    ("difference", "cubic_spline", 0.3),  # a double zero at the Nyquist wave (M = 0 there)
    ("direct", "wendland_c2", 0.25),
    ("brookshaw", "quintic_spline", 0.2),
    ("nested", "wendland_c4", 0.3),
    ("difference", "quintic_spline", 0.2),
    ("direct", "cubic_spline", 0.2),
]


@pytest.mark.parametrize("scheme, kern, phi", LINE_CASES)
def test_on_the_line_the_zone_is_the_1d_certificate(scheme, kern, phi):
    # two certificates that share only the kernels: the 1D Taylor models in theta = k dx and
    # the d-dimensional boxes in k; their verdicts agree and the time steps agree to the
    # zone's stated accuracy (never above the 1D one: the zone's max is an upper bound)
    z = zone_stability(scheme, kern, "line", phi)
    one = stability_margin(scheme, kern, phi)
    assert one.certified and z.verdict in ("stable", "unstable")
    assert (z.verdict == "stable") == (one.M_min >= -1e-13)
    for method in ("euler", "rk4"):
        c1 = dt_coefficient(scheme, kern, phi, method, allow_unstable=True)
        cz = z.dt_coefficient(method, allow_unstable=True)
        assert 0 <= 1 - cz / c1 <= MAX_RELATIVE + 1e-12, (cz, c1)
    assert z.eigen_max <= z.eigen_max_attained * (1 + MAX_RELATIVE)


def test_structural_verdicts_need_no_grid():
    b = zone_stability("brookshaw", "wendland_c2", "hexagonal", 0.25)
    n = zone_stability("nested", "cubic_spline", "square", 0.3)
    assert (b.verdict, b.structural, n.verdict, n.structural) == ("stable", True, "stable", True)
    # nested: the SPH gradient vanishes at the zone's symmetry points (sin(pi n) = 0), so
    # M = 0 at the corner (pi, pi)/dx; the boxes' smallest M is next to it
    corner = LatticeDispersion("nested", "cubic_spline", "square").multiplier(np.sqrt(2) * 0.3, 0.3, (1, 1))
    assert abs(corner) < 1e-15 and 0 <= n.M_min < 1e-6


@pytest.mark.parametrize(
    "scheme, kern, lat, phi, cells",
    [("difference", "cubic_spline", "square", 0.3, 20), ("direct", "cubic_spline", "square", 0.2, 20)],
)
def test_an_unstable_wave_vector_grows_in_the_particle_code(scheme, kern, lat, phi, cells):
    z = zone_stability(scheme, kern, lat, phi)
    assert z.verdict == "unstable" and z.M_min < 0 and z.unstable_wave_vectors
    with pytest.raises(symsph.DomainError, match="unstable"):
        z.dt_coefficient("euler")
    # the nearest wave of a periodic block (k = 2 pi mode/(phi cells) on the square lattice):
    # the particle code (pair sums of kernel values, nothing shared) measures M < 0 there,
    # as the exact lattice multiplier does (now resolvable beyond K = 2 phi off the axes)
    k = np.array(z.worst_wave_vector)
    mode = np.rint(k * phi * cells / (2 * np.pi))
    measured = mode_decay(scheme, kern, lat, cells, phi, mode)
    assert measured.M < 0 and measured.residual < 1e-10
    kb = 2 * np.pi * mode / (phi * cells)
    d = LatticeDispersion(scheme, kern, lat)
    exact = d.multiplier(2 * np.pi / np.linalg.norm(kb), phi, direction=kb, precision=30)
    # the particle code's sums in float64: ~1e-14 of the individual terms (~10 here)
    assert abs(measured.M - float(exact)) < 1e-11


@pytest.mark.parametrize(
    "scheme, kern, lat, phi",
    [
        ("difference", "wendland_c2", "square", 0.25),
        ("direct", "wendland_c2", "hexagonal", 0.3),
        ("difference", "wendland_c4", "cubic", 0.4),
        ("brookshaw", "cubic_spline", "bcc", 0.4),
    ],
)
def test_stable_verdicts_and_time_steps_against_dense_samples(scheme, kern, lat, phi):
    # a certificate claims M >= -1e-13 everywhere and max |k|^2 M <= eigen_max; 20000 random
    # wave vectors of the zone through the exact multiplier (another code path: the stage
    # functions in sin^2 form, not the cosine coefficients) must not contradict either
    z = zone_stability(scheme, kern, lat, phi)
    assert z.verdict == "stable" and z.undecided_boxes == 0
    d = LatticeDispersion(scheme, kern, lat)
    rng = np.random.default_rng(7)
    t = rng.uniform(-0.5, 0.5, (20000, d.dimension))
    k = t @ (d.lattice.reciprocal / phi)
    kmag = np.linalg.norm(k, axis=1)
    keep = kmag > 1e-3
    k, kmag = k[keep], kmag[keep]
    K = 2 * np.pi / kmag
    fine = K >= d.nyquist(k) * phi  # inside the first zone
    M = np.asarray(d.multiplier(K[fine], phi, direction=k[fine]))
    assert np.min(M) >= -1e-13
    assert np.max(kmag[fine] ** 2 * M) <= z.eigen_max
    assert z.M_min >= -1e-13


def test_the_resolvable_limit_depends_on_the_direction():
    d = LatticeDispersion("difference", "wendland_c2", "square")
    assert d.nyquist() == pytest.approx(2) and d.nyquist((1, 1)) == pytest.approx(np.sqrt(2))
    assert LatticeDispersion("brookshaw", "wendland_c2", "hexagonal").nyquist() == pytest.approx(1.5)
    assert isinstance(d.multiplier(1.5 * 0.2, 0.2, direction=(1, 1)), float)
    with pytest.raises(symsph.DomainError, match=r"resolvable limit 2\*phi = 0.4 in this direction"):
        d.multiplier(0.3, 0.2)
    with pytest.raises(symsph.DomainError, match="phi must be"):
        zone_stability("difference", "wendland_c2", "square", 0.0)
    with pytest.raises(symsph.UnknownNameError):
        zone_stability("difference", "wendland_c2", "hexagon", 0.3)
