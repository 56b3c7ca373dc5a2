"""A neighbour exactly on the edge q = 1 (integer 1/phi): the two conventions.

``edge="exclude"`` (the half-open support, the default) and ``edge="include"`` (the
neighbour interacts with the kernel's inside limits ``w(1-), w'(1-), w''(1-)``) give the
same relation for every kernel that vanishes at the edge, and different ones for the
truncated Gaussians.  Each convention is checked against paths that share no code with the
float evaluators: the 40-digit lattice sums and the particle code with the edge pairs left
out or kept."""

import numpy as np
import pytest

import symsph
from symsph import dispersion, simulate, sound, stability


def test_kernels_that_vanish_at_the_edge_do_not_see_the_convention():
    d = dispersion("brookshaw", "wendland_c4")
    K = np.array([0.3, 2.0, 40.0])
    assert np.array_equal(d.multiplier(K, 0.1, edge="include"), d.multiplier(K, 0.1))
    w = sound.wave(kernel="cubic_spline", density="summation", pressure="symmetric", background=1.0, edge="include")
    assert (
        w.orders.order_phi_phase
        == sound.wave(
            kernel="cubic_spline", density="summation", pressure="symmetric", background=1.0
        ).orders.order_phi_phase
    )
    st = sound.catalogue_stability("summation/symmetric/P_bg=1", "wendland_c4")
    assert st.edge == "exclude" and st.edge_include is None


@pytest.mark.parametrize("scheme", ["direct", "difference", "brookshaw", "nested"])
def test_gaussian_laplacians_under_both_conventions_are_the_exact_sums(scheme):
    d = dispersion(scheme, "gaussian")
    K = [0.25, 3.0, 40.0, 1e4]
    for edge in ("exclude", "include"):
        for ph in (0.1, 1 / 7):  # integer lattices: a neighbour on the edge
            for Kv in K:
                if Kv < 2 * ph:
                    continue
                ref = float(d.multiplier(Kv, ph, precision=40, edge=edge))
                B_ref = float(d.error(Kv, ph, precision=40, edge=edge))
                assert abs(d.multiplier(Kv, ph, edge=edge) - ref) <= 1e-12 * max(abs(ref), 1e-3)
                # B to the evaluator's stated accuracy for the truncated Gaussians (1e-12 of the parts)
                assert abs(d.error(Kv, ph, edge=edge) - B_ref) <= 2e-11 * (abs(B_ref) + 1e-3)
        # off the integer lattices the conventions are the same
        assert d.multiplier(3.0, 0.107, edge="include") == d.multiplier(3.0, 0.107)
    assert d.multiplier(3.0, 0.1, edge="include") != d.multiplier(3.0, 0.1)


@pytest.mark.slow
@pytest.mark.parametrize("edge", ["exclude", "include"])
@pytest.mark.parametrize(
    "f",
    [
        dict(density="summation", pressure="symmetric", background=1.0),
        dict(density="continuity", pressure="difference", viscosity="brookshaw", nu=0.05),
    ],
)
def test_gaussian_waves_under_both_conventions_are_the_particle_codes(edge, f):
    """The particle code on integer lattices with the edge pairs left out ("exclude") or
    kept with the kernel continued past q = 1 by 1e-3 ("include"): its linearised step is
    the wave of the same convention to 1e-8."""
    w = sound.wave(kernel="gaussian", edge=edge, **f)
    other = sound.wave(kernel="gaussian", edge="include" if edge == "exclude" else "exclude", **f)
    for K, ph in [(2.0, 0.125), (10.0, 0.1), (1.3, 0.25)]:
        r = simulate.sound_mode("gaussian", K, ph, edge=edge, **f)
        om = complex(w.omega(r.K_realised, ph, precision=30))
        assert abs(r.omega - om) <= 1e-8 * abs(om)
        # the conventions differ by far more than that
        assert abs(complex(other.omega(r.K_realised, ph)) - om) > 1e-5 * abs(om)


def test_the_gaussian_pairing_growth_depends_on_the_convention():
    """The README's Gaussian numbers are quoted with the convention; with the edge neighbour
    included the growth at h/dx = 10 is less than half (it still grows)."""
    f = dict(density="summation", pressure="symmetric", background=1.0)
    excl = sound.wave(kernel="gaussian", **f).lattice_stability(0.1)
    incl = sound.wave(kernel="gaussian", edge="include", **f).lattice_stability(0.1)
    assert excl.verdict == incl.verdict == "unstable" and incl.growth < 0.5 * excl.growth
    st = sound.catalogue_stability("summation/symmetric/P_bg=1", "gaussian")
    assert st.edge_include is not None and "0.1" in st.edge_include["differs_at"]
    assert st.edge_include["growth_by_spacing"]["0.1"] == pytest.approx(incl.growth, rel=1e-12)
    with pytest.raises(symsph.SymsphError, match="edge"):
        sound.wave(kernel="gaussian", edge="include", **f).orders


def test_laplacian_stability_functions_take_the_convention():
    ex = stability.stability_margin("difference", "gaussian", 0.1)
    inc = stability.stability_margin("difference", "gaussian", 0.1, edge="include")
    d = dispersion("difference", "gaussian")
    K = np.geomspace(0.2, 1e3, 200001)
    for m, edge in ((ex, "exclude"), (inc, "include")):
        scan = d.multiplier(K, 0.1, edge=edge)
        assert m.M_min <= scan.min() + 1e-12 and m.M_min == pytest.approx(scan.min(), rel=1e-3)
    assert inc.M_min != ex.M_min
    with pytest.raises(symsph.SymsphError, match="edge"):
        d.multiplier(3.0, 0.1, edge="inside")
