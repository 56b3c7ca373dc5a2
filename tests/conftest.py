import os
import tempfile

import pytest

# Keep test runs away from the user's cache; a session-wide directory still lets
# the expensive order derivations be shared between test modules.
_CACHE = tempfile.mkdtemp(prefix="symsph-test-cache-")
os.environ.setdefault("SYMSPH_CACHE_DIR", _CACHE)


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """An empty disk cache and an empty memory cache for one test."""
    from symsph import cache
    monkeypatch.setenv("SYMSPH_CACHE_DIR", str(tmp_path / "cache"))
    cache.set_cache_dir(None)
    cache.set_enabled(None)
    cache.clear_cache(memory=True, disk=False)
    yield tmp_path / "cache"
    cache.clear_cache(memory=True, disk=False)
