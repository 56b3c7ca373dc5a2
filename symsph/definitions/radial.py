"""Kernels as radial shapes with a member per dimension, each normalised in its dimension.

A built-in kernel's ``d``-dimensional member keeps the 1D kernel's shape for the B-splines
and the truncated Gaussians, and is the Wendland function SPH codes use in 2D and 3D for
the Wendland kernels (their 1D members are the 1D Wendland functions); the super-Gaussian
``(1 + d/2 - (3q)^2) exp(-(3q)^2)`` keeps a zero second moment in ``d`` dimensions:

============  =====================================  =================================
kernel        shape in 1D                            shape in 2D and 3D
============  =====================================  =================================
wendland_c2   ``(1-q)^3 (1+3q)``                     ``(1-q)^4 (1+4q)``
wendland_c4   ``(1-q)^5 (1+5q+8q^2)``                ``(1-q)^6 (1+6q+35q^2/3)``
wendland_c6   ``(1-q)^7 (1+7q+19q^2+21q^3)``         ``(1-q)^8 (1+8q+25q^2+32q^3)``
============  =====================================  =================================

The constant is exact, ``C_d = 1/(S_d int_0^1 w(q) q^(d-1) dq)`` with ``S_d`` the area of
the unit sphere (2, ``2 pi``, ``4 pi``).  The fourth-order ``_ho4`` kernels are 1D
constructions (their zero second moment is a 1D moment) and have no member in 2D or 3D.

>>> m = member("wendland_c2", 2)
>>> m.constant
7/pi
>>> member("cubic_spline", 3).constant
8/pi
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mpmath
import numpy as np
import sympy as sp

from ..core import cache
from ..core.errors import DomainError, KernelError
from ..core.symbols import q
from ._integrals import integrate_q
from .kernels import kernel as get_kernel

__all__ = ["RadialKernel", "member", "sphere_area", "MULTI_D_WENDLAND"]

#: the Wendland functions of SPH codes in 2D and 3D (positive definite up to d = 3)
MULTI_D_WENDLAND = {
    "wendland_c2": (1 - q) ** 4 * (1 + 4 * q),
    "wendland_c4": (1 - q) ** 6 * (1 + 6 * q + sp.Rational(35, 3) * q**2),
    "wendland_c6": (1 - q) ** 8 * (1 + 8 * q + 25 * q**2 + 32 * q**3),
}


def _gaussian_shapes(d):
    """The truncated Gaussians' shapes in ``d`` dimensions (the super-Gaussian's zero
    second moment in ``d`` dimensions needs ``1 + d/2``, 3/2 in 1D)."""
    x2 = 9 * q**2
    return {"gaussian": sp.exp(-x2), "super_gaussian": (1 + sp.Rational(d, 2) - x2) * sp.exp(-x2)}


def sphere_area(d):
    """``S_d``, the area of the unit sphere in ``d`` dimensions (2, ``2 pi``, ``4 pi``)."""
    return 2 * sp.pi ** sp.Rational(d, 2) / sp.gamma(sp.Rational(d, 2))


@dataclass(frozen=True)
class RadialKernel:
    """``W(x) = w(|x|/h)/h^d`` on ``|x| < h``, normalised in ``d`` dimensions.

    ``pieces``: ``(a, b, expr)`` in ``q`` covering ``[0, 1)``, the constant included;
    ``constant``: ``C_d`` of the shape scaled to 1 at the origin (``w(0)``)."""

    name: str
    dimension: int
    pieces: tuple
    constant: sp.Expr

    @functools.cached_property
    def _numeric(self):
        out = {}
        for n in range(3):
            out[n] = [(float(a), float(b), sp.lambdify(q, sp.diff(e, q, n), "numpy")) for a, b, e in self.pieces]
        return out

    @functools.cached_property
    def _mp(self):
        out = {}
        for n in range(3):
            out[n] = [
                (sp.Rational(a), sp.Rational(b), sp.lambdify(q, sp.diff(e, q, n), "mpmath")) for a, b, e in self.pieces
            ]
        return out

    def radial(self, r, derivative=0):
        """``w^(n)(r)`` (float64, broadcasting; 0 outside the support ``r >= 1``)."""
        r = np.asarray(r, dtype=float)
        out = np.zeros_like(r)
        for a, b, f in self._numeric[derivative]:
            mask = (r >= a) & (r < b)  # masked by hand: lambdify(Piecewise) evaluates every branch
            if np.any(mask):
                out[mask] = np.broadcast_to(f(r[mask]), r[mask].shape)
        return out

    def radial_mp(self, r, derivative=0):
        """``w^(n)(r)`` at mpmath precision (``r`` an mpmath number)."""
        for a, b, f in self._mp[derivative]:
            if a <= r < b:
                return mpmath.mpf(f(r))
        return mpmath.mpf(0)

    def __repr__(self):
        return f"<RadialKernel {self.name} in {self.dimension}D, C = {self.constant}>"


def _shape(kern, d):
    name = kern.name
    if d == 1:
        return [tuple(p) for p in kern.pieces], True
    if name.endswith("_ho4"):
        raise KernelError(
            f"kernel {name!r} has no {d}-dimensional member: its zero second moment is a 1D moment "
            "(the fourth-order kernels are 1D constructions)"
        )
    if name in MULTI_D_WENDLAND:
        return [(0, 1, MULTI_D_WENDLAND[name])], False
    if name in _gaussian_shapes(d):
        return [(0, 1, _gaussian_shapes(d)[name])], False
    return [tuple(p) for p in kern.pieces], False


#: the modules whose code a member's normalisation depends on (its disk-cache key)
RADIAL_DEPEND = ("symsph.definitions.radial", "symsph.definitions._integrals", "symsph.definitions.kernels")


def _normalisation(kern, d):
    """``(peak, total, constant, slope)``: the shape's value at the origin, the integral of
    the peak-scaled shape over ``d``-space, its inverse ``C_d``, and ``w'(0)`` of the
    normalised member (simplified; ``None`` where they do not exist)."""
    pieces, _ = _shape(kern, d)
    peak = sp.simplify(pieces[0][2].subs(q, 0))
    if peak == 0:
        return peak, None, None, None
    shape = [(a, b, e / peak) for a, b, e in pieces]
    total = sp.simplify(
        sphere_area(d) * sum(integrate_q(e * q ** (d - 1), sp.Rational(a), sp.Rational(b)) for a, b, e in shape)
    )
    if not total.is_positive:
        return peak, total, None, None
    constant = sp.simplify(1 / total)
    return peak, total, constant, sp.simplify(constant * sp.diff(shape[0][2], q).subs(q, 0))


@functools.lru_cache(maxsize=128)
def _member(name, key, d):
    kern = get_kernel(name) if key is None else key[1]
    pieces, normalised = _shape(kern, d)
    if normalised:  # the 1D kernel as declared (normalised in 1D already)
        peak = sp.simplify(pieces[0][2].subs(q, 0))
        if peak == 0:
            raise KernelError(f"kernel {kern.name!r} vanishes at the origin")
        return RadialKernel(kern.name, d, tuple(pieces), peak)
    # the shape scaled to 1 at the origin (the 1D constant divides out), then normalised in
    # d dimensions: the simplifications are the slow part, so they are kept in the disk cache
    peak, total, constant, slope = cache.cached(
        "radial-normalisation", (kern.name, kern.content_key, d), lambda: _normalisation(kern, d), RADIAL_DEPEND
    )
    if peak == 0:
        raise KernelError(f"kernel {kern.name!r} vanishes at the origin")
    if constant is None:
        raise KernelError(f"kernel {kern.name!r}: its {d}-dimensional integral is {total}, not positive")
    if slope != 0:
        raise KernelError(
            f"kernel {kern.name!r}: w'(0) = {slope} is not 0, so its {d}-dimensional "
            "Laplacian (d - 1) w'/r is singular at the origin"
        )
    shape = [(a, b, e / peak) for a, b, e in pieces]
    # not expanded: (1 - q)^4 (1 + 4q) keeps its digits near the edge, its expansion does not
    return RadialKernel(kern.name, d, tuple((a, b, constant * e) for a, b, e in shape), constant)


def member(kernel, d):
    """The ``d``-dimensional :class:`RadialKernel` of ``kernel`` (a built-in name or a
    :class:`~symsph.definitions.kernels.Kernel`, whose pieces give the shape), normalised in
    ``d`` dimensions; checked smooth at the origin (``w'(0) = 0``, so that ``grad W`` is
    continuous and ``(d - 1) w'/r`` bounded)."""
    if d not in (1, 2, 3):
        raise DomainError(f"dimension must be 1, 2 or 3, got {d!r}")
    kern = get_kernel(kernel)
    key = None if isinstance(kernel, str) else (kern.content_key, kern)
    return _member(kern.name, key, d)  # d > 1: checked smooth at the origin there


def validate_normalised(m):
    """Check ``S_d int w q^(d-1) dq = 1`` to 1e-12 (a declared member)."""
    total = sphere_area(m.dimension) * sum(
        integrate_q(e * q ** (m.dimension - 1), sp.Rational(a), sp.Rational(b)) for a, b, e in m.pieces
    )
    value = float(sp.N(total, 30))
    if abs(value - 1) > 1e-12:
        raise KernelError(f"kernel {m.name!r} is not normalised in {m.dimension}D: its integral is {value:.15g}")
    return m
