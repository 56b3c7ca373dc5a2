"""Memory and disk cache for expensive symbolic steps.

Entries are keyed by content: the step name, the exact definitions involved
(kernel pieces, scheme declaration), the step's parameters and a fingerprint
of the library (symsph's source and SymPy's version), so editing a kernel, a
scheme or the derivation code can never return a stale result.

The disk cache lives in ``$SYMSPH_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/symsph`` (``~/.cache/symsph``); ``SYMSPH_NO_CACHE=1`` or
:func:`set_enabled` turns the disk layer off.  Writes are atomic (temporary
file + ``os.replace``) so concurrent runs never see half an entry; each entry
carries a SHA-256 of its payload, and a corrupt or truncated entry is
reported once, deleted and recomputed, never trusted.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
import tempfile
import warnings
from pathlib import Path

__all__ = ["cached", "lookup", "store", "cache_dir", "set_cache_dir", "set_enabled", "clear_cache",
           "content_key", "CacheWarning"]

_MAGIC = b"symsph-cache-v1\n"
_memory: dict = {}
_settings = {"dir": None, "enabled": None}
_reported: set = set()


class CacheWarning(UserWarning):
    """A disk-cache entry was unreadable and has been recomputed."""


def _fingerprint():
    import sympy
    h = hashlib.sha256(sympy.__version__.encode())
    here = Path(__file__).parent
    for path in sorted(here.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


_FINGERPRINT = None


def content_key(*parts):
    """A hex key for ``parts`` plus the library fingerprint."""
    global _FINGERPRINT
    if _FINGERPRINT is None:
        _FINGERPRINT = _fingerprint()
    return hashlib.sha256(repr((_FINGERPRINT,) + parts).encode()).hexdigest()[:32]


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


def _enabled():
    if _settings["enabled"] is not None:
        return _settings["enabled"]
    return os.environ.get("SYMSPH_NO_CACHE", "") in ("", "0")


def set_enabled(flag):
    """Turn the disk cache on or off (``None`` follows ``SYMSPH_NO_CACHE``)."""
    _settings["enabled"] = flag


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
        digest, payload = blob[len(_MAGIC):len(_MAGIC) + 64], blob[len(_MAGIC) + 64:]
        if hashlib.sha256(payload).hexdigest().encode() != digest:
            raise ValueError("checksum mismatch (truncated or corrupted)")
        return True, pickle.loads(payload)
    except Exception as exc:  # any unreadable entry is recomputed
        if key not in _reported:
            _reported.add(key)
            warnings.warn(f"symsph cache entry {path} is unreadable ({exc}); recomputing it",
                          CacheWarning, stacklevel=3)
        try:
            path.unlink()
        except OSError:
            pass
        return False, None


def _write(key, value):
    path = _path(key)
    try:
        payload = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".pkl")
        with os.fdopen(fd, "wb") as fh:
            fh.write(_MAGIC + hashlib.sha256(payload).hexdigest().encode() + payload)
        os.replace(tmp, path)
    except (OSError, pickle.PicklingError, TypeError, AttributeError) as exc:
        print(f"symsph: could not write cache entry ({exc}); continuing without it", file=sys.stderr)


def _get(key):
    """``(found, value)`` from memory, then disk."""
    if key in _memory:
        return True, _memory[key]
    if _enabled():
        ok, value = _read(key)
        if ok:
            _memory[key] = value
            return True, value
    return False, None


def _put(key, value):
    _memory[key] = value
    if _enabled():
        _write(key, value)


def cached(step, parts, compute):
    """Return ``compute()`` for the step ``step`` keyed by ``parts``, from cache when possible."""
    key = content_key(step, *parts)
    found, value = _get(key)
    if not found:
        value = compute()
        _put(key, value)
    return value


def lookup(step, parts):
    """The cached value of ``(step, parts)`` or ``None`` (memory, then disk)."""
    return _get(content_key(step, *parts))[1]


def store(step, parts, value):
    """Cache ``value`` for ``(step, parts)`` (memory, and disk when enabled)."""
    _put(content_key(step, *parts), value)


def clear_cache(memory=True, disk=True):
    """Forget cached results (in this process and/or on disk)."""
    if memory:
        _memory.clear()
    if disk:
        root = cache_dir()
        if root.is_dir():
            for path in root.glob("*/*.pkl"):
                try:
                    path.unlink()
                except OSError:
                    pass
