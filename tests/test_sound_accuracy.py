"""Accuracy of the float sound evaluators over the whole validated range, against 50-digit
roots of the exact lattice sums (the claim in the README's section "Sound waves")."""

import mpmath
import numpy as np
import pytest
import sympy as sp

from symsph import sound
from symsph.analysis.sound import CATALOGUE
from symsph.derivation.linearise import Omega, k as ksym

# the phase-speed and damping errors are formed without cancellation against the exact
# root (the e-form), so what remains is the rounding of the exact root itself, a few ulp
# of |Omega_0|: an absolute floor ABSOLUTE |Omega_0| / |Re Omega_0| for the phase error and
# ABSOLUTE |Omega_0| / |Im Omega_0| for the damping error (the damping rate is small, so its
# floor is larger), plus a relative error from the blocks' own evaluators
ABSOLUTE = 1e-15
RELATIVE = 1e-12


def _exact50(w, Kv, near):
    """The continuum PDE's forward root at 50 digits (its own polynomial, mpmath roots), so
    that the rounding of the float exact root is part of what is tested."""
    k = 2 * mpmath.pi / mpmath.mpf(Kv)
    coeffs = sp.Poly(w.exact_polynomial.as_expr(), Omega).all_coeffs()
    with mpmath.workdps(50):
        values = [mpmath.mpc(sp.N(c.subs(ksym, sp.Float(k, 60)), 60)) for c in coeffs]
        while values and values[-1] == 0:          # the displacement mode Omega = 0
            values.pop()
        roots = mpmath.polyroots(values, maxsteps=200, extraprec=200)
        return min(roots, key=lambda r: abs(complex(r) - near))


def _grid(ph):
    K = np.geomspace(2 * ph * 1.0001, 1e8, 12)
    return K


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CATALOGUE))
@pytest.mark.parametrize("kern", ["wendland_c4", "cubic_spline"])
def test_phase_and_damping_errors_to_the_stated_accuracy(name, kern):
    w = sound.wave(kern, **CATALOGUE[name])
    for ph in (1.0, 0.3, 0.01, 1e-3):
        K = _grid(ph)
        exact = np.atleast_1d(w.exact(K))
        K = K[exact.real > 0]                  # an overdamped exact wave has no phase speed
        exact = exact[exact.real > 0]
        phase = np.atleast_1d(w.phase_speed_error(K, np.full_like(K, ph)))
        damping = np.atleast_1d(w.damping_error(K, np.full_like(K, ph))) if w.dissipative else None
        for i, Kv in enumerate(K):
            om = w.omega(float(Kv), ph, precision=50)
            ex = _exact50(w, float(Kv), exact[i])
            with mpmath.workdps(50):
                ref_p = float(mpmath.re(om) / mpmath.re(ex) - 1)
                floor = ABSOLUTE * abs(exact[i])
                assert abs(phase[i] - ref_p) <= RELATIVE * abs(ref_p) + floor / abs(exact[i].real), \
                    (ph, Kv, phase[i], ref_p)
                if damping is not None:
                    ref_d = float(mpmath.im(om) / mpmath.im(ex) - 1)
                    assert abs(damping[i] - ref_d) <= RELATIVE * abs(ref_d) + floor / abs(exact[i].imag), \
                        (ph, Kv, damping[i], ref_d)
