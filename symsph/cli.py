"""Command-line entry points.

``derive-orders`` derives the orders of approximation of the SPH Laplacians:

    derive-orders                               # the full table
    derive-orders --scheme brookshaw --kernel wendland_c4 --json

User errors (unknown names, bad options) print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from . import cache
from .errors import SymsphError
from .kernels import KERNELS, kernel
from .schemes import SCHEMES, scheme

__all__ = ["derive_orders_main", "orders_table"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _compute(pair, cache_dir, use_cache):
    from .dispersion import orders
    if cache_dir:
        cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)
    return orders(*pair)


def orders_table(schemes=None, kernels=None, jobs=1, progress=None, cache_dir=None, use_cache=True):
    """``[Orders]`` for every requested (scheme, kernel), computed only for those."""
    schemes = list(dict.fromkeys(schemes or SCHEMES))
    kernels = list(dict.fromkeys(kernels or KERNELS))
    for s in schemes:
        scheme(s)
    for k in kernels:
        kernel(k)
    pairs = [(s, k) for s in schemes for k in kernels]
    results = {}
    start = time.perf_counter()

    def report(done, pair):
        if progress:
            progress(f"[{done}/{len(pairs)}] {pair[0]} x {pair[1]} ({time.perf_counter() - start:.1f} s)")

    if jobs > 1 and len(pairs) > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(_compute, p, cache_dir, use_cache): p for p in pairs}
            for n, fut in enumerate(as_completed(futures), 1):
                results[futures[fut]] = fut.result()
                report(n, futures[fut])
    else:
        for n, p in enumerate(pairs, 1):
            results[p] = _compute(p, cache_dir, use_cache)
            report(n, p)
    return [results[p] for p in pairs]


def _order_cell(o):
    if o.order_phi is None:
        return "-"
    vals = set(v for v in o.order_phi_by_residue.values() if v is not None)
    if len(vals) > 1:
        detail = ",".join(f"{v}" for v in o.order_phi_by_residue.values())
        return f"{o.order_phi} (N mod {o.residue_modulus}: {detail})"
    return str(o.order_phi)


def _display(text):
    """Short form of an exact expression for the table (the JSON keeps the exact string)."""
    import sympy as sp
    from .symbols import K as Ksym, N as Nsym, phi as phisym
    expr = sp.sympify(text, locals={"K": Ksym, "N": Nsym, "phi": phisym})

    def short(e):
        if e.has(sp.erf) or any(isinstance(a, sp.exp) and not a.free_symbols for a in e.atoms(sp.exp)):
            e = sp.N(e, 4)
        return sp.sstr(e)

    pw = [p for p in sp.Mul.make_args(expr) if isinstance(p, sp.Piecewise)]
    if not pw:
        return short(expr)
    rest = sp.Mul(*[f for f in sp.Mul.make_args(expr) if not isinstance(f, sp.Piecewise)])
    cases = []
    for value, cond in pw[0].args:
        if cond is sp.true:
            continue
        residues = [c.rhs for c in (cond.args if isinstance(cond, sp.Or) else (cond,))]
        modulus = (cond.args[0] if isinstance(cond, sp.Or) else cond).lhs.args[1]
        cases.append(f"N%{modulus}={','.join(map(str, residues))}: {short(rest * value)}")
    return "; ".join(cases)


def _format_table(rows):
    header = ["scheme", "kernel", "C^s", "order_phi", "generic", "order_K", "convergence",
              "leading phi term (K -> oo)"]
    body = []
    for o in rows:
        conv = "unconditional" if o.unconditional else (o.condition or "")
        smooth = "inf" if o.smoothness == float("inf") else str(o.smoothness)
        body.append([o.scheme, o.kernel, smooth, _order_cell(o), str(o.order_phi_generic),
                     str(o.order_K), conv, _display(o.leading_term_large_K)])
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header) - 1)]
    lines = []
    for r in [header] + body:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r[:-1], widths)) + "  " + r[-1])
        if r is header:
            lines.append("  ".join("-" * w for w in widths) + "  " + "-" * len(header[-1]))
    return "\n".join(lines)


def derive_orders_main(argv=None):
    parser = _Parser(prog="derive-orders",
                     description="Derive the orders of approximation of SPH Laplacians from their "
                                 "exact dispersion relations.")
    parser.add_argument("--scheme", action="append", metavar="NAME",
                        help=f"scheme to analyse (repeatable; default all: {', '.join(SCHEMES)})")
    parser.add_argument("--kernel", action="append", metavar="NAME",
                        help=f"kernel to analyse (repeatable; default all: {', '.join(KERNELS)})")
    parser.add_argument("--json", action="store_true", help="print a JSON list, one record per pair")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="worker processes for cold derivations (default: number of cores)")
    parser.add_argument("--cache-dir", help="disk cache directory (default $SYMSPH_CACHE_DIR or ~/.cache/symsph)")
    parser.add_argument("--no-cache", action="store_true", help="do not read or write the disk cache")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    try:
        for s in args.scheme or ():
            scheme(s)
        for k in args.kernel or ():
            kernel(k)
        if args.cache_dir:
            cache.set_cache_dir(args.cache_dir)
        cache.set_enabled(not args.no_cache)
        progress = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
        rows = orders_table(args.scheme, args.kernel, jobs=args.jobs, progress=progress,
                            cache_dir=args.cache_dir, use_cache=not args.no_cache)
    except SymsphError as exc:
        print(f"derive-orders: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("derive-orders: interrupted", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps([o.as_record() for o in rows], indent=1))
    else:
        print(_format_table(rows))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(derive_orders_main())
