r"""The operators of real SPH codes, in their own conventions, as declared schemes.

A code quotes its smoothing length ``h_code`` as a fraction of the support radius
(PySPH: the support is ``radius_scale * h_code``, 2 for the cubic spline and the
Wendland kernels, 3 for the quintic spline and the Gaussians) and writes its
regulariser in ``h_code`` (PySPH's ``EPS = 0.01 h_code^2``).  symsph's ``h`` is the
support radius, so ``h_code = h / radius_scale`` and ``EPS = (h / (10 radius_scale))^2``:
``(h/20)^2`` for support-2 kernels, ``(h/30)^2`` for support-3 kernels.  Each entry below
is read from the code's source (the path is cited) and declared as a neighbour sum in
symsph's symbols; nothing else is translated by hand.

The lattice is the one every symsph analysis uses: uniform, at rest, ``rho = rho_0`` and
``m = rho_0 dx`` for every particle (so PySPH's inverse volume ``V = rho/m`` is ``1/dx``);
an equation's ``rho0`` then cancels from its multiplier.  An equation's multiplier ``M`` is its rate of change on ``u = sin(k x)``
divided by ``-nu k^2 u``, ``nu`` the viscosity or diffusivity the equation is meant to
have (the ``coefficient`` of the entry says which it is, in the code's parameters).

>>> from symsph import codes
>>> op = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", hdx=1.3, nu=0.01)
>>> op.K_phi(20.0)
(7.692307692307692, 0.3846153846153846)
>>> round(float(op.wavelength_multiplier(20.0)), 6)
0.994151

PySPH's truncated Gaussians are not renormalised (their integral is ``erf(3)`` for the
Gaussian): the catalogue models them as the code has them, and :attr:`CodeOperator.notes`
says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..core.settings import Memo
from ..core.values import deprecated
from ..core import validate
from ..core.errors import DomainError, SchemeError, UnknownNameError
from ..definitions import systems as sy
from ..core.symbols import q
from ..definitions.kernels import KERNELS, Kernel, from_code_units, to_code_units
from ..definitions.kernels import kernel as get_kernel
from ..definitions.schemes import SCHEMES, NeighbourSum, Scheme, dW, dx, h, u_a, u_b, x_ab
from ..definitions.schemes import scheme as get_scheme
from ..derivation.linearise import describing_gain
from .dispersion import dispersion, orders
from .sound import Wave

__all__ = [
    "CodeOperator",
    "pysph",
    "dualsphysics",
    "sphinxsys",
    "textbook",
    "sound",
    "operator",
    "code",
    "resolve_equation",
    "scale_free",
    "check",
    "Finding",
    "CHECK_LENGTHS",
    "CODES",
    "PYSPH_KERNELS",
    "PYSPH_EQUATIONS",
    "PYSPH_SOURCE",
    "DUALSPHYSICS_KERNELS",
    "DUALSPHYSICS_EQUATIONS",
    "DUALSPHYSICS_SOURCE",
    "SPHINXSYS_KERNELS",
    "SPHINXSYS_EQUATIONS",
    "SPHINXSYS_SOURCE",
    "TEXTBOOK_KERNELS",
    "TEXTBOOK_EQUATIONS",
    "CodeSound",
    "SOUND_FORMS",
    "pysph_to_symsph",
    "symsph_to_pysph",
]

#: the PySPH sources the entries were read from (pypr/pysph at this commit)
PYSPH_SOURCE = "pypr/pysph a57e6534aff39018f18e30066252ac1a8ca8ae50"


def _pysph_gaussian(name, shape, description):
    # PySPH's 1D factor 1/(sqrt(pi) h_code) with h_code = h/3: w(q) = 3/sqrt(pi) shape(3q),
    # cut at q = 1 and not renormalised (check=False: its integral is not 1, by design)
    return Kernel(
        name, [(0, 1, 3 / sp.sqrt(sp.pi) * shape)], description=description, pysph_radius_scale=3, check=False
    )


@dataclass(frozen=True)
class _CodeKernel:
    """A code's kernel: the symsph kernel it is (support radius 1) and its radius scale."""

    symsph: object  # a built-in name or a Kernel
    radius_scale: int
    note: str = ""


#: PySPH's kernel classes (``pysph/base/kernels.py``) with ``dim = 1``
PYSPH_KERNELS = {
    "CubicSpline": _CodeKernel("cubic_spline", 2),
    "WendlandQuinticC2_1D": _CodeKernel("wendland_c2", 2),
    "WendlandQuinticC2": _CodeKernel(
        "wendland_c2", 2, "PySPH's WendlandQuintic (C2) is 2D/3D only; in 1D it is WendlandQuinticC2_1D, used here"
    ),
    "WendlandQuinticC4_1D": _CodeKernel("wendland_c4", 2),
    "WendlandQuinticC4": _CodeKernel(
        "wendland_c4", 2, "PySPH's WendlandQuinticC4 is 2D/3D only; in 1D it is WendlandQuinticC4_1D, used here"
    ),
    "WendlandQuinticC6_1D": _CodeKernel("wendland_c6", 2),
    "WendlandQuinticC6": _CodeKernel(
        "wendland_c6", 2, "PySPH's WendlandQuinticC6 is 2D/3D only; in 1D it is WendlandQuinticC6_1D, used here"
    ),
    "QuinticSpline": _CodeKernel("quintic_spline", 3, "PySPH's QuinticSpline defaults to dim = 2; dim = 1 here"),
    "Gaussian": _CodeKernel(
        _pysph_gaussian(
            "pysph_gaussian",
            sp.exp(-9 * q**2),
            "PySPH Gaussian: exp(-(3q)^2) / (sqrt(pi) h_code), cut at 3 h_code, not renormalised",
        ),
        3,
        "PySPH's Gaussian is cut at 3 h and not renormalised: its integral is erf(3) = 1 - 2.2e-5, so "
        "M -> erf(3) times the renormalised kernel's limit",
    ),
    "SuperGaussian": _CodeKernel(
        _pysph_gaussian(
            "pysph_super_gaussian",
            (sp.Rational(3, 2) - 9 * q**2) * sp.exp(-9 * q**2),
            "PySPH SuperGaussian: (3/2 - (3q)^2) exp(-(3q)^2) / (sqrt(pi) h_code), cut at 3 h_code, not renormalised",
        ),
        3,
        "PySPH's SuperGaussian is cut at 3 h and not renormalised",
    ),
}


@dataclass(frozen=True)
class _Equation:
    """One code equation on the uniform 1D lattice: ``rate / coefficient`` as a neighbour
    sum built from the code's parameters and the kernel's radius scale."""

    summand: object  # callable (params, rs) -> SymPy expression in u_a, u_b, x_ab, dx, h, dW
    coefficient: str  # what nu is, in the code's parameters
    defaults: dict
    required: tuple
    source: str
    notes: tuple = ()
    #: the equation's rate over nu is ``factor`` times the declared scheme's (the scheme is
    #: the operator normalised to approximate u_xx, so equal operators share one evaluator)
    factor: object = 1
    #: the field the operator acts on (alternatives are sought among equations on one field)
    acts_on: str = "velocity"
    #: the code's switch on the pair term, ``S(u)`` of ``u = v_ab . x_ab`` (``Min(u, 0)``: it
    #: acts on approaching pairs only), or ``None``
    switch: object = None


#: the switch variable of :attr:`_Equation.switch`
SWITCH_U = sp.Symbol("switch_u", real=True)


def _eps(rs, factor=sp.Rational(1, 100)):
    """PySPH's regulariser ``factor * h_code^2`` in symsph's ``h``."""
    return factor * (h / rs) ** 2


def _morris(weight, reg):
    """``weight * sum_b dx (u_a - u_b) x_ab W'_ab / (x_ab^2 + reg)``."""
    return weight * dx * (u_a - u_b) * x_ab * dW(1) / (x_ab**2 + reg)


def _number(value):
    return sp.nsimplify(value, rational=True)


def _brookshaw_like(weight, reg):
    """``weight * sum_b dx (u_a - u_b) W'(r) / (r + reg)``, ``r = |x_ab|`` (``x W'(x) = r W'(r)``)."""
    return weight * dx * (u_a - u_b) * x_ab * dW(1) / (x_ab**2 + reg * sp.Abs(x_ab))


def _kernel_scaled(summand, c):
    """``summand`` with every explicit length (``x_ab``, ``dx``, ``h``) times ``c`` and each
    kernel derivative ``W^(n)`` divided by ``c^(n + 1)``: the summand at lengths ``c`` times
    larger, the kernel keeping its shape (``W = w(|x|/h)/h``)."""
    derivs = [d for d in summand.atoms(sp.Derivative) if d.expr == dW(0)]
    marks = {d: sp.Dummy(f"D{i}") for i, d in enumerate(derivs)}
    marks[dW(0)] = sp.Dummy("D")
    back = {
        m: d / c ** (1 + (sum(n for _, n in d.variable_count) if isinstance(d, sp.Derivative) else 0))
        for d, m in marks.items()
    }
    return summand.xreplace(marks).xreplace({x_ab: c * x_ab, dx: c * dx, h: c * h}).xreplace(back)


def scale_free(summand):
    """True when a rate/nu summand (or a :class:`NeighbourSum` chain, the product of its
    stages) scales like ``1/length^2`` (a Laplacian over a diffusivity), i.e. it has no
    absolute length in it; decided from the declared formula.

    >>> scale_free(_morris(2, (h / 20) ** 2)), scale_free(_brookshaw_like(1, (h / 2) ** 2 / 100))
    (True, False)
    """
    s = sp.Symbol("s", positive=True)
    stages = [ns.summand for ns in summand.chain] if isinstance(summand, NeighbourSum) else [summand]
    ratio = sp.Mul(*[_kernel_scaled(e, s) / e for e in stages])
    return sp.simplify(ratio * s**2) == 1


def _canonical_chain(ns):
    """The chain with an even number of stage signs moved out: ``(-G)(-G) = G G``, so equal
    operators get equal declarations (and share a built-in's evaluator)."""
    stages = list(ns.chain)
    flips = [st.summand.could_extract_minus_sign() for st in stages]
    if sum(flips) % 2 or not any(flips):
        return ns
    inner = None
    for st, flip in zip(stages, flips):
        inner = NeighbourSum(-st.summand if flip else st.summand, self_term=st.self_term, operand=inner)
    return inner


def _gradient(sign=1):
    """PySPH's first-derivative sums, ``sign * sum_b V_b (u_b - u_a) grad W_ab``."""
    return NeighbourSum(sign * dx * (u_b - u_a) * dW(1))


def _gradient_twice(sign=1):
    inner = _gradient(sign)
    return NeighbourSum(inner.summand, operand=inner)


def _at_length(summand, h_value):
    """The scale-free summand equal to ``summand`` when the support radius is ``h_value`` (a
    number in the code's length unit): ``c^2 S(c x, c dx, c h)`` with ``c = h_value / h``."""
    c = _number(h_value) / h
    return sp.simplify(_kernel_scaled(summand, c) * c**2)


PYSPH_EQUATIONS = {
    "wc.viscosity.LaminarViscosity": _Equation(
        lambda p, rs: _morris(2, _number(p["eta"]) * (h / rs) ** 2),
        "nu",
        {"eta": 0.01},
        ("nu",),
        "pysph/sph/wc/viscosity.py, LaminarViscosity.loop: m_s 4 nu x W' / ((rho_d + rho_s)(x^2 + eta h^2)) u_ds",
        ("eta is not squared: eta = 0.01 makes the regulariser PySPH's EPS",),
    ),
    "wc.transport_velocity.MomentumEquationViscosity": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "nu",
        {},
        ("nu",),
        "pysph/sph/wc/transport_velocity.py, MomentumEquationViscosity.loop: (V_d^-2 + V_s^-2)/m_d "
        "* 2 eta_d eta_s/(eta_d + eta_s) * x W'/(x^2 + EPS) u_ds, eta = nu rho",
    ),
    "wc.gtvf.MomentumEquationViscosity": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "nu",
        {},
        ("nu",),
        "pysph/sph/wc/gtvf.py, MomentumEquationViscosity.loop: m_s/(rho_d rho_s) * 4 eta_d eta_s/(eta_d + eta_s) "
        "* x W'/(x^2 + EPS) u_ds, eta = nu rho",
    ),
    "wc.pcisph.MomentumEquationViscosity": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "nu",
        {},
        ("nu",),
        "pysph/sph/wc/pcisph.py, MomentumEquationViscosity.loop: m_s 4 nu x W'/((rho_d + rho_s)(x^2 + EPS)) u_ds",
    ),
    "iisph.ViscosityAcceleration": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "nu",
        {},
        ("nu",),
        "pysph/sph/iisph.py, ViscosityAcceleration.loop: 2 nu m_s / rho_ds * x W'/(x^2 + EPS) u_ds",
    ),
    "surface_tension.MomentumEquationViscosityAdami": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "nu (the particle arrays d_nu, s_nu)",
        {},
        ("nu",),
        "pysph/sph/surface_tension.py, MomentumEquationViscosityAdami.loop: 2 nu_d nu_s/(nu_d + nu_s) "
        "(V_d^-2 + V_s^-2)/m_d * x W'/(x^2 + EPS) u_ds",
    ),
    "surface_tension.MomentumEquationViscosityMorris": _Equation(
        lambda p, rs: _morris(2, _number(p["eta"]) ** 2 * (h / rs) ** 2),
        "nu (the particle arrays d_nu, s_nu)",
        {"eta": 0.01},
        ("nu",),
        "pysph/sph/surface_tension.py, MomentumEquationViscosityMorris.loop: m_s (nu_d + nu_s)/(rho_d rho_s) "
        "* x W'/(x^2 + eta^2 h^2) u_ds",
        ("the constructor squares eta: the default regulariser is 1e-4 h^2, not EPS",),
    ),
    "wc.viscosity.LaminarViscosityDeltaSPH": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "nu",
        {"dim": 1, "rho0": 1.0},
        ("nu",),
        "pysph/sph/wc/viscosity.py, LaminarViscosityDeltaSPH.loop: 2 (dim + 2) nu rho0 (u_ds . x)/(x^2 + EPS) "
        "W' m_s/(rho_s rho_d)",
        (
            "in 1D (u.x) x/|x|^2 = u: the 2 (dim + 2) factor of the d-dimensional identity "
            "sum (u.x) grad W/r^2 ~ (lap u + 2 grad div u)/(2 (d + 2)) leaves 3 nu u_xx (shear and bulk parts)",
        ),
        lambda p: sp.Integer(int(p["dim"]) + 2),
    ),
    "wc.basic.MomentumEquationDeltaSPH": _Equation(
        # alpha h c0 rho0 sum (u.x)/(x^2 + EPS) W' m_s/(rho_s rho_d); its viscosity in d
        # dimensions is alpha h c0 / (2 (d + 2)) (Antuono et al. 2010): the rate / nu
        lambda p, rs: _morris(2, _eps(rs)),
        "alpha h c0 / (2 (dim + 2))",
        {"dim": 1, "alpha": 1.0, "rho0": 1.0},
        ("c0",),
        "pysph/sph/wc/basic.py, MomentumEquationDeltaSPH.loop: alpha h c0 rho0 (u_ds . x)/(x^2 + EPS) W' "
        "m_s/(rho_s rho_d) (the viscous term only: the pressure is MomentumEquation's)",
        (
            "in 1D it is 3 nu u_xx for nu = alpha h c0/6, as LaminarViscosityDeltaSPH",
            "dim is not a constructor argument of this class: it says which d-dimensional viscosity "
            "alpha h c0/(2 (dim + 2)) the term is compared with",
        ),
        lambda p: sp.Integer(int(p["dim"]) + 2),
    ),
    "wc.viscosity.ClearyArtificialViscosity": _Equation(
        # factor eta = 16 (mu/2)/rho^2 with mu = alpha h c rho/8: -alpha h c sum dx u x W'/(x^2+EPS),
        # over nu = alpha h c/8: -8 sum dx u x W'/(x^2 + EPS) = -4 times the normalised form
        lambda p, rs: _morris(2, _eps(rs)),
        "alpha h c / 8 (mu/rho, PySPH's mu = alpha h c rho / 8)",
        {"dim": 1, "alpha": 1.0},
        ("c0",),
        "pysph/sph/wc/viscosity.py, ClearyArtificialViscosity.loop: -m_s factor mu_d mu_s/(rho_d rho_s "
        "(mu_d + mu_s)) (u_ds . x)/(x^2 + EPS) W', factor 16 (20 in 3D), no u.x < 0 switch",
        (
            "anti-diffusive on a uniform lattice as written: M is -4 times LaminarViscosity's",
            "c0 stands for the particle arrays' sound speed d_cs, s_cs (the constructor takes dim and alpha)",
        ),
        lambda p: -sp.Rational(20 if int(p["dim"]) == 3 else 16, 4),
    ),
    "wc.edac.EDACEquation": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "nu (the pressure diffusivity)",
        {},
        ("nu",),
        "pysph/sph/wc/edac.py, EDACEquation.loop, its diffusion term: (V_d^-2 + V_s^-2)/m_d "
        "* 2 nu rho_d rho_s/(rho_d + rho_s) * x W'/(x^2 + EPS) (p_d - p_s)",
        ("the field is the pressure p; the equation's other term couples p to the velocity",),
        1,
        "pressure",
    ),
    "gas_dynamics.basic.ADKEAccelerations": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "g1 h c (the conductivity H at rest: div v = 0)",
        {},
        ("g1",),
        "pysph/sph/gas_dynamics/basic.py, ADKEAccelerations.loop, the energy equation's conduction: "
        "0.5 m_s 2 x W' (H_d + H_s)(e_d - e_s)/(rho_ds (x^2 + EPS)), H = g1 h c + g2 h^2 (|div| - div)",
        (
            "the field is the specific energy e; the constructor sets g2 = g1 (the g2 argument is ignored), "
            "which a lattice at rest does not see",
        ),
        1,
        "energy",
    ),
    "wc.viscosity.MonaghanSignalViscosityFluids": _Equation(
        # nu_a = alpha h c_a / 8, eta = nu_a nu_b/(nu_a rho_a + nu_b rho_b) = nu/(2 rho):
        # a = 8 nu/h_code sum V (v.x) grad W / (r + 0.01 h_code^2), and (v.x) grad W = v r W'
        lambda p, rs: 8 / (h / rs) * dx * (u_a - u_b) * x_ab * dW(1) / (sp.Abs(x_ab) + _eps(rs)),
        "alpha h c / 8",
        {},
        ("alpha", "h"),
        "pysph/sph/wc/viscosity.py, MonaghanSignalViscosityFluids.loop: force = -16 eta (v.x)/(HIJ (RIJ + "
        "0.01 HIJ^2)), a += -m_s force DWIJ, eta = nu_a nu_b/(nu_a rho_a + nu_b rho_b), nu = 0.125 alpha h c",
        (
            "RIJ + 0.01 HIJ^2 adds a length to an area: the operator depends on the length unit, so the code's "
            "smoothing length h (in that unit) is a parameter",
        ),
    ),
    "surface_tension.ShadlooViscosity": _Equation(
        # mu = 0.125 alpha h c rho (harmonic mean of equal values), V = rho/m = 1/dx:
        # a = -8 mu dx^2 sum v r W'/(r^2 + EPS) = -4 rho dx nu (the normalised form) = -4 m nu L
        lambda p, rs: _morris(2, _eps(rs)),
        "alpha h c / 8 (mu/rho, mu = 0.125 alpha h c rho)",
        {},
        ("alpha", "m"),
        "pysph/sph/surface_tension.py, ShadlooViscosity.loop: piij = 8 mu12 (v.x)/(V_d V_s (x^2 + EPS)), "
        "a += -piij DWIJ, mu = 0.125 alpha h c rho, V the inverse volume",
        (
            "no 1/m_d (a force, not an acceleration) and the sign of a -grad W term: M = -4 m, m the particle "
            "mass in the code's unit",
        ),
        lambda p: -4 * _number(p["m"]),
    ),
    "basic_equations.VelocityGradient2D.twice": _Equation(
        lambda p, rs: _gradient_twice(),
        "1 (the second derivative two gradients make)",
        {},
        (),
        "pysph/sph/basic_equations.py, VelocityGradient2D.loop: d_v00 += m_s/rho_s (-VIJ[0]) DWIJ[0], i.e. "
        "sum_b V_b (u_b - u_a) grad W; applied to its own output",
        (
            "two SPH gradients make symsph's nested Laplacian: M >= 0 by structure, M = 0 at the Nyquist wave "
            "(the 2 dx wave is not damped at all)",
        ),
    ),
    "wc.gtvf.VelocityGradient.twice": _Equation(
        # Vj (uhat_i - uhat_j) DWIJ = -sum V (u_b - u_a) grad W: minus the gradient; twice, the signs cancel
        lambda p, rs: _gradient_twice(-1),
        "1 (the second derivative two gradients make)",
        {},
        (),
        "pysph/sph/wc/gtvf.py, VelocityGradient.loop: d_gradvhat += Vj uhatij DWIJ, uhatij = d_uhat - s_uhat "
        "(minus basic_equations' gradient); applied to its own output",
        (
            "its sign is opposite to basic_equations.VelocityGradient2D's; applied twice the signs cancel and "
            "it is the nested Laplacian",
        ),
    ),
    "gas_dynamics.gsph.GSPHGradients.twice": _Equation(
        lambda p, rs: _gradient_twice(),
        "1 (the second derivative two gradients make)",
        {},
        (),
        "pysph/sph/gas_dynamics/gsph.py, GSPHGradients.loop: sum_b m_b/rho_b (f_b - f_a) DWI; applied to its "
        "own output",
        ("the field is any of p, u, v, w; DWI uses h_a, equal to HIJ on a uniform lattice",),
        1,
        "any",
    ),
    "gas_dynamics.basic.MPMAccelerations": _Equation(
        lambda p, rs: _brookshaw_like(1, sp.Rational(1, 100) * (h / rs) ** 2),
        "1 (d_del2e is used as the Laplacian of e, in the alpha2 switch only)",
        {},
        ("h",),
        "pysph/sph/gas_dynamics/basic.py, MPMAccelerations.loop: d_del2e += m_s/rho_s (e_d - e_s) Fij/(RIJ + EPS), "
        "Fij = dW/dr",
        (
            "half Brookshaw's 2 sum V (e_a - e_b) W'/r, and RIJ + EPS adds a length to an area: the operator "
            "depends on the length unit (the particles' h in that unit is a parameter)",
        ),
        1,
        "energy",
    ),
}

#: DualSPHysics's sources (DualSPHysics/DualSPHysics at this commit)
DUALSPHYSICS_SOURCE = "DualSPHysics/DualSPHysics ef3721a861fda961f0e2f9ec4cd317b19de99086"

#: the Wendland C2 function of 2D and 3D, ``(1 + 4r)(1 - r)^4`` (``r = |x|/support``), which
#: DualSPHysics and SPHinXsys use in every dimension (in 1D it is not the 1D Wendland C2,
#: ``(1 + 3r)(1 - r)^3``, that PySPH's ``WendlandQuinticC2_1D`` is); normalised in 1D
WENDLAND_C2_2D3D = Kernel(
    "wendland_c2_2d3d",
    [(0, 1, sp.Rational(3, 2) * (1 - q) ** 4 * (1 + 4 * q))],
    description="Wendland C2 of 2D/3D, (1 + 4q)(1 - q)^4, normalised in 1D",
)

#: DualSPHysics's kernels (``src/source/FunSphKernel.h``): support ``2 h`` for both; the
#: code has 2D and 3D only, so the 1D-normalised shape is used (a multiplier does not see the
#: normalisation of a normalised kernel)
DUALSPHYSICS_KERNELS = {
    "Wendland": _CodeKernel(
        WENDLAND_C2_2D3D,
        2,
        "DualSPHysics has no 1D kernels: its Wendland function (1 + 2q)(1 - q/2)^4, normalised in 1D",
    ),
    "Cubic": _CodeKernel(
        "cubic_spline",
        2,
        "DualSPHysics has no 1D kernels: the cubic spline shape, normalised "
        "in 1D (its tensile correction acts on the pressure only)",
    ),
}

_DS_ETA2 = sp.Rational(1, 100)  # Eta2 = (0.1 h)^2

DUALSPHYSICS_EQUATIONS = {
    "Laminar": _Equation(
        lambda p, rs: _morris(2, _DS_ETA2 * (h / rs) ** 2),
        "visco (kinematic)",
        {},
        ("visco",),
        "src/source/JSphCpu.cpp, InteractionForcesFluid, ViscoTreatment 3 (laminar): temp = 4 visco/((rr2 + Eta2) "
        "(rho_a + rho_b)), ace += m_b temp (r.grad W) dv, Eta2 = (0.1 h)^2",
    ),
    "LaminarSPS": _Equation(
        lambda p, rs: _morris(2, _DS_ETA2 * (h / rs) ** 2),
        "visco (kinematic)",
        {},
        ("visco",),
        "src/source/JSphCpu.cpp, InteractionForcesFluid, ViscoTreatment 2 (laminar + SPS): the laminar term as "
        "ViscoTreatment 3 plus the SPS stress sum m_b (tau_a/rho_a^2 + tau_b/rho_b^2) grad W",
        (
            "the SPS eddy viscosity is proportional to |strain|, so its stress is second order in the wave's "
            "amplitude: on a linear wave only the laminar term acts",
        ),
    ),
    "Artificial": _Equation(
        # pi = -alpha c0 h (v.r)/(r^2 + Eta2)/rho_bar, ace -= m_b pi grad W: in 1D
        # alpha c0 h sum V v r W'/(r^2 + Eta2) = (alpha h c0 / 2) times the normalised form
        lambda p, rs: _morris(2, _DS_ETA2 * (h / rs) ** 2),
        "alpha h c0 / 2 (its viscosity on a 1D lattice without the switch; alpha = Visco)",
        {},
        ("alpha", "c0"),
        "src/source/JSphCpu.cpp, InteractionForcesFluid, ViscoTreatment 1 (artificial): if dot < 0: amubar = "
        "h dot/(rr2 + Eta2), pi_visc = -visco cbar amubar/robar m_b, ace -= pi_visc grad W",
        (
            "its switch dot = v.r < 0 (approaching pairs only) is not linear: switch='averaged' (the default) "
            "models it by its first-harmonic gain, 1/2 (derived), within the switched runs' measured spread; "
            "switch='off' is the term acting on every pair (an upper bound)",
        ),
        switch=sp.Min(SWITCH_U, 0),
    ),
    "DDT.Molteni": _Equation(
        lambda p, rs: _morris(2, _DS_ETA2 * (h / rs) ** 2),
        "delta h c0 (DDTkh c0 / 2, DDTkh = 2 h delta)",
        {"delta": 0.1},
        ("c0",),
        "src/source/JSphCpu.cpp, InteractionForcesFluid, DensityDT 1 (Molteni & Colagrossi): visc_densi = DDTkh "
        "cbar (rho_a/rho_b - 1)/(rr2 + Eta2), ar += visc_densi (r.grad W) m_b",
        ("the field is the density",),
        1,
        "density",
    ),
    "DDT.Fourtakas": _Equation(
        lambda p, rs: _morris(2, _DS_ETA2 * (h / rs) ** 2),
        "delta h c0 (DDTkh c0 / 2, DDTkh = 2 h delta)",
        {"delta": 0.1},
        ("c0",),
        "src/source/JSphCpu.cpp, InteractionForcesFluid, DensityDT 2 (Fourtakas et al. 2019): visc_densi = DDTkh "
        "cbar ((rho_b - rho_a) - drho_H)/(rr2 + Eta2), ar -= visc_densi (r.grad W) m_b/rho_b",
        (
            "the field is the density; without gravity the hydrostatic part drho_H is 0 and the term is "
            "Molteni & Colagrossi's",
        ),
        1,
        "density",
    ),
}

#: SPHinXsys's sources (Xiangyu-Hu/SPHinXsys at this commit)
SPHINXSYS_SOURCE = "Xiangyu-Hu/SPHinXsys 9f33297dc609355dfe36f55426c8a64c35cb80d5"

#: SPHinXsys's kernels (``src/shared/kernels``): cut-off ``2 h``; ``h = 1.3 dp`` by default
SPHINXSYS_KERNELS = {
    "KernelWendlandC2": _CodeKernel(
        WENDLAND_C2_2D3D,
        2,
        "SPHinXsys's KernelWendlandC2 is (1 + 2q)(1 - q/2)^4 in every dimension (factor 3/(4h) in 1D)",
    ),
    "KernelCubicBSpline": _CodeKernel("cubic_spline", 2),
}

SPHINXSYS_EQUATIONS = {
    "fluid_dynamics.ViscousForceInner": _Equation(
        # dv/dt = (1/rho) sum 2 mu (v_i - v_j)/(r + 0.01 h) dW/dr V_j: 2 nu sum V v W'(r)/(r + 0.01 h)
        lambda p, rs: _brookshaw_like(2, (h / rs) / 100),
        "mu / rho",
        {},
        ("mu",),
        "src/shared/particle_dynamics/fluid_dynamics/viscous_dynamics.hpp, ViscousForce<Inner<>, FixedViscosity>: "
        "vel_derivative = (v_i - v_j)/(r_ij + 0.01 h), force += e.(2 e) mu vel_derivative dW_ij V_j, times V_i",
        ("r + 0.01 h (not r^2 + 0.01 h^2): a length regularises a length, so the operator is scale free",),
    ),
    "fluid_dynamics.ViscousForceCK": _Equation(
        lambda p, rs: _morris(2, _eps(rs)),
        "mu / rho",
        {},
        ("mu",),
        "src/shared/shared_ck/particle_dynamics/fluid_dynamics/viscous_force.hpp: vel_derivative = "
        "(v_i - v_j)/(|r|^2 + 0.01 h^2), force += r.(2 e) mu vel_derivative dW_ij V_j",
    ),
    "diffusion_reaction.DiffusionRelaxationInner": _Equation(
        lambda p, rs: 2 * dx * (u_a - u_b) * dW(1) / x_ab,
        "the diffusion coefficient D",
        {},
        ("D",),
        "src/shared/particle_dynamics/diffusion_reaction_dynamics/diffusion_dynamics.hpp, DiffusionRelaxation"
        "<Inner<KernelGradientInner>>: d_species += D (phi_i - phi_j) 2 dW_ij V_j / r_ij",
        ("Brookshaw's form with no regulariser",),
        1,
        "species",
    ),
}

#: the textbook forms (cited per entry); kernels in symsph's names with the support radius
#: their authors use (``2 h`` for the cubic spline and the Wendland kernels, ``2.5 h`` for
#: the quartic spline, ``3 h`` for the quintic spline and the Gaussians)
TEXTBOOK_KERNELS = {
    "cubic_spline": _CodeKernel("cubic_spline", 2),
    "quartic_spline": _CodeKernel("quartic_spline", sp.Rational(5, 2)),
    "quintic_spline": _CodeKernel("quintic_spline", 3),
    "wendland_c2": _CodeKernel("wendland_c2", 2),
    "wendland_c4": _CodeKernel("wendland_c4", 2),
    "wendland_c6": _CodeKernel("wendland_c6", 2),
    "gaussian": _CodeKernel("gaussian", 3),
    "super_gaussian": _CodeKernel("super_gaussian", 3),
}

TEXTBOOK_EQUATIONS = {
    "morris1997": _Equation(
        lambda p, rs: _morris(2, sp.Rational(1, 100) * (h / rs) ** 2),
        "mu / rho",
        {},
        ("mu",),
        "Morris, Fox & Zhu, J. Comput. Phys. 136 (1997) 214: dv_a/dt = sum_b m_b (mu_a + mu_b) x_ab.grad_a W_ab "
        "/ (rho_a rho_b (x_ab^2 + 0.01 h^2)) v_ab",
    ),
    "cleary_monaghan1999": _Equation(
        lambda p, rs: _morris(2, sp.Rational(1, 100) * (h / rs) ** 2),
        "k / (rho c), the thermal diffusivity",
        {},
        ("k",),
        "Cleary & Monaghan, J. Comput. Phys. 148 (1999) 227: c dT_a/dt = sum_b 4 m_b k_a k_b/(rho_a rho_b "
        "(k_a + k_b)) T_ab x_ab.grad_a W_ab/(x_ab^2 + 0.01 h^2)",
        ("the field is the temperature",),
        1,
        "temperature",
    ),
    "espanol_revenga2003": _Equation(
        # m dv_i/dt = -sum_j F_ij/(d_i d_j) [(5 eta/3 - zeta) v_ij + 5 (zeta + eta/3) e (e.v_ij)],
        # F = -W'/r, d = 1/dx: in 1D e (e.v) = v, a = (5 eta/3 + 2 zeta)/rho * 2 sum dx v W'/r
        lambda p, rs: 2 * dx * (u_a - u_b) * dW(1) / x_ab,
        "(4 eta/3 + zeta) / rho, a longitudinal wave's",
        {"zeta": 0.0},
        ("eta",),
        "Espanol & Revenga, Phys. Rev. E 67 (2003) 026705, the SDPD friction force: -(5 eta/3 - zeta) F_ij/(d_i d_j) "
        "v_ij - 5 (zeta + eta/3) F_ij/(d_i d_j) e_ij (e_ij.v_ij), F = -W'/r (zeta = 0 form read from "
        "lammps/lammps src/DPD-SMOOTH/pair_sdpd_taitwater_isothermal.cpp)",
        (
            "the coefficients assume an isotropic 3D neighbourhood: on a 1D lattice a longitudinal wave feels "
            "5 eta/3 + 2 zeta instead of 4 eta/3 + zeta",
        ),
        lambda p: (
            (sp.Rational(5, 3) * _number(p["eta"]) + 2 * _number(p["zeta"]))
            / (sp.Rational(4, 3) * _number(p["eta"]) + _number(p["zeta"]))
        ),
    ),
}


@dataclass(frozen=True)
class CodeOperator:
    """One code equation with one kernel at one ``h_code/dx``: the symsph side
    (:attr:`scheme`, :attr:`kernel`, ``phi``) and the code's (names, parameters).  The
    equation's multiplier is ``factor`` times the scheme's (``factor`` is 1 unless the code
    scales the operator: 3 for delta-SPH's viscous terms in 1D, -4 for Cleary's)."""

    code: str
    equation: str
    kernel_name: str
    hdx: float
    params: dict
    scheme: Scheme
    kernel: Kernel
    radius_scale: int
    coefficient: str
    source: str
    notes: tuple = field(default=())
    factor: float = 1.0
    acts_on: str = "velocity"
    #: False when the code's formula holds an absolute length (it was evaluated at ``params["h"]``)
    scale_free: bool = True

    @property
    def phi(self):
        """``dx/h`` with ``h`` symsph's support radius, ``radius_scale * h_code``."""
        return 1.0 / (float(self.radius_scale) * self.hdx)

    def K_phi(self, wavelength_over_dx):
        """``(K, phi)`` of a wave ``wavelength_over_dx`` particle spacings long."""
        wl = validate.real(wavelength_over_dx, "wavelength_over_dx", lo=0, lo_open=True)
        return wl * self.phi, self.phi

    @property
    def dispersion(self):
        return dispersion(self.scheme, self.kernel)

    def multiplier(self, K_value, phi_value=None, precision=None):
        """``M(K, phi)``: the rate on ``u = sin(k x)`` divided by ``-nu k^2 u`` (float, or
        mpmath at ``precision`` digits from the exact lattice sum), ``K = lambda/h`` and
        ``phi = dx/h`` in symsph's units (``h`` the support radius).  :meth:`K_phi`
        converts a wavelength in particle spacings, :meth:`wavelength_multiplier` takes one.

        ``phi`` must be this operator's (:attr:`phi`) when the code's formula holds an
        absolute length (``scale_free`` false).  The one-argument form
        ``multiplier(wavelength_over_dx)`` is deprecated."""
        if phi_value is None:
            deprecated(
                "CodeOperator.multiplier(wavelength_over_dx)",
                "CodeOperator.multiplier(K, phi) or CodeOperator.wavelength_multiplier(wavelength_over_dx)",
            )
            return self.wavelength_multiplier(K_value, precision=precision)
        if not self.scale_free and abs(float(phi_value) - self.phi) > 1e-12 * self.phi:
            raise DomainError(
                f"{self.code} {self.equation} holds an absolute length (evaluated at h_code/dx = "
                f"{self.hdx:g}): phi must be its phi = {self.phi:.12g}"
            )
        M = self.dispersion.multiplier(K_value, phi_value, precision=precision)
        return M if self.factor == 1 else self.factor * M

    def wavelength_multiplier(self, wavelength_over_dx, precision=None):
        """``M`` of a wave ``wavelength_over_dx`` particle spacings long, at this operator's spacing."""
        K, ph = self.K_phi(wavelength_over_dx)
        M = self.dispersion.multiplier(K, ph, precision=precision)
        return M if self.factor == 1 else self.factor * M


@dataclass(frozen=True)
class _Code:
    """One code: its kernel classes, its equations and the source they were read from."""

    label: str
    kernels: dict
    equations: dict
    source: str


def _codes():
    return {
        "pysph": _Code("PySPH", PYSPH_KERNELS, PYSPH_EQUATIONS, PYSPH_SOURCE),
        "dualsphysics": _Code("DualSPHysics", DUALSPHYSICS_KERNELS, DUALSPHYSICS_EQUATIONS, DUALSPHYSICS_SOURCE),
        "sphinxsys": _Code("SPHinXsys", SPHINXSYS_KERNELS, SPHINXSYS_EQUATIONS, SPHINXSYS_SOURCE),
        "textbook": _Code("textbook", TEXTBOOK_KERNELS, TEXTBOOK_EQUATIONS, "the papers cited per entry"),
    }


#: the codes in the catalogue
CODES = tuple(_codes())


def code(name):
    """The :class:`_Code` called ``name`` (``"pysph"``)."""
    table = _codes()
    if name not in table:
        raise UnknownNameError("code", name, tuple(table))
    return table[name]


def resolve_equation(code_name, name):
    """The full name of ``code_name``'s equation ``name``: the full path, or its last parts
    when they name one equation (``"LaminarViscosity"``, ``"gtvf.MomentumEquationViscosity"``).

    >>> resolve_equation("pysph", "LaminarViscosity")
    'wc.viscosity.LaminarViscosity'
    """
    entry = code(code_name)
    if name in entry.equations:
        return name
    found = [full for full in entry.equations if full.endswith("." + name)]
    if len(found) == 1:
        return found[0]
    if found:
        raise SchemeError(f"{entry.label} equation {name!r} is ambiguous: {', '.join(found)}")
    raise UnknownNameError(f"{entry.label} equation", name, tuple(entry.equations))


def operator(code_name, equation, kernel, hdx, switch="averaged", **params):
    """The equation ``equation`` of ``code_name`` with the code's kernel class ``kernel`` at
    the code's ``hdx = h_code/dx`` (see :func:`pysph`).  ``switch``: for an equation whose
    pair term acts on approaching pairs only, ``"averaged"`` (its first-harmonic gain,
    :func:`symsph.derivation.linearise.describing_gain`) or ``"off"`` (every pair)."""
    switch = validate.choice(switch, "switch", sy.SWITCHES)
    entry = code(code_name)
    if equation not in entry.equations:
        raise UnknownNameError(f"{entry.label} equation", equation, tuple(entry.equations))
    if kernel not in entry.kernels:
        raise UnknownNameError(f"{entry.label} kernel", kernel, tuple(entry.kernels))
    eq, ck = entry.equations[equation], entry.kernels[kernel]
    hdx = validate.real(hdx, "hdx", lo=0, lo_open=True)
    if 1.0 / (float(ck.radius_scale) * hdx) > 1:
        raise DomainError(
            f"hdx = {hdx:g} with {kernel} (support {ck.radius_scale} h) leaves fewer than "
            "one neighbour per support radius on each side"
        )
    # the equation's own constructor arguments only: a name it does not take is refused,
    # never silently ignored
    known = set(eq.defaults) | set(eq.required)
    unknown = sorted(set(params) - known)
    if unknown:
        raise SchemeError(f"{equation} takes no parameter {unknown[0]!r}; its parameters: {', '.join(sorted(known))}")
    values = {**eq.defaults, **params}
    for name, value in values.items():
        validate.real(value, name, lo=0, lo_open=name not in ("eta", "zeta"))
    missing = [r for r in eq.required if r not in values]
    if missing == ["h"]:
        raise SchemeError(
            f"{equation} needs 'h', the smoothing length in the code's length unit (its formula depends on the unit)"
        )
    if missing:
        role = (
            "it scales the operator" if _factor_takes(eq, missing[0]) else f"its {eq.coefficient.split(' ')[0]} sets nu"
        )
        raise SchemeError(f"{equation} needs {missing[0]!r} ({role})")
    rs = ck.radius_scale
    summand = eq.summand(values, rs)
    free = scale_free(summand)
    if isinstance(summand, NeighbourSum):
        summand = _canonical_chain(summand)
        # an operator applied twice: a built-in scheme when it is one (shared evaluator and cache)
        sch = Scheme(
            f"code:{' o '.join(sp.sstr(ns.summand) for ns in summand.chain)}",
            summand,
            description=eq.source,
            reference=f"{entry.source}: {eq.source.split(',')[0]}",
        )
        sch = next((b for b in map(get_scheme, SCHEMES) if b.content_key == sch.content_key), sch)
        return _finish(code_name, equation, kernel, hdx, values, sch, ck, eq, free, switch)
    if not free:
        if "h" not in values:
            raise SchemeError(f"{equation} depends on the length unit: give the smoothing length h in the code's unit")
        # the code's h is h_code; symsph's support radius is radius_scale times it
        summand = _at_length(summand, rs * _number(values["h"]))
    # named by content: equations that are the same operator share one evaluator and cache
    sch = Scheme(
        f"code:{sp.sstr(summand)}",
        NeighbourSum(summand),
        description=eq.source,
        reference=f"{entry.source}: {eq.source.split(',')[0]}",
    )
    return _finish(code_name, equation, kernel, hdx, values, sch, ck, eq, free, switch)


def _factor_takes(eq, name):
    """Whether the equation's factor changes with its parameter ``name`` (Shadloo's ``-4 m``)."""
    if not callable(eq.factor):
        return False
    base = {**eq.defaults, **{r: 1.0 for r in eq.required}}
    return eq.factor(base) != eq.factor({**base, name: 2.0})


def _finish(code_name, equation, kernel, hdx, values, sch, ck, eq, free, switch="averaged"):
    rs = ck.radius_scale
    kern = get_kernel(ck.symsph)
    notes = tuple(n for n in (ck.note,) if n) + eq.notes
    factor = eq.factor(values) if callable(eq.factor) else eq.factor
    if eq.switch is not None and switch == "averaged":
        factor = factor * describing_gain(eq.switch, SWITCH_U)
    return CodeOperator(
        code_name,
        equation,
        kernel,
        float(hdx),
        dict(values),
        sch,
        kern,
        rs,
        eq.coefficient,
        eq.source,
        notes,
        int(factor) if sp.Integer(factor) == factor else float(factor),
        eq.acts_on,
        free,
    )


def dualsphysics(equation, kernel, hdx, **params):
    """DualSPHysics's ``equation`` (:data:`DUALSPHYSICS_EQUATIONS`: ``"Laminar"``,
    ``"Artificial"``, ``"DDT.Molteni"``, ...) with its kernel ``"Wendland"`` or ``"Cubic"`` at
    ``hdx = h/dp`` (DualSPHysics's ``h``: the support is ``2 h``)."""
    return operator("dualsphysics", equation, kernel, hdx, **params)


def sphinxsys(equation, kernel, hdx, **params):
    """SPHinXsys's ``equation`` (:data:`SPHINXSYS_EQUATIONS`) with its kernel class at
    ``hdx = h/dp`` (SPHinXsys's smoothing length; the cut-off is ``2 h``, default ``h = 1.3 dp``)."""
    return operator("sphinxsys", equation, kernel, hdx, **params)


def textbook(equation, kernel, hdx, **params):
    """A textbook form (:data:`TEXTBOOK_EQUATIONS`: ``"morris1997"``, ``"cleary_monaghan1999"``,
    ``"espanol_revenga2003"``) with a symsph kernel at its authors' ``h/dx`` (see
    :data:`TEXTBOOK_KERNELS` for the support each kernel has in their ``h``)."""
    return operator("textbook", equation, kernel, hdx, **params)


def pysph(equation, kernel, hdx, **params):
    """The PySPH equation ``equation`` (its path under ``pysph.sph``) with PySPH's kernel
    class ``kernel`` at PySPH's ``hdx = h/dx``; ``params`` are the equation's constructor
    arguments (the viscosity ``nu`` etc.; they set which ``nu`` divides, not ``M``)."""
    return operator("pysph", equation, kernel, hdx, **params)


@dataclass(frozen=True)
class Finding:
    """One derived property of a code's equation that its user should know."""

    code: str
    equation: str
    kind: str  # "anti-diffusive", "scaled", "length-unit", "bias", "undamped-nyquist", "unstable",
    #                  "same-operator"
    text: str
    value: float | None = None

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("Finding.as_record()", "Finding.to_dict()")
        return self.to_dict()

    def to_dict(self):
        """Plain JSON data: every field, named."""
        return {"code": self.code, "equation": self.equation, "kind": self.kind, "text": self.text, "value": self.value}


#: the length units at which a scale-dependent equation is compared (``h`` in the code's unit)
CHECK_LENGTHS = (0.01, 1.0, 100.0)


def _probe(code_name, equation, kernel, hdx, h_value=1.0):
    eq = code(code_name).equations[equation]
    values = {r: (h_value if r == "h" else 1.0) for r in eq.required}
    return operator(code_name, equation, kernel, hdx, **values)


#: the findings that make an operator a poor choice (never offered by ``advise`` unless asked)
FLAGS = ("anti-diffusive", "length-unit", "undamped-nyquist", "unstable")


def operator_findings(op, long_wavelength=1e4):
    """The :class:`Finding` list of one :class:`CodeOperator` at its ``hdx``, each derived
    from the operator: ``anti-diffusive`` (``M < 0`` on a ``long_wavelength`` dx wave),
    ``scaled`` (``M`` far from 1), ``length-unit`` (``M`` depends on the unit of length:
    compared at :data:`CHECK_LENGTHS`), ``bias`` (the continuum limit as ``dx/h -> 0`` and
    then ``lambda/h -> oo``), ``undamped-nyquist`` (``M = 0`` on the ``2 dx`` wave) and
    ``unstable`` (a resolvable wave with ``M < 0`` at this spacing)."""
    from .stability import stability_margin

    code_name, name, hdx = op.code, op.equation, op.hdx
    entry = code(code_name)
    found = []
    M_long = float(op.wavelength_multiplier(long_wavelength))
    if M_long < 0:
        found.append(
            Finding(
                code_name,
                name,
                "anti-diffusive",
                f"anti-diffusive on a uniform lattice: M = {M_long:.4g} on a {long_wavelength:g} dx "
                "wave (every wave grows)",
                M_long,
            )
        )
    elif abs(M_long - 1) > 0.05:
        found.append(
            Finding(
                code_name,
                name,
                "scaled",
                f"M = {M_long:.4g} on a {long_wavelength:g} dx wave: the operator is {M_long:.3g} times "
                f"the intended one ({entry.equations[name].coefficient})",
                M_long,
            )
        )
    if not op.scale_free:
        values = [
            float(_probe(code_name, name, op.kernel_name, hdx, H).wavelength_multiplier(long_wavelength))
            for H in CHECK_LENGTHS
        ]
        found.append(
            Finding(
                code_name,
                name,
                "length-unit",
                "depends on the length unit: M = "
                + ", ".join(f"{v:.4g} (h = {H:g})" for v, H in zip(values, CHECK_LENGTHS)),
                max(values) - min(values),
            )
        )
    bias = op.factor * (1 + float(op.dispersion.continuum_error(1e8))) - 1
    if abs(bias) > 1e-6 and not M_long < 0:
        found.append(
            Finding(
                code_name,
                name,
                "bias",
                f"does not converge: B -> {bias:.3g} as dx/h -> 0 and then lambda/h -> oo",
                bias,
            )
        )
    M_nyquist = float(op.wavelength_multiplier(2.0))
    if abs(M_nyquist) <= 1e-12 * abs(M_long):
        found.append(
            Finding(
                code_name,
                name,
                "undamped-nyquist",
                f"the 2 dx wave is not damped: M = {M_nyquist:.2g} there (grid-scale noise stays)",
                M_nyquist,
            )
        )
    if op.factor > 0:
        margin = stability_margin(op.scheme, op.kernel, op.phi)
        if margin.M_min < 0:
            found.append(
                Finding(
                    code_name,
                    name,
                    "unstable",
                    f"unstable at h/dx = {hdx:g}: M = {op.factor * margin.M_min:.3g} on the "
                    f"{margin.K_at_min / op.phi:.4g} dx wave",
                    op.factor * margin.M_min,
                )
            )
    return found


def check(code_name, kernel=None, hdx=1.3, long_wavelength=1e4, progress=None):
    """The :class:`Finding` list of every equation of ``code_name`` with ``kernel`` (default
    the code's first kernel class) at ``hdx``, each derived from the operator itself: the
    sign and size of ``M`` on long waves (``long_wavelength`` dx), whether it depends on the
    length unit (``M`` at :data:`CHECK_LENGTHS`), the continuum limit's bias, lattice
    stability at this spacing, and which equations are the same operator."""
    entry = code(code_name)
    kernel = kernel or next(iter(entry.kernels))
    if kernel not in entry.kernels:
        raise UnknownNameError(f"{entry.label} kernel", kernel, tuple(entry.kernels))
    found, groups = [], {}
    names = list(entry.equations)
    for i, name in enumerate(names, 1):
        if progress:
            progress(f"[{i}/{len(names)}] {name}")
        op = _probe(code_name, name, kernel, hdx)
        eq = entry.equations[name]
        # a factor that takes a parameter (Shadloo's -4 m) is its own operator, not a coincidence at m = 1
        own = any(_factor_takes(eq, p) for p in eq.required)
        groups.setdefault((op.scheme.name, op.factor, name if own else None), []).append(name)
        found.extend(operator_findings(op, long_wavelength))
    for members in groups.values():
        if len(members) > 1:
            for name in members:
                others = [m for m in members if m != name]
                found.append(
                    Finding(
                        code_name,
                        name,
                        "same-operator",
                        "the same operator as " + ", ".join(others) + " on a uniform lattice",
                    )
                )
    order = {n: i for i, n in enumerate(names)}
    return sorted(found, key=lambda f: order[f.equation])


# ---- the codes' sound-wave equations --------------------------------------------------------
#
# A code's weakly compressible scheme (its density, the momentum equation's pressure
# gradient, its artificial viscosity, a density diffusion) is declared as a compressible
# system (symsph.definitions.systems) from the code's formula, in the code's own h, and
# linearised like the built-in formulations (symsph.sound): omega/(c k), the phase-speed and
# damping errors, stability.  The equation of state is the linearisation of the codes' Tait
# law, P = c^2 (rho - rho_0) (no background pressure); the code's c0 is the unit of speed.
# The artificial viscosities' switch (they act on approaching pairs only, v_ab . x_ab < 0) is
# not linear: switch="averaged" (the default, the codes' own behaviour) linearises it by its
# first-harmonic gain (symsph.derivation.linearise.describing_gain); switch="off" lets the
# term act on every pair (an upper bound on the switched term's damping).


def _pysph_system(rs, kern, summation, with_viscosity, switch="averaged"):
    """PySPH's WCSPH (``wc/basic.py``): ``ContinuityEquation`` or ``SummationDensity``,
    ``MomentumEquation`` (pressure ``p_a/rho_a^2 + p_b/rho_b^2``, Monaghan's viscosity with
    ``HIJ`` and ``EPS = 0.01 HIJ^2``; its ``beta`` term is quadratic in the velocity)."""
    pressure = sy.Term(-sy.m * (sy.P_a / sy.rho_a**2 + sy.P_b / sy.rho_b**2) * dW(1), name="pressure:pysph")
    momentum = [pressure]
    pde_nu, effective = sp.Integer(0), ""
    if with_viscosity:
        momentum.append(
            sy.monaghan_term(
                sp.Rational(1, rs) if isinstance(rs, int) else 1 / sp.nsimplify(rs), sp.Rational(1, 100), switch
            )
        )
        pde_nu, effective = sy.EFFECTIVE, "viscosity:monaghan"
    density = "summation" if summation else "continuity"
    continuity = () if summation else (sy.Term(sy.m * (sy.v_a - sy.v_b) * dW(1), name="density:pysph"),)
    name = f"pysph:{density}/{'monaghan' if with_viscosity else 'inviscid'}/rs={rs}" + (
        "/switch=off" if switch == "off" else ""
    )
    return sy.System(name, density, tuple(momentum), continuity, sy.Pde(pde_nu, 0, effective), description=name)


def _pysph_delta_sph_system(rs, kern, switch="averaged"):
    """PySPH's WCSPHScheme with ``delta_sph``: ``ContinuityEquation`` plus
    ``ContinuityEquationDeltaSPH``, whose density gradient is ``ContinuityEquationDeltaSPHPreStep``
    corrected by ``GradientCorrection`` (Antuono et al.'s renormalised gradient), with
    ``delta HIJ c0`` and ``EPS = 0.01 HIJ^2``; ``MomentumEquation`` for the pressure and
    its Monaghan viscosity (``alpha``; the scheme sets it to 0 when delta-SPH is on and adds
    ``MomentumEquationDeltaSPH``, a separate catalogue entry)."""
    hs = sp.Rational(1, rs) if isinstance(rs, int) else 1 / sp.nsimplify(rs)
    pressure = sy.Term(-sy.m * (sy.P_a / sy.rho_a**2 + sy.P_b / sy.rho_b**2) * dW(1), name="pressure:pysph")
    momentum = (pressure, sy.monaghan_term(hs, sp.Rational(1, 100), switch))
    continuity = (
        sy.Term(sy.m * (sy.v_a - sy.v_b) * dW(1), name="density:pysph"),
        *sy.antuono_delta_sph_terms(eps=hs**2 / 100, coefficient=sy.D * hs),
    )
    name = f"pysph:continuity/antuono-delta-sph/monaghan/rs={rs}" + ("/switch=off" if switch == "off" else "")
    # the two parts cancel at long waves but for EPS: the regularised Laplacian part keeps its
    # continuum bias b_0 (LaminarViscosity's operator), a density diffusion (delta/rs) b_0 in c h
    # that the PDE takes as the term's own long-wave limit (the artificial viscosity keeps its own)
    laminar = operator(
        "pysph",
        "wc.viscosity.LaminarViscosity",
        next(n for n, ck in PYSPH_KERNELS.items() if get_kernel(ck.symsph) == kern),
        1.0,
        nu=1.0,
    )
    bias = orders(laminar.scheme, laminar.kernel).continuum_bias or 0
    return sy.System(
        name,
        "continuity",
        momentum,
        continuity,
        sy.Pde(sy.EFFECTIVE, sy.D * hs * bias, "viscosity:monaghan"),
        description=name,
    )


def _dualsphysics_system(rs, kern, switch="averaged"):
    """DualSPHysics (``JSphCpu.cpp``, ``InteractionForcesFluid``): continuity
    ``rho_a sum m_b/rho_b v_ab . grad W``, pressure ``(p_a + p_b)/(rho_a rho_b)``, the
    artificial viscosity (ViscoTreatment 1) with ``h`` and ``Eta2 = (0.1 h)^2``, and
    Molteni & Colagrossi's density diffusion ``DDTkh c (rho_a/rho_b - 1)/(r^2 + Eta2)
    r . grad W m_b`` with ``DDTkh = 2 h delta`` (``D`` carries ``delta``).

    The PDE's coefficients are each term's own long-wave limit: the artificial viscosity's
    (derived from the relation) and the DDT's, ``(delta / rs)(1 + b_0)`` in ``c h`` with
    ``b_0`` the continuum bias of its regularised Laplacian (the same operator as the
    catalogue's ``DDT.Molteni``), so that neither absorbs the other's bias."""
    hc = h / rs  # DualSPHysics's h
    eta2 = (hc / 10) ** 2
    pressure = sy.Term(-sy.m * (sy.P_a + sy.P_b) / (sy.rho_a * sy.rho_b) * dW(1), name="pressure:dualsphysics")
    viscosity = sy.monaghan_term(sp.Rational(1, rs), sp.Rational(1, 100), switch)
    continuity = sy.Term(sy.rho_a * sy.m / sy.rho_b * (sy.v_a - sy.v_b) * dW(1), name="density:dualsphysics")
    ddt = sy.Term(
        2 * hc * sy.D * sy.c * (sy.rho_a / sy.rho_b - 1) * x_ab * dW(1) * sy.m / (x_ab**2 + eta2),
        name="diffusion:dualsphysics-ddt",
    )
    name = f"dualsphysics:artificial+ddt/rs={rs}" + ("/switch=off" if switch == "off" else "")
    # the DDT term tends to h_code delta c (1 + b_0) rho_xx: D = (delta / rs)(1 + b_0) in c h
    laplacian = operator(
        "dualsphysics",
        "DDT.Molteni",
        next(n for n, ck in DUALSPHYSICS_KERNELS.items() if get_kernel(ck.symsph) == kern),
        1.0,
        c0=1.0,
    )
    bias = orders(laplacian.scheme, laplacian.kernel).continuum_bias or 0
    return sy.System(
        name,
        "continuity",
        (pressure, viscosity),
        (continuity, ddt),
        sy.Pde(sy.EFFECTIVE, sy.D / rs * (1 + bias), "viscosity:monaghan"),
        description=name,
    )


@dataclass(frozen=True)
class _SoundForm:
    system: object  # callable (radius scale, Kernel, switch) -> System
    parameters: dict  # the code's parameter -> (symsph symbol or None, default)
    source: str
    notes: tuple = ()
    kernels: tuple | None = None  # the kernels it is declared for (None: every kernel of the code)


#: code -> form -> declaration
SOUND_FORMS = {
    "pysph": {
        "basic_equations.ContinuityEquation+wc.basic.MomentumEquation": _SoundForm(
            lambda rs, kern, switch: _pysph_system(rs, kern, summation=False, with_viscosity=True, switch=switch),
            {"alpha": (sy.alpha, 1.0)},
            "pysph/sph/basic_equations.py, ContinuityEquation.loop (d_arho += m_s VIJ.DWIJ), and "
            "pysph/sph/wc/basic.py, MomentumEquation.loop "
            "(-m_s (p_d/rho_d^2 + p_s/rho_s^2 + piij) DWIJ, piij = (-alpha cij muij + beta muij^2)/RHOIJ, "
            "muij = HIJ VIJ.XIJ/(R2IJ + EPS) if VIJ.XIJ < 0; tensile_correction off, its default), TaitEOS",
            (
                "the artificial viscosity's switch VIJ.XIJ < 0 (approaching pairs only) is not linear: "
                "switch='averaged' (the default) takes its first-harmonic gain 1/2; its beta term is quadratic in "
                "the velocity and vanishes on a linear wave",
            ),
        ),
        "basic_equations.SummationDensity+wc.basic.MomentumEquation": _SoundForm(
            lambda rs, kern, switch: _pysph_system(rs, kern, summation=True, with_viscosity=True, switch=switch),
            {"alpha": (sy.alpha, 1.0)},
            "pysph/sph/basic_equations.py, SummationDensity.loop (d_rho += m_s WIJ, self included), and "
            "pysph/sph/wc/basic.py, MomentumEquation.loop, TaitEOS",
            (
                "the artificial viscosity's switch VIJ.XIJ < 0 is not linear: switch='averaged' (the default) takes "
                "its first-harmonic gain 1/2",
                "linearised about the lattice's own summation density rho_hat, with TaitEOS's rho0 = rho_hat (with "
                "rho0 = m/dx instead, Tait's law adds a background pressure c^2 (rho_hat - rho0))",
            ),
        ),
        "basic_equations.ContinuityEquation+wc.basic.ContinuityEquationDeltaSPH+wc.basic.MomentumEquation": _SoundForm(
            _pysph_delta_sph_system,
            {"alpha": (sy.alpha, 0.0), "delta": (sy.D, 0.1)},
            "pysph/sph/wc/basic.py, ContinuityEquationDeltaSPHPreStep.loop (d_gradrho += (rho_j - rho_i) DWIJ "
            "Vj, DWIJ corrected by kernel_correction.GradientCorrection) and ContinuityEquationDeltaSPH.loop "
            "(d_arho += delta HIJ c0 psi.DWIJ Vj, psi = -2 (rho_j - rho_i) XIJ/(R2IJ + EPS) - gradrho_i - "
            "gradrho_j); pysph/sph/scheme.py, WCSPHScheme.get_equations (delta_sph: GradientCorrectionPreStep, "
            "then GradientCorrection + ContinuityEquationDeltaSPHPreStep, then ContinuityEquation + "
            "ContinuityEquationDeltaSPH; MomentumEquation with alpha = 0)",
            (
                "Antuono et al.'s renormalised delta-SPH: its two parts cancel at long waves, so it damps sound "
                "at fourth order in k (a hyper-diffusion), not like a viscosity",
                "alpha defaults to 0, as WCSPHScheme sets it with delta_sph (its artificial viscosity is then "
                "MomentumEquationDeltaSPH's); the switch as in MomentumEquation",
            ),
        ),
    },
    "dualsphysics": {
        "Artificial+DDT": _SoundForm(
            _dualsphysics_system,
            {"alpha": (sy.alpha, 0.01), "delta": (sy.D, 0.1)},
            "src/source/JSphCpu.cpp, InteractionForcesFluid: ar += m_b (v_ab . grad W) rho_a/rho_b + DDT, "
            "ace -= m_b (p_a + p_b)/(rho_a rho_b) grad W + pi_visc grad W (ViscoTreatment 1, DensityDT 1)",
            (
                "the artificial viscosity's switch dot < 0 is not linear: switch='averaged' (the default) takes its "
                "first-harmonic gain 1/2",
                "no gravity: the Fourtakas variant (DensityDT 2) is this same term",
                "the Wendland kernel only: with the cubic spline DualSPHysics adds a tensile correction switched "
                "by the sign of the pressure (not linear)",
            ),
            ("Wendland",),
        ),
    },
}


@dataclass(frozen=True)
class CodeSound:
    """A code's sound-wave equations with one kernel at one ``h_code/dx``: the symsph
    :class:`~symsph.analysis.sound.Wave` and the conversion to the code's units."""

    code: str
    form: str
    kernel_name: str
    hdx: float
    params: dict
    wave: Wave
    radius_scale: object
    source: str
    notes: tuple = field(default=())

    @property
    def phi(self):
        return 1.0 / (float(self.radius_scale) * self.hdx)

    def K_phi(self, wavelength_over_dx):
        """``(K, phi)`` of a wave ``wavelength_over_dx`` particle spacings long (at least 2)."""
        wl = validate.real(wavelength_over_dx, "wavelength_over_dx", lo=2.0)
        return wl * self.phi, self.phi

    def omega(self, wavelength_over_dx, precision=None):
        """``omega/(c k)`` of the forward wave ``wavelength_over_dx`` spacings long."""
        K, ph = self.K_phi(wavelength_over_dx)
        return self.wave.omega(K, ph, precision=precision)

    def phase_speed_error(self, wavelength_over_dx):
        """``Re omega / Re omega_exact - 1`` of the wave ``wavelength_over_dx`` spacings long."""
        K, ph = self.K_phi(wavelength_over_dx)
        return self.wave.phase_speed_error(K, ph)

    def damping_error(self, wavelength_over_dx):
        """``Im omega / Im omega_exact - 1`` of the wave ``wavelength_over_dx`` spacings long."""
        K, ph = self.K_phi(wavelength_over_dx)
        return self.wave.damping_error(K, ph)


_memo = Memo()


def sound(code_name, form, kernel, hdx, switch="averaged", **params):
    """The sound-wave equations ``form`` of ``code`` (:data:`SOUND_FORMS`) with the code's
    kernel class ``kernel`` at the code's ``hdx``; ``params`` the code's coefficients
    (``alpha``: artificial viscosity; ``delta``: DualSPHysics's ``DensityDTvalue``);
    ``switch``: the artificial viscosity's switch, ``"averaged"`` (the code's own, by its
    first-harmonic gain) or ``"off"`` (acting on every pair).

    >>> s = sound("dualsphysics", "Artificial+DDT", "Wendland", hdx=1.3, alpha=0.01, delta=0.1)
    >>> s.K_phi(20.0)[1] == 1 / 2.6
    True
    >>> w = complex(s.omega(20.0))          # a wave 20 dx long: 6 % slow, damped (switch averaged)
    >>> round(w.real, 4), round(w.imag, 4)
    (0.9393, -0.0196)
    """
    entry = code(code_name)
    forms = SOUND_FORMS.get(code_name, {})
    if form not in forms:
        raise UnknownNameError(f"{entry.label} sound form", form, tuple(forms))
    if kernel not in entry.kernels:
        raise UnknownNameError(f"{entry.label} kernel", kernel, tuple(entry.kernels))
    decl, ck = forms[form], entry.kernels[kernel]
    if decl.kernels is not None and kernel not in decl.kernels:
        raise SchemeError(
            f"{code_name} {form} is declared for the kernels {', '.join(decl.kernels)} only: {decl.notes[-1]}"
        )
    hdx = validate.real(hdx, "hdx", lo=0, lo_open=True)
    if 1.0 / (float(ck.radius_scale) * hdx) > 1:
        raise DomainError(
            f"hdx = {hdx:g} with {kernel} (support {ck.radius_scale} h) leaves fewer than "
            "one neighbour per support radius on each side"
        )
    unknown = sorted(set(params) - set(decl.parameters))
    if unknown:
        raise SchemeError(
            f"{code_name} {form} takes no parameter {unknown[0]!r}; its parameters: "
            f"{', '.join(sorted(decl.parameters)) or 'none'}"
        )
    values = {
        name: validate.real(params.get(name, default), name, lo=0, hi=1e6)
        for name, (_, default) in decl.parameters.items()
    }
    kern = get_kernel(ck.symsph)
    switch = validate.choice(switch, "switch", sy.SWITCHES)
    system = decl.system(ck.radius_scale, kern, switch)
    symbols = {sym: _number(values[name]) for name, (sym, _) in decl.parameters.items() if sym is not None}
    symbols[sy.beta] = sp.Integer(0)  # Tait's law about rho_0: no background pressure
    key = (system.content_key, kern.name, kern.content_key, tuple(sorted((s.name, v) for s, v in symbols.items())))
    value = _memo.get(key, lambda: Wave(system, kern, symbols))
    notes = tuple(n for n in (ck.note,) if n) + decl.notes
    return CodeSound(code_name, form, kernel, float(hdx), values, value, ck.radius_scale, decl.source, notes)


# ---- conversions that take either naming --------------------------------------------------


def _pysph_kernel(kern):
    """``(symsph kernel, radius_scale)`` of a PySPH kernel class name or a symsph kernel."""
    if isinstance(kern, str) and kern in PYSPH_KERNELS:
        ck = PYSPH_KERNELS[kern]
        return get_kernel(ck.symsph), float(ck.radius_scale)
    try:
        k = get_kernel(kern)
    except UnknownNameError:
        raise UnknownNameError(
            "kernel (PySPH class or symsph name)", kern, tuple(PYSPH_KERNELS) + tuple(KERNELS)
        ) from None
    if k.pysph_radius_scale is None:
        raise DomainError(f"kernel {k.name!r} has no PySPH radius scale; pass pysph_radius_scale to Kernel()")
    return k, float(k.pysph_radius_scale)


def pysph_to_symsph(kernel, h_over_dx, wavelength_over_h):
    """PySPH's ``h/dx`` and ``lambda/h`` (``h = support/radius_scale``) as symsph's ``(K, phi)``.

    ``kernel``: a PySPH kernel class (``"CubicSpline"``, ``"QuinticSpline"``) or a symsph
    name (``"cubic_spline"``).

    >>> pysph_to_symsph("CubicSpline", 1.3, 20.0) == pysph_to_symsph("cubic_spline", 1.3, 20.0)
    True
    >>> pysph_to_symsph("QuinticSpline", 1.0, 30.0)
    Resolution(K=10.0, phi=0.3333333333333333)
    """
    return from_code_units(_pysph_kernel(kernel)[1], h_over_dx, wavelength_over_h)


def symsph_to_pysph(kernel, K, phi):
    """Inverse of :func:`pysph_to_symsph` (either naming of the kernel).

    >>> symsph_to_pysph("CubicSpline", 10.0, 0.25)
    PySPHResolution(h_over_dx=2.0, wavelength_over_h=20.0)
    """
    return to_code_units(_pysph_kernel(kernel)[1], K, phi)
