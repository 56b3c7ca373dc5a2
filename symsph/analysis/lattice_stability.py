r"""Stability and explicit time steps of an SPH Laplacian over the whole Brillouin zone.

On a lattice the semi-discrete problem ``du_a/dt = A^2 L_a(u)`` has the Fourier modes as
eigenvectors with eigenvalues ``A^2 lambda(k) = -A^2 f(k)``, ``f(k) = |k|^2 M(k)``.  ``f`` is
a trigonometric polynomial, periodic over the reciprocal lattice: in reduced coordinates
``k = t . b`` (``b`` the reciprocal vectors, ``t`` in the unit cell) it is

    f(t) = c_0 + sum_n c_n cos(2 pi n . t)

with integer ``n``: for a scalar stage ``c_n`` is half the stage's coefficient of the
neighbour at ``n`` and ``c_0`` makes ``f(0)`` the operator applied to ``u = 1``; a composed
stage (``div grad``) is multiplied out on a grid of twice the degree, exactly.  So

* the operator is **stable** at this spacing iff ``M >= -TOLERANCE`` at every ``k`` in the
  zone: ``f >= 0`` up to the tolerance;
* an explicit integrator with real-axis limit ``beta`` is stable iff
  ``dt <= beta / (A^2 max f)``: ``dt_max = C h^2/A^2`` with ``C = beta / max_zone f``.

**Certificate.** ``f`` and its gradient are evaluated on an ``m^d`` grid of the unit cell
by FFT; on the box of half-width ``delta/2`` around a grid point the second-order Taylor
bound ``|f(t) - f(t0) - grad f(t0) (t - t0)| <= (1/2) sum_ij H_ij (delta/2)^2``, with
``H_ij = 4 pi^2 sum_n |c_n| |n_i n_j|``, bounds ``f`` from below and above.  A box whose
lower bound is not enough is split (``4^d`` children, values and gradients by direct sums),
up to ``max_levels`` times.  Around the origin, where ``f`` has its double zero,
``1 - cos y >= y^2/2 - y^4/24`` gives ``M >= mu_min(Q)/2 - |k|^2 S_4/24`` on a ball
(``Q = sum -c_n x_n x_n^T``, ``S_4 = sum_{c_n < 0} |c_n| |x_n|^4``).  A grid value below the
tolerance beyond rounding certifies instability at that wave vector.  The largest ``f``
is bounded the same way, to a relative ``1e-4``, so ``dt_max`` is never above the exact
limit and within ``1e-4`` of it.  Where ``f >= 0`` by structure (``Brookshaw`` with a
monotone kernel: every ``c_n <= 0``; ``div grad`` with one gradient twice: ``f = |g|^2``)
the sign needs no grid.

>>> z = zone_stability("brookshaw", "wendland_c2", "square", 0.25)
>>> z.verdict, z.structural
('stable', True)
>>> 0 < z.dt_coefficient("euler") < 1
True
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

from ..core import validate
from ..core.errors import DomainError
from ..core.integrators import REAL_AXIS_LIMIT, method as check_method
from ..core.values import concise_repr
from .lattice_dispersion import LatticeDispersion

__all__ = ["TOLERANCE", "ZoneStability", "zone_stability", "cosine_coefficients"]

#: ``M >= -TOLERANCE`` counts as ``M >= 0`` (as in 1D, :data:`symsph.analysis.stability.TOLERANCE`).
TOLERANCE = 1e-13
#: relative accuracy of the certified ``max f`` behind ``dt_max``
MAX_RELATIVE = 1e-4
#: rounding of an FFT or a direct sum, relative to ``sum |c_n|``
_ROUNDING = 1e-13


@dataclass(frozen=True, repr=False)
class ZoneStability:
    """The verdict of one (scheme, kernel, lattice, phi) over the Brillouin zone.

    ``verdict`` is ``"stable"`` (certified ``M >= -TOLERANCE`` everywhere), ``"unstable"``
    (a wave vector with ``M`` below it beyond rounding) or ``"undecided"`` (boxes left after
    ``max_levels`` splits: ``undecided_boxes``).  ``M_min`` is the smallest ``M`` found and
    ``worst_wave_vector`` where (units ``1/h``, the representative in the first zone);
    ``unstable_wave_vectors`` lists up to 20 of the certified unstable ones, worst first.
    ``eigen_max`` is a certified upper bound of ``max |k|^2 M`` (``h = 1``), within
    ``1e-4`` of ``eigen_max_attained``, the largest value found.
    """

    scheme: str
    kernel: str
    lattice: str
    phi: float
    verdict: str
    structural: bool
    M_min: float
    worst_wave_vector: tuple
    unstable_wave_vectors: tuple
    eigen_max: float
    eigen_max_attained: float
    wave_vector_at_max: tuple
    boxes: int
    undecided_boxes: int

    __repr__ = concise_repr

    def dt_coefficient(self, method="rk4", allow_unstable=False):
        """``C`` in ``dt_max = C h^2 / A^2`` for ``method`` (``euler``, ``rk2``, ``rk4``);
        ``h`` is the support radius.  Withheld (``DomainError``) where the operator is
        not certified stable, unless ``allow_unstable``."""
        check_method(method)
        if self.verdict != "stable" and not allow_unstable:
            raise DomainError(
                f"{self.scheme} x {self.kernel} on {self.lattice} at phi = {self.phi:g} is {self.verdict} "
                f"(M = {self.M_min:.3g} at k = {np.round(self.worst_wave_vector, 4).tolist()}): no time step "
                "is certified; pass allow_unstable=True for the spectral-radius coefficient anyway"
            )
        return REAL_AXIS_LIMIT[method] / self.eigen_max if self.eigen_max > 0 else float("inf")

    def to_dict(self):
        """Plain data (lists for the wave vectors)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("worst_wave_vector", "wave_vector_at_max"):
            out[k] = list(out[k])
        out["unstable_wave_vectors"] = [list(v) for v in self.unstable_wave_vectors]
        return out


def cosine_coefficients(dispersion, phi):
    """``(n, c, c0, structural)``: the cosine coefficients of ``f`` at one spacing.

    ``f(t) = c0 + sum_n c_n cos(2 pi n.t)``.

    ``n`` are integer rows (each ``+-n`` pair listed both ways), ``c`` their coefficients;
    ``structural`` says ``f >= 0`` holds by construction."""
    d = dispersion
    n, x, r, (w0, w1, w2) = d.neighbours(phi)
    V = float(d.lattice.volume) * phi**d.dimension
    stages = d.stages
    if len(stages) == 1 and stages[0].rank == 0:
        # lambda = C + sum a sin^2(theta/2) = C + sum a/2 - sum a/2 cos(theta): f = -lambda
        a = np.broadcast_to(stages[0].functions["numpy"](r, np.pi, V, d.dimension, w0, w1, w2), r.shape)
        C = d.stage_constant(stages[0], phi)
        c = a / 2
        structural = bool(np.all(c <= 0) and C <= 0)
        return n, c.astype(float), float(-C - np.sum(a) / 2), structural
    # a composition: each stage's symbol on a grid that holds the product's degree, then back
    R = int(np.max(np.abs(n))) if len(n) else 0
    m = 4 * R + 2
    t = np.stack(np.meshgrid(*[np.arange(m) / m] * d.dimension, indexing="ij"), -1)
    phase = 2 * np.pi * (t.reshape(-1, d.dimension) @ n.T)  # (m^d, P)
    symbols = []
    for stage in stages:
        f = stage.functions
        if stage.rank == 0:
            a = np.broadcast_to(f["numpy"](r, np.pi, V, d.dimension, w0, w1, w2), r.shape)
            symbols.append(d.stage_constant(stage, phi) + np.sin(phase / 2) ** 2 @ a)
        else:
            b = np.broadcast_to(f["numpy"](r, np.pi / 2, V, d.dimension, w0, w1, w2), r.shape)
            symbols.append(np.sin(phase) @ (b[:, None] * x / r[:, None]))
    lam = d.compose(symbols).reshape((m,) * d.dimension)
    coef = np.real(np.fft.fftn(-lam)) / m**d.dimension  # f's coefficients, indices mod m
    idx = np.stack(np.meshgrid(*[np.arange(m)] * d.dimension, indexing="ij"), -1).reshape(-1, d.dimension)
    nn = np.where(idx > m // 2, idx - m, idx)
    cc = coef.reshape(-1)
    keep = (np.abs(cc) > 1e-15 * np.max(np.abs(cc))) & np.any(nn != 0, axis=1)
    c0 = float(cc[~np.any(nn != 0, axis=1)][0])
    vec = [s for s in stages if s.rank == 1]
    # div grad with one gradient twice: f = |g|^2 >= 0
    structural = len(vec) == 2 and vec[0].odd == vec[1].odd and vec[0].self_value == vec[1].self_value
    if all(s.rank == 1 for s in stages):
        c0 = -float(np.sum(cc[keep]))  # f(0) = 0 exactly: sin(0) = 0 in every vector stage
    return nn[keep], cc[keep], c0, structural


class _Poly:
    """``f(k) = c0 + sum c cos(k . x)`` (``k`` in ``1/h``, ``x`` the neighbours in ``h``): point
    values and gradients by direct sums, and the coefficient-norm derivative bounds."""

    def __init__(self, x, c, c0):
        self.x, self.c, self.c0 = x, c, c0
        self.d = x.shape[1]
        self.scale = float(np.sum(np.abs(c))) + abs(c0)
        ell1 = np.sum(np.abs(x), axis=1)
        # the second and third derivatives contracted with a box of half-width w (infinity
        # norm) are at most these times w^2 and w^3: the Taylor remainders' bounds
        self.second = float(np.sum(np.abs(c) * ell1**2))
        self.third = float(np.sum(np.abs(c) * ell1**3))

    def at(self, k):
        """``(f, |grad f|_1)`` at the rows of ``k`` (chunked)."""
        f, g = np.empty(len(k)), np.empty(len(k))
        for lo in range(0, len(k), 1024):
            ph = k[lo : lo + 1024] @ self.x.T
            f[lo : lo + 1024] = self.c0 + np.cos(ph) @ self.c
            g[lo : lo + 1024] = np.sum(np.abs(np.sin(ph) @ (self.c[:, None] * self.x)), axis=1)
        return f, g

    def hessian(self, k0):
        """The Hessian of ``f`` at ``k0`` (``d x d``)."""
        w = -self.c * np.cos(self.x @ k0)
        return np.einsum("p,pi,pj->ij", w, self.x, self.x)


def _symmetry(x, c):
    """``(flips, permutations)``: whether ``f`` is even in every Cartesian component and
    whether it is symmetric under every permutation of the axes (checked on the
    coefficients, so a user's lattice gets only the reduction it has)."""

    def key(xx):
        return {tuple(np.round(v, 9)) + (round(float(cc), 12),) for v, cc in zip(xx, c)}

    ref = key(x)
    d = x.shape[1]
    flips = all(key(x * s) == ref for s in np.eye(d) * -2 + 1)
    perms = flips and all(key(x[:, list(p)]) == ref for p in itertools.permutations(range(d)))
    return flips, perms


def _origin_ball(poly):
    """Radius of the ball around ``k = 0`` on which ``M >= 0`` is certified (0 if none)."""
    if abs(poly.c0 + np.sum(poly.c)) > _ROUNDING * poly.scale:
        return 0.0  # f(0) != 0 (the direct form): the ordinary boxes decide
    p = -poly.c
    Q = np.einsum("p,pi,pj->ij", p, poly.x, poly.x)
    mu = float(np.linalg.eigvalsh(Q)[0])
    S4 = float(np.sum(np.where(p > 0, p, 0) * np.sum(poly.x**2, axis=1) ** 2))
    if mu <= 0:
        return 0.0
    # M >= mu/2 - |k|^2 S4/24: at |k|^2 = 6 mu/S4 half of mu/2 is left
    return float(np.sqrt(6 * mu / S4)) if S4 > 0 else np.inf


def _critical_balls(poly, B):
    """``[(k0, w)]``: the zone's symmetry points ``k0 = t . b``, ``t`` in ``{0, 1/2}^d``
    without the origin, where ``f`` is stationary (by ``k -> -k`` and periodicity) and may
    have a double zero: with ``f(k0) >= -rounding`` and Hessian ``>= mu > 0``, ``f >= 0`` on
    the infinity-norm ball ``|k - k0| <= w = 3 mu / third``."""
    out = []
    for t in itertools.product((0.0, 0.5), repeat=poly.d):
        if not any(t):
            continue
        k0 = np.array(t) @ B
        f0, _ = poly.at(k0[None, :])
        if f0[0] < -_ROUNDING * poly.scale:
            continue
        mu = float(np.linalg.eigvalsh(poly.hessian(k0))[0])
        if mu > 0 and poly.third > 0:
            out.append((k0, 3 * mu / poly.third))
    return out


@functools.lru_cache(maxsize=64)
def _zone(scheme, kernel, lattice, phi, max_levels):
    d = LatticeDispersion(scheme, kernel, lattice)
    n, c, c0, structural = cosine_coefficients(d, phi)
    dim = d.dimension
    B = 2 * np.pi * np.linalg.inv(d.lattice.matrix).T / phi  # reciprocal vectors, 1/h
    poly = _Poly(phi * (n @ d.lattice.matrix), c, c0)
    G = np.vstack([np.zeros(dim), d.lattice.reciprocal_vectors(2) / phi])  # k + G: the first-zone image
    ball = 0.0 if structural else _origin_ball(poly)
    critical = [] if structural else _critical_balls(poly, B)
    rounding = _ROUNDING * poly.scale
    flips, perms = _symmetry(poly.x, c)

    def first_zone(k):
        cand = k[:, None, :] + G[None, :, :]
        norms = np.linalg.norm(cand, axis=2)
        j = np.argmin(norms, axis=1)
        return norms[np.arange(len(k)), j], cand[np.arange(len(k)), j]

    # boxes of side delta over the bounding box of one period (the parallelepiped of the
    # reciprocal vectors), halved per even axis and cut to sorted indices when the axes permute
    extent = 0.5 * np.sum(np.abs(B), axis=0)
    delta = 2 * np.sqrt(2 * 0.02 / dim)  # second-order slack <= 2 % of sum |c| to start
    counts = np.ceil(extent / delta).astype(int)
    axes = [np.arange(0, cnt) if flips else np.arange(-cnt, cnt) for cnt in counts]
    idx = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    if perms:
        idx = idx[np.all(np.diff(idx, axis=1) <= 0, axis=1)]
    level_k = (idx + 0.5) * delta
    validate.check_memory(float(len(level_k)) * 8 * (dim + 6), "the zone's boxes", "use a larger phi")
    found_f, found_k, unstable = [], [], []
    boxes, undecided, best_max, upper_bound = 0, 0, -np.inf, -np.inf
    child = np.array(list(itertools.product((-0.25, 0.25), repeat=dim)))
    for level in range(max_levels + 1):
        level_f, level_g = poly.at(level_k)
        kmag, _ = first_zone(level_k)
        boxes += len(level_k)
        found_f.append(level_f)
        found_k.append(level_k)
        best_max = max(best_max, float(np.max(level_f)))
        w = delta / 2
        slack = level_g * w + poly.second * w**2 / 2 + rounding
        lower, upper = level_f - slack, level_f + slack
        radius = w * np.sqrt(dim)
        if structural:
            sign_ok = np.ones(len(level_k), bool)
        else:
            bad = (level_f < -TOLERANCE * kmag**2 - rounding) & (kmag > 0)
            unstable.extend(zip(level_f[bad] / kmag[bad] ** 2, map(tuple, level_k[bad])))
            kfloor = np.maximum(kmag - radius, 0.0)
            sign_ok = (lower >= -TOLERANCE * kfloor**2) | (kmag + radius <= ball) | bad
            for k0, wc in critical:
                near = np.min(np.max(np.abs(level_k[:, None, :] - (k0 + G)[None, :, :]), axis=2), axis=1)
                sign_ok |= near + w <= wc
        max_ok = upper <= best_max * (1 + MAX_RELATIVE)
        split = ~(sign_ok & max_ok)
        if np.any(~split):
            upper_bound = max(upper_bound, float(np.max(upper[~split])))
        if not np.any(split) or level == max_levels:
            if np.any(split):
                undecided = int(np.sum(split & ~sign_ok))
                upper_bound = max(upper_bound, float(np.max(upper[split])))
            break
        parents = level_k[split]
        validate.check_memory(
            float(len(parents) * len(child)) * 8 * (dim + 6), "the zone's refinement", "use a larger phi"
        )
        level_k = (parents[:, None, :] + child[None, :, :] * delta).reshape(-1, dim)
        delta /= 2
    all_f, all_k = np.concatenate(found_f), np.concatenate(found_k)
    all_mag, all_rep = first_zone(all_k)
    with np.errstate(divide="ignore", invalid="ignore"):
        allM = np.where(all_mag > 0, all_f / all_mag**2, np.inf)
    worst, top = int(np.argmin(allM)), int(np.argmax(all_f))
    unstable.sort()
    unstable_k = tuple(tuple(float(v) for v in first_zone(np.array([kk]))[1][0]) for _, kk in unstable[:20])
    verdict = "unstable" if unstable else ("undecided" if undecided else "stable")
    return ZoneStability(
        scheme=d.scheme.name,
        kernel=d.kernel.name,
        lattice=d.lattice.name,
        phi=phi,
        verdict=verdict,
        structural=structural,
        M_min=float(allM[worst]),
        worst_wave_vector=tuple(float(v) for v in all_rep[worst]),
        unstable_wave_vectors=unstable_k,
        eigen_max=float(max(upper_bound, best_max)),
        eigen_max_attained=best_max,
        wave_vector_at_max=tuple(float(v) for v in all_rep[top]),
        boxes=boxes,
        undecided_boxes=undecided,
    )


def zone_stability(scheme, kernel, lattice="square", phi=0.25, max_levels=8):
    """:class:`ZoneStability` of ``scheme x kernel`` on ``lattice`` at spacing ``phi``
    (memoised)."""
    ph = float(validate.real(phi, "phi", lo=0, lo_open=True, hi=1))
    return _zone(scheme, kernel, lattice, ph, int(max_levels))
