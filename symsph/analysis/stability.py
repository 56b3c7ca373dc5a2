r"""Short-wave (tensile) stability and the explicit time step of the SPH Laplacians.

The semi-discrete diffusion problem ``du_a/dt = A^2 L_a(u)`` on a uniform lattice
has the Fourier modes as eigenvectors with eigenvalues ``-A^2 k^2 M(K, phi)``.  So

* a necessary condition for stability is ``M(K, phi) >= 0`` at every resolvable wave,
  ``K >= 2 phi`` (``theta = k dx`` in ``(0, pi]``): otherwise that mode grows for any
  time step -- the tensile / short-wave instability;
* an explicit integrator with real-axis stability limit ``beta`` (forward Euler and RK2:
  2, RK4: 2.7853) is stable iff ``A^2 k^2 M dt <= beta`` for all resolvable ``k``, i.e.
  ``dt_max = C A^-2 h^2`` with ``C = beta phi^2 / max_theta (theta^2 M)``.

At fixed ``phi``, ``f(theta) = theta^2 M`` is a cosine polynomial of known degree with
coefficients taken from the kernel values on the lattice
(:class:`~symsph.numeric.trigpoly.LatticePolynomial`).  Its values and derivatives on a
grid of ``4 x degree`` points come from FFTs, and Taylor models with coefficient-norm
remainders bound ``f`` between grid points rigorously (up to rounding, which is bounded
too); the origin and the Nyquist wave, where ``f`` can have double zeros, are covered by
series with bounded tails.  Each ``phi`` is therefore *certified* stable (``M >= -TOLERANCE``
everywhere, including the ``K -> oo`` limit), *certified* unstable (a value below it
beyond rounding), or undecided, which the results count.

The verdict over ``phi`` scans every integer ``1/phi = N <= N_SCAN`` and a sample of
non-integer ``phi`` (three per unit interval of ``1/phi`` below 32, log-spaced above),
and brackets the ends of each failing ``phi`` interval between a certified-failing and a
certified-passing spacing.  In the continuum limit (``phi -> 0``) the condition is the
sign of an integral transform of the kernel (:func:`continuum_condition`): the Fourier
transform for the difference and direct forms, its square for nested (always stable), and
``int_0^1 (1 - cos(k h q)) (-w'(q)/q) dq`` for Brookshaw (stable for every monotone kernel).

>>> m = stability_margin("nested", "wendland_c2", 0.25)
>>> m.M_min >= -TOLERANCE and m.certified
True
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np
import sympy as sp

from ..core.values import concise_repr, deprecated
from ..core import cache, validate
from ..core.errors import DomainError
from ..core.geometry import lattice_of
from ..core.integrators import REAL_AXIS_LIMIT, method as check_method
from ..definitions.kernels import kernel as get_kernel
from ..definitions.schemes import scheme as get_scheme
from ..numeric.trigpoly import LatticePolynomial, exact_sign
from .dispersion import dispersion

__all__ = [
    "TOLERANCE",
    "REFERENCE_PHI",
    "N_SCAN",
    "Margin",
    "PhiVerdict",
    "stability_margin",
    "verdict_at",
    "max_eigen_coefficient",
    "fastest_wave",
    "dt_coefficient",
    "continuum_condition",
    "continuum_margin",
    "nonnegative_by_structure",
    "Stability",
    "analyse_stability",
    "stability_lookup",
    "describe_pattern",
    "STABILITY_DEPEND",
]

#: ``M >= -TOLERANCE`` counts as ``M >= 0``: a mode with ``M = -1e-13`` grows by
#: ``exp(1e-13 (k h)^2 A^2 t / h^2)``, nothing on any simulated time scale.
TOLERANCE = 1e-13

#: The resolution at which ``derive-orders --json`` states ``dt_coefficient``.
REFERENCE_PHI = 0.25

#: Every integer ``1/phi`` up to this is scanned individually.
N_SCAN = 1000

#: Smallest non-integer ``phi`` sampled (below it only the continuum limit is known).
PHI_SCAN_MIN = 1.0 / N_SCAN

#: The ends of a failing interval are bracketed to this relative width: the reported end
#: fails (certified) and a spacing within EDGE_RTOL of it beyond the interval passes.
EDGE_RTOL = 1e-3

STABILITY_DEPEND = (
    "symsph.analysis.stability",
    "symsph.numeric.trigpoly",
    "symsph.derivation.asymptotics",
    "symsph.derivation.lattice",
    "symsph.definitions.kernels",
    "symsph.definitions.schemes",
    "symsph.definitions._integrals",
    "symsph.core.geometry",
    "symsph.core.integrators",
    "symsph.numeric.evaluator",
    "symsph.numeric.native",
    "numeric/_kernels.c",
)


class Margin(NamedTuple):
    """Minimum of ``M`` over resolvable ``K`` (including ``K -> oo``), where it is attained
    (``inf``: the long-wave limit), and whether its sign is certified."""

    M_min: np.ndarray | float
    K_at_min: np.ndarray | float
    certified: np.ndarray | bool


class PhiVerdict(NamedTuple):
    """Everything the scan records at one spacing."""

    phi: float
    M_min: float
    K_at_min: float
    sign: int  # +1 certified stable, -1 certified unstable, 0 undecided
    M_long: float  # K -> oo limit of M
    M_nyquist: float  # M at the shortest wave, k dx = pi


@functools.lru_cache(maxsize=None)
def _lattice_polynomial(scheme_obj, kernel_obj):
    return LatticePolynomial(dispersion(scheme_obj, kernel_obj).concrete)


@functools.lru_cache(maxsize=None)
def _structural(scheme_obj):
    return nonnegative_by_structure(scheme_obj)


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


def verdict_at(scheme, kernel, phi, refine=8, edge="exclude"):
    """:class:`PhiVerdict` of one (scheme, kernel) at one spacing ``phi`` (``edge``: see
    :data:`symsph.core.validate.EDGES`)."""
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    ph = float(validate.spacing(phi))
    return _verdict(sch, kern, ph, refine, validate.edge(edge))


def _verdict(sch, kern, ph, refine=1, edge="exclude"):
    lp = _lattice_polynomial(sch, kern)
    if _structural(sch):
        # M = L_0^2 >= 0 by structure: only the Nyquist value and the long-wave limit are needed
        f_pi, M_long = lp.endpoint_values(ph, edge)
        M_nyq = f_pi / math.pi**2
        return PhiVerdict(ph, min(max(M_nyq, 0.0), M_long), 2 * ph, 1, M_long, M_nyq)
    f = lp.cosine(ph, edge)
    zero_origin, origin_sign = lp.zero_at_origin, None
    # (the exact path is for polynomial kernels, which vanish at the edge: edge makes no difference)
    if not zero_origin and lp.exact_capable:
        sign0 = exact_sign(lp.exact_value(ph, "zero"))  # f(0): a lattice moment, often exactly 0
        if sign0 == 0:
            f, zero_origin = f.with_zero_at_origin(), True
        else:
            origin_sign = sign0
    res = f.minimum_of_ratio(
        zero_origin, TOLERANCE, 2 * math.pi * ph / validate.K_MAX, refine=refine, origin_sign=origin_sign
    )
    K_at = math.inf if res.theta == 0 else 2 * math.pi * ph / res.theta
    return PhiVerdict(ph, res.M_min, K_at, res.sign, res.M_long, res.M_nyquist)


def stability_margin(scheme, kernel, phi, edge="exclude"):
    """``Margin(M_min, K_at_min, certified)``: ``min M(K, phi)`` over resolvable ``K``,
    vectorised over ``phi``.  ``K_at_min = inf`` means the infimum is the long-wave
    limit ``K -> oo``.  ``edge``: whether a neighbour exactly at ``q = 1`` interacts
    (:data:`symsph.core.validate.EDGES`).

    >>> float(stability_margin("difference", "wendland_c2_ho4", 0.5).M_min) < 0
    True
    """
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    arr = validate.spacing(phi)
    edge = validate.edge(edge)
    out_M, out_K, out_c = np.empty(arr.shape), np.empty(arr.shape), np.empty(arr.shape, dtype=bool)
    for idx, ph in np.ndenumerate(arr):
        v = _verdict(sch, kern, float(ph), refine=8, edge=edge)
        out_M[idx], out_K[idx], out_c[idx] = v.M_min, v.K_at_min, v.sign != 0
    if arr.ndim == 0:
        return Margin(float(out_M), float(out_K), bool(out_c))
    return Margin(out_M, out_K, out_c)


def max_eigen_coefficient(scheme, kernel, phi, edge="exclude"):
    """``max over resolvable K of (k h)^2 M`` (the operator's spectral radius times ``h^2/A^2``)."""
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    arr = validate.spacing(phi)
    edge = validate.edge(edge)
    lp = _lattice_polynomial(sch, kern)
    out = np.empty(arr.shape)
    for idx, ph in np.ndenumerate(arr):
        fmax, _, _ = lp.cosine(float(ph), edge).maximum()
        out[idx] = max(fmax, 0.0) / float(ph) ** 2
    return float(out) if arr.ndim == 0 else out


def fastest_wave(scheme, kernel, phi, edge="exclude"):
    """``(rho, K)``: the largest ``(k h)^2 M`` over resolvable waves at one spacing and the
    wave that has it (the operator's fastest mode; ``K = 2 phi`` is the Nyquist wave).

    >>> rho, K_at = fastest_wave("difference", "wendland_c2", 0.25)
    >>> bool(rho > 0 and K_at >= 0.5)
    True
    """
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    ph = float(validate.spacing(phi))
    fmax, theta, _ = _lattice_polynomial(sch, kern).cosine(ph, validate.edge(edge)).maximum()
    return max(fmax, 0.0) / ph**2, (math.inf if theta == 0 else 2 * math.pi * ph / theta)


def dt_coefficient(scheme, kernel, phi, method="rk4", allow_unstable=False, edge="exclude"):
    """``C`` in ``dt_max = C h^2 / A^2`` for ``method`` (euler, rk2, rk4), vectorised over ``phi``.

    ``h`` is the support radius.  In a code's own smoothing length ``h_code = h / s``
    (``s`` = 2 for PySPH's cubic spline and Wendland kernels, 3 for its quintic spline and
    Gaussians) the coefficient is ``C s^2``.  Where the operator is unstable (``M < 0`` at
    some resolvable wave) every ``dt`` lets that mode grow: the coefficient is withheld
    (``DomainError``) unless ``allow_unstable``; an operator that vanishes (``phi = 1``:
    no neighbour inside the support) has ``C = inf``.

    >>> c = dt_coefficient("difference", "wendland_c2", 0.25, "euler")
    >>> 0 < c < 1
    True
    """
    check_method(method)
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    arr = validate.spacing(phi)
    edge = validate.edge(edge)
    if not allow_unstable:
        for ph in np.atleast_1d(arr).ravel():
            v = _verdict(sch, kern, float(ph), edge=edge)
            if v.sign < 0:
                raise DomainError(
                    f"{sch.name} x {kern.name} is unstable at phi = {ph:g} (M = {v.M_min:.3g} at "
                    f"K = {v.K_at_min:.4g}): no time step is stable; pass allow_unstable=True "
                    "for the spectral-radius coefficient anyway"
                )
    rho = np.asarray(max_eigen_coefficient(sch, kern, arr, edge), dtype=float)
    with np.errstate(divide="ignore"):
        C = np.where(rho > 0, REAL_AXIS_LIMIT[method] / np.where(rho > 0, rho, 1.0), np.inf)
    return float(C) if C.ndim == 0 else C


# ---- the continuum condition --------------------------------------------------------
_CONTINUUM = {
    "difference": ("Fourier transform", r"\hat W(\kappa) = 2\int_0^1 w(q)\cos(\kappa q)\,dq \ge 0"),
    "direct": ("Fourier transform (plus edge terms in w(1), w'(1))", r"\hat W(\kappa) + \text{edge terms} \ge 0"),
    "nested": ("square of the Fourier transform (always >= 0)", r"\hat W(\kappa)^2 \ge 0"),
    "brookshaw": (
        "cosine transform of -w'(q)/q",
        r"\frac{4}{\kappa^2}\int_0^1 (1-\cos\kappa q)\,\frac{-w'(q)}{q}\,dq \ge 0",
    ),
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
def _generic_grid():
    """Non-integer spacings: 3 per unit interval of ``1/phi`` below 32, log-spaced above."""
    low = [1.0 / (n + f) for n in range(1, 32) for f in (0.25, 0.5, 0.75)]
    high = 1.0 / np.geomspace(32.5, N_SCAN - 0.5, 120)
    phis = np.concatenate([low, high])
    keep = [p for p in phis if not lattice_of(p).on_integer]
    return np.array(sorted(keep))


def describe_pattern(unstable, n_max, moduli=(1, 2, 3, 4, 5, 6, 8, 10, 12)):
    """The set of unstable ``N = 1/phi <= n_max`` in words: residue classes modulo some ``m``
    from some ``N0`` on (the smallest such ``N0``, then the smallest ``m``), and the
    exceptions below ``N0``.

    >>> describe_pattern([2, 6, 10] + list(range(20, 101, 2)), 100)
    'every N = 0 (mod 2) from N = 20 to 100; below that N = 2, 6, 10'
    >>> describe_pattern(range(6, 101), 100)
    'every N from N = 6 to 100'
    >>> describe_pattern([], 100)
    'none'
    """
    bad = sorted(set(int(n) for n in unstable))
    if not bad:
        return "none"
    bad_set = set(bad)
    best = None
    for m in moduli:
        for start in range(1, n_max - 3 * m + 1):
            tail_bad = [n for n in bad if n >= start]
            if not tail_bad:
                break
            res = sorted({n % m for n in tail_bad})
            if all((n % m in res) == (n in bad_set) for n in range(start, n_max + 1)):
                if best is None or (start, m) < (best[1], best[0]):
                    best = (m, start, res)
                break
    if best is None or best[1] > n_max // 2:
        shown = ", ".join(map(str, bad[:16]))
        return f"N = {shown}" + (f" and {len(bad) - 16} more" if len(bad) > 16 else "")
    m, start, res = best
    start = min(n for n in bad if n >= start)  # the first failing N of the pattern
    cls = "every N" if m == 1 else "every N = " + ", ".join(map(str, res)) + f" (mod {m})"
    text = f"{cls} from N = {start} to {n_max}"
    below = [n for n in bad if n < start]
    if below:
        text += (
            "; below that N = "
            + ", ".join(map(str, below[:16]))
            + (f" and {len(below) - 16} more" if len(below) > 16 else "")
        )
    return text


@dataclass(frozen=True)
class Stability:
    """The stability verdict of one (scheme, kernel) as plain data."""

    __repr__ = concise_repr
    scheme: str
    kernel: str
    stable: bool  # M >= -TOLERANCE at every resolvable K for every scanned phi
    failing_phi_intervals: list  # [[phi_lo, phi_hi], ...]: ends bracketed to EDGE_RTOL relative;
    # an unstable integer 1/phi whose failure does not reach
    # EDGE_RTOL away is a degenerate interval [1/N, 1/N]
    continuum_stable: bool
    continuum_min_M0: float
    continuum_transform: str
    N_scanned: int  # every integer 1/phi up to this
    unstable_N: list  # the integer 1/phi that fail (certified)
    undecided_N: list  # rounding leaves these undecided
    unstable_pattern: str  # the pattern of unstable_N in words
    M_min_by_N: list  # min_K M for N = 1 .. N_scanned
    M_nyquist_by_N: list  # M at k dx = pi for N = 1 .. N_scanned (damping of the shortest wave)
    phi_scan_min: float  # smallest phi scanned (below it only the continuum is known)
    phi_scanned: int  # spacings scanned in all (integer and not)
    phi_certified: int  # of which the sign was certified
    dt_coefficient_phi: float  # the reference phi of dt_coefficient
    dt_coefficient: dict | None  # {method: C}, dt_max = C h^2 / A^2; None where unstable there
    margin_at_reference_phi: float
    nyquist_M_at_reference_phi: float

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("Stability.as_record()", "Stability.to_dict()")
        return self.to_dict()

    def to_dict(self):
        """Plain JSON data: every field, named."""
        rec = asdict(self)
        if rec["dt_coefficient"] is not None:
            rec["dt_coefficient"] = {k: (None if math.isinf(v) else v) for k, v in rec["dt_coefficient"].items()}
        return rec


def _parts(sch, kern, reference_phi, edge="exclude"):
    parts = (sch.name, sch.content_key, kern.name, kern.content_key, reference_phi, N_SCAN)
    return parts if edge == "exclude" else parts + (edge,)


def stability_lookup(scheme, kernel, reference_phi=REFERENCE_PHI):
    """``(found, Stability)`` from the cache only (nothing is computed)."""
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    found, value = cache.lookup("stability", _parts(sch, kern, float(reference_phi)), STABILITY_DEPEND)
    if found:
        cache.note(f"stability:{sch.name}/{kern.name}", False)
    return found, value


def analyse_stability(scheme, kernel, reference_phi=REFERENCE_PHI, progress=None, edge="exclude"):
    """:class:`Stability` of one (scheme, kernel), cached on disk by content (``edge``:
    :data:`symsph.core.validate.EDGES`; it matters on the integer lattices only)."""
    sch, kern = get_scheme(scheme), get_kernel(kernel)
    reference_phi = float(validate.spacing(reference_phi))
    edge = validate.edge(edge)
    return cache.cached(
        "stability",
        _parts(sch, kern, reference_phi, edge),
        lambda: _analyse(sch, kern, reference_phi, progress, edge),
        depends=STABILITY_DEPEND,
        label=f"stability:{sch.name}/{kern.name}",
    )


def _analyse(sch, kern, reference_phi, progress=None, edge="exclude"):
    verdicts = {}
    for N in range(1, N_SCAN + 1):
        verdicts[1.0 / N] = _verdict(sch, kern, 1.0 / N, edge=edge)
        if progress and N % 200 == 0:
            progress(f"{sch.name} x {kern.name}: stability scanned to 1/phi = {N}")
    for ph in _generic_grid():
        verdicts[float(ph)] = _verdict(sch, kern, float(ph), edge=edge)
    phis = np.array(sorted(verdicts))
    signs = np.array([verdicts[p].sign for p in phis])
    bad = signs < 0

    def is_bad(p):
        if p not in verdicts:
            verdicts[p] = _verdict(sch, kern, p, edge=edge)
        return verdicts[p].sign < 0

    def failing_end(bad_p, limit):
        """The failing end next to ``bad_p`` towards the passing sample ``limit``: step out by
        factors 1e-3, 2e-3, 4e-3, ... until a spacing passes, then bisect to EDGE_RTOL."""
        good_p, step = limit, EDGE_RTOL
        direction = 1.0 if limit > bad_p else -1.0
        while True:
            trial = bad_p * (1 + direction * step)
            if (trial - limit) * direction >= 0:
                break
            if is_bad(trial):
                bad_p, step = trial, 2 * step
            else:
                good_p = trial
                break
        for _ in range(60):
            if abs(good_p - bad_p) <= EDGE_RTOL * max(good_p, bad_p):
                break
            mid = math.sqrt(good_p * bad_p)
            if is_bad(mid):
                bad_p = mid
            else:
                good_p = mid
        return bad_p

    intervals = []
    i = 0
    while i < phis.size:
        if not bad[i]:
            i += 1
            continue
        j = i
        while j + 1 < phis.size and bad[j + 1]:
            j += 1
        lo = failing_end(phis[i], phis[i - 1]) if i > 0 else phis[i]
        hi = failing_end(phis[j], phis[j + 1]) if j + 1 < phis.size else phis[j]
        intervals.append([float(lo), float(hi)])
        i = j + 1
    cont, _ = continuum_margin(sch, kern)
    if cont < -TOLERANCE and intervals and intervals[0][0] == phis[0]:
        intervals[0][0] = 0.0
    elif cont < -TOLERANCE:
        intervals.insert(0, [0.0, float(phis[0])])
    by_N = [verdicts[1.0 / N] for N in range(1, N_SCAN + 1)]
    unstable_N = [N for N, v in enumerate(by_N, 1) if v.sign < 0]
    undecided_N = [N for N, v in enumerate(by_N, 1) if v.sign == 0]
    ref = _verdict(sch, kern, reference_phi, refine=8, edge=edge)
    if ref.sign < 0:
        dt = None
    else:
        rho = max_eigen_coefficient(sch, kern, reference_phi, edge)
        dt = {m: (REAL_AXIS_LIMIT[m] / rho if rho > 0 else math.inf) for m in REAL_AXIS_LIMIT}
    return Stability(
        sch.name,
        kern.name,
        not intervals,
        intervals,
        cont >= -TOLERANCE,
        cont,
        continuum_condition(sch)[0],
        N_SCAN,
        unstable_N,
        undecided_N,
        describe_pattern(unstable_N, N_SCAN),
        [v.M_min for v in by_N],
        [v.M_nyquist for v in by_N],
        PHI_SCAN_MIN,
        int(phis.size),
        int(np.count_nonzero(signs != 0)),
        reference_phi,
        dt,
        ref.M_min,
        ref.M_nyquist,
    )
