r"""A finite-amplitude viscous sound wave: the particle code against a spectral solution of
the nonlinear continuum equations.

The continuum problem is 1D isothermal compressible flow with kinematic viscosity ``nu``
(``c = 1``, support radius ``h = 1``, ``P = P_bg + rho - 1``), written in the Lagrangian
mass coordinate ``m`` (uniform for particles of equal mass ``dx``), where
``d/dx = rho d/dm``:

.. math::  \rho_t = -\rho^2 v_m, \qquad v_t = -\rho_m + \nu \rho\, (\rho v_m)_m .

:func:`spectral_reference` solves it pseudo-spectrally (``M`` Fourier modes, 2/3
dealiasing, classical RK4 with a step far below both stability limits) and reports its
own accuracy by repeating with ``2 M`` modes and half the step.  :func:`finite_amplitude_wave`
starts both from the uniform lattice at rest density with the velocity
``v = A sin(k x)`` (a standing wave, travelling both ways), advances the SPH particles
(:class:`~symsph.simulate.sound.ParticleSystem`, continuity density, difference
pressure, Brookshaw viscosity by default) with RK4 for ``periods`` wave periods, and
returns the largest difference of the particle velocities from the reference at the
particles' mass coordinates, relative to ``A``.  Nothing here comes from the derivation.
The viscous term is ``nu v_xx`` (a kinematic Laplacian of the velocity, as the SPH
operators ``nu L(v)`` approximate), not the conservative ``(rho nu v_x)_x / rho``.

>>> r = finite_amplitude_wave("wendland_c4", K=4.0, phi=0.25, amplitude=1e-2, periods=0.25)
>>> r.n_particles, r.reference_error < 1e-9
(16, True)
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..core.values import concise_repr
from ..core import validate
from ..core.errors import DomainError
from .particles import as_kernel, check_resources, increment, realise_lattice
from .sound import ParticleSystem

__all__ = ["spectral_reference", "finite_amplitude_wave", "FiniteAmplitudeResult"]


def _rhs(rho_hat, v_hat, kwave, nu, keep, M):
    """The Lagrangian equations in Fourier space (products in physical space, dealiased;
    ``n = M`` on every inverse transform, so an odd grid is not shortened by one)."""
    rho = np.fft.irfft(rho_hat * keep, n=M)
    v_m = np.fft.irfft(1j * kwave * v_hat * keep, n=M)
    rho_m_hat = 1j * kwave * rho_hat
    drho = -np.fft.rfft(rho * rho * v_m)
    dv = -rho_m_hat + nu * np.fft.rfft(rho * np.fft.irfft(1j * kwave * np.fft.rfft(rho * v_m) * keep, n=M))
    return drho * keep, dv * keep


def _spectral_run(L, M, amplitude, k, nu, T, dt_factor):
    m = np.arange(M) * (L / M)
    kwave = 2 * np.pi * np.fft.rfftfreq(M, d=L / M)
    keep = (np.abs(kwave) <= (2.0 / 3.0) * np.max(np.abs(kwave))).astype(float)
    rho_hat = np.fft.rfft(np.ones(M))
    v_hat = np.fft.rfft(amplitude * np.sin(k * m))
    dm = L / M
    dt0 = min(0.5 * dm, 0.25 * dm * dm / max(nu, 1e-300)) * dt_factor
    steps = max(1, math.ceil(T / dt0))
    dt = T / steps
    for _ in range(steps):
        k1 = _rhs(rho_hat, v_hat, kwave, nu, keep, M)
        k2 = _rhs(rho_hat + 0.5 * dt * k1[0], v_hat + 0.5 * dt * k1[1], kwave, nu, keep, M)
        k3 = _rhs(rho_hat + 0.5 * dt * k2[0], v_hat + 0.5 * dt * k2[1], kwave, nu, keep, M)
        k4 = _rhs(rho_hat + dt * k3[0], v_hat + dt * k3[1], kwave, nu, keep, M)
        rho_hat = rho_hat + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v_hat = v_hat + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return np.fft.irfft(v_hat, n=M), np.fft.irfft(rho_hat, n=M)


def spectral_reference(L, n, amplitude, k, nu, T, modes=None):
    """``(v, rho, error)`` of the continuum solution at the ``n`` equally spaced mass
    coordinates ``a L/n`` at time ``T``; ``error`` is the largest velocity difference from a
    run with twice the modes and half the step (relative to ``amplitude``)."""
    M = modes or max(128, 1 << math.ceil(math.log2(2 * n)))
    M = n * math.ceil(M / n)
    M += M % 2 * M  # even: an odd multiple of n doubles (still a multiple of n)
    v1, r1 = _spectral_run(L, M, amplitude, k, nu, T, 1.0)
    v2, r2 = _spectral_run(L, 2 * M, amplitude, k, nu, T, 0.5)
    step1, step2 = M // n, 2 * M // n
    v, rho = v2[::step2], r2[::step2]
    error = float(np.max(np.abs(v1[::step1] - v)) / amplitude)
    return v, rho, error


@dataclass(frozen=True)
class FiniteAmplitudeResult:
    """One finite-amplitude run: ``error`` = max |v_SPH - v_reference| / A at time ``T``."""

    __repr__ = concise_repr

    kernel: str
    K: float
    phi: float
    n_particles: int
    amplitude: float
    periods: float
    T: float
    dt: float
    error: float
    reference_error: float
    seconds: float

    def as_dict(self):
        return asdict(self)


def finite_amplitude_wave(
    kernel,
    K,
    phi,
    amplitude=1e-2,
    periods=1.0,
    nu=0.05,
    viscosity="brookshaw",
    pressure="difference",
    density="continuity",
    dt_factor=0.1,
):
    """Advance a standing viscous sound wave of amplitude ``A`` (velocity ``A sin(k x)``,
    ``K = lambda/h``) at spacing ``phi`` for ``periods`` periods ``lambda/c``; see the module
    docstring."""
    start = time.perf_counter()
    kern = as_kernel(kernel)
    amplitude = validate.real(amplitude, "amplitude", lo=1e-8, hi=0.2)
    periods = validate.real(periods, "periods", lo=0, lo_open=True, hi=100)
    nu = validate.real(nu, "nu", lo=0, hi=10)
    if density != "continuity":
        raise DomainError("the finite-amplitude check starts at rest density: use density='continuity'")
    if viscosity not in ("direct", "difference", "nested", "brookshaw"):
        raise DomainError(
            f"viscosity {viscosity!r}: the reference is viscous acoustics with nu; the particle "
            "code must use a Laplacian (direct, difference, nested or brookshaw)"
        )
    n, waves, K_real = realise_lattice(K, phi, 4096)
    if waves != 1:
        raise DomainError(
            f"K = {K} and phi = {phi}: the box must hold one wavelength (K/phi an integer "
            "and K >= 2, two support radii)"
        )
    phi = float(phi)
    T = periods * K_real
    # reach: the largest displacement, A T (a bound), so that no neighbour enters unseen
    system = ParticleSystem(
        kern,
        n,
        phi,
        density=density,
        pressure=pressure,
        background=0.0,
        viscosity=viscosity,
        nu=nu,
        alpha=0.0,
        hs=0.5,
        eps=0.01,
        diffusion=0.0,
        reach=min(2 * amplitude * T + 1e-9, 0.5),
    )
    # the sound speed bounds the step (dx/c) and the viscosity (dx^2/nu); dt_factor below both
    dt0 = dt_factor * min(phi, phi * phi / max(nu * 4, 1e-300))
    steps = max(1, math.ceil(T / dt0))
    dt = T / steps
    check_resources(n, system.pairs_per_particle, 4 * steps, f"a finite-amplitude run of {steps} steps")
    x0 = np.arange(n) * phi
    k = 2 * math.pi / K_real
    y = np.concatenate([np.zeros(n), amplitude * np.sin(k * x0), np.zeros(n)])
    for _ in range(steps):
        y = y + increment(system, y, dt, "rk4")
    v_ref, _, ref_err = spectral_reference(K_real, n, amplitude, k, nu, T)
    error = float(np.max(np.abs(y[n : 2 * n] - v_ref)) / amplitude)
    return FiniteAmplitudeResult(
        kern.name, K_real, phi, n, amplitude, periods, T, dt, error, ref_err, time.perf_counter() - start
    )
