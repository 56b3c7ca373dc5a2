"""Scenes: declarative studies in TOML, computed lazily as a graph of steps.

A scene names schemes and kernels and asks for outputs; each output kind needs some
steps of the pipeline and no others:

======================  ========================================================================
kind                    steps it runs (per scheme x kernel)
======================  ========================================================================
orders                  lattice, expansion (+ stability with stability = true)
adr_curve               lattice, evaluator                 (never the expansion)
error_map               lattice, evaluator
stability_map           lattice, evaluator                 (sign and ``log10 |M|`` over (K, phi))
cheapest                lattice, evaluator
stability               lattice, stability
simulation              lattice, evaluator, simulation     (K, phi or points = [[K, phi], ...])
======================  ========================================================================

Sound waves (:mod:`symsph.analysis.sound`) select ``formulations`` (names of
``symsph.sound.CATALOGUE``) instead of schemes; their kinds run per formulation x kernel
(``sound_curve``, ``sound_orders``, ``sound_stability``) or per kernel (``sound_cheapest``,
``sound_spurious``):

======================  =====================================================================
kind                    what it computes
======================  =====================================================================
sound_curve             phase-speed and damping errors along K (phi fixed) or phi (K fixed)
sound_orders            the ``derive-orders --sound`` records, stability summary included
sound_stability         certified lattice verdicts, growth and the RK4 step at each phi
sound_cheapest          per dissipation model: the fewest neighbours for ``|B| <= target``
sound_spurious          damping per period of artificial viscosity and delta-SPH on sound
sound_simulation        the particle code's measured omega against the derived one at [K, phi]
sound_finite_amplitude  a standing wave of finite amplitude against a spectral solution of the
                        nonlinear PDE, and the linear theory's prediction of that error
======================  =====================================================================

On a 2D or 3D lattice (``[select] lattice = "square"``, any of :data:`symsph.LATTICES`;
default ``"line"``, the 1D analysis) the Laplacian kinds ``orders`` (the Poisson-summation
orders, :meth:`~symsph.analysis.lattice_dispersion.LatticeDispersion.order_phi`),
``adr_curve`` (``B`` along ``phi``, with an optional ``direction``) and ``stability`` (the
certificate over the Brillouin zone, :func:`symsph.zone_stability`, at each ``phi``) run
there, and two kinds exist only there:

======================  =====================================================================
kind                    what it computes (2D and 3D lattices)
======================  =====================================================================
anisotropy              ``M`` over directions at each ``K`` of a list, one ``phi``: the circle
                        (2D) or the axes and diagonals (3D), with the extremes
zone_map                ``M`` over the Brillouin zone at one ``phi`` (the plane ``k_z = 0``
                        in 3D), ``null`` outside the first zone
======================  =====================================================================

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
from ..core.errors import SchemeError, SymsphError
from .parallel import run_blocks

__all__ = [
    "SceneError",
    "Scene",
    "SceneResult",
    "load_scene",
    "run_scene",
    "output_folder",
    "OUTPUT_KINDS",
    "STEPS",
    "LIMITS",
    "SCENE_DEPEND",
    "SOUND_SCENE_DEPEND",
    "SOUND_KINDS",
    "KERNEL_KINDS",
    "LATTICE_KINDS",
    "MULTI_D_KINDS",
]

STEPS = ("lattice", "evaluator", "expansion", "stability", "simulation")

#: what one output may ask for before it is refused at validation
LIMITS = {
    "map_points": 1_000_000,  # K points x phi points of one map
    "curve_points": 1_000_000,
    "stability_points": 20_000,  # spacings of one stability output (each a certified scan)
    "zone_stability_points": 50,  # the same on a 2D or 3D lattice (a certificate over the zone each)
    "cheapest_N_max": 100_000,  # 1/phi_min of the validated range
    "json_bytes": 100 * 2**20,  # estimated size of one output file
}

#: modules whose code a scene block's data depends on (its cache key)
#: modules whose code a sound block's data depends on
SOUND_SCENE_DEPEND = (
    "symsph.studies.scenes",
    "symsph.analysis.sound",
    "symsph.analysis.sound_stability",
    "symsph.simulate.sound",
    "symsph.simulate.particles",
    "symsph.analysis.sound_dissipation",
    "symsph.derivation.linearise",
    "symsph.definitions.systems",
    "symsph.analysis.dispersion",
    "symsph.derivation.asymptotics",
    "symsph.derivation.lattice",
    "symsph.definitions.kernels",
    "symsph.definitions.schemes",
    "symsph.definitions._integrals",
    "symsph.numeric.evaluator",
    "symsph.numeric.native",
    "numeric/_kernels.c",
    "symsph.numeric.reference",
    "symsph.numeric.trigpoly",
    "symsph.core.integrators",
    "symsph.core.validate",
)
SCENE_DEPEND = (
    "symsph.studies.scenes",
    "symsph.studies.records",
    "symsph.analysis.dispersion",
    "symsph.analysis.stability",
    "symsph.derivation.asymptotics",
    "symsph.derivation.lattice",
    "symsph.definitions.kernels",
    "symsph.definitions.schemes",
    "symsph.definitions._integrals",
    "symsph.numeric.evaluator",
    "symsph.numeric.native",
    "numeric/_kernels.c",
    "symsph.numeric.reference",
    "symsph.numeric.trigpoly",
    "symsph.core.geometry",
    "symsph.core.validate",
    "symsph.simulate.diffusion",
    "symsph.simulate.particles",
)


#: what a lattice scene's blocks depend on besides :data:`SCENE_DEPEND`
LATTICE_SCENE_DEPEND = (
    "symsph.analysis.lattice_dispersion",
    "symsph.analysis.lattice_stability",
    "symsph.derivation.fourier_nd",
    "symsph.derivation.poisson",
    "symsph.definitions.lattices",
    "symsph.definitions.radial",
    "symsph.definitions.vector_schemes",
    "symsph.numeric.folded",
)


class SceneError(SymsphError):
    """An invalid scene file: the message names the file, the key and the reason."""


# ---- the schema ------------------------------------------------------------------------
_NUMBER = (int, float)
_RANGE_KEYS = {"min": _NUMBER, "max": _NUMBER, "points": int}
_KIND_KEYS = {
    "orders": {"file": str, "stability": bool},
    "adr_curve": {"file": str, "K": _NUMBER, "phi": dict, "integer_phi": bool, "direction": list},
    "error_map": {"file": str, "K": dict, "phi": dict},
    "cheapest": {"file": str, "K": (int, float, list), "target": _NUMBER, "N_max": int},
    "stability": {"file": str, "phi": (list, dict)},
    "simulation": {"file": str, "K": _NUMBER, "phi": _NUMBER, "points": list},
    "stability_map": {"file": str, "K": dict, "phi": dict},
    "sound_curve": {"file": str, "K": (int, float, dict), "phi": (int, float, dict)},
    "sound_orders": {"file": str},
    "sound_stability": {"file": str, "phi": (list, dict)},
    "sound_cheapest": {
        "file": str,
        "K": (int, float, list),
        "target": _NUMBER,
        "nu": _NUMBER,
        "models": list,
        "N_max": int,
    },
    "sound_spurious": {"file": str, "K": dict, "phi": list, "alpha": _NUMBER, "delta": _NUMBER},
    "sound_simulation": {"file": str, "points": list},
    "sound_finite_amplitude": {"file": str, "K": list, "phi": _NUMBER, "amplitude": _NUMBER, "periods": _NUMBER},
    "anisotropy": {"file": str, "K": list, "phi": _NUMBER, "samples": int},
    "zone_map": {"file": str, "phi": _NUMBER, "points": int},
}
#: the kinds a 2D or 3D lattice scene may ask for (the others are one-dimensional analyses)
LATTICE_KINDS = ("orders", "adr_curve", "stability", "anisotropy", "zone_map")
#: the kinds only a 2D or 3D lattice has
MULTI_D_KINDS = ("anisotropy", "zone_map")
#: kinds computed per formulation x kernel, and per kernel
SOUND_KINDS = ("sound_curve", "sound_orders", "sound_stability", "sound_simulation", "sound_finite_amplitude")
KERNEL_KINDS = ("sound_cheapest", "sound_spurious")
_REQUIRED = {
    "orders": {"file"},
    "adr_curve": {"file", "K", "phi"},
    "error_map": {"file", "K", "phi"},
    "cheapest": {"file", "K", "target"},
    "stability": {"file", "phi"},
    "simulation": {"file"},
    "stability_map": {"file", "K", "phi"},
    "sound_curve": {"file", "K", "phi"},
    "sound_orders": {"file"},
    "sound_stability": {"file", "phi"},
    "sound_cheapest": {"file", "K", "target", "nu"},
    "sound_spurious": {"file", "K", "phi"},
    "sound_simulation": {"file", "points"},
    "sound_finite_amplitude": {"file", "K", "phi"},
    "anisotropy": {"file", "K", "phi"},
    "zone_map": {"file", "phi"},
}
_EXTENSIONS = {
    "orders": (".json", ".txt"),
    "adr_curve": (".json", ".pdf", ".png"),
    "error_map": (".json", ".pdf", ".png"),
    "cheapest": (".json",),
    "stability": (".json",),
    "simulation": (".json",),
    "stability_map": (".json", ".pdf", ".png"),
    "sound_curve": (".json", ".pdf", ".png"),
    "sound_orders": (".json",),
    "sound_stability": (".json",),
    "sound_cheapest": (".json",),
    "sound_spurious": (".json", ".pdf", ".png"),
    "sound_simulation": (".json",),
    "sound_finite_amplitude": (".json",),
    "anisotropy": (".json", ".pdf", ".png"),
    "zone_map": (".json", ".pdf", ".png"),
}
OUTPUT_KINDS = tuple(_KIND_KEYS)


def _type_name(t):
    ts = t if isinstance(t, tuple) else (t,)
    return " or ".join(
        {int: "integer", float: "number", str: "string", list: "array", dict: "table", bool: "boolean"}[x] for x in ts
    )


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
    formulations: tuple = ()
    lattice: str = "line"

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


def _check_spacings(path, where, phi):
    """``phi``: a range or a non-empty array of valid spacings (the stability kinds)."""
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


def _check_wavelengths(path, where, K):
    """``K``: one valid wavelength or a non-empty array of them (the cheapest kinds)."""
    Ks = K if isinstance(K, list) else [K]
    if not Ks or not all(_is(v, _NUMBER) for v in Ks):
        raise _err(path, f"{where}.K", "must be a positive number or a non-empty array of them")
    for v in Ks:
        _check_K(path, f"{where}.K", v)


def _check_simulation_points(path, where, pts, rhs_evaluations, what, single=False):
    """``[[K, phi], ...]``: resolvable, realisable lattices within the simulation budgets
    (``single``: one point given as the keys ``K`` and ``phi`` of the output)."""
    from ..simulate.particles import MAX_PARTICLES, check_resources, realise_lattice

    for j, (Kv, ph) in enumerate(pts):
        key = where if single else f"{where}.points[{j}]"
        _check_phi(path, key, ph)
        _check_K(path, key, Kv)
        if Kv < 2 * ph:
            raise _err(
                path, f"{where}.K" if single else key, f"K = {Kv} is below the resolvable limit 2 phi = {2 * ph}"
            )
        n, _, _ = _checked(path, key, lambda: realise_lattice(float(Kv), float(ph), MAX_PARTICLES))
        _checked(
            path,
            key,
            lambda: check_resources(n, 2 * math.floor(1 / ph) + 1, rhs_evaluations, f"{what} at K = {Kv}, phi = {ph}"),
        )


def _check_output_size(path, key, n_values, pairs):
    estimate = n_values * pairs * 24  # bytes of JSON per number, measured
    if estimate > LIMITS["json_bytes"]:
        raise _err(
            path,
            key,
            f"the output would be about {estimate / 2**20:.0f} MB of JSON "
            f"({n_values:,} values x {pairs} pairs), above {LIMITS['json_bytes'] / 2**20:.0f} MB",
        )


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
    from ..analysis.sound import CATALOGUE

    for key in sel:
        if key not in ("schemes", "kernels", "formulations", "lattice"):
            raise _err(path, f"select.{key}", "unknown key (allowed: schemes, kernels, formulations, lattice)")
    lattice_name = _lattice_name(path, sel.get("lattice", "line"))
    outs = data.get("output")
    if not isinstance(outs, list) or not outs:
        raise _err(path, "output", "need at least one [[output]] block")
    kinds = {b.get("kind") for b in outs if isinstance(b, dict)}
    # schemes are needed by the Laplacian kinds, formulations by the per-formulation sound kinds
    needed = (
        {"kernels"}
        | ({"schemes"} if kinds - set(SOUND_KINDS) - set(KERNEL_KINDS) else set())
        | ({"formulations"} if kinds & set(SOUND_KINDS) else set())
    )
    names = {"schemes": (), "formulations": ()}
    for key, valid in (("schemes", SCHEMES), ("kernels", KERNELS), ("formulations", tuple(CATALOGUE))):
        value = sel.get(key)
        if value is None and key not in needed:
            continue
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise _err(path, f"select.{key}", "must be a non-empty array of names")
        for v in value:
            if v not in valid:
                raise _err(path, f"select.{key}", f"unknown {key[:-1]} {v!r} (valid: {', '.join(valid)})")
        names[key] = tuple(dict.fromkeys(value))
    _check_lattice_selection(path, lattice_name, kinds, names["kernels"])
    pairs = max(len(names["schemes"]), len(names["formulations"]), 1) * len(names["kernels"])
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
        if lattice_name == "line":
            _validate_values(path, where, kind, block, pairs)
        else:
            _validate_lattice_values(path, where, kind, block, pairs, lattice_name)
        outputs.append(Output(kind, fname, {k: v for k, v in block.items() if k not in ("kind", "file")}))
    return Scene(
        path,
        meta.get("title", Path(path).stem),
        names["schemes"],
        names["kernels"],
        tuple(outputs),
        names["formulations"],
        lattice_name,
    )


def _lattice_name(path, value):
    from ..definitions.lattices import LATTICES

    if not isinstance(value, str) or value not in LATTICES:
        raise _err(path, "select.lattice", f"must be one of {', '.join(LATTICES)}, got {value!r}")
    return value


def _check_lattice_selection(path, lattice_name, kinds, kernels):
    """The kinds and kernels a lattice scene may have (refused in one line before any work)."""
    from ..core.errors import KernelError
    from ..definitions.lattices import lattice
    from ..definitions.radial import member

    if lattice_name == "line":
        for kind in sorted(kinds & set(MULTI_D_KINDS)):
            raise _err(path, "select.lattice", f"kind {kind!r} needs a 2D or 3D lattice (lattice = 'square', ...)")
        return
    for kind in sorted(kinds - set(LATTICE_KINDS)):
        raise _err(
            path,
            "select.lattice",
            f"kind {kind!r} is a one-dimensional analysis; on the {lattice_name} lattice a scene "
            f"may ask for {', '.join(LATTICE_KINDS)}",
        )
    d = lattice(lattice_name).dimension
    for k in kernels:
        try:
            member(k, d)
        except KernelError as exc:
            raise _err(path, "select.kernels", str(exc)) from None


def _validate_lattice_values(path, where, kind, block, pairs, lattice_name):
    from ..definitions.lattices import lattice

    dim = lattice(lattice_name).dimension
    if kind == "adr_curve":
        _check_phi_range(path, f"{where}.phi", block["phi"])
        _check_K(path, f"{where}.K", block["K"])
        _check_points(path, f"{where}.phi.points", block["phi"]["points"], "curve_points", "the curve")
        _check_direction(path, f"{where}.direction", block.get("direction"), dim)
        _check_output_size(path, where, 2 * block["phi"]["points"], pairs)
    elif kind == "stability":
        _check_spacings(path, where, block["phi"])
        n = block["phi"]["points"] if isinstance(block["phi"], dict) else len(block["phi"])
        if n > LIMITS["zone_stability_points"]:
            raise _err(
                path,
                f"{where}.phi",
                f"{n} spacings: at most {LIMITS['zone_stability_points']} on a lattice "
                "(each is a certificate over the Brillouin zone, seconds in 3D)",
            )
    elif kind == "orders" and block.get("stability"):
        raise _err(path, f"{where}.stability", "on a lattice, ask for kind 'stability' with the spacings")
    elif kind == "anisotropy":
        _check_phi(path, f"{where}.phi", block["phi"])
        _check_wavelengths(path, where, block["K"])
        samples = block.get("samples", 360)
        if not 8 <= samples <= 10_000:
            raise _err(path, f"{where}.samples", "must lie in [8, 10000]")
        _check_output_size(path, where, samples * len(block["K"]), pairs)
    elif kind == "zone_map":
        _check_phi(path, f"{where}.phi", block["phi"])
        n = block.get("points", 121)
        if not 8 <= n <= 1000:
            raise _err(path, f"{where}.points", "must lie in [8, 1000] (points per axis)")
        _check_output_size(path, where, n * n, pairs)


def _check_direction(path, key, direction, dim):
    if direction is None:
        return
    if len(direction) != dim or not all(_is(v, _NUMBER) and math.isfinite(v) for v in direction):
        raise _err(path, key, f"must be {dim} finite numbers")
    if not any(direction):
        raise _err(path, key, "must not be the zero vector")


def _validate_values(path, where, kind, block, pairs):
    if kind.startswith("sound_"):
        return _validate_sound(path, where, kind, block, pairs)
    if kind == "adr_curve":
        _check_phi_range(path, f"{where}.phi", block["phi"])
        _check_K(path, f"{where}.K", block["K"])
        _check_points(path, f"{where}.phi.points", block["phi"]["points"], "curve_points", "the curve")
        if block["K"] < 2 * block["phi"]["max"]:
            raise _err(
                path,
                f"{where}.K",
                f"K = {block['K']} is below the resolvable limit 2 phi = {2 * block['phi']['max']} at the largest phi",
            )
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
        _check_wavelengths(path, where, block["K"])
        if not 0 < block["target"] < 1:
            raise _err(path, f"{where}.target", "must lie in (0, 1)")
        N_max = block.get("N_max", 400)
        if not 1 <= N_max <= LIMITS["cheapest_N_max"]:
            raise _err(
                path,
                f"{where}.N_max",
                f"must lie in [1, {LIMITS['cheapest_N_max']:,}] "
                f"(1/phi within the validated range phi >= {validate.PHI_MIN:g})",
            )
    elif kind == "stability":
        _check_spacings(path, where, block["phi"])
    elif kind == "simulation":
        if ("points" in block) == ("K" in block or "phi" in block):
            raise _err(path, where, "give either K and phi, or points = [[K, phi], ...]")
        if "points" in block:
            pts = block["points"]
            if not pts or not all(
                isinstance(pt, list) and len(pt) == 2 and all(_is(v, _NUMBER) for v in pt) for pt in pts
            ):
                raise _err(path, f"{where}.points", "must be a non-empty array of [K, phi] pairs")
        elif not ("K" in block and "phi" in block):
            raise _err(path, where, "kind 'simulation' needs K and phi")
        _check_simulation_points(
            path,
            where,
            block.get("points", [[block.get("K"), block.get("phi")]]),
            2004 * 4 * 2,
            "the simulation",
            single="points" not in block,
        )


def _validate_sound(path, where, kind, block, pairs):
    if kind == "sound_curve":
        ranges = [key for key in ("K", "phi") if isinstance(block[key], dict)]
        if len(ranges) != 1:
            raise _err(path, where, "sound_curve needs one of K and phi as a range and the other as a number")
        along = ranges[0]
        if along == "K":
            _check_K_range(path, f"{where}.K", block["K"])
            _check_phi(path, f"{where}.phi", block["phi"])
            if block["K"]["max"] < 2 * block["phi"]:
                raise _err(path, f"{where}.K", "every K lies below the resolvable limit 2 phi")
        else:
            _check_phi_range(path, f"{where}.phi", block["phi"])
            _check_K(path, f"{where}.K", block["K"])
            if block["K"] < 2 * block["phi"]["max"]:
                raise _err(
                    path,
                    f"{where}.K",
                    f"K = {block['K']} is below the resolvable limit 2 phi = "
                    f"{2 * block['phi']['max']} at the largest phi",
                )
        n = block[along]["points"]
        _check_points(path, f"{where}.{along}.points", n, "curve_points", "the curve")
        _check_output_size(path, where, 3 * n, pairs)
    elif kind == "sound_stability":
        _check_spacings(path, where, block["phi"])
    elif kind == "sound_cheapest":
        from ..analysis.sound_dissipation import MODELS

        _check_wavelengths(path, where, block["K"])
        if not 0 < block["target"] < 1:
            raise _err(path, f"{where}.target", "must lie in (0, 1)")
        if not 0 < block["nu"] <= 1e6:
            raise _err(path, f"{where}.nu", "must lie in (0, 1e6] (nu/(c h))")
        models = block.get("models", list(MODELS))
        if not models or not all(isinstance(m, str) for m in models):
            raise _err(path, f"{where}.models", "must be a non-empty array of model names")
        for m in models:
            if m not in MODELS:
                raise _err(path, f"{where}.models", f"unknown dissipation model {m!r} (valid: {', '.join(MODELS)})")
        N_max = block.get("N_max", 200)
        if not 1 <= N_max <= LIMITS["cheapest_N_max"]:
            raise _err(path, f"{where}.N_max", f"must lie in [1, {LIMITS['cheapest_N_max']:,}]")
    elif kind == "sound_simulation":
        pts = block["points"]
        if not pts or not all(isinstance(pt, list) and len(pt) == 2 and all(_is(v, _NUMBER) for v in pt) for pt in pts):
            raise _err(path, f"{where}.points", "must be a non-empty array of [K, phi] pairs")
        # sound_mode's own estimate at its largest: 3 fields x 4 stages x 4 offsets x nested
        _check_simulation_points(path, where, pts, 4 * 3 * 4 * 2, "the sound simulation")
    elif kind == "sound_finite_amplitude":
        Ks = block["K"]
        if not Ks or not all(_is(v, _NUMBER) for v in Ks):
            raise _err(path, f"{where}.K", "must be a non-empty array of numbers")
        _check_phi(path, f"{where}.phi", block["phi"])
        for v in Ks:
            _check_K(path, f"{where}.K", v)
            ratio = v / block["phi"]
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) > 4096:
                raise _err(
                    path, f"{where}.K", f"K/phi = {ratio:g} must be an integer up to 4096 (one wavelength in the box)"
                )
            if v < 2:
                # a box shorter than two support radii holds a second wavelength (realise_lattice)
                raise _err(
                    path,
                    f"{where}.K",
                    f"K = {v:g}: the box of one wavelength must be at least 2 support radii long (K >= 2)",
                )
        if not 1e-8 <= block.get("amplitude", 1e-3) <= 0.2:
            raise _err(path, f"{where}.amplitude", "must lie in [1e-8, 0.2]")
        if not 0 < block.get("periods", 1.25) <= 100:
            raise _err(path, f"{where}.periods", "must lie in (0, 100]")
    elif kind == "sound_spurious":
        _check_K_range(path, f"{where}.K", block["K"])
        phi = block["phi"]
        if not phi or not all(_is(v, _NUMBER) for v in phi):
            raise _err(path, f"{where}.phi", "must be a non-empty array of numbers")
        for v in phi:
            _check_phi(path, f"{where}.phi", v)
        for key, default in (("alpha", 1.0), ("delta", 0.1)):
            if not 0 < block.get(key, default) <= 1e6:
                raise _err(path, f"{where}.{key}", "must lie in (0, 1e6]")
        n = block["K"]["points"] * len(phi)
        _check_points(path, where, n, "map_points", "the spurious-damping output")
        _check_output_size(path, where, n, pairs)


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
        return {
            "K": Ks.tolist(),
            "phi": phis.tolist(),
            "B": [[None if not math.isfinite(v) else v for v in row] for row in B.tolist()],
        }
    if out.kind == "cheapest":
        from ..analysis.resolution import smallest_resolution

        Ks = p["K"] if isinstance(p["K"], list) else [p["K"]]
        rows = []
        for Kv in Ks:
            Kv = float(Kv)
            found = smallest_resolution(
                lambda N: np.abs(d.error(np.full(N.shape, Kv), 1.0 / N)),
                p["target"],
                modulus=d.concrete.residue_modulus,
                floor=abs(d.continuum_error(Kv)),
                N_min=math.ceil(2.0 / Kv),
                start=int(p.get("N_max", 400)),
            )
            N = found.N
            rows.append(
                {
                    "K": Kv,
                    "N": N,
                    "phi": None if N is None else 1.0 / N,
                    "neighbours_per_support": None if N is None else 2 * N - 1,
                    **found.to_dict(),
                }
            )
        return rows
    if out.kind == "stability":
        from ..analysis.stability import TOLERANCE, analyse_stability, stability_margin

        phis = _grid(p["phi"]) if isinstance(p["phi"], dict) else np.asarray(p["phi"], dtype=float)
        m = stability_margin(scheme, kobj, phis)
        verdict = analyse_stability(scheme, kobj).to_dict()
        return {
            "phi": phis.tolist(),
            "M_min": np.atleast_1d(m.M_min).tolist(),
            "K_at_min": [None if math.isinf(v) else v for v in np.atleast_1d(m.K_at_min).tolist()],
            "stable_at_these_phi": bool(np.all(np.atleast_1d(m.M_min) >= -TOLERANCE)),
            "verdict": verdict,
        }
    if out.kind == "simulation":
        from ..simulate import mode_multiplier

        runs = []
        for Kv, ph in p.get("points", [[p.get("K"), p.get("phi")]]):
            r = mode_multiplier(scheme, kobj, float(Kv), float(ph))
            pred = float(d.multiplier(r.K_realised, float(ph), precision=40))
            runs.append(
                {
                    "K": r.K_realised,
                    "phi": r.phi,
                    "n_particles": r.n_particles,
                    "M_sim": r.M_sim,
                    "M_adr": pred,
                    "relative_difference": abs(r.M_sim - pred) / abs(pred) if pred else abs(r.M_sim),
                }
            )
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
        # log10 |M| (3 decimals; exact zeros at -300): how strongly each mode is damped relative
        # to the exact operator, so a stable map still says where short waves are barely damped
        log_m = np.full(KK.shape, np.nan)
        log_m[ok] = np.round(np.log10(np.maximum(np.abs(M), 1e-300)), 3)
        return {
            "K": Ks.tolist(),
            "phi": phis.tolist(),
            "sign": sign.tolist(),
            "log10_abs_M": [[None if np.isnan(v) else float(v) for v in row] for row in log_m],
        }
    raise AssertionError(out.kind)


def _compute_sound(out, name, kern):
    """The data of one sound output for one (formulation, kernel) or, for the per-kernel
    kinds, one kernel (``name`` is then ``None``)."""
    from ..analysis import sound as snd

    p = out.params
    if out.kind == "sound_orders":
        return snd.catalogue_entry(name, kern)
    if out.kind == "sound_curve":
        w = snd.wave(kernel=kern, **snd.CATALOGUE[name])
        along = "K" if isinstance(p["K"], dict) else "phi"
        xs = _grid(p[along])
        Kv = xs if along == "K" else np.full_like(xs, float(p["K"]))
        ph = xs if along == "phi" else np.full_like(xs, float(p["phi"]))
        ok = Kv >= 2 * ph
        phase = np.full(xs.shape, np.nan)
        phase[ok] = w.phase_speed_error(Kv[ok], ph[ok])
        damping = None
        if w.dissipative:
            damping = np.full(xs.shape, np.nan)
            damping[ok] = w.damping_error(Kv[ok], ph[ok])
        clean = lambda a: [None if not math.isfinite(v) else v for v in a.tolist()]  # noqa: E731
        return {
            "along": along,
            along: xs.tolist(),
            "K" if along == "phi" else "phi": float(p["K" if along == "phi" else "phi"]),
            "phase_error": clean(phase),
            "damping_error": None if damping is None else clean(damping),
            "dissipative": w.dissipative,
        }
    if out.kind == "sound_stability":
        w = snd.wave(kernel=kern, **snd.CATALOGUE[name])
        phis = _grid(p["phi"]) if isinstance(p["phi"], dict) else np.asarray(p["phi"], dtype=float)
        rows = []
        for ph in phis.tolist():
            v = w.lattice_stability(ph)
            rows.append(
                {
                    "phi": ph,
                    "verdict": v.verdict,
                    "growth": v.growth,
                    "K_growth": None if math.isinf(v.K_growth) else v.K_growth,
                    "dt_rk4": float(w.dt_max(ph, "rk4")) if v.verdict == "stable" else None,
                    "conditions": [list(c) for c in v.conditions],
                }
            )
        cont = w.continuum_stability()
        return {
            "continuum": cont.verdict,
            "long_wave": cont.long_wave,
            "continuum_bands": [list(b) for b in cont.bands],
            "continuum_growth": cont.max_growth,
            "spacings": rows,
        }
    if out.kind == "sound_simulation":
        from ..simulate.sound import sound_decay, sound_mode

        f = snd.CATALOGUE[name]
        w = snd.wave(kernel=kern, **f)
        # a switched artificial viscosity is not linear: a travelling wave run in time, against
        # the averaged model (its first-harmonic gain); everything else: one linearised step
        switched = f.get("viscosity") == "monaghan" and f.get("switch", "averaged") == "averaged"
        runs = []
        for Kv, ph in p["points"]:
            if switched:
                keys = ("density", "pressure", "background", "alpha", "hs", "eps")
                r = sound_decay(kern, float(Kv), float(ph), switch=True, **{k: f[k] for k in keys if k in f})
                accuracy, method = r.residual, "time domain (switched)"
            else:
                r = sound_mode(kern, float(Kv), float(ph), **f)
                accuracy, method = r.accuracy, "linearised step"
            derived = complex(w.omega(r.K_realised, float(ph), precision=40))
            runs.append(
                {
                    "K": r.K_realised,
                    "phi": float(ph),
                    "n_particles": r.n_particles,
                    "omega_sim": [r.omega.real, r.omega.imag],
                    "omega": [derived.real, derived.imag],
                    "relative_difference": abs(r.omega - derived) / abs(derived),
                    "accuracy": accuracy,
                    "method": method,
                }
            )
        cache.note(f"simulation:{name}/{kern}", True)
        return runs
    if out.kind == "sound_finite_amplitude":
        return _finite_amplitude(p, name, kern)
    if out.kind == "sound_cheapest":
        from ..analysis.sound_dissipation import MODELS, cheapest_dissipation

        Ks = p["K"] if isinstance(p["K"], list) else [p["K"]]
        return [
            r.to_dict()
            for Kv in Ks
            for r in cheapest_dissipation(
                float(Kv), p["target"], p["nu"], [kern], p.get("models", MODELS), p.get("N_max", 200)
            )
        ]
    if out.kind == "sound_spurious":
        from ..analysis.sound_dissipation import spurious_damping

        Ks = _grid(p["K"])
        out_rows = []
        for model, key, default in (("monaghan", "alpha", 1.0), ("delta-sph", "delta", 0.1)):
            try:
                out_rows.append(spurious_damping(model, kern, p.get(key, default), Ks, p["phi"]).to_dict())
            except SchemeError as err:  # no closed form for this kernel: recorded, not fatal
                out_rows.append({"model": model, "kernel": kern, "strength": p.get(key, default), "refused": str(err)})
        return out_rows
    raise AssertionError(out.kind)


def _finite_amplitude(p, name, kern):
    """The particle code at finite amplitude against the nonlinear PDE, beside the linear
    theory's prediction of that error (the derived lattice roots against the PDE's)."""
    from ..analysis import sound as snd
    from ..derivation.linearise import Omega, k
    from ..simulate.finite_amplitude import finite_amplitude_wave
    import sympy as sp

    f = snd.CATALOGUE[name]
    if (
        f.get("density") != "continuity"
        or f.get("background", 0.0)
        or f.get("viscosity") in (None, "monaghan")
        or f.get("diffusion")
    ):
        raise SchemeError(
            f"the finite-amplitude check needs continuity density, no background pressure and a "
            f"Laplacian viscosity; {name} is not one"
        )
    w = snd.wave(kernel=kern, **f)
    coeffs = sp.Poly(w.exact_polynomial.as_expr(), Omega).all_coeffs()
    runs = []
    for Kv in p["K"]:
        r = finite_amplitude_wave(
            kern,
            K=float(Kv),
            phi=float(p["phi"]),
            amplitude=p.get("amplitude", 1e-3),
            periods=p.get("periods", 1.25),
            nu=f["nu"],
            viscosity=f["viscosity"],
            pressure=f["pressure"],
        )
        kk = 2 * math.pi / r.K
        roots = []
        for om in (w.modes(r.K, r.phi), np.roots([complex(sp.N(c.subs(k, kk))) for c in coeffs])):
            s1, s2 = -1j * kk * om[np.argsort(-np.abs(om))][:2]  # the displacement mode dropped
            # v(t)/A of the standing wave released at rest density: exp(B t)_vv, B_vv = s1 + s2
            roots.append((s1 * np.exp(s1 * r.T) - s2 * np.exp(s2 * r.T)) / (s1 - s2))
        predicted = float(abs(roots[0] - roots[1]))
        runs.append({**r.as_dict(), "linear_prediction": predicted, "ratio": r.error / predicted})
    cache.note(f"simulation:{name}/{kern}", True)
    return runs


def _run_sound_block(path, name, kern, outputs):
    """Every sound output of one (formulation, kernel), or of one kernel: ``(data, steps, cached)``."""
    per_kernel = name is None
    with cache.ledger() as log:
        data = {}
        for i, out in enumerate(outputs):
            if (out.kind in KERNEL_KINDS) != per_kernel or not out.kind.startswith("sound_"):
                continue
            try:
                data[i] = _compute_sound(out, name, kern)
            except SchemeError as exc:
                # a combination symsph cannot analyse (no closed form): recorded, so that one
                # refused pair does not cost the whole scene
                data[i] = {"refused": str(exc)}
            except SymsphError as exc:
                what = kern if per_kernel else f"{name} x {kern}"
                raise SceneError(f"{path}: output[{i}] ({out.kind}, {what}): {exc}") from None
        cache.note(f"sound:{name or 'models'}/{kern}", True)
    computed = list(dict.fromkeys(log.computed))
    return data, computed, [step for step in dict.fromkeys(log.cached) if step not in computed]


def _cached_sound_block(path, name, kern, outputs):
    from ..analysis.sound import CATALOGUE
    from ..definitions.kernels import kernel as get_kernel

    kobj = get_kernel(kern)
    key = (
        name,
        repr(sorted(CATALOGUE[name].items())) if name else None,
        kobj.name,
        kobj.content_key,
        repr([(o.kind, sorted(o.params.items())) for o in outputs]),
    )
    return _through_block_cache(
        "scene-sound-block",
        key,
        SOUND_SCENE_DEPEND,
        f"block:{name or 'models'}/{kern}",
        lambda: _run_sound_block(path, name, kern, outputs),
    )


def _through_block_cache(step, key, depend, label, run):
    """``(data, steps, cached)`` of a block: from the block cache, or ``run()`` and stored."""
    found, value = cache.lookup(step, key, depend) if cache.enabled() else (False, None)
    if found:
        return value, [], [label]
    data, steps, hits = run()
    cache.store(step, key, data, depend)
    return data, steps, hits


def _compute_lattice(out, scheme, kobj, d):
    """The data of one output for one (scheme, kernel) on a 2D or 3D lattice (``d`` its
    :class:`~symsph.analysis.lattice_dispersion.LatticeDispersion`)."""
    from ..analysis.lattice_stability import zone_stability
    from .records import lattice_record

    p = out.params
    if out.kind == "orders":
        return lattice_record(scheme, kobj.name, d.lattice.name, d.orders)
    if out.kind == "adr_curve":
        phis = _grid(p["phi"])
        direction = p.get("direction")
        if p.get("integer_phi", False):
            phis = 1.0 / np.unique(np.round(1.0 / phis).astype(int))[::-1]
        B = np.asarray(d.error(np.full_like(phis, float(p["K"])), phis, direction))
        return {"phi": phis.tolist(), "B": B.tolist(), "K": float(p["K"]), "direction": direction}
    if out.kind == "stability":
        phis = _grid(p["phi"]) if isinstance(p["phi"], dict) else np.asarray(p["phi"], dtype=float)
        rows = []
        for ph in phis:
            z = zone_stability(scheme, kobj, d.lattice, float(ph))
            row = {k: v for k, v in z.to_dict().items() if k not in ("scheme", "kernel", "lattice")}
            row["dt_coefficient_rk4"] = z.dt_coefficient("rk4") if z.verdict == "stable" else None
            rows.append(row)
        return {"phi": phis.tolist(), "rows": rows, "stable_at_these_phi": all(r["verdict"] == "stable" for r in rows)}
    if out.kind == "anisotropy":
        phi = float(p["phi"])
        samples = int(p.get("samples", 360))
        if d.dimension == 2:
            angle = np.linspace(0, 2 * np.pi, samples, endpoint=False)
            dirs = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        else:
            dirs = np.array([[1, 0, 0], [1, 1, 0], [1, 1, 1]], dtype=float)
        curves = []
        for Kv in p["K"]:
            M = np.asarray(d.multiplier(np.full(len(dirs), float(Kv)), phi, dirs))
            lo, hi, e_lo, e_hi = d.anisotropy(float(Kv), phi)
            curves.append(
                {
                    "K": float(Kv),
                    "M": M.tolist(),
                    "M_min": lo,
                    "M_max": hi,
                    "direction_min": np.asarray(e_lo).tolist(),
                    "direction_max": np.asarray(e_hi).tolist(),
                }
            )
        key = "angle" if d.dimension == 2 else "directions"
        return {"phi": phi, key: angle.tolist() if d.dimension == 2 else dirs.tolist(), "curves": curves}
    if out.kind == "zone_map":
        phi = float(p["phi"])
        n = int(p.get("points", 121))
        # a square window (k in units of 1/dx) holding the zone's cut by the plane k_z = 0:
        # the zone's edge along each in-plane direction e is |k| = 1/max_G |2 e.G|/|G|^2
        walls = d.lattice.zone_walls
        angle = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        e = np.zeros((720, d.dimension))
        e[:, 0], e[:, 1] = np.cos(angle), np.sin(angle)
        edge = 1 / np.max(np.abs(e @ walls.T) * 2 / np.sum(walls**2, axis=1), axis=1)
        k_max = 1.02 * float(np.max(edge * np.maximum(np.abs(e[:, 0]), np.abs(e[:, 1]))))
        axis = np.linspace(-k_max, k_max, n)
        kx, ky = np.meshgrid(axis, axis)
        k = np.zeros((n * n, d.dimension))
        k[:, 0], k[:, 1] = kx.ravel(), ky.ravel()
        norm = np.linalg.norm(k, axis=1)
        # inside the first zone, and off the origin (where M is the long-wave limit, K -> infinity)
        inside = np.all(k @ walls.T <= 0.5 * np.sum(walls**2, axis=1) * (1 - 1e-12), axis=1) & (norm > 1e-6 * k_max)
        M = np.full(n * n, np.nan)
        # K = lambda/h = 2 pi/(|k| h) with |k| in 1/dx: K = 2 pi phi/|k dx|
        M[inside] = np.asarray(d.multiplier(2 * np.pi * phi / norm[inside], phi, k[inside]))
        grid_M = M.reshape(n, n)
        return {
            "phi": phi,
            "k_dx": axis.tolist(),
            "M": [[None if not math.isfinite(v) else v for v in row] for row in grid_M.tolist()],
            "M_min": float(np.nanmin(M)),
            "M_max": float(np.nanmax(M)),
            "negative_fraction": float(np.mean(M[inside] < 0)),
        }
    raise AssertionError(out.kind)


def _run_lattice_block(path, scheme, kern, outputs, lattice_name):
    from ..analysis.dispersion import dispersion
    from ..definitions.kernels import kernel as get_kernel

    with cache.ledger() as log:
        kobj = get_kernel(kern)
        d = dispersion(scheme, kobj, lattice=lattice_name)
        cache.note(f"lattice:{scheme}/{kern}@{lattice_name}", True)
        data = {}
        for i, out in enumerate(outputs):
            try:
                data[i] = _compute_lattice(out, scheme, kobj, d)
            except SymsphError as exc:
                raise SceneError(
                    f"{path}: output[{i}] ({out.kind}, {scheme} x {kern} on {lattice_name}): {exc}"
                ) from None
    computed = list(dict.fromkeys(log.computed))
    return data, computed, [step for step in dict.fromkeys(log.cached) if step not in computed]


def _run_block(path, scheme, kern, outputs, lattice="line"):
    """Everything one (scheme, kernel) needs for ``outputs``: ``(data, steps, cached)``."""
    if lattice != "line":
        return _run_lattice_block(path, scheme, kern, outputs, lattice)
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


def _block_key(pair, outputs, lattice="line"):
    from ..definitions.kernels import kernel as get_kernel
    from ..definitions.lattices import lattice as get_lattice
    from ..definitions.schemes import scheme as get_scheme
    from ..definitions.vector_schemes import vector_scheme

    kern = get_kernel(pair[1])
    key = [kern.name, kern.content_key, repr([(o.kind, sorted(o.params.items())) for o in outputs])]
    if lattice == "line":  # the 1D key as before (its cached blocks stay valid)
        sch = get_scheme(pair[0])
        return (sch.name, sch.content_key, *key)
    lat, vs = get_lattice(lattice), vector_scheme(pair[0])
    return (vs.name, vs.content_key, *key, lat.name, repr(lat.vectors))


def _cached_block(path, scheme, kern, outputs, lattice="line"):
    """A block from the block cache, or computed (and stored) when missing."""
    return _through_block_cache(
        "scene-block",
        _block_key((scheme, kern), outputs, lattice),
        SCENE_DEPEND if lattice == "line" else SCENE_DEPEND + LATTICE_SCENE_DEPEND,
        f"block:{scheme}/{kern}" + ("" if lattice == "line" else f"@{lattice}"),
        lambda: _run_block(path, scheme, kern, outputs, lattice),
    )


# ---- writing outputs --------------------------------------------------------------------------
def _write_atomic(path, text=None, fig=None):
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        if fig is not None:
            fig.savefig(
                tmp,
                format=path.suffix[1:],
                bbox_inches="tight",
                metadata={"CreationDate": None} if path.suffix == ".pdf" else None,
            )
        else:
            tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _write_sound_output(scene, i, out, sound_blocks, path):
    from .records import sound_record

    if out.kind in KERNEL_KINDS:
        payload = {k: sound_blocks[(None, k)][i] for k in scene.kernels}
        if out.kind == "sound_cheapest":
            rows = [r for k in scene.kernels for r in payload[k]]
            rows.sort(
                key=lambda r: (
                    r["K"],
                    r["refused"] is not None,
                    r["neighbours"] is None,
                    r["neighbours"] or 0,
                    r["model"],
                    r["kernel"],
                )
            )
            payload = rows
    else:
        payload = {f"{f}/{k}": sound_blocks[(f, k)][i] for f in scene.formulations for k in scene.kernels}
        if out.kind == "sound_orders":
            _write_atomic(path, json.dumps([sound_record(row) for row in payload.values()], indent=1) + "\n")
            return
    if path.suffix == ".json":
        _write_atomic(
            path,
            json.dumps({"scene": scene.title, "kind": out.kind, "params": out.params, "results": payload}, indent=1)
            + "\n",
        )
    else:
        from .figures import scene_figure

        _write_atomic(path, fig=scene_figure(out.kind, out.params, payload))


def _write_outputs(scene, blocks, out_dir, sound_blocks=None):
    written = []
    pairs = [(s, k) for s in scene.schemes for k in scene.kernels]
    for i, out in enumerate(scene.outputs):
        path = out_dir / out.file
        if out.kind.startswith("sound_"):
            _write_sound_output(scene, i, out, sound_blocks, path)
        elif out.kind == "orders":
            records = [blocks[p][i] for p in pairs]
            if path.suffix == ".json":
                _write_atomic(path, json.dumps(records, indent=1) + "\n")
            else:
                lines = [f"{'scheme':10s} {'kernel':16s} order_phi generic order_K unconditional"]
                lines += [
                    f"{r['scheme']:10s} {r['kernel']:16s} {str(r['order_phi']):9s} "
                    f"{str(r['order_phi_generic']):7s} {str(r['order_K']):7s} {r['unconditional']}"
                    for r in records
                ]
                _write_atomic(path, "\n".join(lines) + "\n")
        else:
            payload = {f"{s}/{k}": blocks[(s, k)][i] for s, k in pairs}
            if path.suffix == ".json":
                _write_atomic(
                    path,
                    json.dumps(
                        {"scene": scene.title, "kind": out.kind, "params": out.params, "results": payload}, indent=1
                    )
                    + "\n",
                )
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


def _dispatch(function, args):
    return function(*args)


@dataclass
class SceneResult:
    scene: Scene
    files: list
    steps: list = field(default_factory=list)  # steps that ran
    cached: list = field(default_factory=list)  # steps whose results came from a cache
    seconds: float = 0.0


def run_scene(scene, out=None, jobs=1, progress=None, scheduler=None):
    """Run a scene (a path or a loaded :class:`Scene`); returns :class:`SceneResult`.

    The disk cache follows :mod:`symsph.core.cache`'s settings (``--cache-dir``,
    ``--no-cache``); blocks run in at most ``jobs`` worker processes, or on a Dask cluster
    (``scheduler``: ``"local"`` or an address, see :func:`symsph.studies.parallel.run_blocks`);
    the output files are the same either way."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    validate.integer(jobs, "jobs", lo=1)
    out_dir = output_folder(Path(out) if out is not None else Path("scene-output") / scene.stem)
    start = time.perf_counter()
    laplacian = tuple(o for o in scene.outputs if not o.kind.startswith("sound_"))
    pairs = [(s, k) for s in scene.schemes for k in scene.kernels] if laplacian else []
    kinds = {o.kind for o in scene.outputs}
    sound_pairs = ([(f, k) for f in scene.formulations for k in scene.kernels] if kinds & set(SOUND_KINDS) else []) + (
        [(None, k) for k in scene.kernels] if kinds & set(KERNEL_KINDS) else []
    )
    # the Laplacian blocks see only the Laplacian outputs, so adding a sound output to a
    # scene keeps their cache; indices stay those of scene.outputs
    lap_outputs = tuple(o if not o.kind.startswith("sound_") else None for o in scene.outputs)
    work = [
        (
            _cached_block,
            (scene.path, s, k, tuple(o for o in lap_outputs if o is not None), scene.lattice),
            ("lap", s, k),
        )
        for s, k in pairs
    ]
    work += [(_cached_sound_block, (scene.path, f, k, scene.outputs), ("sound", f, k)) for f, k in sound_pairs]
    results = run_blocks(
        _dispatch,
        [(fn, args) for fn, args, _ in work],
        jobs=jobs,
        progress=progress,
        scheduler=scheduler,
        label=lambda b: f"{b[1][1]} x {b[1][2]}" if b[1][1] is not None else f"models x {b[1][2]}",
    )
    blocks, sound_blocks, steps, hits = {}, {}, [], []
    lap_index = [i for i, o in enumerate(lap_outputs) if o is not None]
    for (_, _, (family, a, b)), (data, ran, cached) in zip(work, results):
        if family == "lap":
            blocks[(a, b)] = {lap_index[j]: v for j, v in data.items()}
        else:
            sound_blocks[(a, b)] = data
        steps.extend(ran)
        hits.extend(cached)
    files = _write_outputs(scene, blocks, out_dir, sound_blocks)
    return SceneResult(scene, files, steps, hits, time.perf_counter() - start)
