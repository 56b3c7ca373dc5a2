"""Sentences of the documentation that state a computed fact, generated from the computation.

A sentence that states a limit, an order, a threshold, a list of kernels, a verdict or a
time is not typed by hand: it sits between the markers ``<!-- claim:NAME -->`` and
``<!-- /claim -->`` in a Markdown page (the README or ``docs/``), and :func:`render` writes
it from the computation that decides it (the cached analysis, or a benchmark's results
file).  ``python -m symsph.studies.claims`` rewrites every marked block in place;
``--check`` only reports stale ones (a test runs it), so a change of the analysis that
changes a sentence fails until the documentation says what is computed.

>>> sorted(CLAIMS)[:2]
['background-pressure-stability', 'continuum-verdicts']
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

#: name -> function returning the claim's Markdown (no trailing newline)
CLAIMS = {}
MARKER = re.compile(r"(<!-- claim:(?P<name>[a-z0-9-]+) -->\n)(?P<body>.*?)\n?(<!-- /claim -->)", re.S)
#: the checkout's root: benchmark results files are read from there
ROOT = Path(__file__).resolve().parents[2]


def claim(name):
    def register(function):
        CLAIMS[name] = function
        return function

    return register


def _g(value, digits=3):
    return f"{float(value):.{digits}g}"


def _hdx(phi):
    return f"{1 / phi:g}"


def _kernel_list(names):
    labels = [f"`{k}`" for k in names]
    if len(labels) <= 1:
        return "".join(labels) or "none"
    return ", ".join(labels[:-1]) + " and " + labels[-1]


def summation_limit(kernel_name, phi):
    """``mu/rho_hat - 1`` at ``phi``, from the kernel's own lattice sums (float64), with
    ``rho_hat = phi sum_j w(j phi)`` and ``mu = -phi sum_j (j phi) w'(j phi)``."""
    import numpy as np
    from ..definitions.kernels import kernel

    k = kernel(kernel_name)
    j = np.arange(1, int(1 / phi) + 2)
    x = j * phi
    rho = phi * (float(k.value(0.0)) + 2 * float(np.sum(k.value(x))))
    mu = -2 * phi * float(np.sum(x * k.value(x, 1)))
    return mu / rho - 1


#: the K at which the K -> oo phase error is read: its O(1/K^2) approach is below 1e-8 there
_K_LIMIT = 1e6


@claim("summation-phase-limit")
def _summation_phase_limit():
    from ..analysis import sound

    kernel_name, spacings = "wendland_c4", (1 / 4, 1 / 5, 1 / 7.3)
    holds, differs = [], []
    for name, kw in sound.CATALOGUE.items():
        if kw.get("density", "summation") != "summation":
            continue
        w = sound.wave(kernel=kernel_name, **kw)
        limits = [(ph, float(w.phase_speed_error(_K_LIMIT, ph)), summation_limit(kernel_name, ph)) for ph in spacings]
        # agreement to 1e-6 relative: the O(1/K^2) approach at K = 1e6 is far below it
        if all(abs(a - b) <= 1e-6 * abs(b) for _, a, b in limits):
            holds.append(name)
        else:
            differs.append((name, limits[0]))
    text = (
        f"With summation density the phase error tends to `mu/rho_hat - 1` as `K -> oo` at fixed `phi`, "
        f"where `mu = -phi sum_j (j phi) w'(j phi)`, for {_kernel_list(holds)}; a constant that vanishes "
        f"only as `phi -> 0`."
    )
    for name, (ph, a, b) in differs:
        text += (
            f" For `{name}` the limit also carries the `W''` lattice sum of the background pressure: "
            f"with `{kernel_name}` at `phi = 1/{_hdx(ph)}` it is `{_g(a)}` against `mu/rho_hat - 1 = {_g(b)}` "
            f"({_g(a / b, 2)} times)."
        )
    return (
        text
        + f" (Read at `K = {_K_LIMIT:g}` for `{kernel_name}` at `1/phi = "
        + ", ".join(_hdx(p) for p in spacings)
        + "`.)"
    )


def _background_forms():
    from ..analysis import sound

    return [
        n
        for n, kw in sound.CATALOGUE.items()
        if kw.get("pressure") == "symmetric"
        and kw.get("background")
        and not kw.get("delta_sph")
        and not kw.get("viscosity")
    ]


@claim("background-pressure-stability")
def _background_pressure_stability():
    from ..definitions.kernels import KERNELS
    from ..analysis import sound

    lines = []
    spacings = sound.STABILITY_SPACINGS
    for name in _background_forms():
        stable, unstable = [], []
        for k in KERNELS:
            st = sound.catalogue_stability(name, k)
            if st.lattice_summary == "stable":
                stable.append(k)
            else:
                first = min(st.unstable_spacings, key=lambda p: 1 / p) if st.unstable_spacings else None
                unstable.append((k, first, st))
        line = (
            f"- `{name}` on the {len(spacings)} summary lattices (`h/dx = "
            f"{_hdx(spacings[0])} ... {_hdx(spacings[-1])}`, edge neighbour excluded): "
            + (f"stable with {_kernel_list(stable)}." if stable else "unstable with every kernel")
            + (
                ""
                if stable or len({st.unstable_spacings for _, _, st in unstable}) > 1
                else f" at every lattice, growing by up to `{_g(max(st.max_growth for *_, st in unstable))} c/h`."
            )
        )
        if (
            not stable
            and len({st.unstable_spacings for _, _, st in unstable}) == 1
            and len(unstable[0][2].unstable_spacings) == len(spacings)
        ):
            lines.append(line)
            continue
        for k, first, st in unstable:
            grows = [p for p in spacings if p in st.unstable_spacings]
            tail = [p for p in spacings if 1 / p >= 1 / first]
            where = (
                f"at every one from `h/dx = {_hdx(first)}`"
                if grows == tail
                else f"at `h/dx = {', '.join(_hdx(p) for p in grows)}`"
            )
            line += f" `{k}` grows {where}, by up to `{_g(st.max_growth)} c/h`."
        lines.append(line)
    return "\n".join(lines)


@claim("continuum-verdicts")
def _continuum_verdicts():
    from ..definitions.kernels import KERNELS
    from ..analysis import sound, sound_stability

    rows = []
    for name in sound.CATALOGUE:
        for k in KERNELS:
            st = sound.catalogue_stability(name, k)
            if st.continuum != "stable" and st.long_wave != "unstable":
                rows.append((name, k, st))
    if not rows:
        return (
            "Every catalogue formulation's SPH continuum (`dx -> 0` at fixed `h`) is as stable as its long-wave limit."
        )
    text = (
        "Where the long-wave verdict (`w.long_wave_stability()`) and the continuum verdict over every `K` "
        "(`w.continuum_stability()`) differ:\n"
    )
    for name, k, st in rows:
        lo, hi = min(b[0] for b in st.continuum_bands), max(b[1] for b in st.continuum_bands)
        if lo <= 1.001 * sound_stability.K_SAMPLED:
            span = f"every `K` below `{_g(hi)}` (down to the smallest sampled, `K = {_g(lo)}`)"
        elif len(st.continuum_bands) > 1:
            span = f"{len(st.continuum_bands)} bands in `{_g(lo)} < K < {_g(hi)}`"
        else:
            span = f"`{_g(lo)} < K < {_g(hi)}`"
        text += (
            f"\n- `{name}` x `{k}`: long waves {st.long_wave}, the continuum grows on {span}, "
            f"fastest `{_g(st.continuum_growth)} c/h` at `K = {_g(st.continuum_K_at_growth)}`."
        )
    return text


def _results(name):
    path = ROOT / "benchmarks" / "results" / name
    return json.loads(path.read_text())


def _machine(data):
    m = data.get("machine", {})
    if isinstance(m, dict):
        return f"{m.get('cpus', '?')} cores, Python {m.get('python', '?')}, {m.get('platform', '?')}"
    return str(m)


@claim("derive-orders-timing")
def _derive_orders_timing():
    d = _results("derivation.json")
    cpu = d["cpu_orders_s"] + d["cpu_stability_s"]
    slow = d["slowest_blocks"][0]
    return (
        f"Measured by `benchmarks/derivation.py` on {_machine(d)} (`benchmarks/results/derivation.json`; "
        f"timings on a shared machine vary by 10-20 %): cold `derive-orders` (empty cache, {d['jobs']} "
        f"jobs) takes {_g(d['cold_s'], 2)} s wall and {_g(cpu, 2)} s of CPU ({_g(d['cpu_stability_s'], 2)} s "
        f"stability scans, {_g(d['cpu_orders_s'], 2)} s orders; slowest block: {slow['block']}, "
        f"{_g(slow['cpu_s'], 2)} s); warm, {_g(d['warm_s'], 2)} s; the first "
        f"`dispersion(...).multiplier(...)` in a fresh process with a warm cache "
        f"{_g(1e3 * d['first_multiplier_warm_cache_s'], 2)} ms after the import; `import symsph` "
        f"{_g(d['ratio_import_symsph_over_sympy_numpy'], 2)} times `import sympy, numpy`."
    )


@claim("report-timing")
def _report_timing():
    d = _results("scenes.json")
    return (
        f"From an empty cache the report's scenes take {_g(d['full_report_cold_s'], 2)} s (without the PDF), "
        f"a rebuild with everything cached {_g(d['full_report_warm_s'], 2)} s (`benchmarks/scenes.py`, "
        f"`benchmarks/results/scenes.json`, on {_machine(d) if 'machine' in d else 'the development machine'})."
    )


@claim("lattice-sums-speed")
def _lattice_sums_speed():
    d = _results("lattice_sums.json")
    rows = d["rows"]

    def ratios(select):
        return [r["ratio_compiled_over_symsph_warm"] for r in rows if select(r)]

    big2 = ratios(lambda r: r["h_over_dx"] == 100)
    big3 = ratios(lambda r: r["h_over_dx"] == 30 and r["lattice"] in ("cubic", "bcc", "fcc"))
    mid = ratios(lambda r: r["h_over_dx"] >= 5)
    small = ratios(lambda r: r["h_over_dx"] == 2)
    largest = max(rows, key=lambda r: r["table_bytes"])
    errors = [r["max_scaled_error_vs_mpmath30"] for r in rows if r["max_scaled_error_vs_mpmath30"] is not None]
    checks = [r["seconds_argument_checks"] for r in rows if r["h_over_dx"] == 2]
    return (
        f"Speed (`benchmarks/lattice_sums.py` on {_machine(d)}, `benchmarks/results/lattice_sums.json`; "
        f"{d['waves']} random wave vectors per spacing, `{d['kernel']}`, difference and nested forms, "
        "against the term-by-term sum compiled with numba and parallel over the waves, every term "
        f"computed): at 2D `h/dx = 100` symsph is {_g(min(big2), 2)} to {_g(max(big2), 2)} times faster, "
        f"at 3D `h/dx = 30` {_g(min(big3), 3)} to {_g(max(big3), 3)} times, and from `h/dx = 5` on at "
        f"least {_g(min(mid), 2)} times faster everywhere. "
        + (
            f"At `h/dx = 2` (8 to 50 neighbours) it is at least as fast, {_g(min(small), 2)} times the "
            "anchor's speed in the slowest case (the common call, one `phi` and a stack of waves, runs its "
            "checks and sums in one compiled pass). "
            if min(small) >= 1
            else f"At `h/dx = 2` (8 to 50 neighbours) it can be slower, down to {_g(min(small), 2)} times the "
            f"anchor's speed: there the argument checks of a call ({_g(1e3 * min(checks), 2)} to "
            f"{_g(1e3 * max(checks), 2)} ms) outweigh the sum itself. "
        )
        + "The folded tables hold at most "
        f"{_g(largest['table_bytes'] / 1e6, 2)} MB ({largest['lattice']}, {largest['scheme']}, "
        f"`h/dx = {largest['h_over_dx']}`). Accuracy: the largest error against 30-digit sums, "
        f"`|M - M_30|/max(|M_30|, 1e-4)`, is {_g(max(errors), 2)} at the spacings with at most "
        "2000 neighbours."
    )


def render(name):
    """The Markdown of claim ``name``, computed now."""
    return CLAIMS[name]()


def refresh(text, names=None):
    """``text`` with every marked block (of ``names``, default all) re-rendered; unknown
    claim names are an error."""
    memo = {}

    def body(match):
        name = match["name"]
        if name not in CLAIMS:
            raise KeyError(f"unknown claim {name!r} (known: {', '.join(sorted(CLAIMS))})")
        if names is not None and name not in names:
            return match[0]
        if name not in memo:
            memo[name] = render(name)
        return match[1] + memo[name] + "\n" + match[4]

    return MARKER.sub(body, text)


def stale(path, names=None):
    """The claim names whose block in ``path`` differs from a fresh rendering."""
    text = Path(path).read_text()
    fresh = refresh(text, names)
    old = {m["name"]: m["body"] for m in MARKER.finditer(text)}
    new = {m["name"]: m["body"] for m in MARKER.finditer(fresh)}
    return sorted(n for n in old if old[n] != new[n])


def main(argv=None):
    parser = argparse.ArgumentParser(description="Regenerate (or --check) the computed sentences of Markdown pages.")
    parser.add_argument("paths", nargs="*", default=None)
    parser.add_argument("--check", action="store_true", help="report stale blocks, change nothing")
    args = parser.parse_args(argv)
    paths = args.paths or [str(ROOT / "README.md"), *map(str, sorted((ROOT / "docs").rglob("*.md")))]
    bad = 0
    for p in paths:
        if args.check:
            names = stale(p)
            if names:
                print(f"{p}: stale claims: {', '.join(names)}")
                bad += 1
        else:
            text = Path(p).read_text()
            new = refresh(text)
            if new != text:
                Path(p).write_text(new)
                print(f"{p}: updated")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
