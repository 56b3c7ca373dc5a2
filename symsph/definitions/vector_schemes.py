"""The SPH Laplacians in vector form, for lattices of any dimension.

A stage is a sum over neighbours ``b`` of a summand in the field values ``u_a``, ``u_b``,
the particle volume ``V``, the distance ``r = |x_ab|`` (in units of the support radius)
and the radial kernel's derivatives ``dw(n) = w^(n)(r)``, times the unit vector
``e_ab = x_ab/r`` when the stage is a vector (``rank=1``: ``grad W = w'(r) e_ab``).  The
dimension ``d`` may appear (``lap W = w'' + (d - 1) w'/r``).  A stage's ``operand`` is the
stage whose output plays ``u`` (for a vector stage applied to a vector field, the summand
is dotted with it).  Nothing here knows about Fourier modes:
:mod:`symsph.derivation.fourier_nd` derives the dispersion relation from these.

The 1D declarations of :mod:`symsph.definitions.schemes` are the ``d = 1`` case
(``W'' = lap W``, ``W'/x_ab = w'/r``).

>>> BROOKSHAW.operator.summand
2*V*(u_a - u_b)*Derivative(w(r), r)/r
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass

import sympy as sp

from ..core.errors import SchemeError, UnknownNameError
from .schemes import u_a, u_b

__all__ = [
    "u_a",
    "u_b",
    "V",
    "r",
    "d",
    "w",
    "dw",
    "lap_w",
    "RadialSum",
    "VectorScheme",
    "vector_scheme",
    "VECTOR_SCHEMES",
    "DIRECT",
    "DIFFERENCE",
    "NESTED",
    "BROOKSHAW",
]

V = sp.Symbol("V", positive=True)
r = sp.Symbol("r", positive=True)
d = sp.Symbol("d", positive=True, integer=True)
w = sp.Function("w")


def dw(order=0):
    """``w^(order)(r)``, the radial kernel's derivative at the pair distance."""
    return w(r) if order == 0 else sp.Derivative(w(r), (r, order))


#: the Laplacian of a radial kernel in d dimensions
lap_w = dw(2) + (d - 1) * dw(1) / r

_ALLOWED = {u_a, u_b, V, r, d}


@dataclass(frozen=True)
class RadialSum:
    """``L_a = sum_b summand`` (``rank=0``) or ``sum_b summand e_ab`` (``rank=1``);
    ``operand``: the stage whose output plays ``u``; ``self_term``: ``b = a`` included."""

    summand: sp.Expr
    rank: int = 0
    operand: "RadialSum | None" = None
    self_term: bool = False

    def __post_init__(self):
        summand = sp.sympify(self.summand)
        free = summand.free_symbols - _ALLOWED
        if free:
            raise SchemeError(
                f"vector stage {summand}: unknown symbols {sorted(map(str, free))}; use u_a, u_b, V, r, d and dw(n)"
            )
        if self.rank not in (0, 1):
            raise SchemeError(f"vector stage rank must be 0 (scalar) or 1 (times e_ab), got {self.rank!r}")
        if self.self_term and self.rank:
            raise SchemeError("a vector stage has no self term (e_aa is undefined)")
        for term in sp.Add.make_args(sp.expand(summand)):
            powers = term.as_powers_dict()
            if powers.get(u_a, 0) + powers.get(u_b, 0) != 1:
                raise SchemeError(f"vector stage {summand} is not linear in (u_a, u_b)")
        object.__setattr__(self, "summand", summand)

    @property
    def chain(self):
        """The stages from the innermost operand out."""
        return (self.operand.chain if self.operand is not None else ()) + (self,)


@dataclass(frozen=True, eq=True)
class VectorScheme:
    """A named SPH Laplacian in vector form (its 1D case is the scheme of the same name)."""

    name: str
    operator: RadialSum
    description: str = ""

    @functools.cached_property
    def content_key(self):
        """A hash of the declaration, used to key cached derivations."""
        parts = [(sp.srepr(s.summand), s.rank, s.self_term) for s in self.operator.chain]
        return hashlib.sha256(repr(parts).encode()).hexdigest()[:24]


DIRECT = VectorScheme(
    "direct", RadialSum(V * u_b * lap_w, self_term=True), "L_a = sum_b V u_b lap W_ab, self term included"
)
DIFFERENCE = VectorScheme("difference", RadialSum(V * (u_b - u_a) * lap_w), "L_a = sum_b V (u_b - u_a) lap W_ab")
_GRADIENT = RadialSum(V * (u_b - u_a) * dw(1), rank=1)
NESTED = VectorScheme(
    "nested",
    RadialSum(V * (u_b - u_a) * dw(1), rank=1, operand=_GRADIENT),
    "g_a = sum_b V (u_b - u_a) grad W_ab; L_a = sum_b V (g_b - g_a) . grad W_ab",
)
BROOKSHAW = VectorScheme(
    "brookshaw",
    RadialSum(2 * V * (u_a - u_b) * dw(1) / r),
    "L_a = 2 sum_b V (u_a - u_b) w'(r)/r (Brookshaw; Cleary & Monaghan)",
)

_BUILTIN = {s.name: s for s in (DIRECT, DIFFERENCE, NESTED, BROOKSHAW)}
#: the built-in schemes in vector form
VECTOR_SCHEMES = tuple(_BUILTIN)


def vector_scheme(name):
    """The built-in :class:`VectorScheme` called ``name`` (a :class:`VectorScheme` passes through)."""
    if isinstance(name, VectorScheme):
        return name
    if name not in _BUILTIN:
        raise UnknownNameError("scheme", name, VECTOR_SCHEMES)
    return _BUILTIN[name]
