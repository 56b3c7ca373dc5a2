"""Process-wide settings in one place, and the bounded memo tables.

:func:`settings` is a context manager over the disk cache's folder and switch and the size
of the in-process memo tables (the derived objects :func:`symsph.dispersion`,
:func:`symsph.sound.wave` and the codes keep for reuse):

>>> import symsph, tempfile
>>> with symsph.settings(cache_dir=tempfile.mkdtemp(), cache=False) as s:
...     s["cache"]
False
>>> symsph.settings()["memo_size"]
256
"""

from __future__ import annotations

import contextlib
from collections import OrderedDict

from . import cache as _cache
from .errors import DomainError

__all__ = ["settings", "Memo", "MEMO_SIZE"]

#: how many derived objects each memo table keeps (least recently used dropped first)
MEMO_SIZE = 256
_state = {"memo_size": MEMO_SIZE}
_memos: list = []


class Memo:
    """A bounded memo table (least recently used dropped), sized by :func:`settings`."""

    def __init__(self):
        self._data = OrderedDict()
        _memos.append(self)

    def get(self, key, make):
        """The value for ``key``, made by ``make()`` on a miss."""
        if key in self._data:
            self._data.move_to_end(key)
            return self._data[key]
        value = make()
        self._data[key] = value
        self._trim()
        return value

    def _trim(self):
        while len(self._data) > _state["memo_size"]:
            self._data.popitem(last=False)

    def clear(self):
        self._data.clear()

    def __len__(self):
        return len(self._data)

    def __contains__(self, key):
        return key in self._data


def _current():
    return {"cache_dir": str(_cache.cache_dir()), "cache": _cache.enabled(), "memo_size": _state["memo_size"]}


class _Settings(contextlib.AbstractContextManager):
    def __init__(self, changes):
        self._before = (_cache._settings["dir"], _cache._settings["enabled"], _state["memo_size"])
        if "cache_dir" in changes:
            _cache.set_cache_dir(changes["cache_dir"])
        if "cache" in changes:
            _cache.set_enabled(changes["cache"])
        if "memo_size" in changes:
            _state["memo_size"] = changes["memo_size"]
            for memo in _memos:
                memo._trim()

    def __getitem__(self, name):
        return _current()[name]

    def __repr__(self):
        return f"settings({', '.join(f'{k}={v!r}' for k, v in _current().items())})"

    def __exit__(self, *exc):
        _cache._settings["dir"], _cache._settings["enabled"], _state["memo_size"] = self._before
        return False


_UNSET = object()


def settings(cache_dir=_UNSET, cache=_UNSET, memo_size=_UNSET):
    """Change symsph's settings; as a context manager, only inside the ``with`` block.

    ``cache_dir``: the disk cache's folder (``None``: ``$SYMSPH_CACHE_DIR`` or
    ``~/.cache/symsph``); ``cache``: the disk cache on or off (``None``: follow
    ``$SYMSPH_NO_CACHE``); ``memo_size``: how many derived objects each in-process memo
    table keeps (default :data:`MEMO_SIZE`).  Called without arguments it shows the
    current values (``settings()["cache_dir"]``)."""
    changes = {}
    if cache_dir is not _UNSET:
        changes["cache_dir"] = cache_dir
    if cache is not _UNSET:
        if cache not in (None, True, False):
            raise DomainError(f"cache must be True, False or None, got {cache!r}")
        changes["cache"] = cache
    if memo_size is not _UNSET:
        if not isinstance(memo_size, int) or isinstance(memo_size, bool) or memo_size < 1:
            raise DomainError(f"memo_size must be a positive integer, got {memo_size!r}")
        changes["memo_size"] = memo_size
    return _Settings(changes)
