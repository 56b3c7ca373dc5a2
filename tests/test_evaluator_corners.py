"""The float evaluators in the corners, for every built-in kernel and scheme (correctness issue).

``B = M - 1`` is the sum of a continuum part ``B_0 = M_0(K) - 1`` and a lattice part
``B - B_0``.  The claim tested here is that the float ``B`` is right to ``1e-9`` of
``|B_0| + |B - B_0|``: relative to ``B`` itself unless the two parts cancel (a sign change of
``B``), with no absolute floor.  The sample therefore includes the points where each part is
itself tiny: ``K`` up to ``1e8`` on integer lattices of the ``_ho4`` kernels (``|B|`` down to
``1e-33``), lattices whose knots sit on or near lattice and half-lattice points, and spacings
close to those.
"""

import zlib

import mpmath
import numpy as np
import pytest

import symsph
from symsph.core.geometry import lattices

# The tolerance.  Long waves: each power of omega of the moment series is summed exactly over
# the breakpoints (integer lattices) or in double-double from exact reference sums, then rounded
# once, so the error there is a few ulps of the parts (measured <= 1e-13).  The largest errors
# measured anywhere are ~6e-12 of the parts, at moderate K: the continuum part just above
# kappa = 4 where its Taylor series hands over to integration by parts (4e-12 for
# wendland_c4_ho4), the exact small-lattice series (brookshaw x wendland_c4_ho4 at K = 3.8 on
# N = 15), and the Gaussians' non-polynomial pieces (1e-12); 2e-11 is that with a factor of 3.
REL = 2e-11


def _sample(scheme, kern):
    rng = np.random.default_rng(zlib.crc32(f"corners/{scheme}/{kern}".encode()))
    n = 24
    phi = np.exp(rng.uniform(np.log(2e-3), 0, n))
    phi = np.where(rng.random(n) < 0.5, 1.0 / np.round(1 / phi), phi)
    K = np.exp(rng.uniform(np.log(2 * phi), np.log(1e8)))
    # very long waves on integer lattices (the knots of every built-in kernel are on the
    # lattice when 60 | N) and on spacings within 1e-3 and 1e-7 of them and of half-lattices
    special = [
        1 / 60,
        1 / 120,
        1 / 15,
        1 / 20,
        1 / 300,
        1 / (15 * (1 + 1e-3)),
        1 / (60 * (1 - 1e-7)),
        2 / (15 * (1 + 1e-4)),
        2 / 75.0,
        1 / 7.5,
        1 / 3 * (1 + 1e-6),
        0.0363523608923544,
        # a single neighbour near the support's end, |M| ~ 1e-4 (w'(q)/q ~ (1 - q)^4 there)
        0.9614627949151157,
        0.9605159165426036,
    ]
    for ph in special:
        for Kv in (1e4, 1e6, 1e8):
            phi = np.append(phi, ph)
            K = np.append(K, Kv)
    # either side of kappa = 4 (K = pi/2), where the continuum part's Taylor series hands over to
    # integration by parts: the largest errors of B_0 (4e-12 of it for wendland_c4_ho4)
    for ph in (0.0123, 0.1):
        for Kv in (np.pi / 2 * (1 - 1e-6), np.pi / 2, np.pi / 2 * (1 + 1e-6)):
            phi = np.append(phi, ph)
            K = np.append(K, Kv)
    return K, phi


@pytest.mark.slow
@pytest.mark.parametrize("scheme", symsph.SCHEMES)
@pytest.mark.parametrize("kern", symsph.KERNELS)
def test_error_relative_to_its_parts(scheme, kern):
    d = symsph.dispersion(scheme, kern)
    K, phi = _sample(scheme, kern)
    B = d.error(K, phi)
    M = d.multiplier(K, phi)
    B0 = d.continuum_error(K)  # exact kappa series (relative 1e-15): a scale, not the claim
    _, on_int, _ = lattices(phi)
    smallest = np.inf
    for Kv, ph, b, m, b0, integer in zip(K, phi, B, M, B0, on_int):
        ref = d.error(Kv, ph, precision=40)
        ref_M = d.multiplier(Kv, ph, precision=40)
        scale = abs(b0) + abs(float(ref - mpmath.mpf(b0)))
        # direct with non-integer 1/phi: O(1) lattice terms are multiplied by (K/2 pi)^2 before
        # they cancel (ill-conditioned in the input; README), so rounding is amplified by it
        amp = 1e-14 * (Kv / (2 * np.pi)) ** 2 * ph if scheme == "direct" and not integer else 0.0
        assert abs(mpmath.mpf(b) - ref) <= REL * scale + amp, (Kv, ph, b, float(ref), b0)
        # M to 1e-12 of itself where |M| >= 1e-4 (a neighbour near the support's end included)
        if abs(ref_M) >= 1e-4:
            assert abs(mpmath.mpf(m) - ref_M) <= 1e-12 * abs(ref_M) + amp, (Kv, ph, m, float(ref_M))
        smallest = min(smallest, abs(float(ref)))
    if kern == "cubic_spline_ho4" and scheme in ("nested", "brookshaw"):
        # the sample reaches |B| far below 1e-16 (~1e-33 at K = 1e8), where a floor would show
        assert smallest < 1e-30, smallest


@pytest.mark.parametrize("scheme", ["brookshaw", "difference", "nested"])
def test_a_snapped_spacing_is_the_integer_lattice(scheme):
    """Floats a few ulps from 1/N are the lattice 1/N (core.geometry): the same B to the last bit,
    also where B is tiny (found by an outside review: the moment series had used the float)."""
    for kern, N in (("wendland_c2_ho4", 60), ("cubic_spline_ho4", 20)):
        d = symsph.dispersion(scheme, kern)
        exact = 1.0 / N
        near = [
            np.nextafter(exact, 0.0),
            np.nextafter(np.nextafter(exact, 1.0), 1.0),
            0.01666666666666665 if N == 60 else 0.05000000000000006,
        ]
        assert all(lattices(np.array(near))[1])
        for Kv in (1e4, 1e8):
            assert all(float(d.error(Kv, ph)) == float(d.error(Kv, exact)) for ph in near), (kern, Kv)
