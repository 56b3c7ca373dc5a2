"""Scenes: declarative studies in TOML, computed lazily as a graph of steps.

A scene names schemes and kernels and asks for outputs; each output kind needs some
steps of the pipeline and no others:

============  ========================================================================
kind          steps it runs (per scheme x kernel)
============  ========================================================================
orders        kernel, lattice, expansion (+ evaluator, stability with stability = true)
adr_curve     kernel, lattice, evaluator                 (never the expansion)
error_map     kernel, lattice, evaluator
stability_map kernel, lattice, evaluator                 (sign of M over (K, phi))
cheapest      kernel, lattice, evaluator
stability     kernel, lattice, evaluator, stability
simulation    kernel, lattice, evaluator, simulation     (K, phi or points = [[K, phi], ...])
============  ========================================================================

``kernel`` validates the kernel definition, ``lattice`` derives the scheme's lattice
multiplier (Fourier substitution), ``evaluator`` builds the float/mpmath evaluators
of ``M``, ``expansion`` is the Euler--Maclaurin analysis (orders, leading terms),
``stability`` the short-wave scan, ``simulation`` a particle run.  Expansion and
stability results come from the content-keyed disk cache (:mod:`symsph.cache`), and so
does each finished (scheme, kernel) block: a rerun with nothing changed runs no step
(its step list says ``cached:scheme/kernel``) and only writes the files.
Independent (scheme, kernel) blocks run in worker processes with ``jobs > 1``;
outputs are written by the parent in a fixed order, so they are identical to a serial
run.  Every run returns the list of steps it executed (:attr:`SceneResult.steps`).

An example (``derivations/cheapest_kernel.toml``)::

    [scene]
    title = "Which kernel and h/dx reach |B| < 1e-4 at K = 20 with the fewest neighbours"

    [select]
    schemes = ["difference", "brookshaw", "nested"]
    kernels = ["wendland_c2", "wendland_c4", "quintic_spline"]

    [[output]]
    kind = "cheapest"
    K = 20.0
    target = 1e-4
    file = "cheapest.json"
"""

from __future__ import annotations

import json
import math
import os
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import SymsphError

__all__ = ["SceneError", "Scene", "SceneResult", "load_scene", "run_scene", "output_folder", "OUTPUT_KINDS",
           "STEPS"]

STEPS = ("kernel", "lattice", "evaluator", "expansion", "stability", "simulation")


class SceneError(SymsphError):
    """An invalid scene file: the message names the file, the key and the reason."""


# ---- the schema ------------------------------------------------------------------------
_RANGE_KEYS = {"min": (int, float), "max": (int, float), "points": int}
_KIND_KEYS = {
    "orders": {"file": str, "stability": bool},
    "adr_curve": {"file": str, "K": (int, float), "phi": dict, "integer_phi": bool},
    "error_map": {"file": str, "K": dict, "phi": dict},
    "cheapest": {"file": str, "K": (int, float, list), "target": (int, float), "N_max": int},
    "stability": {"file": str, "phi": (list, dict)},
    "simulation": {"file": str, "K": (int, float), "phi": (int, float), "points": list},
    "stability_map": {"file": str, "K": dict, "phi": dict},
}
_REQUIRED = {"orders": {"file"}, "adr_curve": {"file", "K", "phi"}, "error_map": {"file", "K", "phi"},
             "cheapest": {"file", "K", "target"}, "stability": {"file", "phi"},
             "simulation": {"file"}, "stability_map": {"file", "K", "phi"}}
_EXTENSIONS = {"orders": (".json", ".txt"), "adr_curve": (".json", ".pdf", ".png"),
               "error_map": (".json", ".pdf", ".png"), "cheapest": (".json",), "stability": (".json",),
               "simulation": (".json",), "stability_map": (".json", ".pdf", ".png")}
_NEEDS = {"orders": ("kernel", "lattice", "expansion"), "adr_curve": ("kernel", "lattice", "evaluator"),
          "error_map": ("kernel", "lattice", "evaluator"), "cheapest": ("kernel", "lattice", "evaluator"),
          "stability": ("kernel", "lattice", "evaluator", "stability"),
          "simulation": ("kernel", "lattice", "evaluator", "simulation"),
          "stability_map": ("kernel", "lattice", "evaluator")}
OUTPUT_KINDS = tuple(_KIND_KEYS)


def _type_name(t):
    ts = t if isinstance(t, tuple) else (t,)
    return " or ".join({int: "integer", float: "number", str: "string", list: "array", dict: "table",
                        bool: "boolean"}[x] for x in ts)


def _is(value, types):
    types = types if isinstance(types, tuple) else (types,)
    if isinstance(value, bool) and bool not in types:
        return False
    return isinstance(value, types)


@dataclass(frozen=True)
class Output:
    kind: str
    file: str
    params: dict


@dataclass(frozen=True)
class Scene:
    path: str
    title: str
    schemes: tuple
    kernels: tuple
    outputs: tuple

    @property
    def stem(self):
        return Path(self.path).stem


def _err(path, key, reason):
    return SceneError(f"{path}: {key}: {reason}")


def _check_range(path, key, value, lo=None, hi=None):
    for k in value:
        if k not in _RANGE_KEYS:
            raise _err(path, f"{key}.{k}", f"unknown key (allowed: {', '.join(_RANGE_KEYS)})")
    for k in ("min", "max", "points"):
        if k not in value:
            raise _err(path, key, f"range needs min, max and points (missing {k})")
        if not _is(value[k], _RANGE_KEYS[k]):
            raise _err(path, f"{key}.{k}", f"must be {_type_name(_RANGE_KEYS[k])}")
    if not value["min"] < value["max"]:
        raise _err(path, key, f"empty range: min = {value['min']} is not below max = {value['max']}")
    if value["points"] < 2:
        raise _err(path, f"{key}.points", "need at least 2 points")
    if lo is not None and value["min"] <= lo:
        raise _err(path, f"{key}.min", f"must be above {lo}")
    if hi is not None and value["max"] > hi:
        raise _err(path, f"{key}.max", f"must be at most {hi}")


def _check_phi(path, key, v):
    if not (math.isfinite(v) and 0 < v <= 1):
        raise _err(path, key, f"phi = {v} is outside (0, 1]")


def load_scene(path):
    """Parse and validate a scene file; nothing is computed.  Raises :class:`SceneError`."""
    from .kernels import KERNELS
    from .schemes import SCHEMES
    path = str(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot read ({exc.strerror})") from None
    for key in data:
        if key not in ("scene", "select", "output"):
            raise _err(path, key, "unknown key (allowed: scene, select, output)")
    meta = data.get("scene", {})
    if not isinstance(meta, dict):
        raise _err(path, "scene", "must be a table")
    for key in meta:
        if key not in ("title", "description"):
            raise _err(path, f"scene.{key}", "unknown key (allowed: title, description)")
        if not isinstance(meta[key], str):
            raise _err(path, f"scene.{key}", "must be a string")
    sel = data.get("select")
    if not isinstance(sel, dict):
        raise _err(path, "select", "missing table [select] with schemes and kernels")
    for key in sel:
        if key not in ("schemes", "kernels"):
            raise _err(path, f"select.{key}", "unknown key (allowed: schemes, kernels)")
    names = {}
    for key, valid in (("schemes", SCHEMES), ("kernels", KERNELS)):
        value = sel.get(key)
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise _err(path, f"select.{key}", "must be a non-empty array of names")
        for v in value:
            if v not in valid:
                raise _err(path, f"select.{key}", f"unknown {key[:-1]} {v!r} (valid: {', '.join(valid)})")
        names[key] = tuple(dict.fromkeys(value))
    outs = data.get("output")
    if not isinstance(outs, list) or not outs:
        raise _err(path, "output", "need at least one [[output]] block")
    outputs, files = [], set()
    for i, block in enumerate(outs):
        where = f"output[{i}]"
        if not isinstance(block, dict):
            raise _err(path, where, "must be a table")
        kind = block.get("kind")
        if kind not in _KIND_KEYS:
            raise _err(path, f"{where}.kind", f"must be one of {', '.join(OUTPUT_KINDS)}, got {kind!r}")
        allowed = _KIND_KEYS[kind]
        for key, value in block.items():
            if key == "kind":
                continue
            if key not in allowed:
                raise _err(path, f"{where}.{key}", f"unknown key for kind {kind!r} (allowed: {', '.join(allowed)})")
            if not _is(value, allowed[key]):
                raise _err(path, f"{where}.{key}", f"must be {_type_name(allowed[key])}")
        missing = _REQUIRED[kind] - set(block)
        if missing:
            raise _err(path, where, f"kind {kind!r} needs {', '.join(sorted(missing))}")
        fname = block["file"]
        if Path(fname).name != fname or not fname.endswith(_EXTENSIONS[kind]):
            raise _err(path, f"{where}.file", f"must be a plain file name ending in {' or '.join(_EXTENSIONS[kind])}")
        if fname in files:
            raise _err(path, f"{where}.file", f"{fname!r} is written by another output")
        files.add(fname)
        _validate_values(path, where, kind, block)
        outputs.append(Output(kind, fname, {k: v for k, v in block.items() if k not in ("kind", "file")}))
    return Scene(path, meta.get("title", Path(path).stem), names["schemes"], names["kernels"], tuple(outputs))


def _validate_values(path, where, kind, block):
    if kind == "adr_curve":
        _check_range(path, f"{where}.phi", block["phi"], lo=0, hi=1)
        if block["K"] < 2 * block["phi"]["max"]:
            raise _err(path, f"{where}.K", f"K = {block['K']} is below the resolvable limit 2 phi = "
                                           f"{2 * block['phi']['max']} at the largest phi")
    elif kind == "error_map":
        _check_range(path, f"{where}.phi", block["phi"], lo=0, hi=1)
        _check_range(path, f"{where}.K", block["K"], lo=0)
        if block["K"]["max"] < 2 * block["phi"]["min"]:
            raise _err(path, f"{where}.K", "every K lies below the resolvable limit 2 phi")
    elif kind == "cheapest":
        Ks = block["K"] if isinstance(block["K"], list) else [block["K"]]
        if not Ks or not all(_is(v, (int, float)) and v > 0 for v in Ks):
            raise _err(path, f"{where}.K", "must be a positive number or a non-empty array of them")
        if not 0 < block["target"] < 1:
            raise _err(path, f"{where}.target", "must lie in (0, 1)")
        if block.get("N_max", 400) < 1:
            raise _err(path, f"{where}.N_max", "must be at least 1")
    elif kind == "stability":
        phi = block["phi"]
        if isinstance(phi, dict):
            _check_range(path, f"{where}.phi", phi, lo=0, hi=1)
        else:
            if not phi or not all(_is(v, (int, float)) for v in phi):
                raise _err(path, f"{where}.phi", "must be a non-empty array of numbers or a range")
            for v in phi:
                _check_phi(path, f"{where}.phi", v)
    elif kind == "simulation":
        if ("points" in block) == ("K" in block or "phi" in block):
            raise _err(path, where, "give either K and phi, or points = [[K, phi], ...]")
        if "points" in block:
            pts = block["points"]
            if not pts or not all(isinstance(pt, list) and len(pt) == 2 and all(_is(v, (int, float)) for v in pt)
                                  for pt in pts):
                raise _err(path, f"{where}.points", "must be a non-empty array of [K, phi] pairs")
        elif not ("K" in block and "phi" in block):
            raise _err(path, where, "kind 'simulation' needs K and phi")
        for j, (Kv, ph) in enumerate(block.get("points", [[block.get("K"), block.get("phi")]])):
            key = f"{where}.points[{j}]" if "points" in block else f"{where}.phi"
            _check_phi(path, key, ph)
            if Kv < 2 * ph:
                raise _err(path, key if "points" in block else f"{where}.K",
                           f"K = {Kv} is below the resolvable limit 2 phi = {2 * ph}")
    elif kind == "stability_map":
        _check_range(path, f"{where}.phi", block["phi"], lo=0, hi=1)
        _check_range(path, f"{where}.K", block["K"], lo=0)


# ---- the steps ------------------------------------------------------------------------------
def _grid(spec):
    return np.geomspace(spec["min"], spec["max"], spec["points"])


def _run_block(scheme, kern, outputs, cache_dir=None, use_cache=True):
    """All steps one (scheme, kernel) needs for ``outputs``; returns ``(steps, data)``."""
    from . import cache
    if cache_dir:
        cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)
    needed = set()
    for out in outputs:
        needed.update(_NEEDS[out.kind])
    steps, data = [], {}
    pair = f"{scheme}/{kern}"

    def ran(name):
        steps.append(f"{name}:{pair}")

    from .kernels import kernel as get_kernel
    kobj = get_kernel(kern)
    ran("kernel")
    from .lattice import derive
    derive(scheme)
    ran("lattice")
    from .dispersion import dispersion
    d = dispersion(scheme, kobj)
    if "evaluator" in needed:
        d._evaluator
        ran("evaluator")
    if "expansion" in needed:
        from .cli import record
        from .dispersion import orders
        with_stability = any(o.kind == "orders" and o.params.get("stability") for o in outputs)
        if with_stability:
            from .stability import analyse_stability
            if "evaluator" not in needed:
                d._evaluator
                ran("evaluator")
        data["orders"] = record(orders(scheme, kobj))
        ran("expansion")
        if with_stability:
            data["orders_stability"] = record((orders(scheme, kobj), analyse_stability(scheme, kobj)))
            ran("stability")
    for i, out in enumerate(outputs):
        p = out.params
        if out.kind == "adr_curve":
            if p.get("integer_phi", False):
                Ns = np.unique(np.round(1.0 / _grid(p["phi"])).astype(int))
                phis = 1.0 / Ns[::-1]
            else:
                phis = _grid(p["phi"])
            Kv = float(p["K"])
            data[i] = {"phi": phis.tolist(), "B": d.error(np.full_like(phis, Kv), phis).tolist(), "K": Kv}
        elif out.kind == "error_map":
            Ks, phis = _grid(p["K"]), _grid(p["phi"])
            KK, PP = np.meshgrid(Ks, phis)
            B = np.full(KK.shape, np.nan)
            ok = KK >= 2 * PP
            B[ok] = d.error(KK[ok], PP[ok])
            data[i] = {"K": Ks.tolist(), "phi": phis.tolist(),
                       "B": [[None if not math.isfinite(v) else v for v in row] for row in B.tolist()]}
        elif out.kind == "cheapest":
            Ks = p["K"] if isinstance(p["K"], list) else [p["K"]]
            Nmax = int(p.get("N_max", 400))
            Nall = np.arange(1, Nmax + 1)
            rows = []
            for Kv in Ks:
                resolvable = Kv >= 2.0 / Nall
                B = np.full(Nall.shape, np.inf)
                B[resolvable] = np.abs(d.error(np.full(resolvable.sum(), float(Kv)), 1.0 / Nall[resolvable]))
                bad = np.nonzero(~(B <= p["target"]))[0]
                first = 0 if bad.size == 0 else int(bad[-1]) + 1
                N = int(Nall[first]) if first < Nall.size else None
                rows.append({"K": Kv, "N": N, "phi": None if N is None else 1.0 / N,
                             "neighbours_per_support": None if N is None else 2 * N - 1})
            data[i] = rows
        elif out.kind == "stability":
            from .stability import TOLERANCE, analyse_stability, stability_margin
            phis = _grid(p["phi"]) if isinstance(p["phi"], dict) else np.asarray(p["phi"], dtype=float)
            m = stability_margin(scheme, kobj, phis)
            verdict = analyse_stability(scheme, kobj).as_record()
            data[i] = {"phi": phis.tolist(), "M_min": np.atleast_1d(m.M_min).tolist(),
                       "K_at_min": np.atleast_1d(m.K_at_min).tolist(),
                       "stable_at_these_phi": bool(np.all(np.atleast_1d(m.M_min) >= -TOLERANCE)),
                       "verdict": verdict}
            if "stability" not in [s.split(":")[0] for s in steps]:
                ran("stability")
        elif out.kind == "simulation":
            from .simulate import mode_multiplier
            runs = []
            for Kv, ph in p.get("points", [[p.get("K"), p.get("phi")]]):
                r = mode_multiplier(scheme, kobj, float(Kv), float(ph))
                pred = float(d.multiplier(r.K_realised, float(ph), precision=40))
                runs.append({"K": r.K_realised, "phi": r.phi, "n_particles": r.n_particles, "M_sim": r.M_sim,
                             "M_adr": pred,
                             "relative_difference": abs(r.M_sim - pred) / abs(pred) if pred else abs(r.M_sim)})
            data[i] = runs if "points" in p else runs[0]
            if "simulation" not in [s.split(":")[0] for s in steps]:
                ran("simulation")
        elif out.kind == "stability_map":
            Ks, phis = _grid(p["K"]), _grid(p["phi"])
            KK, PP = np.meshgrid(Ks, phis)
            sign = np.zeros(KK.shape, dtype=int)
            ok = KK >= 2 * PP
            M = d.multiplier(KK[ok], PP[ok])
            from .stability import TOLERANCE
            sign[ok] = np.where(M < -TOLERANCE, -1, 1)
            data[i] = {"K": Ks.tolist(), "phi": phis.tolist(), "sign": sign.tolist()}
    return steps, data


def _block_key(pair, outputs):
    from .kernels import kernel as get_kernel
    from .schemes import scheme as get_scheme
    sch, kern = get_scheme(pair[0]), get_kernel(pair[1])
    return (sch.name, sch.content_key, kern.name, kern.content_key,
            repr([(o.kind, sorted(o.params.items())) for o in outputs]))


# ---- writing outputs --------------------------------------------------------------------------
def _write_atomic(path, text=None, fig=None):
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        if fig is not None:
            fig.savefig(tmp, format=path.suffix[1:], bbox_inches="tight",
                        metadata={"CreationDate": None} if path.suffix == ".pdf" else None)
        else:
            tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _write_outputs(scene, blocks, out_dir):
    written = []
    pairs = [(s, k) for s in scene.schemes for k in scene.kernels]
    for i, out in enumerate(scene.outputs):
        path = out_dir / out.file
        if out.kind == "orders":
            key = "orders_stability" if out.params.get("stability") else "orders"
            records = [blocks[p][key] for p in pairs]
            if path.suffix == ".json":
                _write_atomic(path, json.dumps(records, indent=1) + "\n")
            else:
                lines = [f"{'scheme':10s} {'kernel':16s} order_phi generic order_K unconditional"]
                lines += [f"{r['scheme']:10s} {r['kernel']:16s} {str(r['order_phi']):9s} "
                          f"{str(r['order_phi_generic']):7s} {str(r['order_K']):7s} {r['unconditional']}"
                          for r in records]
                _write_atomic(path, "\n".join(lines) + "\n")
        else:
            payload = {f"{s}/{k}": blocks[(s, k)][i] for s, k in pairs}
            if path.suffix == ".json":
                _write_atomic(path, json.dumps({"scene": scene.title, "kind": out.kind, "params": out.params,
                                                "results": payload}, indent=1) + "\n")
            else:
                _write_atomic(path, fig=_figure(out, payload))
        written.append(path)
    return written


def _figure(out, payload):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if out.kind == "adr_curve":
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for label, r in payload.items():
            ax.loglog(r["phi"], np.abs(r["B"]), "o-", ms=2.5, lw=0.8, label=label)
        ax.set_xlabel(r"$\phi = \Delta x/h$")
        ax.set_ylabel(r"$|B|$")
        ax.set_title(f"K = {out.params['K']:g}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        return fig
    n = len(payload)
    fig, axes = plt.subplots(1, n, figsize=(2.8 * n, 2.6), squeeze=False)
    if out.kind == "stability_map":
        for ax, (label, r) in zip(axes[0], payload.items()):
            sign = np.array(r["sign"], dtype=float)
            sign[sign == 0] = np.nan
            ax.pcolormesh(r["K"], r["phi"], sign, shading="auto", cmap="coolwarm_r", vmin=-1.5, vmax=1.5,
                          rasterized=True)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(label, fontsize=7)
            ax.set_xlabel("$K$")
        axes[0][0].set_ylabel(r"$\phi$")
        return fig
    for ax, (label, r) in zip(axes[0], payload.items()):
        B = np.array([[np.nan if v is None else v for v in row] for row in r["B"]], dtype=float)
        L = np.log10(np.maximum(np.abs(B), 1e-17))
        im = ax.pcolormesh(r["K"], r["phi"], L, shading="auto", vmin=-12, vmax=0, rasterized=True)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(label, fontsize=7)
        ax.set_xlabel("$K$")
    axes[0][0].set_ylabel(r"$\phi$")
    fig.colorbar(im, ax=list(axes[0]), label=r"$\log_{10}|B|$")
    return fig


# ---- running a scene --------------------------------------------------------------------------
def output_folder(path, probe_write=False):
    """Create ``path`` as a folder (or refuse in one line: a file in the way, not creatable,
    not writable)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise SymsphError(f"output folder {str(out)!r} is a file; choose a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SymsphError(f"cannot create output folder {str(out)!r}: {exc.strerror or exc}") from None
    if probe_write:
        probe = out / f".symsph-write-test-{os.getpid()}"
        try:
            probe.write_text("")
            probe.unlink()
        except OSError as exc:
            raise SymsphError(f"output folder {str(out)!r} is not writable: {exc.strerror or exc}") from None
    return out


@dataclass
class SceneResult:
    scene: Scene
    files: list
    steps: list = field(default_factory=list)
    seconds: float = 0.0


def run_scene(scene, out=None, jobs=1, cache_dir=None, use_cache=True, progress=None):
    """Run a scene (a path or a loaded :class:`Scene`); returns :class:`SceneResult`."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if jobs < 1:
        raise SymsphError("jobs must be at least 1")
    out_dir = output_folder(Path(out) if out is not None else Path("scene-output") / scene.stem)
    start = time.perf_counter()
    pairs = [(s, k) for s in scene.schemes for k in scene.kernels]
    say = progress or (lambda m: None)
    from . import cache
    saved = dict(cache._settings)          # restored below: a run does not change the caller's cache
    if cache_dir:
        cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)
    try:
        return _run_pairs(scene, pairs, out_dir, jobs, cache_dir, use_cache, say, start)
    finally:
        cache._settings.update(saved)


def _run_pairs(scene, pairs, out_dir, jobs, cache_dir, use_cache, say, start):
    from . import cache
    blocks, steps = {}, []
    # a block's results are cached on disk by content (scheme and kernel definitions, the
    # outputs' kinds and parameters, the library fingerprint): a rerun only writes files
    keys = {pair: _block_key(pair, scene.outputs) for pair in pairs}
    todo = []
    for pair in pairs:
        hit = cache.lookup("scene-block", keys[pair]) if use_cache else None
        if hit is not None:
            blocks[pair] = hit
        else:
            todo.append(pair)
    computed = {}
    if jobs > 1 and len(todo) > 1:
        with ProcessPoolExecutor(max_workers=min(jobs, len(todo))) as pool:
            futures = [pool.submit(_run_block, s, k, scene.outputs, cache_dir, use_cache) for s, k in todo]
            for n, (pair, fut) in enumerate(zip(todo, futures), 1):
                computed[pair] = fut.result()
                say(f"[{n}/{len(todo)}] {pair[0]} x {pair[1]} ({time.perf_counter() - start:.1f} s)")
    else:
        for n, pair in enumerate(todo, 1):
            computed[pair] = _run_block(*pair, scene.outputs, cache_dir, use_cache)
            say(f"[{n}/{len(todo)}] {pair[0]} x {pair[1]} ({time.perf_counter() - start:.1f} s)")
    for pair in pairs:
        if pair in computed:
            block_steps, data = computed[pair]
            blocks[pair] = data
            steps.extend(block_steps)
            if use_cache:
                cache.store("scene-block", keys[pair], data)
        else:
            steps.append(f"cached:{pair[0]}/{pair[1]}")
    files = _write_outputs(scene, blocks, out_dir)
    return SceneResult(scene, files, steps, time.perf_counter() - start)
