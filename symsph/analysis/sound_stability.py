r"""Stability of sound waves on the lattice: Routh--Hurwitz conditions as certified
cosine polynomials.

At fixed ``phi`` every block of a :class:`~symsph.analysis.sound.Wave` is a lattice sum
over the ``N ~ 1/phi`` neighbours inside the support, so with ``s = -i omega dx/c`` the
characteristic polynomial (its exact roots ``s = 0`` removed) is monic with real
coefficients ``c_j(theta)``, ``theta = k dx``, that are *cosine polynomials* in ``theta``
(checked: the sine parts come in pairs).  No mode grows (``Re s <= 0`` for every root) iff

* degree 1: ``c_1 >= 0``;
* degree 2: ``c_1 >= 0`` and ``c_2 >= 0``;
* degree 3: ``c_1, c_2, c_3 >= 0`` and ``c_1 c_2 - c_3 >= 0``

(closed Routh--Hurwitz conditions; for degree <= 3 they are exact, boundaries included:
a boundary case factors into a neutral pair and a decaying or zero root).  Every
condition is a cosine polynomial ``f(theta)`` with ``f(0) = 0`` (each ``c_j`` carries a
factor ``k^2`` or more), so its sign on ``(0, pi]`` is decided by the certified minimum
of ``f/theta^2`` of :class:`symsph.numeric.trigpoly.CosinePolynomial` (Taylor models
with rigorous remainders): a negative band, however narrow, cannot be missed.  The
coefficients of ``f`` are computed exactly up to rounding from samples on ``G``
midpoints (a discrete cosine transform, exact for degree below ``G``).  ``G`` exceeds
twice a degree bound (each wavenumber-dependent block is one lattice sum over at most
``N + 1`` neighbours, so a condition of total degree ``d`` in the blocks has degree at
most ``d (N + 1)`` in ``theta``), and the top half of the coefficients is checked to be
at rounding level.

``"stable"`` means every condition is ``>= -TOLERANCE`` times its own scale
``max |f/theta^2|``: a neutral system (no dissipation) is stable in this sense when
its conservative coefficient is non-negative (no pairing/tensile instability).

>>> from symsph import sound
>>> w = sound.wave(kernel="wendland_c4", density="summation", pressure="symmetric", background=1.0)
>>> w.lattice_stability(0.1).verdict
'stable'
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import sympy as sp

from ..core import validate
from ..core.errors import SchemeError
from ..core.symbols import K
from ..derivation.linearise import k
from ..numeric.trigpoly import CosinePolynomial

__all__ = [
    "LatticeStability",
    "lattice_stability",
    "TOLERANCE",
    "hurwitz_conditions",
    "ContinuumStability",
    "continuum_stability",
    "K_RESOLVED",
    "K_SAMPLED",
    "GROWTH_TOLERANCE",
]

#: a condition ``f/theta^2 >= -TOLERANCE * max|f/theta^2|`` counts as satisfied: the
#: rounding of the sampled coefficients (float64 blocks, ~1e-16 of their size, amplified
#: by at most the degree's log in the transform) is below it
TOLERANCE = 1e-11
#: largest transform size tried before the degree is declared uncertified
_G_MAX = 1 << 16
#: the top half of the transform counts as empty below this fraction of the largest coefficient
_TAIL = 1e-13


class LatticeStability(NamedTuple):
    """The lattice verdict at one spacing (plain data).

    ``verdict``: ``"stable"`` (every condition certified ``>= -tol``), ``"unstable"`` (a
    condition is certified negative beyond rounding) or ``"undecided"``.  ``conditions``:
    per Hurwitz condition, ``(name, min of f/theta^2 relative to its scale, theta at the
    min, certified sign)``.  ``growth``: the largest ``Im omega h/c`` of any mode (from the
    roots, 0 when stable), at wavelength ``K_growth``.  ``degree``: the certified degree
    of the cosine polynomials in ``theta``.
    """

    phi: float
    verdict: str
    conditions: tuple
    growth: float
    K_growth: float
    degree: int


def hurwitz_conditions(c):
    """The closed Routh--Hurwitz conditions ``[(name, value)]`` of a monic polynomial.

    The polynomial is ``s^n + c_1 s^(n-1) + ... + c_n`` (``c = [c_1, ..., c_n]``: numbers,
    arrays or SymPy expressions), ``n <= 3``; each must be ``>= 0``."""
    n = len(c)
    if n == 1:
        return [("c1", c[0])]
    if n == 2:
        return [("c1", c[0]), ("c2", c[1])]
    if n == 3:
        return [("c1", c[0]), ("c2", c[1]), ("c3", c[2]), ("c1*c2-c3", c[0] * c[1] - c[2])]
    raise SchemeError(
        f"lattice stability of a degree-{n} relation: closed Routh-Hurwitz conditions are implemented for degree <= 3"
    )


class _Condition(NamedTuple):
    name: str
    function: object  # (k, *Y) -> value (numpy)
    zero_order: int  # f ~ k^(2 p) at k -> 0 (from the continuum limit)
    identically_zero: bool
    block_degree: int  # total degree in the wavenumber-dependent blocks (numerator)


def _conditions(w):
    """The Routh--Hurwitz conditions of ``w`` as functions of ``(k, Y_0, ...)`` (memoised
    on the wave): ``s = -i omega`` with ``c = h = 1``; ``Omega = i s/k``, so the
    coefficient of ``s^(n-j)`` in the monic relation is ``a_(n-j) (k/i)^j``."""
    memo = w.__dict__.get("_hurwitz")
    if memo is not None:
        return memo
    n, r = w.degree, w._zero_low
    a = w._coefficient_exprs
    c = [sp.expand(sp.cancel(a[n - j] * (k / sp.I) ** j / a[n])) for j in range(1, n - r + 1)]
    out = []
    for name, expr in hurwitz_conditions(c):
        expr = sp.expand(sp.cancel(expr))
        if sp.im(sp.expand_complex(expr)).simplify() != 0:
            raise SchemeError(f"{w.system.name}: the lattice relation in s has complex coefficients")
        expr = sp.re(expr) if expr.has(sp.I) else expr
        zero = expr == 0
        cont = sp.expand(expr.subs({y: 1 for y in w._Y}))
        if zero:
            order = 1
        elif cont == 0:
            # the long-wave parts cancel between blocks (Antuono's delta-SPH: a Laplacian
            # minus the divergence of a renormalised gradient): the order of the zero at
            # theta = 0 is read off the lattice itself (_zero_order)
            order = None
        else:
            num = sp.Poly(sp.numer(sp.together(cont)), k)
            order = min(m[0] for m in num.monoms())
            if order % 2:
                raise SchemeError(f"{w.system.name}: condition {name} is odd in k at long waves")
            order //= 2
        # the degree bound: each wavenumber-dependent block is one lattice sum over at most
        # N + 1 neighbours, a trigonometric polynomial of degree <= N + 1 in theta (k^n Y
        # is the sum itself); blocks without K (the summation background density) are
        # constants and may divide
        moving = [y for y, b in zip(w._Y, w.linear.blocks) if any(t.integrand.has(K) for t in b.multiplier.sums)]
        num, den = sp.fraction(sp.together(expr))
        if den.free_symbols & set(moving):
            raise SchemeError(f"{w.system.name}: condition {name} divides by a wavenumber-dependent block")
        degree = sp.Poly(num, *moving).total_degree() if moving and num != 0 else 0
        out.append(
            _Condition(
                name,
                sp.lambdify((k,) + tuple(w._Y), expr, "numpy"),
                None if order is None else max(order, 1),
                zero,
                degree,
            )
        )
    w.__dict__["_hurwitz"] = out
    return out


def _condition_values(w, conditions, theta, ph):
    """``g(theta) = f(theta) / (2 sin^2(theta/2))^(p-1)`` of every condition at ``theta``
    (``f`` with ``s`` in units of ``c/dx``: weight ``phi^j`` on ``c_j``, so ``k = theta/phi``
    and an overall ``phi^w``; the positive factor does not change signs).  Dividing the
    known zero of order ``2p`` at ``theta = 0`` leaves a double zero, as the certificate
    needs; the values are computed from blocks accurate to rounding relative to
    themselves, so the division loses nothing."""
    Kv = 2 * math.pi * ph / theta
    Y, _ = w._blocks_at(Kv, np.full_like(Kv, ph))
    kk = theta / ph
    out = []
    for cnd in conditions:
        if cnd.identically_zero:
            out.append(None)
            continue
        f = np.asarray(cnd.function(kk, *Y), dtype=complex).real * np.ones_like(theta)
        out.append(f / (2 * np.sin(theta / 2) ** 2) ** (cnd.zero_order - 1))
    return out


def _cosine_coefficients(values):
    """``a_m`` with ``f(theta_k) = sum_m a_m cos(m theta_k)`` at ``theta_k = (k + 1/2) pi/G``
    (a DCT-II by one FFT of length ``4 G``; exact for degree below ``G``)."""
    G = values.size
    v = np.zeros(4 * G)
    v[1 : 2 * G : 2] = values
    v[2 * G + 1 :: 2] = values[::-1]
    y = np.fft.rfft(v).real[:G] / 2  # sum_k f_k cos(pi m (2k+1)/(2G))
    a = 2 * y / G
    a[0] /= 2
    return a


def _zero_order(w, cnd, ph):
    """``p`` with ``f ~ theta^(2 p)`` at ``theta -> 0`` for a condition whose long-wave parts
    cancel: from ``f`` at ``theta = 0.02, 0.01`` (a ratio ``4^p``; the blocks are accurate to
    rounding relative to themselves, and the cancelled part is far above it there)."""
    theta = np.array([0.02, 0.01])
    Kv = 2 * math.pi * ph / theta
    Y, _ = w._blocks_at(Kv, np.full_like(Kv, ph))
    f = np.abs(np.asarray(cnd.function(theta / ph, *Y), dtype=complex).real * np.ones_like(theta))
    if not np.all(f > 0):
        return 1
    return max(1, int(round(math.log(f[0] / f[1], 4))))


def lattice_stability(w, phi_value):
    """The certified :class:`LatticeStability` of wave ``w`` at spacing ``phi``."""
    ph = float(validate.spacing(phi_value))
    conditions = [
        c if c.zero_order is not None else c._replace(zero_order=_zero_order(w, c, ph)) for c in _conditions(w)
    ]
    N = math.ceil(1 / ph) + 1
    # the transform is exact for degree below G, and a degree bound beyond G/2 could alias
    # into the low half: G > 2 x (bound) rules both out; the tail test is then a check
    bound = max([c.block_degree * N for c in conditions] + [1])
    G = max(64, 1 << math.ceil(math.log2(max(16 * N, 2 * bound + 2))))
    while True:
        theta = (np.arange(G) + 0.5) * (math.pi / G)
        values = _condition_values(w, conditions, theta, ph)
        coeffs = [None if v is None else _cosine_coefficients(v) for v in values]
        tails_ok = all(
            a is None or np.max(np.abs(a[G // 2 :])) <= _TAIL * max(np.max(np.abs(a)), 1e-300) for a in coeffs
        )
        if tails_ok or G >= _G_MAX:
            break
        G *= 2
    degree, results, signs = 0, [], []
    for cnd, a in zip(conditions, coeffs):
        if a is None:
            results.append((cnd.name, 0.0, 0.0, 1))  # zero by structure (no dissipation)
            signs.append(1)
            continue
        big = np.flatnonzero(np.abs(a) > _TAIL * max(np.max(np.abs(a)), 1e-300))
        n_eff = int(big.max()) if big.size else 0
        degree = max(degree, n_eff + cnd.zero_order - 1)
        f = CosinePolynomial(a[: n_eff + 1]).with_zero_at_origin()
        probe = theta[:: max(1, G // 4096)]
        scale = float(np.max(np.abs(f(probe) / probe**2)))
        if not scale > 0:
            results.append((cnd.name, 0.0, 0.0, 1))
            signs.append(1)
            continue
        m = CosinePolynomial(f.a / scale).minimum_of_ratio(True, TOLERANCE, refine=4)
        sign = m.sign if tails_ok else min(m.sign, 0)
        results.append((cnd.name, float(m.M_min), float(m.theta), int(sign)))
        signs.append(sign)
    verdict = "unstable" if -1 in signs else ("stable" if all(s == 1 for s in signs) else "undecided")
    growth, K_growth = (0.0, math.inf) if verdict == "stable" else w._scan_growth(ph, 2000)
    return LatticeStability(ph, verdict, tuple(results), float(growth), float(K_growth), degree)


# ---- the SPH continuum over every wavelength -------------------------------------------------

#: every K >= K_RESOLVED (wavelengths down to h/100) is scanned at a step in kappa = 2 pi/K
#: that resolves the blocks' oscillation (period 2 pi/nu in kappa for harmonic nu)
K_RESOLVED = 0.01
#: below K_RESOLVED, down to the shortest wave a validated lattice resolves (2 phi_min), the
#: scan is log-spaced
K_SAMPLED = 2 * validate.PHI_MIN
#: a mode grows when Im(omega)/(c k) exceeds this (the rounding of a neutral pair, where the
#: relation's constant coefficient touches zero, is sqrt(eps) ~ 1.5e-8 of the root)
GROWTH_TOLERANCE = 1e-7


class ContinuumStability(NamedTuple):
    """The SPH continuum relation (every block at its ``phi -> 0`` limit) over every ``K``
    (plain data).

    ``verdict``: ``"stable"`` (no mode grows at any scanned ``K``) or ``"unstable"``;
    ``long_wave``: the exact Routh--Hurwitz verdict of the ``K -> oo`` limit
    (``"damped"``, ``"neutral"`` or ``"unstable"``); ``bands``: the ``(K_lo, K_hi)``
    intervals where a mode grows (ends bisected to 1e-6 relative); ``max_growth``: the
    largest ``Im omega h/c`` there, at ``K_at_max_growth`` (``None`` when stable);
    ``K_resolved``/``K_sampled``: the scan's ranges (see :data:`K_RESOLVED`);
    ``certified``: the largest growth confirmed from 50-digit continuum blocks (an
    unstable verdict); a stable verdict is a scan, not a certificate, beyond the long-wave
    limit."""

    verdict: str
    long_wave: str
    bands: tuple
    max_growth: float
    K_at_max_growth: object
    K_resolved: float
    K_sampled: float
    certified: bool

    def to_dict(self):
        return {
            "verdict": self.verdict,
            "long_wave": self.long_wave,
            "bands": [list(b) for b in self.bands],
            "max_growth": self.max_growth,
            "K_at_max_growth": self.K_at_max_growth,
            "K_resolved": self.K_resolved,
            "K_sampled": self.K_sampled,
            "certified": self.certified,
        }


def _relative_growth(w, kappa):
    Kv = 2 * np.pi / kappa
    return np.asarray(w.continuum_growth(Kv)) / kappa  # Im omega / (c k) = growth h/c over k h


def continuum_stability(w):
    """:class:`ContinuumStability` of wave ``w`` (see there): a scan of the continuum
    relation's modes in ``kappa = 2 pi/K``, refined by bisection at the band edges and by
    golden sections at the largest growth, which is then recomputed at 50 digits."""
    long_wave = w.long_wave_stability()[0]
    nu_max = max([t.nu for blk in w.blocks for t in blk.concrete.sums[0].terms] + [1])
    k_res = 2 * math.pi / K_RESOLVED
    kappa = np.unique(
        np.concatenate(
            [
                np.geomspace(2 * math.pi / validate.K_MAX, 1.0, 400),
                np.arange(1.0, k_res, math.pi / (16 * nu_max)),
                np.geomspace(k_res, 2 * math.pi / K_SAMPLED, 400),
            ]
        )
    )
    g = _relative_growth(w, kappa)
    growing = g > GROWTH_TOLERANCE
    if not growing.any():
        return ContinuumStability("stable", long_wave, (), 0.0, None, K_RESOLVED, K_SAMPLED, False)

    def is_growing(x):
        return float(_relative_growth(w, np.array([x]))[0]) > GROWTH_TOLERANCE

    def bisect(inside, outside):
        for _ in range(60):
            if abs(inside - outside) <= 1e-6 * max(inside, outside):
                break
            mid = math.sqrt(inside * outside)
            if is_growing(mid):
                inside = mid
            else:
                outside = mid
        return inside

    bands, i = [], 0
    while i < kappa.size:
        if not growing[i]:
            i += 1
            continue
        j = i
        while j + 1 < kappa.size and growing[j + 1]:
            j += 1
        lo = bisect(kappa[i], kappa[i - 1]) if i > 0 else kappa[i]
        hi = bisect(kappa[j], kappa[j + 1]) if j + 1 < kappa.size else kappa[j]
        bands.append((2 * math.pi / hi, 2 * math.pi / lo))  # in K, ascending
        i = j + 1
    # the largest growth rate (in c/h, not relative): golden sections around the best sample
    rate = g * kappa
    best = int(np.argmax(np.where(growing, rate, -np.inf)))
    lo, hi = kappa[max(best - 1, 0)], kappa[min(best + 1, kappa.size - 1)]
    golden = (math.sqrt(5) - 1) / 2
    for _ in range(80):
        a1, a2 = hi - golden * (hi - lo), lo + golden * (hi - lo)
        r1, r2 = (float(x) for x in _relative_growth(w, np.array([a1, a2])) * np.array([a1, a2]))
        if r1 >= r2:
            hi = a2
        else:
            lo = a1
        if hi - lo <= 1e-12 * hi:
            break
    k_best = 0.5 * (lo + hi)
    g_best = float(_relative_growth(w, np.array([k_best]))[0]) * k_best
    if g_best < rate[best]:
        k_best, g_best = float(kappa[best]), float(rate[best])
    certified = _confirm_growth(w, 2 * math.pi / k_best)
    return ContinuumStability(
        "unstable", long_wave, tuple(bands), g_best, 2 * math.pi / k_best, K_RESOLVED, K_SAMPLED, certified
    )


def _confirm_growth(w, Kv, dps=50):
    """Whether a mode of the continuum relation grows at ``K`` by the 50-digit blocks (their
    continuum integrals from high-precision moments or quadrature) and mpmath roots."""
    import mpmath

    try:
        with mpmath.workdps(dps + 15):
            Y = [blk.continuum_mp(Kv) for blk in w.blocks]
            kk = 2 * mpmath.pi / mpmath.mpf(Kv)
            args = (kk, *Y, *[y - 1 for y in Y])
            a = [mpmath.mpc(f(*args)) for f in w._a_mp]
            roots = (
                mpmath.polyroots(list(reversed(a[w._zero_low :])), maxsteps=400, extraprec=4 * dps)
                if len(a) - w._zero_low > 1
                else []
            )
            return bool(roots) and max(mpmath.im(r) for r in roots) > mpmath.mpf(GROWTH_TOLERANCE) / 10
    except Exception:  # no high-precision continuum for this block: not confirmed
        return False
