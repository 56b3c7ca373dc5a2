"""Direct 1D particle simulation of the four SPH Laplacians (diffusion and viscous Burgers).

This module is the independent check of the dispersion analysis.  It shares no
code with the derivation (``schemes``, ``lattice``, ``asymptotics``,
``numeric``): the operators are written out here as pairwise sums in physical
space, over neighbours found by a sorted sweep over periodic images, and
integrated in time with explicit Runge--Kutta methods.  The only thing taken
from the rest of symsph is the kernel's values and derivatives
(:meth:`symsph.Kernel.value`), plus the lattice geometry rule and the integrators'
amplification polynomials from :mod:`symsph.core`.

Conventions: the kernel has support radius ``h``, ``W(x) = w(|x|/h)/h``,
``V_b = m_b/rho_b`` is the particle volume (``dx`` on a uniform lattice, as in
the seed), and the diffusion problem is ``u_t = A^2 u_xx``.  With
``W'_ab = dW(x_a - x_b)/dx_a`` the operators are

* direct:      ``L_a = sum_b V_b u_b W''_ab``  (self term included)
* difference:  ``L_a = sum_b V_b (u_b - u_a) W''_ab``
* nested:      ``g_a = sum_b V_b (u_b - u_a) W'_ab``, ``L_a = sum_b V_b (g_b - g_a) W'_ab``
* brookshaw:   ``L_a = 2 sum_b V_b (u_a - u_b) W'_ab / x_ab``

>>> r = mode_multiplier("difference", "wendland_c2", K=10.0, phi=0.1)
>>> r.n_particles, r.n_wavelengths
(100, 1)
>>> import symsph      # the derived ADR, computed by the other half of the package
>>> bool(abs(r.M_sim / float(symsph.dispersion("difference", "wendland_c2").multiplier(10.0, 0.1)) - 1) < 1e-12)
True
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from ..core.values import concise_repr
from ..core import validate
from ..core.errors import DomainError, SymsphError, UnknownNameError
from ..core.integrators import invert_real_amplification, method as check_method
from .particles import (
    SAFETY,
    as_kernel,
    check_resources,
    kernel_distances,
    neighbours,
    realise_lattice,
    stable_dt,
    step,
    STAGES,
)

__all__ = [
    "SCHEMES",
    "Laplacian",
    "stiffness_bound",
    "ModeResult",
    "mode_multiplier",
    "GrowthResult",
    "growth_run",
    "cole_hopf",
    "BurgersResult",
    "burgers",
    "order_in_K",
    "order_in_phi",
    "SimulationWarning",
    "REQUIRED_ACCURACY",
]

#: ``mode_multiplier`` warns when its run cannot measure ``M`` to better than this
REQUIRED_ACCURACY = 1e-8
_EPS = float(np.finfo(float).eps)


class SimulationWarning(UserWarning):
    """A run that completed but whose result is less accurate than asked, or risky."""


def _common(scheme, kernel, A, method, safety):
    """Validate what every run takes (one-line errors), warn about risky settings."""
    _check_scheme(scheme)
    kern = as_kernel(kernel)
    # A^2 multiplies the operator: keep it (and A^2 k^2 dt) far from overflow and underflow
    A = validate.real(A, "A", lo=1e-100, hi=1e100)
    check_method(method)
    safety = validate.real(safety, "safety", lo=0, lo_open=True)
    if safety > 1:
        warnings.warn(
            f"safety = {safety:g} exceeds 1: the step is above the Gershgorin bound of the "
            "stability limit and may be unstable",
            SimulationWarning,
            stacklevel=3,
        )
    return kern, A, safety


def _pairs_per_particle(phi):
    return 2 * math.floor(1.0 / phi) + 1


SCHEMES = ("direct", "difference", "nested", "brookshaw")


# ---- operators ---------------------------------------------------------------------
def _check_scheme(name):
    if name not in SCHEMES:
        raise UnknownNameError("scheme", name, SCHEMES)
    return name


class Laplacian:
    """The SPH Laplacian of one scheme on one particle configuration.

    Pair weights are computed once per configuration; applying the operator is a few
    ``bincount`` calls, O(pairs).
    """

    def __init__(self, scheme, kern, x, box, h, volume=None):
        self.scheme = _check_scheme(scheme)
        self.kernel = as_kernel(kern)
        self.h = float(h)
        x = np.asarray(x, dtype=float)
        self.nb = nb = neighbours(x, box, h)
        s = kernel_distances(nb, self.kernel, box, h)
        if volume is None:  # SPH summation density, m_b = box / n, rho_0 = 1
            m = box / x.size
            rho = np.bincount(nb.a, weights=m * self.kernel.value(s) / h, minlength=nb.n)
            volume = m / rho
        self.volume = np.broadcast_to(np.asarray(volume, dtype=float), (nb.n,)).copy()
        Vb = self.volume[nb.b]
        # |x_ab| / h carries the rounding of positions of size box (and of the division)
        ds = 2 * _EPS * (box / self.h + 1.0)
        kv = self.kernel.value
        if scheme in ("direct", "difference"):
            self.w = Vb * kv(s, 2) / h**3
            err = np.abs(Vb) * (self.kernel.value_rounding(s, 2) + np.abs(kv(s, 3)) * ds) / h**3
            if scheme == "difference":
                self.w = np.where(nb.self_pair, 0.0, self.w)
                err = np.where(nb.self_pair, 0.0, err)
        else:
            d1 = kv(s, 1) / h**2
            d1_err = (self.kernel.value_rounding(s, 1) + np.abs(kv(s, 2)) * ds) / h**2
            if scheme == "nested":
                self.w = np.where(nb.self_pair, 0.0, Vb * d1)
                err = np.where(nb.self_pair, 0.0, np.abs(Vb) * d1_err)
            else:
                r = np.where(nb.self_pair, 1.0, np.abs(nb.xab))
                with np.errstate(invalid="ignore", divide="ignore"):
                    self.w = np.where(nb.self_pair, 0.0, 2.0 * Vb * d1 / np.where(nb.self_pair, 1.0, nb.xab))
                err = np.where(nb.self_pair, 0.0, 2.0 * np.abs(Vb) * d1_err / r + np.abs(self.w) * ds * self.h / r)
        #: per pair, a bound of the rounding of ``w`` (kernel evaluation and distances)
        self.w_error = err + 4 * _EPS * np.abs(self.w)

    def _pair_sum(self, values):
        return np.bincount(self.nb.a, weights=values, minlength=self.nb.n)

    def __call__(self, u):
        nb, w = self.nb, self.w
        if self.scheme == "direct":
            return self._pair_sum(w * u[nb.b])
        if self.scheme == "difference":
            return self._pair_sum(w * (u[nb.b] - u[nb.a]))
        if self.scheme == "brookshaw":
            return self._pair_sum(w * (u[nb.a] - u[nb.b]))
        g = self._pair_sum(w * (u[nb.b] - u[nb.a]))
        return self._pair_sum(w * (g[nb.b] - g[nb.a]))

    def _row_bound(self, weights):
        """``max_a`` of the row sum of ``|weights|`` scaled to the operator's form: the
        infinity norm of the pair operator built from those weights."""
        row = float(self._pair_sum(np.abs(weights)).max())
        return row if self.scheme == "direct" else 2.0 * row

    def stiffness_bound(self):
        """Gershgorin bound of ``max |eigenvalue|`` of the operator (rigorous)."""
        if self.scheme == "nested":  # G G with ||G||_inf <= 2 max row sum
            return self._row_bound(self.w) ** 2
        return self._row_bound(self.w)

    def rounding_bound(self):
        """A bound of ``||L~ - L||_inf``, the float operator's departure from the exact one:
        the rounding of every pair weight (:attr:`w_error`) and of the sums over the
        neighbours (``terms eps S``).  It bounds the error of any eigenvalue of a normal
        operator, here the measured rate of a lattice mode."""
        terms = self.nb.count / self.nb.n + 1
        if self.scheme == "nested":
            G, dG = self._row_bound(self.w), self._row_bound(self.w_error) + 2 * terms * _EPS * self._row_bound(self.w)
            return 2 * G * dG + dG * dG
        return self._row_bound(self.w_error) + 2 * terms * _EPS * self._row_bound(self.w)


def stiffness_bound(scheme, kern, x, box, h, volume=None):
    """Gershgorin bound of the spectral radius of the particle Laplacian."""
    return Laplacian(scheme, kern, x, box, h, volume).stiffness_bound()


# ---- Fourier modes on uniform lattices -----------------------------------------------
@dataclass(frozen=True)
class ModeResult:
    """One measured Fourier mode: ``M_sim = rate / (A^2 k^2)``."""

    __repr__ = concise_repr
    scheme: str
    kernel: str
    K: float
    phi: float
    K_realised: float
    n_particles: int
    n_wavelengths: int
    neighbours_per_particle: float
    method: str
    dt: float
    steps: int
    rate: float  # measured decay rate lambda (negative: growth)
    rate_raw: float  # -log(g)/dt without removing the integrator's error
    M_sim: float
    M_sim_raw: float
    accuracy: float  # relative rounding of the measured rate: operator bound + state estimate
    seconds: float

    def as_dict(self):
        return asdict(self)


def mode_multiplier(
    scheme,
    kernel,
    K,
    phi,
    *,
    A=1.0,
    eps=1e-3,
    method="rk4",
    safety=SAFETY,
    dt=None,
    steps=None,
    max_particles=200_000,
    progress=None,
):
    """Run ``u = eps sin(k x)`` on a uniform periodic lattice and measure ``M_sim``.

    Particles sit at ``x_a = (a + 1/2) dx`` so that ``sin(k x)`` is nonzero on the
    lattice even at the Nyquist wave.  The amplitude is the projection on
    ``sin(k x_a)`` after ``steps`` steps; the per-step factor ``g`` gives the rate by
    inverting the integrator's amplification polynomial ``R(-rate dt) = g`` (exact
    for an eigenmode of a linear operator, so ``M_sim`` carries only rounding error);
    ``rate_raw = -log(g)/dt`` is the uncorrected value, which approaches it as
    ``O(dt^p)``.  ``dt`` defaults to :func:`stable_dt` of the Gershgorin bound.
    """
    kern, A, safety = _common(scheme, kernel, A, method, safety)
    eps = validate.real(eps, "eps", lo=1e-200, hi=1e100)
    start = time.perf_counter()
    n, m, K_real = realise_lattice(K, phi, max_particles)
    K, phi = float(K), float(phi)
    cap = 2000 if steps is None else validate.integer(steps, "steps", lo=1)
    check_resources(
        n,
        _pairs_per_particle(phi),
        (cap + 4) * STAGES[method] * (2 if scheme == "nested" else 1),
        f"a mode run with {n} particles at phi = {phi:g}",
    )
    h = 1.0
    dx = phi * h
    box = n * dx
    x = (np.arange(n) + 0.5) * dx
    k = 2.0 * math.pi * m / box
    lap = Laplacian(scheme, kern, x, box, h, volume=dx)
    if dt is None:
        dt = stable_dt(lap.stiffness_bound(), A, method, safety)
    mode = np.sin(k * x)
    norm = float(mode @ mode)
    A2 = A * A
    rhs = lambda u: A2 * lap(u)
    u = eps * mode
    if steps is None:
        # a short probe fixes the run length: long enough that the amplitude changes by
        # ~e (or by the 2000-step cap), short enough that rounding noise cannot grow far
        probe = u
        for _ in range(4):
            probe = step(rhs, probe, dt, method)
        g4 = float(probe @ mode) / (eps * norm)
        z = abs(math.log(abs(g4))) / 4 if g4 > 0 else 1.0
        steps = int(min(2000, max(20, math.ceil(1.0 / max(z, 1e-300)))))
    done = 0
    while done < steps:
        u = step(rhs, u, dt, method)
        done += 1
        if done % 10 == 0:
            # where other modes grow (tensile instability), rounding noise in them grows
            # too; stop once it reaches 1e-3 of the signal -- the projection is still exact
            a = float(u @ mode) / norm
            if np.linalg.norm(u - a * mode) > 1e-3 * abs(a) * math.sqrt(norm):
                break
        if progress and done % 500 == 0:
            progress(f"step {done}/{steps}")
    steps = done
    g_total = float(u @ mode) / (eps * norm)
    if not math.isfinite(g_total):
        raise SymsphError("the mode amplitude overflowed: the time step is unstable for this mode")
    if not g_total > 0:
        raise SymsphError("mode amplitude changed sign: the time step is unstable for this mode")
    log_g = math.log(g_total) / steps
    z = invert_real_amplification(log_g, method)
    rate, rate_raw = -z / dt, -log_g / dt
    # two roundings limit the measured rate: the state's, accumulating like sqrt(steps) eps
    # relative and carried by log(g_total); and the operator's (Laplacian.rounding_bound),
    # which moves the eigenvalue by as much -- relative to the rate, large where M is small
    state_rounding = (1 + math.sqrt(steps)) * _EPS / max(abs(math.log(g_total)), 1e-300)
    operator_rounding = A2 * lap.rounding_bound() / max(abs(rate), 1e-300)
    accuracy = state_rounding + operator_rounding
    if state_rounding > REQUIRED_ACCURACY:
        warnings.warn(
            f"the mode changed by a factor {g_total:.6g} over {steps} steps: the measured rate "
            f"is only accurate to about {accuracy:.1e} (use a larger safety or dt)",
            SimulationWarning,
            stacklevel=2,
        )
    elif accuracy > REQUIRED_ACCURACY:
        warnings.warn(
            f"the mode's rate is {abs(rate) / (A2 * lap.stiffness_bound()):.1e} of the operator's "
            f"largest: rounding in the sums limits the measured rate to about {accuracy:.1e}",
            SimulationWarning,
            stacklevel=2,
        )
    k2 = A2 * k * k
    return ModeResult(
        scheme,
        kern.name,
        K,
        phi,
        K_real,
        n,
        m,
        lap.nb.count / n,
        method,
        dt,
        steps,
        rate,
        rate_raw,
        rate / k2,
        rate_raw / k2,
        accuracy,
        time.perf_counter() - start,
    )


# ---- growth of unstable modes and of noise -------------------------------------------
@dataclass(frozen=True)
class GrowthResult:
    __repr__ = concise_repr
    times: np.ndarray
    amplitudes: np.ndarray  # max |u| (noise) or the mode projection
    rate: float  # growth rate of the operator (integrator's error removed)
    rate_raw: float  # fitted d log(amplitude)/dt over the second half
    n_particles: int
    dt: float


def growth_run(
    scheme,
    kernel,
    phi,
    *,
    K=None,
    n_particles=None,
    t_end=None,
    A=1.0,
    eps=1e-10,
    method="rk4",
    safety=SAFETY,
    dt=None,
    seed=0,
    samples=50,
):
    """Evolve a seeded mode (``K`` given) or random noise (``K=None``) and record growth.

    With ``K`` the amplitude is the projection on the mode; with noise it is ``max |u|``.
    ``rate_raw`` is the least-squares slope of ``log(amplitude)`` over the second half;
    ``rate`` converts the per-step factor through the integrator's amplification
    polynomial (as in :func:`mode_multiplier`), so it is the operator's own rate.
    """
    kern, A, safety = _common(scheme, kernel, A, method, safety)
    phi = float(validate.spacing(phi))
    h, dx = 1.0, phi
    if K is not None:
        n, m, _ = realise_lattice(K, phi)
    else:
        n = max(64, math.ceil(8.0 / dx)) if n_particles is None else validate.integer(n_particles, "n_particles", lo=2)
        m = 0
    what = f"a growth run with {n} particles at phi = {phi:g}"
    check_resources(n, _pairs_per_particle(phi), 1, what)
    box = n * dx
    x = (np.arange(n) + 0.5) * dx
    lap = Laplacian(scheme, kern, x, box, h, volume=dx)
    if dt is None:
        dt = stable_dt(lap.stiffness_bound(), A, method, safety)
    dt = validate.real(dt, "dt", lo=0, lo_open=True)
    if t_end is not None:
        t_end = validate.real(t_end, "t_end", lo=0, lo_open=True)
        check_resources(
            n, _pairs_per_particle(phi), math.ceil(t_end / dt) * STAGES[method] * (2 if scheme == "nested" else 1), what
        )
    if K is not None:
        mode = np.sin(2 * math.pi * m * x / box)
        u = eps * mode
        measure = lambda v: abs(float(v @ mode)) / float(mode @ mode)
    else:
        u = eps * np.random.default_rng(seed).standard_normal(n)
        measure = lambda v: float(np.max(np.abs(v)))
    if t_end is None:
        t_end = 200 * dt
    nsteps = max(samples, int(math.ceil(t_end / dt)))
    every = max(1, nsteps // samples)
    A2 = A * A
    rhs = lambda v: A2 * lap(v)
    times, amps = [0.0], [measure(u)]
    for i in range(1, nsteps + 1):
        u = step(rhs, u, dt, method)
        if i % every == 0:
            times.append(i * dt)
            amps.append(measure(u))
            if not math.isfinite(amps[-1]) or amps[-1] > 1e250:
                break
    t, a = np.array(times), np.array(amps)
    half = t.size // 2
    rate_raw = float(np.polyfit(t[half:], np.log(np.maximum(a[half:], 1e-300)), 1)[0])
    rate = invert_real_amplification(rate_raw * dt, method) / dt
    return GrowthResult(t, a, rate, rate_raw, n, dt)


# ---- viscous Burgers in Lagrangian form ------------------------------------------------
def cole_hopf(x, t, *, U=1.0, nu=0.05, L=1.0, terms=None):
    """Exact periodic solution of ``u_t + u u_x = nu u_xx`` with ``u(x, 0) = U sin(2 pi x / L)``.

    Cole--Hopf: ``u = -2 nu theta_x / theta`` with ``theta = I_0(R) + 2 sum_n I_n(R)
    exp(-nu (2 pi n / L)^2 t) cos(2 pi n x / L)``, ``R = U L / (4 pi nu)``.  The Bessel
    coefficients come from mpmath (scaled by ``e^-R``, 30 digits); the series is summed
    until its terms are below 1e-18 of the leading one.  Accurate to ~1e-14 absolute.

    >>> float(abs(cole_hopf(np.array([0.25]), 0.0)[0] - 1.0)) < 1e-13
    True
    """
    import mpmath

    if nu <= 0 or L <= 0:
        raise DomainError("nu and L must be positive")
    R = U * L / (4 * math.pi * nu)
    with mpmath.workdps(30):
        coeffs = []
        for n in range(0, 10_000):
            c = mpmath.besseli(n, abs(R)) * mpmath.exp(-abs(R))
            coeffs.append(float(c) * (1 if R >= 0 or n % 2 == 0 else -1))
            if n > abs(R) and abs(coeffs[-1]) < 1e-18 * abs(coeffs[0]):
                break
    c = np.array(coeffs if terms is None else coeffs[:terms])
    x = np.asarray(x, dtype=float)
    y = 2 * math.pi * x / L
    ns = np.arange(c.size)
    damp = c * np.exp(-nu * (2 * math.pi * ns / L) ** 2 * t)
    theta = damp[0] + 2 * np.cos(np.multiply.outer(y, ns[1:])) @ damp[1:]
    dtheta = -2 * (2 * math.pi / L) * (np.sin(np.multiply.outer(y, ns[1:])) @ (ns[1:] * damp[1:]))
    return -2 * nu * dtheta / theta


@dataclass(frozen=True)
class BurgersResult:
    __repr__ = concise_repr
    scheme: str
    kernel: str
    K: float
    phi: float
    n_particles: int
    t_end: float
    steps: int
    x0: np.ndarray  # initial (material) positions
    x: np.ndarray  # final positions
    u: np.ndarray  # final velocities
    error_max: float  # max |u_a - u_exact(x_a, t_end)|
    error_rms: float
    seconds: float


def burgers(
    scheme,
    kernel,
    *,
    K,
    n_particles,
    U=1.0,
    nu=0.05,
    t_end=0.2,
    perturb=0.0,
    seed=0,
    method="rk4",
    safety=SAFETY,
    volume="summation",
    cfl=0.2,
    progress=None,
):
    """Viscous Burgers ``du_a/dt = nu L_a(u)``, ``dx_a/dt = u_a`` on a periodic box ``L = 1``.

    The initial wave ``U sin(2 pi x)`` has wavelength 1, so ``h = 1/K`` and
    ``phi = dx/h = K / n_particles``.  Particles move, so the neighbour lists and the
    volumes (``volume="summation"``: ``V_a = m/rho_a`` with SPH summation density, the
    consistent choice on a moving lattice; ``"constant"``: ``dx`` as in the seed) are
    rebuilt at every stage.  ``perturb`` displaces the initial positions by uniform
    random amounts of ``perturb * dx`` (irregular lattice).  The time step is the
    smaller of the diffusive limit (Gershgorin, ``safety``) and ``cfl * dx / max|u|``,
    fixed from the initial state.
    """
    kern, _, safety = _common(scheme, kernel, 1.0, method, safety)
    validate.choice(volume, "volume", ("summation", "constant"))
    n = validate.integer(n_particles, "n_particles", lo=4)
    K = validate.real(K, "K", lo=0, lo_open=True)
    U = validate.real(U, "U", lo=-1e100, hi=1e100)
    nu = validate.real(nu, "nu", lo=1e-100, hi=1e100)
    t_end = validate.real(t_end, "t_end", lo=0, lo_open=True)
    perturb = validate.real(perturb, "perturb", lo=0, hi=1)
    cfl = validate.real(cfl, "cfl", lo=0, lo_open=True)
    box, h = 1.0, 1.0 / K
    dx = box / n
    phi = dx / h
    if not 0 < phi <= 1:
        raise DomainError(f"phi = K / n_particles = {phi!r} must lie in (0, 1]")
    check_resources(n, 3 * _pairs_per_particle(phi), 1, f"a Burgers run with {n} particles at phi = {phi:g}")
    start = time.perf_counter()
    x0 = np.arange(n) * dx
    if perturb:
        x0 = x0 + perturb * dx * np.random.default_rng(seed).uniform(-0.5, 0.5, n)
    u0 = U * np.sin(2 * math.pi * x0)

    def operator(xs):
        return Laplacian(scheme, kern, xs, box, h, volume=None if volume == "summation" else dx)

    lap0 = operator(x0)
    dt = min(stable_dt(lap0.stiffness_bound(), math.sqrt(nu), method, safety), cfl * dx / max(abs(U), 1e-300))
    steps = int(math.ceil(t_end / dt))
    dt = t_end / steps
    check_resources(
        n,
        3 * _pairs_per_particle(phi),
        steps * STAGES[method] * (2 if scheme == "nested" else 1) * 4,
        f"a Burgers run with {n} particles and {steps} steps",
    )

    def rhs(y):
        xs, us = y[:n], y[n:]
        return np.concatenate([us, nu * operator(xs)(us)])

    y = np.concatenate([x0, u0])
    for i in range(steps):
        y = step(rhs, y, dt, method)
        if progress and (i + 1) % 200 == 0:
            progress(f"step {i + 1}/{steps}")
    x, u = y[:n], y[n:]
    exact = cole_hopf(x, t_end, U=U, nu=nu, L=box)
    err = u - exact
    return BurgersResult(
        scheme,
        kern.name,
        float(K),
        phi,
        n,
        t_end,
        steps,
        x0,
        x,
        u,
        float(np.max(np.abs(err))),
        float(np.sqrt(np.mean(err**2))),
        time.perf_counter() - start,
    )


# ---- practical convergence -------------------------------------------------------------
def _slope(xs, ys):
    """Least-squares slope of log(ys) against log(xs)."""
    return float(np.polyfit(np.log(np.asarray(xs, float)), np.log(np.asarray(ys, float)), 1)[0])


def order_in_K(scheme, kernel, *, phi, Ks, **options):
    """Burgers error against Cole--Hopf at fixed ``phi`` for each ``K``: ``error ~ K^-p``.

    ``n_particles = K / phi`` must be an integer for every ``K`` (the lattice is then
    exactly the requested one).  Returns errors, successive slopes and the fitted order.
    """
    errors = []
    for K in Ks:
        n = K / phi
        if abs(n - round(n)) > 1e-9 * n:
            raise DomainError(f"K / phi = {n!r} is not an integer particle count")
        errors.append(burgers(scheme, kernel, K=K, n_particles=int(round(n)), **options).error_max)
    local = [math.log(errors[i] / errors[i + 1]) / math.log(Ks[i + 1] / Ks[i]) for i in range(len(Ks) - 1)]
    return {
        "scheme": scheme,
        "kernel": as_kernel(kernel).name,
        "phi": phi,
        "K": list(Ks),
        "error_max": errors,
        "local_orders": local,
        "order": -_slope(Ks, errors),
    }


def order_in_phi(scheme, kernel, *, K, n_particles, **options):
    """Self-convergence in ``phi = K/n`` at fixed ``K`` (fixed ``h``).

    At fixed ``K`` the error against the exact PDE tends to the continuum (smoothing)
    error, so the order in ``phi`` is measured from differences of successive
    resolutions at the same material particles: doubling ``n`` puts particle ``2a`` of
    the fine run where particle ``a`` of the coarse run started.
    """
    ns = [int(n) for n in n_particles]
    if any(ns[i + 1] != 2 * ns[i] for i in range(len(ns) - 1)):
        raise DomainError("n_particles must double from one run to the next")
    runs = [burgers(scheme, kernel, K=K, n_particles=n, **options) for n in ns]
    diffs = [float(np.max(np.abs(runs[i].u - runs[i + 1].u[::2]))) for i in range(len(ns) - 1)]
    phis = [r.phi for r in runs[:-1]]
    local = [math.log2(diffs[i] / diffs[i + 1]) for i in range(len(diffs) - 1)]
    return {
        "scheme": scheme,
        "kernel": as_kernel(kernel).name,
        "K": K,
        "phi": phis,
        "difference_max": diffs,
        "local_orders": local,
        "error_max": [r.error_max for r in runs],
    }


#: The flow of the practical-convergence study: moderate nonlinearity, smooth to t_end.
