"""Compiled per-point loops for the float evaluators (numba).

The series of :mod:`symsph.numeric` are truncated *per point*: a point with
``phi = 1e-3`` and ``K = 100`` needs a handful of terms, one at the Nyquist wave
a hundred.  That adaptivity is what makes the cost independent of ``N`` and
small, and it needs a compiled loop (vectorised NumPy would pay the worst case
for every point).  All coefficients come from the symbolic engine; these
functions only combine them.

Term kinds: 0 = 1, 1 = cos, 2 = sin, 3 = sin^2(./2).
"""

import math

import numpy as np
from numba import njit

EPS = np.finfo(np.float64).eps
SNAP = 8.0
TWO_PI = 2.0 * math.pi

POLY_ORDERS = 25          # B_k(x)/k! by its polynomial form for k < 25 (loses < 2 digits)
# B_i / i! for i = 0..24 (B_1 = -1/2)
_B_SCALED = np.array([float(__import__("fractions").Fraction(v)) for v in (
    "1", "-1/2", "1/12", "0", "-1/720", "0", "1/30240", "0", "-1/1209600", "0", "1/47900160", "0",
    "-691/1307674368000", "0", "1/74724249600", "0", "-3617/10670622842880000", "0",
    "43867/5109094217170944000", "0", "-174611/802857662698291200000", "0",
    "77683/14101100039391805440000", "0", "-236364091/1693824136731743669452800000")])
_FACT = np.array([float(math.factorial(i)) for i in range(171)])
_INV = np.array([0.0] + [1.0 / i for i in range(1, 400)])
NMAX = 160
# Fourier form B_k(x)/k! = -2 sum_n cos(2 pi n x - k pi/2) / (2 pi n)^k for k >= POLY_ORDERS:
# n <= 6 terms reach 1e-17.5 relative; (2 pi n)^-k is tabulated (no pow at run time)
_FOURIER_N = 6
_FOURIER_TERMS = np.array([_FOURIER_N] * POLY_ORDERS + [min(_FOURIER_N, int(math.ceil(10.0 ** (17.5 / k))) + 1)
                                                       for k in range(POLY_ORDERS, NMAX + 3)])
_INV_POW = np.array([[0.0] + [(2 * math.pi * n) ** (-k) for n in range(1, _FOURIER_N + 1)]
                     for k in range(NMAX + 3)])


@njit(cache=True)
def lattice_geometry(ph):
    """``(N, on_integer, inverse)`` for one spacing (8-ulp snapping to integer 1/phi)."""
    inv = 1.0 / ph
    n = np.rint(inv)
    if abs(inv - n) <= SNAP * EPS * inv:
        return int(n), True, n
    return int(math.floor(inv)), False, inv


@njit(cache=True)
def point_setup(Kv, ph, nu, modulus, pre_a, pre_s):
    """Per-point quantities shared by the series kernels: ``(N, on_integer, 1/phi, N mod
    modulus, omega = nu k h, theta = omega phi, prefactor A K^s)``."""
    N, on_int, inv = lattice_geometry(ph)
    omega = nu * TWO_PI / Kv
    return N, on_int, inv, N % modulus, omega, omega * ph, pre_a * Kv ** pre_s


@njit(cache=True)
def offset(p, s, N, on_integer, inv):
    """``x_b = ceil(b/phi) - b/phi`` for ``b = p/s`` (exact on integer lattices)."""
    if p == 0:
        return 0.0
    if on_integer:
        return ((-p * N) % s) / s
    t = p * inv / s
    r = np.rint(t)
    if abs(t - r) <= SNAP * EPS * max(t, 1.0):
        return 0.0
    return math.ceil(t) - t


@njit(cache=True, inline="always")
def _bernoulli_scaled(k, xpow, fourier_c, fourier_s):
    """``B_k(x)/k!``: polynomial form for small k, Fourier series above."""
    if k < POLY_ORDERS:
        acc = 0.0
        for i in range(k + 1):
            acc += _B_SCALED[i] * xpow[k - i]
        return acc
    acc = 0.0
    r = k % 4              # cos(2 pi n x - k pi/2)
    for nn in range(_FOURIER_TERMS[k], 0, -1):
        if r == 0:
            v = fourier_c[nn]
        elif r == 1:
            v = fourier_s[nn]
        elif r == 2:
            v = -fourier_c[nn]
        else:
            v = -fourier_s[nn]
        acc += v * _INV_POW[k, nn]
    return -2.0 * acc


@njit(cache=True, inline="always")
def _bernoulli_shift(k, xpow):
    """``(B_k(x) - B_k(0)) / k!`` without cancellation for small x (k < POLY_ORDERS)."""
    acc = 0.0
    for i in range(k):
        acc += _B_SCALED[i] * xpow[k - i]
    return acc


@njit(cache=True)
def _fourier_table(x, fc, fs):
    """``fc[n], fs[n] = cos, sin(2 pi n x)`` for ``n <= 6`` (angle addition)."""
    c1 = math.cos(TWO_PI * x)
    s1 = math.sin(TWO_PI * x)
    fc[0], fs[0] = 1.0, 0.0
    for jj in range(1, _FOURIER_N + 1):
        fc[jj] = fc[jj - 1] * c1 - fs[jj - 1] * s1
        fs[jj] = fs[jj - 1] * c1 + fc[jj - 1] * s1


@njit(cache=True, inline="always")
def _cycle(r, c, s):
    """``(c, -s, -c, s)[r]``: derivatives of cos (branches, not a runtime-indexed tuple)."""
    if r == 0:
        return c
    if r == 1:
        return -s
    if r == 2:
        return -c
    return s


@njit(cache=True, inline="always")
def _trig_derivative(kind, l, cy, sy, s2):
    """``T^(l)(y)`` (``s2 = sin^2(y/2)``); for cos the l = 0 value is ``-2 s2`` (split)."""
    if kind == 0:
        return 1.0 if l == 0 else 0.0
    r = l % 4
    if kind == 1:
        if l == 0:
            return -2.0 * s2
        return _cycle(r, cy, sy)
    if kind == 2:
        return _cycle(r, sy, -cy)
    if l == 0:
        return s2
    return -0.5 * _cycle(r, cy, sy)


# |B_k(x)|/k <= BOUND[k] for 0 <= x <= 1 (|B_k(x)| <= 2 zeta(k) k!/(2 pi)^k for k >= 2)
_BOUND = np.array([1.0, 0.5] + [2.0 * 1.645 * math.factorial(k - 1) / (2 * math.pi) ** k
                                for k in range(2, NMAX + 3)])


@njit(cache=True)
def lattice_correction(Ks, phis, kind, nu, pre_a, pre_s, bp_p, bp_s, jumps, m_top, jump_sums,
                       zf_tables, bern_tables, modulus, angle_den, out):
    """``D`` for every point: ``L = I + D - phi F(0+)/2`` (one term of one lattice sum).

    ``jumps[b, m] = [r^(m)]_b / m!``; ``m_top[b]`` is the highest nonzero ``m``;
    ``bern_tables[rho, b, k] = B_k(x_b)/k`` on integer lattices with ``N = rho (mod L)``;
    breakpoint angles ``omega b`` are generated from ``omega / (2 angle_den)`` by exact
    angle addition (breakpoints are multiples of ``1/angle_den``).
    """
    nb = bp_p.shape[0]
    mmax = jumps.shape[1]
    xpow = np.empty(POLY_ORDERS + 1)
    fc = np.empty(_FOURIER_N + 1)
    fs = np.empty(_FOURIER_N + 1)
    jh = np.empty(mmax)
    tl = np.empty(NMAX + 2)
    bcache = np.empty(NMAX + 2)
    have_tables = bern_tables.shape[0] > 0
    kt = bern_tables.shape[2] if have_tables else 0
    for i in range(Ks.shape[0]):
        Kv = Ks[i]
        ph = phis[i]
        N, on_int, inv, rho, omega, theta, A = point_setup(Kv, ph, nu, modulus, pre_a, pre_s)
        total = 0.0
        total_abs = 0.0
        zero_freq = 0.0
        tl[0] = 1.0
        tl_ready = 0
        # ratio bound of successive l-terms: (theta/2 pi) (m + l + 2)/(l + 1)
        r_theta = theta / TWO_PI
        half = omega / (2.0 * angle_den)
        ch = math.cos(half)
        sh = math.sin(half)
        for b in range(nb):
            M = m_top[b]
            if M < 0:
                continue
            origin = bp_p[b] == 0
            # y = omega b = 2 steps * half with steps = p * angle_den / s: angle addition
            steps = bp_p[b] * (angle_den // bp_s[b])
            c_half, s_half = 1.0, 0.0          # cos, sin(steps * half) = cos, sin(y/2)
            for st in range(steps):
                c_half, s_half = c_half * ch - s_half * sh, s_half * ch + c_half * sh
            s2 = s_half * s_half
            cy = 1.0 - 2.0 * s2
            sy = 2.0 * s_half * c_half
            x = offset(bp_p[b], bp_s[b], N, on_int, inv)
            use_table = on_int and have_tables
            k_ready = 0
            zero_freq_here = kind == 1 and not (on_int and zf_tables.shape[0] > 0)
            if not use_table or zero_freq_here:
                xpow[0] = 1.0
                for jj in range(1, POLY_ORDERS + 1):
                    xpow[jj] = xpow[jj - 1] * x * _INV[jj]
            fourier_ready = False
            pw = ph
            for m in range(M + 1):
                jh[m] = jumps[b, m] * pw      # [r^(m)] phi^(m+1) / m!
                pw *= ph
            # zero-frequency part of the cos kind (the '1' of cos = 1 - 2 sin^2)
            if zero_freq_here:
                for m in range(M + 1):
                    if jumps[b, m] != 0.0 and not (origin and m == 0):
                        if m + 1 < POLY_ORDERS:
                            bsh = _bernoulli_shift(m + 1, xpow)
                        else:               # b0 is taken as 0 in the jump-sum part for these k
                            if not fourier_ready:
                                _fourier_table(x, fc, fs)
                                fourier_ready = True
                            bsh = _bernoulli_scaled(m + 1, xpow, fc, fs)
                        zero_freq += jh[m] * bsh * _FACT[m + 1] / (m + 1)
            # at the origin (x = 0, y = 0) B_k(0) = 0 for odd k >= 3 and T^(l)(0) = 0 for l of the
            # other parity, so a column m vanishes identically unless m has parity (T) + 1:
            # the even extension of the kernel makes the origin contribute through odd jumps only
            parity = 0 if kind == 2 else 1
            series = 0.0
            absum = 0.0
            for m in range(M + 1):
                if jh[m] == 0.0:
                    continue
                if origin and m % 2 != parity:
                    continue
                l = 1 if (origin and m == 0) else 0
                while l < NMAX - m:
                    k = m + l + 1
                    # rigorous tail bound: |term(l')| <= |jh| tl[l'] BOUND[k'] * 2 and the ratio of
                    # successive bounds is r = r_theta (m + l + 2)/(l + 1); stop when r <= 1/2 and
                    # the bound is below 1e-19 of what has been summed
                    if l > tl_ready:
                        for ll in range(tl_ready + 1, l + 1):
                            tl[ll] = tl[ll - 1] * theta * _INV[ll]
                        tl_ready = l
                    bound = 2.0 * abs(jh[m]) * tl[l] * _BOUND[k]
                    if r_theta * (m + l + 2) <= 0.5 * (l + 1) and bound <= 1e-19 * (absum + total_abs):
                        break
                    if use_table and k < kt:
                        bk = bern_tables[rho, b, k]
                    else:
                        while k_ready < k:
                            k_ready += 1
                            if k_ready >= POLY_ORDERS and not fourier_ready:
                                _fourier_table(x, fc, fs)
                                fourier_ready = True
                            if k_ready >= kt or not use_table:
                                if use_table and k_ready < POLY_ORDERS:
                                    # table lookup ran out: need x powers after all
                                    xpow[0] = 1.0
                                    for jj in range(1, POLY_ORDERS + 1):
                                        xpow[jj] = xpow[jj - 1] * x * _INV[jj]
                                bcache[k_ready] = _bernoulli_scaled(k_ready, xpow, fc, fs) * _FACT[k_ready - 1]
                        bk = bcache[k]
                    t = _trig_derivative(kind, l, cy, sy, s2)
                    term = jh[m] * tl[l] * t * bk
                    series += term
                    absum += abs(term)
                    if kind == 0:
                        break
                    l += 1
            total += series
            total_abs += absum
        if kind == 1:
            if on_int and zf_tables.shape[0] > 0:
                pw = ph
                for m in range(zf_tables.shape[1]):
                    zero_freq += zf_tables[rho, m] * pw / _FACT[m]
                    pw *= ph
            else:
                pw = ph
                for m in range(jump_sums.shape[0]):
                    if m + 1 < POLY_ORDERS:
                        b0 = _B_SCALED[m + 1] * _FACT[m + 1] / (m + 1)
                    else:
                        b0 = 0.0
                    zero_freq += b0 * jump_sums[m] * pw / _FACT[m]
                    pw *= ph
            total += zero_freq
        out[i] = -A * total


@njit(cache=True)
def continuum_polynomial(Ks, kind, nu, pre_a, pre_s, taylor, parts_ends, parts_vals, parts_deg,
                         plain, kappa_switch, out):
    """``I = A int r T(nu kappa q) dq``: exact Taylor series below the switch, parts above.

    ``parts_ends[p] = (a, b)``, ``parts_vals[p, m] = (r^(m)(b), r^(m)(a))``.
    """
    for i in range(Ks.shape[0]):
        Kv = Ks[i]
        kap = TWO_PI / Kv
        A = pre_a * Kv ** pre_s
        if kap <= kappa_switch or kind == 0:
            acc = 0.0
            pw = 1.0
            absum = 0.0
            for p in range(taylor.shape[0]):
                c = taylor[p]
                if c != 0.0:
                    t = c * pw
                    acc += t
                    absum += abs(t)
                    if p > 6 and abs(t) <= 1e-19 * absum:
                        break
                pw *= kap
            out[i] = A * acc
            continue
        omega = nu * kap
        re = 0.0
        im = 0.0
        inv = 1.0 / omega
        for pc in range(parts_ends.shape[0]):
            for e in range(2):
                end = parts_ends[pc, 1 - e]       # e = 0: upper end b, e = 1: lower end a
                sign = 1.0 if e == 0 else -1.0
                cw = math.cos(omega * end)
                sw = math.sin(omega * end)
                power = inv
                for m in range(parts_deg[pc] + 1):
                    val = parts_vals[pc, m, e]
                    if val != 0.0:
                        c = sign * (1.0 if m % 2 == 0 else -1.0) * val * power
                        r = (m + 1) % 4                 # (-i)^(m+1): 1, -i, -1, i
                        if r == 0:
                            re += c * cw
                            im += c * sw
                        elif r == 1:
                            re += c * sw
                            im -= c * cw
                        elif r == 2:
                            re -= c * cw
                            im -= c * sw
                        else:
                            re -= c * sw
                            im += c * cw
                    power *= inv
        if kind == 1:
            val = re
        elif kind == 2:
            val = im
        else:
            val = 0.5 * plain - 0.5 * re
        out[i] = A * val


@njit(cache=True)
def series_in_kappa(Ks, low, coeffs, kappa_switch, out):
    """``sum_p c_p kappa^(low+p)`` where ``kappa <= kappa_switch`` (NaN elsewhere)."""
    for i in range(Ks.shape[0]):
        kap = TWO_PI / Ks[i]
        if kap > kappa_switch:
            out[i] = np.nan
            continue
        acc = 0.0
        absum = 0.0
        pw = 1.0
        for p in range(coeffs.shape[0]):
            t = coeffs[p] * pw
            acc += t
            absum += abs(t)
            if p > 6 and abs(t) <= 1e-19 * absum and t != 0.0:
                break
            pw *= kap
        out[i] = acc * kap ** low


@njit(cache=True)
def direct_sum_polynomial(Ks, phis, kind, nu, pre_a, pre_s, piece_ends, piece_coeffs, piece_deg, out):
    """``phi sum_{j=1}^{N} A T(nu k j dx) r(j phi)`` for small N (Horner in b - q)."""
    for i in range(Ks.shape[0]):
        Kv = Ks[i]
        ph = phis[i]
        N, on_int, inv = lattice_geometry(ph)
        if on_int:
            ph = 1.0 / N
        omega = nu * TWO_PI / Kv
        A = pre_a * Kv ** pre_s
        acc = 0.0
        for jj in range(1, N + 1):
            qq = jj * ph
            if on_int and jj == N:
                qq = 1.0                       # exactly the edge: outside [0, 1)
            for pc in range(piece_ends.shape[0]):
                a = piece_ends[pc, 0]
                b = piece_ends[pc, 1]
                if qq >= a and qq < b:
                    t = b - qq
                    v = 0.0
                    for c in range(piece_deg[pc] + 1):
                        v = v * t + piece_coeffs[pc, c]
                    y = omega * qq
                    if kind == 0:
                        tv = 1.0
                    elif kind == 1:
                        tv = math.cos(y)
                    elif kind == 2:
                        tv = math.sin(y)
                    else:
                        tv = math.sin(0.5 * y) ** 2
                    acc += tv * v
                    break
        out[i] = A * ph * acc


def derivative_polynomials(order):
    """Coefficients of ``P_i`` with ``d^i/dt^i u = P_i(u)``, ``u = 1/(e^t - 1)`` (``u' = -u - u^2``)."""
    rows = [[0.0, 1.0]]                          # P_0 = u
    for _ in range(order):
        p = rows[-1]
        dp = [k * p[k] for k in range(1, len(p))] + [0.0]      # P'(u) coefficients
        nxt = [0.0] * (len(p) + 1)
        for k, c in enumerate(dp):               # multiply by -(u + u^2)
            if c:
                nxt[k + 1] -= c
                nxt[k + 2] -= c
        rows.append(nxt)
    table = np.zeros((order + 1, order + 2))
    for i, r in enumerate(rows):
        table[i, :len(r)] = r[:order + 2]
    return table


@njit(cache=True)
def lattice_sum_eform(Ks, phis, kind, nu, pre_a, pre_s, bp_p, bp_s, jumps, m_top, origin_value,
                      plain, bern_tables, modulus, angle_den, pcoef, out):
    """The full lattice sum ``A phi sum_{j>=1} r(j phi) T(nu k j dx)`` for short waves.

    ``sum_j r(j phi) e^{i omega j phi} phi = -phi r(0) - sum_b e^{i omega b} sum_m
    phi^(m+1) [r^(m)]_b / m! E_{x_b}^(m)(i theta)`` with ``E_x(t) = e^{xt}/(e^t - 1)``:
    no continuum split, a finite sum in ``m`` (exact for polynomial pieces) and well
    conditioned for ``theta`` away from 0.  ``jumps[b, m] = [r^(m)]_b/m!``;
    ``pcoef[i]`` are the coefficients of ``P_i(u)``.
    """
    nb = bp_p.shape[0]
    mmax = jumps.shape[1]
    pu_re = np.empty(mmax + 1)
    pu_im = np.empty(mmax + 1)
    xpow = np.empty(POLY_ORDERS + 1)
    fc = np.empty(_FOURIER_N + 1)
    fs = np.empty(_FOURIER_N + 1)
    for i in range(Ks.shape[0]):
        Kv = Ks[i]
        ph = phis[i]
        N, on_int, inv, rho, omega, th, A = point_setup(Kv, ph, nu, modulus, pre_a, pre_s)
        # u = 1/(e^{i th} - 1) = -1/2 - (i/2) cot(th/2)
        ur = -0.5
        ui = -0.5 * math.cos(0.5 * th) / math.sin(0.5 * th)
        # P_i(u) for i = 0..mmax by Horner (complex)
        for d in range(mmax + 1):
            vr, vi = 0.0, 0.0
            for c in range(d + 1, -1, -1):
                vr, vi = vr * ur - vi * ui + pcoef[d, c], vr * ui + vi * ur
            pu_re[d] = vr
            pu_im[d] = vi
        exp_re, exp_im = 0.0, 0.0         # sum over breakpoints (complex)
        zero = 0.0                        # the nu = 0 part: sum_b sum_m ... B_{m+1}(x_b)/(m+1)
        for b in range(nb):
            M = m_top[b]
            if M < 0:
                continue
            x = offset(bp_p[b], bp_s[b], N, on_int, inv)
            y = omega * bp_p[b] / bp_s[b]
            cb, sb = math.cos(y), math.sin(y)
            cx, sx = math.cos(x * th), math.sin(x * th)
            acc_re, acc_im = 0.0, 0.0
            xpow_ready = False
            pw = ph
            for m in range(M + 1):
                jm = jumps[b, m] * pw              # [r^(m)] phi^(m+1) / m!
                pw *= ph
                if jm == 0.0:
                    continue
                # E^(m) = e^{x t} sum_i C(m, i) x^(m-i) P_i(u)
                er, ei = 0.0, 0.0
                xp = 1.0
                for ii in range(m, -1, -1):
                    cmb = _FACT[m] / (_FACT[ii] * _FACT[m - ii])
                    er += cmb * xp * pu_re[ii]
                    ei += cmb * xp * pu_im[ii]
                    xp *= x
                acc_re += jm * er
                acc_im += jm * ei
                if kind == 0 or kind == 3:
                    if on_int and bern_tables.shape[0] > 0 and m + 1 < bern_tables.shape[2]:
                        bk = bern_tables[rho, b, m + 1]
                    else:
                        if not xpow_ready:
                            xpow[0] = 1.0
                            for jj in range(1, POLY_ORDERS + 1):
                                xpow[jj] = xpow[jj - 1] * x * _INV[jj]
                            _fourier_table(x, fc, fs)
                            xpow_ready = True
                        bk = _bernoulli_scaled(m + 1, xpow, fc, fs) * _FACT[m]
                    zero += jm * bk
            # times e^{i x th} e^{i y}
            er2 = acc_re * cx - acc_im * sx
            ei2 = acc_re * sx + acc_im * cx
            exp_re += er2 * cb - ei2 * sb
            exp_im += er2 * sb + ei2 * cb
        # sum_{j>=1}: subtract the j = 0 point that the pieces include
        le_re = -ph * origin_value - exp_re
        le_im = -exp_im
        l0 = plain - ph * origin_value - zero
        if kind == 0:
            val = l0
        elif kind == 1:
            val = le_re
        elif kind == 2:
            val = le_im
        else:
            val = 0.5 * (l0 - le_re)
        out[i] = A * val


@njit(cache=True, inline="always")
def _int_power(x, s):
    """``x**s`` for integral ``s`` (the prefactors are K, K^2, ...) without pow()."""
    n = int(s)
    if n == s and 0 <= n <= 8:
        v = 1.0
        for _ in range(n):
            v *= x
        return v
    return x ** s


@njit(cache=True)
def lattice_correction_integer(Ks, phis, kind, nu, pre_a, pre_s, bp_p, bp_s, angle_den, C0, Cc, Cs,
                               col_top, col_nonzero, zf_tables, modulus, M_all, out):
    """``D`` on integer lattices from precomputed coefficient tables (the fast path).

    With ``1/phi = N`` every ``B_k(x_b)`` is a constant of ``N mod L``; the series
    collapses to ``sum_m phi^(m+1) [C0 T0 + cos y sum_l Cc theta^l + sin y sum_l Cs theta^l]``
    with ``Cc, Cs`` of shape ``(L, nb, M+1, LT)`` (signs of ``T^(l)`` folded in) and
    ``C0 = C[., ., m, 0]``.  ``col_top[rho, b]`` is the last nonzero column.
    """
    nb = bp_p.shape[0]
    LT = Cc.shape[3]
    for i in range(Ks.shape[0]):
        Kv = Ks[i]
        ph = phis[i]
        N = int(np.rint(1.0 / ph))
        rho = N % modulus
        omega = nu * TWO_PI / Kv
        theta = omega * ph
        A = pre_a * _int_power(Kv, pre_s)
        # series length: (theta/2 pi)^L C(M + L, L) <= 1e-18 (relative to each column's scale)
        r = theta / TWO_PI
        L = 1
        bound = r * (M_all + 1)
        while bound > 1e-18 and L < LT - 1:
            L += 1
            bound *= r * (M_all + L) / L
        if L >= LT - 1:
            out[i] = np.nan           # caller falls back to the general kernel
            continue
        half = omega / (2.0 * angle_den)
        ch = math.cos(half)
        sh = math.sin(half)
        total = 0.0
        for b in range(nb):
            top = col_top[rho, b]
            if top < 0:
                continue
            steps = bp_p[b] * (angle_den // bp_s[b])
            c_half, s_half = 1.0, 0.0
            for st in range(steps):
                c_half, s_half = c_half * ch - s_half * sh, s_half * ch + c_half * sh
            s2 = s_half * s_half
            cy = 1.0 - 2.0 * s2
            sy = 2.0 * s_half * c_half
            if kind == 0:
                t0 = 1.0
            elif kind == 1:
                t0 = -2.0 * s2
            elif kind == 2:
                t0 = sy
            else:
                t0 = s2
            acc = 0.0
            pw = ph
            for m in range(top + 1):
                if not col_nonzero[rho, b, m]:
                    pw *= ph
                    continue
                col = C0[rho, b, m] * t0
                if kind != 0:
                    sc = 0.0
                    ss = 0.0
                    for l in range(L, 0, -1):
                        sc = (sc + Cc[rho, b, m, l]) * theta
                        ss = (ss + Cs[rho, b, m, l]) * theta
                    col += cy * sc + sy * ss
                acc += pw * col
                pw *= ph
            total += acc
        if kind == 1 and zf_tables.shape[0] > 0:
            pw = ph
            for m in range(zf_tables.shape[1]):
                total += zf_tables[rho, m] * pw / _FACT[m]
                pw *= ph
        out[i] = -A * total
