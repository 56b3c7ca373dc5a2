"""Fourier substitution of vector-form stages on a lattice of any dimension.

For a mode ``u_b = u_a exp(-i theta)``, ``theta = k . x_ab``, each stage's summand becomes
``A(r) + B(r) exp(-i theta)``.  Summed over a lattice (symmetric under ``x -> -x``), a scalar
stage keeps its even part ``A + B cos(theta)`` and a vector stage its odd part
``-i B sin(theta) e_ab``.  The even part is rewritten with ``cos(theta) = 1 - 2
sin(theta/2)^2`` so that ``A + B`` cancels exactly, not in floating point.  A Laplacian's
lattice symbol ``lambda(k)`` is then a scalar stage, a product of two scalar stages, or the
dot product of two vector stages (``div grad``), and ``M = lambda / (-|k|^2)``.

>>> from symsph.definitions.vector_schemes import BROOKSHAW
>>> stages = derive(BROOKSHAW)
>>> stages[0].even
4*V*w1*sin(theta/2)**2/r
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from ..core.errors import SchemeError
from ..definitions.vector_schemes import d, dw, r, u_a, u_b

__all__ = ["StageSymbol", "derive", "theta", "W0", "W1", "W2", "V"]

theta = sp.Symbol("theta", real=True)
W0, W1, W2 = sp.symbols("w0 w1 w2", real=True)
from ..definitions.vector_schemes import V  # noqa: E402  (the same symbol the declarations use)


@dataclass(frozen=True)
class StageSymbol:
    """One stage after the Fourier substitution.

    ``rank``: 0 (scalar) or 1 (vector); ``even``: the real lattice summand of a scalar stage
    (``None`` for a vector stage); ``odd``: ``B sin(theta)``, the vector stage's summand is
    ``-i odd e_ab`` (``None`` for a scalar stage); ``self_value``: the ``b = a`` term of a
    scalar stage (0 when excluded), in ``w2`` at the origin.  All in ``r``, ``theta``,
    ``V``, ``d`` and ``w0, w1, w2`` (the radial derivatives at ``r``)."""

    rank: int
    even: sp.Expr | None
    odd: sp.Expr | None
    self_value: sp.Expr

    @property
    def constant(self):
        """The part of ``even`` free of ``theta`` (its lattice sum plus the self term is the
        operator applied to ``u = 1``: zero in the continuum, a cancellation in floats)."""
        return self.even.subs(theta, 0) if self.rank == 0 else sp.Integer(0)

    @property
    def varying(self):
        """``even - constant`` (a multiple of ``sin(theta/2)^2``) or ``odd``."""
        return sp.expand(self.even - self.constant) if self.rank == 0 else self.odd

    @functools.cached_property
    def radial_factor(self):
        """``c`` with ``varying = c sin^2(theta/2)`` (scalar stage) or ``odd = c sin(theta)``
        (vector stage), per unit volume: a function of ``r``, ``d`` and ``w0, w1, w2`` only
        (a declaration of another form is refused)."""
        c = self.varying.subs(V, 1) / (sp.sin(theta / 2) ** 2 if self.rank == 0 else sp.sin(theta))
        c = sp.simplify(c)
        if c.has(theta):
            raise SchemeError(f"stage {self}: not of the form A + B exp(-i k.x)")
        return c

    @property
    def constant_factor(self):
        """``constant`` per unit volume (0 for a vector stage)."""
        return self.constant.subs(V, 1)

    @functools.cached_property
    def functions(self):
        """The summands compiled for numpy and mpmath, ``f(r, theta, V, d, w0, w1, w2)``:
        ``varying`` (numpy), the whole even or odd part (mpmath), ``constant`` (mpmath)
        and the self term ``(V, d, w2(0))``; ``radial_numpy`` and ``radial_mpmath`` are
        :attr:`radial_factor` in ``(r, d, w0, w1, w2)``."""
        args = (r, theta, V, d, W0, W1, W2)
        expr = self.even if self.rank == 0 else self.odd
        return {
            "numpy": sp.lambdify(args, self.varying, "numpy"),
            "mpmath": sp.lambdify(args, expr, "mpmath"),
            "constant_mpmath": sp.lambdify(args, self.constant, "mpmath"),
            "self_mpmath": sp.lambdify((V, d, W2), self.self_value, "mpmath"),
            "radial_numpy": sp.lambdify((r, d, W0, W1, W2), self.radial_factor, "numpy"),
            "radial_mpmath": sp.lambdify((r, d, W0, W1, W2), self.radial_factor, "mpmath"),
        }


def _plain(expr):
    return expr.subs({dw(2): W2}).subs({dw(1): W1}).subs({dw(0): W0})


def _stage(stage):
    s = _plain(stage.summand).subs({u_a: 1, u_b: sp.exp(-sp.I * theta)})
    if stage.rank == 0:
        even = sp.expand((s + s.subs(theta, -theta)) / 2, complex=False).rewrite(sp.cos)
        even = sp.expand(sp.expand_complex(even)).subs(sp.cos(theta), 1 - 2 * sp.sin(theta / 2) ** 2)
        even = sp.factor_terms(sp.expand(even))
        if even.has(sp.I):
            raise SchemeError(f"stage {stage.summand}: its even part is not real")
        self_value = sp.Integer(0)
        if stage.self_term:
            # b = a: w'(r) ~ w''(0) r near the origin, so w'/r -> w''(0)
            at_self = _plain(stage.summand).subs({u_a: 1, u_b: 1}).subs(W1, r * W2)
            self_value = sp.simplify(sp.limit(at_self.subs(W0, 0), r, 0)) if at_self.has(r) else at_self
            if self_value.has(W0):
                raise SchemeError("a self term in w(0) is not a Laplacian's")
        return StageSymbol(0, even, None, self_value)
    odd = sp.expand((s - s.subs(theta, -theta)) / 2).rewrite(sp.sin)
    odd = sp.factor_terms(sp.expand(sp.expand_complex(odd) / (-sp.I)))
    if odd.has(sp.I):
        raise SchemeError(f"stage {stage.summand}: its odd part is not imaginary")
    return StageSymbol(1, None, odd, sp.Integer(0))


@functools.lru_cache(maxsize=64)
def _derive(key, scheme):
    chain = scheme.operator.chain
    if len(chain) > 2:
        raise SchemeError(f"scheme {scheme.name!r}: at most two nested stages")
    stages = tuple(_stage(s) for s in chain)
    ranks = [s.rank for s in stages]
    if ranks not in ([0], [0, 0], [1, 1]):
        raise SchemeError(
            f"scheme {scheme.name!r}: a Laplacian is a scalar stage, two scalar stages or "
            f"div of a vector stage, not ranks {ranks}"
        )
    return stages


def derive(scheme):
    """The :class:`StageSymbol` of each stage of a vector scheme, innermost first (cached)."""
    return _derive(scheme.content_key, scheme)
