import os
import shutil
import tempfile

import pytest

# Keep test runs away from the user's cache: a session-wide folder (removed when the session
# ends) still lets the expensive derivations be shared between test modules.
_SESSION = {}


def pytest_configure(config):
    if "SYMSPH_CACHE_DIR" not in os.environ:
        _SESSION["dir"] = tempfile.mkdtemp(prefix="symsph-test-cache-")
        os.environ["SYMSPH_CACHE_DIR"] = _SESSION["dir"]


def pytest_unconfigure(config):
    folder = _SESSION.pop("dir", None)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop("SYMSPH_CACHE_DIR", None)


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """An empty disk cache and an empty memory cache for one test."""
    from symsph.core import cache

    monkeypatch.setenv("SYMSPH_CACHE_DIR", str(tmp_path / "cache"))
    cache.set_cache_dir(None)
    cache.set_enabled(None)
    cache.clear_cache(memory=True, disk=False)
    yield tmp_path / "cache"
    cache.clear_cache(memory=True, disk=False)
    cache.set_cache_dir(None)
    cache.set_enabled(None)


@pytest.fixture
def no_disk_cache():
    """The disk cache switched off (and the memory cache emptied) for one test."""
    from symsph.core import cache

    cache.set_enabled(False)
    cache.clear_cache(memory=True, disk=False)
    yield
    cache.set_enabled(None)
