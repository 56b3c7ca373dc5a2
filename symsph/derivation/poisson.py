r"""Orders of a Laplacian on a lattice of any dimension, from the Poisson summation formula.

On the lattice ``phi Lambda`` (support radius 1) a stage's lattice sum is

.. math::

    \sum_x V f(x)\, e^{-i k\cdot x} = \sum_G \hat f(k + G),
    \qquad G \in 2\pi \Lambda^* / \phi ,

``G = 0`` is the continuum and every other term an alias at ``|G| ~ 1/phi``.  How small
the aliases are is set by how fast ``f^`` decays, i.e. by where ``f`` is not smooth.
With ``c(r)`` the stage's radial factor (:attr:`~symsph.derivation.fourier_nd.StageSymbol.radial_factor`,
the kernel substituted):

* **a knot** ``b`` (a piece boundary of the kernel, or the support's edge, where ``c``
  drops to 0) at which the ``n``-th derivative of ``c`` is the first to jump: by
  stationary phase on the sphere ``|x| = b``, ``f^(xi) ~ |xi|^-(n+1+(d-1)/2) cos(b |xi| -
  const)``.  Derivatives in ``xi`` keep that power (they hit the cosine), so the aliases
  change ``M`` by ``phi^(n + 1 + (d-1)/2)`` times an almost-periodic function of
  ``1/phi`` (the envelope is the order);
* **the origin**: ``|x|^p`` is not smooth at 0 for odd ``p`` (a scalar stage), nor is
  ``|x|^p e_ab`` for even ``p`` (a vector stage).  The lowest such power gives
  ``f^ ~ |xi|^-(d+p)``, smooth, and each derivative in ``xi`` lowers it once: the
  scalar stage's second difference in ``k`` gives ``phi^(d+p+2)``, the vector stage's
  first difference ``phi^(d+p+1)``;
* **a theta-free constant** (the operator applied to ``u = 1``: the direct form) is not
  multiplied by ``|k|^2``: its aliases change ``M`` by ``phi^beta/|k|^2``, so the
  convergence is conditional on ``K^2 phi^beta -> 0``; its origin powers give
  ``phi^(d+p)``, and a self term that differs from the constant's value at 0 (or is
  missing) gives ``phi^d``.

``order_phi`` is the smallest exponent.  Where it is at most ``d`` the alias sum over the
reciprocal shells does not converge absolutely (the lattice-point problem of the sphere):
the exponent is then the conjectured one, to within a logarithm or ``phi^-epsilon``
(:attr:`LatticeOrders.absolutely_convergent` says which).  On the line (``d = 1``) the
rule gives the generic orders (``1/phi`` not an integer) that the Euler--Maclaurin
analysis of :mod:`symsph.derivation.asymptotics` finds in 1D; the tests compare the two
for every scheme and kernel, and fit the slopes on the 2D and 3D lattices.

The continuum's series in ``kappa = 2 pi/K`` comes from the directional averages'
series (``<cos(z e.n)> = sum_j (-1)^j Gamma(d/2) (z/2)^(2j) / (j! Gamma(j + d/2))``) and
exact radial moments of the kernel: ``order_K`` is its first power after the constant 1.

>>> from symsph.definitions.vector_schemes import DIFFERENCE
>>> from symsph.definitions.radial import member
>>> o = lattice_orders(DIFFERENCE, member("wendland_c2", 2))
>>> o.order_phi, o.order_K, o.unconditional
(7/2, 2, True)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from ..core import cache
from ..core.symbols import q
from ..definitions._integrals import integrate_q, taylor_at_zero
from ..definitions.radial import sphere_area
from ..definitions.vector_schemes import d as d_sym
from ..definitions.vector_schemes import r as r_sym
from .fourier_nd import W0, W1, W2, derive

__all__ = ["Singularity", "LatticeOrders", "lattice_orders"]

K, phi = sp.symbols("K phi", positive=True)

#: how many terms of the continuum's series in kappa^2 are computed (the first nonzero
#: one after the constant is order_K; the super-Gaussian's is the second)
_SERIES_TERMS = 4
#: the origin's powers looked for in a radial factor's Taylor series
_ORIGIN_POWERS = 24


@dataclass(frozen=True)
class Singularity:
    """One place where a stage's radial factor is not smooth, and the order it gives.

    ``stage``: index, innermost first; ``part``: ``"varying"`` (the ``k``-dependent
    factor) or ``"constant"`` (the operator on ``u = 1``); ``location``: the knot ``b``
    (``1`` is the support's edge) or ``0`` for the origin; ``derivative``: at a knot,
    the first derivative of the factor that jumps, at the origin the non-smooth power
    ``p``; ``exponent``: the power of ``phi`` it contributes; ``oscillating``: the
    contribution oscillates in ``1/phi`` (knots) or not (the origin)."""

    stage: int
    part: str
    location: sp.Expr
    derivative: int
    exponent: sp.Rational
    oscillating: bool

    def to_dict(self):
        return {
            "stage": self.stage,
            "part": self.part,
            "location": str(self.location),
            "derivative": self.derivative,
            "exponent": str(self.exponent),
            "oscillating": self.oscillating,
        }


@dataclass(frozen=True)
class LatticeOrders:
    """Orders of approximation of one (scheme, kernel) on a ``dimension``-dimensional lattice.

    ``order_phi``: the envelope order of ``M - M_0`` at fixed ``K`` (a rational number:
    half-integers in even dimensions); ``order_phi_generic`` equals it (an off-lattice
    sphere has no special spacings in 2D and 3D); ``order_K``: the first power of
    ``kappa = 2 pi/K`` in ``M_0 - 1`` (negative or zero when the continuum is not the
    Laplacian); ``condition``: ``K^2 phi^beta`` when the convergence is conditional;
    ``continuum_leading``: the leading term of ``M_0 - 1`` in ``K``; ``singularities``:
    where each exponent comes from; ``absolutely_convergent``: whether the leading alias
    sum converges absolutely (``order_phi > d``), else the exponent holds to within a
    logarithm."""

    dimension: int
    order_phi: sp.Rational | None
    order_phi_generic: sp.Rational | None
    order_K: int | None
    converges: bool
    unconditional: bool
    condition: sp.Expr | None
    continuum_leading: sp.Expr
    singularities: tuple
    absolutely_convergent: bool

    @property
    def verdict(self):
        """The convergence in words."""
        if not self.converges:
            return "does not converge to the Laplacian"
        if self.unconditional:
            return f"converges unconditionally, O(phi^{self.order_phi})"
        return f"converges if {sp.sstr(self.condition)} -> 0"

    def to_dict(self):
        return {
            "dimension": self.dimension,
            "order_phi": None if self.order_phi is None else str(self.order_phi),
            "order_phi_generic": None if self.order_phi_generic is None else str(self.order_phi_generic),
            "order_K": self.order_K,
            "converges": self.converges,
            "unconditional": self.unconditional,
            "condition": None if self.condition is None else sp.sstr(self.condition),
            "continuum_leading": sp.sstr(self.continuum_leading),
            "absolutely_convergent": self.absolutely_convergent,
            "singularities": [s.to_dict() for s in self.singularities],
            "verdict": self.verdict,
        }


def _is_zero(value):
    """Exact for rational numbers; otherwise 0 to 40 of 60 digits (the kernels' constants
    carry ``erf`` and ``exp``, which ``simplify`` would spend minutes on)."""
    value = sp.expand(value)
    if value.is_Rational:
        return value == 0
    if not value.free_symbols:
        return abs(sp.N(value, 60)) < sp.Float("1e-40", 60) * (
            1 + sum(abs(sp.N(t, 60)) for t in sp.Add.make_args(value))
        )
    return sp.simplify(value) == 0


def _substituted(expr, kernel):
    """``[(a, b, c(r))]``: a factor in ``w0, w1, w2`` with the kernel's pieces substituted."""
    out = []
    for a, b, e in kernel.pieces:
        values = {W0: e.subs(q, r_sym), W1: sp.diff(e, q).subs(q, r_sym), W2: sp.diff(e, q, 2).subs(q, r_sym)}
        # not expanded: expanding exp(-9 r^2)/(exp(-9) + c) folds the exponential into the denominator
        out.append((sp.Rational(a), sp.Rational(b), expr.xreplace(values).xreplace({d_sym: kernel.dimension})))
    return out


def _knots(pieces):
    """``[(b, n)]``: at each piece boundary ``b > 0`` (and the edge), the first derivative that jumps."""
    out = []
    for a, b, expr in pieces:
        right = next((e for a2, _, e in pieces if a2 == b), sp.Integer(0))
        jump = expr - right
        if jump == 0:
            continue
        for n in range(0, 40):
            if not _is_zero(jump.subs(r_sym, b)):
                out.append((b, n))
                break
            jump = sp.diff(jump, r_sym)
    return out


def _origin_power(pieces, parity):
    """The lowest power ``p`` of ``r`` with ``p % 2 == parity`` in the first piece's series
    at ``r = 0`` (``None``: none up to ``_ORIGIN_POWERS``, the factor is smooth there)."""
    first = next(e for a, _, e in pieces if a == 0)
    coefficients = taylor_at_zero(first.subs(r_sym, q), _ORIGIN_POWERS)
    for p in range(parity, _ORIGIN_POWERS, 2):
        if not _is_zero(coefficients[p]):
            return p
    return None


def _moment(pieces, n):
    """``int_0^1 c(r) r^n dr`` exactly."""
    return sum(integrate_q(e.subs(r_sym, q) * q**n, a, b) for a, b, e in pieces)


def _continuum_series(stages, kernel):
    """``M_0`` as ``{power of k: exact coefficient}`` (powers from -2 to ``2 _SERIES_TERMS``):
    coefficient dicts, not expressions (expanding the Gaussians' constants folds them into
    denominators that ``Poly`` cannot read)."""
    dim = kernel.dimension
    area = sphere_area(dim)
    half = sp.Rational(dim, 2)
    symbols = []
    for stage in stages:
        c = _substituted(stage.radial_factor, kernel)
        if stage.rank == 0:
            series = {0: area * _moment(_substituted(stage.constant_factor, kernel), dim - 1)}
            for j in range(1, _SERIES_TERMS + 2):
                a_j = -sp.Rational(1, 2) * (-1) ** j * sp.gamma(half) / (4**j * sp.factorial(j) * sp.gamma(j + half))
                series[2 * j] = area * a_j * _moment(c, 2 * j + dim - 1)
        else:
            series = {}
            for m in range(0, _SERIES_TERMS + 2):
                b_m = sp.gamma(half) * (-1) ** m / (2 ** (2 * m + 1) * sp.factorial(m) * sp.gamma(m + half + 1))
                series[2 * m + 1] = area * b_m * _moment(c, 2 * m + dim)
        symbols.append(series)
    lam = symbols[0]
    if len(symbols) == 2:
        # two scalar stages multiply; two vector stages (div grad, both along k) give
        # (-i g_out)(-i g_in) = -g_out g_in
        sign = 1 if stages[0].rank == 0 else -1
        lam = {}
        for p1, c1 in symbols[0].items():
            for p2, c2 in symbols[1].items():
                lam[p1 + p2] = lam.get(p1 + p2, 0) + sign * c1 * c2
    top = 2 * _SERIES_TERMS
    return {p - 2: -c for p, c in lam.items() if p - 2 <= top}


@functools.lru_cache(maxsize=128)
def _orders(key, scheme, kernel):
    stages = derive(scheme)
    dim = kernel.dimension
    half_rest = sp.Rational(dim - 1, 2)
    found = []
    for i, stage in enumerate(stages):
        c = _substituted(stage.radial_factor, kernel)
        for b, n in _knots(c):
            found.append(Singularity(i, "varying", b, n, n + 1 + half_rest, True))
        p = _origin_power(c, 1 if stage.rank == 0 else 0)
        if p is not None:
            found.append(
                Singularity(i, "varying", sp.Integer(0), p, sp.Integer(dim + p + (2 if stage.rank == 0 else 1)), False)
            )
        if stage.rank == 0 and stage.constant_factor != 0:
            const = _substituted(stage.constant_factor, kernel)
            for b, n in _knots(const):
                found.append(Singularity(i, "constant", b, n, n + 1 + half_rest, True))
            p = _origin_power(const, 1)
            if p is not None:
                found.append(Singularity(i, "constant", sp.Integer(0), p, sp.Integer(dim + p), False))
            # the b = a point: the lattice sum over x != 0 plus the declared self term
            # differs from the sum over every x by (self - const(0)) V = O(phi^d)
            at_origin = taylor_at_zero(next(e for a, _, e in const if a == 0).subs(r_sym, q), 1)[0]
            self_value = stage.self_value.subs(W2, sp.diff(kernel.pieces[0][2], q, 2).subs(q, 0))
            self_value = self_value.subs(d_sym, dim).subs(sp.Symbol("V", positive=True), 1)
            if not _is_zero(self_value - at_origin):
                found.append(Singularity(i, "constant", sp.Integer(0), 0, sp.Integer(dim), False))
    found.sort(key=lambda s: (s.exponent, s.stage, s.part, float(s.location)))
    terms = _continuum_series(stages, kernel)
    constant = terms.get(0, sp.Integer(0))
    lowest = min((p for p, cf in terms.items() if p > 0 and not _is_zero(cf)), default=None)
    if not _is_zero(terms.get(-2, sp.Integer(0))):
        order_K = -2
    elif not _is_zero(constant - 1):
        order_K = 0
    else:
        order_K = lowest
    leading = terms[order_K] if order_K not in (None, 0) else constant - 1
    continuum_leading = sp.nsimplify(leading) if leading.is_Rational else leading
    continuum_leading = continuum_leading * (2 * sp.pi / K) ** (order_K or 0) if order_K is not None else sp.Integer(0)
    order_phi = found[0].exponent if found else None
    converges = bool(order_K is not None and order_K > 0 and order_phi is not None and order_phi > 0)
    constant_terms = [s.exponent for s in found if s.part == "constant"]
    unconditional = converges and not constant_terms
    condition = K**2 * phi ** min(constant_terms) if converges and constant_terms else None
    return LatticeOrders(
        dimension=dim,
        order_phi=order_phi,
        order_phi_generic=order_phi,
        order_K=order_K,
        converges=converges,
        unconditional=unconditional,
        condition=condition,
        continuum_leading=continuum_leading,
        singularities=tuple(found),
        absolutely_convergent=bool(order_phi is not None and order_phi > dim),
    )


#: the modules whose code the lattice orders depend on (their disk-cache key)
LATTICE_ORDERS_DEPEND = (
    "symsph.derivation.poisson",
    "symsph.derivation.fourier_nd",
    "symsph.definitions.radial",
    "symsph.definitions.vector_schemes",
    "symsph.definitions._integrals",
    "symsph.definitions.kernels",
)


def lattice_orders(scheme, kernel):
    """The :class:`LatticeOrders` of a :class:`~symsph.definitions.vector_schemes.VectorScheme`
    with a :class:`~symsph.definitions.radial.RadialKernel` (its dimension is the lattice's;
    the orders do not depend on which lattice of that dimension).  Memoised, and kept in the
    disk cache (:mod:`symsph.core.cache`) keyed by the declarations and this code."""
    key = (scheme.content_key, kernel.name, kernel.dimension, tuple(map(sp.srepr, (e for _, _, e in kernel.pieces))))
    return _cached_orders(key, scheme, kernel)


@functools.lru_cache(maxsize=256)
def _cached_orders(key, scheme, kernel):
    return cache.cached(
        "lattice-orders",
        key,
        lambda: _orders(key, scheme, kernel),
        LATTICE_ORDERS_DEPEND,
        label=f"lattice-orders:{scheme.name}/{kernel.name}/{kernel.dimension}D",
    )
