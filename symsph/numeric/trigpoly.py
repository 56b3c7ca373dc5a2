r"""The multiplier at fixed ``phi`` as a trigonometric polynomial in ``theta = k dx``.

On a lattice with spacing ``phi`` every lattice sum is
``L_i = sum_t A_t K^{s_t} phi sum_j r_t(j phi) T_t(nu_t j theta)`` with
``K = 2 pi phi / theta``, so ``Lambda_i = theta^{s_i} L_i`` is a trigonometric
polynomial with known coefficients (the kernel values ``r_t(j phi)``), and

.. math::  f(\theta) = \theta^2 M(\theta) = \tilde E(\phi, \Lambda_0, \Lambda_1, \dots)

is one too, of degree ``n = (total degree of E) x nu x N``: ``f = sum_m a_m cos(m theta)``.
Its values and derivatives on a uniform ``theta`` grid come from FFTs, and its
coefficients bound every derivative (``|f^(p)| <= sum_m m^p |a_m|``), which is what
the stability analysis (:mod:`symsph.analysis.stability`) uses to certify signs.

:class:`LatticePolynomial` builds ``E~`` symbolically once per (scheme, kernel) and the
coefficients ``a_m`` per ``phi`` (float64, or exactly for integer ``1/phi`` with
polynomial kernels).
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction
from typing import NamedTuple

import numpy as np
import sympy as sp

from ..core import bernoulli
from ..core.errors import SchemeError
from ..core.geometry import exact_phi, lattice_of, snap_to_points
from ..core.symbols import K, phi, q

__all__ = ["LatticePolynomial", "CosinePolynomial", "RatioMinimum", "P_MAX", "exact_sign"]

_theta = sp.Symbol("theta", positive=True)


_EPS = float(np.finfo(float).eps)
#: Taylor models stop at this derivative order (the remainder is then below rounding)
P_MAX = 16
#: degree of the local Taylor polynomials of the refinement (remainder (pi/4)^20/20! ~ 3e-21 of norm(0))
LOCAL_ORDER = 19
_q = np.arange(LOCAL_ORDER + 1)
#: Taylor shift ``p(s + t) = sum_p t^p sum_q binom(q, p) c_q s^(q-p)``: binom(q, p) (0 for q < p)
_BINOMIAL = np.array([[math.comb(int(b), int(a)) for b in _q] for a in _q], dtype=float)  # [p, q]
_SHIFT_EXPONENT = np.maximum(_q[None, :] - _q[:, None], 0)  # [p, q]
del _q
#: grid points per degree (at least): the Taylor models cover radius pi/(2 G) <= pi/(2 GRID_FACTOR n)
GRID_FACTOR = 2


class RatioMinimum(NamedTuple):
    """``min M = f/theta^2`` over ``theta`` in ``(0, pi]`` (with its ``theta -> 0`` limit).

    ``theta`` is where the minimum is attained (0: the long-wave limit); ``sign`` is
    +1 when ``M >= -tol`` everywhere is certified, -1 when a value below ``-tol`` beyond
    rounding was found, 0 when rounding leaves it undecided.  ``error`` bounds the
    rounding of ``M_min``.
    """

    M_min: float
    theta: float
    sign: int
    error: float
    M_long: float  # the theta -> 0 limit (K -> oo); -inf / +inf for a 1/theta^2 term
    M_nyquist: float  # M at theta = pi


_TABLE_ORDER = 21


class CosinePolynomial:
    """``f(theta) = sum_{m=0}^{n} a_m cos(m theta)`` with float coefficients ``a``."""

    def __init__(self, a):
        self.a = np.asarray(a, dtype=float)
        self.n = self.a.size - 1
        self.m = np.arange(self.a.size, dtype=float)
        # sum m^p |a_m|, sum m^p a_m, sum (-1)^m m^p a_m for p < _TABLE_ORDER (one pass per p)
        absa, alt = np.abs(self.a), np.where(np.arange(self.n + 1) % 2, -1.0, 1.0) * self.a
        norms, moments, alternating = np.empty(_TABLE_ORDER), np.empty(_TABLE_ORDER), np.empty(_TABLE_ORDER)
        power = np.ones(self.n + 1)
        for p in range(_TABLE_ORDER):
            norms[p], moments[p], alternating[p] = power @ absa, power @ self.a, power @ alt
            power = power * self.m
        self._norms, self._moments, self._alternating = norms, moments, alternating
        self._rounding = {}

    def norm(self, p=0):
        """``sum_m m^p |a_m|``: a bound of ``|f^(p)|`` everywhere."""
        return float(self._norms[p]) if p < self._norms.size else float(np.sum(self.m**p * np.abs(self.a)))

    def rounding(self, p=0, size=None):
        """A bound of the rounding error of ``f^(p)`` computed by summation or FFT."""
        key = (p, size)
        value = self._rounding.get(key)
        if value is None:
            size = size or 2 * max(self.n, 1)
            value = self._rounding[key] = 8 * _EPS * (math.log2(size) + 4) * self.norm(p)
        return value

    def __call__(self, theta):
        theta = np.asarray(theta, dtype=float)
        return np.cos(np.multiply.outer(theta, self.m)) @ self.a

    def derivative(self, theta, p):
        """``f^(p)(theta)`` by direct summation (vectorised over ``theta``)."""
        theta = np.asarray(theta, dtype=float)
        phase = np.multiply.outer(theta, self.m) + p * np.pi / 2
        return np.cos(phase) @ (self.m**p * self.a)

    def grid_size(self):
        """``G``: the smallest power of two with ``G >= 4 n`` (so ``n r <= pi/8``)."""
        return max(8, 1 << int(math.ceil(math.log2(GRID_FACTOR * max(self.n, 1)))))

    def grid_derivative(self, G, p):
        """``f^(p)(theta_k)``, ``theta_k = k pi / G`` for ``k = 0..G`` (one real FFT)."""
        c = np.zeros(G + 1, dtype=complex)
        c[: self.a.size] = self.a * (1j * self.m) ** p * G
        c[0] *= 2
        return np.fft.irfft(c, n=2 * G)[: G + 1]

    def series_at_zero(self, p_max):
        """``[f^(2p)(0) for p <= p_max]`` (moments ``(-1)^p sum m^{2p} a_m``)."""
        return [float((-1) ** p * self._moments[2 * p]) for p in range(p_max + 1)]

    def series_at_nyquist(self, p_max):
        """``[f^(2p)(pi) for p <= p_max]`` (``(-1)^p sum (-1)^m m^{2p} a_m``)."""
        return [float((-1) ** p * self._alternating[2 * p]) for p in range(p_max + 1)]

    # -- certified extrema ------------------------------------------------------------------
    @staticmethod
    def _quadratic_extreme(f, d1, d2, r, upper):
        """``min`` (or ``max`` with ``upper``) of ``f + d1 t + d2 t^2/2`` over ``|t| <= r``."""
        sgn = -1.0 if upper else 1.0
        f, d1, d2 = sgn * f, sgn * d1, sgn * d2
        ends = np.minimum(f - np.abs(d1) * r + 0.5 * d2 * r * r, f + np.abs(d1) * r + 0.5 * d2 * r * r)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -d1 / d2
            inside = (d2 > 0) & (np.abs(t) <= r)
            vertex = np.where(inside, f - 0.5 * d1 * d1 / np.where(inside, d2, 1.0), np.inf)
        return sgn * np.minimum(ends, vertex)

    def _taylor_model(self, values, d1, d2, higher, r, upper=False):
        """Bounds of ``f`` over ``|t| <= r`` around points with ``f, f', f''`` given: the
        quadratic's exact extreme, minus (plus) ``higher``: the bound of the cubic and higher
        terms including rounding (``sum_{p>=3} (|f^(p)| + e_p) r^p/p! + remainder``)."""
        e = self.rounding(0) + self.rounding(1) * r + self.rounding(2) * r * r / 2
        q = self._quadratic_extreme(values, d1, d2, r, upper)
        return q + (higher + e) if upper else q - (higher + e)

    def _taylor_bounds(self, G, values, need, target, upper=False, radius=None):
        """Rigorous per-point bounds of ``f`` on ``[theta_k - r, theta_k + r]`` (``r = pi/2G``):

        the exact extreme of the quadratic Taylor polynomial, minus (plus)
        ``sum_{3<=p<P} (|f^(p)_k| + e_p) r^p/p! + D_P r^P/P!`` with ``D_P = sum m^P |a_m|``
        and ``e_p`` the rounding of ``f^(p)``.  Derivatives are added only for the points of
        ``need`` that still miss ``target``, while the remainder exceeds the rounding.
        Points outside ``need`` get ``-inf`` (``+inf`` with ``upper``).  ``radius`` overrides
        the half grid spacing as the radius of each model."""
        r = math.pi / (2 * G) if radius is None else radius
        e0 = self.rounding(0, 2 * G)
        idx = np.flatnonzero(need)
        out = np.full(values.shape, np.inf if upper else -np.inf)
        v = values[idx]
        d1 = self.grid_derivative(G, 1)[idx]
        d2 = self.grid_derivative(G, 2)[idx]
        tg = target[idx]
        acc = np.zeros_like(v)
        fact = 2.0
        for P in range(3, P_MAX + 1):
            fact *= P
            remainder = self.norm(P) * r**P / fact
            bound = self._taylor_model(v, d1, d2, acc + remainder, r, upper)
            miss = (bound > tg) if upper else (bound < tg)
            done = ~miss
            out[idx[done]] = bound[done]
            if not miss.any() or remainder <= e0:
                out[idx[miss]] = bound[miss]
                break
            idx, v, d1, d2, tg, acc = idx[miss], v[miss], d1[miss], d2[miss], tg[miss], acc[miss]
            if idx.size * 4 < math.log2(2 * G) * 8:
                # few points left: their derivatives by direct summation beat a full FFT
                dp = self.derivative(idx * (math.pi / G), P)
            else:
                dp = self.grid_derivative(G, P)[idx]
            acc = acc + (np.abs(dp) + self.rounding(P, 2 * G)) * r**P / fact
        else:
            out[idx] = bound
        return out

    def _local_min_ratio(self, t0, lo, hi, iterations=12):
        """Newton on ``M'(theta) = 0`` for ``M = f/theta^2`` from ``t0``, kept in ``[lo, hi]``;
        returns the best ``(theta, M)`` seen (``M'' <= 0`` steps fall back to bisection)."""
        t = t0
        best = (t0, float(self(np.array([t0]))[0]) / t0**2)
        for _ in range(iterations):
            phase = t * self.m
            c, s_ = np.cos(phase), np.sin(phase)
            f = float(c @ self.a)
            f1 = float(-(s_ @ (self.m * self.a)))
            f2 = float(-(c @ (self.m**2 * self.a)))
            M = f / t**2
            if M < best[1]:
                best = (t, M)
            g1 = f1 / t**2 - 2 * f / t**3  # M'
            g2 = f2 / t**2 - 4 * f1 / t**3 + 6 * f / t**4
            step = -g1 / g2 if g2 > 0 else (-(t - lo) / 2 if g1 > 0 else (hi - t) / 2)
            t_new = min(max(t + step, lo), hi)
            if abs(t_new - t) <= 1e-15 * t:
                break
            t = t_new
        return best

    def with_zero_at_origin(self):
        """The same polynomial with ``a_0`` set so that ``f(0) = 0`` exactly (when the exact
        value at the origin is known to be 0 and only rounding says otherwise)."""
        a = self.a.copy()
        a[0] = -np.sum(a[1:])
        return CosinePolynomial(a)

    def minimum_of_ratio(self, zero_at_origin, tol, theta_floor=0.0, refine=1, origin_sign=None):
        """:class:`RatioMinimum` of ``M = f / theta^2`` on ``(0, pi]``.

        ``zero_at_origin``: ``f(0) = 0`` by structure, so ``M`` has the finite long-wave
        limit ``f''(0)/2``; otherwise ``f(0) != 0`` gives ``M ~ f(0)/theta^2``, evaluated
        down to ``theta_floor > 0`` (the longest wave of interest).  ``origin_sign`` is the
        exact sign of ``f(0)`` when the caller knows it (integer lattices, polynomial kernels).
        """
        G = self.grid_size()
        theta = np.arange(G + 1) * (math.pi / G)
        f0 = self.grid_derivative(G, 0)
        err0 = self.rounding(0, 2 * G)
        M = np.full(G + 1, np.inf)
        M[1:] = f0[1:] / theta[1:] ** 2
        # long waves
        if zero_at_origin:
            M_long = -float(self._moments[2]) / 2  # f = f''(0) theta^2 / 2 + ...
            long_err = self.rounding(2, 2 * G) / 2
        else:
            mu0 = float(self._moments[0])
            if origin_sign is not None:
                M_long = math.inf if origin_sign > 0 else -math.inf
            elif mu0 > err0:
                M_long = math.inf
            elif mu0 < -err0:
                M_long = -math.inf
            else:
                M_long = math.nan  # f(0) within rounding of 0: undecided
            long_err = err0
        k = int(np.argmin(M[1:])) + 1
        best_theta, best_M = float(theta[k]), float(M[k])
        # refine the lowest local minima of the samples (the global one may sit between
        # samples of another basin)
        inner = M[1:-1]
        is_min = np.r_[M[1] <= M[2], (inner[1:] <= inner[:-1]) & (inner[1:] <= M[3:]), M[G] <= M[G - 1]]
        candidates = np.flatnonzero(is_min) + 1
        candidates = candidates[np.argsort(M[candidates])[:refine]]
        for k in candidates:
            lo = float(theta[k - 1]) if k > 1 else float(theta[1]) / 2
            hi = float(theta[min(k + 1, G)])
            t_ref, M_ref = self._local_min_ratio(float(theta[k]), lo, hi)
            if M_ref < best_M:
                best_theta, best_M = t_ref, M_ref
        if zero_at_origin and M_long < best_M:
            best_theta, best_M = 0.0, M_long
        if not zero_at_origin and M_long == -math.inf:
            t = max(theta_floor, 1e-300)
            value = float(np.sum(self.a * np.cos(self.m * t))) / t**2
            best_theta, best_M = t, value
        # certification
        err_at = err0 / max(best_theta, theta[1]) ** 2 if best_theta > 0 else long_err
        if best_M < -tol - err_at:
            sign = -1
        else:
            r = math.pi / (2 * G)
            covered = 0.0
            if zero_at_origin:
                # [0, rho] from the series of M at 0; the Taylor models of f would fail there
                # (f has a double zero at theta = 0)
                for rho in (2.0, 1.0, 0.5, 0.25):
                    rho = min(rho / max(self.n, 1), math.pi)
                    if self._series_lower(rho, long_err) >= -tol:
                        covered = rho
                        break
            elif M_long > 0:
                # f(0) > 0 (1/theta^2 growth of M): the even series at 0 covers [0, rho] as at pi
                for rho in (2.0, 1.0, 0.5, 0.25):
                    rho = min(rho / max(self.n, 1), math.pi)
                    if self._symmetric_point_lower(0.0, rho, 0.0, G, exact_nonnegative=origin_sign is not None):
                        covered = rho
                        break
            ok = covered > 0 if zero_at_origin else M_long > 0
            if ok:
                # [pi - rho, pi] from the series at the Nyquist wave (a double zero of f there
                # defeats the Taylor models, as at the origin)
                top = math.pi
                for rho in (2.0, 1.0, 0.5, 0.25):
                    rho = min(rho / max(self.n, 1), math.pi - covered)
                    if self._nyquist_lower(rho, -tol * (math.pi - rho) ** 2, G):
                        top = math.pi - rho
                        break
                need = (theta + r > covered) & (theta - r < top)
                tmin = np.maximum(theta - r, 0.0)
                target = -tol * tmin**2
                lower = self._taylor_bounds(G, f0, need, target)
                open_ = need & (lower < target)
                ok = not open_.any() or self._subdivide(G, np.flatnonzero(open_), tol, covered, top)
            sign = 1 if ok else 0
        M_nyq = float(f0[G]) / math.pi**2
        return RatioMinimum(best_M, best_theta, sign, err_at, M_long, M_nyq)

    def _series_lower(self, rho, long_err, terms=8):
        """A lower bound of ``M = f/theta^2`` on ``(0, rho]`` when ``f(0) = 0``:
        ``M(t) = sum_{p>=1} f^(2p)(0) t^(2p-2)/(2p)!``, the first ``terms`` from the moments
        (with their rounding), the rest bounded by ``sum m^(2p) |a_m|``."""
        mu = self.series_at_zero(terms + 1)
        bound = mu[1] / 2 - long_err
        fact = 2.0
        for p in range(2, terms + 2):
            fact *= (2 * p - 1) * (2 * p)
            bound -= (abs(mu[p]) + self.rounding(2 * p)) * rho ** (2 * p - 2) / fact
        fact *= (2 * terms + 3) * (2 * terms + 4)
        bound -= self.norm(2 * terms + 4) * rho ** (2 * terms + 2) / fact
        return bound

    def _nyquist_lower(self, rho, target, G):
        """Whether ``f >= target`` on ``[pi - rho, pi]`` (the series at the Nyquist wave)."""
        return self._symmetric_point_lower(math.pi, rho, target, G)

    def _symmetric_point_lower(self, point, rho, target, G, exact_nonnegative=False):
        """Whether ``f >= target`` on ``[point - rho, point + rho]`` for ``point`` = 0 or ``pi``,
        where ``f`` is even: ``f(point + t) = sum_p f^(2p)(point) t^2p/(2p)!`` with the moments
        of the coefficients; ``f(point) >= target`` (exactly, with ``exact_nonnegative``) and a
        nonnegative ``t^2`` bracket (``f''/2`` minus bounds of the higher terms) suffice."""
        e0 = self.rounding(0, 2 * G)
        nyq = self.series_at_nyquist(9) if point else self.series_at_zero(9)
        # the exact sign of f(point) replaces its float value, whose rounding may flip it
        base = 0.0 if exact_nonnegative else nyq[0] - e0
        if base < target:
            return False
        # the t^2 bracket: f''(pi)/2 minus bounds of the higher terms over t <= rho
        bracket = nyq[1] / 2 - self.rounding(2, 2 * G) / 2
        fact = 2.0
        for p in range(2, 10):
            fact *= (2 * p - 1) * (2 * p)
            bracket -= (abs(nyq[p]) + self.rounding(2 * p, 2 * G)) * rho ** (2 * p - 2) / fact
        fact *= 19 * 20
        bracket -= self.norm(20) * rho**18 / fact
        return bracket >= 0

    def _local_polynomials(self, G, idx):
        """``c[i, q] = f^(q)(theta_k)/q!`` for ``q <= LOCAL_ORDER`` at the grid points
        ``theta_k = k pi/G``, ``k = idx[i]``, and a bound of ``|f(theta_k + s) - sum_q c_q s^q|``
        over ``|s| <= pi/(2G)``: the rounding of every ``c_q`` plus the Taylor remainder
        ``D_{Q+1} r^{Q+1}/(Q+1)!``, negligible because ``n r <= pi/4`` (``G >= 2n``)."""
        r = math.pi / (2 * G)
        orders = range(LOCAL_ORDER + 1)
        if idx.size * (self.n + 1) < 2 * G * math.log2(2 * G):
            # few points: one matrix of cos/sin, every derivative from it
            phase = np.multiply.outer(idx * (math.pi / G), self.m)
            weights = np.stack([self.m**p * self.a for p in orders], axis=1)
            C, S = np.cos(phase) @ weights, np.sin(phase) @ weights
            derivs = np.stack([(C[:, p], -S[:, p], -C[:, p], S[:, p])[p % 4] for p in orders], axis=1)
        else:
            derivs = np.stack([self.grid_derivative(G, p)[idx] for p in orders], axis=1)
        factorials = np.array([float(math.factorial(p)) for p in orders])
        error = sum(self.rounding(p, 2 * G) * r**p / factorials[p] for p in orders)
        Q1 = LOCAL_ORDER + 1
        error += self.norm(Q1) * r**Q1 / math.factorial(Q1)
        return derivs / factorials, error

    def _subdivide(self, G, idx, tol, covered, top, depth=12, max_points=8192):
        """Certify ``f >= -tol theta^2`` on the cells ``[theta_k - r, theta_k + r]``,
        ``r = pi/2G``, ``k`` in ``idx`` (clipped to ``[covered, top]``, which the caller has
        certified from the series at the ends).

        Each cell's ``f`` is replaced by its Taylor polynomial of degree ``LOCAL_ORDER``
        at ``theta_k`` with a rigorous error bound (:meth:`_local_polynomials`), so the
        refinement costs ``O(LOCAL_ORDER^2)`` per sub-interval, not ``O(n)``: on
        ``g(s) = p(s) + tol (theta_k + s)^2`` each open sub-interval is split into four and
        bounded by the exact minimum of the quadratic part of ``g`` at its centre minus the
        absolute values of the higher coefficients (exact: ``g`` is a polynomial).  The
        Taylor shifts are rounded by at most ``gamma sum_q |c_q| r^q`` because every
        sub-interval lies in ``|s| <= r``."""
        if idx.size == 0:
            return True
        r = math.pi / (2 * G)
        c, error = self._local_polynomials(G, idx)
        theta_k = idx * (math.pi / G)
        c[:, 0] += tol * theta_k**2
        c[:, 1] += 2 * tol * theta_k
        c[:, 2] += tol
        Q = LOCAL_ORDER
        powers_r = r ** np.arange(Q + 1)
        gamma = 4 * (Q + 2) * _EPS
        slack = error + gamma * (np.abs(c) @ powers_r)
        cell = np.arange(idx.size)
        s = np.zeros(idx.size)
        rho = r
        for _ in range(depth):
            if cell.size * 4 > max_points:
                return False
            rho /= 4
            offsets = np.array([-3.0, -1.0, 1.0, 3.0]) * rho
            s = (s[:, None] + offsets[None, :]).ravel()
            cell = np.repeat(cell, 4)
            theta = theta_k[cell] + s
            keep = (theta + rho > covered) & (theta - rho < top)
            s, cell = s[keep], cell[keep]
            if cell.size == 0:
                return True
            # b[j, p] = g^(p)(s_j)/p! = sum_q binom(q, p) c_q s_j^(q - p)
            powers = np.cumprod(
                np.concatenate([np.ones((s.size, 1)), np.repeat(s[:, None], Q, axis=1)], axis=1), axis=1
            )
            b = np.einsum("jpq,jq->jp", _BINOMIAL[None] * powers[:, _SHIFT_EXPONENT], c[cell])
            tail = np.abs(b[:, 3:]) @ (rho ** np.arange(3, Q + 1))
            lower = self._quadratic_extreme(b[:, 0], b[:, 1], 2 * b[:, 2], rho, False) - tail - slack[cell]
            if (b[:, 0] < -slack[cell]).any():
                return False  # g < 0 at a point: f < -tol theta^2 there, nothing to certify
            still = lower < 0
            s, cell = s[still], cell[still]
            if cell.size == 0:
                return True
        return False

    def maximum(self, rtol=1e-12):
        """``(max f, theta at max, certified upper bound)`` on ``[0, pi]``."""
        G = self.grid_size()
        theta = np.arange(G + 1) * (math.pi / G)
        f0 = self.grid_derivative(G, 0)
        k = int(np.argmax(f0))
        lo, hi = float(theta[max(k - 1, 0)]), float(theta[min(k + 1, G)])
        t, fmax, t_max = float(theta[k]), float(f0[k]), float(theta[k])
        for _ in range(12):  # Newton on f' = 0
            f1 = float(self.derivative(np.array([t]), 1)[0])
            f2 = float(self.derivative(np.array([t]), 2)[0])
            t = min(max(t - f1 / f2, lo), hi) if f2 < 0 else t
            value = float(self(np.array([t]))[0])
            if value > fmax:
                fmax, t_max = value, t
            if f2 >= 0 or abs(f1 / f2) <= 1e-15 * max(t, 1.0):
                break
        need = np.ones(G + 1, dtype=bool)
        upper = self._taylor_bounds(
            G, f0, need, np.full(G + 1, fmax * (1 + rtol) + self.rounding(0, 2 * G)), upper=True
        )
        return fmax, t_max, float(np.max(upper))


class LatticePolynomial:
    """``theta^2 M(theta)`` at fixed ``phi`` for one concrete multiplier (from
    :func:`symsph.derivation.asymptotics.concretise`)."""

    @staticmethod
    def supports(cm):
        """Whether ``theta^2 M`` of this multiplier is a trigonometric polynomial (every lattice
        sum has one power of ``K``, and the combination balances them)."""
        try:
            LatticePolynomial(cm)
        except SchemeError:
            return False
        return True

    def __init__(self, cm):
        self.cm = cm
        self.sum_powers = []
        for s in cm.sums:
            powers = {t.prefactor_power()[1] for t in s.terms}
            if len(powers) != 1:
                raise SchemeError("a lattice sum mixes powers of K; theta^2 M is not a trigonometric polynomial")
            self.sum_powers.append(powers.pop())
        lams = sp.symbols(f"Lambda0:{len(cm.sums)}")
        # monomial by monomial: c(phi) K^a prod L_i^e_i with K = 2 pi phi / theta and
        # L_i = theta^(-s_i) Lambda_i gives theta^(2 - a - sum e_i s_i), which must be theta^0
        expr = sp.Integer(0)
        for exps, coeff in sp.Poly(cm.combination, *cm.symbols).terms():
            poly_K = sp.Poly(coeff, K)
            for (a,), c in poly_K.terms():
                if 2 - a - sum(e * s_ for e, s_ in zip(exps, self.sum_powers)) != 0:
                    raise SchemeError(
                        "theta^2 M is not a polynomial in the lattice sums (the scheme does not "
                        "approximate a second derivative term by term)"
                    )
                expr += c * (2 * sp.pi * phi) ** a * sp.Mul(*[lam**e for lam, e in zip(lams, exps)])
        self.lambdas = lams
        self.poly = sp.Poly(expr, *lams)
        self.degree = self.poly.total_degree()
        self._monomials = [(exps, sp.lambdify(phi, coeff, "math")) for exps, coeff in self.poly.terms()]
        self.max_nu = max(t.nu for s in cm.sums for t in s.terms)
        self._pieces = [[self._term_data(t) for t in s.terms] for s in cm.sums]
        # theta^2 M vanishes at theta = 0 when every lattice sum does (differences u_b - u_a)
        self.zero_at_origin = (
            all(t.kind in ("sin", "sin2") for s in cm.sums for t in s.terms) and self.poly.coeff_monomial(1) == 0
        )

    @staticmethod
    def _term_data(t):
        c, s_ = t.prefactor_power()
        fns = []
        for a, b, r in t.pieces:
            if r == 0:
                continue
            if r.is_polynomial(q):
                u = sp.Symbol("u")
                coeffs = [float(sp.N(v, 20)) for v in sp.Poly(sp.expand(r.subs(q, b - u)), u).all_coeffs()]
                exact = (
                    [sp.Rational(v) for v in sp.Poly(sp.expand(r), q).all_coeffs()]
                    if all(v.is_Rational for v in sp.Poly(sp.expand(r), q).all_coeffs())
                    else None
                )
                fns.append((sp.Rational(a), sp.Rational(b), ("poly", coeffs, exact)))
            else:
                fns.append((sp.Rational(a), sp.Rational(b), ("func", sp.lambdify(q, r, "numpy"), None)))
        return {
            "kind": t.kind,
            "nu": t.nu,
            "coeff": c,
            "power": s_,
            "pieces": fns,
            "scale": float(sp.N(c * (2 * sp.pi) ** s_, 20)),
        }

    @property
    def exact_capable(self):
        return all(
            kind[0] == "poly" and kind[2] is not None for ts in self._pieces for td in ts for _, _, kind in td["pieces"]
        )

    # -- float coefficients --------------------------------------------------------------
    def _values(self, td, qs, on_integer, N, edge="exclude"):
        """``r(q_j)`` for ``q_j = j phi`` (right-continuous pieces; ``q = 1`` is outside, or
        with ``edge="include"`` the last piece's inside limit)."""
        out = np.zeros_like(qs)
        last = len(td["pieces"]) - 1
        for i, (a, b, (kind, f, _)) in enumerate(td["pieces"]):
            fa, fb = float(a), float(b)
            closed = edge == "include" and i == last and fb == 1.0
            mask = (qs >= fa) & ((qs <= fb) if closed else (qs < fb))
            if not mask.any():
                continue
            if kind == "poly":
                out[mask] = np.polyval(f, fb - qs[mask])
            else:
                out[mask] = np.broadcast_to(f(qs[mask]), qs[mask].shape)
        return out

    def laurent(self, phi_value, edge="exclude"):
        """Laurent coefficients (in ``e^{i theta}``, index ``m + n_i``) of each ``Lambda_i``
        (``edge``: whether a neighbour exactly at ``q = 1`` interacts)."""
        lat = lattice_of(phi_value)
        N = lat.N
        j = np.arange(1, N + 1, dtype=float)
        ph = 1.0 / N if lat.on_integer else float(phi_value)
        qs = j * ph
        # a lattice point within a few ulps of a breakpoint lies on it (the edge: outside)
        qs = snap_to_points(qs, self.cm.breakpoints)
        out = []
        for ts in self._pieces:
            nu_max = max(td["nu"] for td in ts)
            width = nu_max * N
            arr = np.zeros(2 * width + 1, dtype=complex)
            for td in ts:
                scale = td["scale"] * ph ** (td["power"] + 1)
                r = scale * self._values(td, qs, lat.on_integer, N, edge)
                idx = td["nu"] * np.arange(1, N + 1)
                kind = td["kind"]
                if kind == "one":
                    arr[width] += r.sum()
                elif kind == "cos":
                    arr[width + idx] += r / 2
                    arr[width - idx] += r / 2
                elif kind == "sin":
                    arr[width + idx] += r / 2j
                    arr[width - idx] -= r / 2j
                else:  # sin^2(y/2) = (1 - cos y)/2
                    arr[width] += r.sum() / 2
                    arr[width + idx] -= r / 4
                    arr[width - idx] -= r / 4
            out.append(arr)
        return out

    def endpoint_values(self, phi_value, edge="exclude"):
        """``(f(pi), f''(0)/2)`` at this spacing in O(N): ``M`` at the Nyquist wave and the
        long-wave limit ``M(K -> oo)`` when ``f(0) = 0``, without forming ``f``'s coefficients."""
        lams = self.laurent(phi_value, edge)
        ph = float(phi_value)
        at_pi, series = [], []
        for lam in lams:
            width = (lam.size - 1) // 2
            m = np.arange(-width, width + 1, dtype=float)
            at_pi.append(complex(np.sum(lam * np.where(np.arange(lam.size) % 2 == width % 2, 1.0, -1.0))))
            series.append([complex(np.sum(lam)), complex(np.sum(1j * m * lam)), complex(np.sum(-m * m * lam)) / 2])
        f_pi, c2 = 0.0, 0.0
        for exps, coeff in self._monomials:
            c = complex(coeff(ph))
            value = c
            poly = [c, 0.0, 0.0]  # truncated Taylor series at 0
            for lam_pi, ser, e in zip(at_pi, series, exps):
                for _ in range(e):
                    value *= lam_pi
                    poly = [
                        poly[0] * ser[0],
                        poly[0] * ser[1] + poly[1] * ser[0],
                        poly[0] * ser[2] + poly[1] * ser[1] + poly[2] * ser[0],
                    ]
            f_pi += value.real
            c2 += poly[2].real
        return f_pi, c2

    def cosine(self, phi_value, edge="exclude"):
        """:class:`CosinePolynomial` of ``f = theta^2 M`` at this spacing (float64)."""
        lams = self.laurent(phi_value, edge)
        ph = float(phi_value)
        total = None
        for exps, coeff in self._monomials:
            term = np.array([complex(coeff(ph))], dtype=complex)
            for lam, e in zip(lams, exps):
                for _ in range(e):
                    term = np.convolve(term, lam)
            if total is None or term.size > total.size:
                pad = (term.size - (0 if total is None else total.size)) // 2
                total = term if total is None else np.pad(total, pad) + term
            else:
                pad = (total.size - term.size) // 2
                total = total + np.pad(term, pad)
        n = (total.size - 1) // 2
        d = total[n:]  # m = 0..n; symmetric by construction
        a = np.empty(n + 1)
        a[0] = d[0].real
        a[1:] = 2 * d[1:].real
        if self.zero_at_origin:
            a[0] = -np.sum(a[1:])  # f(0) = 0 exactly, not to rounding
        return CosinePolynomial(a)

    # -- exact values (integer 1/phi, polynomial kernels) ---------------------------------
    @functools.cached_property
    def _exact_tables(self):
        """The exact data of :meth:`exact_value` in plain rationals: per term its prefactor
        ``c (2 pi)^s`` and per monomial of ``E~`` its coefficient, as polynomials in
        ``(phi, pi)`` with ``Fraction`` coefficients (``None`` when one is not of that form)."""

        def rational_poly(expr, *gens):
            try:
                poly = sp.Poly(sp.expand(expr), *gens, domain="QQ")
            except (sp.PolynomialError, sp.CoercionFailed, sp.GeneratorsNeeded):
                return None
            return {m: Fraction(int(c.p), int(c.q)) for m, c in poly.terms()}

        prefactors = []
        for ts in self._pieces:
            row = []
            for td in ts:
                pre = rational_poly(td["coeff"] * (2 * sp.pi) ** td["power"], sp.pi)
                if pre is None:
                    return None
                row.append({k[0]: v for k, v in pre.items()})
            prefactors.append(row)
        monomials = []
        for exps, coeff in self.poly.terms():
            c = rational_poly(coeff, phi, sp.pi)
            if c is None:
                return None
            monomials.append((exps, c))
        return prefactors, monomials

    def exact_value(self, phi_value, theta_kind):
        """``f = theta^2 M`` at ``theta = 0`` (``theta_kind="zero"``) or ``pi`` (``"nyquist"``),
        exactly, as ``{k: c_k}`` with ``f = sum_k c_k pi^k`` and rational ``c_k`` (polynomial
        kernels; ``None`` otherwise).  ``phi_value`` is the spacing as the one geometry rule
        reads it (:func:`symsph.core.geometry.exact_phi`): ``1/N`` on integer lattices, else the
        float's own binary value, a rational too.

        The lattice sums of a polynomial piece are power sums ``sum_j j^i`` (alternating at the
        Nyquist wave), which Bernoulli polynomials give exactly: no term-by-term summation.
        Everything stays in ``Fraction`` arithmetic with ``pi`` kept as a formal variable.

        >>> import symsph
        >>> from symsph.analysis.stability import _lattice_polynomial
        >>> from symsph.definitions.schemes import scheme
        >>> from symsph.definitions.kernels import kernel
        >>> lp = _lattice_polynomial(scheme("direct"), kernel("wendland_c4"))
        >>> exact_sign(lp.exact_value(0.1, "zero"))
        1
        """
        if not self.exact_capable or self._exact_tables is None:
            return None
        prefactors, monomials = self._exact_tables
        ph, _ = exact_phi(phi_value)
        values = []
        for ts, pres in zip(self._pieces, prefactors):
            total = {}
            for td, pre in zip(ts, pres):
                kind = td["kind"]
                if kind == "sin":
                    continue  # sin(0) = sin(j pi) = 0
                if kind == "sin2" and theta_kind == "zero":
                    continue
                alternating = theta_kind == "nyquist" and td["nu"] % 2 == 1 and kind in ("cos", "sin2")
                acc = Fraction(0)
                for a, b, (_, _, exact) in td["pieces"]:
                    # the j >= 1 with a <= j phi < b (q = 1, the edge, is outside)
                    lo = max(1, math.ceil(Fraction(a.p, a.q) / ph))
                    hi = math.ceil(Fraction(b.p, b.q) / ph) - 1
                    if hi < lo:
                        continue
                    coeffs = [Fraction(int(c.p), int(c.q)) for c in exact][::-1]  # ascending powers
                    plain = sum(c * _power_sum(i, lo, hi) * ph**i for i, c in enumerate(coeffs) if c)
                    if kind == "one" or (kind == "cos" and not alternating):
                        acc += plain
                    elif kind == "cos":
                        acc += sum(c * _alternating_power_sum(i, lo, hi) * ph**i for i, c in enumerate(coeffs) if c)
                    elif alternating:  # sin^2(j pi / 2): 1 for odd j, 0 for even j
                        alt = sum(c * _alternating_power_sum(i, lo, hi) * ph**i for i, c in enumerate(coeffs) if c)
                        acc += (plain - alt) / 2
                scale = acc * ph ** (td["power"] + 1)
                for k, v in pre.items():
                    total[k] = total.get(k, Fraction(0)) + v * scale
            values.append(total)
        result = {}
        for exps, coeff in monomials:
            term = {}
            for (i_phi, i_pi), v in coeff.items():
                term[i_pi] = term.get(i_pi, Fraction(0)) + v * ph**i_phi
            for lam, e in zip(values, exps):
                for _ in range(e):
                    term = _multiply(term, lam)
            for k, v in term.items():
                result[k] = result.get(k, Fraction(0)) + v
        return {k: v for k, v in result.items() if v}


def _multiply(a, b):
    """Product of two polynomials in ``pi`` stored as ``{power: Fraction}``."""
    out = {}
    for i, x in a.items():
        for j, y in b.items():
            out[i + j] = out.get(i + j, Fraction(0)) + x * y
    return out


def exact_sign(value):
    """Sign (-1, 0, +1) of ``sum_k c_k pi^k`` from :meth:`LatticePolynomial.exact_value`:
    0 only when every ``c_k`` is 0 (``pi`` is transcendental); otherwise evaluated with
    mpmath at rising precision until the value clears its rounding bound.

    >>> from fractions import Fraction
    >>> exact_sign({0: Fraction(-314159, 100000), 1: Fraction(1)})
    1
    """
    if not value:
        return 0
    import mpmath

    for dps in (30, 60, 120, 240, 480, 960):
        with mpmath.workdps(dps):
            pi = mpmath.pi
            terms = [mpmath.mpf(c.numerator) / c.denominator * pi**k for k, c in value.items()]
            total = mpmath.fsum(terms)
            bound = mpmath.fsum(abs(t) for t in terms) * mpmath.mpf(10) ** (5 - dps)
            if abs(total) > bound:
                return 1 if total > 0 else -1
    raise ArithmeticError("the sign of a nonzero polynomial in pi was not resolved at 960 digits")


@functools.lru_cache(maxsize=None)
def _faulhaber(i):
    """``(D, [A_0..A_{i+1}])`` with integers such that ``sum_{j<n} j^i = sum_k A_k n^k / D``
    (``S_i(n) = (B_{i+1}(n) - B_{i+1}) / (i + 1)``; integer Horner then costs microseconds)."""
    B = bernoulli.numbers(i + 1)
    # B_{i+1}(n) = sum_k C(i+1, k) B_k n^(i+1-k); the k = i+1 term cancels against B_{i+1}
    coeffs = [Fraction(0)] * (i + 2)
    for k in range(i + 1):
        coeffs[i + 1 - k] = Fraction(math.comb(i + 1, k)) * B[k] / (i + 1)
    D = math.lcm(*[c.denominator for c in coeffs])
    return D, [int(c * D) for c in coeffs]


def _power_sum(i, lo, hi):
    """``sum_{j=lo}^{hi} j^i`` exactly, as an ``int`` (Faulhaber's formula)."""
    D, A = _faulhaber(i)

    def S(n):  # sum_{j<n} j^i
        total = 0
        for a in reversed(A):
            total = total * n + a
        return total

    value, rem = divmod(S(hi + 1) - S(lo), D)
    assert rem == 0
    return value


def _alternating_power_sum(i, lo, hi):
    """``sum_{j=lo}^{hi} (-1)^j j^i``: twice the even terms minus all of them."""
    evens = 2**i * _power_sum(i, (lo + 1) // 2, hi // 2) if hi // 2 >= (lo + 1) // 2 else 0
    return 2 * evens - _power_sum(i, lo, hi)
