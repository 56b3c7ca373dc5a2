"""Sound waves: the symbolic linearisation against an independent 50-digit linearisation
of the nonlinear particle equations, the Laplacians recovered, continuum limits, bad input."""

import itertools
import sys
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp

import symsph
from symsph import sound
from symsph.core.symbols import q
from symsph.definitions import systems as sy
from symsph.definitions.kernels import kernel
from symsph.derivation.linearise import Omega, k, linearise, pde_polynomial

sys.path.insert(0, str(Path(__file__).parent))
import sound_reference  # noqa: E402
from stated import stated_text

# dyadic spacings and whole wavelengths in a dyadic box: every number below is exact in
# binary, so the float K, phi handed to symsph are the lattice the reference builds
#   (phi, particles in the box, wavelengths in the box); 1/phi = 8, 3.2, 12.8
LATTICES = [(0.125, 16, 1), (0.3125, 8, 1), (0.078125, 32, 1), (0.125, 16, 4)]

DISSIPATIONS = [
    {},
    {"viscosity": "direct", "nu": 0.05},
    {"viscosity": "difference", "nu": 0.05},
    {"viscosity": "nested", "nu": 0.05},
    {"viscosity": "brookshaw", "nu": 0.05},
    # the references are the unswitched equations (switch="off"; the switched term is not
    # linear and is checked by simulate.sound_decay)
    {"viscosity": "monaghan", "alpha": 1.0, "switch": "off"},
    {"viscosity": "monaghan", "alpha": 0.5, "hs": 0.25, "switch": "off"},
]


def _formulations():
    for density, pressure, background, diss in itertools.product(sy.DENSITIES, sy.PRESSURES, (0.0, 0.75), DISSIPATIONS):
        yield dict(density=density, pressure=pressure, background=background, **diss)
    for pressure, background, diss in itertools.product(
        sy.PRESSURES,
        (0.0, 1.0),
        ({}, {"viscosity": "brookshaw", "nu": 0.05}, {"viscosity": "monaghan", "alpha": 1.0, "switch": "off"}),
    ):
        yield dict(density="continuity", pressure=pressure, background=background, diffusion=0.1, **diss)
    # Antuono et al.'s delta-SPH (the renormalised density gradient subtracted)
    for pressure, background in itertools.product(sy.PRESSURES, (0.0, 1.0)):
        yield dict(density="continuity", pressure=pressure, background=background, diffusion=0.1, delta_sph="antuono")


FORMULATIONS = list(_formulations())


def _id(f):
    return "-".join(f"{v}" for v in f.values())


def _forward(ref_modes, omega):
    return min(ref_modes, key=lambda z: abs(z - omega))


@pytest.mark.slow
@pytest.mark.parametrize("f", FORMULATIONS, ids=_id)
def test_linearisation_matches_the_nonlinear_equations(f):
    """Every root, float and 50-digit, against central differences of the nonlinear
    right-hand side at 70 digits (truncation ~1e-50)."""
    kern = kernel("wendland_c4")
    w = sound.wave(kernel="wendland_c4", **f)
    for phi, n, waves in LATTICES[:2] + (LATTICES[2:] if f.get("viscosity") in (None, "monaghan") else []):
        K = phi * n / waves
        ref = sound_reference.modes(kern, f, K, phi, n)
        modes = w.modes(K, phi)
        scale = max(abs(complex(z)) for z in ref)
        assert len(modes) == len(ref)
        for ours, theirs in zip(
            sorted(modes, key=lambda z: (round(z.real, 9), z.imag)),
            sorted((complex(z) for z in ref), key=lambda z: (round(z.real, 9), z.imag)),
        ):
            # the contract for the float path; achieved errors are ~1e-15
            assert abs(ours - theirs) <= 1e-10 * scale, (K, phi, modes, ref)
        om = w.omega(K, phi)
        fwd = _forward(ref, om)
        assert abs(om - complex(fwd)) <= 1e-10 * abs(complex(fwd))
        om50 = w.omega(K, phi, precision=50)
        # 50 digits asked for; the reference is good to ~1e-45 (see sound_reference.STEP)
        assert abs(om50 - fwd) <= mpmath.mpf(10) ** -43 * abs(fwd), (K, phi, om50, fwd)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cubic_spline", "quintic_spline", "gaussian", "wendland_c2_ho4"])
def test_other_kernels_match_the_nonlinear_equations(name):
    kern = kernel(name)
    for f in (
        dict(density="summation", pressure="symmetric", background=0.75, viscosity="nested", nu=0.05),
        dict(density="continuity", pressure="difference", viscosity="monaghan", alpha=1.0, switch="off"),
        dict(density="continuity", pressure="symmetric", background=1.0, diffusion=0.1),
    ):
        w = sound.wave(kernel=name, **f)
        # a kernel that jumps at q = 1 has no linearisation with a neighbour exactly there
        lattices = LATTICES[:2] if kern.edge_smoothness >= 0 else LATTICES[1:3]
        for phi, n, waves in lattices:
            K = phi * n / waves
            ref = sound_reference.modes(kern, f, K, phi, n)
            om50 = w.omega(K, phi, precision=50)
            fwd = _forward(ref, complex(om50))
            assert abs(om50 - fwd) <= mpmath.mpf(10) ** -43 * abs(fwd), (name, f, K, phi)
            assert abs(w.omega(K, phi) - complex(fwd)) <= 1e-10 * abs(complex(fwd))


def test_precision_reaches_the_user():
    w = sound.wave(kernel="wendland_c4", density="continuity", pressure="difference", viscosity="brookshaw", nu=0.05)
    a = w.omega(17.0, 0.1, precision=40)
    b = w.omega(17.0, 0.1, precision=60)
    assert abs(a - b) <= mpmath.mpf(10) ** -39 * abs(b)
    assert abs(a - b) > 0  # more digits do change something: the result is not a float
    assert abs(complex(a) - w.omega(17.0, 0.1)) <= 1e-13


# ---- the Laplacians come out of the same linearisation --------------------------------------


@pytest.mark.parametrize("scheme", symsph.SCHEMES)
@pytest.mark.parametrize("name", ["wendland_c4", "cubic_spline", "gaussian"])
def test_viscosity_block_is_the_laplacian_multiplier(scheme, name):
    """In a continuity system (rho_bg = 1) the viscosity's velocity symbol is ``-nu k^2 M``
    with ``M`` today's multiplier of that Laplacian, at 50 digits."""
    system = sy.formulation(density="continuity", pressure="difference", viscosity=scheme)
    ls = linearise(system)
    entry = ls.matrix[1, 1]
    assert entry.has(sy.nu)
    kern = kernel(name)
    blocks = {b.symbol: sound.NormalisedBlock(b, kern) for b in ls.blocks}
    d = symsph.dispersion(scheme, name)
    for K, phi in ((7.3, 0.1), (300.0, 1 / 30), (2.5, 0.37)):
        with mpmath.workdps(60):
            values = {
                s: nb.reference.multiplier(K, phi, 60) * nb.coefficient.evalf(70) * (2 * mpmath.pi / K) ** nb.order
                for s, nb in blocks.items()
            }
            symbol = sp.lambdify([*values, sy.nu, k], entry, "mpmath")(*values.values(), 1, 2 * mpmath.pi / K)
            M = d.multiplier(K, phi, precision=50)
            assert (
                abs(symbol + (2 * mpmath.pi / K) ** 2 * M) <= mpmath.mpf(10) ** -45 * abs(M) * (2 * mpmath.pi / K) ** 2
            )


# ---- continuum limits ---------------------------------------------------------------------


@pytest.mark.parametrize("f", FORMULATIONS, ids=_id)
def test_continuum_limit_is_the_pde(f):
    """Every block set to its long-wave limit gives the PDE's relation -- except one
    combination, where the derivation shows a different PDE (checked term by term)."""
    w = sound.wave(kernel="wendland_c4", **f)
    got = sp.expand(w.continuum_polynomial.as_expr())
    want = sp.expand(w.exact_polynomial.as_expr())
    # (Antuono's delta-SPH vanishes at long waves: no density diffusion, no modified PDE)
    modified = (
        f["pressure"] == "symmetric"
        and f.get("background")
        and f.get("diffusion")
        and f.get("delta_sph", "molteni") == "molteni"
    )
    if not modified:
        assert sp.simplify(got - want) == 0
        return
    # symmetric pressure with a background P_bg: the kernel-gradient term -2 P_bg xi_xx
    # equals P_bg rho_x only while rho = -xi_x, which density diffusion breaks; the system
    # is x_t = v, rho_t = -v_x + D rho_xx, v_t = -(1 - 2 beta) rho_x + 2 beta xi_xx + nu v_xx
    beta, D_ = sp.nsimplify(f["background"]), sp.nsimplify(f["diffusion"])
    s = sp.Symbol("s")
    A = sp.Matrix(
        [[0, 1, 0], [-2 * beta * k**2, -w.nu_pde * k**2, -(1 - 2 * beta) * sp.I * k], [0, -sp.I * k, -D_ * k**2]]
    )
    det = (s * sp.eye(3) - A).det()
    expected = sp.expand(sp.expand(det.subs(s, -sp.I * k * Omega)) / (-sp.I * k) ** 3)
    assert sp.simplify(got - expected) == 0
    assert sp.simplify(got - want) != 0


def test_pde_polynomial_is_linear_acoustics():
    P = pde_polynomial(("x", "v"), sp.Integer(0), sp.Integer(0))
    assert sp.factor(P.as_expr()) == sp.factor((Omega - 1) * (Omega + 1))


def test_effective_viscosity_of_artificial_viscosity():
    """Monaghan's Pi term in the continuum: nu_eff = alpha hs c * (its kernel moment);
    checked against direct quadrature of the linearised pair force."""
    kern = kernel("wendland_c4")
    alpha, hs, eps = 1.0, 0.5, 0.01
    w = sound.wave(kernel="wendland_c4", viscosity="monaghan", alpha=alpha, hs=hs, eps=eps, switch="off")
    switched = sound.wave(kernel="wendland_c4", viscosity="monaghan", alpha=alpha, hs=hs, eps=eps)
    # linearised: dv_a/dt = sum_b m alpha hs (v_a - v_b) x W'(x)/(x^2 + eps hs^2) (rho = 1);
    # long waves: -k^2 v nu_eff with nu_eff = -alpha hs/2 int x^3 W'(x)/(x^2 + eps hs^2) dx
    W1 = sp.lambdify(q, kern.derivative_expression(1), "mpmath")
    with mpmath.workdps(30):
        reg = mpmath.mpf(1) / 100 * mpmath.mpf(1) / 4  # eps hs^2, exactly (0.01 is not binary)
        integral = 2 * mpmath.quad(lambda x: x**3 * W1(x) / (x * x + reg), [0, 0.5, 1])
        nu_eff = -alpha * hs / 2 * integral
        assert abs(mpmath.mpf(sp.N(w.nu_pde, 30)) - nu_eff) <= 1e-25 * abs(nu_eff)
        # with Monaghan's switch (approaching pairs only): the first harmonic of
        # min(U cos t, 0), by quadrature, times the unswitched value
        gain = (
            mpmath.quad(
                lambda t: min(mpmath.cos(t), 0) * mpmath.cos(t), [0, mpmath.pi / 2, 3 * mpmath.pi / 2, 2 * mpmath.pi]
            )
            / mpmath.pi
        )
        assert abs(mpmath.mpf(sp.N(switched.nu_pde, 30)) - gain * nu_eff) <= 1e-25 * abs(nu_eff)


# ---- what the derivation finds ------------------------------------------------------------------


def test_delta_sph_with_background_pressure_grows_when_diffusion_exceeds_viscosity():
    """The modified continuum PDE above damps the sound pair at (nu + (1 - 2 beta) D) k^2/2:
    with beta = 1 and D > nu long sound waves grow, on the lattice as in the continuum."""
    grow = sound.wave(
        kernel="wendland_c4",
        density="continuity",
        pressure="symmetric",
        background=1.0,
        viscosity="brookshaw",
        nu=0.05,
        diffusion=0.1,
    )
    K = 400.0
    kk = 2 * np.pi / K
    om = grow.omega(K, 0.05)
    assert om.imag > 0
    # the continuum rate of the modified PDE at this k, to its O(k^2) correction
    assert abs(om.imag * kk - (-(0.05 + (1 - 2) * 0.1) * kk**2 / 2)) <= 1e-2 * abs(om.imag * kk)
    damp = sound.wave(
        kernel="wendland_c4",
        density="continuity",
        pressure="difference",
        background=1.0,
        viscosity="brookshaw",
        nu=0.05,
        diffusion=0.1,
    )
    assert damp.omega(K, 0.05).imag < 0


@pytest.mark.parametrize("phi", [0.3125, 0.1, 0.05])
def test_summation_background_gives_a_phase_error_that_stays_at_fixed_phi(phi):
    """With summation density the EOS is linearised about the lattice's own density
    rho_hat = phi sum_j w(j phi) != 1, and the long-wave density response is the lattice
    moment mu = -phi sum_j (j phi) w'(j phi): Omega -> mu/rho_hat as K -> oo at fixed phi
    (a phase error that converges only as phi -> 0), checked with plain 40-digit sums."""
    w = sound.wave(kernel="wendland_c4", density="summation", pressure="difference")
    W = sound_reference.Kernel(kernel("wendland_c4"))
    with mpmath.workdps(40):
        p = mpmath.mpf(phi)
        n = int(1 / p) + 1
        rho_hat = p * (W(0) + 2 * sum(W(j * p) for j in range(1, n)))
        mu = -2 * p * sum(j * p * W(j * p, 1) for j in range(1, n))
        limit = float(mu / rho_hat - 1)
    assert abs(limit) > 1e-9
    # at K = 1e9 the remaining K-dependence is ~(1e3/1e9)^2 of the K = 1e3 deviation
    # (~1e-12 relative); the float path adds ~1e-16 absolute (4e-9 relative at phi = 0.05)
    assert abs(w.phase_speed_error(1e9, phi) - limit) <= 1e-7 * abs(limit)


# ---- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(density="eulerian"), "density"),
        (dict(pressure="antisymmetric"), "pressure"),
        (dict(viscosity="morris"), "viscosity"),
        (dict(density="summation", diffusion=0.1), "continuity"),
        (dict(viscosity="brookshaw", nu=-0.1), "nu"),
        (dict(viscosity="monaghan", alpha=-1.0), "alpha"),
        (dict(density="continuity", diffusion=-0.1), "diffusion"),
        (dict(nu=0.1), "viscosity"),
        (dict(viscosity="monaghan", hs=0.0), "hs"),
        (dict(background=float("nan")), "background"),
    ],
)
def test_bad_input_is_refused_in_one_line(kwargs, message):
    with pytest.raises(symsph.SymsphError) as info:
        sound.wave(kernel="wendland_c4", **kwargs)
    text = str(info.value)
    assert "\n" not in text and message in text


def test_artificial_viscosity_with_a_gaussian_has_its_effective_viscosity():
    """The regularised term times a Gaussian has no closed-form moments: they are 60-digit
    quadratures.  nu_eff against a direct quadrature of the linearised pair force, as for
    the polynomial kernel above."""
    kern = kernel("gaussian")
    w = sound.wave(kernel="gaussian", viscosity="monaghan", alpha=1.0, hs=0.5, eps=0.01, switch="off")
    W1 = sp.lambdify(q, kern.derivative_expression(1), "mpmath")
    with mpmath.workdps(40):
        reg = mpmath.mpf(1) / 400
        nu_eff = -0.5 / 2 * 2 * mpmath.quad(lambda x: x**3 * W1(x) / (x * x + reg), [0, 0.05, 0.2, 1])
        assert abs(mpmath.mpf(sp.N(w.nu_pde, 40)) - nu_eff) <= 1e-35 * abs(nu_eff)


def test_bad_resolution_is_refused():
    w = sound.wave(kernel="wendland_c4")
    with pytest.raises(symsph.DomainError):
        w.omega(0.1, 0.1)  # K below 2 phi
    with pytest.raises(symsph.DomainError):
        w.omega(10.0, 0.0)
    with pytest.raises(symsph.DomainError):
        w.damping_error(10.0, 0.1)  # inviscid: no damping to compare


def test_readme_sound_snippet_runs_as_pasted():
    text = stated_text()
    start = text.index("from symsph import simulate, sound")
    exec(compile(text[start : text.index("```", start)], "README", "exec"), {})
