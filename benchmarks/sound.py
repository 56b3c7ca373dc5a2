"""Work-precision benchmark of the sound-wave evaluators.

For every catalogue formulation with the Wendland C4 kernel, on a grid of ``K``
(log-spaced from the Nyquist wave ``2 phi`` to ``1e6``) at ``phi = 0.5, 0.1, 0.01, 0.001``:

* symsph:  ``Wave.phase_speed_error`` / ``damping_error`` (float64, the e-form: no
  cancellation against the exact root);
* naive:   the forward root from the same float64 relation by companion eigenvalues, then
  ``Re(Omega)/Re(Omega_0) - 1`` by subtraction (what one writes without the e-form);
* mpmath:  ``Wave.omega(precision=16)``, the exact lattice sums in plain mpmath at 16 digits;

against ``Wave.omega(precision=50)``: points per second and the largest errors of the
phase-speed and damping errors, relative to their own size (floored at ``1e-300``).  And the
lattice stability verdict: the certified Routh--Hurwitz scan against a dense root scan of
40 001 wavenumbers, time per spacing.  Ratios are measured in the same run; results go to
``benchmarks/results/sound.json``.

    python benchmarks/sound.py [--quick]
"""

import argparse
import json
import math
import platform
import time
from pathlib import Path

import mpmath
import numpy as np

from symsph import sound
from symsph.analysis.sound import CATALOGUE

HERE = Path(__file__).resolve().parent


def _timed(fn, repeat=3):
    best = math.inf
    value = None
    for _ in range(repeat):
        t = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - t)
    return best, value


def _naive(w, K, ph):
    roots = w.modes(K, np.full_like(K, ph))
    exact = np.atleast_1d(w.exact(K))
    idx = np.argmin(np.abs(roots - exact[:, None]), axis=-1)
    om = np.take_along_axis(roots, idx[:, None], axis=-1)[:, 0]
    return om.real / exact.real - 1, (om.imag / exact.imag - 1) if w.dissipative else None


def _rel(ours, ref):
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    return float(np.max(np.abs(ours - ref) / np.maximum(np.abs(ref), 1e-300)))


def run(quick=False):
    phis = [0.5, 0.1, 0.01] if quick else [0.5, 0.1, 0.01, 0.001]
    n_K = 8 if quick else 20
    rows = []
    for name, kw in CATALOGUE.items():
        w = sound.wave(kernel="wendland_c4", **kw)
        for ph in phis:
            K = np.geomspace(2 * ph * 1.0001, 1e6, n_K)
            K = K[np.atleast_1d(w.exact(K)).real > 0]  # an overdamped exact wave has no phase speed
            t_sym, phase = _timed(lambda: w.phase_speed_error(K, np.full_like(K, ph)))
            damping = w.damping_error(K, np.full_like(K, ph)) if w.dissipative else None
            t_naive, (phase_n, damping_n) = _timed(lambda: _naive(w, K, ph))
            t_mp, om16 = _timed(lambda: [w.omega(float(k), ph, precision=16) for k in K], repeat=1)
            ref = [w.omega(float(k), ph, precision=50) for k in K]
            exact = np.atleast_1d(w.exact(K))
            with mpmath.workdps(50):
                ref_phase = [float(mpmath.re(o) / mpmath.mpf(e.real) - 1) for o, e in zip(ref, exact)]
                ref_damp = (
                    [float(mpmath.im(o) / mpmath.mpf(e.imag) - 1) for o, e in zip(ref, exact)]
                    if w.dissipative
                    else None
                )
                mp_phase = [float(mpmath.re(o) / mpmath.mpf(e.real) - 1) for o, e in zip(om16, exact)]
            row = {
                "formulation": name,
                "phi": ph,
                "points": int(K.size),
                "symsph_points_per_s": K.size / t_sym,
                "naive_points_per_s": K.size / t_naive,
                "mpmath16_points_per_s": K.size / t_mp,
                "phase_rel_error": {
                    "symsph": _rel(phase, ref_phase),
                    "naive": _rel(phase_n, ref_phase),
                    "mpmath16": _rel(mp_phase, ref_phase),
                },
            }
            if w.dissipative:
                row["damping_rel_error"] = {"symsph": _rel(damping, ref_damp), "naive": _rel(damping_n, ref_damp)}
            rows.append(row)
            print(
                f"{name:40s} phi={ph:<6g} symsph/naive speed {row['symsph_points_per_s'] / row['naive_points_per_s']:6.2f}"
                f"  symsph/mpmath16 {row['symsph_points_per_s'] / row['mpmath16_points_per_s']:8.0f}"
                f"  phase err symsph {row['phase_rel_error']['symsph']:.1e} naive {row['phase_rel_error']['naive']:.1e}"
                f" mpmath16 {row['phase_rel_error']['mpmath16']:.1e}",
                flush=True,
            )
    stability = []
    for name in (
        "summation/symmetric/P_bg=1",
        "continuity/difference/brookshaw",
        "continuity/symmetric/P_bg=1/delta-sph",
    ):
        w = sound.wave(kernel="wendland_c4", **CATALOGUE[name])
        for ph in [0.1] if quick else [0.1, 0.01]:
            w.__dict__.pop("_lattice_verdicts", None)
            t_cert, v = _timed(lambda: (w.__dict__.pop("_lattice_verdicts", None), w.lattice_stability(ph))[1], 2)
            theta = np.linspace(1e-6, math.pi, 40001)
            Kv = 2 * math.pi * ph / theta
            t_scan, modes = _timed(lambda: w.modes(Kv, np.full_like(Kv, ph)), 2)
            growth = float(np.max((theta[:, None] * modes).imag))
            stability.append(
                {
                    "formulation": name,
                    "phi": ph,
                    "verdict": v.verdict,
                    "certified_s": t_cert,
                    "dense_scan_s": t_scan,
                    "dense_scan_growth_dx": growth,
                }
            )
            print(
                f"stability {name:40s} phi={ph:<5g} {v.verdict:9s} certified {t_cert:.3f} s, "
                f"dense scan {t_scan:.3f} s (ratio {t_scan / t_cert:.2f})",
                flush=True,
            )
    return {
        "machine": platform.platform(),
        "python": platform.python_version(),
        "kernel": "wendland_c4",
        "evaluators": rows,
        "stability": stability,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer points (a smoke run)")
    args = parser.parse_args()
    result = run(args.quick)
    out = HERE / "results" / "sound.json"
    out.parent.mkdir(exist_ok=True)
    if not args.quick:
        tmp = out.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(result, indent=1) + "\n")
        tmp.replace(out)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
