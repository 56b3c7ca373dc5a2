"""Derive the four SPH Laplacians' dispersion relations and check them against the seed.

    python derivations/seed_formulas.py            # plain text
    python derivations/seed_formulas.py --latex    # LaTeX, for pasting or checking the report

Prints, for each scheme, the declared operator, the derived multiplier M(K, phi)
as a lattice sum over an abstract kernel w, its continuum transform, and, for the
seed's schemes (1) and (2), the symbolic difference to the seed's formula.
"""

import argparse

import sympy as sp

import symsph
from symsph.derivation.lattice import SEED_FORMULAS, derive, seed_agreement


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--latex", action="store_true")
    args = parser.parse_args()
    show = sp.latex if args.latex else sp.sstr
    for name in symsph.SCHEMES:
        sch = symsph.scheme(name)
        m = derive(name)
        print(f"== {name}: {sch.operator.describe()}")
        print("   M =", show(m.expression))
        transforms = symsph.dispersion(name, "wendland_c2").continuum_transform
        for i, (Phi, boundary) in enumerate(transforms):
            print(f"   L_{i} -> int_0^1 w(q) Phi dq + boundary,  Phi =", show(Phi), ",  boundary =", show(boundary))
        if name in SEED_FORMULAS:
            print("   seed formula:", show(SEED_FORMULAS[name]))
            print("   derived - seed =", seed_agreement(name))


if __name__ == "__main__":
    main()
