"""The claimed envelope orders of the Laplacians on 2D and 3D lattices against fitted slopes
of the exact lattice sums (float64, checked against 50-digit sums; one fit at 50 digits
throughout).  Apart from ``test_lattice_orders.py`` so that the two run on two workers."""

import numpy as np
import pytest

from symsph.analysis.lattice_dispersion import LatticeDispersion


def _reciprocal_shells(lat, count=2):
    """The ``count`` smallest reciprocal-lattice norms ``|G| dx / (2 pi)`` (test's own geometry)."""
    B = np.linalg.inv(np.array([[float(c) for c in v] for v in lat.vectors])).T
    n = np.stack(np.meshgrid(*[np.arange(-3, 4)] * lat.dimension, indexing="ij"), -1).reshape(-1, lat.dimension)
    norms = np.unique(np.round(np.linalg.norm(n @ B, axis=1), 9))
    return norms[1 : count + 1]


def _envelope(d, N0s, K_value=7.0, per_period=8, precision=None, statistic="max"):
    """max |M - M_0| over 1/phi in [N0, N0 + width] for each N0, and where it is reached.

    The leading term is phi^order times an almost periodic function of 1/phi: a knot at
    ``b`` and a reciprocal shell ``g`` (in 1/dx) contribute the frequency ``b g``. The
    window holds two periods of the slowest frequency and of the slowest beat between the
    first two shells and the leading knots, so that its maximum is a peak of the envelope
    and not of a beat; samples resolve the fastest frequency ``per_period`` times."""
    knots = [s.location for s in d.orders.singularities if s.oscillating and s.exponent == d.order_phi]
    if knots:
        freqs = np.unique(np.round([float(b) * g for b in knots for g in _reciprocal_shells(d.lattice)], 12))
        # capped at 12: the quintic spline's knots 2/3 and 1 beat with period 17.5 on the
        # square lattice; a window of 12 still catches its envelope to the stated tolerance
        width = min(2 / min(freqs.min(), np.diff(freqs).min()), 12.0)
        samples = int(np.ceil(width * per_period * freqs.max()))
    else:  # a smooth (non-oscillating) leading term: its envelope is the term itself
        width, samples = 1.0, 4
    M0 = d.continuum(K_value, precision=precision)
    e = {2: [1, 0.3], 3: [1, 0.3, 0.2]}[d.dimension]
    errors, where = [], []
    for N0 in N0s:
        ph = 1 / np.linspace(N0, N0 + width, samples)
        if precision is None:
            M = np.asarray(d.multiplier(np.full(samples, K_value), ph, direction=e))
            dev = np.abs(M - M0)
        else:
            dev = np.array([float(abs(d.multiplier(K_value, p, direction=e, precision=precision) - M0)) for p in ph])
        errors.append(float(np.max(dev)) if statistic == "max" else float(np.sqrt(np.mean(dev**2))))
        where.append(float(ph[int(np.argmax(dev))]))
    slope = -np.polyfit(np.log(N0s), np.log(errors), 1)[0]
    return slope, errors, where


SLOPE_CASES = [
    ("difference", "wendland_c2", "square"),
    ("brookshaw", "wendland_c2", "square"),
    ("nested", "cubic_spline", "square"),
    ("difference", "quintic_spline", "square"),
    ("direct", "wendland_c2", "square"),
    ("difference", "wendland_c4", "hexagonal"),
    ("brookshaw", "cubic_spline", "hexagonal"),
    ("difference", "wendland_c2", "cubic"),
    ("brookshaw", "cubic_spline", "cubic"),
    ("difference", "wendland_c2", "fcc"),
    ("nested", "wendland_c2", "bcc"),
]


# the highest order (smallest errors, ~3e-13 at the end of the fit) is where float64 would
# fail first
FIFTY_DIGIT_ENDS = {("difference", "wendland_c4", "hexagonal")}


@pytest.mark.slow
@pytest.mark.parametrize("scheme, kern, lat", SLOPE_CASES)
def test_the_envelope_slopes_are_the_claimed_orders(scheme, kern, lat):
    d = LatticeDispersion(scheme, kern, lat)
    N0s = np.geomspace(16, 256, 5) if d.dimension == 2 else np.geomspace(8, 48, 5)
    slope, errors, where = _envelope(d, N0s)
    # Two effects move the fitted slope off the order.  (1) The window maxima catch the
    # almost periodic factor's peaks to within about 1.3 (many reciprocal shells beat):
    # log(1.3)/log(16) = 0.1 in 2D, log(1.3)/log(6) = 0.15 in 3D.  (2) The transform's next
    # asymptotic term is O(1/(|G| h)) = O(phi) relative to the leading one; fits with a 1/N
    # term put its coefficient at -3 to -7 (cubic spline's two knots, 3D volume factor), which
    # lowers a slope over 1/phi = 8..48 by up to 0.3.  Measured deviations: 2D <= 0.19 (cubic
    # spline), 3D <= 0.34 (fcc).  The tolerance still separates the claim from its
    # neighbours: half an order away in 2D (knots give half-integers, the origin integers),
    # a whole order in 3D (all integers).
    assert abs(slope - float(d.order_phi)) < (0.24 if d.dimension == 2 else 0.45), (slope, d.order_phi, errors)
    if (scheme, kern, lat) in FIFTY_DIGIT_ENDS:
        # the float64 sum behind the second-smallest error (1/phi = 128, ~1e-11) is the exact
        # lattice sum (50 digits) to 1 % of that error (moves the slope by log(1.01)/log(16) =
        # 0.004); float64 is good to a few ulp of M ~ 1 (measured 3e-16 at 1/phi = 256 too,
        # where the 50-digit sum takes a minute)
        e = [1, 0.3]
        exact = d.multiplier(7.0, where[-2], direction=e, precision=50)
        assert abs(d.multiplier(7.0, where[-2], direction=e) - float(exact)) < 1e-2 * errors[-2]


@pytest.mark.slow
def test_a_50_digit_envelope_slope():
    # the same fit with every lattice sum and the continuum at 50 digits (2D, moderate N)
    d = LatticeDispersion("brookshaw", "wendland_c2", "square")
    slope, errors, _ = _envelope(d, np.geomspace(12, 34, 4), per_period=3, precision=50)
    assert abs(slope - 4.5) < 0.24, (slope, errors)  # as for the float64 fits in 2D
