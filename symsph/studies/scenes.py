"""Scenes: declarative studies in TOML, computed lazily as a graph of steps.

A scene names schemes and kernels and asks for outputs; each output kind needs some
steps of the pipeline and no others:

============  ========================================================================
kind          steps it runs (per scheme x kernel)
============  ========================================================================
orders        lattice, expansion (+ stability with stability = true)
adr_curve     lattice, evaluator                 (never the expansion)
error_map     lattice, evaluator
stability_map lattice, evaluator                 (sign of M over (K, phi))
cheapest      lattice, evaluator
stability     lattice, stability
simulation    lattice, evaluator, simulation     (K, phi or points = [[K, phi], ...])
============  ========================================================================

``lattice`` derives the scheme's lattice multiplier (Fourier substitution) with the
kernel substituted, ``evaluator`` builds the float evaluators of ``M``, ``expansion`` is
the Euler--Maclaurin analysis (orders, leading terms), ``stability`` the certified scan,
``simulation`` a particle run.  Steps with a disk cache (expansion, stability, and each
finished (scheme, kernel) block) are reused when their inputs and code are unchanged;
:attr:`SceneResult.steps` lists the steps that ran, :attr:`SceneResult.cached` those
whose results came from a cache.  Independent (scheme, kernel) blocks run in worker
processes with ``jobs > 1``; outputs are written by the parent in a fixed order, so
they are identical to a serial run.

A scene is validated before anything is computed: unknown keys, wrong types, unknown
names, values outside the validated domain and work that would exceed the budgets
(map sizes, simulation cost, output size) are refused with one line naming the file and
the key.  Errors that only a computation can reveal name the output they came from.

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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import cache, validate
from ..core.errors import SymsphError
from .parallel import run_blocks

__all__ = ["SceneError", "Scene", "SceneResult", "load_scene", "run_scene", "output_folder", "OUTPUT_KINDS",
           "STEPS", "LIMITS", "SCENE_DEPEND"]

STEPS = ("lattice", "evaluator", "expansion", "stability", "simulation")

#: what one output may ask for before it is refused at validation
LIMITS = {
    "map_points": 1_000_000,         # K points x phi points of one map
    "curve_points": 1_000_000,
    "stability_points": 20_000,      # spacings of one stability output (each a certified scan)
    "cheapest_N_max": 100_000,       # 1/phi_min of the validated range
    "json_bytes": 100 * 2 ** 20,     # estimated size of one output file
}

#: modules whose code a scene block's data depends on (its cache key)
SCENE_DEPEND = ("symsph.studies.scenes", "symsph.studies.records", "symsph.analysis.dispersion",
                "symsph.analysis.stability", "symsph.derivation.asymptotics", "symsph.derivation.lattice",
                "symsph.definitions.kernels", "symsph.definitions.schemes", "symsph.definitions._integrals",
                "symsph.numeric.evaluator", "symsph.numeric.native", "numeric/_kernels.c", "symsph.numeric.reference",
                "symsph.numeric.trigpoly", "symsph.core.geometry", "symsph.core.validate",
                "symsph.simulate.diffusion", "symsph.simulate.particles")


class SceneError(SymsphError):
    """An invalid scene file: the message names the file, the key and the reason."""


# ---- the schema ------------------------------------------------------------------------
_NUMBER = (int, float)
_RANGE_KEYS = {"min": _NUMBER, "max": _NUMBER, "points": int}
_KIND_KEYS = {
    "orders": {"file": str, "stability": bool},
    "adr_curve": {"file": str, "K": _NUMBER, "phi": dict, "integer_phi": bool},
    "error_map": {"file": str, "K": dict, "phi": dict},
    "cheapest": {"file": str, "K": (int, float, list), "target": _NUMBER, "N_max": int},
    "stability": {"file": str, "phi": (list, dict)},
    "simulation": {"file": str, "K": _NUMBER, "phi": _NUMBER, "points": list},
    "stability_map": {"file": str, "K": dict, "phi": dict},
}
_REQUIRED = {"orders": {"file"}, "adr_curve": {"file", "K", "phi"}, "error_map": {"file", "K", "phi"},
             "cheapest": {"file", "K", "target"}, "stability": {"file", "phi"},
             "simulation": {"file"}, "stability_map": {"file", "K", "phi"}}
_EXTENSIONS = {"orders": (".json", ".txt"), "adr_curve": (".json", ".pdf", ".png"),
               "error_map": (".json", ".pdf", ".png"), "cheapest": (".json",), "stability": (".json",),
               "simulation": (".json",), "stability_map": (".json", ".pdf", ".png")}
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


def _checked(path, key, check):
    """Run a validator; its one-line message gets the file and key in front."""
    try:
        return check()
    except SceneError:
        raise
    except SymsphError as exc:
        raise _err(path, key, str(exc)) from None


def _check_range(path, key, value, lo=None, hi=None, lo_open=True):
    for k in value:
        if k not in _RANGE_KEYS:
            raise _err(path, f"{key}.{k}", f"unknown key (allowed: {', '.join(_RANGE_KEYS)})")
    for k in ("min", "max", "points"):
        if k not in value:
            raise _err(path, key, f"range needs min, max and points (missing {k})")
        if not _is(value[k], _RANGE_KEYS[k]):
            raise _err(path, f"{key}.{k}", f"must be {_type_name(_RANGE_KEYS[k])}")
    for k in ("min", "max"):
        if not math.isfinite(value[k]):
            raise _err(path, f"{key}.{k}", f"must be finite, got {value[k]}")
    if not value["min"] < value["max"]:
        raise _err(path, key, f"empty range: min = {value['min']} is not below max = {value['max']}")
    if value["points"] < 2:
        raise _err(path, f"{key}.points", "need at least 2 points")
    if lo is not None and (value["min"] < lo or (lo_open and value["min"] == lo)):
        raise _err(path, f"{key}.min", f"must be {'above' if lo_open else 'at least'} {lo:g}")
    if hi is not None and value["max"] > hi:
        raise _err(path, f"{key}.max", f"must be at most {hi:g}")


def _check_phi_range(path, key, value):
    _check_range(path, key, value, lo=validate.PHI_MIN, hi=1, lo_open=False)


def _check_K_range(path, key, value):
    # below K = 2 phi_min no wave is resolvable on any validated lattice
    _check_range(path, key, value, lo=2 * validate.PHI_MIN, hi=validate.K_MAX, lo_open=False)


def _check_phi(path, key, v):
    _checked(path, key, lambda: validate.spacing(v))


def _check_K(path, key, v):
    _checked(path, key, lambda: validate.wavelength(v))


def _check_points(path, key, n, limit_key, what):
    limit = LIMITS[limit_key]
    if n > limit:
        raise _err(path, key, f"{what} asks for {n:,} points, above the limit of {limit:,}")


def _check_output_size(path, key, n_values, pairs):
    estimate = n_values * pairs * 24          # bytes of JSON per number, measured
    if estimate > LIMITS["json_bytes"]:
        raise _err(path, key, f"the output would be about {estimate / 2 ** 20:.0f} MB of JSON "
                              f"({n_values:,} values x {pairs} pairs), above {LIMITS['json_bytes'] / 2 ** 20:.0f} MB")


def _read_toml(path):
    try:
        blob = Path(path).read_bytes()
    except FileNotFoundError:
        raise SceneError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise SceneError(f"{path}: is a folder, not a scene file") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot read ({exc.strerror})") from None
    if b"\0" in blob:
        raise SceneError(f"{path}: is a binary file, not a TOML scene")
    try:
        text = blob.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"{path}: is not UTF-8 text (byte {exc.start}); save the scene as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None


def load_scene(path):
    """Parse and validate a scene file; nothing is computed.  Raises :class:`SceneError`."""
    from ..definitions.kernels import KERNELS
    from ..definitions.schemes import SCHEMES
    path = str(path)
    data = _read_toml(path)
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
    pairs = len(names["schemes"]) * len(names["kernels"])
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
            if _is(value, _NUMBER) and not math.isfinite(value):
                raise _err(path, f"{where}.{key}", f"must be finite, got {value}")
        missing = _REQUIRED[kind] - set(block)
        if missing:
            raise _err(path, where, f"kind {kind!r} needs {', '.join(sorted(missing))}")
        fname = block["file"]
        if Path(fname).name != fname or not fname.endswith(_EXTENSIONS[kind]) or fname.startswith("."):
            raise _err(path, f"{where}.file", f"must be a plain file name ending in {' or '.join(_EXTENSIONS[kind])}")
        if fname in files:
            raise _err(path, f"{where}.file", f"{fname!r} is written by another output")
        files.add(fname)
        _validate_values(path, where, kind, block, pairs)
        outputs.append(Output(kind, fname, {k: v for k, v in block.items() if k not in ("kind", "file")}))
    return Scene(path, meta.get("title", Path(path).stem), names["schemes"], names["kernels"], tuple(outputs))


def _validate_values(path, where, kind, block, pairs):
    if kind == "adr_curve":
        _check_phi_range(path, f"{where}.phi", block["phi"])
        _check_K(path, f"{where}.K", block["K"])
        _check_points(path, f"{where}.phi.points", block["phi"]["points"], "curve_points", "the curve")
        if block["K"] < 2 * block["phi"]["max"]:
            raise _err(path, f"{where}.K", f"K = {block['K']} is below the resolvable limit 2 phi = "
                                           f"{2 * block['phi']['max']} at the largest phi")
        _check_output_size(path, where, 2 * block["phi"]["points"], pairs)
    elif kind in ("error_map", "stability_map"):
        _check_phi_range(path, f"{where}.phi", block["phi"])
        _check_K_range(path, f"{where}.K", block["K"])
        n = block["K"]["points"] * block["phi"]["points"]
        _check_points(path, where, n, "map_points", f"the {kind.replace('_', ' ')}")
        if block["K"]["max"] < 2 * block["phi"]["min"]:
            raise _err(path, f"{where}.K", "every K lies below the resolvable limit 2 phi")
        _check_output_size(path, where, n, pairs)
    elif kind == "cheapest":
        Ks = block["K"] if isinstance(block["K"], list) else [block["K"]]
        if not Ks or not all(_is(v, _NUMBER) for v in Ks):
            raise _err(path, f"{where}.K", "must be a positive number or a non-empty array of them")
        for v in Ks:
            _check_K(path, f"{where}.K", v)
        if not 0 < block["target"] < 1:
            raise _err(path, f"{where}.target", "must lie in (0, 1)")
        N_max = block.get("N_max", 400)
        if not 1 <= N_max <= LIMITS["cheapest_N_max"]:
            raise _err(path, f"{where}.N_max", f"must lie in [1, {LIMITS['cheapest_N_max']:,}] "
                                               f"(1/phi within the validated range phi >= {validate.PHI_MIN:g})")
    elif kind == "stability":
        phi = block["phi"]
        if isinstance(phi, dict):
            _check_phi_range(path, f"{where}.phi", phi)
            n = phi["points"]
        else:
            if not phi or not all(_is(v, _NUMBER) for v in phi):
                raise _err(path, f"{where}.phi", "must be a non-empty array of numbers or a range")
            for v in phi:
                _check_phi(path, f"{where}.phi", v)
            n = len(phi)
        _check_points(path, f"{where}.phi", n, "stability_points", "the stability output")
    elif kind == "simulation":
        if ("points" in block) == ("K" in block or "phi" in block):
            raise _err(path, where, "give either K and phi, or points = [[K, phi], ...]")
        if "points" in block:
            pts = block["points"]
            if not pts or not all(isinstance(pt, list) and len(pt) == 2 and all(_is(v, _NUMBER) for v in pt)
                                  for pt in pts):
                raise _err(path, f"{where}.points", "must be a non-empty array of [K, phi] pairs")
        elif not ("K" in block and "phi" in block):
            raise _err(path, where, "kind 'simulation' needs K and phi")
        from ..simulate.particles import MAX_PARTICLES, check_resources, realise_lattice
        for j, (Kv, ph) in enumerate(block.get("points", [[block.get("K"), block.get("phi")]])):
            key = f"{where}.points[{j}]" if "points" in block else where
            _check_phi(path, key, ph)
            _check_K(path, key, Kv)
            if Kv < 2 * ph:
                raise _err(path, key if "points" in block else f"{where}.K",
                           f"K = {Kv} is below the resolvable limit 2 phi = {2 * ph}")
            n, _, _ = _checked(path, key, lambda: realise_lattice(float(Kv), float(ph), MAX_PARTICLES))
            _checked(path, key, lambda: check_resources(n, 2 * math.floor(1 / ph) + 1, 2004 * 4 * 2,
                                                        f"the simulation at K = {Kv}, phi = {ph}"))


# ---- the steps ------------------------------------------------------------------------------
def _grid(spec):
    return np.geomspace(spec["min"], spec["max"], spec["points"])


def _compute(out, scheme, kobj, d):
    """The data of one output for one (scheme, kernel)."""
    p = out.params
    if out.kind == "adr_curve":
        if p.get("integer_phi", False):
            Ns = np.unique(np.round(1.0 / _grid(p["phi"])).astype(int))
            phis = 1.0 / Ns[::-1]
        else:
            phis = _grid(p["phi"])
        Kv = float(p["K"])
        return {"phi": phis.tolist(), "B": d.error(np.full_like(phis, Kv), phis).tolist(), "K": Kv}
    if out.kind == "error_map":
        Ks, phis = _grid(p["K"]), _grid(p["phi"])
        KK, PP = np.meshgrid(Ks, phis)
        B = np.full(KK.shape, np.nan)
        ok = KK >= 2 * PP
        B[ok] = d.error(KK[ok], PP[ok])
        return {"K": Ks.tolist(), "phi": phis.tolist(),
                "B": [[None if not math.isfinite(v) else v for v in row] for row in B.tolist()]}
    if out.kind == "cheapest":
        Ks = p["K"] if isinstance(p["K"], list) else [p["K"]]
        Nall = np.arange(1, int(p.get("N_max", 400)) + 1)
        rows = []
        for Kv in Ks:
            resolvable = Kv >= 2.0 / Nall
            B = np.full(Nall.shape, np.inf)
            B[resolvable] = np.abs(d.error(np.full(int(resolvable.sum()), float(Kv)), 1.0 / Nall[resolvable]))
            bad = np.nonzero(~(B <= p["target"]))[0]
            first = 0 if bad.size == 0 else int(bad[-1]) + 1
            N = int(Nall[first]) if first < Nall.size else None
            rows.append({"K": Kv, "N": N, "phi": None if N is None else 1.0 / N,
                         "neighbours_per_support": None if N is None else 2 * N - 1})
        return rows
    if out.kind == "stability":
        from ..analysis.stability import TOLERANCE, analyse_stability, stability_margin
        phis = _grid(p["phi"]) if isinstance(p["phi"], dict) else np.asarray(p["phi"], dtype=float)
        m = stability_margin(scheme, kobj, phis)
        verdict = analyse_stability(scheme, kobj).as_record()
        return {"phi": phis.tolist(), "M_min": np.atleast_1d(m.M_min).tolist(),
                "K_at_min": [None if math.isinf(v) else v for v in np.atleast_1d(m.K_at_min).tolist()],
                "stable_at_these_phi": bool(np.all(np.atleast_1d(m.M_min) >= -TOLERANCE)),
                "verdict": verdict}
    if out.kind == "simulation":
        from ..simulate import mode_multiplier
        runs = []
        for Kv, ph in p.get("points", [[p.get("K"), p.get("phi")]]):
            r = mode_multiplier(scheme, kobj, float(Kv), float(ph))
            pred = float(d.multiplier(r.K_realised, float(ph), precision=40))
            runs.append({"K": r.K_realised, "phi": r.phi, "n_particles": r.n_particles, "M_sim": r.M_sim,
                         "M_adr": pred,
                         "relative_difference": abs(r.M_sim - pred) / abs(pred) if pred else abs(r.M_sim)})
        cache.note(f"simulation:{scheme}/{kobj.name}", True)
        return runs if "points" in p else runs[0]
    if out.kind == "stability_map":
        from ..analysis.stability import TOLERANCE
        Ks, phis = _grid(p["K"]), _grid(p["phi"])
        KK, PP = np.meshgrid(Ks, phis)
        sign = np.zeros(KK.shape, dtype=int)
        ok = KK >= 2 * PP
        M = d.multiplier(KK[ok], PP[ok])
        sign[ok] = np.where(M < -TOLERANCE, -1, 1)
        return {"K": Ks.tolist(), "phi": phis.tolist(), "sign": sign.tolist()}
    raise AssertionError(out.kind)


def _run_block(path, scheme, kern, outputs):
    """Everything one (scheme, kernel) needs for ``outputs``: ``(data, steps, cached)``."""
    from ..analysis.dispersion import dispersion, orders
    from ..definitions.kernels import kernel as get_kernel
    from .records import record
    with cache.ledger() as log:
        kobj = get_kernel(kern)
        d = dispersion(scheme, kobj)
        d.concrete
        cache.note(f"lattice:{scheme}/{kern}", True)
        data = {}
        for i, out in enumerate(outputs):
            try:
                if out.kind == "orders":
                    o = orders(scheme, kobj)
                    if out.params.get("stability"):
                        from ..analysis.stability import analyse_stability
                        data[i] = record(o, analyse_stability(scheme, kobj))
                    else:
                        data[i] = record(o)
                    continue
                if out.kind not in ("stability",):
                    d.evaluator
                data[i] = _compute(out, scheme, kobj, d)
            except SymsphError as exc:
                raise SceneError(f"{path}: output[{i}] ({out.kind}, {scheme} x {kern}): {exc}") from None
    computed = list(dict.fromkeys(log.computed))
    # a step computed once in this block counts as run, even if later lookups hit memory
    return data, computed, [step for step in dict.fromkeys(log.cached) if step not in computed]


def _block_key(pair, outputs):
    from ..definitions.kernels import kernel as get_kernel
    from ..definitions.schemes import scheme as get_scheme
    sch, kern = get_scheme(pair[0]), get_kernel(pair[1])
    return (sch.name, sch.content_key, kern.name, kern.content_key,
            repr([(o.kind, sorted(o.params.items())) for o in outputs]))


def _cached_block(path, scheme, kern, outputs):
    """A block from the block cache, or computed (and stored) when missing."""
    key = _block_key((scheme, kern), outputs)
    found, value = cache.lookup("scene-block", key, SCENE_DEPEND) if cache.enabled() else (False, None)
    if found:
        return value, [], [f"block:{scheme}/{kern}"]
    data, steps, hits = _run_block(path, scheme, kern, outputs)
    cache.store("scene-block", key, data, SCENE_DEPEND)
    return data, steps, hits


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
            records = [blocks[p][i] for p in pairs]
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
                from .figures import scene_figure
                _write_atomic(path, fig=scene_figure(out.kind, out.params, payload))
        written.append(path)
    return written


# ---- running a scene --------------------------------------------------------------------------
def output_folder(path, probe_write=True):
    """Create ``path`` as a folder and check that it is writable (or refuse in one line: a
    file in the way, not creatable, not writable)."""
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
    steps: list = field(default_factory=list)     # steps that ran
    cached: list = field(default_factory=list)    # steps whose results came from a cache
    seconds: float = 0.0


def run_scene(scene, out=None, jobs=1, progress=None):
    """Run a scene (a path or a loaded :class:`Scene`); returns :class:`SceneResult`.

    The disk cache follows :mod:`symsph.core.cache`'s settings (``--cache-dir``,
    ``--no-cache``); blocks run in at most ``jobs`` worker processes."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    validate.integer(jobs, "jobs", lo=1)
    out_dir = output_folder(Path(out) if out is not None else Path("scene-output") / scene.stem)
    start = time.perf_counter()
    pairs = [(s, k) for s in scene.schemes for k in scene.kernels]
    results = run_blocks(_cached_block, [(scene.path, s, k, scene.outputs) for s, k in pairs], jobs=jobs,
                         progress=progress, label=lambda b: f"{b[1]} x {b[2]}")
    blocks, steps, hits = {}, [], []
    for pair, (data, ran, cached) in zip(pairs, results):
        blocks[pair] = data
        steps.extend(ran)
        hits.extend(cached)
    files = _write_outputs(scene, blocks, out_dir)
    return SceneResult(scene, files, steps, hits, time.perf_counter() - start)
