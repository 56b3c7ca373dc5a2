"""The dissipation comparison: calibration, the cheapest model, spurious damping."""

import math

import mpmath
import numpy as np
import pytest

from symsph.analysis.sound_dissipation import MODELS, calibrated_wave, cheapest_dissipation, spurious_damping
from symsph.core.errors import SymsphError
from stated import stated_text


@pytest.mark.parametrize("kern", ["wendland_c2", "wendland_c4", "cubic_spline", "quintic_spline"])
def test_artificial_viscosity_is_calibrated_to_the_viscosity(kern):
    w = calibrated_wave("monaghan", kern, nu=0.02)
    # nu_eff is linear in alpha: alpha = nu / nu_eff(1) reproduces nu up to one rounding
    assert abs(float(w.nu_pde) - 0.02) <= 4e-16 * 0.02 * 8


def test_delta_sph_damps_sound_exactly_like_the_brookshaw_viscosity():
    """With continuity density, difference pressure and no background pressure, delta-SPH
    ``D L_brookshaw(rho)`` and the viscosity ``D L_brookshaw(v)`` give the same lattice
    relation (the mass and momentum equations exchange the same operator): a finding."""
    d = calibrated_wave("delta-sph", "wendland_c4", nu=0.03)
    v = calibrated_wave("viscosity:brookshaw", "wendland_c4", nu=0.03)
    K = np.array([0.7, 3.0, 20.0, 300.0])
    for ph in (0.3, 0.1, 1 / 30):
        assert np.allclose(d.modes(K, ph), v.modes(K, ph), rtol=1e-13, atol=1e-15)
        assert float(abs(d.omega(20.0, ph, precision=40) - v.omega(20.0, ph, precision=40))) < 1e-38


def _B50(w, K, N):
    om = w.omega(K, 1 / mpmath.mpf(N), precision=50)
    ex = complex(w.exact(K))
    with mpmath.workdps(50):
        return float(mpmath.im(om) / mpmath.mpf(ex.imag) - 1)


@pytest.mark.slow
def test_cheapest_rows_are_minimal_and_stay_below_the_target():
    kernels = ["wendland_c4", "cubic_spline"]
    rows = cheapest_dissipation(40.0, 1e-3, 0.01, kernels, N_max=60)
    assert {(r.model, r.kernel) for r in rows} == {(m, k) for m in MODELS for k in kernels}
    reached = [r for r in rows if r.N is not None]
    assert [r.neighbours for r in reached] == sorted(r.neighbours for r in reached)
    for r in reached:
        w = calibrated_wave(r.model, r.kernel, 0.01)
        N_all = np.arange(r.N, r.searched_up_to + 1)
        assert np.all(np.abs(w.damping_error(np.full(N_all.size, 40.0), 1.0 / N_all)) <= 1e-3)
        # the row's N, checked by the 50-digit lattice sums (not the float evaluator)
        assert abs(_B50(w, 40.0, r.N)) <= 1e-3 and r.stable
        if r.N > 1 and 40.0 >= 2 / (r.N - 1):
            assert abs(_B50(w, 40.0, r.N - 1)) > 1e-3
    for r in rows:
        if r.N is None:
            assert r.reason, r


@pytest.mark.slow
def test_cheapest_answer_is_not_the_search_limit():
    """viscosity:direct x cubic_spline at K = 100, |B| <= 1e-3: even lattices pass from N = 2,
    odd ones only from N = 1867 (the direct form's K^2-growing term on odd N).  The answer
    is the same whatever the first search range, and each class threshold is confirmed by
    50-digit lattice sums on either side."""
    answers = [
        cheapest_dissipation(100.0, 1e-3, 0.01, ["cubic_spline"], models=["viscosity:direct"], N_max=n)[0]
        for n in (60, 200, 1000)
    ]
    assert len({(r.N, tuple(sorted(r.N_by_residue.items()))) for r in answers}) == 1
    r = answers[0]
    assert r.N is not None and r.N > 1000 and r.reason is None and r.searched_up_to > r.N
    w = calibrated_wave("viscosity:direct", "cubic_spline", 0.01)
    odd = r.N_by_residue[1]
    assert odd % 2 == 1 and abs(_B50(w, 100.0, odd)) <= 1e-3 < abs(_B50(w, 100.0, odd - 2))
    assert r.N == odd - 1 and abs(_B50(w, 100.0, r.N)) <= 1e-3  # the even one just below passes
    assert r.N_by_residue[0] == 2 and all(abs(_B50(w, 100.0, N)) <= 1e-3 for N in (2, 4, 6))


def test_cheapest_reports_classes_that_pass_early_and_unreachable_targets():
    row = cheapest_dissipation(100.0, 1e-3, 0.01, ["cubic_spline"], models=["delta-sph"])[0]
    w = calibrated_wave("delta-sph", "cubic_spline", 0.01)
    assert row.N_by_residue[0] < row.N <= row.N_by_residue[1]
    assert all(abs(_B50(w, 100.0, N)) <= 1e-3 for N in range(row.N_by_residue[0], row.N, 2))
    assert abs(_B50(w, 100.0, row.N - 1)) > 1e-3
    # the continuum error alone exceeds a target that small: no lattice reaches it, no limit needed
    far = cheapest_dissipation(10.0, 1e-5, 0.01, ["wendland_c4"], models=["viscosity:brookshaw"])[0]
    assert far.N is None and "continuum error" in far.reason and far.searched_up_to <= 200


@pytest.mark.parametrize("model,strength", [("monaghan", 1.0), ("delta-sph", 0.1)])
def test_spurious_damping_is_first_order_in_h_over_lambda(model, strength):
    s = spurious_damping(model, "wendland_c4", strength, [100.0, 1000.0, 1e4], [0.02])
    ratio = [d / lim - 1 for d, lim in zip(s.decrement[0], s.limit)]
    # the continuum's next term is O(k^2) relative: the ratio's error falls 100x per decade
    slopes = [math.log10(abs(ratio[i + 1] / ratio[i])) for i in range(2)]
    assert abs(slopes[0] + 2) < 0.05, ratio
    # beyond K = 1e3 the lattice part of nu_eff at phi = 0.02 (about 1e-8 relative for the
    # artificial viscosity) starts to show: still decreasing, more slowly
    assert abs(ratio[2]) < abs(ratio[1]) / 50


@pytest.mark.parametrize(
    "call",
    [
        lambda: calibrated_wave("xsph", "wendland_c4", 0.01),
        lambda: calibrated_wave("monaghan", "wendland_c4", 0.0),
        lambda: calibrated_wave("monaghan", "wendland_c4", -1.0),
        lambda: cheapest_dissipation(40.0, 1.5, 0.01, ["wendland_c4"]),
        lambda: cheapest_dissipation(0.0, 1e-3, 0.01, ["wendland_c4"]),
        lambda: spurious_damping("viscosity:brookshaw", "wendland_c4", 1.0, [10.0], [0.1]),
        lambda: spurious_damping("monaghan", "wendland_c4", -1.0, [10.0], [0.1]),
    ],
)
def test_bad_input_is_refused_in_one_line(call):
    with pytest.raises(SymsphError) as err:
        call()
    assert "\n" not in str(err.value)


def test_readme_dissipation_snippet_runs_as_pasted():
    text = stated_text()
    start = text.index("from symsph.analysis.sound_dissipation import")
    scope = {}
    exec(compile(text[start : text.index("```", start)], "README", "exec"), scope)
    assert scope["rows"][0].N is not None and scope["rows"][0].stable


def test_antuono_delta_sph_damps_sound_at_third_order_in_h_over_lambda():
    """Antuono et al.'s delta-SPH subtracts the renormalised density gradient: its two parts
    cancel at long waves (no viscosity: nu_eff = 0), leaving a hyper-diffusion k^4, so the
    decrement per period falls as K^-3 (Molteni & Colagrossi's: K^-1)."""
    s = spurious_damping("antuono-delta-sph", "wendland_c4", 0.1, [100.0, 1000.0], [0.02])
    slope = math.log10(s.decrement[0][1] / s.decrement[0][0])
    assert s.nu_eff == 0 and abs(slope + 3) < 0.01, s.decrement
    m = spurious_damping("delta-sph", "wendland_c4", 0.1, [100.0, 1000.0], [0.02])
    assert abs(math.log10(m.decrement[0][1] / m.decrement[0][0]) + 1) < 0.01
