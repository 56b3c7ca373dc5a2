"""Memory and disk cache for expensive steps, keyed by what each step depends on.

A step's key is its name, its inputs (exact kernel and scheme definitions, parameters)
and the source of the modules that compute it (``depends``), plus SymPy's version.
Editing a report caption therefore keeps the orders; editing the expansion code does
not return stale orders.

The disk cache lives in ``$SYMSPH_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/symsph``
(``~/.cache/symsph``); ``SYMSPH_NO_CACHE=1`` or :func:`set_enabled` turns the disk layer
off.  The folder is marked as a symsph cache by a file ``SYMSPH-CACHE``; symsph refuses
to write into or clear a non-empty folder without that marker (a project folder chosen
by mistake is never touched), and deletes only files it wrote itself.  Writes are
atomic (temporary file + ``os.replace``); each entry carries a header and a SHA-256 of
its payload, and a corrupt or truncated entry is reported once, deleted and recomputed.
The folder is kept below ``$SYMSPH_CACHE_MAX_MB`` (default 500 MB) by removing the
least recently used entries.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import pickle
import re
import sys
import tempfile
import time
import warnings
from pathlib import Path

from .errors import SymsphError

__all__ = [
    "cached",
    "lookup",
    "store",
    "ledger",
    "note",
    "cache_dir",
    "set_cache_dir",
    "set_enabled",
    "enabled",
    "clear_cache",
    "prune",
    "info",
    "content_key",
    "source_fingerprint",
    "CacheWarning",
    "MARKER",
    "DEFAULT_MAX_MB",
]

_MAGIC = b"symsph-cache-v2\n"
MARKER = "SYMSPH-CACHE"
DEFAULT_MAX_MB = 500.0
_ENTRY = re.compile(r"^[0-9a-f]{32}\.pkl$")
_memory: dict = {}
_settings = {"dir": None, "enabled": None}
_reported: set = set()
_fingerprints: dict = {}
_checked_dirs: set = set()


class CacheWarning(UserWarning):
    """A disk-cache entry was unreadable and has been recomputed."""


def source_fingerprint(modules):
    """A hash of the source files of ``modules`` and SymPy's version.

    Entries are dotted module names, or paths of other source files relative to the
    package (``"numeric/_kernels.c"``)."""
    key = tuple(modules)
    if key not in _fingerprints:
        import sympy

        h = hashlib.sha256(sympy.__version__.encode())
        for name in sorted(key):
            if "/" in name:
                path = Path(__file__).resolve().parent.parent / name
            else:
                spec = importlib.util.find_spec(name)
                path = None if spec is None or spec.origin is None else Path(spec.origin)
            if path is None or not path.is_file():
                raise SymsphError(f"cache: cannot find the source of {name!r}")
            h.update(name.encode())
            h.update(path.read_bytes())
        _fingerprints[key] = h.hexdigest()[:16]
    return _fingerprints[key]


def content_key(step, parts, depends=()):
    """The hex key of one step: its name, inputs and the fingerprint of its code."""
    return hashlib.sha256(repr((step, tuple(parts), source_fingerprint(depends))).encode()).hexdigest()[:32]


def cache_dir():
    """The disk-cache directory in use."""
    if _settings["dir"] is not None:
        return Path(_settings["dir"])
    env = os.environ.get("SYMSPH_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "symsph"


def set_cache_dir(path):
    """Use ``path`` for the disk cache (``None`` restores the default)."""
    _settings["dir"] = None if path is None else str(path)


def enabled():
    """Whether the disk layer is on."""
    if _settings["enabled"] is not None:
        return _settings["enabled"]
    return os.environ.get("SYMSPH_NO_CACHE", "") in ("", "0")


def set_enabled(flag):
    """Turn the disk cache on or off (``None`` follows ``SYMSPH_NO_CACHE``)."""
    _settings["enabled"] = flag


def _max_bytes():
    text = os.environ.get("SYMSPH_CACHE_MAX_MB")
    try:
        mb = float(text) if text else DEFAULT_MAX_MB
    except ValueError:
        raise SymsphError(f"$SYMSPH_CACHE_MAX_MB must be a number, got {text!r}") from None
    return mb * 2**20


def _is_cache_folder(root):
    """True for a marked folder, a missing one or an empty one (which becomes a cache)."""
    if not root.exists():
        return True
    if not root.is_dir():
        return False
    if (root / MARKER).is_file():
        return True
    children = list(root.iterdir())
    # empty, or a cache written before the marker existed: only key-shaped entries
    return all(
        c.is_dir()
        and re.fullmatch(r"[0-9a-f]{2}", c.name)
        and all(_ENTRY.match(f.name) or f.name.startswith(".tmp-") for f in c.iterdir())
        for c in children
    )


def _require_cache_folder(root):
    if root in _checked_dirs:
        return
    if not _is_cache_folder(root):
        raise SymsphError(
            f"{str(root)!r} is not a symsph cache (no {MARKER} marker and not empty); "
            "choose a new or empty folder for --cache-dir / $SYMSPH_CACHE_DIR"
        )
    _checked_dirs.add(root)


def _mark(root):
    marker = root / MARKER
    if not marker.exists():
        root.mkdir(parents=True, exist_ok=True)
        marker.write_text(json.dumps({"what": "symsph disk cache", "format": 2}) + "\n")


def _path(key):
    return cache_dir() / key[:2] / f"{key}.pkl"


def _read(key):
    path = _path(key)
    try:
        blob = path.read_bytes()
    except OSError:
        return False, None
    try:
        if not blob.startswith(_MAGIC):
            raise ValueError("bad header")
        end = blob.index(b"\n", len(_MAGIC))
        digest, payload = blob[end + 1 : end + 65], blob[end + 65 :]
        if hashlib.sha256(payload).hexdigest().encode() != digest:
            raise ValueError("checksum mismatch (truncated or corrupted)")
        value = pickle.loads(payload)
    except Exception as exc:  # any unreadable entry is recomputed
        if key not in _reported:
            _reported.add(key)
            warnings.warn(
                f"symsph cache entry {path} is unreadable ({exc}); recomputing it", CacheWarning, stacklevel=3
            )
        try:
            path.unlink()
        except OSError:
            pass
        return False, None
    try:
        os.utime(path)  # least-recently-used order for pruning
    except OSError:
        pass
    return True, value


def _write(key, step, value):
    root = cache_dir()
    path = _path(key)
    try:
        payload = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
        _mark(root)
        path.parent.mkdir(parents=True, exist_ok=True)
        header = json.dumps({"step": step, "created": round(time.time(), 3)}).encode()
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".pkl")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(_MAGIC + header + b"\n" + hashlib.sha256(payload).hexdigest().encode() + payload)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    except (OSError, pickle.PicklingError, TypeError, AttributeError) as exc:
        print(f"symsph: could not write cache entry ({exc}); continuing without it", file=sys.stderr)
        return
    prune()


def _get(key):
    """``(found, value)`` from memory, then disk."""
    if key in _memory:
        return True, _memory[key]
    if enabled():
        _require_cache_folder(cache_dir())
        ok, value = _read(key)
        if ok:
            _memory[key] = value
            return True, value
    return False, None


def _put(key, step, value):
    _memory[key] = value
    if enabled():
        _require_cache_folder(cache_dir())
        _write(key, step, value)


class _Ledger:
    """What the steps inside a :func:`ledger` block did: computed, or found in a cache."""

    def __init__(self):
        self.computed, self.cached = [], []


_ledgers: list = []


class ledger:
    """``with cache.ledger() as log:`` records every :func:`cached` step run inside the block
    in ``log.computed`` or ``log.cached`` (names as given by the caller's ``label``)."""

    def __enter__(self):
        self.log = _Ledger()
        _ledgers.append(self.log)
        return self.log

    def __exit__(self, *exc):
        _ledgers.remove(self.log)
        return False


def note(step, computed):
    """Record a step in the active ledgers (for steps that have no disk cache of their own)."""
    for log in _ledgers:
        (log.computed if computed else log.cached).append(step)


def cached(step, parts, compute, depends=(), label=None):
    """``compute()`` for ``step`` keyed by ``parts`` and the source of ``depends``, from
    cache when possible.  ``label`` names the step in active ledgers (default ``step``)."""
    key = content_key(step, parts, depends)
    found, value = _get(key)
    if not found:
        value = compute()
        _put(key, step, value)
    note(label or step, not found)
    return value


def lookup(step, parts, depends=()):
    """``(found, value)`` for ``(step, parts)`` (memory, then disk)."""
    return _get(content_key(step, parts, depends))


def store(step, parts, value, depends=()):
    """Cache ``value`` for ``(step, parts)`` (memory, and disk when enabled)."""
    _put(content_key(step, parts, depends), step, value)


def _entries(root):
    """``[(path, size, mtime)]`` of the entries symsph wrote (key-shaped names, valid magic)."""
    out = []
    if not root.is_dir():
        return out
    for sub in root.iterdir():
        if not (sub.is_dir() and re.fullmatch(r"[0-9a-f]{2}", sub.name)):
            continue
        for path in sub.iterdir():
            if not (_ENTRY.match(path.name) and path.name.startswith(sub.name)):
                continue
            try:
                with open(path, "rb") as fh:
                    if fh.read(len(_MAGIC)) != _MAGIC:
                        continue
                st = path.stat()
            except OSError:
                continue
            out.append((path, st.st_size, st.st_mtime))
    return out


def prune(max_bytes=None):
    """Remove least-recently-used entries until the cache is below ``max_bytes``
    (default ``$SYMSPH_CACHE_MAX_MB``); returns the number removed."""
    root = cache_dir()
    limit = _max_bytes() if max_bytes is None else float(max_bytes)
    entries = _entries(root)
    total = sum(size for _, size, _ in entries)
    removed = 0
    if total <= limit:
        return 0
    for path, size, _ in sorted(entries, key=lambda e: e[2]):
        if total <= 0.8 * limit:
            break
        try:
            path.unlink()
            total -= size
            removed += 1
        except OSError:
            pass
    return removed


def info():
    """Plain data about the disk cache: folder, entries, bytes, per-step counts."""
    root = cache_dir()
    entries = _entries(root)
    steps = {}
    for path, size, _ in entries:
        try:
            with open(path, "rb") as fh:
                fh.read(len(_MAGIC))
                step = json.loads(fh.readline().decode()).get("step", "?")
        except (OSError, ValueError):
            step = "?"
        count, total = steps.get(step, (0, 0))
        steps[step] = (count + 1, total + size)
    return {
        "folder": str(root),
        "is_cache": (root / MARKER).is_file(),
        "entries": len(entries),
        "bytes": sum(s for _, s, _ in entries),
        "max_bytes": _max_bytes(),
        "steps": {k: {"entries": c, "bytes": b} for k, (c, b) in sorted(steps.items())},
    }


def clear_cache(memory=True, disk=True):
    """Forget cached results (in this process and/or on disk).

    On disk only entries symsph wrote are removed, and only in a marked cache folder;
    a non-empty folder without the marker is refused with an error.
    """
    if memory:
        _memory.clear()
    if disk:
        root = cache_dir()
        if not root.exists():
            return 0
        if not (root / MARKER).is_file():
            if root.is_dir() and not any(root.iterdir()):
                return 0
            raise SymsphError(f"{str(root)!r} is not a symsph cache (no {MARKER} marker); nothing deleted")
        removed = 0
        for path, _, _ in _entries(root):
            try:
                path.unlink()
                removed += 1
            except OSError:
                pass
        for sub in root.iterdir():
            if sub.is_dir() and re.fullmatch(r"[0-9a-f]{2}", sub.name):
                try:
                    sub.rmdir()  # only when empty
                except OSError:
                    pass
        return removed
    return 0
