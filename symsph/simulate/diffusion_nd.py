"""An independent particle check of the 2D/3D Laplacians: the decay rate of one mode.

Particles sit on a periodic block of ``cells^d`` primitive cells of a lattice; the field
``u = cos(k . x)`` with ``k`` a wave vector of the periodic block; each scheme is applied as
an SPH code applies it, pair by pair, with Cartesian vectors and the kernel's values only
(no Fourier algebra, no derivation code).  ``du/dt = L u`` is linear and the mode is an
eigenvector on the periodic block, so its decay rate ``-(L u)_a / u_a`` is the measured
``M k^2``; the rate is read off by least squares over all particles.

>>> res = mode_decay("brookshaw", "wendland_c2", "square", cells=24, phi=0.25, mode=(2, 1))
>>> res.n_particles, round(res.M, 6)
(576, 0.908992)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..core import validate
from ..core.errors import DomainError
from ..core.values import concise_repr
from ..definitions.lattices import lattice as get_lattice
from ..definitions.radial import member

__all__ = ["mode_decay", "NdModeResult", "SCHEMES_ND"]

#: the schemes this particle code applies (the same names as symsph's)
SCHEMES_ND = ("direct", "difference", "nested", "brookshaw")


@dataclass(frozen=True)
class NdModeResult:
    """The measured multiplier ``M = rate / |k|^2`` of one mode (plain data)."""

    __repr__ = concise_repr

    scheme: str
    kernel: str
    lattice: str
    phi: float
    K: float
    direction: tuple
    n_particles: int
    M: float
    residual: float  # max |L u + M k^2 u| / max |L u|: 0 up to rounding when u is an eigenvector


def _pairs(A, cells, phi):
    """Every (a, b, x_ab) with 0 < |x_ab| < h = 1 on the periodic block, by periodic images."""
    d = A.shape[0]
    grid = np.array(list(itertools.product(range(cells), repeat=d)))
    x = phi * (grid @ A)  # positions, units of h
    box = phi * cells * A  # the block's edge vectors
    # the block must hold the support ball once: its inscribed radius (half the smallest
    # distance between opposite faces) beyond h
    normals = np.linalg.inv(box).T
    inscribed = 0.5 / np.max(np.linalg.norm(normals, axis=1))
    if inscribed <= 1.0:
        raise DomainError(
            f"cells = {cells} is too few: the periodic block must be wider than the support "
            f"(inscribed radius {inscribed:.3g} h <= h); use cells > {math.ceil(cells / inscribed)}"
        )
    shifts = np.array(list(itertools.product((-1, 0, 1), repeat=d))) @ box
    out_a, out_b, out_x = [], [], []
    for a in range(len(x)):
        diff = x[a] - x[None, :, :] - shifts[:, None, :]  # (images, n, d): x_a - x_b - shift
        r = np.linalg.norm(diff, axis=-1)
        img, b = np.nonzero((r < 1.0) & (r > 1e-12))
        out_a.append(np.full(len(b), a))
        out_b.append(b)
        out_x.append(diff[img, b])
    return x, np.concatenate(out_a), np.concatenate(out_b), np.concatenate(out_x)


def mode_decay(scheme, kernel, lattice, cells, phi, mode):
    """Apply ``scheme`` to the mode ``mode`` (integer coordinates of ``k`` on the periodic
    block's reciprocal lattice: ``k = sum_i mode_i b_i / (phi cells)``) and measure ``M``."""
    if scheme not in SCHEMES_ND:
        raise DomainError(f"scheme must be one of {', '.join(SCHEMES_ND)}, got {scheme!r}")
    lat = get_lattice(lattice)
    d = lat.dimension
    phi = float(validate.spacing(phi))
    cells = int(validate.real(cells, "cells", lo=2, hi=200))
    mode = np.asarray(mode, dtype=float)
    if mode.shape != (d,) or not np.any(mode):
        raise DomainError(f"mode must be {d} integers, not all zero")
    validate.check_memory(float(cells**d) ** 2 * 3**d * 8.0, "the pair search", "use fewer cells")
    W = member(kernel, d)
    A = lat.matrix
    x, a, b, xab = _pairs(A, cells, phi)
    n = len(x)
    k = (mode @ lat.reciprocal) / (phi * cells)  # a wave vector of the block
    u = np.cos(x @ k)
    r = np.linalg.norm(xab, axis=1)
    V = float(lat.volume) * phi**d
    w1, w2 = W.radial(r, 1), W.radial(r, 2)
    lap = w2 + (d - 1) * w1 / r
    if scheme == "direct":
        L = np.bincount(a, V * u[b] * lap, minlength=n) + V * d * float(W.radial(0.0, 2)) * u
    elif scheme == "difference":
        L = np.bincount(a, V * (u[b] - u[a]) * lap, minlength=n)
    elif scheme == "brookshaw":
        L = np.bincount(a, 2 * V * (u[a] - u[b]) * w1 / r, minlength=n)
    else:  # nested: the SPH gradient, twice
        grad_w = (w1 / r)[:, None] * xab  # grad_a W(x_ab)
        g = np.stack([np.bincount(a, V * (u[b] - u[a]) * grad_w[:, i], minlength=n) for i in range(d)], axis=1)
        L = np.bincount(a, V * np.sum((g[b] - g[a]) * grad_w, axis=1), minlength=n)
    k2 = float(k @ k)
    rate = -float(L @ u) / float(u @ u)
    M = rate / k2
    residual = float(np.max(np.abs(L + rate * u)) / max(np.max(np.abs(L)), 1e-300))
    K = 2 * math.pi / math.sqrt(k2)
    return NdModeResult(scheme, W.name, lat.name, phi, K, tuple(k / math.sqrt(k2)), n, M, residual)
