r"""Linearise a declared SPH system about the lattice at rest; its dispersion relation.

Each neighbour sum of a :class:`~symsph.definitions.systems.System` is expanded to first
order about the uniform lattice at rest: ``x_a = a dx + xi_a`` (so ``W(x_ab)`` becomes
``W + W' (xi_a - xi_b)``), ``v = 0 + dv``, ``rho = rho_bg + drho``, the pressure through
its linear equation of state; products and ratios of fields are expanded to first order
by differentiation.  What is left is, per perturbation field, a neighbour sum linear in
``(u_a, u_b)`` -- a :class:`~symsph.definitions.schemes.NeighbourSum` -- times a constant.
The Fourier substitution of :mod:`symsph.derivation.lattice` turns each into
``phi S + phi sum_j F(j phi)`` (real and imaginary parts: the *blocks*), and the Fourier
symbol of the whole system is a matrix ``A(k)`` of polynomials in the blocks.  The
dispersion relation is ``det(-i omega I - A) = 0``; with ``Omega = omega/(c k)`` it is a
monic polynomial ``P(Omega)`` (:class:`LinearSystem`).

Units: ``c = 1``, support radius ``h = 1`` (so ``k = kappa = 2 pi/K``).  The background
density ``rho_bg`` is the symbol ``R``: the lattice's summation density (itself a block,
``phi sum_j w(j phi)``) for summation systems, 1 for continuity systems.

>>> from symsph.definitions.systems import formulation
>>> ls = linearise(formulation(density="summation", pressure="difference"))
>>> ls.states
('x', 'v')
>>> ls.polynomial.as_expr().free_symbols >= {Omega}
True
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from ..core.errors import SchemeError
from ..core.symbols import K, j, phi, q
from ..definitions import schemes as sch
from ..definitions import systems as sy
from . import lattice

__all__ = [
    "Block",
    "LinearSystem",
    "linearise",
    "Omega",
    "k",
    "R",
    "pde_polynomial",
    "block_symbol_of",
    "symbol_of_neighbour_sum",
    "describing_gain",
    "average_switches",
]

Omega = sp.Symbol("Omega")  # omega / (c k)
k = sp.Symbol("k", positive=True)  # wavenumber (h = 1: k = kappa = 2 pi / K)
R = sp.Symbol("R", positive=True)  # background density
_s = sp.Symbol("s")  # -i omega
_eps = sp.Symbol("epsilon")

_X_a, _X_b, _V_a, _V_b, _Q_a, _Q_b, _G_a, _G_b = sp.symbols("X_a X_b V_a V_b Q_a Q_b G_a G_b", real=True)
_PERTURBATION = {"x": (_X_a, _X_b), "v": (_V_a, _V_b), "rho": (_Q_a, _Q_b), "g": (_G_a, _G_b)}
_GEOMETRIC = (sch.x_ab, sch.dx, sch.h, sch.u_a, sch.u_b)


@dataclass(frozen=True)
class Block:
    """One real part of a Fourier symbol: ``phi S + phi sum_j F(j phi)`` (``h = 1``) as a
    :class:`~symsph.derivation.lattice.LatticeMultiplier`; ``symbol`` stands for it in ``A``."""

    symbol: sp.Symbol
    multiplier: lattice.LatticeMultiplier
    origin: str  # which term and field it came from (first use)


@dataclass(frozen=True)
class LinearSystem:
    """The linearised system: ``A(k)`` over ``states`` in the block symbols, and its
    dispersion polynomial ``P(Omega)`` (monic; coefficients in ``k``, the block symbols,
    ``R`` and the parameters)."""

    name: str
    states: tuple
    matrix: sp.Matrix
    blocks: tuple
    density_block: sp.Symbol | None  # the block that is the background density (summation)
    polynomial: sp.Poly
    pde: sy.Pde


# ---- linearisation of one neighbour sum ------------------------------------------------


def _eos(expr):
    """``P = P_bg + c^2 (rho - rho_bg)``, ``P_bg = beta rho_bg c^2``; ``m = rho_0 dx = dx``."""
    pressure = {
        sy.P_a: sy.beta * R * sy.c**2 + sy.c**2 * (sy.rho_a - R),
        sy.P_b: sy.beta * R * sy.c**2 + sy.c**2 * (sy.rho_b - R),
    }
    return expr.xreplace(pressure).xreplace({sy.m: sch.dx})


_BACKGROUND = {sy.v_a: 0, sy.v_b: 0, sy.rho_a: R, sy.rho_b: R, sy.g_a: 0, sy.g_b: 0}


def _odd_part_vanishes(expr):
    """Whether ``expr(x_ab) + expr(-x_ab) = 0`` (``W`` is even: ``W^(n)(-x) = (-1)^n W^(n)(x)``);
    the kernel's derivatives are placeholders while ``x_ab`` changes sign."""
    atoms = {d: sp.Symbol(f"_W{d.derivative_count}") for d in expr.atoms(sp.Derivative)}
    atoms[sch.W(sch.x_ab)] = sp.Symbol("_W0")
    plain = expr.xreplace(atoms)
    flipped = plain.xreplace({sch.x_ab: -sch.x_ab}).xreplace(
        {sym: (-1) ** int(sym.name[2:]) * sym for sym in atoms.values()}
    )
    return sp.simplify(plain + flipped) == 0


def _check_equilibrium(summand, name, self_term):
    """The lattice at rest must be an equilibrium: the background summand is odd in
    ``x_ab`` (pairs ``j``, ``-j`` cancel) and the self term vanishes."""
    bg = _eos(summand).xreplace(_BACKGROUND)
    if not _odd_part_vanishes(bg):
        raise SchemeError(
            f"term {name}: the lattice at rest is not an equilibrium of this term "
            f"(its background value {bg} does not cancel between neighbours j and -j)"
        )
    if self_term:
        at0 = bg.xreplace({d: 0 for d in bg.atoms(sp.Derivative) if d.derivative_count % 2}).subs(sch.x_ab, 0)
        if sp.simplify(at0) != 0:
            raise SchemeError(f"term {name}: its self term does not vanish at rest")


_theta = sp.Symbol("theta", real=True)
_switch_u = sp.Symbol("switch_u", real=True)


@functools.lru_cache(maxsize=None)
def describing_gain(switch, u):
    r"""The first-harmonic gain of a switch ``S(u)`` homogeneous of degree 1 (``Min(u, 0)``:
    the term acts on approaching pairs only):

    .. math:: N = \frac{1}{\pi} \int_0^{2\pi} S(\cos\theta) \cos\theta \, d\theta .

    On a small-amplitude wave every pair's ``u = v_ab . x_ab`` oscillates in time as
    ``U cos(theta)``; the part of ``S(u)`` at the wave's own frequency is ``N u``, the rest
    (a mean ``-U/pi`` that cancels between the neighbours ``j`` and ``-j`` of a travelling
    wave, and the harmonics ``2 theta, 4 theta, ...``) does not act on the wave at first
    order in its own projection: the switched term damps like ``N`` times the unswitched
    one (harmonic balance), with corrections from the harmonics it generates.

    >>> import sympy as sp
    >>> u = sp.Symbol("u", real=True)
    >>> describing_gain(sp.Min(u, 0), u), describing_gain(sp.Max(u, 0), u), describing_gain(sp.Abs(u), u)
    (1/2, 1/2, 0)
    """
    value = sp.integrate(switch.subs(u, sp.cos(_theta)) * sp.cos(_theta), (_theta, 0, 2 * sp.pi)) / sp.pi
    value = sp.nsimplify(sp.simplify(value))
    if not value.is_Rational:
        raise SchemeError(f"the switch {switch} has no rational first-harmonic gain ({value})")
    return value


def average_switches(expr):
    """``expr`` with every switch ``Min(u, 0)`` / ``Max(u, 0)`` of a quantity that vanishes at
    rest replaced by ``N u`` (:func:`describing_gain`): the averaged linearisation."""

    def gain_times_argument(f):
        args = [a for a in f.args if a != 0]
        if len(args) != 1 or len(f.args) != 2:
            raise SchemeError(f"switch {f}: only Min(u, 0) and Max(u, 0) are linearised")
        return describing_gain(type(f)(_switch_u, 0), _switch_u) * args[0]

    return expr.replace(lambda e: isinstance(e, (sp.Min, sp.Max)), gain_times_argument)


def _first_order(summand, fields):
    """``d/d epsilon`` at 0 of the summand with every field perturbed: a linear form in
    the perturbation symbols (positions move ``x_ab`` and with it the kernel).  A switch
    (``Min(v_ab x_ab, 0)``: a term that acts on approaching pairs only) is not
    differentiable at rest; it enters through its first-harmonic gain
    (:func:`average_switches`)."""
    expr = average_switches(_eos(summand))
    if expr.has(sy.L_a):
        # the renormalisation enters at its value at rest (a lattice sum, put in by
        # _linearise); its own perturbation would need the sum it multiplies at rest, which
        # must vanish (a gradient of a field at rest)
        at_rest = sp.diff(expr, sy.L_a).xreplace(_BACKGROUND)
        if not _odd_part_vanishes(at_rest) and sp.simplify(at_rest) != 0:
            raise SchemeError(
                f"summand {summand}: the renormalisation L_a multiplies a sum that does not vanish "
                "at rest, so its own perturbation would enter (not linearised)"
            )
    lin = sp.diff(expr, sch.x_ab).xreplace(_BACKGROUND) * (_X_a - _X_b)
    for name, (fa, fb) in (("v", (sy.v_a, sy.v_b)), ("rho", (sy.rho_a, sy.rho_b)), ("g", (sy.g_a, sy.g_b))):
        if name not in fields:
            continue
        pa, pb = _PERTURBATION[name]
        lin += sp.diff(expr, fa).xreplace(_BACKGROUND) * pa + sp.diff(expr, fb).xreplace(_BACKGROUND) * pb
    return sp.expand(lin)


def _split_constants(form, self_term, what):
    """``{constant: NeighbourSum}`` from a linear form in ``(u_a, u_b)``: every additive term
    is a constant (parameters, ``R``, ``c``) times a geometric factor."""
    groups = {}
    for term in sp.Add.make_args(sp.expand(form)):
        # common factors out of denominators first (1/(R x^2 + R e) -> 1/(R (x^2 + e)))
        term = sp.factor_terms(term)
        const, geom = term.as_independent(*_GEOMETRIC, as_Add=False)
        if not geom.has(sch.u_a, sch.u_b):
            raise SchemeError(f"{what}: term {term} does not involve the perturbation")
        # numbers stay with the geometry: terms that differ only in sign and side (u_a, u_b)
        # form one neighbour sum, and its symbol has no cancellation at long waves
        number, const = const.as_coeff_Mul()
        groups[const] = groups.get(const, 0) + number * geom
    return {const: sch.NeighbourSum(geom, self_term=self_term) for const, geom in groups.items()}


def _linear_forms(term, fields):
    """``{field: {constant: NeighbourSum}}`` of a single-stage term."""
    lin = _first_order(term.summand, fields)
    out = {}
    for name, (pa, pb) in _PERTURBATION.items():
        if name == "g" and "g" not in fields:
            continue
        form = lin.coeff(pa) * sch.u_a + lin.coeff(pb) * sch.u_b
        if form == 0:
            continue
        out[name] = _split_constants(form, term.self_term, f"term {term.name}, field {name}")
    leftover = sp.expand(lin - sum(lin.coeff(p) * p for pair in _PERTURBATION.values() for p in pair))
    if leftover != 0:
        raise SchemeError(f"term {term.name}: the first-order expansion is not linear in the perturbations")
    return out


# ---- Fourier symbols -------------------------------------------------------------------


def symbol_of_neighbour_sum(ns):
    """``(real, imaginary)``: each ``None`` or ``(S, F)`` with the Fourier symbol of the
    neighbour sum ``ns`` (``u_b = exp(i k x_b)``, ``h = 1``) equal to
    ``sum over parts of i^part (phi S + phi sum_{j=1}^N F(j phi))``."""
    self_part, folded = lattice._fourier_symbol(ns)
    scale = {sch.dx: phi * sch.h, lattice.k: 2 * sp.pi / (K * sch.h)}
    summand = folded.subs(scale).subs(j, q / phi) / phi
    p_sum, F = lattice._split_power(summand, sch.h, f"neighbour sum {ns.summand}")
    phase = 2 * sp.pi * q / K
    F = F.subs({lattice._zp: sp.cos(phase) + sp.I * sp.sin(phase), lattice._zm: sp.cos(phase) - sp.I * sp.sin(phase)})
    p_self, S = lattice._split_power(self_part.subs(scale) / phi, sch.h, f"self term of {ns.summand}")
    if p_self is not None and p_sum is not None and p_self != p_sum:
        raise SchemeError(f"self term and neighbours of {ns.summand} scale differently with h")
    for part, what in ((F, "neighbour sum"), (S, "self term")):
        if part.has(phi) or part.has(j):
            raise SchemeError(f"the {what} of {ns.summand} is not a function of x_ab/h alone")
    F, S = sp.expand(lattice._euler(F)), sp.expand(lattice._euler(S))
    parts = []
    for rotate in (1, -sp.I):  # real part, then the coefficient of i
        Fr = lattice._real_part(sp.expand(rotate * F))
        Sr = lattice._real_part(sp.expand(rotate * S))
        Fr = lattice._canonical_trig(Fr) if Fr != 0 else sp.Integer(0)
        Sr = sp.factor_terms(Sr)
        parts.append(None if (Fr == 0 and Sr == 0) else (Sr, Fr))
    return tuple(parts)


class _Registry:
    """Blocks by content: the same real lattice sum used twice is one block (and its
    negative is minus that block)."""

    def __init__(self):
        self.blocks = []
        self._by_key = {}

    def symbol(self, S, F, origin):
        if F == 0:
            return sp.expand(phi * S)  # a self term alone: no lattice sum, no block
        mult = lattice.LatticeMultiplier(
            origin, sp.expand(phi * S + sp.Symbol("L_0")), (lattice.LatticeSum(F),), (sp.Symbol("L_0"),)
        )
        # one block per sum up to a rational factor (its content, sign included)
        content, primitive = sp.expand(phi * S + phi * F).as_content_primitive()
        if primitive.could_extract_minus_sign():
            content, primitive = -content, -primitive
        key = sp.srepr(primitive)
        if key in self._by_key:
            sym, scale = self._by_key[key]
            return content / scale * sym
        sym = sp.Symbol(f"Z_{len(self.blocks)}", real=True)
        self.blocks.append(Block(sym, mult, origin))
        self._by_key[key] = (sym, content)
        return sym


def block_symbol_of(ns, registry, origin):
    """The Fourier symbol of a neighbour sum as a combination of block symbols."""
    real, imag = symbol_of_neighbour_sum(ns)
    out = sp.Integer(0)
    if real is not None:
        out += registry.symbol(*real, origin)
    if imag is not None:
        out += sp.I * registry.symbol(*imag, origin + " (i)")
    return out


def _term_symbols(term, registry, fields):
    """``{field: symbol}`` of one (possibly nested) term: the Fourier symbol of its
    linearisation, per perturbation field, in block symbols and constants."""
    chain = term.chain
    label = term.name or str(term.summand)
    if len(chain) == 1:
        out = {}
        for field_name, groups in _linear_forms(term, fields).items():
            out[field_name] = sum(
                const * block_symbol_of(ns, registry, f"{label} [{field_name}]") for const, ns in groups.items()
            )
        return out
    if len(chain) > 2:
        raise SchemeError(f"term {label}: at most one operand (two nested neighbour sums) is supported")
    inner, outer = chain
    _check_equilibrium(inner.summand, f"{label} (inner sum)", inner.self_term)
    inner_symbols = _term_symbols(inner, registry, fields)
    outer_forms = _linear_forms(outer, fields | {"g"})
    if set(outer_forms) - {"g"}:
        raise SchemeError(f"term {label}: the outer sum must be linear in the inner sum's output alone")
    g_symbol = sum(const * block_symbol_of(ns, registry, f"{label} [outer]") for const, ns in outer_forms["g"].items())
    return {f: sp.expand(g_symbol * s) for f, s in inner_symbols.items()}


# ---- the system ------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def _linearise(system):
    registry = _Registry()
    states = system.states
    n = len(states)
    index = {s: i for i, s in enumerate(states)}
    A = sp.zeros(n, n)
    A[index["x"], index["v"]] = 1  # dx_a/dt = v_a
    fields = {"v", "rho"}
    density_block = None
    density_of_x = None
    if system.density == "summation":
        # rho_a = sum_b m W_ab: its background is a block (the lattice's summation density),
        # its perturbation a symbol in the displacements
        bg = sch.NeighbourSum(sch.dx * sch.W(sch.x_ab) * sch.u_a, self_term=True)
        density_block = block_symbol_of(bg, registry, "density:summation [background]")
        forms = _linear_forms(sy.SUMMATION_DENSITY, set())
        density_of_x = sum(
            const * block_symbol_of(ns, registry, "density:summation [x]") for const, ns in forms.get("x", {}).items()
        )
    for term in system.momentum:
        _check_equilibrium(term.chain[-1].summand, term.name, term.chain[-1].self_term)
        for field_name, symbol in _term_symbols(term, registry, fields).items():
            if field_name == "rho" and system.density == "summation":
                A[index["v"], index["x"]] += sp.expand(symbol * density_of_x)
            else:
                A[index["v"], index[field_name]] += symbol
    for term in system.continuity:
        _check_equilibrium(term.chain[-1].summand, term.name, term.chain[-1].self_term)
        for field_name, symbol in _term_symbols(term, registry, fields).items():
            A[index["rho"], index[field_name]] += symbol
    A = A.applyfunc(sp.expand)
    if A.has(sy.L_a):
        # L_a at rest: the inverse of sum_b (x_b - x_a) W'_ab V_b, a lattice sum (V_b = dx/R)
        rest = sch.NeighbourSum(-sch.x_ab * sch.dW(1) * sch.dx * sch.u_a)
        A = A.subs(sy.L_a, R / block_symbol_of(rest, registry, "renormalisation [background]"))
        A = A.applyfunc(sp.expand)
    if system.density == "summation":
        A = A.subs(R, density_block)  # the background is the lattice's own density
    else:
        A = A.subs(R, 1)
    A = A.subs(sy.c, 1)
    det = (_s * sp.eye(n) - A).det(method="berkowitz")
    # s = -i omega = -i k Omega (c = 1); P(Omega) = det / (-i k)^n, monic
    P = sp.expand(sp.expand(det.subs(_s, -sp.I * k * Omega)) / (-sp.I * k) ** n)
    return LinearSystem(system.name, states, A, tuple(registry.blocks), density_block, sp.Poly(P, Omega), system.pde)


def linearise(system):
    """The :class:`LinearSystem` of a declared system (memoised by content)."""
    return _linearise(system)


def pde_polynomial(states, nu_value, D_value):
    """``P_0(Omega)``: the dispersion polynomial of the continuum PDE (Lagrangian linear
    acoustics, ``c = 1``, ``rho_bg = 1``) over the same states, monic in ``Omega``."""
    n = len(states)
    i = sp.I
    if states == ("x", "v"):
        # rho = -rho_bg xi_x: v_t = c^2 xi_xx + nu v_xx
        A = sp.Matrix([[0, 1], [-(k**2), -nu_value * k**2]])
    else:
        A = sp.Matrix([[0, 1, 0], [0, -nu_value * k**2, -i * k], [0, -i * k, -D_value * k**2]])
    det = (_s * sp.eye(n) - A).det(method="berkowitz")
    return sp.Poly(sp.expand(sp.expand(det.subs(_s, -i * k * Omega)) / (-i * k) ** n), Omega)
