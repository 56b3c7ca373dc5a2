"""Short-wave (tensile) stability and the explicit time step of the SPH Laplacians.

The semi-discrete diffusion problem ``du_a/dt = A^2 L_a(u)`` on a uniform lattice
has the Fourier modes as eigenvectors with eigenvalues ``-A^2 k^2 M(K, phi)``.  So

* a necessary condition for stability is ``M(K, phi) >= 0`` at every resolvable wave,
  ``K >= 2 phi`` (``theta = k dx`` in ``(0, pi]``): otherwise that mode grows for any
  time step -- the tensile / short-wave instability;
* an explicit integrator with real-axis stability limit ``beta`` (forward Euler and RK2:
  2, RK4: 2.7853) is stable iff ``A^2 k^2 M dt <= beta`` for all resolvable ``k``, i.e.
  ``dt_max = C A^-2 h^2`` with ``C = beta phi^2 / max_theta (theta^2 M)``.

Searching ``theta`` cannot miss a narrow negative band: ``f(theta) = theta^2 M`` is,
up to a constant, a trigonometric polynomial of degree ``n = depth * N`` (``N`` the
neighbours per side, ``depth`` the number of nested neighbour sums), so Bernstein's
inequality ``|f'| <= n max|f|`` bounds how far ``f`` can dip between samples.  Intervals
are refined until that bound certifies ``f >= 0`` or a negative value is found.  Waves
longer than the first grid point (``theta < pi/(8n)``, ``K > 16 n phi``) are sampled
log-uniformly down to ``K = 1e8`` instead.

In the continuum limit (``phi -> 0``) the condition is the sign of an integral transform
of the kernel (:func:`continuum_condition`): the Fourier transform ``W^(k)`` for the
difference and direct forms, ``W^(k)^2 >= 0`` for nested (always stable), and
``int_0^1 (1 - cos(k h q)) (-w'(q)/q) dq`` for Brookshaw (stable for every monotone
kernel).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np
import sympy as sp

from .dispersion import dispersion
from .errors import DomainError, UnknownNameError
from .kernels import kernel as get_kernel
from .schemes import scheme as get_scheme
# the integrators' real-axis stability limits live with the time stepping (derived from
# their amplification polynomials there)
from .simulate import INTEGRATORS

__all__ = [
    "INTEGRATORS", "TOLERANCE", "Margin", "stability_margin", "max_eigen_coefficient",
    "dt_coefficient", "continuum_condition", "continuum_margin", "failing_intervals",
    "Stability", "analyse_stability", "REFERENCE_PHI", "nonnegative_by_structure",
]

#: ``M >= -TOLERANCE`` counts as ``M >= 0``: the float evaluators are accurate to
#: about ``7e-16`` absolute where ``M`` is small (README), and several Nyquist values
#: are exact zeros.
TOLERANCE = 1e-13

#: The resolution at which ``derive-orders --json`` states ``dt_coefficient``.
REFERENCE_PHI = 0.25

_K_LONG = 1e8


class Margin(NamedTuple):
    """Minimum of ``M`` over resolvable ``K``, where it is attained, and whether the
    Bernstein bound certified it (else: the minimum over the refined sample grid)."""
    M_min: np.ndarray | float
    K_at_min: np.ndarray | float
    certified: np.ndarray | bool


def _neighbours(ph):
    """Neighbours per side: ``j`` with ``j phi < 1``."""
    return max(1, int(math.ceil(1.0 / ph - 1e-12)) - 1)


def _depth(d):
    return len(d.scheme.operator.chain)


def _f_of_theta(d, ph):
    def f(theta):
        theta = np.asarray(theta, dtype=float)
        K = 2 * np.pi * ph / theta
        return theta ** 2 * d.multiplier(K, np.full_like(K, ph))
    return f


#: The Bernstein bound certifies ``k dx`` in ``[THETA_CERTIFIED, pi]`` (the short waves,
#: where tensile instability lives); longer waves are sampled densely (the 8n grid and
#: 400 log-spaced waves down to K = 1e8), because ``f = theta^2 M`` vanishes at 0 and a
#: bound on ``f`` says nothing about the sign of ``M`` there.
THETA_CERTIFIED = math.pi / 8


def _bernstein_grid(f, degree):
    n = degree
    grid = np.linspace(math.pi / (8 * n), math.pi, 8 * n + 1)
    vals = f(grid)
    delta = grid[1] - grid[0]
    norm = float(np.max(np.abs(vals))) / (1 - n * delta / 2)     # ||f||_inf bound
    return grid, vals, n * n * norm                                 # bound of |f''|


def _refine(f, grid, vals, curv, lower_of, score, tol, max_rounds=40, max_open=4000, start=0.0):
    """Bisect the intervals whose certified lower bound (``lower_of``) is below the best
    sample minus ``tol``; ``score`` maps ``(theta, f)`` to the quantity minimised.

    Returns ``(best, theta_best, certified)``.  The work is capped: for small ``phi``
    and smooth kernels ``f`` is many orders below ``max|f|`` over the whole short-wave
    band, where the Bernstein bound cannot close; the result is then the minimum over
    a grid refined ``max_rounds`` times (``certified=False``).
    """
    s = score(grid, vals)
    a, b, fa, fb = grid[:-1], grid[1:], vals[:-1], vals[1:]
    cert = b > start          # only these intervals are refined and certified
    a, b, fa, fb = a[cert], b[cert], fa[cert], fb[cert]
    i = int(np.argmin(s))
    best, best_t = float(s[i]), float(grid[i])
    certified, truncated = False, False
    for _ in range(max_rounds):
        # f >= linear interpolant - |f''| (t - a)(b - t)/2 >= interpolant - |f''| w^2/8
        lower = lower_of(a, b, fa, fb, 0.125 * curv * (b - a) ** 2)
        open_ = lower < best - tol
        if not open_.any():
            certified = not truncated
            break
        a, b, fa, fb = a[open_], b[open_], fa[open_], fb[open_]
        if a.size > max_open:      # keep the most promising intervals
            keep = np.argsort(lower[open_])[:max_open]
            a, b, fa, fb = a[keep], b[keep], fa[keep], fb[keep]
            truncated = True
        m = 0.5 * (a + b)
        fm = f(m)
        sm = score(m, fm)
        i = int(np.argmin(sm))
        if sm[i] < best:
            best, best_t = float(sm[i]), float(m[i])
        a, b = np.concatenate([a, m]), np.concatenate([m, b])
        fa, fb = np.concatenate([fa, fm]), np.concatenate([fm, fb])
    return best, best_t, certified


def _certified_min_M(f, degree, tol):
    """``min M = f/theta^2`` on the ``8n`` grid, refined and certified to ``tol`` absolute
    on ``[THETA_CERTIFIED, pi]``.

    Bernstein: ``|f''| <= n^2 ||f||`` and ``||f|| <= S / (1 - n delta / 2)`` for the
    largest sample ``S`` on a grid of spacing ``delta``, so on ``[a, b]``
    ``f >= min(fa, fb) - n^2 ||f|| (b - a)^2 / 8 =: l``; then ``M >= l/b^2`` (``l >= 0``)
    or ``l/a^2`` (``l < 0``).
    """
    grid, vals, curv = _bernstein_grid(f, degree)
    return _refine(f, grid, vals, curv, _lower_M, lambda t, v: v / t ** 2, tol,
                   start=THETA_CERTIFIED)


def _lower_M(a, b, fa, fb, c):
    """``min over [a, b]`` of ``(l(t) - c)/t^2`` with ``l`` the linear interpolant."""
    beta = (fb - fa) / (b - a)
    alpha = fa - beta * a - c                        # l(t) - c = alpha + beta t
    low = np.minimum((alpha + beta * a) / a ** 2, (alpha + beta * b) / b ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = -2 * alpha / beta                        # stationary point of (alpha + beta t)/t^2
        inside = (ts > a) & (ts < b)
        interior = np.where(inside, (alpha + beta * ts) / np.where(inside, ts, 1.0) ** 2, np.inf)
    return np.minimum(low, interior)


def _certified_max_f(f, degree, rtol=1e-9):
    """``max f`` on ``[pi/(8n), pi]`` to ``rtol`` relative (same Bernstein bound)."""
    grid, vals, curv = _bernstein_grid(lambda t: -f(t), degree)
    best, t, _ = _refine(lambda t: -f(t), grid, vals, curv,
                         lambda a, b, fa, fb, c: np.minimum(fa, fb) - c, lambda t, v: v,
                         rtol * curv / degree ** 2, max_rounds=60)
    return -best, t


def nonnegative_by_structure(scheme, kernel="wendland_c2"):
    """True when the derived ``M`` is a perfect square times a nonnegative factor.

    Nested is ``L_0 L_1`` with identical lattice sums (the SPH gradient is
    antisymmetric, so ``L = -G^T G``): ``M = L_0^2 >= 0`` for every ``K``, ``phi`` and
    kernel.  Decided symbolically from the derivation, not assumed per scheme name.

    >>> nonnegative_by_structure("nested"), nonnegative_by_structure("difference")
    (True, False)
    """
    d = dispersion(scheme, kernel)
    lat = d.lattice
    rep, seen = {}, {}
    for sym, ls in zip(lat.symbols, lat.sums):
        key = sp.srepr(ls.integrand)
        seen.setdefault(key, sp.Symbol(f"S{len(seen)}", real=True))
        rep[sym] = seen[key]
    expr = sp.factor(sp.sympify(lat.combination).subs(rep))
    positive = {s: sp.Symbol(s.name, positive=True) for s in expr.free_symbols if s.name in ("K", "phi")}
    return bool(expr.subs(positive).is_nonnegative)


def _margin_one(d, ph):
    f = _f_of_theta(d, ph)
    degree = _depth(d) * _neighbours(ph)
    if _structural(d):
        # sign certified exactly; the minimum is sampled on the Bernstein grid
        grid = np.linspace(math.pi / (8 * degree), math.pi, 8 * degree + 1)
        Mg = f(grid) / grid ** 2
        i = int(np.argmin(Mg))
        M_grid, t_min, certified = float(Mg[i]), float(grid[i]), True
    else:
        M_grid, t_min, certified = _certified_min_M(f, degree, 0.5 * TOLERANCE)
    # long waves: theta in [2 pi phi / 1e8, pi / (8 n)], sampled (M is smooth there)
    t0 = math.pi / (8 * degree)
    t_long = np.geomspace(2 * math.pi * ph / _K_LONG, t0, 400)
    K_long = 2 * math.pi * ph / t_long
    M_long = d.multiplier(K_long, np.full_like(K_long, ph))
    i = int(np.argmin(M_long))
    if M_long[i] < M_grid:
        return float(M_long[i]), float(K_long[i]), certified
    return float(M_grid), float(2 * math.pi * ph / t_min), certified


_STRUCTURAL = {}


def _structural(d):
    key = (d.scheme.content_key,)
    if key not in _STRUCTURAL:
        _STRUCTURAL[key] = nonnegative_by_structure(d.scheme, d.kernel)
    return _STRUCTURAL[key]


def _check_phi(phi):
    arr = np.asarray(phi, dtype=float)
    if np.any(~np.isfinite(arr)) or np.any(arr <= 0) or np.any(arr > 1):
        raise DomainError(f"phi = dx/h must lie in (0, 1], got {phi!r}")
    return arr


def stability_margin(scheme, kernel, phi):
    """``Margin(M_min, K_at_min)``: ``min M(K, phi)`` over resolvable ``K``, vectorised over ``phi``.

    >>> m = stability_margin("nested", "wendland_c2", 0.25)
    >>> m.M_min >= 0          # nested = (SPH gradient)^2 cannot go negative
    True
    >>> float(stability_margin("difference", "wendland_c2_ho4", 0.5).M_min) < 0
    True
    """
    d = dispersion(scheme, kernel)
    arr = _check_phi(phi)
    out_M, out_K, out_c = np.empty(arr.shape), np.empty(arr.shape), np.empty(arr.shape, dtype=bool)
    for idx, ph in np.ndenumerate(arr):
        out_M[idx], out_K[idx], out_c[idx] = _margin_one(d, float(ph))
    if arr.ndim == 0:
        return Margin(float(out_M), float(out_K), bool(out_c))
    return Margin(out_M, out_K, out_c)


def max_eigen_coefficient(scheme, kernel, phi):
    """``max over resolvable K of (k h)^2 M`` (the operator's spectral radius times ``h^2/A^2``)."""
    d = dispersion(scheme, kernel)
    arr = _check_phi(phi)
    out = np.empty(arr.shape)
    for idx, ph in np.ndenumerate(arr):
        ph = float(ph)
        fmax, _ = _certified_max_f(_f_of_theta(d, ph), _depth(d) * _neighbours(ph))
        # long waves contribute theta^2 M -> 0, never the maximum
        out[idx] = fmax / ph ** 2
    return float(out) if arr.ndim == 0 else out


def dt_coefficient(scheme, kernel, phi, method="rk4"):
    """``C`` in ``dt_max = C h^2 / A^2`` for ``method`` (euler, rk2, rk4), vectorised over ``phi``.

    ``h`` is the support radius; in PySPH's ``h`` (half the support for the Wendland
    kernels) multiply ``C`` by 4.  Only meaningful where the scheme is stable
    (``M >= 0``): a negative ``M`` mode grows for every ``dt``.

    >>> c = dt_coefficient("difference", "wendland_c2", 0.25, "euler")
    >>> 0 < c < 1
    True
    """
    if method not in INTEGRATORS:
        raise UnknownNameError("integrator", method, INTEGRATORS)
    return INTEGRATORS[method] / max_eigen_coefficient(scheme, kernel, phi)


# ---- the continuum condition --------------------------------------------------------
_CONTINUUM = {
    "difference": ("Fourier transform", r"\hat W(\kappa) = 2\int_0^1 w(q)\cos(\kappa q)\,dq \ge 0"),
    "direct": ("Fourier transform (plus edge terms in w(1), w'(1))",
               r"\hat W(\kappa) + \text{edge terms} \ge 0"),
    "nested": ("square of the Fourier transform (always >= 0)", r"\hat W(\kappa)^2 \ge 0"),
    "brookshaw": ("cosine transform of -w'(q)/q",
                  r"\frac{4}{\kappa^2}\int_0^1 (1-\cos\kappa q)\,\frac{-w'(q)}{q}\,dq \ge 0"),
}


def continuum_condition(scheme):
    """``(words, latex)``: the integral transform whose sign decides ``phi -> 0`` stability.

    ``kappa = k h = 2 pi / K``.  These are what :attr:`Dispersion.continuum` reduces to
    for each scheme (checked numerically in the tests).
    """
    name = get_scheme(scheme).name
    if name not in _CONTINUUM:
        return ("sign of M_0(K) (no named transform for a user scheme)", r"M_0(K) \ge 0")
    return _CONTINUUM[name]


def continuum_margin(scheme, kernel, kappa_max=400.0, points=40001):
    """``(min M_0, K at min)`` over ``kappa = 2 pi / K`` in ``(0, kappa_max]``.

    ``M_0(K) -> 1`` as ``kappa -> 0`` and decays like a power of ``kappa`` as
    ``kappa -> oo``; the grid spacing ``kappa_max/points = 0.01`` resolves the
    oscillation of the transform, whose period is ``2 pi``.
    """
    d = dispersion(scheme, kernel)
    kappa = np.linspace(kappa_max / points, kappa_max, points)
    K = 2 * np.pi / kappa
    M0 = 1.0 + d.continuum_error(K)
    i = int(np.argmin(M0))
    return float(M0[i]), float(K[i])


# ---- the verdict over phi --------------------------------------------------------------
#: The scanned resolutions: integer ``1/phi`` up to 32 and 60 log-spaced generic values
#: in ``[1e-3, 1]`` (a generic value is never an integer reciprocal).
PHI_SCAN_MIN = 1e-3


def _phi_grid():
    ints = 1.0 / np.arange(1, 33)
    generic = np.geomspace(PHI_SCAN_MIN, 1.0, 61)[:-1] * (1 + 1e-3)
    return np.unique(np.concatenate([ints, generic]))


def failing_intervals(scheme, kernel, phis=None, tol=TOLERANCE, refine=1e-4, report=None):
    """Intervals ``[phi_lo, phi_hi]`` in ``(0, 1]`` where ``min_K M < -tol``.

    ``phi`` is scanned on :func:`_phi_grid` (isolated failing points are kept as
    degenerate intervals) and interval ends are refined by bisection to ``refine``
    relative.  If the continuum condition fails, the interval reaching the smallest
    scanned ``phi`` extends to 0 (reported with lower end 0); if only the lattice fails
    down to the smallest scanned ``phi`` the lower end stays at ``PHI_SCAN_MIN``.
    """
    d = dispersion(scheme, kernel)
    grid = np.sort(np.asarray(_phi_grid() if phis is None else phis, dtype=float))
    margins = [_margin_one(d, float(p)) for p in grid]
    bad = np.array([m[0] < -tol for m in margins])
    if report is not None:
        report["scanned"] = int(grid.size)
        # a failing phi is certified by its negative sample; a passing one by the bound
        report["certified"] = int(sum(1 for m in margins if m[0] < -tol or m[2]))

    def is_bad(p):
        return _margin_one(d, p)[0] < -tol

    def edge(good_p, bad_p):
        for _ in range(60):
            if abs(good_p - bad_p) <= refine * max(good_p, bad_p):
                break
            mid = math.sqrt(good_p * bad_p)
            if is_bad(mid):
                bad_p = mid
            else:
                good_p = mid
        return bad_p

    intervals = []
    i = 0
    while i < grid.size:
        if not bad[i]:
            i += 1
            continue
        j = i
        while j + 1 < grid.size and bad[j + 1]:
            j += 1
        lo = edge(grid[i - 1], grid[i]) if i > 0 else grid[i]
        hi = edge(grid[j + 1], grid[j]) if j + 1 < grid.size else grid[j]
        intervals.append([float(lo), float(hi)])
        i = j + 1
    cont, _ = continuum_margin(scheme, kernel)
    if cont < -tol and intervals and intervals[0][0] == grid[0]:
        intervals[0][0] = 0.0
    elif cont < -tol:
        intervals.insert(0, [0.0, float(grid[0])])
    return intervals


@dataclass(frozen=True)
class Stability:
    """The stability verdict of one (scheme, kernel) as plain data."""
    scheme: str
    kernel: str
    stable: bool                    # M >= 0 at every resolvable K for every phi in (0, 1]
    failing_phi_intervals: list     # [[phi_lo, phi_hi], ...]
    continuum_stable: bool
    continuum_min_M0: float
    continuum_transform: str
    phi_scan_min: float             # smallest phi scanned (below it only the continuum is known)
    phi_scanned: int                # number of phi values scanned
    phi_certified: int              # of which the Bernstein bound certified the sign
    dt_coefficient_phi: float       # the reference phi of dt_coefficient
    dt_coefficient: dict            # {method: C}, dt_max = C h^2 / A^2 (h = support radius)
    margin_at_reference_phi: float

    def as_record(self):
        return asdict(self)


def analyse_stability(scheme, kernel, reference_phi=REFERENCE_PHI):
    """:class:`Stability` of one (scheme, kernel), cached on disk by content."""
    from . import cache
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    return cache.cached("stability", (sch.name, sch.content_key, kern.name, kern.content_key, reference_phi),
                        lambda: _analyse(sch, kern, reference_phi))


def _analyse(sch, kern, reference_phi):
    scan = {}
    intervals = failing_intervals(sch, kern, report=scan)
    cont, _ = continuum_margin(sch, kern)
    rho = max_eigen_coefficient(sch, kern, reference_phi)
    return Stability(sch.name, kern.name, not intervals, intervals, cont >= -TOLERANCE, cont,
                     continuum_condition(sch)[0], PHI_SCAN_MIN, scan["scanned"], scan["certified"],
                     reference_phi,
                     {m: beta / rho for m, beta in INTEGRATORS.items()},
                     stability_margin(sch, kern, reference_phi).M_min)
