"""Speed and accuracy of the 2D/3D lattice multipliers, against a compiled direct sum.

For each lattice and spacing ``h/dx = 1/phi``, 1000 wave vectors (directions uniform on the
circle or sphere, ``K`` log-uniform from 1.05 times the direction's Nyquist wave up to 100),
for the difference form (a scalar stage) and the nested ``div grad`` (two vector stages) with
the Wendland C2 kernel's d-dimensional member, time

* compiled: the lattice sum term by term, compiled with numba (parallel over the waves,
  on every core): for every wave and every
  neighbour, ``theta = k . x`` and ``sin^2(theta/2)`` (or ``sin theta``) times the
  neighbour's weight -- the anchor; positions and weights are computed once, outside the
  timing (the weights are the same numbers symsph's tables hold);
* numpy: symsph's own term-by-term path (``LatticeDispersion._multiplier_direct``);
* symsph: ``dispersion(..., lattice=L).multiplier(K, phi, direction)``, warm (its folded
  tables cached for this spacing) and cold (tables built inside the timing);

and check the accuracy: symsph against a 30-digit mpmath lattice sum at 8 of the points
(spacings with at most 2000 neighbours: the mpmath sum is slow), and against the compiled
sum at all 1000, as ``|error| / max(|M|, 1e-4)`` (relative where ``M >= 1e-4``).  Prints the ratios compiled/symsph measured in the same run, the table
memory, and writes ``benchmarks/results/lattice_sums.json``.

    python benchmarks/lattice_sums.py [--quick] [--out FILE]

numba is needed for the anchor only (``pip install numba``); symsph itself does not use it.
"""

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

import symsph
from symsph.analysis.lattice_dispersion import unit_direction

HERE = Path(__file__).resolve().parent
SPACINGS = {2: (2, 5, 10, 30, 100), 3: (2, 5, 10, 20, 30)}
LATTICES = ("square", "hexagonal", "cubic", "bcc", "fcc")
SCHEMES = ("difference", "nested")
KERNEL = "wendland_c2"
WAVES = 1000


def anchor():
    """The compiled term-by-term sums (numba): scalar ``sum c sin^2(k.x/2)``, vector ``sum b sin(k.x)``."""
    from numba import njit, prange

    # parallel over the waves: the anchor uses both cores, as symsph's BLAS does
    @njit(cache=False, parallel=True)
    def scalar(k, x, c, out):
        for m in prange(k.shape[0]):
            acc = 0.0
            for p in range(x.shape[0]):
                th = 0.0
                for j in range(x.shape[1]):
                    th += k[m, j] * x[p, j]
                s = np.sin(0.5 * th)
                acc += c[p] * s * s
            out[m] = acc

    @njit(cache=False, parallel=True)
    def vector(k, x, b, out):
        for m in prange(k.shape[0]):
            for j in range(x.shape[1]):
                out[m, j] = 0.0
            for p in range(x.shape[0]):
                th = 0.0
                for j in range(x.shape[1]):
                    th += k[m, j] * x[p, j]
                s = np.sin(th)
                for j in range(x.shape[1]):
                    out[m, j] += b[p, j] * s

    return scalar, vector


def compiled_multiplier(d, phi, K, e, kernels):
    """M from the compiled sums, with the stage weights and constants of ``d``."""
    scalar, vector = kernels
    n, x, r, (w0, w1, w2) = d.neighbours(phi)
    V = float(d.lattice.volume) * phi**d.dimension
    k = (2 * np.pi / K)[:, None] * e
    prepared = []
    for stage in d.stages:
        c = np.broadcast_to(stage.functions["radial_numpy"](r, d.dimension, w0, w1, w2), r.shape).copy()
        prepared.append((stage, c if stage.rank == 0 else c[:, None] * x / r[:, None]))

    def run():
        symbols = []
        for stage, weights in prepared:
            if stage.rank == 0:
                out = np.empty(len(K))
                scalar(k, x, weights, out)
                symbols.append(V * out + d.stage_constant(stage, phi))
            else:
                out = np.empty((len(K), d.dimension))
                vector(k, x, weights, out)
                symbols.append(V * out)
        return d.compose(symbols) / (-(np.sum(k**2, axis=1)))

    return run


def waves(d, phi, rng, count):
    """``count`` random (K, direction) pairs: K log-uniform in [1.05 K_min(direction), 100]."""
    e = unit_direction(rng.normal(size=(count, d.dimension)), d.dimension)
    lo = 1.05 * d.nyquist(e) * phi
    K = np.exp(rng.uniform(np.log(lo), np.log(100.0)))
    return K, e


def scaled_error(value, reference):
    """``max |value - reference| / max(|reference|, 1e-4)``: relative where ``M >= 1e-4``,
    absolute (over 1e-4) at the waves the kernel has filtered out, where float sums of
    terms of size 1e-4 carry absolute, not relative, rounding (symsph.numeric.folded)."""
    return float(np.max(np.abs(value - reference) / np.maximum(np.abs(reference), 1e-4)))


def best_of(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one lattice per dimension, two spacings")
    parser.add_argument("--out", default=str(HERE / "results" / "lattice_sums.json"))
    args = parser.parse_args()
    kernels = anchor()
    rng = np.random.default_rng(20261222)
    rows = []
    lattices = ("square", "cubic") if args.quick else LATTICES
    for name in lattices:
        dim = symsph.lattice(name).dimension
        spacings = SPACINGS[dim][-2:] if args.quick else SPACINGS[dim]
        for scheme in SCHEMES:
            d = symsph.dispersion(scheme, KERNEL, lattice=name)
            for h_over_dx in spacings:
                phi = 1.0 / h_over_dx
                K, e = waves(d, phi, rng, WAVES)
                run = compiled_multiplier(d, phi, K, e, kernels)
                run()  # compile (numba) and warm
                repeat = 3 if h_over_dx >= 30 else 7
                t_compiled = best_of(run, repeat)
                M_compiled = run()

                def cold():
                    d._tables.cache_clear()
                    return d.multiplier(K, phi, e)

                t_cold = best_of(cold, 3)
                M = d.multiplier(K, phi, e)
                t_warm = best_of(lambda: d.multiplier(K, phi, e), repeat)
                t_numpy = best_of(lambda: d._multiplier_direct(K, phi, e), 1)
                t_checks = best_of(lambda: d._check(K, phi, e), repeat)  # validation alone
                neighbours = len(d.neighbours(phi)[0])
                tables = d._tables(phi)
                memory = sum(t.nbytes for t in tables[0]) if tables else 0
                mp_error = None
                if neighbours <= 2000:
                    pick = rng.choice(WAVES, 8, replace=False)
                    ref = np.array([float(d.multiplier(K[i], phi, e[i], precision=30)) for i in pick])
                    mp_error = scaled_error(M[pick], ref)
                row = {
                    "lattice": name,
                    "scheme": scheme,
                    "kernel": KERNEL,
                    "h_over_dx": h_over_dx,
                    "neighbours": neighbours,
                    "waves": WAVES,
                    "seconds_compiled": t_compiled,
                    "seconds_numpy_direct": t_numpy,
                    "seconds_symsph_warm": t_warm,
                    "seconds_symsph_cold": t_cold,
                    "seconds_argument_checks": t_checks,
                    "ratio_compiled_over_symsph_warm": t_compiled / t_warm,
                    "ratio_compiled_over_symsph_cold": t_compiled / t_cold,
                    "table_bytes": memory,
                    "max_scaled_difference_vs_compiled": scaled_error(M, M_compiled),
                    "max_scaled_error_vs_mpmath30": mp_error,
                }
                rows.append(row)
                print(
                    f"{name:9s} {scheme:10s} h/dx = {h_over_dx:3d} ({neighbours:6d} neighbours): "
                    f"compiled {t_compiled * 1e3:8.2f} ms, symsph warm {t_warm * 1e3:7.2f} ms "
                    f"(x{row['ratio_compiled_over_symsph_warm']:6.1f}), cold {t_cold * 1e3:7.2f} ms "
                    f"(x{row['ratio_compiled_over_symsph_cold']:5.1f}), tables {memory / 1e6:.2f} MB, "
                    f"vs compiled {row['max_scaled_difference_vs_compiled']:.1e}"
                    + ("" if mp_error is None else f", vs mpmath {mp_error:.1e}"),
                    flush=True,
                )
    result = {
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version()},
        "numpy": np.__version__,
        "kernel": KERNEL,
        "waves": WAVES,
        "rows": rows,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(args.out).with_suffix(".tmp")
    tmp.write_text(json.dumps(result, indent=1))
    tmp.replace(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
