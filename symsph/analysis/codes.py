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
>>> round(float(op.multiplier(20.0)), 6)
0.994151

PySPH's truncated Gaussians are not renormalised (their integral is ``erf(3)`` for the
Gaussian): the catalogue models them as the code has them, and :attr:`CodeOperator.notes`
says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..core import validate
from ..core.errors import DomainError, SchemeError, UnknownNameError
from ..core.symbols import q
from ..definitions.kernels import Kernel, kernel as get_kernel
from ..definitions.schemes import NeighbourSum, Scheme, dW, dx, h, u_a, u_b, x_ab
from .dispersion import dispersion

__all__ = ["CodeOperator", "pysph", "PYSPH_KERNELS", "PYSPH_EQUATIONS", "PYSPH_SOURCE"]

#: the PySPH sources the entries were read from (pypr/pysph at this commit)
PYSPH_SOURCE = "pypr/pysph a57e6534aff39018f18e30066252ac1a8ca8ae50"


def _pysph_gaussian(name, shape, description):
    # PySPH's 1D factor 1/(sqrt(pi) h_code) with h_code = h/3: w(q) = 3/sqrt(pi) shape(3q),
    # cut at q = 1 and not renormalised (check=False: its integral is not 1, by design)
    return Kernel(name, [(0, 1, 3 / sp.sqrt(sp.pi) * shape)], description=description, pysph_radius_scale=3,
                  check=False)


@dataclass(frozen=True)
class _CodeKernel:
    """A code's kernel: the symsph kernel it is (support radius 1) and its radius scale."""

    symsph: object          # a built-in name or a Kernel
    radius_scale: int
    note: str = ""


#: PySPH's kernel classes (``pysph/base/kernels.py``) with ``dim = 1``
PYSPH_KERNELS = {
    "CubicSpline": _CodeKernel("cubic_spline", 2),
    "WendlandQuinticC2_1D": _CodeKernel("wendland_c2", 2),
    "WendlandQuinticC2": _CodeKernel("wendland_c2", 2, "PySPH's WendlandQuintic (C2) is 2D/3D only; in 1D it is "
                                                      "WendlandQuinticC2_1D, used here"),
    "WendlandQuinticC4_1D": _CodeKernel("wendland_c4", 2),
    "WendlandQuinticC4": _CodeKernel("wendland_c4", 2, "PySPH's WendlandQuinticC4 is 2D/3D only; in 1D it is "
                                                       "WendlandQuinticC4_1D, used here"),
    "WendlandQuinticC6_1D": _CodeKernel("wendland_c6", 2),
    "WendlandQuinticC6": _CodeKernel("wendland_c6", 2, "PySPH's WendlandQuinticC6 is 2D/3D only; in 1D it is "
                                                       "WendlandQuinticC6_1D, used here"),
    "QuinticSpline": _CodeKernel("quintic_spline", 3, "PySPH's QuinticSpline defaults to dim = 2; dim = 1 here"),
    "Gaussian": _CodeKernel(
        _pysph_gaussian("pysph_gaussian", sp.exp(-9 * q ** 2),
                        "PySPH Gaussian: exp(-(3q)^2) / (sqrt(pi) h_code), cut at 3 h_code, not renormalised"),
        3, "PySPH's Gaussian is cut at 3 h and not renormalised: its integral is erf(3) = 1 - 2.2e-5, so "
           "M -> erf(3) times the renormalised kernel's limit"),
    "SuperGaussian": _CodeKernel(
        _pysph_gaussian("pysph_super_gaussian", (sp.Rational(3, 2) - 9 * q ** 2) * sp.exp(-9 * q ** 2),
                        "PySPH SuperGaussian: (3/2 - (3q)^2) exp(-(3q)^2) / (sqrt(pi) h_code), cut at 3 h_code, "
                        "not renormalised"),
        3, "PySPH's SuperGaussian is cut at 3 h and not renormalised"),
}


@dataclass(frozen=True)
class _Equation:
    """One code equation on the uniform 1D lattice: ``rate / coefficient`` as a neighbour
    sum built from the code's parameters and the kernel's radius scale."""

    summand: object          # callable (params, rs) -> SymPy expression in u_a, u_b, x_ab, dx, h, dW
    coefficient: str         # what nu is, in the code's parameters
    defaults: dict
    required: tuple
    source: str
    notes: tuple = ()
    #: the equation's rate over nu is ``factor`` times the declared scheme's (the scheme is
    #: the operator normalised to approximate u_xx, so equal operators share one evaluator)
    factor: object = 1


def _eps(rs, factor=sp.Rational(1, 100)):
    """PySPH's regulariser ``factor * h_code^2`` in symsph's ``h``."""
    return factor * (h / rs) ** 2


def _morris(weight, reg):
    """``weight * sum_b dx (u_a - u_b) x_ab W'_ab / (x_ab^2 + reg)``."""
    return weight * dx * (u_a - u_b) * x_ab * dW(1) / (x_ab ** 2 + reg)


def _number(value):
    return sp.nsimplify(value, rational=True)


PYSPH_EQUATIONS = {
    "wc.viscosity.LaminarViscosity": _Equation(
        lambda p, rs: _morris(2, _number(p["eta"]) * (h / rs) ** 2), "nu", {"eta": 0.01}, ("nu",),
        "pysph/sph/wc/viscosity.py, LaminarViscosity.loop: m_s 4 nu x W' / ((rho_d + rho_s)(x^2 + eta h^2)) u_ds",
        ("eta is not squared: eta = 0.01 makes the regulariser PySPH's EPS",)),
    "wc.transport_velocity.MomentumEquationViscosity": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "nu", {}, ("nu",),
        "pysph/sph/wc/transport_velocity.py, MomentumEquationViscosity.loop: (V_d^-2 + V_s^-2)/m_d "
        "* 2 eta_d eta_s/(eta_d + eta_s) * x W'/(x^2 + EPS) u_ds, eta = nu rho"),
    "wc.gtvf.MomentumEquationViscosity": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "nu", {}, ("nu",),
        "pysph/sph/wc/gtvf.py, MomentumEquationViscosity.loop: m_s/(rho_d rho_s) * 4 eta_d eta_s/(eta_d + eta_s) "
        "* x W'/(x^2 + EPS) u_ds, eta = nu rho"),
    "wc.pcisph.MomentumEquationViscosity": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "nu", {}, ("nu",),
        "pysph/sph/wc/pcisph.py, MomentumEquationViscosity.loop: m_s 4 nu x W'/((rho_d + rho_s)(x^2 + EPS)) u_ds"),
    "iisph.ViscosityAcceleration": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "nu", {}, ("nu",),
        "pysph/sph/iisph.py, ViscosityAcceleration.loop: 2 nu m_s / rho_ds * x W'/(x^2 + EPS) u_ds"),
    "surface_tension.MomentumEquationViscosityAdami": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "nu (the particle arrays d_nu, s_nu)", {}, ("nu",),
        "pysph/sph/surface_tension.py, MomentumEquationViscosityAdami.loop: 2 nu_d nu_s/(nu_d + nu_s) "
        "(V_d^-2 + V_s^-2)/m_d * x W'/(x^2 + EPS) u_ds"),
    "surface_tension.MomentumEquationViscosityMorris": _Equation(
        lambda p, rs: _morris(2, _number(p["eta"]) ** 2 * (h / rs) ** 2), "nu (the particle arrays d_nu, s_nu)",
        {"eta": 0.01}, ("nu",),
        "pysph/sph/surface_tension.py, MomentumEquationViscosityMorris.loop: m_s (nu_d + nu_s)/(rho_d rho_s) "
        "* x W'/(x^2 + eta^2 h^2) u_ds",
        ("the constructor squares eta: the default regulariser is 1e-4 h^2, not EPS",)),
    "wc.viscosity.LaminarViscosityDeltaSPH": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "nu", {"dim": 1, "rho0": 1.0}, ("nu",),
        "pysph/sph/wc/viscosity.py, LaminarViscosityDeltaSPH.loop: 2 (dim + 2) nu rho0 (u_ds . x)/(x^2 + EPS) "
        "W' m_s/(rho_s rho_d)",
        ("in 1D (u.x) x/|x|^2 = u: the 2 (dim + 2) factor of the d-dimensional identity "
         "sum (u.x) grad W/r^2 ~ (lap u + 2 grad div u)/(2 (d + 2)) leaves 3 nu u_xx (shear and bulk parts)",),
        lambda p: sp.Integer(int(p["dim"]) + 2)),
    "wc.basic.MomentumEquationDeltaSPH": _Equation(
        # alpha h c0 rho0 sum (u.x)/(x^2 + EPS) W' m_s/(rho_s rho_d); its viscosity in d
        # dimensions is alpha h c0 / (2 (d + 2)) (Antuono et al. 2010): the rate / nu
        lambda p, rs: _morris(2, _eps(rs)), "alpha h c0 / (2 (dim + 2))",
        {"dim": 1, "alpha": 1.0, "rho0": 1.0}, ("c0",),
        "pysph/sph/wc/basic.py, MomentumEquationDeltaSPH.loop: alpha h c0 rho0 (u_ds . x)/(x^2 + EPS) W' "
        "m_s/(rho_s rho_d) (the viscous term only: the pressure is MomentumEquation's)",
        ("in 1D it is 3 nu u_xx for nu = alpha h c0/6, as LaminarViscosityDeltaSPH",),
        lambda p: sp.Integer(int(p["dim"]) + 2)),
    "wc.viscosity.ClearyArtificialViscosity": _Equation(
        # factor eta = 16 (mu/2)/rho^2 with mu = alpha h c rho/8: -alpha h c sum dx u x W'/(x^2+EPS),
        # over nu = alpha h c/8: -8 sum dx u x W'/(x^2 + EPS) = -4 times the normalised form
        lambda p, rs: _morris(2, _eps(rs)),
        "alpha h c / 8 (mu/rho, PySPH's mu = alpha h c rho / 8)", {"dim": 1, "alpha": 1.0}, ("c0",),
        "pysph/sph/wc/viscosity.py, ClearyArtificialViscosity.loop: -m_s factor mu_d mu_s/(rho_d rho_s "
        "(mu_d + mu_s)) (u_ds . x)/(x^2 + EPS) W', factor 16 (20 in 3D), no u.x < 0 switch",
        ("anti-diffusive on a uniform lattice as written: M is -4 times LaminarViscosity's",),
        lambda p: -sp.Rational(20 if int(p["dim"]) == 3 else 16, 4)),
    "wc.edac.EDACEquation": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "nu (the pressure diffusivity)", {}, ("nu",),
        "pysph/sph/wc/edac.py, EDACEquation.loop, its diffusion term: (V_d^-2 + V_s^-2)/m_d "
        "* 2 nu rho_d rho_s/(rho_d + rho_s) * x W'/(x^2 + EPS) (p_d - p_s)",
        ("the field is the pressure p; the equation's other term couples p to the velocity",)),
    "gas_dynamics.basic.ADKEAccelerations": _Equation(
        lambda p, rs: _morris(2, _eps(rs)), "g1 h c (the conductivity H at rest: div v = 0)", {}, ("g1",),
        "pysph/sph/gas_dynamics/basic.py, ADKEAccelerations.loop, the energy equation's conduction: "
        "0.5 m_s 2 x W' (H_d + H_s)(e_d - e_s)/(rho_ds (x^2 + EPS)), H = g1 h c + g2 h^2 (|div| - div)",
        ("the field is the specific energy e; the constructor sets g2 = g1 (the g2 argument is ignored), "
         "which a lattice at rest does not see",)),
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

    @property
    def phi(self):
        """``dx/h`` with ``h`` symsph's support radius, ``radius_scale * h_code``."""
        return 1.0 / (self.radius_scale * self.hdx)

    def K_phi(self, wavelength_over_dx):
        """``(K, phi)`` of a wave ``wavelength_over_dx`` particle spacings long."""
        wl = validate.real(wavelength_over_dx, "wavelength_over_dx", lo=0, lo_open=True)
        return wl * self.phi, self.phi

    @property
    def dispersion(self):
        return dispersion(self.scheme, self.kernel)

    def multiplier(self, wavelength_over_dx, precision=None):
        """``M``: the rate on ``u = sin(k x)`` divided by ``-nu k^2 u`` (float, or mpmath
        at ``precision`` digits from the exact lattice sum)."""
        K, ph = self.K_phi(wavelength_over_dx)
        M = self.dispersion.multiplier(K, ph, precision=precision)
        return M if self.factor == 1 else self.factor * M


def pysph(equation, kernel, hdx, **params):
    """The PySPH equation ``equation`` (its path under ``pysph.sph``) with PySPH's kernel
    class ``kernel`` at PySPH's ``hdx = h/dx``; ``params`` are the equation's constructor
    arguments (the viscosity ``nu`` etc.; they set which ``nu`` divides, not ``M``)."""
    if equation not in PYSPH_EQUATIONS:
        raise UnknownNameError("PySPH equation", equation, tuple(PYSPH_EQUATIONS))
    if kernel not in PYSPH_KERNELS:
        raise UnknownNameError("PySPH kernel", kernel, tuple(PYSPH_KERNELS))
    eq, ck = PYSPH_EQUATIONS[equation], PYSPH_KERNELS[kernel]
    hdx = validate.real(hdx, "hdx", lo=0, lo_open=True)
    if 1.0 / (ck.radius_scale * hdx) > 1:
        raise DomainError(f"hdx = {hdx:g} with {kernel} (support {ck.radius_scale} h) leaves fewer than "
                                   "one neighbour per support radius on each side")
    # the equation's own constructor arguments only: a name it does not take is refused,
    # never silently ignored
    known = set(eq.defaults) | set(eq.required)
    unknown = sorted(set(params) - known)
    if unknown:
        raise SchemeError(f"{equation} takes no parameter {unknown[0]!r}; its parameters: "
                          f"{', '.join(sorted(known))}")
    values = {**eq.defaults, **params}
    for name, value in values.items():
        validate.real(value, name, lo=0, lo_open=name not in ("eta",))
    missing = [r for r in eq.required if r not in values]
    if missing:
        raise SchemeError(f"{equation} needs {missing[0]!r} (its {eq.coefficient.split(' ')[0]} sets nu)")
    rs = ck.radius_scale
    summand = eq.summand(values, rs)
    # named by content: equations that are the same operator share one evaluator and cache
    sch = Scheme(f"code:{sp.sstr(summand)}", NeighbourSum(summand), description=eq.source,
                 reference=f"{PYSPH_SOURCE}: {eq.source.split(',')[0]}")
    kern = get_kernel(ck.symsph)
    notes = tuple(n for n in (ck.note,) if n) + eq.notes
    factor = eq.factor(values) if callable(eq.factor) else eq.factor
    return CodeOperator("pysph", equation, kernel, float(hdx), dict(values), sch, kern, rs, eq.coefficient,
                        eq.source, notes, int(factor) if sp.Integer(factor) == factor else float(factor))

