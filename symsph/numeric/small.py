r"""Small integer lattices, ``1/phi = N <= N_SMALL``: where practical SPH lives (``h/dx`` of
1.2 to 2 in PySPH's convention is ``N = 2 ... 6``), a lattice sum has only ``N - 1`` terms,
and cheaper and more accurate forms than the Euler--Maclaurin series exist.

* Long waves (``theta = k dx <= 1/(nu_max N)``): the even series
  ``B = M - 1 = sum_k b_k theta^(2k)`` (``k >= -1``; ``b_{-1}`` is the direct form's lattice
  zeroth moment).  Its coefficients are exact: lattice moments ``sum_j r(j/N) j^n`` summed in
  rational arithmetic (mpmath at 60 digits for non-polynomial kernels) and combined through
  ``theta^2 M = E~(Lambda)`` (:class:`~symsph.numeric.trigpoly.LatticePolynomial`), so
  ``B`` has no cancellation: exact zeros stay zeros.
* Short waves, ``N <= N_SHORT``: direct sums over the ``N - 1`` neighbours (few terms, no
  cancellation worth the name).

The tables are plain arrays; the per-point loop is compiled (``symsph_small_lattice``).
"""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp

from ..core.symbols import phi, q

__all__ = ["SmallLattices", "N_SMALL", "N_SHORT", "SERIES_TERMS"]

#: integer lattices up to this use the exact long-wave series
N_SMALL = 16
#: ... and direct sums at short waves up to this: N - 1 terms whose rounding (angle-addition
#: recurrences, about N eps of the terms) stays near 1e-15 absolute; beyond, the E-form
N_SHORT = 16
#: terms of the series in theta^2 (|remainder| < 1e-19 of the sum for theta <= 1/(nu_max N))
SERIES_TERMS = 12
_DPS = 60
_KIND = {"one": 0, "cos": 1, "sin": 2, "sin2": 3}


def _trig0(kind, n):
    """``T^(n)(0)`` exactly (1, cos, sin, sin^2(y/2))."""
    if kind == "one":
        return Fraction(1 if n == 0 else 0)
    if kind == "cos":
        return Fraction((1, 0, -1, 0)[n % 4])
    if kind == "sin":
        return Fraction((0, 1, 0, -1)[n % 4])
    if n == 0:
        return Fraction(0)
    return Fraction((-1, 0, 1, 0)[n % 4], 2)


def _mp(value):
    value = sp.sympify(value)
    if value.is_Rational:
        return mpmath.mpf(int(value.p)) / int(value.q)
    c = complex(sp.N(value, _DPS + 5))
    return (
        mpmath.mpc(sp.N(sp.re(value), _DPS + 5), sp.N(sp.im(value), _DPS + 5))
        if c.imag
        else mpmath.mpf(sp.N(value, _DPS + 5))
    )


class SmallLattices:
    """Tables for every ``N <= n_max`` of one concrete multiplier (plain data, picklable)."""

    def __init__(self, cm, n_max=N_SMALL):
        from .trigpoly import LatticePolynomial

        lp = LatticePolynomial(cm)
        self.n_max = n_max
        self.nlam = len(lp.lambdas)
        self.nu_max = lp.max_nu
        series, switch = [], []
        term_first, term_lam, term_kind, term_nu, term_w, term_roff, term_count, rvals = [0], [], [], [], [], [], [], []
        mono_first, mono_c, mono_exp = [0], [], []
        with mpmath.workdps(_DPS):
            for N in range(1, n_max + 1):
                b, lams_terms = self._series(lp, cm, N)
                series.append(b)
                switch.append(1.0 / (self.nu_max * N))
                for lam_index, kind, nu, weight, values in lams_terms:
                    term_lam.append(lam_index)
                    term_kind.append(_KIND[kind])
                    term_nu.append(nu)
                    term_w.append((float(mpmath.re(weight)), float(mpmath.im(weight))))
                    term_roff.append(len(rvals))
                    term_count.append(len(values))
                    rvals.extend(values)
                term_first.append(len(term_lam))
                for exps, coeff in lp.poly.terms():
                    c = complex(sp.N(coeff.subs(phi, sp.Rational(1, N)), 20))
                    mono_c.append((c.real, c.imag))
                    mono_exp.append(tuple(exps))
                mono_first.append(len(mono_c))
        self.series = np.array(series)
        self.theta_switch = np.array(switch)
        self.term_first = np.array(term_first, dtype=np.int64)
        self.term_lam = np.array(term_lam, dtype=np.int64)
        self.term_kind = np.array(term_kind, dtype=np.int64)
        self.term_nu = np.array(term_nu, dtype=np.int64)
        self.term_w = np.array(term_w, dtype=float).reshape(-1, 2)
        self.term_roff = np.array(term_roff, dtype=np.int64)
        self.term_count = np.array(term_count, dtype=np.int64)
        self.rvals = np.array(rvals, dtype=float)
        self.mono_first = np.array(mono_first, dtype=np.int64)
        self.mono_c = np.array(mono_c, dtype=float).reshape(-1, 2)
        self.mono_exp = np.array(mono_exp, dtype=np.int64).reshape(-1, self.nlam)

    @staticmethod
    def _r_values(piece_exprs, N):
        """``r(j/N)`` for ``j = 1 .. N-1`` exactly (``Fraction``) or at 60 digits (mpmath)."""
        out = []
        for j in range(1, N):
            x = Fraction(j, N)
            for a, b, r in piece_exprs:
                if Fraction(int(a.p), int(a.q)) <= x < Fraction(int(b.p), int(b.q)):
                    if r.is_polynomial(q) and all(c.is_Rational for c in sp.Poly(r, q).all_coeffs()):
                        acc = Fraction(0)
                        for c in sp.Poly(r, q).all_coeffs():
                            acc = acc * x + Fraction(int(c.p), int(c.q))
                        out.append(acc)
                    else:
                        out.append(mpmath.mpf(sp.N(r.subs(q, sp.Rational(j, N)), _DPS + 5)))
                    break
            else:
                out.append(Fraction(0))
        return out

    def _series(self, lp, cm, N):
        """``[b_-1, b_0, ..., b_K]`` and the direct-sum terms ``(lambda, kind, nu, weight, r_j)``."""
        order = 2 * SERIES_TERMS + 4
        lam_series, terms = [], []
        for i, s in enumerate(cm.sums):
            total = [mpmath.mpc(0)] * (order + 1)
            for t in s.terms:
                c, s_ = t.prefactor_power()
                weight = _mp(c * (2 * sp.pi) ** s_ * sp.Rational(1, N) ** (s_ + 1))
                r = self._r_values(t.pieces, N)
                terms.append((i, t.kind, t.nu, weight, [float(v) for v in r]))
                for n in range(order + 1):
                    tn = _trig0(t.kind, n)
                    if tn == 0:
                        continue
                    moment = (
                        sum((v * j**n for j, v in enumerate(r, 1)), Fraction(0))
                        if all(isinstance(v, Fraction) for v in r)
                        else sum(v * j**n for j, v in enumerate(r, 1))
                    )
                    if isinstance(moment, Fraction):
                        moment = mpmath.mpf(moment.numerator) / moment.denominator
                    total[n] += (
                        weight
                        * mpmath.mpf(tn.numerator)
                        / tn.denominator
                        * mpmath.mpf(t.nu) ** n
                        / mpmath.factorial(n)
                        * moment
                    )
            lam_series.append(total)
        f = [mpmath.mpc(0)] * (order + 1)
        for exps, coeff in lp.poly.terms():
            term = [mpmath.mpc(0)] * (order + 1)
            term[0] = _mp(coeff.subs(phi, sp.Rational(1, N)))
            for lam, e in zip(lam_series, exps):
                for _ in range(e):
                    term = [sum(term[a] * lam[n - a] for a in range(n + 1)) for n in range(order + 1)]
            f = [x + y for x, y in zip(f, term)]
        # M = f / theta^2; B = M - 1; keep the even powers (f is even in theta)
        b = [f[0]] + [f[2 * k + 2] for k in range(SERIES_TERMS)]
        b[1] -= 1
        return [float(mpmath.re(v)) for v in b], terms
