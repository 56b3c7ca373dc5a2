"""The dispersion relation of one (scheme, kernel): derivation, orders, evaluators.

Everything is computed on first use and memoised; the orders analysis (the
expensive step) is also cached on disk (:mod:`symsph.cache`).

>>> import symsph
>>> d = symsph.dispersion("difference", "wendland_c2")
>>> d.order_phi, d.order_phi_generic, d.order_K, d.unconditional
(2, 2, 2, True)
>>> d.leading_term
-5*K**2*phi**2*sin(pi/K)**2/(2*pi**2)
>>> M = d.multiplier(500.0, 0.01)                # float64
>>> M_ref = d.multiplier(500.0, 0.01, precision=30)  # exact lattice sum, 30 digits
>>> bool(abs(M - float(M_ref)) < 1e-15)
True
"""

from __future__ import annotations

import functools

import sympy as sp

from ..derivation import asymptotics

from ..core import cache, validate
from ..core.settings import Memo
from ..core.values import python_value

from ..derivation import lattice
from ..definitions.kernels import kernel as get_kernel
from ..numeric.evaluator import Evaluator
from ..numeric.reference import ReferenceEvaluator
from ..definitions.schemes import scheme as get_scheme
from ..core.symbols import N, j, phi, q

__all__ = ["Dispersion", "dispersion", "orders", "orders_lookup", "ORDERS_DEPEND", "EVALUATOR_DEPEND"]

#: the modules whose code the float evaluator's tables depend on (their cache key)
EVALUATOR_DEPEND = (
    "symsph.numeric.evaluator",
    "symsph.numeric.native",
    "numeric/_kernels.c",
    "symsph.derivation.asymptotics",
    "symsph.derivation.lattice",
    "symsph.definitions._integrals",
    "symsph.definitions.kernels",
    "symsph.definitions.schemes",
)

#: the modules whose code the orders of one (scheme, kernel) depend on (their cache key)
ORDERS_DEPEND = (
    "symsph.derivation.asymptotics",
    "symsph.derivation.lattice",
    "symsph.definitions._integrals",
    "symsph.definitions.kernels",
    "symsph.definitions.schemes",
)


class Dispersion:
    """Dispersion analysis of ``scheme`` with ``kernel`` (names or objects)."""

    def __init__(self, scheme, kernel):
        self.scheme = get_scheme(scheme)
        self.kernel = get_kernel(kernel)

    def __repr__(self):
        return f"<Dispersion {self.scheme.name} x {self.kernel.name}>"

    # ---- symbolic ---------------------------------------------------------------------
    @functools.cached_property
    def lattice(self):
        """The :class:`~symsph.lattice.LatticeMultiplier` (abstract kernel ``w``)."""
        return lattice.derive(self.scheme)

    @functools.cached_property
    def concrete(self):
        """The :class:`~symsph.asymptotics.ConcreteMultiplier` (kernel substituted)."""
        return asymptotics.concretise(self.lattice, self.kernel)

    @property
    def abstract_expression(self):
        """``M(K, phi)`` as lattice sums over an abstract kernel ``w``."""
        return self.lattice.expression

    @functools.cached_property
    def expression(self):
        """``M(K, phi)`` as exact finite lattice sums with this kernel (``N = floor(1/phi)``)."""
        kern_pieces = self.kernel
        rep = {}
        for sym, ls in zip(self.lattice.symbols, self.lattice.sums):
            coeff, rest = ls.integrand.as_independent(q, as_Add=False)
            rest = rest.replace(
                lambda e: isinstance(e, lattice.KernelDerivative),
                lambda e: kern_pieces.derivative_expression(int(e.args[0])).subs(q, e.args[1]),
            )
            rep[sym] = phi * coeff * sp.Sum(rest.subs(q, j * phi), (j, 1, N))
        return self.concrete.combination.subs(rep)

    @functools.cached_property
    def continuum(self):
        """``M_0(K) = lim_{phi -> 0} M`` in closed form (an integral for non-polynomial kernels)."""
        values = {s: cs.continuum() for s, cs in zip(self.concrete.symbols, self.concrete.sums)}
        return self.concrete.combination.subs(phi, 0).subs(values)

    @property
    def continuum_transform(self):
        """``[(Phi_i, boundary_i)]``: ``L_i -> int_0^1 w Phi_i dq + boundary_i`` (abstract kernel)."""
        return asymptotics.continuum_transform(self.lattice)

    def closed_form(self, K_value=None, phi_value=None):
        """Exact closed form of ``M`` (polynomial kernels); numeric when values are given
        (both, inside the resolvable domain)."""
        if (phi_value is None) != (K_value is None):
            raise validate.DomainError("closed_form takes both phi_value and K_value, or neither")
        if phi_value is not None:
            validate.resolution(
                float(sp.N(K_value)) if isinstance(K_value, sp.Basic) else K_value,
                float(sp.N(phi_value)) if isinstance(phi_value, sp.Basic) else phi_value,
            )
        return asymptotics.closed_form(self.concrete, phi_value, K_value)

    # ---- orders -----------------------------------------------------------------------
    @property
    def orders(self):
        """:class:`~symsph.asymptotics.Orders` (cached on disk by content)."""
        return orders(self.scheme, self.kernel)

    order_phi = property(lambda self: self.orders.order_phi)
    order_phi_generic = property(lambda self: self.orders.order_phi_generic)
    order_K = property(lambda self: self.orders.order_K)
    unconditional = property(lambda self: self.orders.unconditional)
    condition = property(lambda self: self.orders.condition)
    leading_term = property(lambda self: self.orders.leading_term)

    # ---- numbers ----------------------------------------------------------------------
    @property
    def evaluator(self):
        """The float :class:`~symsph.numeric.evaluator.Evaluator` (tables cached in memory and on
        disk by content; the lookup is what a scene's step list reports)."""
        sch, kern = self.scheme, self.kernel
        return cache.cached(
            "evaluator",
            (sch.name, sch.content_key, kern.name, kern.content_key),
            lambda: Evaluator(self.concrete),
            depends=EVALUATOR_DEPEND,
            label=f"evaluator:{sch.name}/{kern.name}",
        )

    @functools.cached_property
    def _reference(self):
        return ReferenceEvaluator(self.concrete)

    def multiplier(self, K_value, phi_value, precision=None, edge="exclude"):
        """``M(K, phi)``: float64 (broadcasting), or mpmath at ``precision`` digits.
        ``edge``: whether a neighbour exactly at ``q = 1`` interacts (``"include"``, with the
        kernel's inside limits) or not (``"exclude"``); see :data:`symsph.core.validate.EDGES`.

        Inputs are checked before any work (:func:`symsph.core.validate.resolution`)."""
        Kv, ph = validate.resolution(K_value, phi_value)
        edge = validate.edge(edge)
        if precision is not None:
            validate.precision(precision)
            return self._reference.evaluate(Kv, ph, precision, "multiplier", edge)
        return python_value(self.evaluator.multiplier(Kv, ph, edge))

    def error(self, K_value, phi_value, precision=None, edge="exclude"):
        """``B = M - 1`` without cancellation: float64, or mpmath at ``precision`` digits."""
        Kv, ph = validate.resolution(K_value, phi_value)
        edge = validate.edge(edge)
        if precision is not None:
            validate.precision(precision)
            return self._reference.evaluate(Kv, ph, precision, "error", edge)
        return python_value(self.evaluator.error(Kv, ph, edge))

    @property
    def continuum_evaluator(self):
        """A float evaluator of the continuum limit only (no lattice tables: cheaper to build)."""
        sch, kern = self.scheme, self.kernel
        full = cache.lookup("evaluator", (sch.name, sch.content_key, kern.name, kern.content_key), EVALUATOR_DEPEND)
        if full[0]:
            return full[1]
        return cache.cached(
            "continuum-evaluator",
            (sch.name, sch.content_key, kern.name, kern.content_key),
            lambda: Evaluator(self.concrete, continuum_only=True),
            depends=EVALUATOR_DEPEND,
            label=f"evaluator:{sch.name}/{kern.name}",
        )

    def continuum_error(self, K_value):
        """``M_0(K) - 1``, the error left when ``phi -> 0`` (``K`` in ``(0, K_MAX]``)."""
        Kv = validate.wavelength(K_value)
        out = self.continuum_evaluator.continuum_minus_one(Kv.ravel())
        return out.reshape(Kv.shape) if Kv.ndim else float(out[0])


_memo = Memo()


def dispersion(scheme, kernel, lattice=None):
    """The (memoised) :class:`Dispersion` of ``scheme`` with ``kernel``.

    ``lattice``: ``None`` or ``"line"`` for the 1D analysis (this class); a 2D or 3D
    lattice name (:data:`symsph.LATTICES`) or :class:`~symsph.definitions.lattices.Lattice`
    gives the :class:`~symsph.analysis.lattice_dispersion.LatticeDispersion` there
    (``multiplier(K, phi, direction=..., precision=...)``, ``anisotropy``).

    Memoised by name and content: a user kernel with a built-in's expression but its own
    name gets its own object (and keeps its name)."""
    if lattice is not None and not (isinstance(lattice, str) and lattice == "line"):
        from ..definitions.lattices import lattice as get_lattice
        from ..definitions.vector_schemes import vector_scheme
        from .lattice_dispersion import LatticeDispersion

        lat = get_lattice(lattice)
        if lat.dimension > 1:
            vs, kern = vector_scheme(scheme), get_kernel(kernel)
            key = ("lattice", lat.name, lat.vectors, vs.name, vs.content_key, kern.name, kern.content_key)
            return _memo.get(key, lambda: LatticeDispersion(vs, kern, lat))
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    key = (sch.name, sch.content_key, kern.name, kern.content_key)
    value = _memo.get(key, lambda: Dispersion(sch, kern))
    return value


def _orders_parts(sch, kern):
    return (sch.name, sch.content_key, kern.name, kern.content_key)


def orders_lookup(scheme, kernel):
    """``(found, Orders)`` from the cache only (nothing is computed)."""
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    found, value = cache.lookup("orders", _orders_parts(sch, kern), ORDERS_DEPEND)
    if found:
        cache.note(f"expansion:{sch.name}/{kern.name}", False)
    return found, value


def orders(scheme, kernel, progress=None):
    """:class:`~symsph.asymptotics.Orders` of one (scheme, kernel), from cache when possible."""
    sch, kern = get_scheme(scheme), get_kernel(kernel)

    def compute():
        cm = asymptotics.concretise(lattice.derive(sch), kern)
        return asymptotics.analyse(cm, kern, progress=progress)

    return cache.cached(
        "orders", _orders_parts(sch, kern), compute, depends=ORDERS_DEPEND, label=f"expansion:{sch.name}/{kern.name}"
    )
