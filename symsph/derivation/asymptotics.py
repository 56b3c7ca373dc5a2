r"""Expansions of the lattice multiplier in ``phi`` and in ``1/K``.

Every lattice sum of :mod:`symsph.lattice` is ``L = phi sum_{j>=1} F(j phi)``
with ``F = sum A(K) T(nu kappa q) r(q)`` piecewise smooth between the kernel's
breakpoints ``b`` (``kappa = 2 pi/K``, ``T`` one of ``1, cos, sin,
sin^2(./2)``).  Summing each piece exactly with the Bernoulli-polynomial
Euler--Maclaurin formula gives

.. math::

    L = \int_0^1 F\,dq - \phi F(0^+)
        - \sum_{k\ge1} \frac{\phi^k}{k!} \sum_b B_k(x_b)\, J_b^{(k-1)}(K),
    \qquad x_b = \lceil b/\phi \rceil - b/\phi ,

where ``J_b^(n) = F^(n)(b+) - F^(n)(b-)`` (with ``F(0-) = F(1+) = 0``).
For polynomial pieces and ``k dx < 2 pi`` the series converges and is exact;
summed over ``k`` it is the closed form of ``sum_j j^n z^j`` with its
continuum pole split off (see :func:`closed_form`).  Hence:

* ``1/phi`` integer: the edge and the origin sit on the lattice (``x = 0``),
  ``B_k(0) = 0`` for odd ``k >= 3``, so jumps in *even* derivatives of ``F``
  drop out and the order is set by the first *odd* derivative that jumps.
  Interior breakpoints ``b = r/s`` sit at ``x_b`` that depend on ``N mod s``.
* ``1/phi`` not an integer: ``x_1`` is arbitrary and even-derivative jumps
  at the edge contribute, so ``order_phi_generic`` can be one less.
* ``phi -> 0`` leaves the continuum transform ``M_0(K)``; its Taylor series in
  ``kappa = 2 pi/K`` gives ``order_K``.
* The coefficients grow like ``K^a_k`` as ``K -> oo``: ``a_k > 0`` makes the
  convergence conditional (``K^a phi^k -> 0``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import mpmath
import sympy as sp

from . import lattice
from ..core.values import deprecated
from ..core.errors import SchemeError
from ..definitions.kernels import Kernel
from .lattice import KernelDerivative
from ..definitions._integrals import derivatives_at, integral_or_number, integrate_q, numeric_moments
from ..core.symbols import K, kappa, phi, q

__all__ = [
    "Term",
    "ConcreteTerm",
    "ConcreteSum",
    "ConcreteMultiplier",
    "concretise",
    "trig_derivative",
    "Orders",
    "LatticeOrders",
    "analyse",
    "lattice_orders",
    "closed_form",
    "continuum_transform",
]

_X = sp.Symbol("x")  # fractional lattice offset
_Y = sp.Symbol("y")


def trig_derivative(kind, l, y):
    """``d^l T / dy^l`` at ``y`` for ``T`` = 1, cos, sin or sin^2(y/2)."""
    if kind == "one":
        return sp.Integer(1 if l == 0 else 0)
    if kind == "cos":
        return sp.cos(y + l * sp.pi / 2)
    if kind == "sin":
        return sp.sin(y + l * sp.pi / 2)
    if l == 0:
        return sp.sin(y / 2) ** 2
    return -sp.cos(y + l * sp.pi / 2) / 2


@dataclass(frozen=True)
class Term:
    """``prefactor(K) * T(nu * 2 pi q / K) * radial(q)``."""

    prefactor: sp.Expr
    kind: str
    nu: int
    radial: sp.Expr


def _classify_trig(factor):
    """``(kind, nu)`` of a trigonometric factor in ``q``, or ``None``."""
    base, power = factor.as_base_exp()
    if isinstance(base, (sp.sin, sp.cos)):
        nu = sp.simplify(base.args[0] / (2 * sp.pi * q / K))
        if isinstance(base, sp.sin) and power == 2:
            nu2 = 2 * nu
            if nu2.is_integer and nu2 > 0:
                return "sin2", int(nu2)
        if power == 1 and nu.is_integer and nu > 0:
            return ("sin" if isinstance(base, sp.sin) else "cos"), int(nu)
    return None


def decompose(F):
    """Split a lattice integrand into :class:`Term` objects."""
    grouped = {}
    for term in sp.Add.make_args(sp.expand(F, trig=False)):
        pref, kind, nu, radial = sp.Integer(1), "one", 0, sp.Integer(1)
        for factor in sp.Mul.make_args(term):
            if not factor.has(q):
                pref *= factor
                continue
            if factor.has(K):
                cls = _classify_trig(factor)
                if cls is None or kind != "one":
                    raise SchemeError(f"lattice integrand term {term} is not of the form A(K) T(nu 2 pi q/K) r(q)")
                kind, nu = cls
            else:
                radial *= factor
        key = (pref, kind, nu)
        grouped[key] = grouped.get(key, 0) + radial
    return tuple(Term(p, kd, nu, sp.factor_terms(r)) for (p, kd, nu), r in grouped.items())


def _limit_at(expr, point):
    value = expr.subs(q, point)
    if value.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
        value = sp.limit(expr, q, point, "+")
    return value


@dataclass(frozen=True)
class ConcreteTerm:
    """A :class:`Term` with the kernel substituted: ``r(q)`` on each kernel piece."""

    prefactor: sp.Expr
    kind: str
    nu: int
    pieces: tuple  # ((a, b, r_i(q)), ...)

    @property
    def polynomial(self):
        return all(r.is_polynomial(q) for _, _, r in self.pieces)

    @property
    def degree(self):
        return max(sp.degree(r, q) if r != 0 else 0 for _, _, r in self.pieces) if self.polynomial else None

    @property
    def breakpoints(self):
        return tuple([self.pieces[0][0]] + [p[1] for p in self.pieces])

    @functools.cached_property
    def origin_value(self):
        return _limit_at(self.pieces[0][2], self.pieces[0][0])

    def jumps(self, m_max):
        """``{b: ([r^(m)]_b for m = 0..m_max)}`` (right minus left limits)."""
        cache = self.__dict__.setdefault("_jump_cache", {})
        if m_max not in cache:
            derivs = []
            for a, b, r in self.pieces:
                left = derivatives_at(r, a, m_max)
                right = derivatives_at(r, b, m_max)
                for vals, point in ((left, a), (right, b)):
                    if any(v.has(sp.nan, sp.zoo, sp.oo, -sp.oo) for v in vals):
                        # removable singularity at the endpoint (e.g. w'(q)/q at q = 0)
                        vals[:] = [_limit_at(sp.diff(r, q, m), point) for m in range(m_max + 1)]
                derivs.append((left, right))
            out = {}
            bps = self.breakpoints
            for i, bp in enumerate(bps):
                right = derivs[i][0] if i < len(self.pieces) else [0] * (m_max + 1)
                left = derivs[i - 1][1] if i > 0 else [0] * (m_max + 1)
                vals = [sp.nsimplify(r - l) if self.polynomial else sp.expand(r - l) for r, l in zip(right, left)]
                out[bp] = tuple(vals)
            cache[m_max] = out
        return cache[m_max]

    def jump_of_F(self, b, n, m_max=None):
        """``[F^(n)]_b`` of this term as a function of ``K``."""
        jumps = self.jumps(max(n, m_max or 0))[b]
        omega = self.nu * 2 * sp.pi / K
        y = omega * b
        total = 0
        for m in range(n + 1):
            if jumps[m] != 0:
                total += sp.binomial(n, m) * jumps[m] * omega ** (n - m) * trig_derivative(self.kind, n - m, y)
        return self.prefactor * total

    def continuum(self):
        """``int_0^1 A T r dq`` in closed form (polynomial pieces) or as an ``Integral``."""
        total = 0
        for a, b, r in self.pieces:
            if r == 0:
                continue
            if self.kind != "one" and not r.is_polynomial(q):
                omega = self.nu * 2 * sp.pi / K
                total += sp.Integral(r * trig_derivative(self.kind, 0, omega * q), (q, a, b))
            else:
                total += _piece_integral(self.kind, self.nu, r, a, b)
        return self.prefactor * total

    def moment(self, p):
        """``int_0^1 q^p r(q) dq`` (cached): exact where a closed form is found without a
        general search, otherwise (a regularised term times a Gaussian) a 60-digit number
        (see :func:`~symsph.definitions._integrals.integral_or_number`)."""
        cache = self.__dict__.setdefault("_moment_cache", {})
        if p not in cache:
            cache[p] = sum((integral_or_number(q**p * r, a, b) for a, b, r in self.pieces if r != 0), sp.Integer(0))
        return cache[p]

    def numeric_moments(self, p_max, dps):
        """``[int_0^1 q^p r dq for p <= p_max]`` as mpmath numbers (cached per precision)."""
        cache = self.__dict__.setdefault("_numeric_moment_cache", {})
        have = cache.get(dps)
        if have is None or len(have) <= p_max:
            total = [mpmath.mpf(0)] * (p_max + 1)
            for a, b, r in self.pieces:
                if r != 0:
                    for i, v in enumerate(numeric_moments(r, a, b, p_max, dps)):
                        total[i] += v
            cache[dps] = have = total
        return have

    def prefactor_power(self):
        """``(c, s)`` with ``prefactor = c K^s``."""
        c, s_ = sp.sympify(self.prefactor).as_coeff_exponent(K)
        if c.has(K):
            raise SchemeError(f"prefactor {self.prefactor} is not a power of K")
        return c, int(s_)

    def kappa_coefficients(self, order):
        """``{p: c_p}`` with ``int A T(nu kappa q) r dq = sum_p c_p kappa^p`` up to ``kappa**order``
        (exact: Taylor coefficients of ``T`` times exact moments; ``A = c K^s = c (2 pi/kappa)^s``)."""
        c, s_ = self.prefactor_power()
        pre = c * (2 * sp.pi) ** s_
        out = {}
        for n in range(0, order + s_ + 1):
            t = trig_derivative(self.kind, n, 0)
            if t == 0:
                continue
            out[n - s_] = pre * t * sp.Integer(self.nu) ** n / sp.factorial(n) * self.moment(n)
        return out

    def kappa_series(self, order):
        """Taylor series of ``int A T r dq`` in ``kappa`` up to ``kappa**order`` (exact)."""
        return sp.Add(*[v * kappa**p for p, v in self.kappa_coefficients(order).items()])

    def continuum_mp(self, Kv):
        """``int A T(nu 2 pi q/K) r dq`` at the working precision, from the Taylor series of
        ``T`` and cached high-precision moments (``kappa nu <= 8``: at most a digit lost)."""
        c, s_ = self.prefactor_power()
        kap = 2 * mpmath.pi / Kv
        y = self.nu * kap
        if y > 8:
            raise SchemeError("continuum_mp is meant for kappa nu <= 8")
        dps = mpmath.mp.dps
        p_max = 40
        while p_max < 400 and (y**p_max / mpmath.factorial(p_max)) > mpmath.mpf(10) ** (-dps - 5):
            p_max += 20
        moments = self.numeric_moments(p_max, dps + 20)
        total, power = mpmath.mpf(0), mpmath.mpf(1)
        for n in range(p_max + 1):
            t = _trig0(self.kind, n)
            if t:
                total += t * power * moments[n] / mpmath.factorial(n)
            power *= y
        return mpmath.mpf(sp.N(c, dps + 5)) * Kv**s_ * total


def _trig0(kind, n):
    """``T^(n)(0)`` as a small number: 1, cos, sin, sin^2(y/2)."""
    if kind == "one":
        return 1 if n == 0 else 0
    if kind == "cos":
        return (1, 0, -1, 0)[n % 4]
    if kind == "sin":
        return (0, 1, 0, -1)[n % 4]
    if n == 0:
        return 0
    return (-0.5, 0, 0.5, 0)[n % 4]


@dataclass(frozen=True)
class ConcreteSum:
    """A lattice sum with the kernel substituted."""

    terms: tuple

    @property
    def breakpoints(self):
        return self.terms[0].breakpoints

    @property
    def polynomial(self):
        return all(t.polynomial for t in self.terms)

    @functools.cached_property
    def origin_value(self):
        """``F(0+)``."""
        return sum(t.prefactor * trig_derivative(t.kind, 0, 0) * t.origin_value for t in self.terms)

    def em_coefficient(self, k, offsets, bernoulli=sp.bernoulli):
        """Coefficient of ``phi^k`` in ``L - int F``; ``offsets`` maps breakpoint -> ``x_b``."""
        total = -self.origin_value if k == 1 else sp.Integer(0)
        for b in self.breakpoints:
            jump = sum(t.jump_of_F(b, k - 1) for t in self.terms)
            if jump != 0:
                total -= bernoulli(k, offsets[b]) * jump / sp.factorial(k)
        return total

    def continuum(self):
        return sum(t.continuum() for t in self.terms)

    def kappa_series(self, order):
        return sp.expand(sum(t.kappa_series(order) for t in self.terms))

    @functools.cached_property
    def edge_value(self):
        """``F(1-)`` as an expression in ``K``: the summand of a neighbour exactly at the edge
        ``q = 1`` with the kernel's inside limits (0 unless the kernel's terms do not vanish
        there, as for the truncated Gaussians).  ``edge="include"`` adds ``phi F(1-)`` to the
        lattice sum on integer lattices."""
        total = sp.Integer(0)
        for t in self.terms:
            a, b, r = t.pieces[-1]
            if b != 1 or r == 0:
                continue
            inside = _limit_at(r, b) if r.has(q) else r
            if inside != 0:
                total += t.prefactor * trig_derivative(t.kind, 0, t.nu * 2 * sp.pi / K) * inside
        return sp.expand(total)

    def integrand_pieces(self):
        """``((a, b, F_i(q, K)), ...)``: the full integrand on each kernel piece."""
        out = []
        for i, (a, b, _) in enumerate(self.terms[0].pieces):
            expr = sum(
                t.prefactor * trig_derivative(t.kind, 0, t.nu * 2 * sp.pi * q / K) * t.pieces[i][2] for t in self.terms
            )
            out.append((a, b, expr))
        return tuple(out)


@dataclass(frozen=True)
class ConcreteMultiplier:
    """``M = combination(phi, K, L_i)`` for one (scheme, kernel)."""

    scheme: str
    kernel: str
    combination: sp.Expr
    symbols: tuple
    sums: tuple

    @property
    def breakpoints(self):
        return self.sums[0].breakpoints

    @property
    def residue_modulus(self):
        """``lcm`` of the denominators of the interior breakpoints."""
        dens = [sp.Rational(b).q for b in self.breakpoints[1:-1]]
        return int(functools.reduce(sp.ilcm, dens, 1))

    @property
    def polynomial(self):
        return all(s.polynomial for s in self.sums)


def _on_half_line(expr):
    """``expr`` with ``|q| = q``: the pieces live on ``q >= 0`` (a regulariser ``r + eps h`` is
    declared with ``Abs(x_ab)``; left in, its derivative ``sign(q)`` would be 0 at ``q = 0``)."""
    if not expr.has(sp.Abs):
        return expr
    q_nonneg = sp.Symbol(q.name, nonnegative=True)
    return expr.xreplace({q: q_nonneg}).xreplace({q_nonneg: q})


def concretise(multiplier, kern: Kernel):
    """Substitute a kernel into a :class:`~symsph.lattice.LatticeMultiplier`."""
    sums = []
    for ls in multiplier.sums:
        terms = []
        for term in decompose(ls.integrand):
            pieces = []
            for a, b, e in kern.pieces:
                r = _on_half_line(lattice.concrete_integrand(term.radial, e))
                r = sp.cancel(r) if kern.is_polynomial else r
                pieces.append((a, b, sp.expand(r) if r.is_polynomial(q) else r))
            terms.append(ConcreteTerm(term.prefactor, term.kind, term.nu, tuple(pieces)))
        sums.append(ConcreteSum(tuple(terms)))
    first = kern.pieces[0].expr
    combination = multiplier.combination.replace(
        lambda e: isinstance(e, KernelDerivative), lambda e: _limit_at(sp.diff(first, q, int(e.args[0])), e.args[1])
    )
    return ConcreteMultiplier(multiplier.scheme, kern.name, sp.expand(combination), multiplier.symbols, tuple(sums))


# ---- orders ------------------------------------------------------------------------------


def _integer_offsets(bps, residue, modulus):
    """``x_b`` for ``1/phi = N`` with ``N = residue (mod modulus)``."""
    n = residue + modulus  # only N mod the denominators matters
    return {b: sp.ceiling(b * n) - b * n for b in bps}


def _generic_offsets(bps, residue, modulus, f):
    n = residue + modulus
    return {b: mpmath.ceil(mpmath.mpf(b.p) / b.q * (n + f)) - mpmath.mpf(b.p) / b.q * (n + f) for b in bps}


_TEST_K = ("3.3", "17.9", "230.7")
_GENERIC_F = (lambda: (mpmath.sqrt(2) - 1) / 2, lambda: (mpmath.sqrt(5) - 1) / 2, lambda: mpmath.pi - 3)
K_MAX_ORDER = 24


class _Expansion:
    """``M = sum_k C_k phi^k`` with ``L_i = I_i + sum_k c_{i,k} phi^k``, built on demand.

    The combination is a polynomial in ``phi`` and the ``L_i``; the coefficient of
    ``phi^k`` is a polynomial in the placeholders ``I_i`` (continuum values) and
    ``c_{i,k}`` (Euler--Maclaurin coefficients), computed only for the ``k`` asked for.
    """

    def __init__(self, cm):
        self.cm = cm
        n = len(cm.symbols)
        self.I_syms = tuple(sp.Symbol(f"I_{i}") for i in range(n))
        self._monomials = sp.Poly(cm.combination, phi, *cm.symbols).terms()
        self._power = {}
        self._coefficients = {}

    def c_sym(self, i, k):
        return self.I_syms[i] if k == 0 else sp.Symbol(f"c_{i}_{k}")

    def _power_coefficient(self, i, b, k):
        """Coefficient of ``phi^k`` in ``L_i^b`` (memoised convolution)."""
        if b == 0:
            return sp.Integer(1 if k == 0 else 0)
        if b == 1:
            return self.c_sym(i, k)
        key = (i, b, k)
        if key not in self._power:
            self._power[key] = sp.expand(
                sum(self._power_coefficient(i, b - 1, m) * self.c_sym(i, k - m) for m in range(k + 1))
            )
        return self._power[key]

    def _product_coefficient(self, powers, k):
        """Coefficient of ``phi^k`` in ``prod_i L_i^{powers[i]}``."""
        active = [(i, b) for i, b in enumerate(powers) if b]
        if not active:
            return sp.Integer(1 if k == 0 else 0)
        (i, b), rest = active[0], [p if j != active[0][0] else 0 for j, p in enumerate(powers)]
        return sp.expand(
            sum(self._power_coefficient(i, b, m) * self._product_coefficient(rest, k - m) for m in range(k + 1))
        )

    def coefficient_placeholders(self, k):
        """``C_k`` as a polynomial in ``I_i`` and ``c_{i,k}``."""
        if k not in self._coefficients:
            total = sp.Integer(0)
            for exps, coeff in self._monomials:
                a, powers = exps[0], exps[1:]
                if a <= k:
                    total += coeff * self._product_coefficient(powers, k - a)
            self._coefficients[k] = sp.expand(total)
        return self._coefficients[k]

    def placeholders(self, k):
        """``{symbol: (i, kk)}`` of the placeholders in ``C_k``."""
        out = {}
        for sym in self.coefficient_placeholders(k).free_symbols:
            name = sym.name
            if name.startswith("I_"):
                out[sym] = (int(name[2:]), 0)
            elif name.startswith("c_"):
                _, i, kk = name.split("_")
                out[sym] = (int(i), int(kk))
        return out

    def coefficient(self, k, offsets, bernoulli=sp.bernoulli, continuum=None):
        """``C_k(K)`` for given offsets; continuum values left as ``I_i`` unless ``continuum``
        maps ``i`` to an expression."""
        expr = self.coefficient_placeholders(k)
        rep = {}
        for sym, (i, kk) in self.placeholders(k).items():
            if kk:
                rep[sym] = self.cm.sums[i].em_coefficient(kk, offsets, bernoulli)
            elif continuum is not None:
                rep[sym] = continuum(i)
        return expr.xreplace(rep)


class _Numerics:
    """Memoised mpmath evaluation of expansion coefficients.

    A coefficient is declared zero when its values at 50 and 100 digits do not
    agree (a true value agrees to ~45 digits; rounding noise does not): the
    probabilistic identity test that replaces an expensive ``simplify``.
    """

    def __init__(self, exp_obj):
        self.exp, self.cm = exp_obj, exp_obj.cm
        self._fn, self._I = {}, {}

    def _lambdified(self, key, expr):
        if key not in self._fn:
            syms = sorted(expr.free_symbols, key=str)
            self._fn[key] = (syms, sp.lambdify(syms, expr, "mpmath"))
        return self._fn[key]

    def I(self, Kv):
        key = (str(Kv), mpmath.mp.dps)
        if key not in self._I:
            self._I[key] = [sum(t.continuum_mp(Kv) for t in s.terms) for s in self.cm.sums]
        return self._I[key]

    def em(self, i, k, offsets, Kv):
        csum = self.cm.sums[i]
        total = mpmath.mpf(0)
        if k == 1:
            syms, f = self._lambdified(("origin", i), sp.sympify(csum.origin_value))
            total -= f(*[Kv for _ in syms])
        for b in csum.breakpoints:
            key = ("jump", i, b, k)
            if key not in self._fn:
                self._lambdified(key, sp.sympify(sum(t.jump_of_F(b, k - 1) for t in csum.terms)))
            syms, f = self._fn[key]
            if not syms and f() == 0:
                continue
            total -= mpmath.bernpoly(k, offsets[b]) * f(*[Kv for _ in syms]) / mpmath.factorial(k)
        return total

    def coefficient(self, k, offsets_of, Kv):
        expr = self.exp.coefficient_placeholders(k)
        Ivals = self.I(Kv) if any(kk == 0 for _, kk in self.exp.placeholders(k).values()) else None
        offsets = offsets_of()
        env = {"K": Kv}
        for sym, (i, kk) in self.exp.placeholders(k).items():
            env[sym.name] = Ivals[i] if kk == 0 else self.em(i, kk, offsets, Kv)
        syms, f = self._lambdified(("coef", k), expr)
        return f(*[env[str(s)] for s in syms])

    def nonzero(self, k, offsets_of, Kv):
        with mpmath.workdps(50):
            v1 = self.coefficient(k, offsets_of, mpmath.mpf(Kv))
        with mpmath.workdps(100):
            v2 = self.coefficient(k, offsets_of, mpmath.mpf(Kv))
        return abs(v2) > mpmath.mpf(10) ** -90 and abs(v1 - v2) <= mpmath.mpf(10) ** -20 * abs(v2), v2


@dataclass(frozen=True)
class Orders:
    """Orders of approximation of one (scheme, kernel) as plain data (SymPy objects and numbers).

    ``order_phi_by_residue`` and ``leading_term_by_residue`` are keyed by ``N mod
    residue_modulus`` (integers).  ``condition`` is the quantity that must tend to 0
    for convergence (``None`` when unconditional or divergent); :attr:`verdict` says
    it in words.  :meth:`to_dict` renders everything as JSON-ready strings.
    """

    scheme: str
    kernel: str
    order_phi: int | None
    order_phi_by_residue: dict
    residue_modulus: int
    order_phi_generic: int | None
    order_K: int | None
    converges: bool
    unconditional: bool
    condition: sp.Expr | None
    leading_term: sp.Expr
    leading_term_by_residue: dict
    leading_term_large_K: sp.Expr
    leading_term_large_K_by_residue: dict
    leading_term_generic: sp.Expr
    leading_term_generic_readable: sp.Expr
    leading_term_K: sp.Expr
    continuum_bias: sp.Expr | None
    growth_exponents: dict
    smoothness: object
    edge_smoothness: object
    kernel_order: object

    @property
    def verdict(self):
        """Convergence in words: unconditional, the condition, or why it does not converge."""
        if self.unconditional:
            return "unconditional"
        if self.order_phi is None and self.continuum_bias is not None and self.continuum_bias == -1:
            return "does not converge: M = 0 identically (the operator vanishes with this kernel)"
        if self.converges:
            return f"{sp.sstr(self.condition)} -> 0"
        if self.order_K is not None and self.order_K < 0:
            return f"does not converge: the continuum limit grows like K**{-self.order_K}"
        if self.continuum_bias is not None:
            return "does not converge: the continuum limit keeps a bias as K -> oo"
        return "does not converge"

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("Orders.as_record()", "Orders.to_dict()")
        return self.to_dict()

    def to_dict(self):
        """JSON-ready record (exact expressions as strings; LaTeX alongside)."""

        def plain(v):
            if isinstance(v, float) and math.isinf(v):
                return "inf"
            return v

        return {
            "scheme": self.scheme,
            "kernel": self.kernel,
            "order_phi": self.order_phi,
            "order_phi_by_residue": {str(r): v for r, v in self.order_phi_by_residue.items()},
            "residue_modulus": self.residue_modulus,
            "order_phi_generic": self.order_phi_generic,
            "order_K": self.order_K,
            "converges": self.converges,
            "unconditional": self.unconditional,
            "condition": self.verdict if not self.unconditional else None,
            "leading_term": sp.sstr(self.leading_term),
            "leading_term_latex": sp.latex(self.leading_term),
            "leading_term_by_residue": {str(r): sp.sstr(e) for r, e in self.leading_term_by_residue.items()},
            "leading_term_large_K": sp.sstr(self.leading_term_large_K),
            "leading_term_large_K_by_residue": {
                str(r): sp.sstr(e) for r, e in self.leading_term_large_K_by_residue.items()
            },
            "leading_term_generic": sp.sstr(self.leading_term_generic),
            "leading_term_generic_latex": sp.latex(self.leading_term_generic_readable),
            "leading_term_K": sp.sstr(self.leading_term_K),
            "leading_term_K_latex": sp.latex(self.leading_term_K),
            "continuum_bias": None if self.continuum_bias is None else sp.sstr(self.continuum_bias),
            "growth_exponents": {str(k): v for k, v in self.growth_exponents.items()},
            "smoothness": plain(self.smoothness),
            "edge_smoothness": plain(self.edge_smoothness),
            "kernel_order": plain(self.kernel_order),
        }


class BernoulliB(sp.Function):
    """Unevaluated Bernoulli polynomial ``B_k(x)`` (for readable generic leading terms)."""

    nargs = 2

    @classmethod
    def eval(cls, k, x):
        if x.is_Number:
            return sp.bernoulli(k, x)

    def _latex(self, printer, exp=None):
        k, x = self.args
        s = r"B_{%s}\left(%s\right)" % (printer._print(k), printer._print(x))
        return s if exp is None else r"%s^{%s}" % (s, exp)

    def _sympystr(self, printer):
        return "B_%s(%s)" % (printer._print(self.args[0]), printer._print(self.args[1]))


def _bernoulli_poly(k, x):
    """``B_k(x)`` as an explicit polynomial in ``x`` (any expression)."""
    t = sp.Dummy("t")
    return sp.bernoulli(k, t).subs(t, x)


def offset_symbols(bps):
    """``{b: x_b}`` with ``x_b = ceiling(b/phi) - b/phi`` the lattice offset at breakpoint ``b``."""
    return {b: sp.Symbol("x_{%s}" % sp.Rational(b), nonnegative=True) for b in bps}


def _by_residue(values, modulus):
    """One expression if every residue agrees, else a ``Piecewise`` in ``N mod modulus``."""
    from ..core.symbols import N as Nsym

    if len(set(map(sp.srepr, values.values()))) == 1:
        return next(iter(values.values()))
    return sp.Piecewise(*[(v, sp.Eq(sp.Mod(Nsym, modulus), r)) for r, v in values.items()], (sp.nan, True))


@dataclass(frozen=True)
class LatticeOrders:
    """The ``phi`` part of :class:`Orders` alone: orders per residue class of ``N = 1/phi``
    (integer), the generic order, and the exact leading term of every residue class at
    its own order (:class:`Orders` keeps those of the lowest order only).

    ``generic_samples`` maps ``(1/phi, K)`` (strings of the sample points asked for) to the
    coefficient of ``phi^order_phi_generic`` there (50 digits): a caller that combines
    several lattice sums (the sound analysis) tests their generic leading terms for
    cancellation with these, as it tests the residues' exact leading terms."""

    order_phi: int | None
    order_phi_by_residue: dict
    residue_modulus: int
    order_phi_generic: int | None
    leading_term_by_residue: dict
    generic_samples: dict = field(default_factory=dict)


def lattice_orders(cm: ConcreteMultiplier, progress=None, generic_samples=()) -> LatticeOrders:
    """Orders in ``phi`` and the leading lattice terms, without the continuum's ``1/K``
    series (which needs every exact moment: minutes for a regularised integrand on the
    pieces of a spline kernel, and not needed by callers that expand the continuum
    themselves, such as the sound analysis).  ``generic_samples``: ``(1/phi, K)`` pairs
    (non-integer ``1/phi``, as strings) at which the generic leading coefficient is
    evaluated (:attr:`LatticeOrders.generic_samples`)."""
    return _lattice_part(cm, _Expansion(cm), progress, every_residue=True, generic_samples=generic_samples)


def _lattice_part(cm, exp_obj, progress, every_residue=False, generic_samples=()):
    bps = cm.breakpoints
    L = cm.residue_modulus
    k_max = K_MAX_ORDER
    num = _Numerics(exp_obj)

    def integer(rho):
        return lambda: {b: mpmath.mpf(v.p) / v.q for b, v in _integer_offsets(bps, rho, L).items()}

    def generic(rho, fgen):
        return lambda: _generic_offsets(bps, rho, L, fgen())

    # integer 1/phi, per residue class of N
    by_residue = {}
    for rho in range(L):
        by_residue[rho] = None
        for k in range(1, k_max + 1):
            if progress:
                progress(f"{cm.scheme}/{cm.kernel}: phi^{k}, N mod {L} = {rho}")
            if any(num.nonzero(k, integer(rho), Kv)[0] for Kv in _TEST_K):
                by_residue[rho] = k
                break
    orders = [v for v in by_residue.values() if v is not None]
    order_phi = min(orders) if orders else None
    # generic 1/phi (a lower order than the integer one needs only be looked for below it)
    order_generic = None
    for k in range(1, k_max + 1):
        if any(
            num.nonzero(k, generic(rho, fgen), Kv)[0] for rho in range(L) for fgen in _GENERIC_F for Kv in _TEST_K[1:]
        ):
            order_generic = k
            break
    # leading term of every residue class at its own order (or of the lowest ones only, all
    # that analyse reports), integer 1/phi (exact in K)
    leading_by_residue = {}
    for rho, kk in by_residue.items():
        if kk is not None and (every_residue or kk == order_phi):
            offs = _integer_offsets(bps, rho, L)
            expr = exp_obj.coefficient(kk, offs, continuum=lambda i: cm.sums[i].continuum())
            leading_by_residue[rho] = _tidy(expr) * phi**kk
    samples = {}
    if order_generic is not None:
        for inv_phi, Kv in generic_samples:
            with mpmath.workdps(50):
                x = mpmath.mpf(inv_phi)
                offsets = {b: mpmath.ceil(mpmath.mpf(b.p) / b.q * x) - mpmath.mpf(b.p) / b.q * x for b in bps}
                samples[(inv_phi, Kv)] = num.coefficient(order_generic, lambda: offsets, mpmath.mpf(Kv))
    return LatticeOrders(order_phi, dict(by_residue), L, order_generic, leading_by_residue, samples)


def analyse(cm: ConcreteMultiplier, kern: Kernel, progress=None) -> Orders:
    """Orders of approximation, leading terms and the convergence verdict."""
    bps = cm.breakpoints
    L = cm.residue_modulus
    k_max = K_MAX_ORDER
    exp_obj = _Expansion(cm)
    lat = _lattice_part(cm, exp_obj, progress)
    by_residue, order_phi, order_generic = lat.order_phi_by_residue, lat.order_phi, lat.order_phi_generic
    lowest = [rho for rho, k in by_residue.items() if k == order_phi] if order_phi is not None else []
    leading_by_residue = {rho: lat.leading_term_by_residue[rho] for rho in lowest}
    # exact large-K behaviour c K^a of each coefficient: a > 0 means conditional convergence
    growth, large_K = {}, {}
    for k in range(order_phi or 1, min(k_max, (order_phi or 1) + 4) + 1) if order_phi else ():
        exps = {}
        for rho in range(L):
            lead = _large_K_leading(exp_obj, cm, _integer_offsets(bps, rho, L), k)
            if lead is not None:
                exps[rho] = lead[1]
                if k == order_phi and rho in lowest:
                    large_K[rho] = lead[0] * K ** lead[1] * phi**k
        if exps:
            growth[k] = max(exps.values())
    leading = _by_residue(leading_by_residue, L) if order_phi else sp.Integer(0)
    large = _by_residue(large_K, L) if large_K else sp.Integer(0)
    # generic leading term with symbolic offsets x_b = ceiling(b/phi) - b/phi
    generic_term, generic_readable = sp.Integer(0), sp.Integer(0)
    if order_generic:
        syms = offset_symbols(bps)
        expr = exp_obj.coefficient(order_generic, syms, BernoulliB, continuum=lambda i: cm.sums[i].continuum())
        expr = expr.subs({syms[0]: 0})  # the origin is always a lattice point
        generic_readable = (
            sp.factor_terms(sp.collect(sp.expand(expr), list(expr.atoms(BernoulliB)))) * phi**order_generic
        )
        explicit = generic_readable.replace(
            lambda e: isinstance(e, BernoulliB), lambda e: _bernoulli_poly(int(e.args[0]), e.args[1])
        )
        generic_term = explicit.subs({syms[b]: sp.ceiling(b / phi) - b / phi for b in bps})
    # continuum: 1/K expansion
    order_K, lead_K, bias = _continuum_order(cm, exp_obj)
    max_growth = max(growth.values()) if growth else 0
    converges = order_K is not None and order_K > 0 and order_phi is not None
    unconditional = converges and max_growth <= 0
    condition = None
    if converges and not unconditional:
        k_star = max(growth, key=lambda kk: (growth[kk] / kk, -kk))
        condition = K ** growth[k_star] * phi**k_star
    return Orders(
        scheme=cm.scheme,
        kernel=cm.kernel,
        order_phi=order_phi,
        order_phi_by_residue=dict(by_residue),
        residue_modulus=L,
        order_phi_generic=order_generic,
        order_K=order_K,
        converges=converges,
        unconditional=unconditional,
        condition=condition,
        leading_term=leading,
        leading_term_by_residue=leading_by_residue,
        leading_term_large_K=large,
        leading_term_large_K_by_residue=large_K,
        leading_term_generic=generic_term,
        leading_term_generic_readable=generic_readable,
        leading_term_K=lead_K,
        continuum_bias=bias,
        growth_exponents=growth,
        smoothness=kern.smoothness,
        edge_smoothness=kern.edge_smoothness,
        kernel_order=kern.order,
    )


def _tidy(expr):
    """A readable exact form (targeted rewrites only: ``simplify`` can take minutes)."""
    expr = sp.expand(expr)
    expr = sp.collect(expr, [sp.sin(sp.pi / K) ** 2], evaluate=True) if expr.has(sp.sin) else expr
    return sp.factor_terms(expr)


# ---- exact Laurent series in kappa = 2 pi / K ---------------------------------------------


def _is_zero(c):
    c = sp.expand(c)
    if c == 0:
        return True
    value = sp.N(c, 60)
    return value == 0 or abs(value) < 1e-45


class _Series:
    """A truncated Laurent series ``sum c_p kappa^p``, exact for every ``p < valid``."""

    __slots__ = ("c", "valid")

    def __init__(self, coeffs, valid):
        self.c = {p: v for p, v in coeffs.items() if v != 0}
        self.valid = valid

    def low(self):
        return min(self.c) if self.c else self.valid

    def __add__(self, other):
        out = dict(self.c)
        for p, v in other.c.items():
            out[p] = out.get(p, 0) + v
        valid = min(self.valid, other.valid)
        return _Series({p: v for p, v in out.items() if p < valid}, valid)

    def __mul__(self, other):
        valid = min(self.valid + other.low(), other.valid + self.low())
        out = {}
        for p, v in self.c.items():
            for r, w in other.c.items():
                if p + r < valid:
                    out[p + r] = out.get(p + r, 0) + v * w
        return _Series(out, valid)

    def leading(self):
        """``(c, p)`` of the lowest nonzero exact power, or ``None`` if none is known."""
        for p in sorted(self.c):
            if p < self.valid and not _is_zero(self.c[p]):
                return sp.expand(self.c[p]), p
        return None


def _kappa_series(expr, depth):
    """``expr`` (in ``kappa``, after ``K -> 2 pi / kappa``) as a :class:`_Series` with about
    ``depth`` exact orders beyond the lowest power of each elementary factor."""
    if not expr.has(kappa):
        return _Series({0: expr}, math.inf)
    if expr == kappa:
        return _Series({1: sp.Integer(1)}, math.inf)
    if expr.is_Add:
        out = _Series({}, math.inf)
        for a in expr.args:
            out = out + _kappa_series(a, depth)
        return out
    if expr.is_Mul:
        out = _Series({0: sp.Integer(1)}, math.inf)
        for a in expr.args:
            out = out * _kappa_series(a, depth)
        return out
    if expr.is_Pow and expr.exp.is_Integer:
        base, n = expr.base, int(expr.exp)
        if base == kappa:
            return _Series({n: sp.Integer(1)}, math.inf)
        s = _kappa_series(base, depth)
        if n < 0:
            s, n = _reciprocal(s, depth), -n
        out = _Series({0: sp.Integer(1)}, math.inf)
        for _ in range(n):
            out = out * s
        return out
    if isinstance(expr, (sp.sin, sp.cos)):
        arg = sp.expand(expr.args[0])
        c = sp.expand(arg / kappa)
        if c.has(kappa):
            raise SchemeError(f"cannot expand {expr} in powers of 1/K")
        coeffs = {}
        for n in range(depth + 1):  # d^n/dy^n of cos or sin at 0
            deriv = (1, 0, -1, 0)[n % 4] if isinstance(expr, sp.cos) else (0, 1, 0, -1)[n % 4]
            if deriv:
                coeffs[n] = deriv * c**n / sp.factorial(n)
        return _Series(coeffs, depth + 1)
    # anything else: SymPy's own series (rare: user schemes)
    ser = sp.series(expr, kappa, 0, depth + 1).removeO()
    coeffs = {}
    for term in sp.Add.make_args(sp.expand(ser)):
        cc, p = term.as_coeff_exponent(kappa)
        coeffs[int(p)] = coeffs.get(int(p), 0) + cc
    return _Series(coeffs, depth + 1)


def _reciprocal(s, depth):
    p0 = s.low()
    c0 = s.c[p0]
    # 1/s = kappa^-p0 / c0 * 1/(1 + u), u = (s kappa^-p0 / c0 - 1)
    minus_u = _Series({p - p0: -v / c0 for p, v in s.c.items() if p != p0}, s.valid - p0)
    out = _Series({0: sp.Integer(1)}, math.inf)
    term = _Series({0: sp.Integer(1)}, math.inf)
    for _ in range(depth):  # 1/(1 + u) = sum (-u)^n, u = O(kappa)
        term = term * minus_u
        out = out + term
    out = _Series(out.c, min(out.valid, depth + 1))
    return _Series({p - p0: v / c0 for p, v in out.c.items()}, out.valid - p0)


def _large_K_leading(exp_obj, cm, offsets, k):
    """``(c, a)`` with ``C_k(K) ~ c K^a`` as ``K -> oo`` (exact), or ``None`` if ``C_k = 0``."""
    for depth in (8, 16, 28):
        expr = exp_obj.coefficient(k, offsets, continuum=lambda i: sp.Symbol(f"I_{i}"))
        if expr == 0:
            return None
        series_I = {sp.Symbol(f"I_{i}"): cm.sums[i].kappa_series(depth) for i in range(len(cm.sums))}
        expr = sp.expand(expr.subs(K, 2 * sp.pi / kappa).xreplace(series_I))
        lead = _kappa_series(expr, depth).leading()
        if lead is not None:
            c, p = lead
            return sp.factor_terms(sp.expand(c * (2 * sp.pi) ** p)), -p
    return None


def _continuum_order(cm, exp_obj, order=12):
    """``(order_K, leading term of M_0 - 1 in K, bias)`` from the exact kappa series.

    ``order_K = p`` means ``M_0 - 1 ~ c (2 pi/K)^p``; ``p = 0`` is a bias that
    survives ``K -> oo`` and ``p < 0`` a continuum limit that grows with ``K``.
    """
    m0 = exp_obj.coefficient_placeholders(0).subs({I: s.kappa_series(order) for I, s in zip(exp_obj.I_syms, cm.sums)})
    m0 = sp.expand(sp.expand(m0) - 1)
    by_power = {}
    for term in sp.Add.make_args(m0):
        c, p = term.as_coeff_exponent(kappa)
        by_power[p] = by_power.get(p, 0) + c
    for p in sorted(by_power):
        c = sp.nsimplify(by_power[p]) if cm.polynomial else sp.simplify(by_power[p])
        if c != 0 and abs(sp.N(c, 30)) > 1e-28:
            lead = sp.factor_terms(c * (2 * sp.pi / K) ** p)
            return int(p), lead, (c if p == 0 else None)
    return None, sp.Integer(0), None


# ---- closed forms ------------------------------------------------------------------------

_T = sp.Symbol("t")


@functools.lru_cache(maxsize=None)
def _G_derivative(m):
    """``d^m/dt^m [exp(x t)/(exp(t) - 1) - 1/t]`` (the Bernoulli generating function minus its pole)."""
    return sp.diff(sp.exp(_X * _T) / (sp.exp(_T) - 1) - 1 / _T, _T, m)


def _boundary_kernel(kind, m, x, theta_, y):
    """``sum_l B_{m+l+1}(x)/((m+l+1) l!) theta^l T^(l)(y)`` in closed form."""
    bern = sp.bernoulli(m + 1, x) / (m + 1)
    if kind == "one":
        return bern
    g = _G_derivative(m).subs(_X, x).subs(_T, sp.I * theta_)
    e = sp.exp(sp.I * y) * g
    if kind == "cos":
        return sp.re(e)
    if kind == "sin":
        return sp.im(e)
    return (bern - sp.re(e)) / 2


def _polynomial_and_pole(r):
    """``(P, c)`` with ``r = P(q) + c/q`` and ``P`` a polynomial, or ``None``."""
    if r.is_polynomial(q):
        return sp.expand(r), sp.Integer(0)
    r = sp.cancel(r)
    c = sp.cancel(r * q).subs(q, 0)
    P = sp.cancel(r - c / q)
    return (sp.expand(P), c) if P.is_polynomial(q) else None


def _piece_integral(kind, nu, P, a, b):
    """``int_a^b P(q) T(nu kappa q) dq`` in closed form for a polynomial ``P``."""
    omega = nu * 2 * sp.pi / K
    if kind == "one":
        return integrate_q(P, a, b)
    re_part, im_part, d = 0, 0, P
    for m in range(sp.degree(P, q) + 1 if P != 0 else 0):
        for end, sign in ((b, 1), (a, -1)):
            val = d.subs(q, end)
            if val != 0:
                phase = omega * end - (m + 1) * sp.pi / 2
                re_part += sign * (-1) ** m * val * sp.cos(phase) / omega ** (m + 1)
                im_part += sign * (-1) ** m * val * sp.sin(phase) / omega ** (m + 1)
        d = sp.diff(d, q)
    if kind == "cos":
        return re_part
    if kind == "sin":
        return im_part
    return integrate_q(P, a, b) / 2 - re_part / 2


def _pole_sum(kind, nu, A_idx, B_idx, theta_):
    """``sum_{j=A}^{B} T(nu j theta) / j`` via harmonic numbers and the Lerch transcendent."""
    z = sp.exp(sp.I * nu * theta_)
    harmonic = sp.harmonic(B_idx) - sp.harmonic(A_idx - 1)
    if kind == "one":
        return harmonic
    lerch = z**A_idx * sp.lerchphi(z, 1, A_idx) - z ** (B_idx + 1) * sp.lerchphi(z, 1, B_idx + 1)
    if kind == "cos":
        return sp.re(lerch)
    if kind == "sin":
        return sp.im(lerch)
    return (harmonic - sp.re(lerch)) / 2


def closed_form(cm: ConcreteMultiplier, phi_value=None, K_value=None):
    """Exact closed form of ``M`` in ``N``, ``phi`` and ``K`` (piecewise polynomial kernels).

    On each kernel piece ``sum_j p(j phi) z^j`` (``z = exp(i theta)``,
    ``theta = k dx``) is ``[z^j R(j)]`` with ``R = (zE - 1)^{-1} p``.  Writing
    ``1/(e^t - 1) = 1/t + G_0(t)`` splits off the continuum integral exactly and
    leaves boundary terms in ``G_x(t) = e^{xt}/(e^t - 1) - 1/t``, which has no
    pole at ``t = 0``, so nothing cancels as ``theta -> 0``.  Pieces of the form
    ``P(q) + c/q`` (Brookshaw's ``w'(q)/q`` away from the origin) add
    ``c sum_j T(j theta)/j``, written with harmonic numbers and the Lerch
    transcendent.  With numeric ``phi_value`` and ``K_value`` the result is a
    number (for testing).
    """
    ph = phi if phi_value is None else sp.nsimplify(phi_value)
    Kk = K if K_value is None else sp.nsimplify(K_value)
    theta_ = 2 * sp.pi * ph / Kk
    values = []
    for s in cm.sums:
        total = -ph * s.origin_value.subs(K, Kk)
        for t in s.terms:
            pref = t.prefactor.subs(K, Kk)
            for a, b, r in t.pieces:
                split = _polynomial_and_pole(r)
                if split is None:
                    raise SchemeError(f"no closed form for the piece {r} of {cm.scheme} x {cm.kernel}")
                P, c = split
                if P != 0:
                    part = _piece_integral(t.kind, t.nu, P, a, b).subs(K, Kk)
                    d = P
                    for m in range(sp.degree(P, q) + 1):
                        for end, sign in ((b, 1), (a, -1)):
                            val = d.subs(q, end)
                            if val != 0:
                                x = sp.ceiling(end / ph) - end / ph
                                kern_ = _boundary_kernel(t.kind, m, x, t.nu * theta_, t.nu * 2 * sp.pi * end / Kk)
                                part += sign * val * ph ** (m + 1) / sp.factorial(m) * kern_
                        d = sp.diff(d, q)
                    total += pref * part
                if c != 0:
                    A_idx, B_idx = sp.ceiling(a / ph), sp.ceiling(b / ph) - 1
                    total += pref * c * _pole_sum(t.kind, t.nu, A_idx, B_idx, theta_)
        values.append(total)
    return cm.combination.subs(phi, ph).subs(K, Kk).subs(dict(zip(cm.symbols, values)))


def continuum_transform(multiplier):
    """The ``phi -> 0`` limit as an integral transform of the (abstract) kernel.

    Each lattice sum tends to ``int_0^1 F(q) dq``; integrating by parts until the
    kernel itself appears gives ``int_0^1 w(q) Phi(q; K) dq`` plus boundary
    terms in ``w^(m)(0)`` and ``w^(m)(1)`` (zero for kernels that are smooth at
    the origin and vanish with their derivatives at the edge).  Returns a list of
    ``(Phi, boundary)`` pairs, one per lattice sum.
    """
    out = []
    for ls in multiplier.sums:
        Phi, boundary = 0, 0
        for term in decompose(ls.integrand):
            kds = list(term.radial.atoms(KernelDerivative))
            if len(kds) != 1:
                raise SchemeError("continuum transform needs one kernel derivative per term")
            n = int(kds[0].args[0])
            g = (
                term.prefactor
                * trig_derivative(term.kind, 0, term.nu * 2 * sp.pi * q / K)
                * term.radial.subs(kds[0], 1)
            )
            # int g w^(n) = sum_{i<n} (-1)^i [g^(i) w^(n-1-i)]_0^1 + (-1)^n int g^(n) w
            for i in range(n):
                gi = sp.diff(g, q, i)
                for end, sign in ((1, 1), (0, -1)):
                    gv = _limit_at(gi, end)
                    if gv != 0:
                        boundary += sign * (-1) ** i * gv * lattice.wd(n - 1 - i, end)
            Phi += (-1) ** n * sp.diff(g, q, n)
        out.append((sp.simplify(Phi), sp.simplify(boundary)))
    return out
