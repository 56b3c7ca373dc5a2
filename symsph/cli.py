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

__all__ = ["derive_orders_main", "orders_table", "record", "simulate_main", "symsph_main", "guarded"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def guarded(prog, work):
    """Run ``work()``; a user error prints one line and gives exit status 2, Ctrl-C 130.

    Returns ``(status, value)``; ``status`` is ``None`` when ``work`` succeeded.
    """
    try:
        return None, work()
    except SymsphError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2, None
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130, None


def _compute(pair, cache_dir, use_cache, with_stability=False):
    from .dispersion import orders
    if cache_dir:
        cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)
    if with_stability:
        from .stability import analyse_stability
        return orders(*pair), analyse_stability(*pair)
    return orders(*pair)


def orders_table(schemes=None, kernels=None, jobs=1, progress=None, cache_dir=None, use_cache=True,
                 stability=False):
    """``[Orders]`` for every requested (scheme, kernel), computed only for those.

    With ``stability=True`` the items are ``(Orders, Stability)`` pairs.
    """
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
            futures = {pool.submit(_compute, p, cache_dir, use_cache, stability): p for p in pairs}
            for n, fut in enumerate(as_completed(futures), 1):
                results[futures[fut]] = fut.result()
                report(n, futures[fut])
    else:
        for n, p in enumerate(pairs, 1):
            results[p] = _compute(p, cache_dir, use_cache, stability)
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


def record(row):
    """One JSON record: the orders, and the stability verdict when it was computed."""
    o, st = row if isinstance(row, tuple) else (row, None)
    rec = o.as_record()
    if st is not None:
        rec.update({k: v for k, v in st.as_record().items() if k not in ("scheme", "kernel")})
    return rec


def _stable_cell(st):
    if st is None:
        return "-"
    if st.stable:
        return "yes"
    spans = ", ".join(f"[{a:.3g},{b:.3g}]" for a, b in st.failing_phi_intervals[:2])
    more = f" +{len(st.failing_phi_intervals) - 2}" if len(st.failing_phi_intervals) > 2 else ""
    return f"no: phi in {spans}{more}"


def _format_table(rows):
    header = ["scheme", "kernel", "C^s", "order_phi", "generic", "order_K", "convergence", "stable",
              "leading phi term (K -> oo)"]
    body = []
    for row in rows:
        o, st = row if isinstance(row, tuple) else (row, None)
        conv = "unconditional" if o.unconditional else (o.condition or "")
        smooth = "inf" if o.smoothness == float("inf") else str(o.smoothness)
        body.append([o.scheme, o.kernel, smooth, _order_cell(o), str(o.order_phi_generic),
                     str(o.order_K), conv, _stable_cell(st), _display(o.leading_term_large_K)])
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
    parser.add_argument("--no-stability", action="store_true",
                        help="skip the short-wave stability scan and the time-step coefficients")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    def work():
        for s in args.scheme or ():
            scheme(s)
        for k in args.kernel or ():
            kernel(k)
        if args.cache_dir:
            cache.set_cache_dir(args.cache_dir)
        cache.set_enabled(not args.no_cache)
        progress = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
        return orders_table(args.scheme, args.kernel, jobs=args.jobs, progress=progress,
                            cache_dir=args.cache_dir, use_cache=not args.no_cache,
                            stability=not args.no_stability)
    status, rows = guarded("derive-orders", work)
    if status is not None:
        return status
    if args.json:
        print(json.dumps([record(row) for row in rows], indent=1))
    else:
        print(_format_table(rows))
    return 0


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    return value


def simulate_main(argv=None):
    """``symsph-simulate``: run one Fourier mode on a particle lattice; predicted vs measured M."""
    from . import simulate
    parser = _Parser(prog="symsph-simulate",
                     description="Measure M(K, phi) by direct particle simulation of one Fourier mode "
                                 "and compare with the derived dispersion relation.")
    parser.add_argument("--scheme", required=True, help=f"one of {', '.join(SCHEMES)}")
    parser.add_argument("--kernel", required=True, help=f"one of {', '.join(KERNELS)}")
    parser.add_argument("--K", type=_positive_float, required=True, help="wavelength / h (h = support radius)")
    parser.add_argument("--phi", type=_positive_float, required=True, help="dx / h")
    parser.add_argument("--method", default="rk4", choices=sorted(simulate.INTEGRATORS))
    parser.add_argument("--A", type=_positive_float, default=1.0, help="diffusion coefficient is A^2")
    parser.add_argument("--safety", type=_positive_float, default=simulate.SAFETY,
                        help="time step as a fraction of the Gershgorin-bound stability limit")
    parser.add_argument("--json", action="store_true", help="print one JSON record")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    args = parser.parse_args(argv)
    progress = None if args.quiet else (lambda msg: print(f"symsph-simulate: {msg}", file=sys.stderr, flush=True))
    def work():
        scheme(args.scheme)
        kernel(args.kernel)
        res = simulate.mode_multiplier(args.scheme, args.kernel, args.K, args.phi, A=args.A,
                                       method=args.method, safety=args.safety, progress=progress)
        from .dispersion import dispersion
        return res, float(dispersion(args.scheme, args.kernel).multiplier(res.K_realised, args.phi, precision=40))
    status, value = guarded("symsph-simulate", work)
    if status is not None:
        return status
    result, predicted = value
    rel = abs(result.M_sim - predicted) / abs(predicted) if predicted else abs(result.M_sim)
    if args.json:
        record = result.as_dict()
        record.update(M_predicted=predicted, relative_difference=rel)
        print(json.dumps(record, indent=1))
    else:
        print(f"{args.scheme} x {args.kernel}: K = {result.K_realised:.12g} (requested {args.K:.12g}), "
              f"phi = {args.phi:.12g}")
        print(f"  lattice: {result.n_particles} particles, {result.n_wavelengths} wavelength(s), "
              f"{result.neighbours_per_particle:.0f} neighbours each; {result.method}, dt = {result.dt:.4g}, "
              f"{result.steps} steps, {result.seconds:.2f} s")
        print(f"  M predicted (ADR, 40 digits) = {predicted:.15g}")
        print(f"  M measured (simulation)      = {result.M_sim:.15g}   (uncorrected for the "
              f"integrator: {result.M_sim_raw:.15g})")
        print(f"  relative difference          = {rel:.2e}")
    return 0


def symsph_main(argv=None):
    """``symsph run SCENE.toml [--out DIR]`` and ``symsph clear-cache``."""
    parser = _Parser(prog="symsph", description="symsph: run scenes, manage the cache.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run one scene (a TOML file)")
    run.add_argument("scene")
    run.add_argument("--out", help="output folder (default: scene-output/<scene name>)")
    run.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    run.add_argument("--cache-dir")
    run.add_argument("--no-cache", action="store_true")
    run.add_argument("--quiet", action="store_true")
    run.add_argument("--steps", action="store_true", help="print the steps that ran")
    clear = sub.add_parser("clear-cache", help="delete the disk cache")
    clear.add_argument("--cache-dir")
    args = parser.parse_args(argv)
    if args.command == "clear-cache":
        if args.cache_dir:
            cache.set_cache_dir(args.cache_dir)
        cache.clear_cache()
        print(f"symsph: cleared {cache.cache_dir()}")
        return 0
    from .scenes import run_scene
    progress = None if args.quiet else (lambda m: print(f"symsph: {m}", file=sys.stderr, flush=True))
    def work():
        if args.cache_dir:
            cache.set_cache_dir(args.cache_dir)
        cache.set_enabled(not args.no_cache)
        return run_scene(args.scene, args.out, jobs=args.jobs, cache_dir=args.cache_dir,
                         use_cache=not args.no_cache, progress=progress)
    status, result = guarded("symsph", work)
    if status is not None:
        return status
    for path in result.files:
        print(path)
    if args.steps:
        for step in result.steps:
            print(f"step {step}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(derive_orders_main())
