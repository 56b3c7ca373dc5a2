"""Direct particle simulation against the derived dispersion relations (issue: simulation)."""

import math

import numpy as np
import pytest

import symsph
from symsph import simulate
from symsph.studies.cli import simulate_main
from symsph.core.errors import DomainError, SymsphError, UnknownNameError


def test_neighbour_search_matches_brute_force():
    rng = np.random.default_rng(3)
    for n, box, h in ((50, 1.0, 0.13), (7, 1.0, 0.9), (3, 1.0, 1.7)):  # incl. box < 2h
        x = rng.uniform(0, box, n)
        nb = simulate.neighbours(x, box, h)
        pairs = sorted(zip(nb.a.tolist(), np.round(nb.xab, 12).tolist()))
        brute = []
        for a in range(n):
            for b in range(n):
                for s in range(-3, 4):
                    d = x[a] - (x[b] + s * box)
                    if abs(d) < h:
                        brute.append((a, round(d, 12)))
        assert pairs == sorted(brute)


CONFIGS = [
    ("direct", "wendland_c2", 10.0, 0.1),
    ("direct", "wendland_c4", 7.0, 0.25),
    ("direct", "cubic_spline", 3.0, 1 / 3),
    ("direct", "wendland_c2_ho4", 2.0, 1.0),
    ("difference", "wendland_c2", 10.0, 0.1),
    ("difference", "wendland_c6", 0.5, 0.2),
    ("difference", "quintic_spline", 25.0, 0.4),
    ("difference", "gaussian", 4.8, 0.16),
    ("nested", "cubic_spline", 3.0, 0.3),
    ("nested", "wendland_c4", 40.0, 0.0625),
    ("nested", "wendland_c4_ho4", 2.25, 0.75),
    ("nested", "quartic_spline", 6.0, 0.15),
    ("brookshaw", "quintic_spline", 20.0, 1 / 7.5),
    ("brookshaw", "gaussian", 50.0, 0.05),
    ("brookshaw", "wendland_c2", 0.9, 0.45),
    ("brookshaw", "cubic_spline_ho4", 12.0, 0.12),
]


@pytest.mark.parametrize("scheme, kern, K, phi", CONFIGS)
def test_mode_multiplier_matches_adr(scheme, kern, K, phi):
    r = simulate.mode_multiplier(scheme, kern, K, phi)
    assert r.K_realised == pytest.approx(K, rel=1e-12)
    predicted = float(symsph.dispersion(scheme, kern).multiplier(r.K_realised, phi, precision=30))
    # the run is exact up to rounding: r.accuracy bounds the rounding of the operator's
    # weights and sums (its eigenvalue moves by at most that) and the state's; achieved
    # errors are 1e-16 .. 4e-14, the bounds 1e-14 .. 2e-9
    assert r.accuracy <= simulate.REQUIRED_ACCURACY
    assert abs(r.M_sim - predicted) <= r.accuracy * abs(predicted), (r.M_sim, predicted, r.accuracy)


@pytest.mark.parametrize("method", ["euler", "rk2", "rk4"])
def test_every_integrator_measures_the_same_operator(method):
    r = simulate.mode_multiplier("difference", "wendland_c4", 5.0, 0.2, method=method)
    predicted = float(symsph.dispersion("difference", "wendland_c4").multiplier(5.0, 0.2, precision=30))
    assert r.M_sim == pytest.approx(predicted, rel=r.accuracy)  # the rounding bound, see above
    # the uncorrected rate carries the integrator's error and is visibly different
    assert abs(r.M_sim_raw - predicted) > 1e-10 * predicted


def test_tensile_unstable_mode_grows_at_the_predicted_rate():
    # the Nyquist wave is the fastest-growing mode here (largest -M k^2), so the seeded
    # mode dominates the rounding noise in all others
    scheme, kern, K, phi = "difference", "wendland_c2_ho4", 1.0, 0.5
    M = float(symsph.dispersion(scheme, kern).multiplier(K, phi, precision=30))
    assert M < 0
    run = simulate.growth_run(scheme, kern, phi, K=K, t_end=3.0 / (abs(M) * (2 * math.pi / K) ** 2))
    predicted_rate = -M * (2 * math.pi / K) ** 2
    assert run.amplitudes[-1] > 10 * run.amplitudes[0]
    assert run.rate == pytest.approx(predicted_rate, rel=1e-3)
    r = simulate.mode_multiplier(scheme, kern, K, phi)
    assert r.M_sim == pytest.approx(M, rel=r.accuracy)
    # a slower unstable long wave (K = 50) is still measured exactly by the projection
    M50 = float(symsph.dispersion(scheme, kern).multiplier(50.0, phi, precision=30))
    assert M50 < 0
    r50 = simulate.mode_multiplier(scheme, kern, 50.0, phi)
    assert r50.M_sim == pytest.approx(M50, rel=r50.accuracy)


def test_noise_grows_only_where_the_adr_is_negative():
    stable = simulate.growth_run("difference", "wendland_c4", 0.25, t_end=20.0)
    assert stable.amplitudes[-1] <= stable.amplitudes[0]
    unstable = simulate.growth_run("difference", "wendland_c2_ho4", 0.5, t_end=200.0)
    assert unstable.amplitudes[-1] > 1e3 * unstable.amplitudes[0]


def test_cole_hopf_solves_burgers():
    nu, t = 0.1, 0.07
    x = np.linspace(0, 1, 401)
    u0 = simulate.cole_hopf(x, 0.0, U=0.5, nu=nu)
    assert np.max(np.abs(u0 - 0.5 * np.sin(2 * np.pi * x))) < 1e-13
    e, dx = 1e-4, 1e-4
    u = simulate.cole_hopf(x, t, U=0.5, nu=nu)
    ut = (simulate.cole_hopf(x, t + e, U=0.5, nu=nu) - simulate.cole_hopf(x, t - e, U=0.5, nu=nu)) / (2 * e)
    up, um = simulate.cole_hopf(x + dx, t, U=0.5, nu=nu), simulate.cole_hopf(x - dx, t, U=0.5, nu=nu)
    residual = ut + u * (up - um) / (2 * dx) - nu * (up - 2 * u + um) / dx**2
    assert np.max(np.abs(residual)) < 1e-5


BURGERS = dict(U=0.5, nu=0.1, t_end=0.1)


@pytest.mark.slow
def test_burgers_order_in_K_classical_kernel():
    study = simulate.order_in_K("difference", "wendland_c4", phi=1 / 16, Ks=[8, 16, 32], **BURGERS)
    derived = symsph.orders("difference", "wendland_c4").order_K
    assert abs(study["order"] - derived) < 0.1, study


@pytest.mark.slow
def test_burgers_order_in_K_ho4_kernel():
    study = simulate.order_in_K("nested", "wendland_c4_ho4", phi=1 / 32, Ks=[4, 8, 16], **BURGERS)
    derived = symsph.orders("nested", "wendland_c4_ho4").order_K
    assert derived == 4
    assert abs(study["local_orders"][-1] - derived) < 0.15, study


@pytest.mark.slow
def test_burgers_order_in_phi():
    study = simulate.order_in_phi("difference", "wendland_c4", K=16, n_particles=[64, 128, 256, 512], **BURGERS)
    derived = symsph.orders("difference", "wendland_c4").order_phi
    assert abs(study["local_orders"][-1] - derived) < 0.2, study


def test_bad_arguments():
    with pytest.raises(DomainError):
        simulate.mode_multiplier("difference", "wendland_c2", 0.1, 0.1)  # K < 2 phi
    with pytest.raises(DomainError):
        simulate.mode_multiplier("difference", "wendland_c2", 10.0, 1.5)  # phi > 1
    with pytest.raises(DomainError):
        simulate.mode_multiplier("difference", "wendland_c2", 10.0, 0.0)
    with pytest.raises(DomainError):  # K/phi = pi: no small periodic lattice realises it
        simulate.mode_multiplier("difference", "wendland_c2", math.pi * 0.1, 0.1, max_particles=1000)
    with pytest.raises(UnknownNameError):
        simulate.mode_multiplier("laplace", "wendland_c2", 10.0, 0.1)
    with pytest.raises(UnknownNameError):
        simulate.mode_multiplier("difference", "wendland_c9", 10.0, 0.1)
    with pytest.raises(SymsphError):
        simulate.burgers("difference", "wendland_c2", K=100, n_particles=10)  # phi = 10
    with pytest.raises(SymsphError):
        simulate.order_in_phi("difference", "wendland_c2", K=8, n_particles=[64, 100])


def test_simulate_cli(capsys):
    assert simulate_main(["--scheme", "nested", "--kernel", "wendland_c2", "--K", "5", "--phi", "0.25", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "M measured" in out and "relative difference" in out
    assert simulate_main(["--scheme", "nested", "--kernel", "wendland_c2", "--K", "0.2", "--phi", "0.25"]) == 2
    assert "below the resolvable limit" in capsys.readouterr().err
    assert simulate_main(["--scheme", "nope", "--kernel", "wendland_c2", "--K", "5", "--phi", "0.25"]) == 2
