"""DualSPHysics, SPHinXsys, the textbook forms and PySPH's length-unit dependent terms against
the codes' own loops, transcribed here in plain floats from the sources cited in
``symsph.analysis.codes`` (each code's own kernel formulas, in its own ``h``; none of symsph's
schemes, kernels or lattice sums are used), on a periodic uniform lattice at rest.

The multiplier is the rate on ``u = sin(k x + 0.7)`` at particle 0 over ``-nu k^2 u``.
"""

import math

import numpy as np
import pytest

import symsph
from symsph import codes
from stated import stated_text

#: the multiplier's rounding on these lattices: a few hundred terms of size ~1/dx^2
TOLERANCE = 1e-12


# ---- kernels, each in its code's own form: dW/dr as a function of r and the code's h --------


def _ds_wendland_dwdr(r, h):
    # DualSPHysics FunSphKernel.h: fac = bwenh (1 - q/2)^3 = (dW/dr)/r with bwenh = -5 awen/h^2;
    # awen = 3/(4h) normalises (1 + 2q)(1 - q/2)^4 in 1D
    q = r / h
    awen = 3 / (4 * h)
    return np.where(q < 2, -5 * awen / h**2 * np.clip(1 - q / 2, 0, None) ** 3 * r, 0.0)


def _ds_cubic_dwdr(r, h):
    # DualSPHysics FunSphKernel.h, cubic: fac = (c1 q + d1 q^2)/r (q <= 1), c2 (2 - q)^2/r (q < 2),
    # c1 = -3 aa, d1 = 9 aa/4, c2 = -3 aa/4, aa = a1/h^2 with the 1D a1 = 2/3
    q = r / h
    aa = (2 / 3) / h**2
    return np.where(q <= 1, -3 * aa * q + 9 * aa / 4 * q**2, np.where(q < 2, -3 * aa / 4 * (2 - q) ** 2, 0.0))


def _sx_wendland_dwdr(r, h):
    # SPHinXsys kernel_wendland_c2.cpp: dW = 0.625 (q - 2)^3 q factor/h, factor 3/(4h) in 1D
    q = r / h
    return np.where(q < 2, 0.625 * (q - 2) ** 3 * q * (3 / (4 * h)) / h, 0.0)


def _pysph_cubic_dwdr(r, h):
    # pysph/base/kernels.py CubicSpline, 1D factor 2/(3h), dwdq/h
    q = r / h
    d = np.where(q <= 1, -3 * q + 2.25 * q**2, np.where(q <= 2, -0.75 * (2 - q) ** 2, 0.0))
    return 2 / (3 * h) * d / h


def _pysph_wendland_dwdr(r, h):
    # pysph/base/kernels.py WendlandQuinticC2_1D: (1 - q/2)^3 (1.5 q + 1), factor 5/(8h)
    q = r / h
    d = np.where(q <= 2, -1.5 * (1 - q / 2) ** 2 * (1.5 * q + 1) + 1.5 * (1 - q / 2) ** 3, 0.0)
    return 5 / (8 * h) * d / h


KERNELS = {
    ("dualsphysics", "Wendland"): (2, _ds_wendland_dwdr),
    ("dualsphysics", "Cubic"): (2, _ds_cubic_dwdr),
    ("sphinxsys", "KernelWendlandC2"): (2, _sx_wendland_dwdr),
    ("sphinxsys", "KernelCubicBSpline"): (2, _pysph_cubic_dwdr),  # the same B-spline, 2/(3h) in 1D
    ("textbook", "cubic_spline"): (2, _pysph_cubic_dwdr),
    ("textbook", "wendland_c2"): (2, _pysph_wendland_dwdr),  # the 1D Wendland C2
    ("pysph", "CubicSpline"): (2, _pysph_cubic_dwdr),
    ("pysph", "WendlandQuinticC2_1D"): (2, _pysph_wendland_dwdr),
}


def _lattice(code, kern, hdx, wl, dx=1.0, waves=3):
    """Particle a = 0 and its neighbours b: x = x_a - x_b, r = |x|, dW/dr, v = u_a - u_b."""
    rs, dwdr = KERNELS[(code, kern)]
    hc = hdx * dx
    n = int(wl * waves)
    while n * dx <= 2 * rs * hc + 2 * dx:
        n += int(wl)
    xs = np.arange(n) * dx
    X = 0.0 - xs
    X = X - n * dx * np.round(X / (n * dx))
    k = 2 * math.pi / (wl * dx)
    u = np.sin(k * xs + 0.7)
    keep = (np.abs(X) > 0) & (np.abs(X) < rs * hc)
    X = X[keep]
    r = np.abs(X)
    return dict(dx=dx, h=hc, k=k, ua=u[0], X=X, r=r, dW=dwdr(r, hc), v=(u[0] - u)[keep], m=dx, rho=1.0)


# ---- the loops -----------------------------------------------------------------------------------


def _ds_laminar(P, visco):
    eta2 = (0.1 * P["h"]) ** 2
    temp = 4 * visco / ((P["r"] ** 2 + eta2) * (P["rho"] + P["rho"]))
    grad = P["dW"] * P["X"] / P["r"]  # frx = fac drx
    return np.sum(P["m"] * temp * P["X"] * grad * P["v"])


def _ds_artificial(P, alpha, c0):
    # the switch dot < 0 left out (see the catalogue's note)
    eta2 = (0.1 * P["h"]) ** 2
    dot = P["X"] * P["v"]
    amubar = P["h"] * dot / (P["r"] ** 2 + eta2)
    robar = (P["rho"] + P["rho"]) * 0.5
    pi_visc = (-alpha * c0 * amubar / robar) * P["m"]
    return np.sum(-pi_visc * P["dW"] * P["X"] / P["r"])


def _ds_ddt_molteni(P, c0, delta=0.1):
    # on the density wave rho = 1 + A u, linearised in A: rho_a/rho_b - 1 -> A (u_a - u_b) = A v
    eta2 = (0.1 * P["h"]) ** 2
    ddtkh = 2 * P["h"] * delta
    visc_densi = ddtkh * c0 * P["v"] / (P["r"] ** 2 + eta2)
    dot3 = P["X"] * P["dW"] * P["X"] / P["r"]
    return np.sum(visc_densi * dot3 * P["m"])


def _ds_ddt_fourtakas(P, c0, delta=0.1):
    # linearised as above: (rho_b - rho_a) - drho_H -> -A v (no gravity: drho_H = 0), 1/rho_b -> 1
    eta2 = (0.1 * P["h"]) ** 2
    ddtkh = 2 * P["h"] * delta
    visc_densi = ddtkh * c0 * (-P["v"] - 0.0) / (P["r"] ** 2 + eta2)
    dot3 = P["X"] * P["dW"] * P["X"] / P["r"]
    return -np.sum(visc_densi * dot3 * P["m"] / 1.0)


def _sx_viscous(P, mu):
    vel_derivative = P["v"] / (P["r"] + 0.01 * P["h"])
    force = np.sum(2 * mu * vel_derivative * P["dW"] * P["dx"])  # e.(2e) mu vel_derivative dW V_j
    return force * P["dx"] / P["m"]  # viscous_force = force V_i; a = F/m


def _sx_viscous_ck(P, mu):
    vel_derivative = P["v"] / (P["r"] ** 2 + 0.01 * P["h"] ** 2)
    force = np.sum(2 * P["r"] * mu * vel_derivative * P["dW"] * P["dx"])
    return force * P["dx"] / P["m"]


def _sx_diffusion(P, D):
    return np.sum(D * P["v"] * 2 * P["dW"] * P["dx"] / P["r"])


def _tb_morris(P, mu):
    grad = P["dW"] * P["X"] / P["r"]
    return np.sum(
        P["m"] * (mu + mu) * P["X"] * grad / (P["rho"] * P["rho"] * (P["r"] ** 2 + 0.01 * P["h"] ** 2)) * P["v"]
    )


def _tb_cleary(P, k):
    grad = P["dW"] * P["X"] / P["r"]
    return np.sum(
        4
        * P["m"]
        * k
        * k
        / (P["rho"] * P["rho"] * (k + k))
        * P["v"]
        * P["X"]
        * grad
        / (P["r"] ** 2 + 0.01 * P["h"] ** 2)
    )


def _tb_espanol(P, eta, zeta=0.0):
    # m dv_i/dt = -sum F/(d_i d_j) [(5 eta/3 - zeta) v + 5 (zeta + eta/3) e (e.v)], F = -W'/r,
    # d = 1/dx on the lattice; in 1D e (e.v) = v
    F = -P["dW"] / P["r"]
    d = 1 / P["dx"]
    force = -np.sum(F / (d * d) * ((5 * eta / 3 - zeta) * P["v"] + 5 * (zeta + eta / 3) * P["v"]))
    return force / P["m"]


def _monaghan_signal(P, alpha):
    # pysph/sph/wc/viscosity.py: nu = 0.125 alpha h c (c = 1), eta = nu nu/(nu rho + nu rho),
    # force = -16 eta (v.x)/(HIJ (RIJ + 0.01 HIJ^2)), a += -m force DWIJ
    nu = 0.125 * alpha * P["h"]
    eta = nu * nu / (nu * P["rho"] + nu * P["rho"])
    force = -16 * eta * P["v"] * P["X"] / (P["h"] * (P["r"] + 0.01 * P["h"] ** 2))
    return np.sum(-P["m"] * force * P["dW"] * P["X"] / P["r"])


def _shadloo(P, alpha):
    mu = 0.125 * alpha * P["h"] * 1.0 * P["rho"]
    mu12 = 2 * mu * mu / (mu + mu)
    V = P["rho"] / P["m"]  # d_V, s_V: the inverse volume
    piij = 8 * mu12 * P["v"] * P["X"] / (V * V * (P["r"] ** 2 + 0.01 * P["h"] ** 2))
    return np.sum(-piij * P["dW"] * P["X"] / P["r"])


def _mpm_del2e(P):
    return np.sum(P["m"] / P["rho"] * P["v"] / (P["r"] + 0.01 * P["h"] ** 2) * P["dW"])


#: (code, equation) -> (loop, keyword arguments, the nu it divides by, extra catalogue parameters)
LOOPS = {
    ("dualsphysics", "Laminar"): (_ds_laminar, dict(visco=1e-3), lambda P: 1e-3, {}),
    ("dualsphysics", "LaminarSPS"): (_ds_laminar, dict(visco=1e-3), lambda P: 1e-3, {}),
    # the loop is the term acting on every pair: the catalogue's switch="off"
    ("dualsphysics", "Artificial"): (
        _ds_artificial,
        dict(alpha=0.1, c0=20.0),
        lambda P: 0.1 * P["h"] * 20.0 / 2,
        {"switch": "off"},
    ),
    ("dualsphysics", "DDT.Molteni"): (_ds_ddt_molteni, dict(c0=20.0), lambda P: 0.1 * P["h"] * 20.0, {}),
    ("dualsphysics", "DDT.Fourtakas"): (_ds_ddt_fourtakas, dict(c0=20.0), lambda P: 0.1 * P["h"] * 20.0, {}),
    ("sphinxsys", "fluid_dynamics.ViscousForceInner"): (_sx_viscous, dict(mu=1e-2), lambda P: 1e-2, {}),
    ("sphinxsys", "fluid_dynamics.ViscousForceCK"): (_sx_viscous_ck, dict(mu=1e-2), lambda P: 1e-2, {}),
    ("sphinxsys", "diffusion_reaction.DiffusionRelaxationInner"): (_sx_diffusion, dict(D=0.5), lambda P: 0.5, {}),
    ("textbook", "morris1997"): (_tb_morris, dict(mu=1e-2), lambda P: 1e-2, {}),
    ("textbook", "cleary_monaghan1999"): (_tb_cleary, dict(k=0.3), lambda P: 0.3, {}),
    ("textbook", "espanol_revenga2003"): (_tb_espanol, dict(eta=1e-2, zeta=4e-3), lambda P: 4 / 3 * 1e-2 + 4e-3, {}),
}


def _catalogue_kw(code, equation, kw):
    names = {"dualsphysics": {"visco": "visco", "alpha": "alpha", "c0": "c0"}}
    return {names.get(code, {}).get(k, k): v for k, v in kw.items()}


def test_every_catalogue_equation_of_the_other_codes_has_its_loop_here():
    for code in ("dualsphysics", "sphinxsys", "textbook"):
        assert {e for c, e in LOOPS if c == code} == set(codes.code(code).equations), code


@pytest.mark.slow
@pytest.mark.parametrize("code, equation", list(LOOPS))
def test_catalogue_multiplier_is_the_codes_own_loop(code, equation):
    loop, kw, nu, extra = LOOPS[(code, equation)]
    for kern in [k for c, k in KERNELS if c == code]:
        for hdx, wl in ((1.3, 20.0), (1.0, 7.0), (2.1, 50.0)):
            P = _lattice(code, kern, hdx, wl)
            measured = loop(P, **kw) / (-nu(P) * P["k"] ** 2 * P["ua"])
            op = codes.operator(code, equation, kern, hdx, **_catalogue_kw(code, equation, kw), **extra)
            assert abs(op.wavelength_multiplier(wl) - measured) <= TOLERANCE * max(abs(measured), 1), (kern, hdx, wl)


@pytest.mark.slow
@pytest.mark.parametrize("kern", ["CubicSpline", "WendlandQuinticC2_1D"])
def test_length_unit_dependent_terms_follow_the_codes_loop_at_every_scale(kern):
    """MonaghanSignalViscosityFluids and MPMAccelerations's d_del2e use r + 0.01 h^2: the same
    lattice in another length unit (dx = 1 and dx = 0.01, the same h/dx) has another M; the
    catalogue, given the code's h in that unit, follows the loop at each."""
    for hdx, wl in ((1.3, 20.0), (2.1, 50.0)):
        seen = {}
        for dx in (1.0, 0.01):
            P = _lattice("pysph", kern, hdx, wl, dx=dx)
            for name, loop, nu, kw in (
                (
                    "wc.viscosity.MonaghanSignalViscosityFluids",
                    lambda P: _monaghan_signal(P, 1.0),
                    0.125 * P["h"],
                    dict(alpha=1.0),
                ),
                ("gas_dynamics.basic.MPMAccelerations", _mpm_del2e, 1.0, {}),
            ):
                measured = loop(P) / (-nu * P["k"] ** 2 * P["ua"])
                op = codes.pysph(name, kern, hdx, h=P["h"], **kw)
                assert not op.scale_free
                assert abs(op.wavelength_multiplier(wl) - measured) <= TOLERANCE * max(abs(measured), 1), (name, dx)
                seen.setdefault(name, []).append(measured)
        for name, (at_1, at_001) in seen.items():
            assert abs(at_1 - at_001) > 1e-3 * abs(at_1), name  # the length unit shows


def test_shadloo_is_a_force_with_the_wrong_sign():
    """ShadlooViscosity has no 1/m_d: on the lattice M = -4 m, m the particle mass."""
    for dx in (1.0, 0.05):
        P = _lattice("pysph", "CubicSpline", 1.3, 20.0, dx=dx)
        measured = _shadloo(P, 1.0) / (-0.125 * P["h"] * P["k"] ** 2 * P["ua"])
        op = codes.pysph("surface_tension.ShadlooViscosity", "CubicSpline", 1.3, alpha=1.0, m=P["m"])
        assert abs(op.wavelength_multiplier(20.0) - measured) <= TOLERANCE * max(abs(measured), 1)
        laminar = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=1.0)
        assert op.wavelength_multiplier(20.0) / laminar.wavelength_multiplier(20.0) == pytest.approx(
            -4 * P["m"], rel=1e-13
        )


def test_scale_free_is_decided_from_the_formula():
    free = {
        name: codes.pysph(name, "CubicSpline", 1.3, **{r: 1.0 for r in eq.required}).scale_free
        for name, eq in codes.PYSPH_EQUATIONS.items()
    }
    assert {n for n, f in free.items() if not f} == {
        "wc.viscosity.MonaghanSignalViscosityFluids",
        "gas_dynamics.basic.MPMAccelerations",
    }
    # SPHinXsys's r + 0.01 h is a length plus a length: scale free
    assert codes.sphinxsys("fluid_dynamics.ViscousForceInner", "KernelWendlandC2", 1.3, mu=1.0).scale_free
    with pytest.raises(symsph.SchemeError, match="needs 'h'"):
        codes.pysph("wc.viscosity.MonaghanSignalViscosityFluids", "CubicSpline", 1.3, alpha=1.0)


def test_check_findings_are_derived():
    found = {(f.equation, f.kind): f for f in codes.check("pysph", "CubicSpline", 1.3)}
    kinds = {}
    for eq, kind in found:
        kinds.setdefault(kind, set()).add(eq)
    assert kinds["anti-diffusive"] == {"wc.viscosity.ClearyArtificialViscosity", "surface_tension.ShadlooViscosity"}
    assert kinds["length-unit"] == {"wc.viscosity.MonaghanSignalViscosityFluids", "gas_dynamics.basic.MPMAccelerations"}
    assert {"wc.viscosity.LaminarViscosityDeltaSPH", "wc.basic.MomentumEquationDeltaSPH"} <= kinds["scaled"]
    assert found[("wc.viscosity.LaminarViscosityDeltaSPH", "scaled")].value == pytest.approx(
        3 * codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=1.0).wavelength_multiplier(1e4),
        rel=1e-12,
    )
    # Shadloo's factor -4 m takes the mass: it is not "the same operator" as Cleary's by coincidence of m = 1
    same = found[("wc.viscosity.LaminarViscosity", "same-operator")].text
    assert "iisph.ViscosityAcceleration" in same and "ShadlooViscosity" not in same
    assert ("surface_tension.ShadlooViscosity", "same-operator") not in found
    tb = {(f.equation, f.kind): f for f in codes.check("textbook", "cubic_spline", 1.3)}
    # Espanol & Revenga is Brookshaw's form times (5/3 + 2 zeta/eta)/(4/3 + zeta/eta) = 5/4 at zeta = 0
    brookshaw = codes.sphinxsys("diffusion_reaction.DiffusionRelaxationInner", "KernelCubicBSpline", 1.3, D=1.0)
    assert tb[("espanol_revenga2003", "scaled")].value == pytest.approx(
        1.25 * brookshaw.wavelength_multiplier(1e4), rel=1e-12
    )


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: codes.dualsphysics("Laminar", "Gaussian", 1.3, visco=1e-3), "unknown DualSPHysics kernel"),
        (lambda: codes.sphinxsys("ViscousForce", "KernelWendlandC2", 1.3, mu=1.0), "unknown SPHinXsys equation"),
        (lambda: codes.textbook("morris1997", "cubic_spline", 0.0, mu=1.0), "hdx"),
        (lambda: codes.code("gadget"), "unknown code"),
        (lambda: codes.resolve_equation("pysph", "MomentumEquationViscosity"), "ambiguous"),
    ],
)
def test_bad_input_is_refused_in_one_line(call, message):
    with pytest.raises(symsph.SymsphError) as info:
        call()
    assert "\n" not in str(info.value) and message in str(info.value)


def test_the_readme_counts_and_snippet():
    counts = {c: len(codes.code(c).equations) for c in codes.CODES}
    assert counts == {"pysph": 18, "dualsphysics": 5, "sphinxsys": 3, "textbook": 3}  # the README's counts
    text = stated_text()
    start = text.index("# Real codes' operators")
    section = text[start : text.index("\n# ", start + 1)]  # the guide page on the codes
    blocks = section.split("```python")[1:]
    assert len(blocks) == 2  # the operators' and the sound waves' snippets
    for block in blocks:
        exec(compile(block[: block.index("```")], "README", "exec"), {})


def test_sphinxsys_linear_regulariser_biases_less_and_brookshaw_converges():
    inner = codes.sphinxsys("fluid_dynamics.ViscousForceInner", "KernelWendlandC2", 1.3, mu=1.0)
    ck = codes.sphinxsys("fluid_dynamics.ViscousForceCK", "KernelWendlandC2", 1.3, mu=1.0)
    diffusion = codes.sphinxsys("diffusion_reaction.DiffusionRelaxationInner", "KernelWendlandC2", 1.3, D=1.0)
    bias = {
        name: op.dispersion.continuum_error(1e8)
        for name, op in (("inner", inner), ("ck", ck), ("diffusion", diffusion))
    }
    assert bias["ck"] < bias["inner"] < 0 and abs(bias["inner"]) < abs(bias["ck"])
    # without a regulariser the continuum limit is the kernel's: B ~ K^-2 -> 0
    assert abs(bias["diffusion"]) < 1e-12


def _gradient_loop(u, X_all, dwdr, hc, dx, sign):
    """PySPH's first-derivative loop on every particle of a periodic lattice:
    basic_equations (sign +1): sum_b m_b/rho_b (-VIJ) DWIJ; gtvf (sign -1): sum_b V_b (u_a - u_b) DWIJ."""
    n = u.size
    out = np.zeros(n)
    for a in range(n):
        X = X_all[a]
        r = np.abs(X)
        keep = (r > 0) & (r < 2 * hc)
        DWIJ = dwdr(r[keep], hc) * X[keep] / r[keep]
        VIJ = u[a] - u[keep]
        out[a] = np.sum(dx / 1.0 * (-VIJ) * DWIJ) if sign > 0 else np.sum(dx * VIJ * DWIJ)
    return out


@pytest.mark.parametrize(
    "name, sign",
    [
        ("basic_equations.VelocityGradient2D.twice", 1),
        ("wc.gtvf.VelocityGradient.twice", -1),
        ("gas_dynamics.gsph.GSPHGradients.twice", 1),
    ],
)
def test_gradient_applied_twice_is_the_codes_loop_twice(name, sign):
    for kern in ("CubicSpline", "WendlandQuinticC2_1D"):
        dwdr = KERNELS[("pysph", kern)][1]
        for hdx, wl in ((1.3, 20.0), (2.1, 12.0)):
            dx, hc = 1.0, hdx
            n = int(wl) * 4
            xs = np.arange(n) * dx
            X_all = xs[:, None] - xs[None, :]
            X_all = X_all - n * dx * np.round(X_all / (n * dx))
            k = 2 * math.pi / wl
            u = np.sin(k * xs + 0.7)
            second = _gradient_loop(_gradient_loop(u, X_all, dwdr, hc, dx, sign), X_all, dwdr, hc, dx, sign)
            measured = second[0] / (-(k**2) * u[0])
            op = codes.pysph(name, kern, hdx)
            assert abs(op.wavelength_multiplier(wl) - measured) <= TOLERANCE * max(abs(measured), 1), (kern, hdx, wl)
    assert codes.pysph("basic_equations.VelocityGradient2D.twice", "CubicSpline", 1.3).scheme.name == "nested"


def test_two_gradients_leave_the_shortest_wave_undamped():
    found = {(f.equation, f.kind) for f in codes.check("pysph", "CubicSpline", 1.3)}
    undamped = {eq for eq, kind in found if kind == "undamped-nyquist"}
    assert undamped == {
        "basic_equations.VelocityGradient2D.twice",
        "wc.gtvf.VelocityGradient.twice",
        "gas_dynamics.gsph.GSPHGradients.twice",
    }


#: one of each distinct operator (regularisers r^2 + EPS, r^2 + 1e-4 h^2, r + 0.01 h, r + 0.01 h^2, none,
#: two gradients) with the codes' kernels
ACCURACY_CASES = [
    ("pysph", "wc.viscosity.LaminarViscosity", "CubicSpline", {"nu": 1.0}),
    ("pysph", "surface_tension.MomentumEquationViscosityMorris", "CubicSpline", {"nu": 1.0}),
    ("pysph", "wc.viscosity.MonaghanSignalViscosityFluids", "CubicSpline", {"alpha": 1.0, "h": 0.01}),
    ("pysph", "gas_dynamics.basic.MPMAccelerations", "QuinticSpline", {"h": 1.0}),
    ("pysph", "wc.gtvf.VelocityGradient.twice", "WendlandQuinticC2_1D", {}),
    ("sphinxsys", "fluid_dynamics.ViscousForceInner", "KernelWendlandC2", {"mu": 1.0}),
    ("dualsphysics", "Laminar", "Wendland", {"visco": 1.0}),
]


@pytest.mark.slow
@pytest.mark.parametrize("code, equation, kern, kw", ACCURACY_CASES)
def test_float_multiplier_of_the_codes_operators_to_the_stated_accuracy(code, equation, kern, kw):
    """Against the 40-digit lattice sums at random points (phi in [1e-3, 1], K from 2 phi to
    1e8 times that) and on the integer lattices where a regulariser's pole near the origin
    decides the evaluator's switch to its series (N = 256 ... 3000): M to 1e-12 |M| + 1e-14 and
    B to 1e-9 |B| + 1e-14 (the README's bound for these operators; its absolute floor is
    reached where M is ~1e-5 with a single neighbour, 1/phi just above 1)."""
    d = codes.operator(code, equation, kern, 1.3, **kw).dispersion
    rng = np.random.default_rng(20261217)
    points = [(float(2 * ph * 10 ** rng.uniform(0, 8)), ph) for ph in 10 ** rng.uniform(-3, 0, 50)]
    points += [(K, 1 / N) for N in (256, 300, 500, 1000, 3000) for K in (5.0, 100.0, 1e4)]
    for K, ph in points:
        M, B = d.multiplier(K, ph), d.error(K, ph)
        M_ref, B_ref = float(d.multiplier(K, ph, precision=40)), float(d.error(K, ph, precision=40))
        assert abs(M - M_ref) <= 1e-12 * abs(M_ref) + 1e-14, (K, ph, M, M_ref)
        assert abs(B - B_ref) <= 1e-9 * abs(B_ref) + 1e-14, (K, ph, B, B_ref)


def test_the_same_operator_findings_of_the_readme():
    found = {(f.equation, f.kind): f.text for f in codes.check("pysph", "CubicSpline", 1.3)}
    same = found[("wc.viscosity.LaminarViscosity", "same-operator")]
    for eq in (
        "wc.transport_velocity.MomentumEquationViscosity",
        "wc.gtvf.MomentumEquationViscosity",
        "wc.pcisph.MomentumEquationViscosity",
        "iisph.ViscosityAcceleration",
        "surface_tension.MomentumEquationViscosityAdami",
        "wc.edac.EDACEquation",
        "gas_dynamics.basic.ADKEAccelerations",
    ):
        assert eq in same, eq
    twice = found[("basic_equations.VelocityGradient2D.twice", "same-operator")]
    assert "wc.gtvf.VelocityGradient.twice" in twice and "gas_dynamics.gsph.GSPHGradients.twice" in twice
    ds = {(f.equation, f.kind): f.text for f in codes.check("dualsphysics", "Wendland", 1.3)}
    for eq in ("LaminarSPS", "DDT.Molteni", "DDT.Fourtakas"):
        assert eq in ds[("Laminar", "same-operator")], eq
    # the artificial viscosity with its switch (approaching pairs only): half the operator
    assert "Artificial" not in ds[("Laminar", "same-operator")]
    laminar_M = float(codes.dualsphysics("Laminar", "Wendland", 1.3, visco=1.0).wavelength_multiplier(1e4))
    artificial_M = float(
        codes.dualsphysics("Artificial", "Wendland", 1.3, alpha=1.0, c0=1.0).wavelength_multiplier(1e4)
    )
    assert abs(artificial_M / laminar_M - 0.5) < 1e-14 and "the operator is 0.475 times" in ds[("Artificial", "scaled")]
    off = codes.dualsphysics("Artificial", "Wendland", 1.3, switch="off", alpha=1.0, c0=1.0)
    assert off.scheme.name == codes.dualsphysics("Laminar", "Wendland", 1.3, visco=1.0).scheme.name and off.factor == 1
    # across codes: the same declared operator (the kernels are the codes' own)
    laminar = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=1.0).scheme.name
    assert codes.dualsphysics("Laminar", "Cubic", 1.3, visco=1.0).scheme.name == laminar
    assert codes.sphinxsys("fluid_dynamics.ViscousForceCK", "KernelCubicBSpline", 1.3, mu=1.0).scheme.name == laminar
    assert codes.textbook("morris1997", "cubic_spline", 1.3, mu=1.0).scheme.name == laminar
    # MomentumEquationDeltaSPH is 3 times LaminarViscosity in 1D, as LaminarViscosityDeltaSPH
    delta = codes.pysph("wc.basic.MomentumEquationDeltaSPH", "CubicSpline", 1.3, c0=1.0)
    base = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=1.0)
    for wl in (7.0, 40.0, 1e4):
        assert delta.wavelength_multiplier(wl) == pytest.approx(3 * base.wavelength_multiplier(wl), rel=1e-13)


def test_d_del2e_is_half_brookshaw_when_the_length_unit_is_small():
    # with h = 1e-5 in the code's unit, r + 0.01 h^2 is r to 1e-7 relative: W'/r, half of 2 W'/r
    mpm = codes.pysph("gas_dynamics.basic.MPMAccelerations", "CubicSpline", 1.3, h=1e-5)
    brookshaw = codes.textbook("espanol_revenga2003", "cubic_spline", 1.3, eta=1.0)  # 5/4 Brookshaw
    for wl in (7.0, 40.0, 1e4):
        assert mpm.wavelength_multiplier(wl) == pytest.approx(
            0.5 * brookshaw.wavelength_multiplier(wl) / 1.25, rel=1e-6
        )


def test_where_the_float_evaluator_switches_to_its_series():
    """A regulariser's pole at distance d (support radii) from the lattice: direct sums up to
    N = 7/d (the README's 1400 for Morris's form, 1.4e5 for MonaghanSignalViscosityFluids at
    h = 0.01; 2100 for support-3 kernels)."""

    def n_em(op):
        return op.dispersion.evaluator.N_em

    assert n_em(codes.pysph("surface_tension.MomentumEquationViscosityMorris", "CubicSpline", 1.3, nu=1.0)) == 1400
    assert n_em(codes.pysph("surface_tension.MomentumEquationViscosityMorris", "QuinticSpline", 1.3, nu=1.0)) == 2100
    assert (
        n_em(codes.pysph("wc.viscosity.MonaghanSignalViscosityFluids", "CubicSpline", 1.3, alpha=1.0, h=0.01)) == 140000
    )


def test_a_summand_with_an_extra_h_is_refused_with_the_way_to_declare_it():
    from symsph.definitions.schemes import NeighbourSum, Scheme, dW, dx, h, u_a, u_b, x_ab

    bad = Scheme("av_times_h", NeighbourSum(h * 2 * dx * (u_a - u_b) * x_ab * dW(1) / (x_ab**2 + (h / 20) ** 2)))
    with pytest.raises(symsph.SchemeError, match=r"scales as h\^-1 \(declare a rate over its diffusivity"):
        symsph.dispersion(bad, "cubic_spline").multiplier(20.0, 0.1)
