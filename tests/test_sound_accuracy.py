"""Accuracy of the float sound evaluators over the whole validated range, against 50-digit
roots of the exact lattice sums (the claim in the README's section "Sound waves")."""

import mpmath
import numpy as np
import pytest

from symsph import sound
from symsph.analysis.sound import CATALOGUE

# the phase-speed and damping errors are formed without cancellation against the exact
# root (the e-form), so what remains is the rounding of the exact root itself, a few ulp
# of |Omega_0|: an absolute floor ABSOLUTE |Omega_0| / |Re Omega_0| for the phase error and
# ABSOLUTE |Omega_0| / |Im Omega_0| for the damping error (the damping rate is small, so its
# floor is larger), plus a relative error from the blocks' own evaluators
ABSOLUTE = 1e-15
RELATIVE = 1e-12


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
            with mpmath.workdps(50):
                ref_p = float(mpmath.re(om) / mpmath.mpf(exact[i].real) - 1)
                floor = ABSOLUTE * abs(exact[i])
                assert abs(phase[i] - ref_p) <= RELATIVE * abs(ref_p) + floor / abs(exact[i].real), \
                    (ph, Kv, phase[i], ref_p)
                if damping is not None:
                    ref_d = float(mpmath.im(om) / mpmath.mpf(exact[i].imag) - 1)
                    assert abs(damping[i] - ref_d) <= RELATIVE * abs(ref_d) + floor / abs(exact[i].imag), \
                        (ph, Kv, damping[i], ref_d)
