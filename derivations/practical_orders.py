"""Practical convergence of the SPH Laplacians in a nonlinear Lagrangian run.

Viscous Burgers ``u_t + u u_x = nu u_xx`` with particles moving at ``u`` (neighbours
change), ``u(x, 0) = U sin(2 pi x)``, against Cole--Hopf (symsph.simulate).  For each
scheme and kernel: the order in 1/K at fixed phi, the order in phi at fixed K (self-
convergence at the same material particles) and the effect of random initial disorder,
each next to the derived orders (``symsph.studies.practical.practical_orders``).  Writes
derivations/results/practical_orders.json, which the report reuses.

    python derivations/practical_orders.py [--quick]
"""

import argparse
import json
import sys
from pathlib import Path

from symsph.studies.practical import practical_orders

HERE = Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer resolutions (a smoke test)")
    parser.add_argument("--out", default=str(HERE / "results" / "practical_orders.json"))
    args = parser.parse_args()
    result = practical_orders(quick=args.quick, progress=lambda m: print(m, file=sys.stderr, flush=True))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(result, indent=1) + "\n")
    tmp.replace(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
