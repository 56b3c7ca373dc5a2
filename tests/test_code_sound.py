"""The codes' sound-wave equations against their own loops, linearised numerically.

Each code's particle equations are transcribed here from its source (DualSPHysics's
``InteractionForcesFluid``, PySPH's ``ContinuityEquation``, ``SummationDensity`` and
``MomentumEquation``) with its own kernel functions and Tait's equation of state, on a
periodic lattice in plain floats; none of symsph's systems, kernels or sums are used.  The
rates are linearised about the lattice at rest by central differences along a Fourier mode
(cos and sin perturbations of each field), which gives the mode's matrix ``A``; its
eigenvalues ``lambda = -i omega`` are the code's own sound waves.  The forward one must be
the catalogue's ``omega/(c k)``.
"""

import math

import numpy as np
import pytest

import symsph
from symsph import codes

#: central differences at amplitude 1e-5: truncation ~1e-10 relative, rounding ~1e-11
TOLERANCE = 1e-8
AMPLITUDE = 1e-5
GAMMA = 7.0


def _tait(rho, c0=1.0, rho0=1.0):
    B = c0**2 * rho0 / GAMMA
    return B * ((rho / rho0) ** GAMMA - 1)


def _ds_wendland_fac(r, h):
    # DualSPHysics FunSphKernel.h: fac = (dW/dr)/r = bwenh (1 - q/2)^3, bwenh = -5 awen/h^2
    q = r / h
    return np.where(q < 2, -5 * (3 / (4 * h)) / h**2 * np.clip(1 - q / 2, 0, None) ** 3, 0.0)


def _pysph_cubic(r, h):
    q = r / h
    w = np.where(q <= 1, 1 - 1.5 * q**2 * (1 - 0.5 * q), np.where(q <= 2, 0.25 * (2 - q) ** 3, 0.0))
    return 2 / (3 * h) * w


def _pysph_cubic_dwdr(r, h):
    q = r / h
    d = np.where(q <= 1, -3 * q + 2.25 * q**2, np.where(q <= 2, -0.75 * (2 - q) ** 2, 0.0))
    return 2 / (3 * h) * d / h


def _separations(x, n, dx):
    X = x[:, None] - x[None, :]
    return X - n * dx * np.round(X / (n * dx))


def _dualsphysics_rates(x, v, rho, h, n, dx, alpha, delta, c0=1.0):
    """DualSPHysics's ar (continuity + DDT) and ace (pressure + artificial viscosity, no switch)."""
    m = 1.0 * dx
    X = _separations(x, n, dx)
    r = np.abs(X)
    inside = (r > 1e-12) & (r < 2 * h)
    fac = np.where(inside, _ds_wendland_fac(r, h), 0.0)
    frx = fac * X
    dvx = v[:, None] - v[None, :]
    p = _tait(rho, c0)
    eta2 = (h * 0.1) ** 2
    ar = np.sum(m * dvx * frx * (rho[:, None] / rho[None, :]), axis=1)
    ddtkh = 2 * h * delta
    visc_densi = ddtkh * c0 * (rho[:, None] / rho[None, :] - 1) / (r**2 + eta2)
    ar += np.sum(np.where(inside, visc_densi * (X * frx) * m, 0.0), axis=1)
    prs = (p[:, None] + p[None, :]) / (rho[:, None] * rho[None, :])
    ace = np.sum(-prs * m * frx, axis=1)
    amubar = h * (X * dvx) / (r**2 + eta2)
    robar = (rho[:, None] + rho[None, :]) * 0.5
    pi_visc = (-alpha * c0 * amubar / robar) * m
    ace -= np.sum(np.where(inside, pi_visc * frx, 0.0), axis=1)
    return ace, ar


def _pysph_rates(x, v, rho, h, n, dx, alpha, summation, c0=1.0, beta=1.0):
    """PySPH's ContinuityEquation (or SummationDensity) and MomentumEquation (no switch)."""
    m = 1.0 * dx
    X = _separations(x, n, dx)
    r = np.abs(X)
    inside = (r > 1e-12) & (r < 2 * h)
    rho0 = 1.0
    if summation:
        rho = np.sum(m * _pysph_cubic(r, h), axis=1)  # the self term (r = 0) included
        # TaitEOS's rho0 is the lattice's own summation density (no background pressure)
        x0 = np.arange(n) * dx
        rho0 = float(np.sum(m * _pysph_cubic(np.abs(_separations(x0, n, dx)[0]), h)))
    DWIJ = np.where(inside, _pysph_cubic_dwdr(r, h) * X / np.where(inside, r, 1.0), 0.0)
    VIJ = v[:, None] - v[None, :]
    arho = np.sum(m * VIJ * DWIJ, axis=1)
    p = _tait(rho, c0, rho0)
    tmp = p[:, None] / rho[:, None] ** 2 + p[None, :] / rho[None, :] ** 2
    HIJ, EPS = h, 0.01 * h * h
    muij = HIJ * VIJ * X / (r**2 + EPS)
    RHOIJ1 = 1 / (0.5 * (rho[:, None] + rho[None, :]))
    piij = (-alpha * c0 * muij + beta * muij * muij) * RHOIJ1
    au = np.sum(-m * (tmp + piij) * DWIJ, axis=1)
    return au, (None if summation else arho)


def _pysph_delta_sph_rates(x, v, rho, h, n, dx, delta, c0=1.0):
    """PySPH's WCSPHScheme with delta_sph (alpha = 0): ContinuityEquation, then
    GradientCorrection (1D: DWIJ times 1/sum_j V_j (x_j - x_i) DWIJ) in front of
    ContinuityEquationDeltaSPHPreStep (gradrho), then ContinuityEquationDeltaSPH with the
    uncorrected DWIJ; MomentumEquation's pressure."""
    m = 1.0 * dx
    X = _separations(x, n, dx)
    r = np.abs(X)
    inside = (r > 1e-12) & (r < 2 * h)
    DWIJ = np.where(inside, _pysph_cubic_dwdr(r, h) * X / np.where(inside, r, 1.0), 0.0)
    VIJ = v[:, None] - v[None, :]
    Vj = m / rho[None, :]
    arho = np.sum(m * VIJ * DWIJ, axis=1)
    L = 1.0 / np.sum(Vj * (-X) * DWIJ, axis=1)  # GradientCorrection's matrix, 1D
    gradrho = np.sum((rho[None, :] - rho[:, None]) * (L[:, None] * DWIJ) * Vj, axis=1)
    HIJ, EPS = h, 0.01 * h * h
    fac = -2.0 * (rho[None, :] - rho[:, None]) / (r**2 + EPS)
    psi = fac * X - gradrho[:, None] - gradrho[None, :]
    arho += np.sum(delta * HIJ * c0 * psi * DWIJ * Vj, axis=1)
    p = _tait(rho, c0)
    tmp = p[:, None] / rho[:, None] ** 2 + p[None, :] / rho[None, :] ** 2
    au = np.sum(-m * tmp * DWIJ, axis=1)
    return au, arho


def _mode_matrix(rates, fields, n, dx, wl):
    """``A`` with ``d/dt (X, V[, R]) = A (X, V[, R])`` for the mode ``exp(i k x)``, from
    central differences of the rates at particle 0."""
    k = 2 * math.pi / (wl * dx)
    x0 = np.arange(n) * dx
    base = {"x": x0, "v": np.zeros(n), "rho": np.ones(n)}
    A = np.zeros((len(fields), len(fields)), dtype=complex)
    for col, f in enumerate(fields):
        for part, shape in ((1.0, np.cos(k * x0)), (1j, np.sin(k * x0))):
            out = []
            for sign in (1, -1):
                state = {g: base[g] + (sign * AMPLITUDE * shape if g == f else 0) for g in base}
                acc, drho = rates(state["x"], state["v"], state["rho"])
                out.append({"x": state["v"][0], "v": acc[0], "rho": None if drho is None else drho[0]})
            for row, g in enumerate(fields):
                A[row, col] += part * (out[0][g] - out[1][g]) / (2 * AMPLITUDE)
    return A, k


def _forward(A, k, expected):
    omegas = 1j * np.linalg.eigvals(A) / k  # lambda = -i omega
    return omegas[np.argmin(np.abs(omegas - expected))]


@pytest.mark.parametrize("hdx, wl", [(1.3, 20.0), (1.0, 7.0), (2.1, 12.0)])
def test_dualsphysics_sound_is_its_loop(hdx, wl):
    alpha, delta = 0.05, 0.1
    # the loop has no switch (central differences linearise the term acting on every pair)
    s = codes.sound("dualsphysics", "Artificial+DDT", "Wendland", hdx, alpha=alpha, delta=delta, switch="off")
    n = int(wl) * 4
    A, k = _mode_matrix(
        lambda x, v, rho: _dualsphysics_rates(x, v, rho, hdx, n, 1.0, alpha, delta), ("x", "v", "rho"), n, 1.0, wl
    )
    expected = complex(s.omega(wl))
    measured = _forward(A, k, expected)
    assert abs(measured - expected) <= TOLERANCE * abs(expected), (measured, expected)
    assert expected.imag < 0 and abs(expected.real - 1) < 0.5


@pytest.mark.parametrize("summation", [False, True])
@pytest.mark.parametrize("hdx, wl", [(1.3, 20.0), (2.1, 12.0)])
def test_pysph_sound_is_its_loop(summation, hdx, wl):
    alpha = 0.1
    form = (
        "basic_equations.SummationDensity+wc.basic.MomentumEquation"
        if summation
        else "basic_equations.ContinuityEquation+wc.basic.MomentumEquation"
    )
    s = codes.sound("pysph", form, "CubicSpline", hdx, alpha=alpha, switch="off")
    n = int(wl) * 4
    fields = ("x", "v") if summation else ("x", "v", "rho")
    A, k = _mode_matrix(lambda x, v, rho: _pysph_rates(x, v, rho, hdx, n, 1.0, alpha, summation), fields, n, 1.0, wl)
    expected = complex(s.omega(wl))
    measured = _forward(A, k, expected)
    assert abs(measured - expected) <= TOLERANCE * abs(expected), (measured, expected)


def test_sound_forms_refuse_bad_input_in_one_line():
    for call, message in (
        (lambda: codes.sound("dualsphysics", "Artificial+DDT", "Cubic", 1.3), "Wendland only"),
        (lambda: codes.sound("dualsphysics", "Laminar", "Wendland", 1.3), "unknown DualSPHysics sound form"),
        (
            lambda: codes.sound(
                "pysph", "basic_equations.ContinuityEquation+wc.basic.MomentumEquation", "CubicSpline", 1.3, c0=10.0
            ),
            "takes no parameter 'c0'",
        ),
        (lambda: codes.sound("sphinxsys", "anything", "KernelWendlandC2", 1.3), "unknown SPHinXsys sound form"),
        (lambda: codes.sound("dualsphysics", "Artificial+DDT", "Wendland", 0.2), "fewer than one"),
    ):
        with pytest.raises(symsph.SymsphError) as info:
            call()
        assert "\n" not in str(info.value) and message in str(info.value)


PYSPH_DELTA = "basic_equations.ContinuityEquation+wc.basic.ContinuityEquationDeltaSPH+wc.basic.MomentumEquation"


@pytest.mark.parametrize("hdx, wl", [(1.3, 20.0), (2.1, 12.0), (1.0, 7.0)])
def test_pysph_delta_sph_sound_is_its_loop(hdx, wl):
    """Antuono et al.'s delta-SPH as PySPH's WCSPHScheme assembles it: the forward wave of the
    loop's mode matrix is the catalogue's."""
    s = codes.sound("pysph", PYSPH_DELTA, "CubicSpline", hdx, delta=0.1)
    n = int(wl) * 4
    A, k = _mode_matrix(
        lambda x, v, rho: _pysph_delta_sph_rates(x, v, rho, hdx, n, 1.0, 0.1), ("x", "v", "rho"), n, 1.0, wl
    )
    expected = complex(s.omega(wl))
    measured = _forward(A, k, expected)
    assert abs(measured - expected) <= TOLERANCE * abs(expected), (measured, expected)


def test_pysph_delta_sph_without_viscosity_grows_at_long_waves():
    """A finding: EPS = 0.01 HIJ^2 keeps the Laplacian part's continuum bias b_0 < 0 while the
    gradient part has none, so the renormalised delta-SPH leaves a long-wave anti-diffusion
    delta h c0 b_0 rho_xx: without an artificial viscosity a long wave grows (slowly), in
    the catalogue and in PySPH's loop alike."""
    s = codes.sound("pysph", PYSPH_DELTA, "CubicSpline", 1.3, delta=0.1)
    assert float(s.wave.D_pde) < 0
    assert s.wave.lattice_stability(s.phi).verdict == "unstable"
    wl = 400.0
    n = int(wl)
    A, k = _mode_matrix(
        lambda x, v, rho: _pysph_delta_sph_rates(x, v, rho, 1.3, n, 1.0, 0.1), ("x", "v", "rho"), n, 1.0, wl
    )
    expected = complex(s.omega(wl))
    growing = _forward(A, k, expected)
    assert expected.imag > 0 and growing.imag > 0
    assert abs(growing - expected) <= TOLERANCE * abs(expected)
