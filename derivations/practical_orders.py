"""Practical convergence of the SPH Laplacians in a nonlinear Lagrangian run.

Viscous Burgers ``u_t + u u_x = nu u_xx`` with particles moving at ``u`` (neighbours
change), ``u(x, 0) = U sin(2 pi x)``, against Cole--Hopf (symsph.simulate).  For each
scheme and kernel: the order in 1/K at fixed phi, the order in phi at fixed K (self-
convergence at the same material particles) and the effect of random initial disorder,
each next to the derived orders.  Writes derivations/results/practical_orders.json.

    python derivations/practical_orders.py [--quick]
"""

import argparse
import json
import time
from pathlib import Path

import symsph
from symsph import simulate

HERE = Path(__file__).resolve().parent
FLOW = dict(U=0.5, nu=0.1, t_end=0.1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer resolutions (a smoke test)")
    parser.add_argument("--out", default=str(HERE / "results" / "practical_orders.json"))
    args = parser.parse_args()
    kernels = ["wendland_c4", "wendland_c4_ho4"] if not args.quick else ["wendland_c4"]
    Ks = [4, 8, 16] if not args.quick else [4, 8]
    ns = [64, 128, 256, 512] if not args.quick else [64, 128, 256]
    rows = []
    start = time.perf_counter()
    for kern in kernels:
        for scheme in simulate.SCHEMES:
            derived = symsph.orders(scheme, kern)
            in_K = simulate.order_in_K(scheme, kern, phi=1 / 32, Ks=Ks, **FLOW)
            in_phi = simulate.order_in_phi(scheme, kern, K=16, n_particles=ns, **FLOW)
            regular = simulate.burgers(scheme, kern, K=16, n_particles=256, **FLOW).error_max
            disorder = {str(p): simulate.burgers(scheme, kern, K=16, n_particles=256, perturb=p, seed=1,
                                                 **FLOW).error_max for p in (0.1, 0.3)}
            rows.append({"scheme": scheme, "kernel": kern,
                         "derived": {"order_phi": derived.order_phi, "order_phi_generic": derived.order_phi_generic,
                                     "order_K": derived.order_K, "unconditional": derived.unconditional},
                         "order_in_K": in_K, "order_in_phi": in_phi,
                         "disorder": {"K": 16, "n_particles": 256, "regular_error_max": regular,
                                      "perturbed_error_max": disorder}})
            print(f"[{time.perf_counter() - start:6.1f} s] {scheme:10s} {kern:16s} "
                  f"1/K order {in_K['local_orders'][-1]:5.2f} (derived {derived.order_K}), "
                  f"phi order {in_phi['local_orders'][-1]:5.2f} (derived {derived.order_phi}/"
                  f"{derived.order_phi_generic}), error regular {regular:.2e}, "
                  f"disorder 0.1/0.3: {disorder['0.1']:.2e}/{disorder['0.3']:.2e}", flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps({"flow": FLOW, "rows": rows}, indent=1) + "\n")
    tmp.replace(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
