"""Short-wave stability, the continuum condition and the explicit time step (issue: stability)."""

import math

import mpmath
import numpy as np
import pytest
import sympy as sp

import symsph
from symsph import simulate, stability
from symsph.core.errors import DomainError, UnknownNameError
from symsph.core.integrators import REAL_AXIS_LIMIT
from symsph.core.validate import K_MAX
from symsph.core.symbols import q


@pytest.fixture(scope="module")
def biweight():
    """(1 - q^2)^2: smooth, positive, monotone -- but its Fourier transform changes sign."""
    return symsph.Kernel("biweight", (1 - q**2) ** 2, normalise=True)


def test_nested_is_nonnegative_by_structure():
    assert stability.nonnegative_by_structure("nested")
    for name in ("direct", "difference", "brookshaw"):
        assert not stability.nonnegative_by_structure(name)
    # and numerically, for kernels where the other schemes go negative
    for kern in ("wendland_c4_ho4", "quartic_spline", "gaussian"):
        m = stability.stability_margin("nested", kern, [1.0, 0.5, 0.3, 0.1, 0.0137])
        assert np.all(m.M_min >= -1e-15)


@pytest.mark.parametrize(
    "scheme, kern, phi",
    [
        ("difference", "quartic_spline", 0.1),
        ("difference", "wendland_c2_ho4", 0.1),
        ("brookshaw", "wendland_c4_ho4", 0.5),
        ("direct", "gaussian", 0.12),
        ("difference", "wendland_c4", 0.37),
    ],
)
def test_margin_is_the_minimum_over_a_dense_scan(scheme, kern, phi):
    d = symsph.dispersion(scheme, kern)
    m = stability.stability_margin(scheme, kern, phi)
    theta = np.linspace(1e-4, math.pi, 200_001)
    K = np.concatenate([2 * math.pi * phi / theta, np.geomspace(1e3, 1e8, 2000)])
    dense = d.multiplier(K, np.full_like(K, phi)).min()
    assert m.M_min <= dense + 1e-13
    assert m.M_min >= dense - 1e-6 * abs(dense) - 1e-13  # found, not just bounded
    assert m.certified
    # K_at_min = inf: the infimum is the long-wave limit, reached within rounding at K_MAX
    K_at = m.K_at_min if math.isfinite(m.K_at_min) else K_MAX
    assert d.multiplier(K_at, phi) == pytest.approx(m.M_min, rel=1e-9, abs=1e-15)


def test_margin_is_vectorised_and_checks_phi():
    phis = np.array([[0.5, 0.25], [0.1, 1.0]])
    m = stability.stability_margin("difference", "wendland_c2", phis)
    assert m.M_min.shape == phis.shape and m.K_at_min.shape == phis.shape
    assert m.M_min[0, 1] == stability.stability_margin("difference", "wendland_c2", 0.25).M_min
    for bad in (0.0, -0.1, 1.5, float("nan")):
        with pytest.raises(DomainError):
            stability.stability_margin("difference", "wendland_c2", bad)
    with pytest.raises(UnknownNameError):
        stability.dt_coefficient("difference", "wendland_c2", 0.25, "rk3")


def _fourier(w, kappa):
    return 2 * mpmath.quad(lambda x: w(x) * mpmath.cos(kappa * x), [0, 0.5, 1])


@pytest.mark.parametrize("kern", ["wendland_c4", "quartic_spline", "wendland_c2_ho4"])
def test_continuum_limits_are_the_stated_transforms(kern):
    """M_0 from the derivation equals the transform named by continuum_condition."""
    kobj = symsph.kernel(kern)
    w = sp.lambdify(q, kobj.expression, "mpmath")
    dw = sp.lambdify(q, kobj.derivative_expression(1), "mpmath")
    pieces = [0] + [float(b) for b in kobj.breakpoints[1:]]
    for kappa in (0.7, 3.0, 11.0):
        K = 2 * math.pi / kappa
        with mpmath.workdps(30):
            ft = 2 * mpmath.quad(lambda x: w(x) * mpmath.cos(kappa * x), pieces)
            brook = 4 / kappa**2 * mpmath.quad(lambda x: (1 - mpmath.cos(kappa * x)) * (-dw(x) / x), pieces)
        M0 = {s: 1 + float(np.ravel(symsph.dispersion(s, kern).continuum_error(K))[0]) for s in symsph.SCHEMES}
        assert M0["difference"] == pytest.approx(float(ft), rel=1e-10, abs=1e-14)
        assert M0["direct"] == pytest.approx(float(ft), rel=1e-10, abs=1e-14)  # edge terms vanish here
        assert M0["nested"] == pytest.approx(float(ft) ** 2, rel=1e-10, abs=1e-14)
        assert M0["brookshaw"] == pytest.approx(float(brook), rel=1e-10, abs=1e-14)


def test_a_kernel_built_to_fail_the_continuum_condition(biweight):
    low, K_low = stability.continuum_margin("difference", biweight)
    assert low < 0
    # its Fourier transform is negative there (independent quadrature)
    w = sp.lambdify(q, biweight.expression, "mpmath")
    assert _fourier(w, 2 * math.pi / K_low) < 0
    verdict = stability._analyse(symsph.scheme("difference"), biweight, 0.25)
    assert not verdict.stable and not verdict.continuum_stable
    assert verdict.failing_phi_intervals[0][0] == 0.0
    # Brookshaw only needs -w'/q >= 0, which a monotone kernel has
    assert stability.continuum_margin("brookshaw", biweight)[0] > 0


@pytest.mark.slow
def test_verdicts_for_classical_and_high_order_kernels():
    def verdict(s, k):
        return stability.analyse_stability(s, k)

    assert verdict("difference", "wendland_c2").stable
    assert verdict("brookshaw", "wendland_c4").stable
    for kern in ("wendland_c2", "wendland_c4_ho4", "cubic_spline_ho4"):
        assert verdict("nested", kern).stable
    for s in ("difference", "brookshaw"):
        v = verdict(s, "wendland_c4_ho4")
        assert not v.stable
        assert any(a <= 0.5 <= b for a, b in v.failing_phi_intervals)
        assert v.continuum_stable  # a lattice effect: coarse resolutions only


def test_dt_coefficient_is_consistent_with_the_spectrum():
    for method, beta in REAL_AXIS_LIMIT.items():
        c = stability.dt_coefficient("difference", "wendland_c2", 0.25, method)
        rho = stability.max_eigen_coefficient("difference", "wendland_c2", 0.25)
        assert c == pytest.approx(beta / rho, rel=1e-12)
    # the max of (kh)^2 M over a dense scan does not exceed the certified maximum
    d = symsph.dispersion("difference", "wendland_c2")
    theta = np.linspace(1e-3, math.pi, 100_001)
    K = 2 * math.pi * 0.25 / theta
    dense = np.max((2 * math.pi / K) ** 2 * d.multiplier(K, np.full_like(K, 0.25)))
    assert dense <= rho * (1 + 1e-9) and dense >= rho * (1 - 1e-6)


@pytest.mark.parametrize("method", ["euler", "rk2", "rk4"])
@pytest.mark.parametrize(
    "scheme, kern", [("difference", "wendland_c2"), ("nested", "wendland_c4"), ("brookshaw", "cubic_spline")]
)
def test_time_step_limit_in_simulation(scheme, kern, method):
    """Noise stays bounded at 0.95 dt_max and grows at 1.05 dt_max (h = 1, A = 1)."""
    phi = 0.25
    dt_max = stability.dt_coefficient(scheme, kern, phi, method)
    below = simulate.growth_run(scheme, kern, phi, n_particles=400, dt=0.95 * dt_max, t_end=600 * dt_max, method=method)
    above = simulate.growth_run(scheme, kern, phi, n_particles=400, dt=1.05 * dt_max, t_end=600 * dt_max, method=method)
    assert below.amplitudes.max() <= below.amplitudes[0] * (1 + 1e-9)
    assert above.amplitudes[-1] > 1e3 * above.amplitudes[0]


def test_verdicts_confirmed_by_particle_simulation():
    """An unstable verdict grows in a particle run at the fastest ADR rate; a stable one does not."""
    scheme, kern, phi = "brookshaw", "wendland_c4_ho4", 0.5
    assert stability.stability_margin(scheme, kern, phi).M_min < 0
    d = symsph.dispersion(scheme, kern)
    n = 400
    theta = 2 * math.pi * np.arange(1, n // 2 + 1) / n  # the modes of the periodic box
    K = 2 * math.pi * phi / theta
    fastest = np.max(-((theta / phi) ** 2) * d.multiplier(K, np.full_like(K, phi)))
    run = simulate.growth_run(scheme, kern, phi, n_particles=n, t_end=40.0 / fastest)
    assert run.amplitudes[-1] > 1e8 * run.amplitudes[0]
    assert run.rate == pytest.approx(fastest, rel=2e-2)
    assert stability.stability_margin(scheme, "wendland_c4", phi).M_min >= 0
    calm = simulate.growth_run(scheme, "wendland_c4", phi, n_particles=n, t_end=40.0 / fastest)
    assert calm.amplitudes[-1] <= calm.amplitudes[0]


@pytest.mark.slow
def test_every_builtin_pair_is_decided_at_every_scanned_spacing(capsys):
    """All 44 built-in pairs: no spacing of the scan is left undecided by rounding, and a
    sample of the per-N verdicts is confirmed by the float evaluator (a separate code path:
    lattice sums in C, not the cosine polynomial): an unstable N has a wave with
    ``M < -TOLERANCE`` where the scan says, a stable N has none on a dense grid of waves."""
    from symsph.studies.cli import derive_orders_main

    assert derive_orders_main(["--json", "--quiet", "--jobs", "2"]) == 0
    import json

    records = json.loads(capsys.readouterr().out)
    assert len(records) == len(symsph.SCHEMES) * len(symsph.KERNELS)
    theta = np.linspace(1e-3, math.pi, 20_001)
    for r in records:
        assert r["undecided_N"] == [] and r["phi_certified"] == r["phi_scanned"], (r["scheme"], r["kernel"])
        d = symsph.dispersion(r["scheme"], r["kernel"])
        unstable = r["unstable_N"]
        stable = [N for N in range(1, r["N_scanned"] + 1) if N not in set(unstable)]
        for N in unstable[:: max(1, len(unstable) // 3)][:4]:
            v = stability.verdict_at(r["scheme"], r["kernel"], 1.0 / N)
            K_at = v.K_at_min if math.isfinite(v.K_at_min) else K_MAX
            assert d.multiplier(K_at, 1.0 / N) < -stability.TOLERANCE, (r["scheme"], r["kernel"], N)
        for N in stable[:: max(1, len(stable) // 3)][:4]:
            K = 2 * math.pi / (N * theta)
            dense = d.multiplier(K, np.full_like(K, 1.0 / N)).min()
            # the evaluator's own error is absolute, about 1e-16 (README, Accuracy)
            assert dense >= -stability.TOLERANCE - 1e-15, (r["scheme"], r["kernel"], N)
            assert r["M_min_by_N"][N - 1] <= dense + 1e-13
