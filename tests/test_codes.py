"""The catalogue of real codes' operators against the codes' own loops.

Each PySPH equation is transcribed here from its ``loop`` (pypr/pysph, the paths cited in
``symsph.analysis.codes``) with PySPH's own kernel classes (``pysph/base/kernels.py``: its
``h``, its 1D factors, its gradient ``DWIJ = fac/h dW/dq / h x/|x|``, its ``HIJ`` and
``EPS = 0.01 HIJ^2``) and evaluated on a periodic uniform lattice in plain floats: none of
symsph's schemes, kernels or lattice sums are used.  The measured multiplier (the rate
on ``u = sin(k x)`` over ``-nu k^2 u``) must equal the catalogue's.
"""

import math

import numpy as np
import pytest

import symsph
from symsph import codes


# ---- PySPH's kernels, 1D, as pysph/base/kernels.py writes them -----------------------------


def _cubic(qq):
    return np.where(qq <= 1, 1 - 1.5 * qq**2 * (1 - 0.5 * qq), np.where(qq <= 2, 0.25 * (2 - qq) ** 3, 0.0))


def _cubic_dq(qq):
    return np.where(qq <= 1, -3 * qq + 2.25 * qq**2, np.where(qq <= 2, -0.75 * (2 - qq) ** 2, 0.0))


def _wendland_c2_dq(qq):
    # d/dq of (1 - q/2)^3 (1.5 q + 1), by the product rule
    return np.where(qq <= 2, -1.5 * (1 - qq / 2) ** 2 * (1.5 * qq + 1) + 1.5 * (1 - qq / 2) ** 3, 0.0)


def _quintic_dq(qq):
    out = -5 * np.clip(3 - qq, 0, None) ** 4
    out += 30 * np.clip(2 - qq, 0, None) ** 4
    out -= 75 * np.clip(1 - qq, 0, None) ** 4
    return np.where(qq < 3, out, 0.0)


def _gaussian_dq(qq):
    return np.where(qq < 3, -2 * qq * np.exp(-(qq**2)), 0.0)


#: class -> (radius scale, 1D factor, dW/dq)
PYSPH_KERNELS = {
    "CubicSpline": (2, 2 / 3, _cubic_dq),
    "WendlandQuinticC2_1D": (2, 5 / 8, _wendland_c2_dq),
    "QuinticSpline": (3, 1 / 120, _quintic_dq),
    "Gaussian": (3, 1 / math.sqrt(math.pi), _gaussian_dq),
}


def _gradient(kern, x, hp):
    _, fac, dq = PYSPH_KERNELS[kern]
    r = np.abs(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(r > 1e-12, fac / hp * dq(r / hp) / hp * x / np.where(r > 0, r, 1), 0.0)
    return g


# ---- the loops (uniform lattice at rest: rho = rho0 = 1, m = dx, V = rho/m = 1/dx) ----------


def _pairs(kern, hdx, wl, waves=3):
    """Particle d = 0 and its neighbours s on a periodic lattice of whole wavelengths."""
    rs = PYSPH_KERNELS[kern][0]
    dx = 1.0
    hp = hdx * dx
    n = int(wl * waves)
    while n * dx <= 2 * rs * hp + 2:
        n += int(wl)
    x = np.arange(n) * dx
    XIJ = 0.0 - x  # x_d - x_s with d = 0, minimum image
    XIJ = XIJ - n * dx * np.round(XIJ / (n * dx))
    k = 2 * math.pi / (wl * dx)
    u = np.sin(k * x + 0.7)  # a phase so that u_d != 0
    VIJ = u[0] - u
    keep = (np.abs(XIJ) > 0) & (np.abs(XIJ) < rs * hp)
    return dict(
        dx=dx,
        hp=hp,
        k=k,
        ud=u[0],
        X=XIJ[keep],
        V=VIJ[keep],
        DW=_gradient(kern, XIJ[keep], hp),
        m=dx,
        rho=1.0,
        Vinv=1.0 / dx,
    )


def _laminar(P, nu, eta=0.01):
    return np.sum(P["m"] * 4 * nu * P["X"] * P["DW"] / (2 * P["rho"] * (P["X"] ** 2 + eta * P["hp"] ** 2)) * P["V"])


def _tvf(P, nu):
    eps = 0.01 * P["hp"] ** 2
    Vd = Vs = 1 / P["Vinv"]
    eta = nu * P["rho"]
    etaij = 2 * eta * eta / (eta + eta)
    return np.sum(1 / P["m"] * (Vd**2 + Vs**2) * etaij * P["X"] * P["DW"] / (P["X"] ** 2 + eps) * P["V"])


def _gtvf(P, nu):
    eps = 0.01 * P["hp"] ** 2
    eta = nu * P["rho"]
    etaij = 4 * eta * eta / (eta + eta)
    return np.sum(P["m"] / (P["rho"] * P["rho"]) * etaij * P["X"] * P["DW"] / (P["X"] ** 2 + eps) * P["V"])


def _iisph(P, nu):
    eps = 0.01 * P["hp"] ** 2
    return np.sum(2 * nu * P["m"] / P["rho"] * P["X"] * P["DW"] / (P["X"] ** 2 + eps) * P["V"])


def _morris(P, nu, eta=0.01):
    return np.sum(
        P["m"]
        * (nu + nu)
        / (P["rho"] * P["rho"])
        * P["X"]
        * P["DW"]
        / (P["X"] ** 2 + eta * eta * P["hp"] ** 2)
        * P["V"]
    )


def _delta_laminar(P, nu, dim=1):
    eps = 0.01 * P["hp"] ** 2
    return np.sum(
        2 * (dim + 2) * nu * 1.0 * P["V"] * P["X"] / (P["X"] ** 2 + eps) * P["DW"] * P["m"] / (P["rho"] * P["rho"])
    )


def _delta_momentum(P, c0, alpha=1.0):
    eps = 0.01 * P["hp"] ** 2
    return np.sum(
        alpha * P["hp"] * c0 * 1.0 * P["V"] * P["X"] / (P["X"] ** 2 + eps) * P["DW"] * P["m"] / (P["rho"] * P["rho"])
    )


def _cleary(P, c0, alpha=1.0):
    eps = 0.01 * P["hp"] ** 2
    mu = alpha * P["hp"] * c0 * P["rho"] / 8
    eta = mu * mu / (P["rho"] * P["rho"] * (mu + mu))
    return np.sum(-P["m"] * 16 * eta * P["V"] * P["X"] / (P["X"] ** 2 + eps) * P["DW"])


def _adke(P, g1):
    # the energy equation's conduction at rest (div v = 0): H = g1 h c, c = 1 here
    eps = 0.01 * P["hp"] ** 2
    H = g1 * P["hp"] * 1.0
    return np.sum(0.5 * P["m"] * 2 * P["X"] * P["DW"] * (H + H) * P["V"] / (P["rho"] * (P["X"] ** 2 + eps)))


#: equation -> (loop, its keyword arguments, the nu it is meant to have)
LOOPS = {
    "wc.viscosity.LaminarViscosity": (_laminar, dict(nu=0.01), lambda P: 0.01),
    "wc.transport_velocity.MomentumEquationViscosity": (_tvf, dict(nu=0.01), lambda P: 0.01),
    "wc.gtvf.MomentumEquationViscosity": (_gtvf, dict(nu=0.01), lambda P: 0.01),
    "wc.pcisph.MomentumEquationViscosity": (_laminar, dict(nu=0.01), lambda P: 0.01),
    "iisph.ViscosityAcceleration": (_iisph, dict(nu=0.01), lambda P: 0.01),
    "surface_tension.MomentumEquationViscosityAdami": (_tvf, dict(nu=0.01), lambda P: 0.01),
    "surface_tension.MomentumEquationViscosityMorris": (_morris, dict(nu=0.01), lambda P: 0.01),
    "wc.viscosity.LaminarViscosityDeltaSPH": (_delta_laminar, dict(nu=0.01), lambda P: 0.01),
    "wc.basic.MomentumEquationDeltaSPH": (_delta_momentum, dict(c0=10.0), lambda P: P["hp"] * 10.0 / 6),
    "wc.viscosity.ClearyArtificialViscosity": (_cleary, dict(c0=10.0), lambda P: P["hp"] * 10.0 / 8),
    "wc.edac.EDACEquation": (_tvf, dict(nu=0.01), lambda P: 0.01),
    "gas_dynamics.basic.ADKEAccelerations": (_adke, dict(g1=0.5), lambda P: 0.5 * P["hp"]),
}

#: the multiplier's rounding on these lattices: a few hundred terms of size ~1/dx^2
TOLERANCE = 1e-12


def test_every_catalogue_equation_has_its_loop_here():
    # the six that hold a length unit or a mass, or apply a gradient twice: test_codes_other.py
    others = {
        "wc.viscosity.MonaghanSignalViscosityFluids",
        "surface_tension.ShadlooViscosity",
        "gas_dynamics.basic.MPMAccelerations",
        "basic_equations.VelocityGradient2D.twice",
        "wc.gtvf.VelocityGradient.twice",
        "gas_dynamics.gsph.GSPHGradients.twice",
    }
    assert set(LOOPS) | others == set(codes.PYSPH_EQUATIONS) and len(codes.PYSPH_EQUATIONS) == 18  # README
    # seven kernel classes; the 2D/3D Wendland names are aliases of the *_1D classes
    classes = {k for k in codes.PYSPH_KERNELS if (k + "_1D") not in codes.PYSPH_KERNELS}
    assert len(classes) == 7


def test_five_viscosities_are_laminar_viscosity_and_morris_squares_eta():
    def name(eq):
        return codes.pysph(eq, "CubicSpline", 1.3, nu=0.01).scheme.name

    laminar = name("wc.viscosity.LaminarViscosity")
    for eq in (
        "wc.transport_velocity.MomentumEquationViscosity",
        "wc.gtvf.MomentumEquationViscosity",
        "wc.pcisph.MomentumEquationViscosity",
        "iisph.ViscosityAcceleration",
        "surface_tension.MomentumEquationViscosityAdami",
    ):
        assert name(eq) == laminar, eq
    # 1e-4 h_code^2 = 1e-4 (h/2)^2 = h^2/40000
    assert "h**2/40000" in name("surface_tension.MomentumEquationViscosityMorris")


@pytest.mark.slow
@pytest.mark.parametrize("kern", list(PYSPH_KERNELS))
@pytest.mark.parametrize("equation", list(LOOPS))
def test_catalogue_multiplier_is_the_codes_own_loop(equation, kern):
    loop, kw, nu = LOOPS[equation]
    for hdx, wl in ((1.3, 20.0), (1.0, 7.0), (2.1, 50.0)):
        P = _pairs(kern, hdx, wl)
        measured = loop(P, **kw) / (-nu(P) * P["k"] ** 2 * P["ud"])
        op = codes.pysph(equation, kern, hdx, **kw)
        assert abs(op.wavelength_multiplier(wl) - measured) <= TOLERANCE * max(abs(measured), 1), (hdx, wl, measured)


def test_conventions_are_converted_not_mixed():
    op = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=0.01)
    K, ph = op.K_phi(20.0)
    assert ph == pytest.approx(1 / 2.6) and K == pytest.approx(20.0 / 2.6)
    # EPS = 0.01 h_code^2 is (h/20)^2 in symsph's support radius for support-2 kernels ...
    assert "h**2/400" in op.scheme.name
    # ... and (h/30)^2 for support-3 kernels
    assert "h**2/900" in codes.pysph("wc.viscosity.LaminarViscosity", "QuinticSpline", 1.3, nu=0.01).scheme.name
    # PySPH's Gaussian is not renormalised: its integral is erf(3)
    g = codes.pysph("wc.viscosity.LaminarViscosity", "Gaussian", 1.3, nu=0.01)
    assert any("erf(3)" in n for n in g.notes)


def test_findings_are_derived_from_the_multiplier():
    """Cleary's artificial viscosity is anti-diffusive on a uniform lattice as written (M < 0,
    -4 times LaminarViscosity's for its nu = alpha h c/8); the delta-SPH viscous term is in
    1D three times LaminarViscosity (3 nu u_xx), whose own continuum limit carries the
    regulariser's bias (EPS = (h/20)^2: M -> 0.98 with this kernel)."""
    laminar = codes.pysph("wc.viscosity.LaminarViscosity", "WendlandQuinticC2_1D", 3.0, nu=0.01)
    cleary = codes.pysph("wc.viscosity.ClearyArtificialViscosity", "WendlandQuinticC2_1D", 3.0, c0=10.0)
    delta = codes.pysph("wc.viscosity.LaminarViscosityDeltaSPH", "WendlandQuinticC2_1D", 3.0, nu=0.01)
    for wl in (6.0, 40.0, 1e5):
        M = laminar.wavelength_multiplier(wl)
        assert M > 0 and cleary.wavelength_multiplier(wl) < 0
        assert (
            abs(cleary.wavelength_multiplier(wl) / M + 4) < 1e-13
            and abs(delta.wavelength_multiplier(wl) / M - 3) < 1e-13
        )


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: codes.pysph("wc.viscosity.Nope", "CubicSpline", 1.3, nu=0.01), "unknown PySPH equation"),
        (lambda: codes.pysph("wc.viscosity.LaminarViscosity", "Spline", 1.3, nu=0.01), "unknown PySPH kernel"),
        (lambda: codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", -1.0, nu=0.01), "hdx"),
        (lambda: codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 0.3, nu=0.01), "fewer than one"),
        (lambda: codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, mu=0.01), "no parameter 'mu'"),
        (lambda: codes.pysph("wc.basic.MomentumEquationDeltaSPH", "CubicSpline", 1.3), "needs 'c0'"),
    ],
)
def test_bad_input_is_refused_in_one_line(call, message):
    with pytest.raises(symsph.SymsphError) as info:
        call()
    assert "\n" not in str(info.value) and message in str(info.value)


def test_a_parameter_the_equation_does_not_take_is_refused():
    with pytest.raises(symsph.SchemeError, match="takes no parameter 'c0'"):
        codes.pysph("wc.transport_velocity.MomentumEquationViscosity", "CubicSpline", 1.3, nu=0.01, c0=10.0)
    # rho0 is the equation's own argument; on the lattice at rho = rho0 it cancels
    a = codes.pysph("wc.viscosity.LaminarViscosityDeltaSPH", "CubicSpline", 1.3, nu=0.01, rho0=2.0)
    b = codes.pysph("wc.viscosity.LaminarViscosityDeltaSPH", "CubicSpline", 1.3, nu=0.01)
    assert a.wavelength_multiplier(20.0) == b.wavelength_multiplier(20.0)
