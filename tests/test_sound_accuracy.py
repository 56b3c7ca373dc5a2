"""Accuracy of the float sound evaluators over the whole validated range, against 50-digit
roots of the exact lattice sums (the claim in the README's section "Sound waves")."""

import math

import mpmath
import numpy as np
import pytest

import symsph
import sympy as sp

from symsph import sound
from symsph.analysis.sound import CATALOGUE
from symsph.derivation.linearise import Omega, k as ksym

# the phase-speed and damping errors are formed without cancellation against the exact
# root (the e-form), so what remains is the rounding of the exact root itself, a few ulp
# of |Omega_0|, and of the lattice root, a few ulp of the blocks times the root's
# sensitivity S to them (about |Omega|, but near a double root): an absolute floor
# ABSOLUTE (|Omega_0| + S) /
# |Re Omega_0| for the phase error and the same over |Im Omega_0| for the damping error
# (the damping rate is small, so its floor is larger), plus a relative error from the
# blocks' own evaluators
ABSOLUTE = 1e-15
RELATIVE = 1e-12


def _exact50(w, Kv, near):
    """The continuum PDE's forward root at 50 digits (its own polynomial, mpmath roots), so
    that the rounding of the float exact root is part of what is tested."""
    k = 2 * mpmath.pi / mpmath.mpf(Kv)
    coeffs = sp.Poly(w.exact_polynomial.as_expr(), Omega).all_coeffs()
    with mpmath.workdps(50):
        values = [mpmath.mpc(sp.N(c.subs(ksym, sp.Float(k, 60)), 60)) for c in coeffs]
        while values and values[-1] == 0:  # the displacement mode Omega = 0
            values.pop()
        roots = mpmath.polyroots(values, maxsteps=200, extraprec=200)
        return min(roots, key=lambda r: abs(complex(r) - near))


def _sensitivity(w, Kv, ph, om):
    """How far an ulp in each lattice block (the blocks are accurate to rounding relative
    to themselves) can move the root ``om``: ``sum_i |dP/dY_i| |Y_i| / |P'(om)|``.  It is
    about ``|om|`` except where the relation's terms cancel to a near-double root (the
    Nyquist wave of the symmetric form with background pressure: ``Omega ~ 1e-8`` from a
    constant term ~5e-16 left by O(1) blocks); at an exact double root it is infinite and
    the point is not a test of the float path."""
    Karr, parr = np.array([Kv]), np.array([ph])
    Y, b = w._blocks_at(Karr, parr)
    om = complex(om)

    def P(coeffs, x):
        return sum(complex(c[0]) * x**n for n, c in enumerate(coeffs))

    a = w._coefficients(Karr, parr, (Y, b))[0]
    dP = sum(n * complex(c[0]) * om ** (n - 1) for n, c in enumerate(a) if n)
    size = 0.0
    for i in range(len(Y)):
        step = 1e-6 * np.abs(Y[i]) + 1e-300
        up = [y + step if j == i else y for j, y in enumerate(Y)], [x + step if j == i else x for j, x in enumerate(b)]
        down = (
            [y - step if j == i else y for j, y in enumerate(Y)],
            [x - step if j == i else x for j, x in enumerate(b)],
        )
        dY = (P(w._coefficients(Karr, parr, up)[0], om) - P(w._coefficients(Karr, parr, down)[0], om)) / (2 * step[0])
        size += abs(dY) * abs(Y[i][0])
    return size / abs(dP) if dP != 0 else math.inf


def _grid(ph):
    K = np.geomspace(2 * ph * 1.0001, 1e8, 12)
    return K


# every formulation with two kernels; the Gaussian (transcendental constants, and a
# regularised term without closed-form moments) and the quintic spline (three pieces) with
# the dissipative forms
CASES = [(name, kern) for name in CATALOGUE for kern in ("wendland_c4", "cubic_spline")] + [
    (name, kern)
    for name in ("continuity/difference/monaghan", "continuity/difference/brookshaw", "summation/symmetric/P_bg=1")
    for kern in ("gaussian", "quintic_spline")
]


@pytest.mark.slow
@pytest.mark.parametrize("name,kern", CASES, ids=lambda v: v)
def test_phase_and_damping_errors_to_the_stated_accuracy(name, kern):
    w = sound.wave(kernel=kern, **CATALOGUE[name])
    spacings = (1.0, 0.3, 0.05, 0.01, 1e-3)
    if CATALOGUE[name].get("delta_sph") == "antuono":
        # its renormalisation divides by sum_b (x_b - x_a) W'_ab V_b: no neighbour at phi = 1
        with pytest.raises(symsph.SymsphError, match="vanishes"):
            w.omega(2.5, 1.0)
        spacings = spacings[1:]
    # 0.05: N = 20, between the small-lattice tables and the series of a regularised term
    for ph in spacings:
        K = _grid(ph)
        exact = np.atleast_1d(w.exact(K))
        K = K[exact.real > 0]  # an overdamped exact wave has no phase speed
        exact = exact[exact.real > 0]
        phase = np.atleast_1d(w.phase_speed_error(K, np.full_like(K, ph)))
        damping = np.atleast_1d(w.damping_error(K, np.full_like(K, ph))) if w.dissipative else None
        for i, Kv in enumerate(K):
            om = w.omega(float(Kv), ph, precision=50)
            ex = _exact50(w, float(Kv), exact[i])
            if abs(complex(om)) < 1e-6 * abs(exact[i]):
                # a near-double root at the Nyquist wave (Omega ~ 1e-8 for the symmetric form
                # with background pressure): the blocks are near their own zeros there and
                # the root is right to about 1e-4 of itself (measured 7.5e-5), or to the
                # rounding floor of Omega_0 where it is rounding itself (inviscid Nyquist waves)
                err = abs(w.omega(float(Kv), ph) - complex(om))
                assert err <= max(1e-3 * abs(complex(om)), ABSOLUTE * abs(exact[i])), (ph, Kv, err)
                continue
            with mpmath.workdps(50):
                ref_p = float(mpmath.re(om) / mpmath.re(ex) - 1)
                # the exact root's rounding, and the lattice root's amplified by its condition
                floor = ABSOLUTE * (abs(exact[i]) + _sensitivity(w, float(Kv), ph, om))
                assert abs(phase[i] - ref_p) <= RELATIVE * abs(ref_p) + floor / abs(exact[i].real), (
                    ph,
                    Kv,
                    phase[i],
                    ref_p,
                )
                if damping is not None:
                    ref_d = float(mpmath.im(om) / mpmath.im(ex) - 1)
                    assert abs(damping[i] - ref_d) <= RELATIVE * abs(ref_d) + floor / abs(exact[i].imag), (
                        ph,
                        Kv,
                        damping[i],
                        ref_d,
                    )
