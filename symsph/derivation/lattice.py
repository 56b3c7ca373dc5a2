"""From a declared neighbour sum to the exact lattice multiplier ``M(K, phi)``.

On the uniform lattice ``x_b = x_a + j dx`` a Fourier mode
``u_b = exp(i k x_b)`` turns every neighbour sum ``L`` into ``sigma(k) u_a``;
a nested scheme multiplies the symbols of its stages.  With
``omega_SPH = i A^2 sigma`` and ``omega_exact = -i A^2 k^2`` the multiplier
is ``M = -sigma / k^2``.  Substituting ``dx = phi h``, ``k = 2 pi / (K h)``
and ``W^(n)(x) = sign(x)^n w^(n)(|x|/h) / h^(n+1)`` and folding the
neighbours ``j`` and ``-j`` leaves lattice sums

    L_i = phi * sum_{j=1}^{N} F_i(j phi),     N = floor(1/phi),

of functions ``F_i(q; K)`` of the neighbour distance ``q = j phi`` alone, and
``M`` is a polynomial ``E(phi, L_1, ...)`` of them.

>>> from symsph.derivation.lattice import derive
>>> m = derive("difference")
>>> m.combination
L_0
>>> m.sums[0].integrand
K**2*sin(pi*q/K)**2*w''(q)/pi**2
>>> m.expression
K**2*phi*Sum(sin(pi*j*phi/K)**2*w''(j*phi), (j, 1, N))/pi**2
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mpmath
import sympy as sp

from ..definitions import schemes as sch
from ..core.errors import SchemeError
from ..core.symbols import K, N, j, phi, q

__all__ = [
    "KernelDerivative",
    "wd",
    "LatticeSum",
    "LatticeMultiplier",
    "derive",
    "SEED_FORMULAS",
    "seed_agreement",
    "concrete_integrand",
]

k = sp.Symbol("k", positive=True)
# Fourier phases exp(+- i k j dx) are carried as symbols so that no algebra step can move
# them into a denominator; they become cos +- i sin only once q = j phi is in place.
_zp, _zm = sp.symbols("z_plus z_minus")


class KernelDerivative(sp.Function):
    """``w^(n)(x)``: the n-th derivative of the dimensionless kernel at ``x >= 0``."""

    nargs = 2
    is_real = True

    def _latex(self, printer, exp=None):
        n, x = self.args
        mark = {0: "", 1: "'", 2: "''", 3: "'''"}.get(int(n), "^{(%d)}" % int(n))
        s = r"w%s\left(%s\right)" % (mark, printer._print(x))
        return s if exp is None else r"%s^{%s}" % (s, exp)

    def _sympystr(self, printer):
        n, x = self.args
        mark = "'" * int(n) if int(n) <= 3 else "^(%d)" % int(n)
        return "w%s(%s)" % (mark, printer._print(x))

    def _eval_is_real(self):
        return True


def wd(n, x):
    """``w^(n)(x)`` as a SymPy expression."""
    return KernelDerivative(sp.Integer(n), x)


@dataclass(frozen=True)
class LatticeSum:
    """``phi * sum_{j=1}^{N} F(j phi)`` with ``F = integrand`` a function of ``q`` (and ``K``)."""

    integrand: sp.Expr

    @property
    def as_sum(self):
        coeff, rest = self.integrand.as_independent(q, as_Add=False)
        return phi * coeff * sp.Sum(rest.subs(q, j * phi), (j, 1, N))


@dataclass(frozen=True)
class LatticeMultiplier:
    """``M(K, phi) = combination(phi, K, L_0, L_1, ...)`` with ``L_i`` the lattice sums."""

    scheme: str
    combination: sp.Expr
    sums: tuple
    symbols: tuple

    @property
    def expression(self):
        """``M`` with the lattice sums written out (``N = floor(1/phi)``)."""
        return self.combination.subs({s: ls.as_sum for s, ls in zip(self.symbols, self.sums)})


def _split_power(expr, symbol, what):
    """Write ``expr = symbol**p * rest`` with ``rest`` free of ``symbol``."""
    expr = sp.expand(sp.powsimp(sp.expand(expr)))
    if expr == 0:
        return None, expr
    powers, rest = set(), []
    for term in sp.Add.make_args(expr):
        coeff, p = term.as_coeff_exponent(symbol)
        if coeff.has(symbol):
            raise SchemeError(f"{what} is not a power of {symbol} times a function of x_ab/h")
        powers.add(p)
        rest.append(coeff)
    if len(powers) != 1:
        raise SchemeError(
            f"{what} mixes powers {sorted(powers)} of {symbol}: the neighbour sum is not dimensionally consistent"
        )
    return powers.pop(), sp.Add(*rest)


def _kernel_atoms(summand):
    found = {}
    for d in summand.atoms(sp.Derivative):
        if d.expr != sch.W(sch.x_ab) or set(d.variables) != {sch.x_ab}:
            raise SchemeError(f"unsupported derivative {d} in a neighbour sum")
        found[d] = d.derivative_count
    if summand.has(sch.W(sch.x_ab)):
        found.setdefault(sch.W(sch.x_ab), 0)
    if not found:
        raise SchemeError(f"neighbour sum {summand} does not use the kernel")
    return found


def _fourier_symbol(ns):
    """``(self_part, folded summand in j)`` of one neighbour sum applied to ``exp(i k x)``."""
    atoms = _kernel_atoms(ns.summand)
    folded = 0
    for side in (1, -1):  # x_b = x_a + side j dx, so x_ab = -side j dx
        rep = {d: (-side) ** n * wd(n, j * sch.dx / sch.h) / sch.h ** (n + 1) for d, n in atoms.items()}
        term = ns.summand.xreplace(rep)
        folded += term.subs(
            {sch.u_a: 1, sch.u_b: _zp if side == 1 else _zm, sch.x_ab: -side * j * sch.dx}, simultaneous=True
        )
    self_part = sp.Integer(0)
    if ns.self_term:
        rep = {d: (wd(n, 0) / sch.h ** (n + 1) if n % 2 == 0 else 0) for d, n in atoms.items()}
        # x_ab -> 0 before u_b -> u_a, so that a 0/0 such as (u_a - u_b)/x_ab is caught
        self_part = ns.summand.xreplace(rep).subs(sch.x_ab, 0).subs({sch.u_a: 1, sch.u_b: 1})
        if self_part.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            raise SchemeError(
                f"the self term (b = a) of {ns.summand} is undefined; declare the neighbour sum with self_term=False"
            )
    return self_part, folded


_cos = sp.cos(2 * sp.pi * q / K)
_sin = sp.sin(2 * sp.pi * q / K)


def _euler(expr):
    """``exp(i x) -> cos x + i sin x`` for imaginary exponents (and nothing else)."""

    def split(e):
        arg = sp.expand(-sp.I * e.args[0])
        return sp.cos(arg) + sp.I * sp.sin(arg) if arg.is_real else e

    return expr.replace(lambda e: isinstance(e, sp.exp), split)


def _canonical_trig(expr):
    """Real trigonometric form; ``a (cos - 1)`` becomes ``-2 a sin^2`` (no cancellation)."""
    expr = sp.expand(_euler(expr))
    out = 0
    for kd, coeff in sp.collect(expr, list(expr.atoms(KernelDerivative)), evaluate=False).items():
        coeff = sp.expand(coeff)
        try:
            poly = sp.Poly(coeff, _cos, _sin)
        except sp.PolynomialError:
            out += coeff * kd
            continue
        if poly.total_degree() > 1:
            out += coeff * kd
            continue
        alpha = poly.coeff_monomial(1)
        beta = poly.coeff_monomial(_cos)
        gamma = poly.coeff_monomial(_sin)
        if beta != 0 and sp.simplify(alpha + beta) == 0:
            part = -2 * beta * sp.sin(sp.pi * q / K) ** 2 + gamma * _sin
        else:
            part = alpha + beta * _cos + gamma * _sin
        out += sp.factor_terms(part) * kd
    return sp.factor_terms(out)


def _conjugate(expr):
    """Complex conjugate; every symbol here is real, so it is ``I -> -I``."""
    return expr.xreplace({sp.I: -sp.I})


def _real_part(expr):
    return sp.expand((expr + _conjugate(expr)) / 2)


def _is_real(expr):
    e = sp.expand(_euler(expr))
    return sp.simplify(e - _conjugate(e)) == 0


def _reference_sign(F):
    """Sign of the large-K continuum limit of ``int F dq`` for the Wendland C2 kernel."""
    w = sp.Rational(5, 4) * (1 - q) ** 3 * (1 + 3 * q)
    g = F.replace(lambda e: isinstance(e, KernelDerivative), lambda e: sp.diff(w, q, int(e.args[0])).subs(q, e.args[1]))
    f = sp.lambdify(q, g.subs(K, 1000), "mpmath")
    return 1 if mpmath.quad(f, [0, 1]) >= 0 else -1


@functools.lru_cache(maxsize=None)
def _derive(sch_obj):
    chain = sch_obj.operator.chain
    scale = {sch.dx: phi * sch.h, k: 2 * sp.pi / (K * sch.h)}
    stages, h_power = [], 0
    for ns in chain:
        self_part, folded = _fourier_symbol(ns)
        summand = folded.subs(scale).subs(j, q / phi) / phi
        p_sum, F = _split_power(summand, sch.h, f"neighbour sum {ns.summand}")
        phase = 2 * sp.pi * q / K  # k j dx
        F = F.subs({_zp: sp.cos(phase) + sp.I * sp.sin(phase), _zm: sp.cos(phase) - sp.I * sp.sin(phase)})
        p_self, S = _split_power(self_part.subs(scale) / phi, sch.h, f"self term of {ns.summand}")
        if p_self is not None and p_sum is not None and p_self != p_sum:
            raise SchemeError(f"self term and neighbours of {ns.summand} scale differently with h")
        for part, what in ((F, "neighbour sum"), (S, "self term")):
            if part.has(phi) or part.has(j):
                raise SchemeError(
                    f"the {what} of {ns.summand} is not a function of x_ab/h alone (it depends on dx/h separately)"
                )
        h_power += p_sum
        stages.append((S, F))
    # M = -sigma/k^2 = -(K h / 2 pi)^2 * prod_i h^{p_i} (phi S_i + L_i)
    if h_power + 2 != 0:
        raise SchemeError(
            f"scheme {sch_obj.name!r} does not approximate a second derivative: "
            f"its symbol scales as h^{h_power} (declare a rate over its diffusivity, which "
            "scales as h^-2: divide an artificial viscosity by its coefficient, e.g. alpha h c/6)"
        )
    prefactor = -((K / (2 * sp.pi)) ** 2)
    n = len(stages)
    if n in (1, 2):
        root = prefactor if n == 1 else sp.I * K / (2 * sp.pi)
        stages = [(sp.expand(root * S), sp.expand(root * F)) for S, F in stages]
        prefactor = sp.Integer(1)
    symbols = tuple(sp.Symbol(f"L_{i}") for i in range(n))
    sums, combination = [], prefactor
    for (S, F), Ls in zip(stages, symbols):
        if not (_is_real(F) and _is_real(S)):
            raise SchemeError(f"scheme {sch_obj.name!r} has a complex multiplier: the operator is not symmetric")
        F = _canonical_trig(_real_part(_euler(F)))
        S = sp.factor_terms(_real_part(_euler(S)))
        if n == 2 and _reference_sign(F) < 0:  # orientation only: M is unchanged
            F, S = -F, -S
        sums.append(LatticeSum(F))
        combination *= phi * S + Ls
    return LatticeMultiplier(sch_obj.name, sp.expand(combination), tuple(sums), symbols)


def derive(scheme_or_name):
    """Derive the exact lattice multiplier of a scheme (memoised)."""
    return _derive(sch.scheme(scheme_or_name))


# ---- the seed's formulas (OCR'd; restated in ../shared/spec/seed.md) ---------------------

SEED_FORMULAS = {
    # scheme (1): omega = -i A^2 k^2 sum_j (phi K^2/pi^2) sin^2(pi j phi/K) W_2(j phi)
    "difference": sp.Sum(phi * K**2 / sp.pi**2 * sp.sin(sp.pi * j * phi / K) ** 2 * wd(2, j * phi), (j, 1, N)),
    # scheme (2): omega = i A^2 k^2 sum_j (2 K^2/(pi^2 j)) sin^2(pi j phi/K) W_1(j phi)
    "brookshaw": -sp.Sum(2 * K**2 / (sp.pi**2 * j) * sp.sin(sp.pi * j * phi / K) ** 2 * wd(1, j * phi), (j, 1, N)),
}


def seed_agreement(name):
    """``derived M - seed M`` as a simplified SymPy expression (0 when they agree)."""
    m = derive(name)
    seed = SEED_FORMULAS[name]
    derived_summand = sp.expand(m.combination.subs(m.symbols[0], phi * m.sums[0].integrand.subs(q, j * phi)))
    seed_summand = sp.expand(seed.replace(lambda e: isinstance(e, sp.Sum), lambda e: e.function))
    return sp.simplify(derived_summand - seed_summand)


def concrete_integrand(expr, piece_expr):
    """Replace ``w^(n)(x)`` in ``expr`` by derivatives of one kernel piece."""
    return expr.replace(
        lambda e: isinstance(e, KernelDerivative), lambda e: sp.diff(piece_expr, q, int(e.args[0])).subs(q, e.args[1])
    )
