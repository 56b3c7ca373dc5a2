r"""A 1D periodic compressible SPH code: the independent check of the sound-wave analysis.

Nothing here comes from the derivation (no declared systems, no linearisation, no lattice
sums): the equations are written out as pairwise sums in physical space, with the
kernel's values (:meth:`symsph.Kernel.value`) and the integrators' amplification
polynomials from :mod:`symsph.core`.  Support radius ``h = 1``, sound speed ``c = 1``,
particle mass ``m = dx`` (``rho_0 = 1``), ``W'_ab = dW(x_a - x_b)/dx_a``, ``V_b = m/rho_b``:

* positions ``dx_a/dt = v_a``;
* density by summation ``rho_a = sum_b m W_ab`` (self term included; the background is
  the lattice's own ``rho_hat``), or by the continuity equation
  ``drho_a/dt = sum_b m (v_a - v_b) W'_ab [+ D L_brookshaw(rho)_a]`` (background 1);
* pressure ``P = P_bg + (rho - rho_bg)``, ``P_bg = background * rho_bg``;
* momentum ``dv_a/dt = -sum_b m (P_a/rho_a^2 + P_b/rho_b^2) W'_ab`` (symmetric) or
  ``-sum_b m (P_b - P_a)/(rho_a rho_b) W'_ab`` (difference), plus ``nu L(v)`` with one of
  the four Laplacians (volumes ``V_b``) or Monaghan's ``-sum_b m Pi_ab W'_ab``,
  ``Pi_ab = -alpha mu_ab / rho_ab``, ``mu_ab = hs v_ab x_ab / (x_ab^2 + eps hs^2)``.

:func:`sound_mode` measures the complex frequency of the lattice wave of length ``K``: it
starts a small wave ``a cos(k x)`` in each field in turn, takes one explicit step, and
projects the step's change on ``exp(i k x)``.  That is a column of the step's
amplification matrix on the Fourier mode, minus the identity; its eigenvalues ``mu`` are
``R(s dt) - 1`` for the integrator's polynomial ``R``, inverted exactly
(:func:`symsph.core.integrators.invert_increment`), so the measured
``Omega = i s/(c k)`` carries no time-integration error.  The nonlinear terms are removed
by central differences in the amplitude (``+a``, ``-a``: even orders cancel, and with them
the rounding residue of the state at rest) and Richardson extrapolation over ``a, 2a, 4a``.

>>> r = sound_mode("wendland_c4", 2.0, 0.125, density="continuity", pressure="difference")
>>> r.n_particles, r.n_wavelengths, r.modes.shape
(16, 1, (3,))
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..core import validate
from ..core.errors import DomainError, UnknownNameError
from ..core.integrators import invert_increment, method as check_method
from ..core.geometry import lattice_of
from .particles import as_kernel, check_resources, increment, neighbours, realise_lattice

__all__ = [
    "SoundModeResult",
    "sound_mode",
    "SoundDecayResult",
    "sound_decay",
    "ParticleSystem",
    "DENSITIES",
    "PRESSURES",
    "VISCOSITIES",
]

DENSITIES = ("summation", "continuity")
PRESSURES = ("symmetric", "difference")
VISCOSITIES = ("direct", "difference", "nested", "brookshaw", "monaghan")
_EPS = float(np.finfo(float).eps)


class _IncludedEdge:
    """A kernel whose last piece is continued a little past ``q = 1`` (``edge="include"``)."""

    def __init__(self, kern, reach):
        self._kern, self._reach = kern, reach
        self.name = kern.name

    def value(self, x, derivative=0):
        return self._kern.value(x, derivative, edge="include", reach=self._reach)

    def value_rounding(self, x, derivative=0):
        return self._kern.value_rounding(x, derivative)


class ParticleSystem:
    """The nonlinear right-hand side of one formulation on a periodic uniform lattice.

    State: ``y = [xi, v]`` (summation) or ``[xi, v, drho]`` (continuity), each of length
    ``n``; positions are ``a dx + xi_a`` and pair separations ``j dx + xi_a - xi_b`` with
    the lattice part ``j dx`` exact (so pairs ``j`` and ``-j`` cancel at rest)."""

    def __init__(
        self,
        kern,
        n,
        phi,
        *,
        density,
        pressure,
        background,
        viscosity,
        nu,
        alpha,
        hs,
        eps,
        diffusion,
        reach=1e-9,
        switch=False,
        delta_sph="molteni",
        edge="exclude",
    ):
        self.kernel = kern
        self.n, self.dx = n, phi
        self.m = phi
        self.box = n * phi
        x0 = np.arange(n) * phi
        # pairs within the support at rest, with a margin ``reach`` (in h) for neighbours
        # that may move inside: 1e-9 for infinitesimal waves (neighbours exactly at q = 1),
        # more for finite amplitudes (the kernel is evaluated at the actual separation and
        # is zero beyond q = 1)
        nb = neighbours(x0, self.box, 1.0 + reach)
        keep = ~nb.self_pair
        # a neighbour exactly at q = 1 (integer 1/phi): "exclude" leaves it out of the pairs
        # (for an infinitesimal wave it never moves inside); "include" keeps it interacting
        # with the kernel's inside limits while it moves by less than 1e-3 h (far above the
        # linearisation's displacements, far below the next neighbour)
        j = np.rint(nb.xab / phi)
        on_edge = lattice_of(phi).on_integer & (np.abs(j) == lattice_of(phi).N)
        if edge == "exclude" and reach <= 1e-6:
            keep &= ~on_edge
        self.a, self.b = nb.a[keep], nb.b[keep]
        self.offset = j[keep] * (1.0 / lattice_of(phi).N if lattice_of(phi).on_integer else phi)  # exact j dx
        self.density, self.pressure, self.viscosity = density, pressure, viscosity
        self.background, self.nu, self.alpha, self.hs, self.eps, self.D = (background, nu, alpha, hs, eps, diffusion)
        # Monaghan's switch: Pi_ab acts on approaching pairs only (v_ab x_ab < 0)
        self.switch = bool(switch)
        self.delta_sph = delta_sph
        if edge == "include":
            self.kernel = kern = _IncludedEdge(kern, 1e-3)
        self.fields = ("x", "v") if density == "summation" else ("x", "v", "rho")
        self.w0 = float(kern.value(0.0))
        self.w2_0 = float(kern.value(0.0, 2))
        if density == "summation":
            self.rho_bg = float(
                self.m * self.w0 + np.bincount(self.a, weights=self.m * kern.value(self.offset), minlength=n)[0]
            )
        else:
            self.rho_bg = 1.0

    @property
    def pairs_per_particle(self):
        return self.a.size / self.n

    def _sum(self, values):
        return np.bincount(self.a, weights=np.abs(values) if self.magnitude else values, minlength=self.n)

    #: when set, every pair sum adds absolute values: the scale of the sums' rounding
    magnitude = False

    def sum_scale(self, y):
        """Per field, the largest sum of absolute pair terms at ``y`` (rounding scale)."""
        self.magnitude = True
        try:
            out = np.abs(self(y))
        finally:
            self.magnitude = False
        return [float(np.max(out[i * self.n : (i + 1) * self.n])) for i in range(len(self.fields))]

    def __call__(self, y):
        n, m, a, b = self.n, self.m, self.a, self.b
        xi, v = y[:n], y[n : 2 * n]
        r = self.offset + (xi[a] - xi[b])
        kv = self.kernel.value
        W1 = kv(r, 1)
        if self.density == "summation":
            rho = m * self.w0 + self._sum(m * kv(r))
        else:
            rho = self.rho_bg + y[2 * n :]
        R = self.rho_bg
        P = self.background * R + (rho - R)
        if self.magnitude:
            # the pressure's rounding scale: the background and, with summation density,
            # the density itself (rho - R cancels its rounding)
            P = self.background * R + np.abs(rho - R) + (rho if self.density == "summation" else 0.0)
        if self.pressure == "symmetric":
            acc = -self._sum(m * (P[a] / rho[a] ** 2 + P[b] / rho[b] ** 2) * W1)
        else:
            # (rounding scale: the two pressures' sizes add, they do not cancel)
            dP = P[b] + P[a] if self.magnitude else P[b] - P[a]
            acc = -self._sum(m * dP / (rho[a] * rho[b]) * W1)
        if self.viscosity == "monaghan":
            approach = (v[a] - v[b]) * r
            if self.switch:
                approach = np.minimum(approach, 0.0)
            mu = self.hs * approach / (r * r + self.eps * self.hs**2)
            Pi = -self.alpha * mu / (0.5 * (rho[a] + rho[b]))
            acc = acc - self._sum(m * Pi * W1)
        elif self.viscosity is not None:
            acc = acc + self.nu * self._laplacian(self.viscosity, v, rho, r, W1)
        out = [v, acc]
        if self.density == "continuity":
            drho = self._sum(m * (v[a] - v[b]) * W1)
            if self.D and self.delta_sph == "antuono":
                # Antuono et al. (2010): D sum_b psi_ab W'_ab V_b, psi_ab = -2 (rho_b - rho_a) x_ab/x_ab^2
                # - (g_a + g_b), g the gradient renormalised by L_a = 1/sum_b (x_b - x_a) W'_ab V_b
                Vb = m / rho[b]
                L = 1.0 / self._sum(-r * W1 * Vb)
                grad = L * self._sum((rho[b] - rho[a]) * W1 * Vb)
                psi = -2.0 * (rho[b] - rho[a]) / r - (grad[a] + grad[b])
                drho = drho + self.D * self._sum(psi * W1 * Vb)
            elif self.D:
                drho = drho + self.D * self._laplacian("brookshaw", rho, rho, r, W1)
            out.append(drho)
        return np.concatenate(out)

    def density_perturbation(self, y):
        """``rho - rho_bg`` per particle at state ``y``."""
        n = self.n
        if self.density == "continuity":
            return y[2 * n :]
        r = self.offset + (y[:n][self.a] - y[:n][self.b])
        return self.m * self.w0 + np.bincount(self.a, weights=self.m * self.kernel.value(r), minlength=n) - self.rho_bg

    def _laplacian(self, scheme, u, rho, r, W1):
        a, b = self.a, self.b
        Vb = self.m / rho[b]
        if scheme == "direct":
            return self.m / rho * u * self.w2_0 + self._sum(Vb * u[b] * self.kernel.value(r, 2))
        if scheme == "difference":
            return self._sum(Vb * (u[b] - u[a]) * self.kernel.value(r, 2))
        if scheme == "brookshaw":
            return self._sum(2.0 * Vb * (u[a] - u[b]) * W1 / r)
        g = self._sum(Vb * (u[b] - u[a]) * W1)
        return self._sum(Vb * (g[b] - g[a]) * W1)


@dataclass(frozen=True)
class SoundModeResult:
    """One measured lattice sound wave: ``omega`` is the forward ``omega/(c k)``."""

    kernel: str
    formulation: dict
    K: float
    phi: float
    K_realised: float
    n_particles: int
    n_wavelengths: int
    method: str
    dt: float
    amplitude: float
    omega: complex
    modes: np.ndarray  # every measured root, sorted by real part, descending
    accuracy: float  # estimated relative error of the forward root (rounding + nonlinear remainder)
    seconds: float

    def as_dict(self):
        out = asdict(self)
        out["modes"] = [complex(z) for z in self.modes]
        return out


def _forward(modes):
    """The forward wave: the largest real part; when every root is (numerically) on the
    imaginary axis (an overdamped wave), the least damped root that is not the trivial
    displacement mode ``Omega = 0``."""
    scale = max(float(np.max(np.abs(modes))), 1e-300)
    moving = modes[modes.real > 1e-9 * scale]
    if moving.size:
        return complex(moving[np.argmax(moving.real)])
    nontrivial = modes[np.abs(modes) > 1e-9 * scale]
    pool = nontrivial if nontrivial.size else modes
    return complex(pool[np.argmax(pool.imag)])


def sound_mode(
    kernel,
    K,
    phi,
    *,
    density="summation",
    pressure="symmetric",
    background=0.0,
    viscosity=None,
    nu=0.0,
    alpha=1.0,
    hs=0.5,
    eps=0.01,
    diffusion=0.0,
    switch="averaged",
    delta_sph="molteni",
    edge="exclude",
    amplitude=1e-4,
    method="rk4",
    max_particles=200_000,
):
    """Measure the lattice sound wave of length ``K`` (support radii) at spacing ``phi``
    by direct simulation (keywords as :func:`symsph.sound.wave`); see the module docstring.
    Monaghan's viscosity is measured with ``switch="off"`` (acting on every pair): its
    switch is not linear and cannot be linearised by one step (:func:`sound_decay` runs it)."""
    start = time.perf_counter()
    if viscosity == "monaghan" and switch != "off":
        raise DomainError(
            "the switched artificial viscosity (approaching pairs only) is not linear: sound_mode "
            "measures it with switch='off'; sound_decay runs the switched term in time"
        )
    kern = as_kernel(kernel)
    density = validate.choice(density, "density", DENSITIES)
    pressure = validate.choice(pressure, "pressure gradient", PRESSURES)
    if viscosity is not None and viscosity not in VISCOSITIES:
        raise UnknownNameError("viscosity", viscosity, VISCOSITIES)
    background = validate.real(background, "background", lo=0, hi=100)
    nu = validate.real(nu, "nu", lo=0, hi=1e6)
    alpha = validate.real(alpha, "alpha", lo=0, hi=1e6)
    hs = validate.real(hs, "hs", lo=0, lo_open=True, hi=1)
    eps = validate.real(eps, "eps", lo=0)
    diffusion = validate.real(diffusion, "diffusion", lo=0, hi=1e6)
    amplitude = validate.real(amplitude, "amplitude", lo=1e-12, hi=1e-2)
    check_method(method)
    if diffusion > 0 and density != "continuity":
        raise DomainError("diffusion (delta-SPH) acts in the continuity equation: use density='continuity'")
    if nu > 0 and viscosity in (None, "monaghan"):
        raise DomainError("nu is the coefficient of a physical viscosity nu L(v): give viscosity= a Laplacian")
    n, waves, K_real = realise_lattice(K, phi, max_particles)
    K, phi = float(K), float(phi)
    system = ParticleSystem(
        kern,
        n,
        phi,
        density=density,
        pressure=pressure,
        background=background,
        viscosity=viscosity,
        nu=nu,
        alpha=alpha if viscosity == "monaghan" else 0.0,
        hs=hs,
        eps=eps,
        diffusion=diffusion,
        delta_sph=validate.choice(delta_sph, "delta_sph", ("molteni", "antuono")),
        edge=validate.edge(edge),
    )
    nfield = len(system.fields)
    stages = {"euler": 1, "rk2": 2, "rk4": 4}[method]
    check_resources(
        n,
        system.pairs_per_particle,
        4 * nfield * stages * (2 if viscosity == "nested" else 1),
        f"a sound-mode run with {n} particles at phi = {phi:g}",
    )
    k = 2.0 * math.pi * waves / system.box
    x0 = np.arange(n) * phi
    phase = np.exp(-1j * k * x0) / n
    mode = np.cos(k * x0)
    # the projection of the starting wave itself (1/2, or 1 at the Nyquist wave)
    p0 = complex(mode @ phase)
    # |s dt| ~ 0.2 for the measured wave from the inputs alone (sound and every dissipation)
    dt = 0.2 / (k * (1.0 + (nu + diffusion + alpha * hs * (viscosity == "monaghan")) * k))
    scales = (phi, 1.0, 1.0) if density == "continuity" else (phi, 1.0)

    def column(j, level):
        y = np.zeros(nfield * n)
        y[j * n : (j + 1) * n] = level * scales[j] * mode
        change = increment(system, y, dt, method) - increment(system, -y, dt, method)
        return np.array([complex(change[i * n : (i + 1) * n] @ phase) / scales[i] for i in range(nfield)]) / (
            2 * level * p0
        )

    # central differences in the amplitude leave the odd orders: a^2 (smooth terms) and a
    # (a neighbour on a breakpoint where the kernel's derivatives jump, homogeneous of
    # degree 2); Richardson over a, 2a, 4a removes both, leaving O(a^3)
    a = amplitude
    levels = [np.stack([column(j, t * a) for j in range(nfield)], axis=1) for t in (1, 2, 4)]
    G = (8 * levels[0] - 6 * levels[1] + levels[2]) / 3  # the step's matrix minus the identity
    mu = np.linalg.eigvals(G)
    z = np.array([invert_increment(x, method) for x in mu])
    modes = 1j * (z / dt) / k
    order = np.argsort(-modes.real - 1e-9 * modes.imag, kind="stable")
    modes = modes[order]
    # accuracy: rounding of the pair sums (eps times their absolute sums, through the
    # stages, the +-a difference and the Richardson weights, whose absolute sum is 5),
    # relative to the measured wave's own change; and the O(a^3) remainder, estimated from
    # the spread of the levels (|level_1 - level_2| ~ a C_1 + 3 a^2 C_2)
    forward = _forward(modes)
    size = max(abs(forward) * k * dt, 1e-300)
    sums = system.sum_scale(np.zeros(nfield * n))
    rounding = 5 * 2 * stages * _EPS * dt * max(S / sc for S, sc in zip(sums, scales)) / (2 * a * abs(p0)) / size
    spread = float(np.max(np.abs(levels[0] - levels[1])))
    nonlinear = spread * a / max(float(np.max(np.abs(G))), 1e-300)
    accuracy = rounding + nonlinear
    formulation = dict(
        density=density,
        pressure=pressure,
        background=background,
        viscosity=viscosity,
        nu=nu,
        alpha=alpha,
        hs=hs,
        eps=eps,
        diffusion=diffusion,
        delta_sph=delta_sph,
        edge=edge,
    )
    return SoundModeResult(
        kern.name,
        formulation,
        K,
        phi,
        K_real,
        n,
        waves,
        method,
        dt,
        a,
        forward,
        modes,
        accuracy,
        time.perf_counter() - start,
    )


@dataclass(frozen=True)
class SoundDecayResult:
    """A travelling wave run in time: ``omega`` is the measured forward ``omega/(c k)``
    (its imaginary part the damping), from a least-squares line through ``log z(t)`` over
    whole periods, ``z(t) = sum_a (v_a + c rho'_a/rho_bg) exp(-i k x_a)`` the wave's
    projection (the forward combination)."""

    kernel: str
    K: float
    K_realised: float
    phi: float
    n_particles: int
    switch: bool
    alpha: float
    amplitude: float
    periods: float
    steps: int
    omega: complex
    residual: float  # relative rms of the fit
    seconds: float


def _log_fit(z, dt, samples_per_period):
    """``s`` of ``z(t) ~ c exp(s t)``: a least-squares line through ``log z`` (unwrapped
    phase) over whole periods, and the relative rms residual.  A wave with a small admixture
    ``eps`` of the backward wave makes ``log z`` oscillate at twice the frequency with
    amplitude ``eps``; over whole periods that averages out to ``O(eps / (periods))``
    of the frequency."""
    z = np.asarray(z)
    whole = (len(z) - 1) // samples_per_period * samples_per_period + 1
    z = z[:whole]
    t = np.arange(whole) * dt
    logz = np.log(np.abs(z)) + 1j * np.unwrap(np.angle(z))
    A = np.stack([np.ones_like(t), t], axis=1)
    coef, *_ = np.linalg.lstsq(A, logz, rcond=None)
    fit = A @ coef
    residual = float(np.sqrt(np.mean(np.abs(np.exp(fit) - z) ** 2)) / np.sqrt(np.mean(np.abs(z) ** 2)))
    return coef[1], residual


def sound_decay(
    kernel,
    K,
    phi,
    *,
    density="continuity",
    pressure="difference",
    background=0.0,
    viscosity="monaghan",
    alpha=1.0,
    hs=0.5,
    eps=0.01,
    switch=True,
    amplitude=1e-6,
    periods=3.0,
    steps_per_period=200,
    max_particles=20_000,
):
    """Run a small travelling sound wave of length ``K`` (support radii) at spacing ``phi``
    with the nonlinear particle equations (Monaghan's viscosity with or without its
    switch ``v_ab x_ab < 0``) by RK4 for ``periods`` periods, and measure its complex
    frequency (:class:`SoundDecayResult`).  The switched term is not linear, so this is a
    time-domain run, not :func:`sound_mode`'s one-step linearisation; RK4's error in the
    measured rate is about ``(2 pi / steps_per_period)^4 / 120`` relative (7e-9 at 200)."""
    start = time.perf_counter()
    kern = as_kernel(kernel)
    density = validate.choice(density, "density", DENSITIES)
    pressure = validate.choice(pressure, "pressure gradient", PRESSURES)
    if viscosity != "monaghan":
        raise DomainError(
            "sound_decay runs Monaghan's artificial viscosity (viscosity='monaghan'); "
            "the linear terms are measured by sound_mode"
        )
    background = validate.real(background, "background", lo=0, hi=100)
    alpha = validate.real(alpha, "alpha", lo=0, hi=1e6)
    hs = validate.real(hs, "hs", lo=0, lo_open=True, hi=1)
    eps = validate.real(eps, "eps", lo=0)
    amplitude = validate.real(amplitude, "amplitude", lo=1e-12, hi=1e-2)
    periods = validate.real(periods, "periods", lo=0.5, hi=1000)
    steps_per_period = validate.integer(steps_per_period, "steps_per_period", lo=20, hi=100_000)
    n, waves, K_real = realise_lattice(K, phi, max_particles)
    phi = float(phi)
    system = ParticleSystem(
        kern,
        n,
        phi,
        density=density,
        pressure=pressure,
        background=background,
        viscosity="monaghan",
        nu=0.0,
        alpha=alpha,
        hs=hs,
        eps=eps,
        diffusion=0.0,
        switch=switch,
    )
    steps = int(math.ceil(periods * steps_per_period))
    check_resources(n, system.pairs_per_particle, 4 * steps, f"a {steps}-step travelling-wave run with {n} particles")
    k = 2.0 * math.pi * waves / system.box
    x0 = np.arange(n) * phi
    # the continuum's forward wave xi = a sin(k x - c k t): v = rho'/rho = -a c k cos(k x)
    xi = amplitude * np.sin(k * x0)
    v = -amplitude * k * np.cos(k * x0)
    y = np.concatenate([xi, v] + ([-amplitude * k * np.cos(k * x0) * system.rho_bg] if density == "continuity" else []))
    dt = 2 * math.pi / k / steps_per_period
    phase = np.exp(-1j * k * x0)

    def project(state):
        drho = system.density_perturbation(state)
        return complex((state[n : 2 * n] + drho / system.rho_bg) @ phase)

    z = [project(y)]
    for _ in range(steps):
        y = y + increment(system, y, dt, "rk4")
        z.append(project(y))
    forward, residual = _log_fit(np.array(z), dt, steps_per_period)
    omega = complex(1j * forward / k)
    return SoundDecayResult(
        kern.name,
        float(K),
        K_real,
        phi,
        n,
        bool(switch),
        alpha,
        amplitude,
        periods,
        steps,
        omega,
        residual,
        time.perf_counter() - start,
    )
