import pickle
import warnings

import pytest

import symsph
from symsph import cache


def test_hit_from_memory_then_disk(fresh_cache):
    calls = []

    def compute():
        calls.append(1)
        return {"value": 42}

    assert cache.cached("unit", ("a",), compute) == {"value": 42}
    assert cache.cached("unit", ("a",), compute) == {"value": 42}
    assert len(calls) == 1
    cache.clear_cache(memory=True, disk=False)
    assert cache.cached("unit", ("a",), compute) == {"value": 42}     # from disk
    assert len(calls) == 1
    assert list(fresh_cache.glob("*/*.pkl"))


def test_key_depends_on_content():
    k1 = cache.content_key("orders", "difference", symsph.scheme("difference").content_key,
                           "wendland_c2", symsph.kernel("wendland_c2").content_key)
    k2 = cache.content_key("orders", "difference", symsph.scheme("difference").content_key,
                           "wendland_c2", symsph.kernel("wendland_c4").content_key)
    assert k1 != k2
    assert symsph.scheme("nested").content_key != symsph.scheme("direct").content_key


@pytest.mark.parametrize("damage", ["garbage", "truncate", "flip"])
def test_corrupt_entry_is_reported_and_recomputed(fresh_cache, damage):
    calls = []

    def compute():
        calls.append(1)
        return list(range(100))

    cache.cached("unit", (damage,), compute)
    path = next(fresh_cache.glob("*/*.pkl"))
    blob = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(b"not a cache entry")
    elif damage == "truncate":
        path.write_bytes(blob[: len(blob) // 2])
    else:
        path.write_bytes(blob[:-3] + bytes([blob[-3] ^ 0xFF]) + blob[-2:])
    cache.clear_cache(memory=True, disk=False)
    with pytest.warns(cache.CacheWarning):
        assert cache.cached("unit", (damage,), compute) == list(range(100))
    assert len(calls) == 2
    # the recomputed entry is sound again
    cache.clear_cache(memory=True, disk=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cache.cached("unit", (damage,), compute) == list(range(100))
    assert len(calls) == 2


def test_disabled_cache_writes_nothing(fresh_cache):
    cache.set_enabled(False)
    try:
        cache.cached("unit", ("off",), lambda: 1)
        assert not fresh_cache.exists() or not list(fresh_cache.glob("*/*.pkl"))
    finally:
        cache.set_enabled(None)


def test_orders_are_cached_on_disk(fresh_cache):
    o1 = symsph.orders("difference", "wendland_c2")
    cache.clear_cache(memory=True, disk=False)
    o2 = symsph.orders("difference", "wendland_c2")
    assert o1 == o2
    assert len(list(fresh_cache.glob("*/*.pkl"))) == 1
