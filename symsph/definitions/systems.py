r"""Compressible SPH systems declared as neighbour sums over particle fields.

A :class:`System` is the set of SPH equations of a 1D compressible fluid: positions
``x_a`` moving with ``v_a``; the momentum equation ``dv_a/dt = sum of Terms``; and the
density, either by **summation** (``rho_a = sum_b m W_ab``, self term included) or
evolved by the **continuity** equation (``drho_a/dt = sum of Terms``).  A
:class:`Term` is a neighbour sum ``sum_b summand`` over the fields at ``a`` and ``b``
(``v_a, v_b, rho_a, rho_b, P_a, P_b``), the separation ``x_ab``, the mass ``m`` and the
kernel ``W(x_ab)`` and its derivatives ``dW(n)``; the pressure is the linear equation
of state ``P = P_bg + c^2 (rho - rho_bg)`` with ``P_bg = beta rho_bg c^2``.  A term
may apply one neighbour sum to the output of another (``operand``; its output is the
field ``g``), as the nested Laplacian does.  Nothing here knows about Fourier modes:
:mod:`symsph.derivation.linearise` linearises the declared equations about the
lattice at rest.

Backgrounds (said everywhere the results are): with summation density the lattice's
own summation density ``rho_hat = phi sum_j w(j phi)`` (``m = dx``, i.e. ``rho_0 = 1``);
with the continuity equation ``rho_0 = m/dx = 1``.  Units: ``c = 1`` and support radius
``h = 1``; ``nu`` and ``D`` are ``nu/(c h)``, ``D/(c h)``.

The built-in formulations (:func:`formulation`) are declarations too:

>>> from symsph.definitions.systems import formulation
>>> s = formulation(density="continuity", pressure="difference", viscosity="brookshaw")
>>> s.name
'continuity/difference/brookshaw-viscosity'
>>> [t.name for t in s.momentum]
['pressure:difference', 'viscosity:brookshaw']
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass, field

import sympy as sp

from ..core import validate
from ..core.errors import SchemeError, UnknownNameError
from . import schemes as _schemes
from .schemes import W, dW, dx, h, x_ab

__all__ = [
    "v_a",
    "v_b",
    "rho_a",
    "rho_b",
    "P_a",
    "P_b",
    "g_a",
    "g_b",
    "m",
    "c",
    "beta",
    "nu",
    "alpha",
    "D",
    "x_ab",
    "dW",
    "h",
    "Term",
    "Pde",
    "System",
    "formulation",
    "DENSITIES",
    "PRESSURES",
    "VISCOSITIES",
    "SUMMATION_DENSITY",
    "CONTINUITY",
    "PARAMETERS",
    "EFFECTIVE",
    "SWITCHES",
    "L_a",
    "DELTA_SPH_FORMS",
    "antuono_delta_sph_terms",
    "RENORMALISATION",
]

v_a, v_b = sp.symbols("v_a v_b", real=True)
rho_a, rho_b = sp.symbols("rho_a rho_b", positive=True)
P_a, P_b = sp.symbols("P_a P_b", real=True)
g_a, g_b = sp.symbols("g_a g_b", real=True)  # output of an inner neighbour sum
m = sp.Symbol("m", positive=True)  # particle mass (m = rho_0 dx, rho_0 = 1)
c = sp.Symbol("c", positive=True)  # sound speed (1 in the results)
beta = sp.Symbol("beta", nonnegative=True)  # background pressure P_bg / (rho_bg c^2)
nu = sp.Symbol("nu", nonnegative=True)  # kinematic viscosity / (c h)
alpha = sp.Symbol("alpha", nonnegative=True)  # Monaghan's artificial-viscosity coefficient
D = sp.Symbol("D", nonnegative=True)  # density diffusivity / (c h)
#: the 1D renormalisation factor of a kernel gradient at particle a,
#: ``L_a = [sum_b (x_b - x_a) W'_ab V_b]^-1`` (Antuono et al.'s matrix in one dimension)
L_a = sp.Symbol("L_a", positive=True)

#: the symbolic parameters a system may carry (values are given when it is evaluated)
PARAMETERS = (beta, nu, alpha, D)
_FIELDS = {v_a, v_b, rho_a, rho_b, P_a, P_b, g_a, g_b}
_ALLOWED = _FIELDS | {x_ab, m, c, h, dx, L_a} | set(PARAMETERS)

#: marks a PDE coefficient that is the long-wave limit of a term's own symbol
#: (the effective viscosity of artificial viscosity)
EFFECTIVE = "effective"


@dataclass(frozen=True)
class Term:
    """One neighbour sum ``sum_b summand`` in an equation.

    ``self_term``: ``b = a`` is part of the sum.  ``operand``: an inner neighbour sum
    whose output plays the field ``g`` in ``summand`` (``g_a``, ``g_b``).  ``name`` says
    what the term is (``pressure:symmetric``, ``viscosity:nested``, ...).
    """

    summand: sp.Expr
    self_term: bool = False
    operand: "Term | None" = None
    name: str = ""

    def __post_init__(self):
        summand = _schemes.check_summand(
            self.summand,
            _ALLOWED,
            f"term {self.name or self.summand}",
            "v_a, v_b, rho_a, rho_b, P_a, P_b, x_ab, m, c, h, the parameters and dW(n)",
        )
        object.__setattr__(self, "summand", summand)
        if summand.has(g_a, g_b) and self.operand is None:
            raise SchemeError(f"term {self.name or summand} uses g_a/g_b but has no operand")
        if self.operand is not None and not summand.has(g_a, g_b):
            raise SchemeError(f"term {self.name or summand} has an operand but does not use g_a/g_b")

    @property
    def chain(self):
        """The neighbour sums from the innermost operand out."""
        return (self.operand.chain if self.operand is not None else ()) + (self,)


@dataclass(frozen=True)
class Pde:
    """The continuum PDE a system approximates (linear acoustics, Lagrangian):
    ``rho_t + rho_bg v_x = D rho_xx``, ``v_t + (c^2/rho_bg) rho_x = nu v_xx``,
    ``x_t = v``.  ``nu`` or ``D`` may be :data:`EFFECTIVE`: the long-wave limit of the
    named term's symbol (``effective_term``)."""

    nu: sp.Expr | str = sp.Integer(0)
    D: sp.Expr = sp.Integer(0)
    effective_term: str = ""

    def __post_init__(self):
        if self.nu != EFFECTIVE:
            object.__setattr__(self, "nu", sp.sympify(self.nu))
        object.__setattr__(self, "D", sp.sympify(self.D))


#: rho_a = sum_b m W_ab, the self term included
SUMMATION_DENSITY = Term(m * W(x_ab), self_term=True, name="density:summation")
#: drho_a/dt = sum_b m (v_a - v_b) W'_ab
CONTINUITY = Term(m * (v_a - v_b) * dW(1), name="density:continuity")

DENSITIES = ("summation", "continuity")


@dataclass(frozen=True)
class System:
    """A declared compressible SPH system (see the module docstring)."""

    name: str
    density: str
    momentum: tuple
    continuity: tuple = ()
    pde: Pde = field(default_factory=Pde)
    description: str = ""

    def __post_init__(self):
        if self.density not in DENSITIES:
            raise UnknownNameError("density", self.density, DENSITIES)
        object.__setattr__(self, "momentum", tuple(self.momentum))
        object.__setattr__(self, "continuity", tuple(self.continuity))
        if self.density == "summation" and self.continuity:
            raise SchemeError(f"system {self.name!r}: a summation-density system has no continuity terms")
        if self.density == "continuity" and not self.continuity:
            raise SchemeError(f"system {self.name!r}: the continuity equation needs at least one term")
        names = [t.name for t in self.momentum + self.continuity]
        if self.pde.nu == EFFECTIVE and self.pde.effective_term not in names:
            raise SchemeError(
                f"system {self.name!r}: the PDE's effective viscosity names term "
                f"{self.pde.effective_term!r}, which the system does not have"
            )

    @functools.cached_property
    def content_key(self):
        """A hash of the declaration, used to key cached derivations."""

        def chain(t):
            return [(sp.srepr(s.summand), s.self_term) for s in t.chain]

        parts = (
            self.density,
            [chain(t) for t in self.momentum],
            [chain(t) for t in self.continuity],
            sp.srepr(self.pde.nu) if self.pde.nu != EFFECTIVE else EFFECTIVE,
            sp.srepr(self.pde.D),
            self.pde.effective_term,
        )
        return hashlib.sha256(repr(parts).encode()).hexdigest()[:24]

    @property
    def states(self):
        """The perturbation fields of the linear system, in order."""
        return ("x", "v") if self.density == "summation" else ("x", "v", "rho")


# ---- the built-in formulations -------------------------------------------------------

PRESSURES = ("symmetric", "difference")
VISCOSITIES = (None, *_schemes.SCHEMES, "monaghan")

_PRESSURE_TERMS = {
    # -sum_b m (P_a/rho_a^2 + P_b/rho_b^2) W'_ab
    "symmetric": Term(-m * (P_a / rho_a**2 + P_b / rho_b**2) * dW(1), name="pressure:symmetric"),
    # -sum_b m (P_b - P_a)/(rho_a rho_b) W'_ab
    "difference": Term(-m * (P_b - P_a) / (rho_a * rho_b) * dW(1), name="pressure:difference"),
}


def laplacian_term(scheme, field_a, field_b, coefficient, name):
    """``coefficient * L(field)`` with a Laplacian scheme, the volume ``dx`` of its
    declaration read as ``m/rho_b`` (nested: both stages)."""
    sch = _schemes.scheme(scheme)

    def stage(ns, fa, fb, operand):
        summand = ns.summand.subs({_schemes.u_a: fa, _schemes.u_b: fb, dx: m / rho_b}, simultaneous=True)
        return Term(summand, self_term=ns.self_term, operand=operand)

    chain = sch.operator.chain
    inner = None
    for i, ns in enumerate(chain):
        fa, fb = (field_a, field_b) if i == 0 else (g_a, g_b)
        inner = stage(ns, fa, fb, inner)
    return Term(coefficient * inner.summand, self_term=inner.self_term, operand=inner.operand, name=name)


#: how a viscosity with a switch (it acts on approaching pairs only, ``dot(v_ab, x_ab) < 0``) is
#: linearised: ``"averaged"``, through the switch's first-harmonic gain (the code's own
#: behaviour, to leading order); ``"off"``, as if it acted on every pair (an upper bound)
SWITCHES = ("averaged", "off")


def monaghan_term(hs, eps, switch="averaged"):
    """Monaghan (1992) artificial viscosity (no beta term: it is quadratic in the velocity):
    ``-sum_b m Pi_ab W'_ab`` with ``Pi_ab = -alpha c mu_ab / rho_ab``,
    ``mu_ab = hs min(v_ab x_ab, 0) / (x_ab^2 + eps hs^2)``, ``rho_ab = (rho_a + rho_b)/2``;
    ``hs`` is the smoothing length as a fraction of the support radius.  ``switch="off"``
    drops the ``min`` (the term acts on every pair)."""
    hs_len = hs * h
    approach = (v_a - v_b) * x_ab
    if switch == "averaged":
        approach = sp.Min(approach, 0)
    elif switch != "off":
        raise UnknownNameError("switch", switch, SWITCHES)
    mu = hs_len * approach / (x_ab**2 + eps * hs_len**2)
    Pi = -alpha * c * mu / ((rho_a + rho_b) / 2)
    return Term(-m * Pi * dW(1), name="viscosity:monaghan")


def delta_sph_term():
    """delta-SPH density diffusion (Molteni & Colagrossi 2009): ``D * L_brookshaw(rho)``
    with the volume ``m/rho_b``; ``D = delta hs c``."""
    return laplacian_term("brookshaw", rho_a, rho_b, D, "diffusion:delta-sph")


#: ``1/L_a``, the sum whose inverse renormalises a kernel gradient.
#: It is ``sum_b (x_b - x_a) W'_ab m/rho_b``, 1 in the continuum (``-int x W'(x) dx = int W = 1``).
RENORMALISATION = Term(-x_ab * dW(1) * m / rho_b, name="renormalisation")

#: the delta-SPH density diffusions: Molteni & Colagrossi (2009) and Antuono et al. (2010) /
#: Marrone et al. (2011), whose diffusive term subtracts the renormalised density gradient
DELTA_SPH_FORMS = ("molteni", "antuono")


def antuono_delta_sph_terms(eps=0, coefficient=D):
    """Antuono et al.'s delta-SPH density diffusion (continuity equation), as PySPH's
    ``ContinuityEquationDeltaSPH`` with ``ContinuityEquationDeltaSPHPreStep``:
    ``D sum_b psi_ab W'_ab V_b`` with ``psi_ab = -2 (rho_b - rho_a) x_ab/(x_ab^2 + eps h^2)
    - (g_a + g_b)`` and ``g_a = L_a sum_b (rho_b - rho_a) W'_ab V_b`` the renormalised
    density gradient (``V_b = m/rho_b``, ``D = delta h c``).  Returns the two terms (the
    second applies a neighbour sum to the gradient's output).  In the continuum both parts
    tend to ``D rho_xx``: the term is of higher order (a hyper-diffusion), which is its
    point (no diffusion of the hydrostatic density).  ``coefficient``: what multiplies the
    sum (``D`` by default; a code's ``delta h c0`` in its own ``h``)."""
    eps, D_ = sp.sympify(eps), sp.sympify(coefficient)
    volume = m / rho_b
    laplacian = Term(
        D_ * (-2) * (rho_b - rho_a) * x_ab * dW(1) * volume / (x_ab**2 + eps * h**2), name="diffusion:antuono-laplacian"
    )
    gradient = Term(L_a * (rho_b - rho_a) * dW(1) * volume, name="renormalised density gradient")
    correction = Term(-D_ * (g_a + g_b) * dW(1) * volume, operand=gradient, name="diffusion:antuono-gradient")
    return laplacian, correction


def _rational(value, what, lo=None, lo_open=False, hi=None):
    """A float parameter that enters the lattice sums, as an exact rational."""
    value = validate.real(value, what, lo=lo, lo_open=lo_open, hi=hi)
    return sp.nsimplify(value, rational=True) if not isinstance(value, sp.Rational) else value


@functools.lru_cache(maxsize=256)  # a System is immutable; building one costs ~3 ms of SymPy
def formulation(
    density="summation",
    pressure="symmetric",
    viscosity=None,
    diffusion=False,
    hs=0.5,
    eps=0.01,
    switch="averaged",
    delta_sph="molteni",
):
    """The built-in :class:`System` for a choice of density, pressure gradient and
    dissipation.  ``viscosity``: ``None``, one of the Laplacian schemes (physical
    viscosity ``nu L(v)``) or ``"monaghan"`` (artificial viscosity with smoothing length
    ``hs`` support radii and ``eps``, its switch ``switch``: see :data:`SWITCHES`);
    ``diffusion``: delta-SPH density diffusion in the continuity equation, in the form
    ``delta_sph`` (:data:`DELTA_SPH_FORMS`).  The coefficients (``nu``, ``alpha``, ``D``, ``beta``) stay
    symbolic; their values are given when the system is evaluated."""
    if density not in DENSITIES:
        raise UnknownNameError("density", density, DENSITIES)
    if pressure not in PRESSURES:
        raise UnknownNameError("pressure gradient", pressure, PRESSURES)
    if viscosity not in VISCOSITIES:
        raise UnknownNameError("viscosity", viscosity, tuple(v for v in VISCOSITIES if v))
    if diffusion and density != "continuity":
        raise SchemeError("delta-SPH density diffusion acts in the continuity equation: use density='continuity'")
    momentum = [_PRESSURE_TERMS[pressure]]
    pde_nu, effective = sp.Integer(0), ""
    parts = [density, pressure]
    if viscosity == "monaghan":
        hs_r = _rational(hs, "hs", lo=0, lo_open=True, hi=1)
        eps_r = _rational(eps, "eps", lo=0)
        momentum.append(monaghan_term(hs_r, eps_r, switch))
        pde_nu, effective = EFFECTIVE, "viscosity:monaghan"
        parts.append(f"monaghan(hs={hs_r},eps={eps_r}" + (",switch=off)" if switch == "off" else ")"))
    elif viscosity is not None:
        momentum.append(laplacian_term(viscosity, v_a, v_b, nu, f"viscosity:{viscosity}"))
        pde_nu = nu
        parts.append(f"{viscosity}-viscosity")
    continuity = [CONTINUITY] if density == "continuity" else []
    pde_D = sp.Integer(0)
    if diffusion:
        if delta_sph == "molteni":
            continuity.append(delta_sph_term())
            pde_D = D
            parts.append("delta-sph")
        elif delta_sph == "antuono":
            continuity.extend(antuono_delta_sph_terms())
            parts.append("antuono-delta-sph")  # a higher-order term: the PDE is inviscid
        else:
            raise UnknownNameError("delta-SPH form", delta_sph, DELTA_SPH_FORMS)
    return System(
        "/".join(parts),
        density,
        tuple(momentum),
        tuple(continuity),
        Pde(pde_nu, pde_D, effective),
        description=", ".join(parts),
    )
