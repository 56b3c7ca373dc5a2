"""Work-precision benchmark of the float evaluators, against a compiled direct lattice sum.

On one grid of (K, phi) points per N = 1/phi (K log-spaced from the Nyquist wave
K = 2 phi up to 1e8), for N = 2, 4, 6, 10, 30, 100, 1000, 10000, compare

* compiled: the direct lattice sum ``phi sum_j F(j phi)`` compiled with numba (Horner per
  neighbour, the loop a numerical analyst would write in C) -- the anchor;
* numpy:    the same sum as one broadcast NumPy expression (points x neighbours);
* symsph:   ``symsph.dispersion(...).multiplier`` / ``.error``;
* mpmath:   plain mpmath direct summation at 15 digits,

against a 50-digit mpmath evaluation of the exact lattice sum: points per second and the
largest relative errors of M and of B = M - 1.  Prints the speed ratios symsph / compiled and
symsph / numpy measured in the same run, writes ``benchmarks/results/work_precision.json`` and
draws ``benchmarks/results/work_precision.png`` (time per point against error).

    python benchmarks/work_precision.py [--scheme S] [--kernel W] [--quick]

numba is needed for the anchor only (``pip install numba``); symsph itself does not use it.
"""

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path

import mpmath
import numpy as np
import sympy as sp

import symsph
from symsph.core.symbols import K as Ksym, phi as phisym, q

HERE = Path(__file__).resolve().parent
KIND = {"one": 0, "cos": 1, "sin": 2, "sin2": 3}


def _plain_terms(d):
    """(sum index, kind, nu, prefactor coefficient, K power, pieces (a, b, Horner coefficients in q))."""
    out = []
    for i, s in enumerate(d.concrete.sums):
        for t in s.terms:
            c, p = t.prefactor_power()
            pieces = []
            for a, b, r in t.pieces:
                coeffs = [float(v) for v in sp.Poly(sp.expand(r), q).all_coeffs()] if r != 0 else [0.0]
                pieces.append((float(a), float(b), np.array(coeffs)))
            out.append((i, KIND[t.kind], t.nu, float(sp.N(c, 20)), p, pieces))
    return out


def compiled_factory(d):
    """The direct lattice sum, compiled (numba), for polynomial kernels; M from E(phi, L)."""
    from numba import njit

    terms = _plain_terms(d)
    n_sums = len(d.concrete.sums)
    E = sp.lambdify((Ksym, phisym) + tuple(d.concrete.symbols), d.concrete.combination, "numpy")
    flat = []
    for i, kind, nu, c, p, pieces in terms:
        for a, b, coeffs in pieces:
            flat.append((i, kind, nu, c, p, a, b, coeffs))
    width = max(len(f[7]) for f in flat)
    table = np.zeros((len(flat), width))
    meta = np.zeros((len(flat), 8))
    for row, (i, kind, nu, c, p, a, b, coeffs) in enumerate(flat):
        table[row, : len(coeffs)] = coeffs
        meta[row] = (i, kind, nu, c, p, a, b, len(coeffs))

    @njit(cache=False)
    def sums(Kv, ph, meta, table, n_sums, out):
        for n in range(Kv.size):
            N = int(math.floor(1.0 / ph[n] + 1e-9))
            for row in range(meta.shape[0]):
                i, kind, nu, c, p = int(meta[row, 0]), int(meta[row, 1]), meta[row, 2], meta[row, 3], meta[row, 4]
                a, b, nc = meta[row, 5], meta[row, 6], int(meta[row, 7])
                acc = 0.0
                w = nu * 2.0 * math.pi / Kv[n]
                for j in range(1, N + 1):
                    qq = j * ph[n]
                    if qq < a or qq >= b:
                        continue
                    v = 0.0
                    for k in range(nc):
                        v = v * qq + table[row, k]
                    y = w * qq
                    if kind == 0:
                        t = 1.0
                    elif kind == 1:
                        t = math.cos(y)
                    elif kind == 2:
                        t = math.sin(y)
                    else:
                        s = math.sin(0.5 * y)
                        t = s * s
                    acc += t * v
                out[i, n] += c * Kv[n] ** p * ph[n] * acc

    def direct(Kv, ph):
        out = np.zeros((n_sums, Kv.size))
        sums(Kv, ph, meta, table, n_sums, out)
        return E(Kv, ph, *out)

    return direct


def numpy_factory(d):
    """The same sum as one broadcast NumPy expression (points x neighbours), chunked."""
    terms = _plain_terms(d)
    n_sums = len(d.concrete.sums)
    E = sp.lambdify((Ksym, phisym) + tuple(d.concrete.symbols), d.concrete.combination, "numpy")
    trig = {0: lambda y: np.ones_like(y), 1: np.cos, 2: np.sin, 3: lambda y: np.sin(0.5 * y) ** 2}

    def naive(Kv, ph):
        N = int(round(1 / ph[0]))
        j = np.arange(1, N + 1, dtype=float)
        chunk = max(1, 4_000_000 // N)
        out = np.empty_like(Kv)
        for s in range(0, Kv.size, chunk):
            k, p = Kv[s : s + chunk, None], ph[s : s + chunk, None]
            qq = j[None, :] * p
            L = [np.zeros(k.shape[0]) for _ in range(n_sums)]
            for i, kind, nu, c, pw, pieces in terms:
                r = sum(np.where((qq >= a) & (qq < b), np.polyval(coeffs, qq), 0.0) for a, b, coeffs in pieces)
                L[i] = L[i] + c * k[:, 0] ** pw * p[:, 0] * np.sum(trig[kind](nu * 2 * np.pi / k * qq) * r, axis=1)
            out[s : s + chunk] = E(k[:, 0], p[:, 0], *L)
        return out

    return naive


def timed(fn, *args, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        value = fn(*args)
        best = min(best, time.perf_counter() - t)
    return best, value


def abs_err(x, ref):
    return float(np.max(np.abs(np.asarray(x, dtype=float) - np.asarray(ref, dtype=float))))


def rel_err(x, ref, floor=0.0):
    """Largest relative error over the points with ``|ref| >= floor``."""
    x, ref = np.asarray(x, dtype=float), np.asarray(ref, dtype=float)
    keep = np.abs(ref) >= floor
    if not keep.any():
        return 0.0
    return float(np.max(np.abs(x[keep] - ref[keep]) / np.maximum(np.abs(ref[keep]), 1e-300)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheme", default="difference")
    parser.add_argument("--kernel", default="wendland_c4")
    parser.add_argument("--points", type=int, default=40, help="K values per N (reference cost grows with N)")
    parser.add_argument("--quick", action="store_true", help="N = 2, 10, 100 only, fewer points")
    parser.add_argument("--out", default=str(HERE / "results" / "work_precision.json"))
    args = parser.parse_args()
    d = symsph.dispersion(args.scheme, args.kernel)
    compiled, naive = compiled_factory(d), numpy_factory(d)
    Ns = [2, 10, 100] if args.quick else [2, 4, 6, 10, 30, 100, 1000, 10000]
    n_k = 12 if args.quick else args.points
    rows = []
    d.multiplier([10.0], [0.1])  # load the kernels outside the timings
    compiled(np.array([10.0]), np.array([0.1]))  # compile the anchor outside the timings
    for N in Ns:
        ph = 1.0 / N
        Ks = np.geomspace(2 * ph, 1e8, n_k)
        phis = np.full_like(Ks, ph)
        print(f"N = {N}: 50-digit reference for {n_k} points ...", flush=True)
        refM = [d.multiplier(Kv, ph, precision=50) for Kv in Ks]
        refB = [d.error(Kv, ph, precision=50) for Kv in Ks]
        tile = max(1, 100_000 // n_k)
        Kt, pt = np.tile(Ks, tile), np.tile(phis, tile)
        t_ev, _ = timed(d.multiplier, Kt, pt)
        t_evB, _ = timed(d.error, Kt, pt)
        ctile = max(1, min(tile, 20_000_000 // (N * n_k)))
        t_cp, _ = timed(compiled, np.tile(Ks, ctile), np.tile(phis, ctile))
        ntile = max(1, min(tile, 2_000_000 // (N * n_k)))
        t_nv, _ = timed(naive, np.tile(Ks, ntile), np.tile(phis, ntile), repeat=2)
        M_ev, B_ev = d.multiplier(Ks, phis), d.error(Ks, phis)
        M_cp, M_nv = compiled(Ks, phis), naive(Ks, phis)
        with mpmath.workdps(15):
            sub = Ks[:: max(1, n_k // 4)]
            t0 = time.perf_counter()
            M_mp = [d.multiplier(Kv, ph, precision=15) for Kv in sub]
            t_mp = (time.perf_counter() - t0) / len(sub)
        idx = list(range(0, n_k, max(1, n_k // 4)))[: len(sub)]

        def errors(M, B):
            return {
                "max_rel_err_M": rel_err(M, refM),
                "max_rel_err_M_where_M_ge_1e-8": rel_err(M, refM, 1e-8),
                "max_abs_err_M": abs_err(M, refM),
                "max_rel_err_B": rel_err(B, refB),
            }

        row = {
            "N": N,
            "symsph": {"points_per_s": Kt.size / t_ev, "points_per_s_error": Kt.size / t_evB, **errors(M_ev, B_ev)},
            "compiled": {"points_per_s": ctile * n_k / t_cp, **errors(M_cp, M_cp - 1.0)},
            "numpy": {"points_per_s": ntile * n_k / t_nv, **errors(M_nv, M_nv - 1.0)},
            "mpmath15": {
                "points_per_s": 1.0 / t_mp,
                "max_rel_err_M": rel_err([float(v) for v in M_mp], [refM[i] for i in idx]),
                "max_rel_err_B": rel_err([float(v) - 1 for v in M_mp], [refB[i] for i in idx]),
            },
        }
        row["ratio_symsph_over_compiled"] = row["symsph"]["points_per_s"] / row["compiled"]["points_per_s"]
        row["ratio_symsph_error_over_compiled"] = row["symsph"]["points_per_s_error"] / row["compiled"]["points_per_s"]
        row["ratio_symsph_over_numpy"] = row["symsph"]["points_per_s"] / row["numpy"]["points_per_s"]
        rows.append(row)
        for method in ("symsph", "compiled", "numpy", "mpmath15"):
            r = row[method]
            print(
                f"  {method:9s} {r['points_per_s']:12.4g} pts/s  errM {r['max_rel_err_M']:.1e}  "
                f"errB {r['max_rel_err_B']:.1e}"
            )
        print(
            f"  ratios: symsph/compiled M {row['ratio_symsph_over_compiled']:.2f}, B "
            f"{row['ratio_symsph_error_over_compiled']:.2f}; symsph/numpy {row['ratio_symsph_over_numpy']:.1f}",
            flush=True,
        )
    result = {
        "scheme": args.scheme,
        "kernel": args.kernel,
        "K_range": ["2 phi", 1e8],
        "K_points": n_k,
        "rows": rows,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    plot(result, out.with_suffix(".png"))


def plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=False)
    styles = {"symsph": ("o", "C0"), "compiled": ("D", "C3"), "numpy": ("s", "C1"), "mpmath15": ("^", "C2")}
    for ax, key, title in ((axes[0], "max_rel_err_M", "M"), (axes[1], "max_rel_err_B", "B = M - 1")):
        for method, (marker, color) in styles.items():
            xs = [1.0 / r[method]["points_per_s"] for r in result["rows"]]
            ys = [max(r[method][key], 1e-17) for r in result["rows"]]
            ax.loglog(xs, ys, marker=marker, color=color, label=method)
            for x, y, r in zip(xs, ys, result["rows"]):
                ax.annotate(f"N={r['N']}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=6)
        ax.set_xlabel("time per point [s]")
        ax.set_ylabel(f"max relative error of {title}")
        ax.set_title(f"{result['scheme']} / {result['kernel']}: {title}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
