r"""Fast, cancellation-free float evaluation of ``M(K, phi)`` and ``B = M - 1``.

Every lattice sum is ``L = I(kappa) + D(K, phi) - phi F(0+)/2``:

* ``I`` is the continuum integral.  For polynomial pieces: the exact Taylor
  series in ``kappa = 2 pi/K`` (exact moments) for ``kappa <= KAPPA_SWITCH`` and
  exact integration by parts above it.  Both are better than 2e-14 relative on
  either side of the switch (measured against 50-digit quadrature).
  Non-polynomial pieces (Gaussians, Brookshaw's ``w'/q`` away from the origin)
  use Gauss--Legendre between ``KAPPA_SWITCH`` and ``kappa_q`` and the
  asymptotic by-parts series beyond it.
* ``D`` is the lattice correction, the Euler--Maclaurin series
  ``-A sum_b sum_n B_{n+1}(x_b)/(n+1) phi^{n+1} sum_m C(n,m) [r^(m)]_b omega^(n-m) T^(n-m)(omega b)``,
  truncated per point by a compiled loop (:mod:`symsph._compiled`).  It converges
  for every resolvable wave (``k dx <= pi < 2 pi``) and is exact for polynomial
  pieces.  Non-polynomial pieces keep ``M_NONPOLY`` derivatives when
  ``N >= N_em`` (asymptotic error below 1e-17) and fall back to the direct sum
  below it.  Either way the cost per point does not grow with ``N``.
* For ``T = cos`` (the direct scheme) the zero-frequency part of ``D`` is
  ``K^2`` times a sum that can cancel exactly between breakpoints; on integer
  lattices it is taken from exact per-residue tables.

* At long waves (``omega = nu kappa <= OMEGA_LONG``), where every ``g_p = q^p r`` with
  ``t_p != 0`` in ``T(y) = sum_p t_p y^p`` is piecewise polynomial (the polynomial kernels,
  Brookshaw's ``w'/q`` times ``sin^2`` included), ``D`` is the moment series
  ``-A sum_p t_p omega^p sum_n phi^(n+1) sum_b B_{n+1}(x_b)/(n+1)! [g_p^(n)]_b``, exact for
  each ``p``.  Each power of ``omega`` is summed over the breakpoints before it meets floating
  point: exactly on integer lattices, and as exact sums at lattice or half-lattice reference
  offsets plus double-double shifted Bernoulli polynomials elsewhere.  The knots'
  cancellations (the lattice part of a ``_ho4`` kernel is ``1e-16`` of its terms at
  ``K = 1e8``) then cost no digits.

``B`` is ``(M_0 - 1) + [E(phi, I + D - phi F0/2) - E(0, I)]`` with the bracket
expanded symbolically, and ``M_0 - 1`` is taken from its exact Taylor series in
``kappa`` below the switch, so the cancellation between ``M`` and 1 never happens
in floating point.

Input policy: ``K`` and ``phi`` broadcast against each other and are converted to
float64.  ``phi`` outside ``(0, 1]``, ``K < 2 phi`` (no lattice wave is shorter
than ``2 dx``) and non-finite values raise :class:`~symsph.errors.DomainError`
with one line naming the first offending value: a sweep never returns NaN.

Which lattice a float ``phi`` means is decided by :mod:`symsph.core.geometry`.
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction

import numpy as np
import sympy as sp

from . import native as cc
from .small import N_SHORT, N_SMALL, SmallLattices
from .trigpoly import LatticePolynomial
from ..definitions._integrals import derivatives_at, integral_or_number
from ..core import bernoulli, validate
from ..core.errors import DomainError
from ..core.geometry import lattice_of, lattices, offsets as lattice_offsets
from ..core.symbols import K, kappa, phi, q

__all__ = ["Evaluator", "KAPPA_SWITCH"]

KAPPA_SWITCH = 4.0  # Taylor series below, integration by parts above (measured)
TAYLOR_TERMS = 48
M_NONPOLY = 30  # derivatives kept for non-polynomial pieces
N_DIRECT = 4  # M by direct summation for N <= N_DIRECT (exact zeros stay zero)
THETA_E = 2 * math.pi / 3  # short waves: closed E-form (or direct sums) above this k dx
N_SHORT_DIRECT = 8  # ... direct sums only for tiny N: at short waves a direct sum of
# N oscillating terms loses ~N eps |terms|/|M|, the E-form does not
OMEGA_LONG = 0.5  # long waves (omega = nu 2 pi/K below this): the moment series for D
P_LONG = 24  # ... its highest power of omega: (1/2)^24/24! ~ 1e-31 (tables: build cost)
N_DIRECT_MAX = 2_000_000  # longest direct sum a float evaluation does (singularities near the lattice)
_DIRECT_ELEMENTS = 4_000_000  # values held at once by a direct sum (points x terms)
_KIND = {"one": 0, "cos": 1, "sin": 2, "sin2": 3}
_EPS = np.finfo(float).eps


def _float(v):
    return float(sp.N(v, 30))


def _fraction(v):
    """A SymPy rational as a ``Fraction`` (exact arithmetic for the tables)."""
    v = sp.nsimplify(v) if not isinstance(v, sp.Rational) else v
    return Fraction(int(v.p), int(v.q))


def _offset(b, n):
    """``x_b = ceil(b n) - b n`` for an integer lattice ``1/phi = n`` (exact)."""
    t = Fraction(int(sp.Rational(b).p), int(sp.Rational(b).q)) * n
    return math.ceil(t) - t


_POLY_COEFFS = {}


def _polynomial_moment(r, a, b, p):
    """``int_a^b q^p r(q) dq`` exactly for a polynomial piece (``Fraction``)."""
    key = (r, a, b)
    if key not in _POLY_COEFFS:
        if len(_POLY_COEFFS) > 4096:
            _POLY_COEFFS.clear()
        _POLY_COEFFS[key] = (
            [_fraction(c) for c in sp.Poly(sp.expand(r), q).all_coeffs()[::-1]],
            _fraction(a),
            _fraction(b),
        )
    coeffs, fa, fb = _POLY_COEFFS[key]
    total = Fraction(0)
    for i, c in enumerate(coeffs):
        if c:
            n = p + i + 1
            total += c * (fb**n - fa**n) / n
    return total


# ---- per-term data ------------------------------------------------------------------------


class _TermData:
    """Floats derived once from one :class:`~symsph.asymptotics.ConcreteTerm`."""

    def __init__(self, term, modulus, continuum_only=False):
        self.kind, self.nu = term.kind, term.nu
        self.code = _KIND[term.kind]
        coeff, power = sp.sympify(term.prefactor).as_coeff_exponent(K)
        if coeff.has(K):
            raise ValueError(f"prefactor {term.prefactor} is not a power of K")
        self.prefactor_coeff, self.prefactor_power = coeff, int(power)
        self.pre_a, self.pre_s = _float(coeff), float(power)
        self.polynomial = term.polynomial
        self.pieces = term.pieces
        self.m_max = int(term.degree) if term.polynomial else M_NONPOLY
        self.breakpoints = tuple(term.breakpoints)
        self.taylor_exact = self._taylor(term)
        self.taylor = np.array([_float(c) for c in self.taylor_exact])
        self.singular_distance = self._singular_distance(term)
        self.piece_data = [(float(a), float(b), _piece_data(r, b)) for a, b, r in term.pieces]
        self._parts_data(term)
        if continuum_only:  # the continuum integral needs nothing else
            return
        jumps = term.jumps(self.m_max)
        bps = list(jumps)
        self.bp_p = np.array([int(sp.Rational(b).p) for b in bps], dtype=np.int64)
        self.bp_s = np.array([int(sp.Rational(b).q) for b in bps], dtype=np.int64)
        self.jumps = np.array([[_float(v) / math.factorial(m) for m, v in enumerate(jumps[b])] for b in bps])
        self.m_top = np.array(
            [max([m for m, v in enumerate(jumps[b]) if v != 0], default=-1) for b in bps], dtype=np.int64
        )
        self.jump_sums = np.array(
            [
                _float(sum(vals[m] for b, vals in jumps.items() if not (b == 0 and m == 0)))
                for m in range(self.m_max + 1)
            ]
        )
        self.zf_table = (
            self._zero_frequency_table(jumps, modulus) if term.kind == "cos" and term.polynomial else np.zeros((0, 0))
        )
        self.bern_table = self._bernoulli_table(bps, modulus)
        self.angle_den = int(np.lcm.reduce(self.bp_s)) if len(self.bp_s) else 1
        self.origin_r = _float(sp.sympify(term.origin_value))
        self._integer_tables(jumps, bps, modulus)
        self.pcoef = cc.derivative_polynomials(self.jumps.shape[1])
        self._direct_data(term)
        self._moment_data(term, bps, modulus)

    @property
    def piece_fns(self):
        """``[(a, b, f)]`` with ``f`` a NumPy function of ``q`` on each piece (built on first use)."""
        fns = self.__dict__.get("_piece_fns")
        if fns is None:
            fns = self.__dict__["_piece_fns"] = [(a, b, _piece_function(data)) for a, b, data in self.piece_data]
        return fns

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_piece_fns", None)
        return state

    @staticmethod
    def _zero_frequency_table(jumps, modulus):
        """``Z[rho, m] = sum_b [r^(m)]_b B_{m+1}(x_b)/(m+1)`` exactly for ``N = rho (mod L)``.

        On an integer lattice the offsets are rationals fixed by ``N mod L``; exact
        sums keep structural cancellations between breakpoints (which remove the
        ``K^2`` growth of the direct form for some residues) exact.
        """
        m_max = len(next(iter(jumps.values()))) - 1
        table = np.zeros((modulus, m_max + 1))
        exact = {b: [_fraction(v) for v in vals] for b, vals in jumps.items()}
        for rho in range(modulus):
            n = rho + modulus
            for m in range(m_max + 1):
                total = Fraction(0)
                for b, vals in exact.items():
                    if vals[m] == 0 or (b == 0 and m == 0):
                        continue
                    total += vals[m] * bernoulli.polynomial(m + 1, _offset(b, n)) / (m + 1)
                table[rho, m] = float(total)
        return table

    def _integer_tables(self, jumps, bps, modulus, LT=64):
        """``C[rho, b, m, l] = [r^(m)]_b/m! B_{m+l+1}(x_b)/(m+l+1)/l!`` split by ``T^(l)``.

        ``T^(l)(y) = a_l cos y + b_l sin y`` for ``l >= 1``; ``Cc = C a_l``, ``Cs = C b_l``.
        Only polynomial terms get tables (their series terminates in ``m``).
        """
        self.int_ready = self.polynomial
        nb, mm = len(bps), self.m_max + 1
        self.C0 = np.zeros((modulus, nb, mm))
        self.Cc = np.zeros((modulus, nb, mm, LT))
        self.Cs = np.zeros((modulus, nb, mm, LT))
        self.col_top = -np.ones((modulus, nb), dtype=np.int64)
        if not self.polynomial:
            self.int_ready = False
            self.col_nonzero = np.zeros((modulus, nb, mm), dtype=np.bool_)
            return
        cyc = {
            "cos": [(1, 0), (0, -1), (-1, 0), (0, 1)],
            "sin": [(0, 1), (1, 0), (0, -1), (-1, 0)],
            "sin2": [(-0.5, 0), (0, 0.5), (0.5, 0), (0, -0.5)],
            "one": [(0, 0)] * 4,
        }[self.kind]
        exact = {b: [_fraction(v) for v in jumps[b]] for b in bps}
        for rho in range(modulus):
            n = rho + modulus
            for ib, b in enumerate(bps):
                x = _offset(b, n)
                for m in range(mm):
                    jm = exact[b][m]
                    if jm == 0:
                        continue
                    for l in range(LT):
                        if b == 0 and m == 0 and l == 0:
                            continue
                        c = (
                            jm
                            / math.factorial(m)
                            * bernoulli.polynomial(m + l + 1, x)
                            / (m + l + 1)
                            / math.factorial(l)
                        )
                        if c == 0:
                            continue
                        cf = float(c)
                        if l == 0:
                            self.C0[rho, ib, m] = cf
                        else:
                            a_l, b_l = cyc[l % 4]
                            self.Cc[rho, ib, m, l] = cf * a_l
                            self.Cs[rho, ib, m, l] = cf * b_l
                        self.col_top[rho, ib] = max(self.col_top[rho, ib], m)
        self.col_nonzero = (self.C0 != 0) | np.any(self.Cc != 0, axis=3) | np.any(self.Cs != 0, axis=3)

    @staticmethod
    def _bernoulli_table(bps, modulus, k_max=64):
        """``T[rho, b, k] = B_k(x_b)/k`` on integer lattices (``x_b`` fixed by ``N mod L``)."""
        table = np.zeros((modulus, len(bps), k_max))
        for rho in range(modulus):
            n = rho + modulus
            for ib, b in enumerate(bps):
                x = _offset(b, n)
                for k in range(1, k_max):
                    table[rho, ib, k] = float(bernoulli.polynomial(k, x) / k)
        return table

    def _moment_data(self, term, bps, modulus):
        """Tables of the long-wave moment series of ``D`` (``symsph_moment_correction``).

        ``F = r T(omega q) = sum_p t_p omega^p g_p`` with ``g_p = q^p r``.  Where every ``g_p``
        with ``t_p != 0`` is a polynomial on each piece (polynomial ``r``, or Brookshaw's
        ``w'/q`` times ``sin^2``), Euler--Maclaurin is exact for each ``g_p``, and summing the
        breakpoints per power of ``omega`` first -- exactly, on integer lattices -- keeps the
        cancellations between breakpoints out of floating point: ``B`` stays relative to
        itself where it is far below the lattice terms (``_ho4`` kernels, knots on the lattice).
        """
        self.moment_ready = False
        p0, step = {"one": (0, 1), "cos": (0, 2), "sin": (1, 2), "sin2": (2, 2)}[self.kind]
        plist = [0] if self.kind == "one" else list(range(p0, P_LONG + 1, step))
        base = []  # exact coefficients of q^p0 r on each piece, lowest first
        for a, b, r in term.pieces:
            g = sp.cancel(sp.expand(q**p0 * r)) if r != 0 else sp.Integer(0)
            if not g.is_polynomial(q):
                return
            coeffs = sp.Poly(g, q).all_coeffs()[::-1] if g != 0 else [sp.Integer(0)]
            if not all(c.is_Rational for c in coeffs):
                return
            base.append((sp.Rational(a), sp.Rational(b), [Fraction(int(c.p), int(c.q)) for c in coeffs]))
        brs = [sp.Rational(b) for b in bps]
        nn = max(len(c) for _, _, c in base) + plist[-1] - p0
        if nn > cc.NMAX or len(brs) > 8:
            return

        def taylor_at(coeffs, x):
            """Taylor coefficients of ``sum_k c_k q^k`` about ``q = x`` (exact)."""
            out = [Fraction(0)] * len(coeffs)
            for k, c in enumerate(coeffs):
                if c:
                    power = Fraction(1)
                    for j in range(k, -1, -1):  # C(k, j) x^(k-j) t^j
                        out[j] += c * math.comb(k, j) * power
                        power *= x
            return out

        H = [[[Fraction(0)] * nn for _ in brs] for _ in plist]
        factorial = [math.factorial(n) for n in range(nn)]
        for a, b, coeffs in base:
            ends = []
            for x, sign in ((a, 1), (b, -1)):  # right limit at the left end, left limit at the right end
                fx = Fraction(int(x.p), int(x.q))
                ends.append((brs.index(x), sign, fx, taylor_at(coeffs, fx)))
            for ib, sign, fx, taylor in ends:
                shift = 0
                for ip, p in enumerate(plist):
                    while shift < p - p0:  # g_p = q^(p - p0) (q^p0 r): multiply by q = x + t
                        taylor = (
                            [fx * taylor[0]]
                            + [fx * taylor[j] + taylor[j - 1] for j in range(1, len(taylor))]
                            + [taylor[-1]]
                        )
                        shift += 1
                    for n in range(min(nn, len(taylor))):
                        if taylor[n]:
                            H[ip][ib][n] += sign * taylor[n] * factorial[n]
        for ip in range(len(plist)):
            H[ip][brs.index(0)][0] = Fraction(0)  # -phi F(0+)/2 is outside D (see L = I + D - phi F0/2)
        # max |B_k(x)|/k! on [0, 1]: 1/2 for k = 1, 2 zeta(k)/(2 pi)^k above
        bmax = [0.5] + [2.0 * float(sp.zeta(k)) / (2 * math.pi) ** k for k in range(2, nn + 2)]
        self.moment_plist = np.array(plist, dtype=np.int64)
        sign = {
            "one": lambda p: 1,
            "cos": lambda p: (-1) ** (p // 2),
            "sin": lambda p: (-1) ** ((p - 1) // 2),
            "sin2": lambda p: -((-1) ** (p // 2)) / 2,
        }[self.kind]
        self.moment_tsign = np.array([float(sign(p)) for p in plist])
        self.moment_H = np.array([[[cc.dd_pair(v) for v in row] for row in Hp] for Hp in H])
        self.moment_Jabs = np.array(
            [
                [sum(abs(float(H[ip][ib][n])) for ib in range(len(brs))) * bmax[n] for n in range(nn)]
                for ip in range(len(plist))
            ]
        )
        G = np.zeros((modulus, len(plist), nn))
        scaled = {}
        for rho in range(modulus):
            offsets = [_offset(b, rho + modulus) if b != 0 else Fraction(0) for b in brs]
            for x in offsets:
                for n in range(nn):
                    if (n + 1, x) not in scaled:
                        scaled[(n + 1, x)] = bernoulli.polynomial(n + 1, x) / math.factorial(n + 1)
            for ip in range(len(plist)):
                for n in range(nn):
                    total = sum(
                        (scaled[(n + 1, x)] * H[ip][ib][n] for ib, x in enumerate(offsets) if H[ip][ib][n]), Fraction(0)
                    )
                    G[rho, ip, n] = float(total)
        self.moment_G = G
        # exact sums at reference offsets: bit b of the pattern puts knot b at 1/2, else at 0
        # (patterns only for up to 5 breakpoints: 32 tables)
        n_pat = 2 ** len(brs) if len(brs) <= 5 else 1
        ref = {
            y: [bernoulli.polynomial(n + 1, y) / math.factorial(n + 1) for n in range(nn)]
            for y in (Fraction(0), Fraction(1, 2))
        }
        rng_p, rng_n, half, zero = range(len(plist)), range(nn), ref[Fraction(1, 2)], ref[Fraction(0)]
        exact = [
            [
                [sum((H[ip][ib][n] * zero[n] for ib in range(len(brs)) if H[ip][ib][n]), Fraction(0)) for n in rng_n]
                for ip in rng_p
            ]
        ]
        for pat in range(1, n_pat):  # pattern = a smaller one plus its lowest knot at 1/2
            ib = (pat & -pat).bit_length() - 1
            prev = exact[pat & (pat - 1)]
            exact.append(
                [
                    [prev[ip][n] + H[ip][ib][n] * (half[n] - zero[n]) if H[ip][ib][n] else prev[ip][n] for n in rng_n]
                    for ip in rng_p
                ]
            )
        self.moment_E0 = np.array([[[cc.dd_pair(v) for v in row] for row in tab] for tab in exact])
        self.moment_ready = True

    def _taylor(self, term):
        """Exact coefficients of ``int r T(nu kappa q) dq`` in powers of ``kappa``."""
        nu, coeffs = term.nu, []
        for p in range(TAYLOR_TERMS + 1):
            if self.kind == "one":
                c = 1 if p == 0 else 0
            elif self.kind == "cos":
                c = 0 if p % 2 else (-1) ** (p // 2) * sp.Rational(1, math.factorial(p))
            elif self.kind == "sin":
                c = 0 if p % 2 == 0 else (-1) ** ((p - 1) // 2) * sp.Rational(1, math.factorial(p))
            else:  # sin^2(y/2) = (1 - cos y)/2
                c = 0 if (p % 2 or p == 0) else (-1) ** (p // 2 + 1) * sp.Rational(1, 2 * math.factorial(p))
            moment = 0
            if c != 0 and term.polynomial:
                moment = sp.Rational(
                    sum((_polynomial_moment(r, a, b, p) for a, b, r in term.pieces if r != 0), Fraction(0))
                )
            elif c != 0:
                for a, b, r in term.pieces:
                    if r != 0:  # 40 digits where no closed form: the float series needs no more
                        moment += integral_or_number(q**p * r, a, b, dps=40, exact=False)
                if not term.polynomial:
                    moment = sp.Float(sp.N(moment, 40), 40)
            coeffs.append(sp.nsimplify(c * nu**p * moment) if term.polynomial else c * nu**p * moment)
        return coeffs

    @staticmethod
    def _singular_distance(term):
        """Distance from the pieces to the nearest complex singularity of ``r`` (1 if entire)."""
        if term.polynomial:
            return math.inf
        d = 1.0
        for a, b, r in term.pieces:
            # exponential factors (a Gaussian kernel) have no poles: the rest of the
            # denominator is the regularised term's polynomial
            den = sp.Mul(
                *[
                    f
                    for f in sp.Mul.make_args(sp.factor_terms(sp.denom(sp.together(r))))
                    if not (isinstance(f, sp.exp) or (isinstance(f, sp.Pow) and isinstance(f.base, sp.exp)))
                ]
            )
            if den.has(q) and den.is_polynomial(q):
                for root in sp.Poly(den, q).nroots():
                    re, im = float(sp.re(root)), float(sp.im(root))
                    d = min(d, math.hypot(max(float(a) - re, 0, re - float(b)), im))
        return d

    def _parts_data(self, term):
        """Endpoint derivatives for integration by parts (exact for polynomials, truncated otherwise)."""
        rows = [(a, b, r) for a, b, r in term.pieces if r != 0]
        deg = [sp.degree(r, q) if r.is_polynomial(q) else M_NONPOLY for _, _, r in rows]
        top = max(deg, default=0)
        self.parts_ends = np.array([[float(a), float(b)] for a, b, _ in rows]).reshape(-1, 2)
        self.parts_vals = np.zeros((len(rows), top + 1, 2))
        for i, (a, b, r) in enumerate(rows):
            upper = derivatives_at(r, b, deg[i])
            lower = derivatives_at(r, a, deg[i])
            for m in range(deg[i] + 1):
                self.parts_vals[i, m, 0] = _float(upper[m])
                self.parts_vals[i, m, 1] = _float(lower[m])
        self.parts_deg = np.array(deg, dtype=np.int64)
        self.plain = _float(sum(integral_or_number(r, a, b, dps=40) for a, b, r in rows)) if rows else 0.0
        # beyond kappa_q the asymptotic by-parts series of a non-polynomial piece is exact to ~1e-17
        self.kappa_q = math.inf if term.polynomial else max(40.0, 40.0 / max(self.singular_distance, 1e-3))

    def _direct_data(self, term):
        """Taylor coefficients about each piece's right end (Horner in ``b - q``)."""
        if not term.polynomial:
            return
        t = sp.Symbol("t")
        deg = [sp.degree(r, q) if r != 0 else 0 for _, _, r in term.pieces]
        self.direct_ends = np.array([[float(a), float(b)] for a, b, _ in term.pieces])
        self.direct_coeffs = np.zeros((len(term.pieces), max(deg) + 1))
        for i, (a, b, r) in enumerate(term.pieces):
            coeffs = sp.Poly(sp.expand(r.subs(q, b - t)), t).all_coeffs() if r != 0 else [0]
            self.direct_coeffs[i, : len(coeffs)] = [_float(c) for c in coeffs]
        self.direct_deg = np.array(
            [len(sp.Poly(sp.expand(r.subs(q, b - t)), t).all_coeffs()) - 1 if r != 0 else 0 for a, b, r in term.pieces],
            dtype=np.int64,
        )


def _piece_data(r, end):
    """Plain data for one piece: Taylor coefficients about ``end`` (polynomials, and numerator
    and denominator of rational functions) or the expression (anything else).

    Expanding about the piece's right end keeps a kernel's ``(1 - q)^n`` as exact zeros: in
    monomials, ``w'(q)/q`` near the support's end is a cancellation of O(1) coefficients down
    to ``(1 - q)^n`` (a single neighbour at ``q = 0.96`` lost 6 digits)."""
    t = sp.Symbol("t")

    def about_end(poly):
        return np.array([_float(c) for c in sp.Poly(sp.expand(poly.subs(q, end - t)), t).all_coeffs()])

    if r.is_polynomial(q):
        return ("poly", float(end), about_end(r))
    num, den = sp.fraction(sp.cancel(r))
    if num.is_polynomial(q) and den.is_polynomial(q) and not (num.free_symbols | den.free_symbols) - {q}:
        return ("rational", float(end), (about_end(num), about_end(den)))
    return ("expr", r, None)


def _piece_function(data):
    kind, a, b = data
    if kind == "poly":
        return lambda x: np.polyval(b, a - np.asarray(x, dtype=float))
    if kind == "rational":
        num, den = b
        return lambda x: (
            np.polyval(num, a - np.asarray(x, dtype=float)) / np.polyval(den, a - np.asarray(x, dtype=float))
        )
    return sp.lambdify(q, a, "numpy")


class _Polynomial:
    """A polynomial with float coefficients in the given symbols, evaluated monomial by
    monomial on arrays: plain data (picklable), no code generation."""

    def __init__(self, expr, symbols):
        poly = sp.Poly(sp.expand(expr), *symbols)
        self.terms = [(tuple(int(e) for e in exps), _float(c)) for exps, c in poly.terms()]

    def __call__(self, *args):
        total = 0.0
        for exps, c in self.terms:
            value = c
            for x, e in zip(args, exps):
                for _ in range(e):
                    value = value * x
            total = total + value
        shape = np.broadcast_shapes(*[np.shape(a) for a in args]) if args else ()
        return np.broadcast_to(np.asarray(total, dtype=float), shape)


def _trig(kind, y):
    if kind == "one":
        return np.ones_like(y)
    if kind == "cos":
        return np.cos(y)
    if kind == "sin":
        return np.sin(y)
    return np.sin(y / 2) ** 2


@functools.lru_cache(maxsize=256)
def _edge_function(text):
    """The float function of ``K`` of an edge value ``F(1-)`` (its ``srepr``)."""
    from sympy import parse_expr

    return sp.lambdify(K, parse_expr(text, local_dict=dict(vars(sp))), "numpy")


# ---- the evaluator ------------------------------------------------------------------------


class Evaluator:
    """Float64 evaluators of ``M`` and ``B = M - 1`` for one concrete multiplier.

    ``cm`` is a :class:`~symsph.asymptotics.ConcreteMultiplier`.
    """

    def __init__(self, cm, continuum_only=False):
        self.modulus = cm.residue_modulus
        self.continuum_only = continuum_only
        self.terms = [[_TermData(t, self.modulus, continuum_only) for t in s.terms] for s in cm.sums]
        self.breakpoints = cm.breakpoints
        # the offsets matrix has one column per breakpoint, in the terms' own order
        assert all(td.breakpoints == tuple(self.breakpoints) for ts in self.terms for td in ts)
        n = len(cm.sums)
        # F_i(1-): what a neighbour exactly at q = 1 adds with edge="include" (integer lattices)
        edges = [s.edge_value for s in cm.sums]
        self.has_edge = any(e != 0 for e in edges)
        # kept as expressions (a lambdified function does not pickle into the disk cache)
        self._edge_exprs = [sp.srepr(e) if e != 0 else None for e in edges]
        I_s = sp.symbols(f"I0:{n}")
        D_s = sp.symbols(f"D0:{n}")
        half_origin = [s.origin_value / 2 for s in cm.sums]
        full = cm.combination.subs({L: I + D - phi * h0 for L, I, D, h0 in zip(cm.symbols, I_s, D_s, half_origin)})
        m0 = cm.combination.subs(phi, 0).subs(dict(zip(cm.symbols, I_s)))
        args = (K, phi) + tuple(I_s) + tuple(D_s)
        self._M = _Polynomial(full, args)
        self._E = _Polynomial(cm.combination, (K, phi) + tuple(cm.symbols))
        self._M0 = _Polynomial(m0, (K,) + tuple(I_s))
        self._Bdiff = _Polynomial(full - m0, args)
        self._origin_half_fns = [_Polynomial(h0, (K,)) for h0 in half_origin]
        self._m0_low, self._m0_coeffs = self._m0_minus_one_series(I_s, m0)
        dists = [td.singular_distance for ts in self.terms for td in ts if not td.polynomial]
        # the series needs exp(-2 pi d N) below ~1e-19: N >= 7/d.  A regulariser's pole close
        # to the origin (Morris's 1e-4 h^2, r + 0.01 h^2) puts N_em in the thousands: direct
        # sums up to there (chunked), refused beyond N_DIRECT_MAX (DomainError at evaluation)
        self.N_em = max(16, int(math.ceil(7.0 / min(dists)))) if dists else 0
        # the E-form's asymptotic m-series for non-polynomial pieces needs kappa d >= 40
        self.N_short_nonpoly = int(math.ceil(40.0 / (THETA_E * min(dists)))) if dists else 0
        # small integer lattices: exact long-wave series and short direct sums (plain tables)
        self.small = SmallLattices(cm) if LatticePolynomial.supports(cm) else None
        # exact data needed only while building: not kept (the evaluator is cached on disk)
        for ts in self.terms:
            for td in ts:
                del td.taylor_exact, td.pieces, td.prefactor_coeff

    def _m0_minus_one_series(self, I_s, m0):
        """``(p_min, c)`` with ``M_0 - 1 = sum_p c_p kappa^(p_min + p)`` from exact coefficients.

        The coefficients stay exact until the constant term of ``M_0 - 1`` has
        cancelled, so the series has no cancellation at small ``kappa``.
        """
        series = []
        for ts in self.terms:
            total = 0
            for td in ts:
                scale = td.prefactor_coeff * (2 * sp.pi) ** td.prefactor_power
                total += sum(
                    scale * c * kappa ** (p - td.prefactor_power) for p, c in enumerate(td.taylor_exact) if c != 0
                )
            series.append(sp.expand(total))
        expr = sp.expand(m0.subs(K, 2 * sp.pi / kappa).subs(dict(zip(I_s, series))) - 1)
        by_power = {}
        for term in sp.Add.make_args(expr):
            c, p = term.as_coeff_exponent(kappa)
            by_power[int(p)] = by_power.get(int(p), 0) + c
        low = min(by_power)
        top = min(max(by_power), low + TAYLOR_TERMS)
        coeffs = [_float(by_power.get(p, 0)) for p in range(low, top + 1)]
        while len(coeffs) > 1 and coeffs[0] == 0.0:
            coeffs.pop(0)
            low += 1
        return low, np.array(coeffs)

    # -- continuum ------------------------------------------------------------------------
    def continuum(self, Kv):
        """``[I_i(kappa)]`` for each lattice sum (float arrays)."""
        Kv = np.ascontiguousarray(Kv, dtype=float)
        return [sum(self._term_continuum(td, Kv) for td in ts) for ts in self.terms]

    def _term_continuum(self, td, Kv):
        out = np.empty_like(Kv)
        if td.polynomial:
            cc.continuum_polynomial(
                Kv,
                td.code,
                td.nu,
                td.pre_a,
                td.pre_s,
                td.taylor,
                td.parts_ends,
                td.parts_vals,
                td.parts_deg,
                td.plain,
                KAPPA_SWITCH,
                out,
            )
            return out
        kap = 2 * np.pi / Kv
        small = kap <= KAPPA_SWITCH
        far = kap > td.kappa_q
        # Taylor below the switch and truncated integration by parts far out (same kernel)
        for mask, switch in ((small, np.inf), (far, 0.0)):
            if mask.any():
                sub = np.empty(int(mask.sum()))
                cc.continuum_polynomial(
                    Kv[mask],
                    td.code,
                    td.nu,
                    td.pre_a,
                    td.pre_s,
                    td.taylor,
                    td.parts_ends,
                    td.parts_vals,
                    td.parts_deg,
                    td.plain,
                    switch,
                    sub,
                )
                out[mask] = sub
        mid = ~small & ~far
        if mid.any():
            out[mid] = td.pre_a * Kv[mid] ** td.pre_s * self._quadrature(td, kap[mid])
        return out

    @staticmethod
    def _quadrature(td, kap):
        """Gauss--Legendre on each piece with nodes scaled to ``nu kappa`` (bounded: kappa <= kappa_q)."""
        out = np.zeros_like(kap)
        for a, b, f in td.piece_fns:
            n = int(48 + 0.8 * td.nu * float(np.max(kap)) * (b - a))
            x, wq = np.polynomial.legendre.leggauss(min(n, 1000))
            qs = 0.5 * (b - a) * x + 0.5 * (a + b)
            vals = np.broadcast_to(f(qs), qs.shape)
            y = td.nu * kap[:, None] * qs[None, :]
            out += 0.5 * (b - a) * (_trig(td.kind, y) * vals[None, :]) @ wq
        return out

    # -- lattice correction ---------------------------------------------------------------
    def _term_correction(self, td, Kv, ph):
        out = np.empty_like(Kv)
        if td.int_ready:
            _, on_int = self._integer_mask(ph)
            if on_int.any():
                sub = np.empty(int(on_int.sum()))
                _, _, rho, _ = self._geometry(ph[on_int])
                cc.lattice_correction_integer(
                    Kv[on_int],
                    ph[on_int],
                    rho,
                    td.code,
                    td.nu,
                    td.pre_a,
                    td.pre_s,
                    td.bp_p,
                    td.bp_s,
                    td.angle_den,
                    td.C0,
                    td.Cc,
                    td.Cs,
                    td.col_top,
                    td.col_nonzero,
                    td.zf_table,
                    td.m_max,
                    sub,
                )
                out[on_int] = sub
                rest = ~on_int | np.isnan(out)
                if not rest.any():
                    return out
                Kv, ph, mask = Kv[rest], ph[rest], rest
                tmp = np.empty_like(Kv)
                self._general_correction(td, Kv, ph, tmp)
                out[mask] = tmp
                return out
        self._general_correction(td, Kv, ph, out)
        return out

    def _general_correction(self, td, Kv, ph, out):
        _, on, rho, offs = self._geometry(ph)
        cc.lattice_correction(
            Kv,
            ph,
            on,
            rho,
            offs,
            td.code,
            td.nu,
            td.pre_a,
            td.pre_s,
            td.bp_p,
            td.bp_s,
            td.jumps,
            td.m_top,
            td.jump_sums,
            td.zf_table,
            td.bern_table,
            td.angle_den,
            out,
        )

    def _direct_sum(self, ts, Kv, ph, N):
        """``phi sum_{j=1}^{N} F(j phi)`` by direct summation (small ``N`` only)."""
        total = np.zeros(ph.shape)
        polynomial = [td for td in ts if td.polynomial]
        for td in polynomial:
            out = np.empty_like(ph)
            Ng, on, _, _ = self._geometry(ph)
            cc.direct_sum_polynomial(
                Kv, ph, Ng, on, td.code, td.nu, td.pre_a, td.pre_s, td.direct_ends, td.direct_coeffs, td.direct_deg, out
            )
            total += out
        rest = [td for td in ts if not td.polynomial]
        if rest and N.size:
            n_max = int(N.max())
            if n_max > N_DIRECT_MAX:
                raise DomainError(
                    f"the float evaluator would need direct sums of {n_max} terms at phi = "
                    f"{float(ph[np.argmax(N)]):.3g} (a singularity {1 / self.N_em * 7:.2g} h from the "
                    f"lattice: the series needs N >= {self.N_em}); use precision= for this point"
                )
            rows = max(1, _DIRECT_ELEMENTS // max(n_max, 1))
            if ph.size > rows:  # bounded memory: points in chunks
                for start in range(0, ph.size, rows):
                    sl = slice(start, start + rows)
                    total[sl] += self._direct_rest(rest, Kv[sl], ph[sl], N[sl])
                return total
            total += self._direct_rest(rest, Kv, ph, N)
        return total

    def _direct_rest(self, rest, Kv, ph, N):
        """The non-polynomial terms' direct sums (``len(ph) x max(N)`` values at once)."""
        total = np.zeros(ph.shape)
        if rest:
            n_max = int(N.max()) if N.size else 0
            jj = np.arange(1, n_max + 1, dtype=float)
            exact_phi = np.where(N > 0, 1.0 / np.maximum(N, 1), ph)
            _, on_int = self._integer_mask(ph)
            phe = np.where(on_int, exact_phi, ph)
            qs = phe[:, None] * jj[None, :]
            qs = np.where(on_int[:, None] & (jj[None, :] == N[:, None]), 1.0, qs)
            valid = jj[None, :] <= N[:, None]
            kap = (2 * np.pi / Kv)[:, None]
            for td in rest:
                vals = np.zeros_like(qs)
                for a, b, f in td.piece_fns:
                    mask = valid & (qs >= a) & (qs < b)
                    if mask.any():
                        vals[mask] = np.broadcast_to(f(qs[mask]), qs[mask].shape)
                trig = _trig(td.kind, td.nu * kap * qs)
                total = total + td.pre_a * Kv**td.pre_s * phe * np.sum(trig * vals, axis=1)
        return total

    @staticmethod
    def _integer_mask(ph):
        N, on_int, _ = lattices(ph)
        return N, on_int

    def _geometry(self, ph):
        """``(N, on_integer (uint8), N mod L, offsets[point, breakpoint])`` from
        :mod:`symsph.core.geometry` (the one copy of the lattice rule)."""
        N, on, offs = lattice_offsets(ph, self.breakpoints)
        matrix = (
            np.stack([offs[b] for b in self.breakpoints], axis=-1) if self.breakpoints else np.zeros(ph.shape + (0,))
        )
        return N, on.astype(np.uint8), N % self.modulus, np.ascontiguousarray(matrix)

    def _lattice_N(self, ph):
        return lattices(ph)[0]

    def _edge_terms(self, Kv, ph):
        """``[phi F_i(1-)]`` on integer lattices (0 elsewhere): the edge neighbour's share of
        each lattice sum under ``edge="include"``."""
        N, on, _ = lattices(ph)
        ph_exact = np.where(on, 1.0 / np.maximum(N, 1), ph)
        out = []
        for text in self._edge_exprs:
            if text is None:
                out.append(np.zeros_like(ph))
            else:
                out.append(np.where(on, ph_exact * np.broadcast_to(_edge_function(text)(Kv), Kv.shape), 0.0))
        return out

    def _parts(self, Kv, ph, edge="exclude"):
        """``(I_i, D_i, short, L_i)`` with ``L_i = I_i + D_i - phi F_i(0+)/2``.

        Regions (per point): ``k dx <= THETA_E``: Euler--Maclaurin series (or, for
        non-polynomial pieces with ``N < N_em``, the direct sum).  Shorter waves
        (``short``): the lattice sums ``L_i`` themselves, by direct summation for small
        ``N`` and by the closed E-form otherwise; there ``M = E(phi, L)`` is used as is
        (``M`` is far from 1, and rebuilding it as ``I + (L - I)`` would lose digits
        when ``|I| >> |M|``).
        """
        I = self.continuum(Kv)
        N = self._lattice_N(ph)
        short = 2 * np.pi * ph / Kv > THETA_E
        D, L_short = [], []
        for i, ts in enumerate(self.terms):
            polynomial = all(td.polynomial for td in ts)
            d = np.full_like(ph, np.nan)
            longwave = np.zeros_like(short)
            if all(getattr(td, "moment_ready", False) for td in ts):
                longwave = 2 * np.pi * max(td.nu for td in ts) / Kv <= OMEGA_LONG
                if longwave.any():
                    d[longwave] = sum(self._term_moment(td, Kv[longwave], ph[longwave]) for td in ts)
            small_n = (N < self.N_em) & ~short & ~longwave if not polynomial else np.zeros_like(short)
            series = ~short & ~small_n & ~longwave
            if series.any():
                d[series] = sum(self._term_correction(td, Kv[series], ph[series]) for td in ts)
            if small_n.any():
                half = np.broadcast_to(self._origin_half_fns[i](Kv[small_n]), (int(small_n.sum()),))
                L = self._direct_sum(ts, Kv[small_n], ph[small_n], N[small_n])
                d[small_n] = L - I[i][small_n] + ph[small_n] * half
            D.append(d)
            Ls = np.full_like(ph, np.nan)
            if short.any():
                n_direct = N_SHORT_DIRECT if polynomial else max(N_SHORT_DIRECT, self.N_short_nonpoly)
                direct = short & (N <= n_direct)
                eform = short & ~direct
                if direct.any():
                    Ls[direct] = self._direct_sum(ts, Kv[direct], ph[direct], N[direct])
                if eform.any():
                    Ls[eform] = sum(self._term_eform(td, Kv[eform], ph[eform]) for td in ts)
            L_short.append(Ls)
        if edge == "include" and self.has_edge:
            for i, e in enumerate(self._edge_terms(Kv, ph)):
                D[i] = D[i] + e
                L_short[i] = L_short[i] + e
        return I, D, short, L_short

    def _term_moment(self, td, Kv, ph):
        out = np.empty_like(Kv)
        N, on, rho, offs = self._geometry(ph)
        # a spacing snapped to an integer lattice is 1/N (rounded once), not the float's own value
        ph = np.where(on.astype(bool), 1.0 / np.maximum(N, 1), ph)
        cc.moment_correction(
            Kv,
            ph,
            on,
            rho,
            offs,
            td.nu,
            td.pre_a,
            td.pre_s,
            td.moment_plist,
            td.moment_tsign,
            td.bp_p,
            td.bp_s,
            td.moment_H,
            td.moment_E0,
            td.moment_Jabs,
            td.moment_G,
            out,
        )
        return out

    def _term_eform(self, td, Kv, ph):
        out = np.empty_like(Kv)
        _, on, rho, offs = self._geometry(ph)
        cc.lattice_sum_eform(
            Kv,
            ph,
            on,
            rho,
            offs,
            td.code,
            td.nu,
            td.pre_a,
            td.pre_s,
            td.bp_p,
            td.bp_s,
            td.jumps,
            td.m_top,
            td.origin_r,
            td.plain,
            td.bern_table,
            td.pcoef,
            out,
        )
        return out

    # -- public ---------------------------------------------------------------------------
    def _flat(self, K_in, phi_in):
        if self.continuum_only:
            raise RuntimeError("this evaluator was built for the continuum limit only")
        Kv, ph = validate.resolution(K_in, phi_in)
        return Kv.shape, np.ascontiguousarray(Kv.ravel()), np.ascontiguousarray(ph.ravel())

    def _small(self, Kf, pf):
        """``(mask, M, B)`` for the points on small integer lattices (:mod:`symsph.numeric.small`):
        long waves for ``N <= N_SMALL``, every wave for ``N <= N_SHORT``; ``None`` if none.
        One spacing for all points (a sweep over ``K``) is the fast path: one compiled pass."""
        if self.small is None:
            return None
        lo, hi = float(pf.min()), float(pf.max())
        if lo == hi:
            lat = lattice_of(lo)
            if not (lat.on_integer and lat.N <= N_SMALL):
                return None
            M, B = np.empty_like(Kf), np.empty_like(Kf)
            cc.small_lattice(Kf, np.array([1.0 / lat.N]), np.array([lat.N - 1]), self.small, N_SHORT - 1, M, B)
            mask = ~np.isnan(M)
            return mask, M[mask] if not mask.all() else M, B[mask] if not mask.all() else B
        if hi < 1.0 / (N_SMALL + 1):
            return None
        N, on, _ = lattices(pf)
        mask = on & (N <= N_SMALL)
        if not mask.any():
            return None
        Ns = N[mask]
        M, B = np.empty(Ns.size), np.empty(Ns.size)
        cc.small_lattice(Kf[mask], 1.0 / Ns, Ns - 1, self.small, N_SHORT - 1, M, B)
        good = ~np.isnan(M)
        full = np.zeros_like(mask)
        full[np.flatnonzero(mask)[good]] = True
        return full, M[good], B[good]

    def multiplier(self, K_in, phi_in, edge="exclude"):
        """``M(K, phi)`` (float64, broadcasting).  ``edge``: whether a neighbour exactly at
        ``q = 1`` (integer ``1/phi``) interacts with the kernel's inside limits
        (``"include"``) or not (``"exclude"``, the half-open support)."""
        shape, Kf, pf = self._flat(K_in, phi_in)
        if edge == "include" and self.has_edge:
            return self._multiplier_flat(Kf, pf, edge=edge).reshape(shape)
        small = self._small(Kf, pf)
        if small is None:
            return self._multiplier_flat(Kf, pf).reshape(shape)
        mask, M_small, _ = small
        if mask.all():
            return M_small.reshape(shape)
        M = np.empty_like(Kf)
        M[mask] = M_small
        rest = ~mask
        M[rest] = self._multiplier_flat(Kf[rest], pf[rest])
        return M.reshape(shape)

    def error(self, K_in, phi_in, edge="exclude"):
        """``B = M - 1`` computed without cancellation between ``M`` and 1 (``edge`` as in
        :meth:`multiplier`)."""
        shape, Kf, pf = self._flat(K_in, phi_in)
        if edge == "include" and self.has_edge:
            return self._error_flat(Kf, pf, edge=edge).reshape(shape)
        small = self._small(Kf, pf)
        if small is None:
            return self._error_flat(Kf, pf).reshape(shape)
        mask, _, B_small = small
        if mask.all():
            return B_small.reshape(shape)
        B = np.empty_like(Kf)
        B[mask] = B_small
        rest = ~mask
        B[rest] = self._error_flat(Kf[rest], pf[rest])
        return B.reshape(shape)

    def _multiplier_flat(self, Kf, pf, parts=None, edge="exclude"):
        I, D, short, L_short = self._parts(Kf, pf, edge) if parts is None else parts
        M = np.empty_like(Kf)
        long_ = ~short
        if long_.any():
            M[long_] = np.broadcast_to(
                self._M(Kf[long_], pf[long_], *[a[long_] for a in I], *[a[long_] for a in D]), (int(long_.sum()),)
            )
        if short.any():
            M[short] = np.broadcast_to(self._E(Kf[short], pf[short], *[a[short] for a in L_short]), (int(short.sum()),))
        N = self._lattice_N(pf)
        few = (N <= N_DIRECT) & long_
        if few.any():
            L = [self._direct_sum(ts, Kf[few], pf[few], N[few]) for ts in self.terms]
            if edge == "include" and self.has_edge:
                L = [x + e for x, e in zip(L, self._edge_terms(Kf[few], pf[few]))]
            M[few] = np.broadcast_to(self._E(Kf[few], pf[few], *L), (int(few.sum()),))
        return M

    def _error_flat(self, Kf, pf, edge="exclude"):
        parts = self._parts(Kf, pf, edge)
        I, D, short, L_short = parts
        B = np.empty_like(Kf)
        long_ = ~short
        if long_.any():
            Il = [a[long_] for a in I]
            B[long_] = self.continuum_minus_one(Kf[long_], Il) + np.broadcast_to(
                self._Bdiff(Kf[long_], pf[long_], *Il, *[a[long_] for a in D]), (int(long_.sum()),)
            )
        if short.any():  # short waves: M is far from 1, so M - 1 loses nothing
            B[short] = self._multiplier_flat(Kf[short], pf[short], edge=edge) - 1.0
        return B

    def continuum_minus_one(self, Kv, I=None):
        """``M_0(K) - 1`` (exact Taylor series where ``kappa`` is small)."""
        Kv = np.ascontiguousarray(np.atleast_1d(np.asarray(Kv, dtype=float)))
        out = np.empty_like(Kv)
        cc.series_in_kappa(Kv, self._m0_low, self._m0_coeffs, KAPPA_SWITCH, out)
        rest = np.isnan(out)
        if rest.any():
            I = self.continuum(Kv) if I is None else I
            out[rest] = np.broadcast_to(self._M0(Kv, *I), Kv.shape)[rest] - 1.0
        return out
