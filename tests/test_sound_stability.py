"""Lattice stability of sound waves: the certified Routh--Hurwitz verdicts against brute-force
root scans and against the independent 110-digit linearisation of the particle equations."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from symsph import sound
from symsph.analysis.sound import CATALOGUE, catalogue_stability

from symsph.definitions.kernels import kernel

sys.path.insert(0, str(Path(__file__).parent))
import sound_reference as ref  # noqa: E402

KERNELS = ("wendland_c4", "cubic_spline", "quintic_spline", "gaussian")
SPACINGS = (0.25, 1 / 7.5, 0.05)
CASES = [(name, kern) for name in CATALOGUE for kern in KERNELS]


def brute_growth(w, ph, points=40001):
    """``max Im(omega) dx/c`` over every mode on a dense ``theta = k dx`` grid (roots of the
    relation, not the Hurwitz conditions), and the ``theta`` where it is attained."""
    theta = np.unique(np.concatenate([np.geomspace(1e-5, 0.1, points // 4), np.linspace(0.1, math.pi, points)]))
    Kv = 2 * math.pi * ph / theta
    modes = w.modes(Kv, np.full_like(Kv, ph))
    s = theta[:, None] * modes  # omega dx / c = Omega k dx
    g = np.max(s.imag, axis=-1)
    i = int(np.argmax(g))
    return float(g[i]), float(theta[i]), float(np.max(np.abs(s)))


@pytest.mark.slow
@pytest.mark.parametrize("name,kern", CASES, ids=[f"{n}-{k}" for n, k in CASES])
def test_certified_verdict_agrees_with_a_dense_root_scan(name, kern):
    w = sound.wave(kernel=kern, **CATALOGUE[name])
    for ph in SPACINGS:
        v = w.lattice_stability(ph)
        assert v.verdict in ("stable", "unstable"), (ph, v)
        g, th, scale = brute_growth(w, ph)
        # a neutral double root (s^2 = 0 at theta -> 0, or a neutral pair) is split by
        # float64 rounding by up to sqrt(eps) |s| ~ 1.5e-8 |s|: growth below 1e-7 |s| is
        # rounding; every instability found here grows at 1e-4 |s| or more
        if v.verdict == "stable":
            assert g <= 1e-7 * scale, (ph, g, th)
        else:
            assert g > 1e-6 * scale, (ph, g, th)
            assert v.growth == pytest.approx(g / ph, rel=1e-3)  # growth in h/c units: / phi


def _reference_growth(kern, formulation, ph, wavelength_dx):
    """``max Im(omega) h/c`` over the modes of the 110-digit reference at ``K = M phi``
    (``phi`` dyadic, so the float lattice is the reference's exactly)."""
    K = ph * wavelength_dx
    n = wavelength_dx * math.ceil((2 / ph + 2) / wavelength_dx)  # whole wavelengths, beyond the support
    k = 2 * math.pi / K
    return max(float((k * complex(om)).imag) for om in ref.modes(kernel(kern), formulation, K, ph, n))


@pytest.mark.slow
def test_pairing_instability_of_the_truncated_gaussian_with_background_pressure():
    """A finding: with ``P_bg = rho c^2`` the truncated Gaussian is stable at h/dx = 5 and
    lets waves of two to three particle spacings grow at every summary spacing from
    h/dx = 7.5 (its conservative coefficient ``c_2`` turns negative; the onset in between is
    not monotone), with either density; the polynomial kernels stay stable at every spacing
    of the summary."""
    from symsph.analysis.sound import STABILITY_SPACINGS

    form = CATALOGUE["summation/symmetric/P_bg=1"]
    w = sound.wave(kernel="gaussian", **form)
    assert w.lattice_stability(0.2).verdict == "stable"
    v = w.lattice_stability(0.1)
    assert v.verdict == "unstable" and v.growth > 0.1 and 2 <= v.K_growth / 0.1 <= 3
    cont = sound.wave(kernel="gaussian", **CATALOGUE["continuity/symmetric/P_bg=1"])
    assert cont.lattice_stability(0.2).verdict == "stable" and cont.lattice_stability(0.1).verdict == "unstable"
    assert all(w.lattice_stability(ph).verdict == "unstable" for ph in STABILITY_SPACINGS if 1 / ph >= 7.5)
    for kern in ("wendland_c2", "wendland_c4", "cubic_spline", "quintic_spline"):
        for name in ("summation/symmetric/P_bg=1", "continuity/symmetric/P_bg=1"):
            poly = sound.wave(kernel=kern, **CATALOGUE[name])
            assert all(poly.lattice_stability(ph).verdict == "stable" for ph in STABILITY_SPACINGS), (kern, name)
    c2 = dict((c[0], c) for c in v.conditions)["c2"]
    assert c2[3] == -1 and c2[1] < -1e-5
    # the independent linearisation of the particle equations: the wave of 3 dx grows
    # (1/phi = 32/3: not an integer, where the truncated Gaussian's jump at q = 1 would put a
    # delta function in the summation density's derivative)
    ph = 0.09375
    g = _reference_growth("gaussian", dict(form), ph, 3)
    assert g > 0.05
    ours = float(np.max(w.modes(3 * ph, ph).imag)) * 2 * math.pi / (3 * ph)
    assert ours == pytest.approx(g, rel=1e-10)
    assert sound.wave(kernel="wendland_c4", **form).lattice_stability(0.1).verdict == "stable"


@pytest.mark.slow
def test_a_narrow_long_wave_band_is_found_near_the_delta_sph_threshold():
    """Symmetric pressure, ``P_bg = rho c^2``, delta-SPH ``D = 0.1`` and Brookshaw viscosity:
    the continuum is unstable for ``nu < (2 beta - 1) D = 0.1``.  Just below it the lattice
    grows only for ``k dx`` below about 0.01 and by ``1e-8 c/dx``; the certificate finds
    that band, and also that at ``phi = 1/4`` the lattice error of the blocks moves the
    threshold below ``nu = 0.0999`` (stable there although the continuum is not)."""
    w = sound.wave(
        kernel="wendland_c4",
        density="continuity",
        pressure="symmetric",
        background=1.0,
        viscosity="brookshaw",
        nu=0.0999,
        diffusion=0.1,
    )
    assert w.long_wave_stability()[0] == "unstable" and w.continuum_stability().verdict == "unstable"
    v = w.lattice_stability(0.1)
    assert v.verdict == "unstable"
    g, th, scale = brute_growth(w, 0.1, points=200001)
    assert 0 < g < 1e-7 and th < 0.01
    stable = w.lattice_stability(0.25)
    assert stable.verdict == "stable"
    g, th, scale = brute_growth(w, 0.25, points=200001)
    assert g <= 1e-9 * scale
    above = sound.wave(
        kernel="wendland_c4",
        density="continuity",
        pressure="symmetric",
        background=1.0,
        viscosity="brookshaw",
        nu=0.1001,
        diffusion=0.1,
    )
    assert above.long_wave_stability()[0] == "damped"
    assert all(above.lattice_stability(ph).verdict == "stable" for ph in (0.25, 0.1, 1 / 30))


@pytest.mark.slow
def test_delta_sph_with_background_pressure_and_no_viscosity_grows_on_every_lattice():
    w = sound.wave(kernel="cubic_spline", **CATALOGUE["continuity/symmetric/P_bg=1/delta-sph"])
    for ph in (0.5, 0.2, 1 / 7.5, 0.02):
        v = w.lattice_stability(ph)
        assert v.verdict == "unstable"
        # the growth rate is of order c/h: the long-wave instability of the continuum
        g, _, _ = brute_growth(w, ph)
        assert v.growth == pytest.approx(g / ph, rel=1e-3) and v.growth > 0.05


def test_stability_summary_is_plain_data_and_withholds_dt_when_unstable():
    st = catalogue_stability("continuity/symmetric/P_bg=1/delta-sph", "wendland_c4")
    rec = st.to_dict()
    assert rec["continuum"] == "unstable" and rec["lattice"] == "unstable" and rec["dt_rk4"] is None
    assert len(rec["unstable_spacings"]) == len(rec["spacings"])
    ok = catalogue_stability("continuity/difference/brookshaw", "wendland_c4")
    assert ok.lattice_summary == "stable" and ok.unstable_spacings == ()
    w = sound.wave(kernel="wendland_c4", **CATALOGUE["continuity/difference/brookshaw"])
    assert ok.dt_rk4 == pytest.approx(w.dt_max(0.1, "rk4"), rel=1e-12)


def test_neutral_systems_are_stable_with_zero_dissipation_conditions():
    w = sound.wave(kernel="wendland_c4", density="summation", pressure="symmetric")
    v = w.lattice_stability(0.1)
    assert v.verdict == "stable" and v.growth == 0.0
    names = [c[0] for c in v.conditions]
    assert names == ["c1", "c2"] and v.conditions[0][1:] == (0.0, 0.0, 1)  # c1 = 0 by structure


def test_max_growth_reports_no_growth_where_the_lattice_is_certified_stable():
    """The dense scan splits the neutral double root at theta -> 0 by rounding (1.5e-8 here);
    with a certified stable verdict max_growth says 0, not growth."""
    w = sound.wave(kernel="cubic_spline", density="summation", pressure="symmetric", background=1.0)
    assert w._scan_growth(0.05, 2000)[0] > 0  # the rounding artefact is there
    assert w.lattice_stability(0.05).verdict == "stable"
    assert w.max_growth(0.05)[0] == 0.0
    # and the time step is not withheld for it (the split at the Nyquist wave is as large
    # as the root there, so it is judged against the spectrum's scale)
    assert w.dt_max(0.05, "rk4") > 0.5
    grows = sound.wave(kernel="gaussian", density="summation", pressure="symmetric", background=1.0)
    assert grows.max_growth(0.1)[0] == pytest.approx(grows.lattice_stability(0.1).growth, rel=1e-12)


def test_time_steps_per_integrator_in_the_summary():
    from symsph.core.integrators import METHODS

    neutral = catalogue_stability("summation/symmetric", "wendland_c4")
    damped = catalogue_stability("continuity/difference/brookshaw", "wendland_c4")
    w = sound.wave(kernel="wendland_c4", **CATALOGUE["continuity/difference/brookshaw"])
    assert set(neutral.dt) == set(METHODS) == set(damped.to_dict()["dt"])
    # a neutral spectrum lies on the imaginary axis: Euler and RK2 have no stable step there
    assert neutral.dt["euler"] == 0.0 and neutral.dt["rk2"] == 0.0 and neutral.dt["rk4"] > 1
    for m in METHODS:
        assert damped.dt[m] == pytest.approx(w.dt_max(0.1, m), rel=1e-12) and damped.dt[m] > 0


@pytest.mark.parametrize("scale", ["1", "pi", "atan(10)", "7*exp(-9)"])
def test_continuum_verdict_does_not_depend_on_how_the_constants_are_written(scale):
    """A Hurwitz determinant that is exactly zero (an undamped pair beside damped modes)
    comes out of 60-digit constants as ~1e-64 of its parts: the numeric branch must read it
    as zero, as the exact branch does, whatever the constants (the verdict is "unstable":
    a condition that is not positive)."""
    import types
    import sympy as sp
    from symsph.analysis.sound import Wave
    from symsph.derivation.linearise import Omega, k as ksym

    P = sp.expand(
        sp.sympify(scale) * (Omega**2 - 1 + sp.exp(-9)) * (Omega**2 + sp.I * sp.erf(3) * ksym * Omega / 20 - sp.erf(3))
    )
    poly = sp.Poly(P, Omega, domain="EX")
    stand_in = types.SimpleNamespace(degree=4, _continuum_exprs=[poly.coeff_monomial(Omega**n) for n in range(5)])
    assert Wave.long_wave_stability(stand_in)[0] == "unstable"
    exact = sp.Poly(sp.expand(sp.sympify(scale) * (Omega**2 - 1) * (Omega**2 + sp.I * ksym * Omega / 20 - 1)), Omega)
    rational = types.SimpleNamespace(degree=4, _continuum_exprs=[exact.coeff_monomial(Omega**n) for n in range(5)])
    if scale == "1":
        assert Wave.long_wave_stability(rational)[0] == "unstable"


@pytest.mark.slow
@pytest.mark.parametrize("kernel", ["gaussian", "quartic_spline"])
def test_continuum_instability_over_K_is_the_fine_lattices_limit(kernel):
    """With a background pressure the truncated Gaussian and the quartic spline grow in the
    SPH continuum at finite K although the long-wave relation is neutral.  The continuum's
    growth rate at the reported K is the limit of the lattice's (lattice sums, not the
    continuum integrals) as phi -> 0 at non-integer 1/phi: the difference falls like phi."""
    w = sound.wave(kernel=kernel, density="summation", pressure="symmetric", background=1.0)
    c = w.continuum_stability()
    assert w.long_wave_stability()[0] == "neutral"
    assert c.verdict == "unstable" and c.certified and c.bands
    K = c.K_at_max_growth
    assert any(lo <= K <= hi for lo, hi in c.bands)
    assert c.max_growth == pytest.approx(w.continuum_growth(K), rel=1e-12)
    diffs = []
    for inv_phi in (400.37, 800.37, 1600.37):
        ph = 1 / inv_phi
        modes = w.modes(K, ph)
        diffs.append(abs(float(np.max(2 * np.pi / K * modes.imag)) - c.max_growth))
    assert diffs[2] < diffs[1] < diffs[0] and diffs[2] < 1e-2 * c.max_growth
    # and outside every band the continuum does not grow
    for lo, hi in c.bands[:3]:
        for K_out in (0.9 * lo, 1.1 * hi):
            if not any(a <= K_out <= b for a, b in c.bands) and K_out > 0.01:
                assert w.continuum_growth(K_out) <= 1e-7 * 2 * np.pi / K_out


@pytest.mark.slow
def test_the_gaussian_continuum_grows_at_every_short_wave():
    """A finding: the Gaussian's growth with a background pressure does not stop at a finite
    band; it tends to a constant rate as K -> 0 (the W'' block tends to int W'' = W'(1-) < 0,
    the jump's share), confirmed from 50-digit continuum blocks at K = 0.01."""
    from symsph.analysis.sound_stability import _confirm_growth

    w = sound.wave(kernel="gaussian", density="summation", pressure="symmetric", background=1.0)
    c = w.continuum_stability()
    assert c.bands[0][0] <= 2.1e-5 and c.bands[0][1] > 0.3
    rates = w.continuum_growth(np.array([0.05, 0.01, 1e-3]))
    assert np.all(rates > 0.1) and np.ptp(rates) < 0.01
    assert _confirm_growth(w, 0.01)


def test_a_polynomial_kernel_continuum_without_growth_is_stable():
    w = sound.wave(kernel="wendland_c4", density="summation", pressure="symmetric", background=1.0)
    c = w.continuum_stability()
    assert c.verdict == "stable" and c.long_wave == "neutral" and c.bands == () and c.max_growth == 0.0
    K = np.geomspace(0.01, 1e4, 20000)
    assert np.all(w.continuum_growth(K) <= 1e-7 * 2 * np.pi / K)
