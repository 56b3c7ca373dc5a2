"""SPH Laplacians declared as discrete operators.

A scheme is a sum over neighbours ``b`` of an expression in the field values
``u_a``, ``u_b``, the separation ``x_ab = x_a - x_b``, the particle volume
``dx = m/rho`` and derivatives of an abstract kernel ``W(x_ab)``
(``dW(n)`` is ``d^n W(x_a - x_b) / d x_a^n``).  A nested scheme applies one
neighbour sum to the output of another (``operand``).  Nothing here knows
about Fourier modes: :mod:`symsph.derivation.lattice` derives the dispersion relation
from these declarations.

A fifth scheme is a declaration, nothing more; for example Morris' regularised
form of Brookshaw's Laplacian:

>>> import sympy as sp
>>> from symsph.definitions.schemes import Scheme, NeighbourSum, u_a, u_b, x_ab, dx, h, dW
>>> morris = Scheme("morris", NeighbourSum(
...     2 * dx * (u_a - u_b) * x_ab * dW(1) / (x_ab**2 + (h / 10)**2)))
>>> morris.name
'morris'
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass

import sympy as sp

from ..core.errors import SchemeError, UnknownNameError

__all__ = [
    "u_a",
    "u_b",
    "x_ab",
    "dx",
    "h",
    "W",
    "dW",
    "NeighbourSum",
    "Scheme",
    "scheme",
    "SCHEMES",
    "DIRECT",
    "DIFFERENCE",
    "NESTED",
    "BROOKSHAW",
]

u_a, u_b = sp.symbols("u_a u_b")
x_ab = sp.Symbol("x_ab", real=True)
dx = sp.Symbol("dx", positive=True)
h = sp.Symbol("h", positive=True)
W = sp.Function("W")


def dW(order=0):
    """``d^order W(x_ab) / dx_a^order`` (``x_ab = x_a - x_b``), as a SymPy expression."""
    return W(x_ab) if order == 0 else sp.Derivative(W(x_ab), (x_ab, order))


_ALLOWED = {u_a, u_b, x_ab, dx, h}


def check_summand(summand, allowed, what, hint):
    """``summand`` as a SymPy expression in the ``allowed`` symbols and the kernel as
    ``W(x_ab)`` and its derivatives (one-line errors naming ``what``)."""
    summand = sp.sympify(summand)
    extra = summand.free_symbols - allowed
    if extra:
        raise SchemeError(f"{what} uses unknown symbols {sorted(map(str, extra))}; use {hint}")
    for f in summand.atoms(sp.core.function.AppliedUndef):
        if f.func != W or f.args != (x_ab,):
            raise SchemeError(f"{what} may use the kernel only as W(x_ab) and its derivatives, found {f}")
    return summand


@dataclass(frozen=True)
class NeighbourSum:
    """``L_a = sum_b summand``; ``operand`` is the neighbour sum whose output plays ``u``.

    ``self_term`` says whether ``b = a`` is part of the sum (the direct form
    includes it; a form that divides by ``x_ab`` cannot).
    """

    summand: sp.Expr
    operand: "NeighbourSum | None" = None
    self_term: bool = False

    def __post_init__(self):
        summand = check_summand(self.summand, _ALLOWED, "neighbour sum", "u_a, u_b, x_ab, dx, h and dW(n)")
        object.__setattr__(self, "summand", summand)
        # Linear and homogeneous in the field: every term is u_a or u_b times a factor free of both.
        for term in sp.Add.make_args(sp.expand(summand)):
            powers = term.as_powers_dict()
            degree = powers.get(u_a, 0) + powers.get(u_b, 0)
            rest = term.subs({u_a: 1, u_b: 1})
            if degree != 1 or rest.has(u_a, u_b):
                raise SchemeError(f"neighbour sum {summand} is not linear in (u_a, u_b)")

    @property
    def chain(self):
        """The neighbour sums from the innermost operand out."""
        return (self.operand.chain if self.operand is not None else ()) + (self,)


@dataclass(frozen=True, eq=True)
class Scheme:
    """A named SPH Laplacian ``L_a ~ u_xx(x_a)``."""

    name: str
    operator: NeighbourSum
    description: str = ""
    reference: str = ""

    @functools.cached_property
    def content_key(self):
        """A hash of the declaration (summands and self terms), used to key cached derivations."""
        parts = [(sp.srepr(ns.summand), ns.self_term) for ns in self.operator.chain]
        return hashlib.sha256(repr(parts).encode()).hexdigest()[:24]


DIRECT = Scheme(
    "direct",
    NeighbourSum(dx * u_b * dW(2), self_term=True),
    description="L_a = sum_b dx u_b W''_ab, self term included",
    reference="Monaghan (1992); Fatehi & Manzari (2011)",
)

DIFFERENCE = Scheme(
    "difference",
    NeighbourSum(dx * (u_b - u_a) * dW(2)),
    description="L_a = sum_b dx (u_b - u_a) W''_ab (seed scheme (1))",
    reference="Stoyanovskaya et al., seed scheme (1)",
)

_GRADIENT = NeighbourSum(dx * (u_b - u_a) * dW(1))
NESTED = Scheme(
    "nested",
    NeighbourSum(dx * (u_b - u_a) * dW(1), operand=_GRADIENT),
    description="g_a = sum_b dx (u_b - u_a) W'_ab; L_a = sum_b dx (g_b - g_a) W'_ab",
    reference="double summation (SPH gradient of the SPH gradient)",
)

BROOKSHAW = Scheme(
    "brookshaw",
    NeighbourSum(2 * dx * (u_a - u_b) * dW(1) / x_ab),
    description="L_a = 2 sum_b dx (u_a - u_b) W'_ab / x_ab (seed scheme (2))",
    reference="Brookshaw (1985); Cleary & Monaghan (1999)",
)

_BUILTIN = {s.name: s for s in (DIRECT, DIFFERENCE, NESTED, BROOKSHAW)}

#: names of the built-in schemes
SCHEMES = tuple(_BUILTIN)


def scheme(name):
    """The built-in scheme called ``name`` (a :class:`Scheme` passes through)."""
    if isinstance(name, Scheme):
        return name
    try:
        return _BUILTIN[name]
    except (KeyError, TypeError):
        raise UnknownNameError("scheme", name, SCHEMES) from None
