"""Work-precision benchmark of the float evaluators.

On one grid of (K, phi) points per N = 1/phi (K log-spaced from the Nyquist wave
K = 2 phi up to 1e8), for N = 10, 100, 1000, 10000, compare

* naive:   NumPy direct summation of the derived lattice sums (float64),
* symsph:  ``symsph.dispersion(...).multiplier`` / ``.error``,
* mpmath:  plain mpmath direct summation at 15 digits,

against a 50-digit mpmath evaluation of the exact lattice sum: points per second
and the largest relative errors of M and of B = M - 1.  Prints the speed ratio
symsph / naive at every N, writes ``benchmarks/results/work_precision.json`` and
draws ``benchmarks/results/work_precision.png`` (time per point against error).

    python benchmarks/work_precision.py [--scheme S] [--kernel W] [--quick]
"""

import argparse
import json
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


def naive_factory(d):
    """Direct NumPy summation of the derived lattice sums (what one writes first)."""
    cm = d.concrete
    pieces = [[(float(a), float(b), sp.lambdify((q, Ksym), e, "numpy")) for a, b, e in s.integrand_pieces()]
              for s in cm.sums]
    E = sp.lambdify((Ksym, phisym) + tuple(cm.symbols), cm.combination, "numpy")

    def naive(Kv, ph):
        N = int(round(1 / ph[0]))
        j = np.arange(1, N + 1, dtype=float)
        chunk = max(1, 4_000_000 // N)
        out = np.empty_like(Kv)
        for s in range(0, Kv.size, chunk):
            k = Kv[s:s + chunk, None]
            p = ph[s:s + chunk, None]
            qq = j[None, :] * p
            sums = []
            for ps in pieces:
                vals = np.zeros(np.broadcast_shapes(qq.shape, k.shape))
                for a, b, f in ps:
                    mask = (qq >= a) & (qq < b)
                    vals = vals + np.where(mask, f(np.where(mask, qq, a), k), 0.0)
                sums.append(p[:, 0] * vals.sum(axis=1))
            out[s:s + chunk] = E(k[:, 0], p[:, 0], *sums)
        return out
    return naive


def _where_large(x, ref, floor=1e-8):
    """Points where |M| >= floor: below it M is a near-total cancellation (see README)."""
    x, ref = np.asarray(x, dtype=float), np.asarray(ref, dtype=float)
    keep = np.abs(ref) >= floor
    return x[keep], ref[keep]


def timed(fn, *args, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        value = fn(*args)
        best = min(best, time.perf_counter() - t)
    return best, value


def abs_err(x, ref):
    return float(np.max(np.abs(np.asarray(x, dtype=float) - np.asarray(ref, dtype=float))))


def rel_err(x, ref):
    ref = np.asarray(ref, dtype=float)
    return float(np.max(np.abs(np.asarray(x, dtype=float) - ref) / np.maximum(np.abs(ref), 1e-300)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheme", default="difference")
    parser.add_argument("--kernel", default="wendland_c4")
    parser.add_argument("--points", type=int, default=40, help="K values per N (reference cost grows with N)")
    parser.add_argument("--quick", action="store_true", help="N = 10, 100 only, fewer points")
    parser.add_argument("--out", default=str(HERE / "results" / "work_precision.json"))
    args = parser.parse_args()
    d = symsph.dispersion(args.scheme, args.kernel)
    naive = naive_factory(d)
    Ns = [10, 100] if args.quick else [10, 100, 1000, 10000]
    n_k = 12 if args.quick else args.points
    rows = []
    d.multiplier([10.0], [0.1])          # compile the kernels outside the timings
    for N in Ns:
        ph = 1.0 / N
        Ks = np.geomspace(2 * ph, 1e8, n_k)
        phis = np.full_like(Ks, ph)
        print(f"N = {N}: 50-digit reference for {n_k} points ...", flush=True)
        refM = [d.multiplier(Kv, ph, precision=50) for Kv in Ks]
        refB = [d.error(Kv, ph, precision=50) for Kv in Ks]
        # timings: the evaluator on the grid tiled to >= 20000 points (stable timing)
        tile = max(1, 20000 // n_k)
        Kt, pt = np.tile(Ks, tile), np.tile(phis, tile)
        t_ev, _ = timed(d.multiplier, Kt, pt)
        t_evB, _ = timed(d.error, Kt, pt)
        M_ev, B_ev = d.multiplier(Ks, phis), d.error(Ks, phis)
        ntile = max(1, min(tile, 2_000_000 // (N * n_k)))
        t_nv, _ = timed(naive, np.tile(Ks, ntile), np.tile(phis, ntile), repeat=2)
        M_nv = naive(Ks, phis)
        with mpmath.workdps(15):
            sub = Ks[:: max(1, n_k // 4)]
            t0 = time.perf_counter()
            M_mp = [d.multiplier(Kv, ph, precision=15) for Kv in sub]
            t_mp = (time.perf_counter() - t0) / len(sub)
        idx = list(range(0, n_k, max(1, n_k // 4)))[:len(sub)]
        row = {
            "N": N,
            "symsph": {"points_per_s": Kt.size / t_ev, "points_per_s_error": Kt.size / t_evB,
                       "max_rel_err_M": rel_err(M_ev, refM), "max_rel_err_B": rel_err(B_ev, refB),
                       "max_abs_err_M": abs_err(M_ev, refM),
                       "max_rel_err_M_where_M_ge_1e-8": rel_err(*_where_large(M_ev, refM))},
            "naive": {"points_per_s": ntile * n_k / t_nv,
                      "max_rel_err_M": rel_err(M_nv, refM), "max_rel_err_B": rel_err(M_nv - 1.0, refB),
                      "max_abs_err_M": abs_err(M_nv, refM),
                      "max_rel_err_M_where_M_ge_1e-8": rel_err(*_where_large(M_nv, refM))},
            "mpmath15": {"points_per_s": 1.0 / t_mp,
                         "max_rel_err_M": rel_err([float(v) for v in M_mp], [refM[i] for i in idx]),
                         "max_rel_err_B": rel_err([float(v) - 1 for v in M_mp], [refB[i] for i in idx])},
        }
        row["speed_ratio_symsph_over_naive"] = row["symsph"]["points_per_s"] / row["naive"]["points_per_s"]
        rows.append(row)
        print(f"  symsph {row['symsph']['points_per_s']:12.4g} pts/s  errM {row['symsph']['max_rel_err_M']:.1e}"
              f" (|M|>=1e-8: {row['symsph']['max_rel_err_M_where_M_ge_1e-8']:.1e},"
              f" abs {row['symsph']['max_abs_err_M']:.1e})  errB {row['symsph']['max_rel_err_B']:.1e}")
        print(f"  naive  {row['naive']['points_per_s']:12.4g} pts/s  errM {row['naive']['max_rel_err_M']:.1e}"
              f"  errB {row['naive']['max_rel_err_B']:.1e}")
        print(f"  mpmath {row['mpmath15']['points_per_s']:12.4g} pts/s  errM {row['mpmath15']['max_rel_err_M']:.1e}"
              f"  errB {row['mpmath15']['max_rel_err_B']:.1e}")
        print(f"  speed ratio symsph / naive = {row['speed_ratio_symsph_over_naive']:.1f}", flush=True)
    result = {"scheme": args.scheme, "kernel": args.kernel, "K_range": [f"2 phi", 1e8], "K_points": n_k,
              "rows": rows, "machine": {"python": platform.python_version(), "cpus": os.cpu_count()}}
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
    styles = {"symsph": ("o", "C0"), "naive": ("s", "C1"), "mpmath15": ("^", "C2")}
    for ax, key, title in ((axes[0], "max_rel_err_M", "M"), (axes[1], "max_rel_err_B", "B = M - 1")):
        for method, (marker, color) in styles.items():
            xs = [1.0 / r[method]["points_per_s"] for r in result["rows"]]
            ys = [max(r[method][key], 1e-17) for r in result["rows"]]
            ax.loglog(xs, ys, marker=marker, color=color, label=method)
            for x, y, r in zip(xs, ys, result["rows"]):
                ax.annotate(f"N={r['N']}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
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
