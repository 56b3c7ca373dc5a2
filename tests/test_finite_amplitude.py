"""The finite-amplitude viscous sound wave: the particle code against a spectral solution of the
nonlinear continuum equations, and against the linear theory's prediction of its error."""

import math

import numpy as np
import pytest
import sympy as sp

from symsph import sound
from symsph.core.errors import SymsphError
from symsph.derivation.linearise import Omega, k as ksym
from symsph.simulate.finite_amplitude import finite_amplitude_wave, spectral_reference

FORM = dict(density="continuity", pressure="difference", viscosity="brookshaw", nu=0.05)


def _standing(s, t):
    """``v(t)/A`` of a standing wave released from rest density with ``v = A sin(kx)``: the
    ``vv`` entry of ``exp(B t)`` for the 2x2 (v, rho) system with eigenvalues ``s1, s2``
    (``B_rho_rho = 0``, so ``B_vv = s1 + s2``)."""
    s1, s2 = s
    return (s1 * np.exp(s1 * t) - s2 * np.exp(s2 * t)) / (s1 - s2)


def linear_error(K, phi, T):
    """The linear theory's error of the SPH velocity at ``T``: the lattice roots (derived)
    against the continuum PDE's, both through :func:`_standing`."""
    w = sound.wave(kernel="wendland_c4", **FORM)
    kk = 2 * math.pi / K
    sph = w.modes(K, phi)
    sph = sph[np.argsort(-np.abs(sph))][:2]  # drop the displacement mode Omega = 0
    coeffs = sp.Poly(w.exact_polynomial.as_expr(), Omega).all_coeffs()
    exact = np.roots([complex(sp.N(c.subs(ksym, kk))) for c in coeffs])
    exact = exact[np.argsort(-np.abs(exact))][:2]
    return float(abs(_standing(-1j * kk * sph, T) - _standing(-1j * kk * exact, T)))


@pytest.mark.parametrize("n", [32, 15, 45])
def test_spectral_reference_is_accurate_and_conserves_mass(n):
    """Odd particle counts included (an odd transform grid would be shortened by one)."""
    L, A, nu = 8.0, 1e-2, 0.05
    v, rho, err = spectral_reference(L, n, A, 2 * math.pi / L, nu, 10.0)
    assert err < 1e-8  # against errors of 1e-3 and more in the SPH runs
    # mass per unit m is 1/rho integrated: the Lagrangian volume L is conserved
    assert abs(np.mean(1 / rho) - 1) < 1e-12


@pytest.mark.slow
def test_practical_order_in_K_and_agreement_with_the_linear_theory():
    """At fixed phi = 1/8 a standing wave of amplitude 1e-3, after 1.25 periods (where the
    phase error counts at first order), differs from the nonlinear continuum solution by the
    linear theory's prediction to 1e-3 relative, and that error falls as K^-2: the derived
    order of the phase-speed error in 1/K."""
    w = sound.wave(kernel="wendland_c4", **FORM)
    assert w.orders.order_K_phase == 2
    errors = []
    for K in (8.0, 16.0, 32.0):
        r = finite_amplitude_wave("wendland_c4", K=K, phi=0.125, amplitude=1e-3, periods=1.25)
        assert r.reference_error < 1e-8
        predicted = linear_error(K, 0.125, r.T)
        # the nonlinear terms move the error by about A^2 x 60 of itself (measured: 6e-5 at
        # K = 32; test_the_nonlinear_part_... shows the A^2 growth): 1e-3 leaves a margin of 15
        assert abs(r.error / predicted - 1) < 1e-3, (K, r.error, predicted)
        errors.append(r.error)
    slopes = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert abs(slopes[-1] - 2) < 0.1, slopes


@pytest.mark.slow
def test_the_nonlinear_part_of_the_error_grows_with_the_amplitude():
    small = finite_amplitude_wave("wendland_c4", K=16.0, phi=0.125, amplitude=1e-3, periods=1.25)
    large = finite_amplitude_wave("wendland_c4", K=16.0, phi=0.125, amplitude=1e-2, periods=1.25)
    predicted = linear_error(16.0, 0.125, small.T)
    d_small, d_large = abs(small.error / predicted - 1), abs(large.error / predicted - 1)
    # the nonlinear terms' share of the error grows with A: measured, about as A^2 (x110 for
    # x10 in A); asserted: faster than linearly, and still below 1 % at A = 1e-2
    assert d_large / d_small > 10 and d_large < 1e-2


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(amplitude=0.5),
        dict(periods=-1.0),
        dict(density="summation"),
        dict(K=8.0, phi=0.3),
        dict(K=1.0, phi=0.25),
        dict(viscosity=None),
        dict(viscosity="monaghan"),
    ],
)
def test_bad_input_is_refused_in_one_line(kwargs):
    args = dict(kernel="wendland_c4", K=8.0, phi=0.125)
    args.update(kwargs)
    with pytest.raises(SymsphError) as err:
        finite_amplitude_wave(**args)
    assert "\n" not in str(err.value)
