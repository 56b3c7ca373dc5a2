"""Stress tests of the float evaluators over the whole valid domain (issue: numeric evaluators)."""

import zlib

import numpy as np
import pytest

import symsph
from symsph.core.errors import DomainError

KERNELS = list(symsph.KERNELS)  # every built-in kernel


def _domain_sample(rng, n):
    """phi log-uniform in [1e-4, 1] (half integer 1/phi), K log-uniform in [2 phi, 1e8]."""
    phi = np.exp(rng.uniform(np.log(1e-4), 0, n))
    integer = rng.random(n) < 0.5
    phi = np.where(integer, 1.0 / np.maximum(1, np.round(1 / phi)), phi)
    K = np.exp(rng.uniform(np.log(2 * phi), np.log(1e8)))
    return K, phi


@pytest.mark.slow
@pytest.mark.parametrize("scheme", symsph.SCHEMES)
@pytest.mark.parametrize("kern", KERNELS)
def test_finite_everywhere(scheme, kern):
    """No NaN or inf over the domain, its edges and 20 000 random points."""
    d = symsph.dispersion(scheme, kern)
    rng = np.random.default_rng(zlib.crc32(f"{scheme}{kern}".encode()))
    K, phi = _domain_sample(rng, 20000)
    edges_phi = np.array([1.0, 1.0, 1e-4, 1e-4, 0.5, 1 / 3, 1 / 7.5, 0.01])
    edges_K = np.array([2.0, 1e8, 2e-4, 1e8, 1.0, 2 / 3, 2 / 7.5, 0.02])  # K = 2 phi exactly included
    K = np.concatenate([K, edges_K])
    phi = np.concatenate([phi, edges_phi])
    M = d.multiplier(K, phi)
    B = d.error(K, phi)
    assert np.all(np.isfinite(M)) and np.all(np.isfinite(B))


@pytest.mark.slow
@pytest.mark.parametrize("scheme", symsph.SCHEMES)
def test_random_agreement_with_mpmath(scheme):
    """Float evaluators against 40-digit lattice sums at random points, phi >= 2e-3 (reference cost)."""
    rng = np.random.default_rng(zlib.crc32(scheme.encode()))
    for kern in KERNELS:
        d = symsph.dispersion(scheme, kern)
        phi = np.exp(rng.uniform(np.log(2e-3), 0, 10))
        phi = np.where(rng.random(10) < 0.5, 1.0 / np.round(1 / phi), phi)
        K = np.exp(rng.uniform(np.log(2 * phi), np.log(1e8)))
        M, B = d.multiplier(K, phi), d.error(K, phi)
        for Kv, ph, m, b in zip(K, phi, M, B):
            ref = float(d.multiplier(Kv, ph, precision=40))
            refB = float(d.error(Kv, ph, precision=40))
            amp = (Kv / (2 * np.pi)) ** 2 * ph if scheme == "direct" else 0.0
            assert abs(m - ref) <= 1e-12 * abs(ref) + 1e-15 + 1e-14 * amp, (kern, Kv, ph, m, ref)
            assert abs(b - refB) <= 1e-9 * abs(refB) + 1e-15 + 1e-14 * amp, (kern, Kv, ph, b, refB)


def test_scalar_and_array_agree_exactly():
    d = symsph.dispersion("brookshaw", "wendland_c4")
    K = np.array([0.0021, 3.0, 47.0, 1e5, 1e8])
    phi = np.array([1e-3, 0.05, 1 / 7, 0.3, 1e-4])
    M = d.multiplier(K, phi)
    B = d.error(K, phi)
    for i in range(K.size):
        assert d.multiplier(float(K[i]), float(phi[i])) == M[i]
        assert d.error(K[i], phi[i]) == B[i]
    assert d.multiplier(K.tolist(), phi.tolist()).tolist() == M.tolist()


def test_extreme_K_keeps_B():
    """At K = 1e8, B ~ 1e-16..1e-15: still to 1e-9 relative (naive M - 1 is pure rounding)."""
    for scheme in ("difference", "nested", "brookshaw"):
        d = symsph.dispersion(scheme, "wendland_c4")
        for ph in (1e-2, 1.0 / 3000):
            ref = float(d.error(1e8, ph, precision=60))
            assert d.error(1e8, ph) == pytest.approx(ref, rel=1e-9)


def test_invalid_inputs_policy():
    d = symsph.dispersion("difference", "wendland_c2")
    bad = [(np.array([1.0, 2.0]), np.array([0.1, 0.0])), ([10.0, np.nan], [0.1, 0.1]), (1e-3, 0.1), (10.0, 1.0001)]
    for K, phi in bad:
        with pytest.raises(DomainError):
            d.multiplier(K, phi)
        with pytest.raises(DomainError):
            d.error(K, phi)


@pytest.mark.slow
def test_ten_million_points_in_one_call():
    """1e7 points in one call: finite, and the peak extra memory stays within a bound."""
    import tracemalloc

    d = symsph.dispersion("difference", "wendland_c4")
    n = 10_000_000
    rng = np.random.default_rng(7)
    phi = 1.0 / rng.integers(1, 2000, n)
    K = np.exp(rng.uniform(np.log(2 * phi), np.log(1e6)))
    d.multiplier(K[:10], phi[:10])
    tracemalloc.start()
    M = d.multiplier(K, phi)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert np.all(np.isfinite(M))
    # inputs are 160 MB; the evaluator's temporaries must stay within ~25 arrays of 80 MB
    assert peak < 25 * 8 * n, peak / 1e6
