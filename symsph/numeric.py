r"""Vectorised numeric evaluation of ``M(K, phi)`` and ``B = M - 1``.

Every lattice sum is evaluated as ``L = I(kappa) + Delta(K, phi)``:

* ``I`` is the continuum integral: a Taylor series in ``kappa = 2 pi/K`` with
  exact moment coefficients for ``kappa <= KAPPA_TAYLOR`` (no cancellation),
  Gauss--Legendre quadrature of the exact integrand for moderate ``kappa``, and
  exact integration by parts for large ``kappa`` (polynomial pieces).
* ``Delta`` is the lattice correction: the breakpoint jumps ``[r^(m)]_b`` times
  ``phi^{m+1}/m!`` times the series
  ``sum_l B_{m+l+1}(x_b) / ((m+l+1) l!) theta^l T^(l)(kappa b)``,
  which converges for ``theta = k dx < 2 pi`` and is exact for polynomial
  pieces.  Non-polynomial pieces (Gaussians, ``w'/q`` on pieces away from the
  origin) use the same series truncated at ``M_NONPOLY`` derivatives when
  ``N >= N_em`` (where the asymptotic error is below 1e-17) and the direct
  lattice sum below it.

``B`` is assembled as ``(M_0 - 1) + [E(phi, I + Delta) - E(0, I)]`` with the
bracket expanded symbolically (every term carries a ``Delta`` or a ``phi``)
and ``M_0 - 1`` from its exact Taylor series for small ``kappa``: the
cancellation between ``M`` and 1 never happens in floating point.

Lattice points within ``SNAP_ULPS`` ulps of a breakpoint are taken to lie on it
(``1/phi = 49 +- 1 ulp`` is ``N = 49`` with a neighbour exactly at ``q = 1``,
which does not interact: the support is ``[0, 1)``).
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp

from .errors import DomainError
from ._integrals import integrate_q
from .symbols import K, kappa, phi, q

__all__ = ["Evaluator", "validate_inputs", "lattice_offsets", "SNAP_ULPS"]

SNAP_ULPS = 8
N_DIRECT = 4             # M by direct summation for N <= N_DIRECT (exact zeros stay zero)
KAPPA_TAYLOR = 2.0       # Taylor series of the continuum below this kappa
KAPPA_PARTS = 40.0       # exact integration by parts above this kappa (polynomials)
TAYLOR_TERMS = 44
M_NONPOLY = 30           # derivatives kept for non-polynomial pieces
_EPS = np.finfo(float).eps


# ---- inputs and lattice geometry ----------------------------------------------------------

def validate_inputs(K_in, phi_in):
    """Broadcast to float64 and refuse points outside ``0 < phi <= 1``, ``K >= 2 phi``."""
    Kv = np.asarray(K_in, dtype=np.float64)
    ph = np.asarray(phi_in, dtype=np.float64)
    Kv, ph = np.broadcast_arrays(Kv, ph)
    for name, arr in (("K", Kv), ("phi", ph)):
        bad = ~np.isfinite(arr)
        if bad.any():
            raise DomainError(f"{name} must be finite; got {arr[bad].flat[0]} "
                              f"({int(bad.sum())} value(s))")
    bad = (ph <= 0) | (ph > 1)
    if bad.any():
        raise DomainError(f"phi = dx/h must lie in (0, 1]; got phi = {ph[bad].flat[0]!r} "
                          f"({int(bad.sum())} value(s))")
    bad = Kv < 2 * ph * (1 - 4 * _EPS)
    if bad.any():
        i = np.flatnonzero(bad.ravel())[0]
        raise DomainError(f"K = {Kv.flat[i]!r} is below the resolvable limit 2*phi = {2 * ph.flat[i]!r} "
                          f"({int(bad.sum())} value(s)); the shortest lattice wave has K = 2 phi")
    return Kv, ph


def lattice_offsets(ph, breakpoints, with_mask=False):
    """``(N, {b: x_b})`` with ``x_b = ceil(b/phi) - b/phi`` (snapped near integers).

    With ``with_mask`` also return the mask of points whose ``1/phi`` is an integer.
    """
    inv = 1.0 / ph
    n = np.rint(inv)
    on_integer = np.abs(inv - n) <= SNAP_ULPS * _EPS * inv
    inv_s = np.where(on_integer, n, inv)
    N = np.where(on_integer, n, np.floor(inv)).astype(np.int64)
    offsets = {}
    for b in breakpoints:
        fb = Fraction(int(sp.Rational(b).p), int(sp.Rational(b).q))
        if fb == 0:
            offsets[b] = np.zeros_like(ph)
            continue
        t = float(fb) * inv_s
        r = np.rint(t)
        near = np.abs(t - r) <= SNAP_ULPS * _EPS * np.maximum(t, 1.0)
        x = np.where(near, 0.0, np.ceil(t) - t)
        # exact for integer 1/phi: x_b = ((-p N) mod s) / s
        exact = ((-fb.numerator * n.astype(np.int64)) % fb.denominator) / fb.denominator
        offsets[b] = np.where(on_integer, exact, x)
    return (N, offsets, on_integer) if with_mask else (N, offsets)


# ---- Bernoulli polynomials and the boundary series ----------------------------------------

_BN = [float(sp.bernoulli(i) / sp.factorial(i)) if i != 1 else -0.5 for i in range(12)]


def _scaled_bernoulli(x, k_max):
    """``B_k(x)/k!`` for ``k = 0..k_max``, shape ``(k_max+1,) + x.shape`` (accurate for all k)."""
    out = np.empty((k_max + 1,) + x.shape)
    # low orders: Cauchy product of t/(e^t-1) and e^{xt} (few terms, no cancellation)
    for k in range(min(k_max, 11) + 1):
        acc = np.zeros_like(x)
        for i in range(k + 1):
            acc = acc + _BN[i] * x ** (k - i) / math.factorial(k - i)
        out[k] = acc
    # high orders: Fourier series  B_k(x)/k! = -2 sum_n cos(2 pi n x - k pi/2) / (2 pi n)^k
    for k in range(12, k_max + 1):
        n_max = int(math.ceil(10 ** (17.5 / k))) + 1
        acc = np.zeros_like(x)
        for nn in range(n_max, 0, -1):
            acc = acc + np.cos(2 * np.pi * nn * x - k * np.pi / 2) / (2 * np.pi * nn) ** k
        out[k] = -2 * acc
    return out


def _bernoulli_shift(k, x):
    """``B_k(x) - B_k(0)`` without cancellation for small ``x`` (polynomial form)."""
    acc = np.zeros_like(x)
    for i in range(k):              # terms with x^(k-i), k-i >= 1
        bi = -0.5 if i == 1 else float(sp.bernoulli(i))
        acc = acc + math.comb(k, i) * bi * x ** (k - i)
    return acc


def _series_length(m, t_max):
    """Terms ``l`` needed so that ``C(m+l, l) (t/2 pi)^l < 1e-17`` for ``t <= t_max``."""
    r = t_max / (2 * np.pi)
    if r <= 0:
        return 1
    l, term = 0, 1.0
    while term > 1e-17 and l < 400:
        l += 1
        term *= r * (m + l) / l
    return l + 1


def _boundary_series(kind, m, bern, x_shape, t, y, skip_first=False):
    """``sum_l B_{m+l+1}(x)/((m+l+1) l!) t^l T^(l)(y)`` for one breakpoint.

    ``bern[k] = B_k(x)/k!``; the coefficient is ``bern[m+l+1] (m+l)!/l!``.
    """
    beta0 = bern[m + 1] * math.factorial(m)
    if kind == "one":
        return np.zeros(x_shape) if skip_first else beta0
    L = _series_length(m, float(np.max(t)) if np.size(t) else 0.0)
    L = min(L, bern.shape[0] - m - 2)
    # P = sum_{l even} (-1)^{l/2} beta_l t^l,  Q = sum_{l odd} (-1)^{(l-1)/2} beta_l t^l
    P = np.zeros(x_shape)
    Q = np.zeros(x_shape)
    for l in range(L, 0, -1):
        beta = bern[m + l + 1] * (math.factorial(m + l) / math.factorial(l))
        sgn = -1.0 if (l // 2) % 2 else 1.0
        if l % 2 == 0:
            P = P + sgn * beta * t ** l
        else:
            Q = Q + sgn * beta * t ** l
    cy, sy = np.cos(y), np.sin(y)
    if kind == "cos":
        return cy * (P + (0 if skip_first else beta0)) - sy * Q
    if kind == "sin":
        return sy * (P + beta0) + cy * Q
    # sin^2(y/2): T = sin^2(y/2), T^(l) = -cos(y + l pi/2)/2 for l >= 1
    first = 0 if skip_first else beta0 * np.sin(y / 2) ** 2
    return first - 0.5 * (cy * P - sy * Q)


# ---- per-term precomputation ---------------------------------------------------------------

def _float(v):
    return float(sp.N(v, 30))


def _piece_function(r, end):
    """A NumPy function of ``q`` for one piece (Taylor form about ``end`` for polynomials)."""
    if r.is_polynomial(q):
        t = sp.Symbol("t")
        coeffs = np.array([_float(c) for c in sp.Poly(sp.expand(r.subs(q, end - t)), t).all_coeffs()])
        e = float(end)
        return lambda x: np.polyval(coeffs, e - np.asarray(x, dtype=float))
    return sp.lambdify(q, r, "numpy")


class _TermData:
    """Floats derived once from one :class:`~symsph.asymptotics.ConcreteTerm`."""

    def __init__(self, term):
        self.kind, self.nu = term.kind, term.nu
        self.prefactor = sp.lambdify(K, term.prefactor, "numpy")
        self.polynomial = term.polynomial
        self.m_max = term.degree if term.polynomial else M_NONPOLY
        jumps = term.jumps(self.m_max)
        self.breakpoints = tuple(jumps)
        self.bp_float = {b: float(b) for b in jumps}
        self.jumps = {b: np.array([_float(v) for v in vals]) for b, vals in jumps.items()}
        # exact sum over breakpoints of [r^(m)]_b (origin m = 0 excluded, as in the series):
        # it telescopes, so the zero-frequency part of the cos series can be summed without
        # the K^2-sized cancellation between breakpoints (see _delta_series).
        self.jump_sums = np.array([
            _float(sum(vals[m] for b, vals in jumps.items() if not (b == 0 and m == 0)))
            for m in range(self.m_max + 1)])
        self._jumps_exact = jumps
        self._zero_freq_tables = {}

        self.pieces = term.pieces
        # numpy versions of the pieces (for quadrature and direct sums); polynomials are
        # evaluated by Horner in (b - q) so that r ~ (1 - q)^s keeps its relative accuracy
        self.piece_fns = [(float(a), float(b), _piece_function(r, b)) for a, b, r in term.pieces]
        # exact Taylor coefficients of int r T(nu kappa q) dq in kappa
        self.taylor_exact = self._taylor(term)
        self.taylor = np.array([_float(c) for c in self.taylor_exact])
        coeff, power = sp.sympify(term.prefactor).as_coeff_exponent(K)
        self.prefactor_power = int(power)          # A(K) = coeff * K**power
        self.prefactor_coeff = coeff
        self.singular_distance = self._singular_distance(term)
        # endpoint derivatives for integration by parts (polynomial pieces)
        self.parts = []
        self.plain_integral = 0.0
        if term.polynomial:
            for a, b, r in term.pieces:
                if r == 0:
                    continue
                self.plain_integral += _float(integrate_q(r, a, b))
                derivs, d = [], r
                for m in range(sp.degree(r, q) + 1):
                    derivs.append((_float(d.subs(q, b)), _float(d.subs(q, a))))
                    d = sp.diff(d, q)
                self.parts.append((float(a), float(b), derivs))


    def zero_frequency_table(self, modulus):
        """``Z[rho][m] = sum_b [r^(m)]_b B_{m+1}(x_b)/(m+1)`` exactly, for ``1/phi = N = rho (mod L)``.

        On an integer lattice the offsets ``x_b`` are rationals fixed by ``N mod L``;
        summing in exact arithmetic keeps structural cancellations between breakpoints
        (which can remove the ``K^2`` growth for some residues) exact.
        """
        if modulus not in self._zero_freq_tables:
            table = np.zeros((modulus, self.m_max + 1))
            for rho in range(modulus):
                n = rho + modulus
                for m in range(self.m_max + 1):
                    total = 0
                    for b, vals in self._jumps_exact.items():
                        if vals[m] == 0 or (b == 0 and m == 0):
                            continue
                        x = sp.ceiling(b * n) - b * n
                        total += vals[m] * sp.bernoulli(m + 1, x) / (m + 1)
                    table[rho, m] = _float(total)
            self._zero_freq_tables[modulus] = table
        return self._zero_freq_tables[modulus]
    def _taylor(self, term):
        nu = term.nu
        coeffs = []
        for p in range(TAYLOR_TERMS + 1):
            if self.kind == "one":
                c = 1 if p == 0 else 0
            elif self.kind == "cos":
                c = 0 if p % 2 else (-1) ** (p // 2) * sp.Rational(1, math.factorial(p))
            elif self.kind == "sin":
                c = 0 if p % 2 == 0 else (-1) ** ((p - 1) // 2) * sp.Rational(1, math.factorial(p))
            else:   # sin^2(y/2) = (1 - cos y)/2
                c = 0 if (p % 2 or p == 0) else (-1) ** (p // 2 + 1) * sp.Rational(1, 2 * math.factorial(p))
            moment = 0
            if c != 0:
                for a, b, r in term.pieces:
                    if r == 0:
                        continue
                    exact = integrate_q(q ** p * r, a, b, fast_only=True)
                    if exact is None:   # 40-digit quadrature: the float series needs no more
                        f = sp.lambdify(q, q ** p * r, "mpmath")
                        with mpmath.workdps(40):
                            exact = sp.Float(mpmath.quad(f, [mpmath.mpf(a.p) / a.q, mpmath.mpf(b.p) / b.q]), 40)
                    moment += exact
                if not term.polynomial:
                    moment = sp.Float(sp.N(moment, 40), 40)
            coeffs.append(sp.nsimplify(c * nu ** p * moment) if term.polynomial else c * nu ** p * moment)
        return coeffs

    @staticmethod
    def _singular_distance(term):
        """Distance from the pieces to the nearest complex singularity of ``r`` (1 if entire)."""
        if term.polynomial:
            return math.inf
        d = 1.0
        for a, b, r in term.pieces:
            den = sp.denom(sp.together(r))
            if den.has(q) and den.is_polynomial(q):
                for root in sp.Poly(den, q).nroots():
                    re, im = float(sp.re(root)), float(sp.im(root))
                    dist = math.hypot(max(float(a) - re, 0, re - float(b)), im)
                    d = min(d, dist)
        return d


class Evaluator:
    """Float64 evaluators of ``M`` and ``B = M - 1`` for one concrete multiplier.

    ``cm`` is a :class:`~symsph.asymptotics.ConcreteMultiplier`.
    """

    def __init__(self, cm):
        self.cm = cm
        self.terms = [[_TermData(t) for t in s.terms] for s in cm.sums]
        self.breakpoints = cm.breakpoints
        self.modulus = cm.residue_modulus
        n = len(cm.sums)
        I_s = sp.symbols(f"I0:{n}")
        D_s = sp.symbols(f"D0:{n}")
        half_origin = [s.origin_value / 2 for s in cm.sums]
        full = cm.combination.subs({L: I + D - phi * h0 for L, I, D, h0 in zip(cm.symbols, I_s, D_s, half_origin)})
        m0 = cm.combination.subs(phi, 0).subs(dict(zip(cm.symbols, I_s)))
        args = (K, phi) + tuple(I_s) + tuple(D_s)
        self._M = sp.lambdify(args, sp.expand(full), "numpy")
        self._E = sp.lambdify((K, phi) + tuple(cm.symbols), cm.combination, "numpy")
        self._M0 = sp.lambdify((K,) + tuple(I_s), m0, "numpy")
        self._Bdiff = sp.lambdify(args, sp.expand(full - m0), "numpy")
        # Taylor series of M_0 - 1 in kappa from the per-sum series (exact coefficients)
        self._m0_taylor = self._m0_minus_one_series(I_s, m0)
        self.non_polynomial = not cm.polynomial
        self._origin_half_fns = [sp.lambdify(K, sp.sympify(s.origin_value) / 2, "numpy") for s in cm.sums]
        dists = [td.singular_distance for ts in self.terms for td in ts if not td.polynomial]
        self.N_em = min(256, max(16, int(math.ceil(7.0 / min(dists))))) if dists else 0

    # -- continuum ------------------------------------------------------------------------
    def _m0_minus_one_series(self, I_s, m0):
        """``(p_min, float coefficients)`` with ``M_0 - 1 = sum_p c_p kappa^(p_min + p)``.

        The coefficients are exact (rational for polynomial kernels) until the
        constant term of ``M_0 - 1`` has cancelled, so the series has no
        cancellation at small ``kappa``.
        """
        series = []
        for ts in self.terms:
            total = 0
            for td in ts:
                scale = td.prefactor_coeff * (2 * sp.pi) ** td.prefactor_power
                total += sum(scale * c * kappa ** (p - td.prefactor_power)
                             for p, c in enumerate(td.taylor_exact) if c != 0)
            series.append(sp.expand(total))
        expr = sp.expand(m0.subs(K, 2 * sp.pi / kappa).subs(dict(zip(I_s, series))) - 1)
        by_power = {}
        for term in sp.Add.make_args(expr):
            c, p = term.as_coeff_exponent(kappa)
            by_power[int(p)] = by_power.get(int(p), 0) + c
        top = min(max(by_power), TAYLOR_TERMS)
        low = min(by_power)
        coeffs = [_float(by_power.get(p, 0)) for p in range(low, top + 1)]
        # drop exact zeros at the bottom (the cancelled constant term)
        while len(coeffs) > 1 and coeffs[0] == 0.0:
            coeffs.pop(0)
            low += 1
        return low, np.array(coeffs)

    def continuum(self, Kv):
        """``[I_i(kappa)]`` for each lattice sum."""
        kap = 2 * np.pi / Kv
        return [sum(self._term_continuum(td, Kv, kap) for td in ts) for ts in self.terms]

    def _term_continuum(self, td, Kv, kap):
        out = np.empty_like(kap)
        small = kap <= KAPPA_TAYLOR
        if small.any():
            ks = kap[small]
            acc = np.zeros_like(ks)
            for c in td.taylor[::-1]:
                acc = acc * ks + c
            out[small] = acc
        rest = ~small
        if rest.any():
            kr = kap[rest]
            parts = rest & (kap > KAPPA_PARTS) if td.polynomial else np.zeros_like(rest)
            quad = rest & ~parts
            if quad.any():
                out[quad] = self._quadrature(td, kap[quad])
            if parts.any():
                out[parts] = self._by_parts(td, kap[parts])
        return td.prefactor(Kv) * out

    @staticmethod
    def _trig(kind, y):
        if kind == "one":
            return np.ones_like(y)
        if kind == "cos":
            return np.cos(y)
        if kind == "sin":
            return np.sin(y)
        return np.sin(y / 2) ** 2

    def _quadrature(self, td, kap):
        """Gauss--Legendre on each piece, nodes scaled with ``nu kappa`` (moderate kappa)."""
        out = np.zeros_like(kap)
        for a, b, f in td.piece_fns:
            n = int(48 + 0.8 * td.nu * float(np.max(kap)) * (b - a))
            x, wq = np.polynomial.legendre.leggauss(min(n, 4000))
            qs = 0.5 * (b - a) * x + 0.5 * (a + b)
            vals = np.broadcast_to(f(qs), qs.shape)
            y = td.nu * kap[:, None] * qs[None, :]
            out += 0.5 * (b - a) * (self._trig(td.kind, y) * vals[None, :]) @ wq
        return out

    @staticmethod
    def _by_parts(td, kap):
        """Exact ``int r T(nu kappa q)`` for polynomial ``r`` at large ``kappa``.

        ``int r e^{i w q} = [e^{i w q} sum_m (-1)^m r^(m) (-i)^(m+1) / w^(m+1)]``
        with the powers of ``i`` applied exactly (no ``cos(pi/2)`` round-off).
        """
        omega = td.nu * kap
        re = np.zeros_like(kap)
        im = np.zeros_like(kap)
        for a, b, derivs in td.parts:
            for end, sign, idx in ((b, 1.0, 0), (a, -1.0, 1)):
                cw, sw = np.cos(omega * end), np.sin(omega * end)
                inv = 1.0 / omega
                power = inv.copy()
                for m, pair in enumerate(derivs):
                    val = pair[idx]
                    if val != 0.0:
                        c = sign * (-1) ** m * val * power
                        n = (m + 1) % 4          # (-i)^n: 1, -i, -1, i
                        if n == 0:
                            re += c * cw; im += c * sw
                        elif n == 1:
                            re += c * sw; im -= c * cw
                        elif n == 2:
                            re -= c * cw; im -= c * sw
                        else:
                            re -= c * sw; im += c * cw
                    power = power * inv
        if td.kind == "cos":
            return re
        if td.kind == "sin":
            return im
        if td.kind == "one":
            return np.full_like(kap, td.plain_integral)
        return 0.5 * td.plain_integral - 0.5 * re

    # -- lattice correction ---------------------------------------------------------------
    def _delta_series(self, td, Kv, ph, offsets, bern_cache, lattice=None):
        """``Delta`` of one term without its origin ``k = 1`` part (handled symbolically).

        For ``T = cos`` the ``l = 0`` terms ``beta_0(x_b) cos(kappa b)`` are split as
        ``beta_0(x_b) - 2 beta_0(x_b) sin^2(kappa b/2)``; the first part is the lattice
        error of the bare polynomial, summed as
        ``beta_0(0) sum_b J_b + sum_b J_b (beta_0(x_b) - beta_0(0))`` with the exact
        jump sum, so breakpoints on the lattice cancel exactly instead of to
        ``1e-16 K^2``.
        """
        kap = 2 * np.pi / Kv
        t = td.nu * kap * ph
        total = np.zeros_like(ph)
        split = td.kind == "cos"
        zero_freq = np.zeros((td.m_max + 1,) + ph.shape) if split else None
        for b in td.breakpoints:
            J = td.jumps[b]
            if not np.any(J):
                continue
            x = offsets[b]
            key = (b, len(J))
            if key not in bern_cache:
                m_top = len(J) - 1
                l_top = _series_length(m_top, float(np.max(t)) if t.size else 0.0)
                bern_cache[key] = _scaled_bernoulli(x, m_top + l_top + 2)
            bern = bern_cache[key]
            y = td.nu * kap * td.bp_float[b]
            acc = np.zeros_like(ph)
            fact = 1.0
            for m, jm in enumerate(J):
                if m:
                    fact *= m
                if jm == 0.0:
                    continue
                skip = (td.bp_float[b] == 0.0 and m == 0)
                w = jm * ph ** (m + 1) / fact
                if split:
                    beta0 = bern[m + 1] * math.factorial(m)
                    series = _boundary_series("cos", m, bern, ph.shape, t, y, skip_first=True)
                    if not skip:
                        series = series - 2 * beta0 * np.sin(y / 2) ** 2
                        zero_freq[m] += jm * (_bernoulli_shift(m + 1, x) / (m + 1))
                    acc = acc + w * series
                else:
                    acc = acc + w * _boundary_series(td.kind, m, bern, ph.shape, t, y, skip)
            total = total - acc
        if split:
            fact = 1.0
            if lattice is not None:
                N, on_integer = lattice
                table = td.zero_frequency_table(self.modulus)
                rho = np.mod(N, self.modulus)
            for m in range(td.m_max + 1):
                if m:
                    fact *= m
                b0 = float(sp.bernoulli(m + 1)) / (m + 1) if m else -0.5
                zf = b0 * td.jump_sums[m] + zero_freq[m]
                if lattice is not None:
                    zf = np.where(on_integer, table[rho, m], zf)
                total = total - ph ** (m + 1) / fact * zf
        return td.prefactor(Kv) * total

    def _direct_sum(self, ts, Kv, ph, N):
        """``phi sum_{j=1}^{N} F(j phi)`` by direct summation (small ``N`` only)."""
        n_max = int(N.max()) if N.size else 0
        jj = np.arange(1, n_max + 1, dtype=float)
        qs = ph[:, None] * jj[None, :]
        valid = jj[None, :] <= N[:, None]
        kap = (2 * np.pi / Kv)[:, None]
        total = np.zeros(ph.shape)
        for td in ts:
            vals = np.zeros_like(qs)
            for a, b, f in td.piece_fns:
                mask = valid & (qs >= a) & (qs < b)
                if mask.any():
                    vals[mask] = np.broadcast_to(f(qs[mask]), qs[mask].shape)
            trig = self._trig(td.kind, td.nu * kap * qs)
            total = total + td.prefactor(Kv) * ph * np.sum(trig * vals, axis=1)
        return total

    def _parts(self, Kv, ph):
        """``(I_i, D_i)`` with ``L_i = I_i + D_i - phi F_i(0+)/2``."""
        N, offsets, on_integer = lattice_offsets(ph, self.breakpoints, with_mask=True)
        I = self.continuum(Kv)
        D = []
        for i, ts in enumerate(self.terms):
            cache = {}
            polynomial = all(td.polynomial for td in ts)
            if polynomial:
                D.append(sum(self._delta_series(td, Kv, ph, offsets, cache, (N, on_integer)) for td in ts))
                continue
            d = np.empty_like(ph)
            big = N >= self.N_em
            if big.any():
                sub = {b: x[big] for b, x in offsets.items()}
                d[big] = sum(self._delta_series(td, Kv[big], ph[big], sub, {}, (N[big], on_integer[big]))
                             for td in ts)
            if (~big).any():
                s = ~big
                half = self._origin_half(i, Kv[s])
                d[s] = self._direct_sum(ts, Kv[s], ph[s], N[s]) - I[i][s] + ph[s] * half
            D.append(d)
        return I, D

    def _origin_half(self, i, Kv):
        return np.broadcast_to(self._origin_half_fns[i](Kv), Kv.shape)

    # -- public ---------------------------------------------------------------------------
    def multiplier(self, K_in, phi_in):
        """``M(K, phi)`` (float64, broadcasting)."""
        Kv, ph = validate_inputs(K_in, phi_in)
        shape = Kv.shape
        Kf, pf = Kv.ravel(), ph.ravel()
        I, D = self._parts(Kf, pf)
        M = np.array(np.broadcast_to(self._M(Kf, pf, *I, *D), Kf.shape), dtype=float)
        N, _ = lattice_offsets(pf, ())
        few = N <= N_DIRECT
        if few.any():
            L = [self._direct_sum(ts, Kf[few], pf[few], N[few]) for ts in self.terms]
            M[few] = np.broadcast_to(self._E(Kf[few], pf[few], *L), (int(few.sum()),))
        return M.reshape(shape)

    def error(self, K_in, phi_in):
        """``B = M - 1`` computed without cancellation between ``M`` and 1."""
        Kv, ph = validate_inputs(K_in, phi_in)
        shape = Kv.shape
        Kf, pf = Kv.ravel(), ph.ravel()
        I, D = self._parts(Kf, pf)
        m0m1 = self.continuum_minus_one(Kf, I)
        return np.asarray(m0m1 + self._Bdiff(Kf, pf, *I, *D), dtype=float).reshape(shape)

    def continuum_minus_one(self, Kv, I=None):
        """``M_0(K) - 1`` (exact Taylor series where ``kappa`` is small)."""
        I = self.continuum(Kv) if I is None else I
        kap = 2 * np.pi / Kv
        out = np.asarray(self._M0(Kv, *I), dtype=float) - 1.0
        out = np.array(np.broadcast_to(out, kap.shape))
        small = kap <= KAPPA_TAYLOR
        if small.any():
            low, coeffs = self._m0_taylor
            ks = kap[small]
            acc = np.zeros_like(ks)
            for c in coeffs[::-1]:
                acc = acc * ks + c
            out[small] = acc * ks ** low
        return out
