"""Particle machinery shared by the 1D particle codes: neighbours over periodic images,
periodic lattices that hold a wave exactly, explicit time steps, resource estimates.

Nothing here knows about dispersion relations; the only symsph pieces used are the
kernel's values (:meth:`symsph.definitions.kernels.Kernel.value`), the lattice geometry
rule, the integrators' amplification polynomials and the validator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..core import validate
from ..core.errors import DomainError
from ..core.geometry import snap_to_points
from ..core.integrators import AMPLIFICATION, REAL_AXIS_LIMIT, method as check_method
from ..definitions.kernels import Kernel, kernel as _kernel

__all__ = [
    "SAFETY",
    "Neighbours",
    "neighbours",
    "realise_lattice",
    "stable_dt",
    "step",
    "increment",
    "as_kernel",
    "check_resources",
    "kernel_distances",
    "MAX_PARTICLES",
]

#: Default safety factor on the time step: dt = SAFETY * limit / (A^2 * bound), where
#: ``bound`` is a Gershgorin bound of the operator's spectrum (so this is conservative).
SAFETY = 0.5
MAX_PARTICLES = 200_000
#: measured cost of one pair evaluation in one right-hand side, and the bytes held per pair
#: (neighbour arrays, weights and temporaries): used to refuse runs before they start
SECONDS_PER_PAIR_EVALUATION = 2.5e-8
BYTES_PER_PAIR = 120


def as_kernel(kern):
    return kern if isinstance(kern, Kernel) else _kernel(kern)


@dataclass(frozen=True)
class Neighbours:
    """All pairs ``(a, b)`` with ``|x_a - x_b| < h`` over periodic images.

    ``xab`` is ``x_a - x_b`` with ``x_b`` the image actually within reach (so one
    particle may appear several times as neighbour when the box is shorter than
    ``2h``).  ``self_pair`` marks ``b = a`` at zero distance.
    """

    a: np.ndarray
    b: np.ndarray
    xab: np.ndarray
    self_pair: np.ndarray
    n: int

    @property
    def count(self):
        return self.a.size


def neighbours(x, box, h):
    """Sorted sweep over periodic images: cost O(n log n + pairs).

    >>> nb = neighbours(np.arange(10) * 0.1, 1.0, 0.25)
    >>> int(np.bincount(nb.a).max())   # 5 neighbours each (2 per side + self)
    5
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    if box <= 0 or h <= 0:
        raise DomainError("box length and h must be positive")
    xm = np.mod(x, box)
    images = int(math.ceil(h / box))
    shifts = np.arange(-images, images + 1) * box
    xe = (xm[None, :] + shifts[:, None]).ravel()
    ie = np.tile(np.arange(n), shifts.size)
    keep = (xe > -h) & (xe < box + h)
    xe, ie = xe[keep], ie[keep]
    order = np.argsort(xe, kind="stable")
    xe, ie = xe[order], ie[order]
    lo = np.searchsorted(xe, xm - h, side="right")
    hi = np.searchsorted(xe, xm + h, side="left")
    counts = hi - lo
    a = np.repeat(np.arange(n), counts)
    start = np.repeat(lo - np.concatenate(([0], np.cumsum(counts)[:-1])), counts)
    pos = np.arange(a.size) + start
    b = ie[pos]
    xab = xm[a] - xe[pos]
    return Neighbours(a, b, xab, (a == b) & (xab == 0.0), n)


def kernel_distances(nb, kern, box, h):
    """``x_ab / h`` with distances within a few ulps of a kernel breakpoint put on it.

    On a lattice ``x_a - x_b`` is ``j dx`` up to the rounding of positions of size ``box``;
    where ``j dx = h`` exactly, a kernel with a jump at the edge would otherwise be counted
    or not at random.  Same rule as the lattice sums (:mod:`symsph.core.geometry`).
    """
    return snap_to_points(nb.xab / h, kern.breakpoints, scale=1.0 + box / h)


def check_resources(n_particles, pairs_per_particle, rhs_evaluations, what):
    """Refuse a run whose memory or time estimate exceeds the budgets, before it starts."""
    pairs = n_particles * pairs_per_particle
    validate.check_memory(
        pairs * BYTES_PER_PAIR, what, "use a larger phi (fewer neighbours) or a shorter wave (fewer particles)"
    )
    validate.check_time(
        pairs * rhs_evaluations * SECONDS_PER_PAIR_EVALUATION, what, "use a larger phi, a shorter wave or fewer steps"
    )


def realise_lattice(K, phi, max_particles=MAX_PARTICLES, rtol=1e-12):
    """Particle count ``n`` and wavelength count ``m`` with ``K = n phi / m``.

    With ``h = 1`` and ``dx = phi`` the box ``n dx`` holds ``m`` wavelengths of length
    ``K h`` exactly when ``K / phi = n / m``.  Returns ``(n, m, K_realised)``; raises when
    no ``n <= max_particles`` reaches ``rtol``.

    >>> realise_lattice(10.0, 0.1)
    (100, 1, 10.0)
    >>> realise_lattice(2.5, 0.2)
    (25, 2, 2.5)
    """
    K = float(validate.wavelength(K))
    phi = float(validate.spacing(phi))
    validate.resolution(K, phi)
    best = None
    for m_max in (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 64, 128, 256, 1024, 4096, 16384, 65536):
        r = Fraction(K / phi).limit_denominator(m_max)
        n, m = r.numerator, r.denominator
        # periodic box must hold the support at least once (few images) and n <= max
        while n * phi < 2.0:
            n, m = 2 * n, 2 * m
        if n > max_particles:
            break
        K_real = n * phi / m
        best = (n, m, K_real)
        if abs(K_real - K) <= rtol * K:
            return best
    raise DomainError(
        f"K = {K!r}, phi = {phi!r}: no periodic lattice with <= {max_particles} particles "
        f"realises K/phi to {rtol:g}" + (f" (closest K = {best[2]!r})" if best else "")
    )


def stable_dt(bound, A=1.0, method="rk4", safety=SAFETY):
    """``dt = safety * limit(method) / (A^2 bound)`` with the real-axis limit of the method."""
    check_method(method)
    safety = validate.real(safety, "safety", lo=0, lo_open=True)
    if not bound > 0:
        raise DomainError(
            "the operator is zero on this lattice (no neighbour inside the support): there is nothing to integrate"
        )
    return safety * REAL_AXIS_LIMIT[method] / (A * A * bound)


def increment(rhs, y, dt, method="rk4"):
    """``y_new - y`` of one explicit step of ``y' = rhs(y)`` (forward Euler, RK2 (Heun) or
    classical RK4), formed without adding ``y``: a measured per-step change carries no
    cancellation against the state.  The stages are those whose amplification polynomial is
    :data:`symsph.core.integrators.AMPLIFICATION` (checked in the tests)."""
    check_method(method)
    if method == "euler":
        return dt * rhs(y)
    if method == "rk2":
        k1 = rhs(y)
        return 0.5 * dt * (k1 + rhs(y + dt * k1))
    k1 = rhs(y)
    k2 = rhs(y + 0.5 * dt * k1)
    k3 = rhs(y + 0.5 * dt * k2)
    k4 = rhs(y + dt * k3)
    return dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def step(rhs, y, dt, method="rk4"):
    """One explicit step of ``y' = rhs(y)`` (see :func:`increment`)."""
    return y + increment(rhs, y, dt, method)


STAGES = {name: len(c) - 1 for name, c in AMPLIFICATION.items()}
