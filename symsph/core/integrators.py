"""Explicit Runge--Kutta integrators as amplification polynomials (shared by the
stability analysis and the particle code, which otherwise share nothing).

One step of forward Euler, RK2 (Heun) or classical RK4 on ``y' = lambda y`` multiplies
``y`` by ``R(z)``, ``z = lambda dt``.  Everything about time steps follows from ``R``:
the real-axis limit ``beta`` (``|R(-x)| <= 1`` on ``[0, beta]``), the largest stable
step for any set of eigenvalues (:func:`max_stable_step`), and the exact ``lambda dt``
behind a measured per-step factor (:func:`invert_amplification`).

>>> round(REAL_AXIS_LIMIT["euler"], 12), round(REAL_AXIS_LIMIT["rk4"], 6)
(2.0, 2.785294)
>>> round(IMAGINARY_AXIS_LIMIT["rk4"], 6), IMAGINARY_AXIS_LIMIT["euler"]
(2.828427, 0.0)
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from .errors import UnknownNameError

__all__ = [
    "AMPLIFICATION",
    "METHODS",
    "REAL_AXIS_LIMIT",
    "IMAGINARY_AXIS_LIMIT",
    "amplification",
    "max_stable_step",
    "invert_amplification",
    "invert_real_amplification",
    "invert_increment",
    "method",
]

#: ``R(z)`` coefficients from the constant term up.
AMPLIFICATION = {"euler": (1.0, 1.0), "rk2": (1.0, 1.0, 1 / 2), "rk4": (1.0, 1.0, 1 / 2, 1 / 6, 1 / 24)}
METHODS = tuple(AMPLIFICATION)


def method(name):
    """``name`` if it is a known integrator (one-line error otherwise)."""
    if name not in AMPLIFICATION:
        raise UnknownNameError("integrator", name, METHODS)
    return name


def amplification(name, z):
    """``R(z)`` (vectorised, complex allowed)."""
    z = np.asarray(z)
    out = np.zeros_like(z, dtype=complex if np.iscomplexobj(z) else float)
    for c in reversed(AMPLIFICATION[method(name)]):
        out = out * z + c
    return out


def _ray_limit(coeffs, direction):
    """Largest ``t >= 0`` with ``|R(t d)| <= 1`` on all of ``[0, t]`` (``d`` a unit complex).

    ``|R(t d)|^2 - 1`` is a real polynomial in ``t`` with a root at 0; the limit is its
    smallest positive root where it turns positive (0 when it is positive right away).
    """
    p = np.polynomial.Polynomial([c * direction**k for k, c in enumerate(coeffs)])
    pc = np.polynomial.Polynomial([complex(c).conjugate() for c in p.coef])
    q = (p * pc).coef.real
    q[0] -= 1.0
    q[np.abs(q) < 1e-14 * np.max(np.abs(q))] = 0.0  # rounding of the exact cancellations
    poly = np.polynomial.Polynomial(q).trim(tol=1e-300)
    roots = sorted(r.real for r in poly.roots() if abs(r.imag) <= 1e-9 * max(1.0, abs(r)) and r.real > 1e-9)
    # sign just after t = 0: the first nonzero coefficient beyond the constant
    first = next((c for c in poly.coef[1:] if abs(c) > 1e-14), 0.0)
    if first > 0:
        return 0.0
    return float(roots[0]) if roots else math.inf


REAL_AXIS_LIMIT = {m: _ray_limit(c, -1.0) for m, c in AMPLIFICATION.items()}
IMAGINARY_AXIS_LIMIT = {m: _ray_limit(c, 1j) for m, c in AMPLIFICATION.items()}


def max_stable_step(eigenvalues, name):
    """Largest ``dt`` with ``|R(lambda dt)| <= 1`` for every eigenvalue (``inf`` if all are 0).

    Each eigenvalue is a ray from the origin; the step is the smallest ray limit divided by
    ``|lambda|``.  An eigenvalue whose ray leaves the stability region at once (``Re lambda > 0``,
    or the imaginary axis for Euler and RK2) gives ``dt = 0``.
    """
    coeffs = AMPLIFICATION[method(name)]
    lam = np.atleast_1d(np.asarray(eigenvalues, dtype=complex)).ravel()
    best = math.inf
    cache = {}
    for value in lam:
        r = abs(value)
        if r == 0:
            continue
        d = value / r
        key = (round(d.real, 14), round(d.imag, 14))
        if key not in cache:
            cache[key] = _ray_limit(coeffs, d)
        best = min(best, cache[key] / r)
    return best


def _newton(coeffs, target, z):
    """Newton on ``R(z) - 1 = target`` from ``z`` (``R - 1`` has no constant: no cancellation)."""
    for _ in range(80):
        f = sum(c * z**k for k, c in enumerate(coeffs) if k) - target
        df = sum(k * c * z ** (k - 1) for k, c in enumerate(coeffs) if k)
        dz = f / df
        z -= dz
        if abs(dz) <= 1e-17 * abs(z):
            break
    return z


def invert_amplification(g, name):
    """The ``z`` near 0 with ``R(z) = g``: the exact ``lambda dt`` behind a measured factor.

    ``g`` may be real (``log g`` given as a float is also accepted through ``g = exp``) or
    complex.  Solved by Newton on ``R(z) - 1 = g - 1`` from ``z = log g``; for real
    ``g`` the ``g - 1`` is taken as ``expm1(log g)`` by the caller when it matters.
    """
    coeffs = AMPLIFICATION[method(name)]
    g = complex(g)
    target = g - 1.0
    z = cmath.log(g)
    return _newton(coeffs, target, z)


def invert_real_amplification(log_g, name):
    """Real version of :func:`invert_amplification` from ``log g`` (no ``1 - g`` cancellation)."""
    coeffs = AMPLIFICATION[method(name)]
    target = math.expm1(log_g)
    z = log_g
    return _newton(coeffs, target, z)


def invert_increment(mu, name):
    """The ``z`` near 0 with ``R(z) - 1 = mu``, from a measured per-step *increment*
    ``mu = g - 1`` (complex): no cancellation between ``g`` and 1 when ``dt`` is small.

    >>> z = 0.01 + 0.2j
    >>> abs(invert_increment(complex(amplification("rk4", z)) - 1, "rk4") - z) < 1e-16
    True
    """
    coeffs = AMPLIFICATION[method(name)]
    mu = complex(mu)
    # start: log(1 + mu), by its series where 1 + mu would cancel
    z = sum((-1) ** (n + 1) * mu**n / n for n in range(1, 12)) if abs(mu) < 1e-3 else cmath.log(1 + mu)
    return _newton(coeffs, mu, z)
