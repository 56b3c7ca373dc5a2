"""Command-line entry points: ``derive-orders``, ``symsph-simulate`` and ``symsph``.

    derive-orders                               # the full table
    derive-orders --scheme brookshaw --kernel wendland_c4 --json
    derive-orders --sound [--formulation NAME] [--kernel NAME] [--json]
    symsph run SCENE.toml --out DIR [--scheduler local | tcp://host:8786]
    symsph advise --code pysph --kernel WendlandQuinticC2 --hdx 1.3 --equation LaminarViscosity --wavelength 20
    symsph advise --code dualsphysics --kernel Wendland --hdx 1.3 --sound Artificial+DDT --wavelength 20
    symsph codes [--code NAME] [--check [--kernel K] [--hdx H]] [--json]
    symsph cache --info | --prune [--max-mb MB] | --clear

User errors (unknown names, bad options or values, refused resources) print one line and
exit with status 2; Ctrl-C cancels pending work and exits with 130.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from ..core import cache
from ..core.integrators import METHODS
from ..definitions.kernels import KERNELS, kernel
from ..definitions.schemes import SCHEMES, scheme
from .console import Parser, guarded
from .parallel import run_blocks
from ..definitions.lattices import LATTICES, lattice
from .records import format_lattice_table, format_sound_table, format_table, lattice_record, record, sound_record

__all__ = [
    "derive_orders_main",
    "orders_table",
    "sound_orders_table",
    "simulate_main",
    "symsph_main",
    "guarded",
    "Parser",
]


def _orders_block(scheme_name, kernel_name):
    from ..analysis.dispersion import orders

    return orders(scheme_name, kernel_name)


def _stability_block(scheme_name, kernel_name):
    from ..analysis.stability import analyse_stability

    return analyse_stability(scheme_name, kernel_name)


def _cached_block(what, scheme_name, kernel_name):
    """``(found, value)`` of one block from the cache, without computing it."""
    from ..analysis.dispersion import orders_lookup
    from ..analysis.stability import stability_lookup

    return (orders_lookup if what == "orders" else stability_lookup)(scheme_name, kernel_name)


def _block(what, scheme_name, kernel_name):
    return (_orders_block if what == "orders" else _stability_block)(scheme_name, kernel_name)


def _sound_block(name, kernel_name):
    from ..analysis.sound import catalogue_entry

    return catalogue_entry(name, kernel_name)


def sound_orders_table(formulations=None, kernels=None, jobs=1, progress=None):
    """``[(formulation, kernel, SoundOrders or reason refused, SoundStability or reason)]`` for the requested
    formulations of :data:`symsph.sound.CATALOGUE` and kernels (worker processes)."""
    from ..analysis.sound import CATALOGUE
    from ..core.errors import UnknownNameError

    formulations = list(dict.fromkeys(formulations or CATALOGUE))
    for f in formulations:
        if f not in CATALOGUE:
            raise UnknownNameError("sound formulation", f, tuple(CATALOGUE))
    kernels = list(dict.fromkeys(kernels or KERNELS))
    for k in kernels:
        kernel(k)
    blocks = [(f, k) for f in formulations for k in kernels]
    return run_blocks(
        _sound_block,
        blocks,
        jobs=jobs,
        progress=progress,
        cost=lambda b: 5.0 if "monaghan" in b[0] else 1.0,
        label=lambda b: f"sound: {b[0]} x {b[1]}",
    )


def _cost(block):
    """Rough relative cost for scheduling (most expensive first)."""
    what, s, k = block
    if what == "orders":
        return 1.0 + (2.0 if "gaussian" in k else 0.0) + (1.0 if s == "nested" else 0.0)
    if s == "nested":
        return 0.5
    return 3.0 + (3.0 if "spline" in k else 0.0)


def orders_table(schemes=None, kernels=None, jobs=1, progress=None, stability=False):
    """``[Orders]`` for every requested (scheme, kernel), computed only for those.

    With ``stability=True`` the items are ``(Orders, Stability)`` pairs.  Orders and
    stability are independent blocks; they run in up to ``jobs`` worker processes.
    """
    schemes = list(dict.fromkeys(schemes or SCHEMES))
    kernels = list(dict.fromkeys(kernels or KERNELS))
    for s in schemes:
        scheme(s)
    for k in kernels:
        kernel(k)
    pairs = [(s, k) for s in schemes for k in kernels]
    blocks = [("orders", s, k) for s, k in pairs]
    if stability:
        blocks += [("stability", s, k) for s, k in pairs]
    # what the cache already holds is read here; only the rest goes to worker processes
    by = {b: hit for b in blocks for found, hit in [_cached_block(*b)] if found}
    todo = [b for b in blocks if b not in by]
    results = run_blocks(
        _block, todo, jobs=jobs, progress=progress, cost=_cost, label=lambda b: f"{b[0]}: {b[1]} x {b[2]}"
    )
    by.update(zip(todo, results))
    if stability:
        return [(by[("orders", s, k)], by[("stability", s, k)]) for s, k in pairs]
    return [by[("orders", s, k)] for s, k in pairs]


def _cache_options(parser):
    parser.add_argument("--cache-dir", help="disk cache directory (default $SYMSPH_CACHE_DIR or ~/.cache/symsph)")
    parser.add_argument("--no-cache", action="store_true", help="do not read or write the disk cache")


def _apply_cache_options(args):
    if getattr(args, "cache_dir", None):
        cache.set_cache_dir(args.cache_dir)
    cache.set_enabled(not getattr(args, "no_cache", False))


def _jobs(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError("must be at least 1")
    return value


def derive_orders_main(argv=None):
    parser = Parser(
        prog="derive-orders",
        description="Derive the orders of approximation and the stability of SPH Laplacians "
        "from their exact dispersion relations.",
    )
    parser.add_argument(
        "--scheme",
        action="append",
        metavar="NAME",
        help=f"scheme to analyse (repeatable; default all: {', '.join(SCHEMES)})",
    )
    parser.add_argument(
        "--kernel",
        action="append",
        metavar="NAME",
        help=f"kernel to analyse (repeatable; default all: {', '.join(KERNELS)})",
    )
    parser.add_argument("--json", action="store_true", help="print a JSON list, one record per pair")
    parser.add_argument(
        "--jobs",
        type=_jobs,
        default=os.cpu_count() or 1,
        help="worker processes for cold derivations (default and maximum: number of cores)",
    )
    _cache_options(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.add_argument(
        "--no-stability", action="store_true", help="skip the stability scan and the time-step coefficients"
    )
    parser.add_argument(
        "--sound",
        action="store_true",
        help="the sound-wave table instead: orders of the phase-speed and damping errors",
    )
    parser.add_argument(
        "--formulation",
        action="append",
        metavar="NAME",
        help="with --sound: formulation to analyse (repeatable; default all)",
    )
    parser.add_argument(
        "--lattice",
        metavar="NAME",
        help="the orders on a lattice instead (line, square, hexagonal, cubic, bcc, fcc, or all; "
        "stability per spacing: symsph.zone_stability)",
    )
    args = parser.parse_args(argv)
    if args.lattice and args.sound:
        parser.error("--lattice is for the Laplacian table (the sound waves are 1D for now)")
    if args.formulation and not args.sound:
        parser.error("--formulation needs --sound")
    if args.sound and args.scheme:
        parser.error("--scheme is for the Laplacian table; with --sound use --formulation")

    def work():
        for s in args.scheme or ():
            scheme(s)
        for k in args.kernel or ():
            kernel(k)
        _apply_cache_options(args)
        progress = None if args.quiet else (lambda msg: print(f"derive-orders: {msg}", file=sys.stderr, flush=True))
        if args.sound:
            return sound_orders_table(args.formulation, args.kernel, jobs=args.jobs, progress=progress)
        if args.lattice:
            names = LATTICES if args.lattice == "all" else (lattice(args.lattice).name,)
            return [(name, _lattice_rows(name, args.scheme, args.kernel, progress)) for name in names]
        return orders_table(
            args.scheme, args.kernel, jobs=args.jobs, progress=progress, stability=not args.no_stability
        )

    status, rows = guarded("derive-orders", work)
    if status is not None:
        return status
    if args.sound:
        print(json.dumps([sound_record(r) for r in rows], indent=1) if args.json else format_sound_table(rows))
        return 0
    if args.lattice:
        if args.json:
            print(
                json.dumps(
                    [
                        lattice_record(s, k, name, o)
                        if not isinstance(o, str)
                        else {"scheme": s, "kernel": k, "lattice": name, "refused": o}
                        for name, table in rows
                        for s, k, o in table
                    ],
                    indent=1,
                )
            )
        else:
            print("\n\n".join(format_lattice_table(table, name) for name, table in rows))
        return 0
    if args.json:
        print(json.dumps([record(*(row if isinstance(row, tuple) else (row,))) for row in rows], indent=1))
    else:
        print(format_table(rows))
    return 0


def _lattice_rows(lattice_name, schemes, kernels, progress):
    """``[(scheme, kernel, LatticeOrders or the refusal)]`` on one lattice."""
    from ..core.errors import KernelError
    from ..definitions.radial import member
    from ..definitions.vector_schemes import VECTOR_SCHEMES, vector_scheme
    from ..derivation.poisson import lattice_orders

    lat = lattice(lattice_name)
    rows = []
    for s in schemes or VECTOR_SCHEMES:
        for k in kernels or KERNELS:
            if progress:
                progress(f"{s} x {k} on {lat.name}")
            try:
                rows.append((s, k, lattice_orders(vector_scheme(s), member(k, lat.dimension))))
            except KernelError:
                if kernels:  # asked for by name: a one-line error
                    raise
                rows.append((s, k, f"1D constructions, no {lat.dimension}D member"))
    return rows


def _number(text):
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def simulate_main(argv=None):
    """``symsph-simulate``: run one Fourier mode on a particle lattice; predicted vs measured M."""
    from .. import simulate

    parser = Parser(
        prog="symsph-simulate",
        description="Measure M(K, phi) by direct particle simulation of one Fourier mode "
        "and compare with the derived dispersion relation.",
    )
    parser.add_argument("--scheme", required=True, help=f"one of {', '.join(simulate.SCHEMES)}")
    parser.add_argument("--kernel", required=True, help=f"one of {', '.join(KERNELS)}")
    parser.add_argument("--K", type=_number, required=True, help="wavelength / h (h = support radius)")
    parser.add_argument("--phi", type=_number, required=True, help="dx / h")
    parser.add_argument("--method", default="rk4", choices=sorted(METHODS))
    parser.add_argument("--A", type=_number, default=1.0, help="diffusion coefficient is A^2")
    parser.add_argument(
        "--safety",
        type=_number,
        default=simulate.SAFETY,
        help="time step as a fraction of the Gershgorin-bound stability limit",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON record")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    args = parser.parse_args(argv)
    progress = None if args.quiet else (lambda msg: print(f"symsph-simulate: {msg}", file=sys.stderr, flush=True))

    def work():
        scheme(args.scheme)
        kernel(args.kernel)
        res = simulate.mode_multiplier(
            args.scheme,
            args.kernel,
            args.K,
            args.phi,
            A=args.A,
            method=args.method,
            safety=args.safety,
            progress=progress,
        )
        from ..analysis.dispersion import dispersion

        return res, float(dispersion(args.scheme, args.kernel).multiplier(res.K_realised, args.phi, precision=40))

    status, value = guarded("symsph-simulate", work)
    if status is not None:
        return status
    result, predicted = value
    rel = abs(result.M_sim - predicted) / abs(predicted) if predicted else abs(result.M_sim)
    if args.json:
        rec = result.as_dict()
        rec.update(M_predicted=predicted, relative_difference=rel)
        print(json.dumps(rec, indent=1))
    else:
        print(
            f"{args.scheme} x {args.kernel}: K = {result.K_realised:.12g} (requested {args.K:.12g}), "
            f"phi = {args.phi:.12g}"
        )
        print(
            f"  lattice: {result.n_particles} particles, {result.n_wavelengths} wavelength(s), "
            f"{result.neighbours_per_particle:.0f} neighbours each; {result.method}, dt = {result.dt:.4g}, "
            f"{result.steps} steps, {result.seconds:.2f} s"
        )
        print(f"  M predicted (ADR, 40 digits) = {predicted:.15g}")
        print(
            f"  M measured (simulation)      = {result.M_sim:.15g}   (uncorrected for the "
            f"integrator: {result.M_sim_raw:.15g})"
        )
        print(f"  relative difference          = {rel:.2e}   (rounding allows about {result.accuracy:.1e})")
    return 0


def _cache_info_text(data):
    lines = [
        f"symsph cache: {data['folder']}" + ("" if data["is_cache"] else " (not created yet)"),
        f"  {data['entries']} entries, {data['bytes'] / 2**20:.2f} MB "
        f"(cap {data['max_bytes'] / 2**20:.0f} MB, $SYMSPH_CACHE_MAX_MB)",
    ]
    for step, st in data["steps"].items():
        lines.append(f"  {step:16s} {st['entries']:5d} entries  {st['bytes'] / 2**20:8.2f} MB")
    return "\n".join(lines)


def _param(text):
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {value!r}") from None


def _bar(prog):
    """Progress lines on stderr (``progress(message)``, the one interface; readable in logs)."""

    def show(message):
        print(f"{prog}: {message}", file=sys.stderr, flush=True)

    return show


def _advise(args, progress):
    from ..analysis.advice import advise, advise_sound, format_advice, format_sound_advice

    if args.sound:
        a = advise_sound(
            args.code,
            args.sound,
            args.kernel,
            args.hdx,
            args.wavelength,
            target=args.target,
            method=args.method,
            params=dict(args.param or ()),
            alternatives=not args.no_alternatives,
            count=args.count,
            progress=progress,
        )
        return json.dumps(a.to_dict(), indent=1) if args.json else format_sound_advice(a)
    a = advise(
        args.code,
        args.equation,
        args.kernel,
        args.hdx,
        args.wavelength,
        target=args.target,
        method=args.method,
        params=dict(args.param or ()),
        alternatives=not args.no_alternatives,
        count=args.count,
        progress=progress,
        allow_flagged=args.allow_flagged,
    )
    return json.dumps(a.to_dict(), indent=1) if args.json else format_advice(a)


def _codes_text(args, progress):
    from ..analysis import codes

    names = [args.code] if args.code else list(codes.CODES)
    for n in names:
        codes.code(n)
    if args.check:
        found = [f for n in names for f in codes.check(n, args.kernel, args.hdx, progress=progress)]
        if args.json:
            return json.dumps([f.to_dict() for f in found], indent=1)
        lines = []
        for f in found:
            lines.append(f"{f.code} {f.equation}: {f.kind}: {f.text}")
        return "\n".join(lines)
    rows = []
    for n in names:
        entry = codes.code(n)
        for eq_name, eq in entry.equations.items():
            rows.append(
                {
                    "code": n,
                    "equation": eq_name,
                    "acts_on": eq.acts_on,
                    "nu": eq.coefficient,
                    "parameters": sorted(set(eq.defaults) | set(eq.required)),
                    "source": eq.source,
                    "kernels": list(entry.kernels),
                }
            )
        from ..analysis.codes import SOUND_FORMS

        for form_name, form in SOUND_FORMS.get(n, {}).items():
            rows.append(
                {
                    "code": n,
                    "equation": form_name,
                    "acts_on": "sound wave",
                    "nu": "",
                    "parameters": sorted(form.parameters),
                    "source": form.source,
                    "kernels": list(form.kernels or entry.kernels),
                }
            )
    if args.json:
        return json.dumps(rows, indent=1)
    header = f"{'code':12s} {'equation':60s} {'acts on':11s} coefficient (or parameters)"
    return "\n".join(
        [header, "-" * len(header)]
        + [
            f"{r['code']:12s} {r['equation']:60s} {r['acts_on']:11s}"
            + (f" nu = {r['nu']}" if r["nu"] else f" ({', '.join(r['parameters'])})")
            for r in rows
        ]
    )


def symsph_main(argv=None):
    """``symsph run SCENE.toml [--out DIR]``, ``symsph cache ...`` and ``symsph clear-cache``."""
    parser = Parser(prog="symsph", description="symsph: run scenes, manage the cache.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    run = sub.add_parser("run", help="run one scene (a TOML file)")
    run.add_argument("scene")
    run.add_argument("--out", help="output folder (default: scene-output/<scene name>)")
    run.add_argument("--jobs", type=_jobs, default=os.cpu_count() or 1)
    run.add_argument(
        "--scheduler",
        help="run the blocks on Dask: 'local' (a LocalCluster of --jobs workers) or a "
        "scheduler address such as tcp://host:8786 (pip install 'symsph[distributed]')",
    )
    _cache_options(run)
    run.add_argument("--quiet", action="store_true")
    run.add_argument("--steps", action="store_true", help="print the steps that ran and those from the cache")
    clear = sub.add_parser("clear-cache", help="delete what symsph wrote in the disk cache")
    clear.add_argument("--cache-dir")
    cache_cmd = sub.add_parser("cache", help="inspect, prune or clear the disk cache")
    cache_cmd.add_argument("--cache-dir")
    what = cache_cmd.add_mutually_exclusive_group(required=True)
    what.add_argument("--info", action="store_true", help="folder, entries and size per step")
    what.add_argument("--prune", action="store_true", help="remove least recently used entries above the cap")
    what.add_argument("--clear", action="store_true", help="remove every entry symsph wrote")
    cache_cmd.add_argument("--max-mb", type=_number, help="cap for --prune (default $SYMSPH_CACHE_MAX_MB or 500)")
    cache_cmd.add_argument("--json", action="store_true")
    adv = sub.add_parser(
        "advise",
        help="how wrong, how stable and how costly one code's equation is, and what "
        "is better (in the code's own conventions)",
        description="How wrong, how stable and how costly one code's viscosity, diffusion or "
        "sound-wave equation is at the code's own h/dx, and which kernel and h/dx of "
        "the same code would be better.  Units are the code's: --hdx is h_code/dx "
        "with h_code the code's smoothing length (PySPH, DualSPHysics: support "
        "radius / 2 for the cubic spline and Wendland kernels, / 3 for the quintic "
        "spline and Gaussian); --wavelength-over-dx is lambda/dx.  Answers: "
        "B = M - 1 (the relative error of the decay rate), the explicit dt_max "
        "in h_code^2/nu (sound: dt c/dx), the cost in neighbours per unit time.",
    )
    adv.add_argument("--code", required=True, help="pysph, dualsphysics, sphinxsys or textbook")
    adv.add_argument("--kernel", required=True, help="the code's kernel class (e.g. WendlandQuinticC2)")
    adv.add_argument(
        "--hdx",
        required=True,
        type=_number,
        help="h_code/dx, the code's smoothing length over the particle spacing (e.g. 1.3)",
    )
    which = adv.add_mutually_exclusive_group(required=True)
    which.add_argument("--equation", help="a viscosity or diffusion equation (full path or unambiguous last parts)")
    which.add_argument("--sound", metavar="FORM", help="the code's sound-wave equations (symsph codes lists them)")
    adv.add_argument(
        "--wavelength-over-dx",
        "--wavelength",
        dest="wavelength",
        required=True,
        type=_number,
        metavar="L",
        help="lambda/dx: the wave's length in particle spacings (>= 2)",
    )
    adv.add_argument(
        "--target",
        type=_number,
        help="|B| (with --sound: |phase error|) the alternatives must reach (default: this configuration's)",
    )
    adv.add_argument("--method", default="rk4", help="explicit method for dt_max: euler, rk2, rk4")
    adv.add_argument(
        "--param",
        action="append",
        type=_param,
        metavar="NAME=VALUE",
        help="an equation parameter (e.g. eta=0.01; h=... for length-unit dependent terms)",
    )
    adv.add_argument("--count", type=_jobs, default=5, help="how many alternatives (default 5)")
    adv.add_argument("--no-alternatives", action="store_true", help="skip the search for alternatives")
    adv.add_argument(
        "--allow-flagged",
        action="store_true",
        help="also offer alternatives that 'symsph codes --check' flags (undamped 2 dx wave, "
        "anti-diffusive, length-unit dependent, unstable), with their flags",
    )
    adv.add_argument("--json", action="store_true", help="print the answer as JSON")
    adv.add_argument("--quiet", action="store_true", help="no progress bar")
    _cache_options(adv)
    cds = sub.add_parser("codes", help="the catalogue of real codes' operators, and derived findings (--check)")
    cds.add_argument("--code", help="one code (default: all)")
    cds.add_argument("--check", action="store_true", help="derive each equation's findings")
    cds.add_argument("--kernel", help="kernel class for --check (default: the code's first)")
    cds.add_argument("--hdx", type=_number, default=1.3, help="h/dx for --check (default 1.3)")
    cds.add_argument("--json", action="store_true")
    cds.add_argument("--quiet", action="store_true", help="no progress bar")
    _cache_options(cds)
    args = parser.parse_args(argv)
    if args.command in ("advise", "codes"):
        progress = None if args.quiet else _bar(f"symsph {args.command}")

        def answer():
            _apply_cache_options(args)
            return (_advise if args.command == "advise" else _codes_text)(args, progress)

        status, text = guarded("symsph", answer)
        if status is not None:
            return status
        print(text)
        return 0
    if args.command in ("clear-cache", "cache"):

        def manage():
            if args.cache_dir:
                cache.set_cache_dir(args.cache_dir)
            if args.command == "clear-cache" or args.clear:
                n = cache.clear_cache()
                return f"symsph: removed {n} entries from {cache.cache_dir()}"
            if args.prune:
                n = cache.prune(None if args.max_mb is None else args.max_mb * 2**20)
                return f"symsph: pruned {n} entries from {cache.cache_dir()}"
            data = cache.info()
            return json.dumps(data, indent=1) if args.json else _cache_info_text(data)

        status, text = guarded("symsph", manage)
        if status is not None:
            return status
        print(text)
        return 0
    from .scenes import run_scene

    progress = None if args.quiet else (lambda m: print(f"symsph: {m}", file=sys.stderr, flush=True))

    def work():
        _apply_cache_options(args)
        return run_scene(args.scene, args.out, jobs=args.jobs, progress=progress, scheduler=args.scheduler)

    status, result = guarded("symsph", work)
    if status is not None:
        return status
    for path in result.files:
        print(path)
    if args.steps:
        for step in result.steps:
            print(f"ran {step}")
        for step in result.cached:
            print(f"cached {step}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(derive_orders_main())
