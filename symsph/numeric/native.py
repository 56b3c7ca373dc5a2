"""The compiled kernels (``_kernels.c``): loading, tables, typed wrappers.

The C library is built by ``pip install`` (``setup.py``) next to this file.  In a source
checkout without that build it is compiled on first use with the system C compiler into
a per-user folder, keyed by the hash of the source, so an edit rebuilds it and nothing
stale is ever loaded.  Loading it costs a millisecond; there is no JIT.

The wrappers take NumPy arrays, check their dtype and contiguity once, and pass pointers.
Per-point lattice geometry (``N mod L``, integer flag, offsets ``x_b``) is computed by
:mod:`symsph.core.geometry` and passed in, so the snapping rule has one copy.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.machinery
import math
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..core.errors import SymsphError

__all__ = [
    "library",
    "lattice_correction",
    "continuum_polynomial",
    "series_in_kappa",
    "direct_sum_polynomial",
    "lattice_sum_eform",
    "lattice_correction_integer",
    "moment_correction",
    "small_lattice",
    "folded_sin2",
    "folded_sin",
    "folded_multiplier",
    "FOLD_MAX",
    "derivative_polynomials",
    "POLY_ORDERS",
    "NMAX",
    "COMPILE_FLAGS",
]

POLY_ORDERS = 25
#: the longest sum of the axes' lengths the folded C sums take (``FOLD_MAX`` in ``_kernels.c``)
FOLD_MAX = 4096
NMAX = 160
FOURIER_N = 6
#: no fused multiply-add contraction: results must not depend on the build
COMPILE_FLAGS = ["-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC"]

_HERE = Path(__file__).resolve().parent
_SOURCE = _HERE / "_kernels.c"
_lib = None

_D = ctypes.POINTER(ctypes.c_double)
_I = ctypes.POINTER(ctypes.c_int64)
_U = ctypes.POINTER(ctypes.c_uint8)
_i64, _int, _dbl = ctypes.c_int64, ctypes.c_int, ctypes.c_double

_SIGNATURES = {
    "symsph_init_tables": [_D, _D, _D, _I, _D, _D],
    "symsph_lattice_correction": [
        _i64,
        _D,
        _D,
        _U,
        _I,
        _D,
        _int,
        _dbl,
        _dbl,
        _dbl,
        _i64,
        _I,
        _i64,
        _D,
        _I,
        _D,
        _i64,
        _i64,
        _D,
        _i64,
        _i64,
        _D,
        _i64,
        _I,
        _D,
    ],
    "symsph_continuum_polynomial": [_i64, _D, _int, _dbl, _dbl, _dbl, _i64, _D, _i64, _D, _i64, _D, _I, _dbl, _dbl, _D],
    "symsph_series_in_kappa": [_i64, _D, _i64, _i64, _D, _dbl, _D],
    "symsph_direct_sum_polynomial": [_i64, _D, _D, _I, _U, _int, _dbl, _dbl, _dbl, _i64, _D, _i64, _D, _I, _D],
    "symsph_lattice_sum_eform": [
        _i64,
        _D,
        _D,
        _U,
        _I,
        _D,
        _int,
        _dbl,
        _dbl,
        _dbl,
        _i64,
        _I,
        _I,
        _i64,
        _D,
        _I,
        _dbl,
        _dbl,
        _i64,
        _i64,
        _D,
        _i64,
        _D,
        _D,
    ],
    "symsph_lattice_correction_integer": [
        _i64,
        _D,
        _D,
        _I,
        _int,
        _dbl,
        _dbl,
        _dbl,
        _i64,
        _I,
        _I,
        _i64,
        _i64,
        _i64,
        _D,
        _D,
        _D,
        _I,
        _U,
        _i64,
        _i64,
        _D,
        _i64,
        _D,
    ],
    "symsph_moment_correction": [
        _i64,
        _D,
        _D,
        _U,
        _I,
        _D,
        _dbl,
        _dbl,
        _dbl,
        _i64,
        _I,
        _D,
        _i64,
        _I,
        _I,
        _i64,
        _D,
        _i64,
        _D,
        _D,
        _i64,
        _D,
        _D,
        _D,
    ],
    "symsph_folded_sin2": [_i64, _i64, _D, _i64, _I, _D, _I, _D],
    "symsph_folded_sin": [_i64, _i64, _D, _i64, _I, _D, _I, _D],
    "symsph_folded_multiplier": [
        _i64,
        _i64,
        _D,
        _D,
        _i64,
        _i64,
        _D,
        _dbl,
        _D,
        _i64,
        _dbl,
        _dbl,
        _dbl,
        _i64,
        _I,
        _D,
        _I,
        _D,
    ],
    "symsph_small_lattice": [
        _i64,
        _D,
        _D,
        _I,
        _i64,
        _i64,
        _i64,
        _D,
        _D,
        _I,
        _I,
        _I,
        _I,
        _D,
        _I,
        _I,
        _D,
        _i64,
        _I,
        _D,
        _I,
        _D,
        _D,
    ],
}


def _prebuilt():
    """The library built by ``pip install``: next to this file, or -- when this is a source
    checkout imported from its own folder -- in an installed copy built from the same source."""
    source = _SOURCE.read_bytes()
    folders = [_HERE] + [Path(p) / "symsph" / "numeric" for p in sys.path if p and Path(p).is_dir()]
    for folder in folders:
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = folder / f"_kernels{suffix}"
            try:
                same = folder == _HERE or (folder / "_kernels.c").read_bytes() == source
            except OSError:
                same = False
            if path.exists() and same:
                return path
    return None


def _compiler():
    cc = os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc"
    cc = cc.split()[0]
    return shutil.which(cc) or shutil.which("cc") or shutil.which("gcc")


def _build_from_source():
    digest = hashlib.sha256(_SOURCE.read_bytes() + " ".join(COMPILE_FLAGS).encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / f"symsph-native-{os.getuid() if hasattr(os, 'getuid') else 0}"
    target = folder / f"_kernels-{digest}.so"
    if target.exists():
        return target
    cc = _compiler()
    if cc is None:
        raise SymsphError(
            "the compiled kernels are not built and no C compiler was found; "
            "install symsph with pip (which builds them) or install a C compiler"
        )
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".so")
    os.close(fd)
    try:
        proc = subprocess.run(
            [cc, *COMPILE_FLAGS, "-shared", "-o", tmp, str(_SOURCE), "-lm"], capture_output=True, text=True
        )
        if proc.returncode != 0:
            raise SymsphError(f"compiling {_SOURCE.name} failed: {proc.stderr.strip().splitlines()[-1:]}")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


def _tables():
    """Exact tables the kernels use: ``B_i/i!``, factorials, reciprocals, Fourier data, bounds."""
    from sympy import bernoulli

    b_scaled = []
    for i in range(POLY_ORDERS):
        b = Fraction(int(bernoulli(i).p), int(bernoulli(i).q))
        if i == 1:
            b = Fraction(-1, 2)  # B_1 = -1/2 (the convention of B_k(x) at x = 0)
        b_scaled.append(float(b / math.factorial(i)))
    fact = [float(math.factorial(i)) for i in range(171)]
    inv = [0.0] + [1.0 / i for i in range(1, 400)]
    fourier_terms = [FOURIER_N] * POLY_ORDERS + [
        min(FOURIER_N, int(math.ceil(10.0 ** (17.5 / k))) + 1) for k in range(POLY_ORDERS, NMAX + 3)
    ]
    inv_pow = [[0.0] + [(2 * math.pi * n) ** (-k) for n in range(1, FOURIER_N + 1)] for k in range(NMAX + 3)]
    # |B_k(x)|/k <= 2 zeta(k) (k-1)!/(2 pi)^k <= 2 * 1.645 (k-1)!/(2 pi)^k for k >= 2
    bound = [1.0, 0.5] + [2.0 * 1.645 * math.factorial(k - 1) / (2 * math.pi) ** k for k in range(2, NMAX + 3)]
    return (
        np.array(b_scaled),
        np.array(fact),
        np.array(inv),
        np.array(fourier_terms, dtype=np.int64),
        np.array(inv_pow).ravel(),
        np.array(bound),
    )


def library():
    """The loaded C library (built on first use in a bare source checkout)."""
    global _lib
    if _lib is None:
        path = _prebuilt() or _build_from_source()
        lib = ctypes.CDLL(str(path))
        for name, args in _SIGNATURES.items():
            fn = getattr(lib, name)
            fn.argtypes = args
            fn.restype = _RESTYPES.get(name)
        tables = _tables()
        lib.symsph_init_tables(*[_ptr(t) for t in tables])
        _lib = lib
    return _lib


#: the kernels that return a value (the others write into their output arrays)
_RESTYPES = {"symsph_folded_multiplier": ctypes.c_int64}


def _ptr(arr):
    if arr.dtype == np.float64:
        return arr.ctypes.data_as(_D)
    if arr.dtype == np.int64:
        return arr.ctypes.data_as(_I)
    if arr.dtype == np.uint8:
        return arr.ctypes.data_as(_U)
    raise TypeError(arr.dtype)


def _f(a):
    return np.ascontiguousarray(a, dtype=np.float64)


def _i(a):
    return np.ascontiguousarray(a, dtype=np.int64)


def _u(a):
    return np.ascontiguousarray(a, dtype=np.uint8)


def lattice_correction(
    Ks,
    phis,
    on_int,
    rho,
    offsets,
    kind,
    nu,
    pre_a,
    pre_s,
    bp_p,
    bp_s,
    jumps,
    m_top,
    jump_sums,
    zf_tables,
    bern_tables,
    angle_den,
    out,
):
    Ks, phis, on_int, rho, offsets = _f(Ks), _f(phis), _u(on_int), _i(rho), _f(offsets)
    jumps, m_top, jump_sums, zf, bern = _f(jumps), _i(m_top), _f(jump_sums), _f(zf_tables), _f(bern_tables)
    bp_p, bp_s = _i(bp_p), _i(bp_s)
    if jumps.shape[1] > 64:
        raise SymsphError("the lattice correction supports at most 64 jump orders")
    zf_rows, zf_cols = zf.shape if zf.size else (0, 0)
    bt_rows, kt = (bern.shape[0], bern.shape[2]) if bern.size else (0, 0)
    library().symsph_lattice_correction(
        Ks.size,
        _ptr(Ks),
        _ptr(phis),
        _ptr(on_int),
        _ptr(rho),
        _ptr(offsets),
        int(kind),
        float(nu),
        float(pre_a),
        float(pre_s),
        bp_p.size,
        _ptr(bp_p),
        jumps.shape[1],
        _ptr(jumps),
        _ptr(m_top),
        _ptr(jump_sums),
        zf_rows,
        zf_cols,
        _ptr(zf),
        bt_rows,
        kt,
        _ptr(bern),
        int(angle_den),
        _ptr(bp_s),
        _ptr(out),
    )


def continuum_polynomial(
    Ks, kind, nu, pre_a, pre_s, taylor, parts_ends, parts_vals, parts_deg, plain, kappa_switch, out
):
    Ks, taylor, ends, vals, deg = _f(Ks), _f(taylor), _f(parts_ends), _f(parts_vals), _i(parts_deg)
    pmax = vals.shape[1] if vals.ndim == 3 and vals.size else 1
    library().symsph_continuum_polynomial(
        Ks.size,
        _ptr(Ks),
        int(kind),
        float(nu),
        float(pre_a),
        float(pre_s),
        taylor.size,
        _ptr(taylor),
        ends.shape[0],
        _ptr(ends),
        pmax,
        _ptr(vals),
        _ptr(deg),
        float(plain),
        float(kappa_switch),
        _ptr(out),
    )


def series_in_kappa(Ks, low, coeffs, kappa_switch, out):
    Ks, coeffs = _f(Ks), _f(coeffs)
    library().symsph_series_in_kappa(
        Ks.size, _ptr(Ks), int(low), coeffs.size, _ptr(coeffs), float(kappa_switch), _ptr(out)
    )


def direct_sum_polynomial(Ks, phis, Ns, on_int, kind, nu, pre_a, pre_s, piece_ends, piece_coeffs, piece_deg, out):
    Ks, phis, Ns, on_int = _f(Ks), _f(phis), _i(Ns), _u(on_int)
    ends, coeffs, deg = _f(piece_ends), _f(piece_coeffs), _i(piece_deg)
    library().symsph_direct_sum_polynomial(
        Ks.size,
        _ptr(Ks),
        _ptr(phis),
        _ptr(Ns),
        _ptr(on_int),
        int(kind),
        float(nu),
        float(pre_a),
        float(pre_s),
        ends.shape[0],
        _ptr(ends),
        coeffs.shape[1],
        _ptr(coeffs),
        _ptr(deg),
        _ptr(out),
    )


def lattice_sum_eform(
    Ks,
    phis,
    on_int,
    rho,
    offsets,
    kind,
    nu,
    pre_a,
    pre_s,
    bp_p,
    bp_s,
    jumps,
    m_top,
    origin_value,
    plain,
    bern_tables,
    pcoef,
    out,
):
    Ks, phis, on_int, rho, offsets = _f(Ks), _f(phis), _u(on_int), _i(rho), _f(offsets)
    jumps, m_top, bern, pcoef = _f(jumps), _i(m_top), _f(bern_tables), _f(pcoef)
    bp_p, bp_s = _i(bp_p), _i(bp_s)
    if jumps.shape[1] > 65:
        raise SymsphError("the E-form supports at most 65 jump orders")
    bt_rows, kt = (bern.shape[0], bern.shape[2]) if bern.size else (0, 0)
    library().symsph_lattice_sum_eform(
        Ks.size,
        _ptr(Ks),
        _ptr(phis),
        _ptr(on_int),
        _ptr(rho),
        _ptr(offsets),
        int(kind),
        float(nu),
        float(pre_a),
        float(pre_s),
        bp_p.size,
        _ptr(bp_p),
        _ptr(bp_s),
        jumps.shape[1],
        _ptr(jumps),
        _ptr(m_top),
        float(origin_value),
        float(plain),
        bt_rows,
        kt,
        _ptr(bern),
        pcoef.shape[1],
        _ptr(pcoef),
        _ptr(out),
    )


def lattice_correction_integer(
    Ks,
    phis,
    rho,
    kind,
    nu,
    pre_a,
    pre_s,
    bp_p,
    bp_s,
    angle_den,
    C0,
    Cc,
    Cs,
    col_top,
    col_nonzero,
    zf_tables,
    M_all,
    out,
):
    Ks, phis, rho = _f(Ks), _f(phis), _i(rho)
    C0, Cc, Cs, col_top, col_nonzero, zf = _f(C0), _f(Cc), _f(Cs), _i(col_top), _u(col_nonzero), _f(zf_tables)
    bp_p, bp_s = _i(bp_p), _i(bp_s)
    zf_rows, zf_cols = zf.shape if zf.size else (0, 0)
    library().symsph_lattice_correction_integer(
        Ks.size,
        _ptr(Ks),
        _ptr(phis),
        _ptr(rho),
        int(kind),
        float(nu),
        float(pre_a),
        float(pre_s),
        bp_p.size,
        _ptr(bp_p),
        _ptr(bp_s),
        int(angle_den),
        C0.shape[2],
        Cc.shape[3],
        _ptr(C0),
        _ptr(Cc),
        _ptr(Cs),
        _ptr(col_top),
        _ptr(col_nonzero),
        zf_rows,
        zf_cols,
        _ptr(zf),
        int(M_all),
        _ptr(out),
    )


_DD = None


def dd_pair(value):
    """``(hi, lo)`` with ``hi + lo`` equal to the ``Fraction`` ``value`` to ~1e-32 relative."""
    hi = float(value)
    return hi, float(Fraction(value) - Fraction(hi))


def _dd_coefficients():
    """``B_j/j!`` and ``B_j(1/2)/j!`` (``j < POLY_ORDERS``) as double-double pairs, exactly rounded."""
    global _DD
    if _DD is None:
        from ..core import bernoulli

        rows = []
        for y in (Fraction(0), Fraction(1, 2)):
            rows.append([dd_pair(bernoulli.polynomial(j, y) / math.factorial(j)) for j in range(POLY_ORDERS)])
        _DD = np.ascontiguousarray(np.array(rows, dtype=np.float64))
    return _DD


def moment_correction(Ks, phis, on_int, rho, offsets, nu, pre_a, pre_s, plist, tsign, bp_p, bp_s, H, E0, Jabs, G, out):
    """Long-wave ``D`` from the moment series (jumps ``H[p, b, n]`` and their exact sums at
    reference offsets ``E0[pattern, p, n]`` as double-double pairs (last axis), bounds ``Jabs[p, n]``, integer-lattice sums ``G[rho, p, n]``; see
    ``symsph_moment_correction``)."""
    Ks, phis, on_int, rho, offsets = _f(Ks), _f(phis), _u(on_int), _i(rho), _f(offsets)
    plist, tsign, H, E0, Jabs, G = _i(plist), _f(tsign), _f(H), _f(E0), _f(Jabs), _f(G)
    bp_p, bp_s = _i(bp_p), _i(bp_s)
    if H.shape[2] > NMAX or H.shape[1] > 8 or H.shape[3] != 2 or E0.shape[3] != 2:
        raise SymsphError("the moment series supports at most 8 breakpoints and NMAX orders")
    library().symsph_moment_correction(
        Ks.size,
        _ptr(Ks),
        _ptr(phis),
        _ptr(on_int),
        _ptr(rho),
        _ptr(offsets),
        float(nu),
        float(pre_a),
        float(pre_s),
        plist.size,
        _ptr(plist),
        _ptr(tsign),
        H.shape[1],
        _ptr(bp_p),
        _ptr(bp_s),
        H.shape[2],
        _ptr(H),
        E0.shape[0],
        _ptr(E0),
        _ptr(Jabs),
        G.shape[0],
        _ptr(G),
        _ptr(_dd_coefficients()),
        _ptr(out),
    )


def small_lattice(Ks, phis, table, tables, direct_max_table, M_out, B_out):
    """``M`` and ``B`` on small integer lattices from :class:`~symsph.numeric.small.SmallLattices`
    (``phis`` and ``table`` of length 1: one lattice for all points).  NaN where the point is a
    short wave on a lattice above ``direct_max_table``."""
    Ks, phis, table = _f(Ks), _f(phis), _i(table)
    t = tables
    library().symsph_small_lattice(
        Ks.size,
        _ptr(Ks),
        _ptr(phis),
        _ptr(table),
        int(phis.size == 1),
        int(direct_max_table),
        t.series.shape[1],
        _ptr(t.series),
        _ptr(t.theta_switch),
        _ptr(t.term_first),
        _ptr(t.term_lam),
        _ptr(t.term_kind),
        _ptr(t.term_nu),
        _ptr(t.term_w),
        _ptr(t.term_roff),
        _ptr(t.term_count),
        _ptr(t.rvals),
        t.nlam,
        _ptr(t.mono_first),
        _ptr(t.mono_c),
        _ptr(t.mono_exp),
        _ptr(M_out),
        _ptr(B_out),
    )


def derivative_polynomials(order):
    """Coefficients of ``P_i`` with ``d^i/dt^i u = P_i(u)``, ``u = 1/(e^t - 1)`` (``u' = -u - u^2``)."""
    rows = [[0.0, 1.0]]  # P_0 = u
    for _ in range(order):
        p = rows[-1]
        dp = [k * p[k] for k in range(1, len(p))] + [0.0]  # P'(u) coefficients
        nxt = [0.0] * (len(p) + 1)
        for k, c in enumerate(dp):  # multiply by -(u + u^2)
            if c:
                nxt[k + 1] -= c
                nxt[k + 2] -= c
        rows.append(nxt)
    table = np.zeros((order + 1, order + 2))
    for i, r in enumerate(rows):
        table[i, : len(r)] = r[: order + 2]
    return table


def folded_sin2(t, g, w, shape):
    """``sum_p w_p sin^2(theta_p/2)`` per row of ``t`` over folded grid points ``g`` (C; see
    :mod:`symsph.numeric.folded`)."""
    t, g, w, shape = _f(t), _i(g), _f(w), _i(shape)
    out = np.empty(len(t))
    library().symsph_folded_sin2(len(t), t.shape[1], _ptr(t), len(w), _ptr(g), _ptr(w), _ptr(shape), _ptr(out))
    return out


def folded_sin(t, g, b, shape):
    """``sum_p b_p sin(g_a t_a) prod_{j != a} cos(g_j t_j)`` per row of ``t`` and axis ``a`` (C)."""
    t, g, b, shape = _f(t), _i(g), _f(b), _i(shape)
    out = np.empty(t.shape)
    library().symsph_folded_sin(len(t), t.shape[1], _ptr(t), len(b), _ptr(g), _ptr(b), _ptr(shape), _ptr(out))
    return out


class FoldedCall:
    """The C arguments of one small folded multiplier, prepared once per (dispersion, spacing)
    (their ctypes pointers included), for :func:`folded_multiplier`."""

    def __init__(self, mode, walls, phi, scale, V, constant, k_max, g, w, shape):
        self.mode, self.phi, self.V, self.constant, self.k_max = (
            int(mode),
            float(phi),
            float(V),
            float(constant),
            float(k_max),
        )
        self._keep = (_f(walls), _f(scale), _i(g), _f(w), _i(shape))
        walls, scale, g, w, shape = self._keep
        self.d, self.nwalls, self.npts = len(scale), walls.shape[1], len(g)
        self._ptrs = (_ptr(walls), _ptr(scale), _ptr(g), _ptr(w), _ptr(shape))


def folded_multiplier(call, K, e):
    """``(M, bad)``: the multiplier for waves ``K`` (1-D) along the rows of ``e`` (or one
    direction for all), and the index of the first invalid wave (``-1`` when all are valid)."""
    K = _f(K)
    e = _f(e)
    stride = 0 if e.ndim == 1 else call.d
    out = np.empty(K.size)
    walls, scale, g, w, shape = call._ptrs
    bad = library().symsph_folded_multiplier(
        K.size,
        call.d,
        _ptr(K),
        _ptr(e),
        stride,
        call.nwalls,
        walls,
        call.phi,
        scale,
        call.mode,
        call.V,
        call.constant,
        call.k_max,
        call.npts,
        g,
        w,
        shape,
        _ptr(out),
    )
    return out, int(bad)
