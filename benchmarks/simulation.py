"""Cost of the direct particle simulation (symsph.simulate).

For each scheme: particle-steps per second of one RK4 step on a moving (Lagrangian)
lattice, where neighbour search, summation density and pair weights are rebuilt at
every stage, and on a static lattice (pair weights built once).  Then how the cost
of a moving step grows with the particle count at fixed neighbours (phi fixed) and
with the neighbour count at fixed particles (phi varied); the fitted exponents
should be 1 in particles and 1 in neighbours (sorted sweep + pair sums, O(n log n)
for the sort, which is negligible here).  Small problems fit in the CPU caches and
run faster per pair, so the fit over the three largest sizes is reported as well.  Writes benchmarks/results/simulation.json.

    python benchmarks/simulation.py [--quick]
"""

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from symsph import simulate

HERE = Path(__file__).resolve().parent


def moving_step_time(scheme, kern, n, phi, repeat=3):
    box, dx = 1.0, 1.0 / n
    h = dx / phi
    x = np.arange(n) * dx
    u = np.sin(2 * np.pi * x)
    y = np.concatenate([x, u])

    def rhs(v):
        lap = simulate.Laplacian(scheme, kern, v[:n], box, h)
        return np.concatenate([v[n:], 0.1 * lap(v[n:])])

    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        simulate.step(rhs, y, 1e-6, "rk4")
        best = min(best, time.perf_counter() - t)
    neighbours = simulate.neighbours(x, box, h).count / n
    return best, neighbours


def static_step_time(scheme, kern, n, phi, steps=20):
    dx = 1.0 / n
    h = dx / phi
    x = (np.arange(n) + 0.5) * dx
    lap = simulate.Laplacian(scheme, kern, x, 1.0, h, volume=dx)
    u = np.sin(2 * np.pi * x)
    t = time.perf_counter()
    for _ in range(steps):
        u = simulate.step(lap, u, 1e-9, "rk4")
    return (time.perf_counter() - t) / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kernel", default="wendland_c4")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", default=str(HERE / "results" / "simulation.json"))
    args = parser.parse_args()
    n0, phi0 = (2000, 0.1) if args.quick else (20000, 0.1)
    result = {
        "kernel": args.kernel,
        "schemes": {},
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
    }
    for scheme in simulate.SCHEMES:
        t_move, nbs = moving_step_time(scheme, args.kernel, n0, phi0)
        t_static = static_step_time(scheme, args.kernel, n0, phi0)
        ns = [n0 // 4, n0 // 2, n0, 2 * n0, 4 * n0]
        t_ns = [moving_step_time(scheme, args.kernel, n, phi0)[0] for n in ns]
        phis = [0.4, 0.2, 0.1, 0.05, 0.025]
        t_phi, nb_phi = zip(*[moving_step_time(scheme, args.kernel, n0, p) for p in phis])
        row = {
            "particles": n0,
            "phi": phi0,
            "neighbours_per_particle": nbs,
            "moving_particle_steps_per_s": n0 / t_move,
            "static_particle_steps_per_s": n0 / t_static,
            "scaling_particles": {
                "n": ns,
                "seconds_per_step": t_ns,
                "exponent": float(np.polyfit(np.log(ns), np.log(t_ns), 1)[0]),
                "exponent_largest": float(np.polyfit(np.log(ns[-3:]), np.log(t_ns[-3:]), 1)[0]),
            },
            "scaling_neighbours": {
                "phi": phis,
                "neighbours": list(nb_phi),
                "seconds_per_step": list(t_phi),
                "exponent": float(np.polyfit(np.log(nb_phi), np.log(t_phi), 1)[0]),
                "exponent_largest": float(np.polyfit(np.log(nb_phi[-3:]), np.log(t_phi[-3:]), 1)[0]),
            },
        }
        result["schemes"][scheme] = row
        print(
            f"{scheme:10s} moving {row['moving_particle_steps_per_s']:10.3g} particle-steps/s, "
            f"static {row['static_particle_steps_per_s']:10.3g}; "
            f"cost ~ n^{row['scaling_particles']['exponent']:.2f} "
            f"(largest three: {row['scaling_particles']['exponent_largest']:.2f}), "
            f"~ neighbours^{row['scaling_neighbours']['exponent']:.2f} "
            f"(largest three: {row['scaling_neighbours']['exponent_largest']:.2f})",
            flush=True,
        )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
