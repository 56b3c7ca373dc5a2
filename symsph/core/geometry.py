"""Lattice geometry: which lattice a float ``phi`` means (the one copy of that rule).

A uniform lattice with spacing ``dx = phi h`` puts neighbours at ``q = j phi``
(``q = |x|/h``, support radius ``h``).  The support is half open, ``q < 1``, so a
neighbour at exactly ``q = 1`` does not interact.  Floating point cannot say
"exactly": a float ``phi`` whose ``1/phi`` lies within :data:`SNAP_ULPS` ulps of an
integer ``n`` *is* the lattice ``phi = 1/n`` (its ``n``-th neighbour sits on the
edge), and a neighbour within ``SNAP_ULPS`` ulps of a kernel breakpoint sits on it.
This matters for kernels that jump at a breakpoint (the truncated Gaussians jump at
the edge); everything in symsph -- evaluators, the mpmath reference, the stability
scans, the particle code -- decides lattices here.

>>> lattice_of(1 / 49)
Lattice(N=49, on_integer=True, inverse=49.0)
>>> lattice_of(0.3)
Lattice(N=3, on_integer=False, inverse=3.3333333333333335)
>>> float(offset(sp.Rational(1, 2), lattice_of(1 / 7)))     # x_b = ceil(b/phi) - b/phi
0.5
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import NamedTuple

import numpy as np
import sympy as sp

__all__ = [
    "SNAP_ULPS",
    "Lattice",
    "lattice_of",
    "lattices",
    "offset",
    "offsets",
    "exact_phi",
    "snap_to_points",
    "interacting_neighbours",
]

#: A float within this many ulps of a lattice point or breakpoint lies on it.
SNAP_ULPS = 8
_EPS = float(np.finfo(float).eps)


class Lattice(NamedTuple):
    """``N = floor(1/phi)`` (``1/phi`` itself on integer lattices), whether ``1/phi`` is
    that integer, and ``1/phi`` as used for the offsets."""

    N: int
    on_integer: bool
    inverse: float


def _near_integer(t):
    """Nearest integer of ``t`` and whether ``t`` is within SNAP_ULPS ulps of it."""
    n = np.rint(t)
    return n, np.abs(t - n) <= SNAP_ULPS * _EPS * np.maximum(np.abs(t), 1.0)


def lattice_of(phi):
    """The :class:`Lattice` of one spacing ``phi`` (a float in ``(0, 1]``)."""
    inv = 1.0 / float(phi)
    n, on = _near_integer(inv)
    if on:
        return Lattice(int(n), True, float(n))
    return Lattice(int(math.floor(inv)), False, inv)


def lattices(phi):
    """Vectorised :func:`lattice_of`: arrays ``(N, on_integer, inverse)``."""
    phi = np.asarray(phi, dtype=float)
    inv = 1.0 / phi
    n, on = _near_integer(inv)
    N = np.where(on, n, np.floor(inv)).astype(np.int64)
    return N, on, np.where(on, n, inv)


def offset(b, lat):
    """``x_b = ceil(b/phi) - b/phi`` at breakpoint ``b`` (a rational) of one lattice.

    Exact on integer lattices (``((-p N) mod s)/s`` for ``b = p/s``); on others a
    ``b/phi`` within SNAP_ULPS ulps of an integer is on the lattice (``x_b = 0``).
    """
    b = sp.Rational(b)
    p, s = int(b.p), int(b.q)
    if p == 0:
        return 0.0
    if lat.on_integer:
        return ((-p * lat.N) % s) / s
    t = p * lat.inverse / s
    r, on = _near_integer(t)
    return 0.0 if on else math.ceil(t) - t


def offsets(phi, breakpoints):
    """``(N, on_integer, {b: x_b})`` for an array of spacings (vectorised)."""
    phi = np.asarray(phi, dtype=float)
    N, on, inv = lattices(phi)
    out = {}
    for b in breakpoints:
        b = sp.Rational(b)
        p, s = int(b.p), int(b.q)
        if p == 0:
            out[b] = np.zeros(phi.shape)
            continue
        t = p * inv / s
        r, near = _near_integer(t)
        generic = np.where(near, 0.0, np.ceil(t) - t)
        out[b] = np.where(on, ((-p * N) % s) / s, generic)
    return N, on, out


def exact_phi(phi):
    """``(phi, N)`` with ``phi`` exact: ``Fraction(1, n)`` on integer lattices, otherwise
    the float's own binary value (also a ``Fraction``)."""
    lat = lattice_of(phi)
    if lat.on_integer:
        return Fraction(1, lat.N), lat.N
    return Fraction(float(phi)), lat.N


def interacting_neighbours(phi):
    """Neighbours per side that the support reaches: the ``j >= 1`` with ``j phi < 1``."""
    lat = lattice_of(phi)
    return max(lat.N - 1, 0) if lat.on_integer else lat.N


def snap_to_points(values, points, scale=1.0):
    """``values`` with entries within SNAP_ULPS ulps (relative to ``scale``) of one of
    ``points`` replaced by that point (vectorised; signs kept).

    The particle code uses this for ``|x_ab|/h`` near a kernel breakpoint: on a lattice
    the distance is ``j dx`` up to the rounding of positions of size ``scale``.
    """
    mag = np.abs(np.asarray(values, dtype=float))
    tol = 2 * SNAP_ULPS * _EPS * scale
    for c in points:
        c = float(c)
        if c > 0:
            mag = np.where(np.abs(mag - c) <= tol, c, mag)
    return np.copysign(mag, values)
