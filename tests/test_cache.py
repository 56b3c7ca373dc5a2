"""The disk cache: content keys per step, integrity, and safety of the user's files."""

import warnings

import pytest

import symsph
from symsph.core import cache
from symsph.core.errors import SymsphError


def test_hit_from_memory_then_disk(fresh_cache):
    calls = []

    def compute():
        calls.append(1)
        return {"value": 42}

    assert cache.cached("unit", ("a",), compute) == {"value": 42}
    assert cache.cached("unit", ("a",), compute) == {"value": 42}
    assert len(calls) == 1
    cache.clear_cache(memory=True, disk=False)
    assert cache.cached("unit", ("a",), compute) == {"value": 42}  # from disk
    assert len(calls) == 1
    assert list(fresh_cache.glob("*/*.pkl")) and (fresh_cache / cache.MARKER).is_file()


def test_key_depends_on_content_and_on_the_declared_code_only():
    parts = (
        "difference",
        symsph.scheme("difference").content_key,
        "wendland_c2",
        symsph.kernel("wendland_c2").content_key,
    )
    k1 = cache.content_key("orders", parts, ("symsph.derivation.asymptotics",))
    k2 = cache.content_key(
        "orders", parts[:3] + (symsph.kernel("wendland_c4").content_key,), ("symsph.derivation.asymptotics",)
    )
    assert k1 != k2
    assert symsph.scheme("nested").content_key != symsph.scheme("direct").content_key
    # the key hashes the step's own modules, not the whole tree: the report's code is not in it
    k3 = cache.content_key("orders", parts, ("symsph.derivation.asymptotics", "symsph.studies.report"))
    assert k3 != k1
    from symsph.analysis.dispersion import ORDERS_DEPEND

    assert not any(m.startswith("symsph.studies") for m in ORDERS_DEPEND)


def test_editing_an_unrelated_module_keeps_the_key(tmp_path, monkeypatch):
    """A key depends on the bytes of the declared modules: another file may change freely."""
    import importlib.util

    real = importlib.util.find_spec
    parts = ("x",)
    before = cache.content_key("unit", parts, ("symsph.core.geometry",))
    fake = tmp_path / "report.py"
    fake.write_text("# edited caption\n")

    def find_spec(name, *a, **k):
        spec = real(name, *a, **k)
        if name == "symsph.studies.report":
            spec.origin = str(fake)
        return spec

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    cache._fingerprints.clear()
    try:
        assert cache.content_key("unit", parts, ("symsph.core.geometry",)) == before
        assert cache.content_key("unit", parts, ("symsph.core.geometry", "symsph.studies.report")) != cache.content_key(
            "unit", parts, ("symsph.core.geometry",)
        )
    finally:
        cache._fingerprints.clear()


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


def test_results_are_sympy_objects_not_strings(fresh_cache):
    import sympy as sp

    o = symsph.orders("difference", "quartic_spline")
    assert isinstance(o.leading_term, sp.Basic) and isinstance(o.leading_term_large_K, sp.Basic)
    assert set(o.order_phi_by_residue) == set(range(o.residue_modulus))
    assert all(isinstance(k, int) for k in o.leading_term_by_residue)
    assert isinstance(o.to_dict()["leading_term"], str)  # strings only at the edge


def test_clear_deletes_only_what_symsph_wrote(fresh_cache):
    cache.cached("unit", ("mine",), lambda: 1)
    user = fresh_cache / "proj"
    user.mkdir()
    (user / "model.pkl").write_bytes(b"user data")
    (fresh_cache / "ab").mkdir(exist_ok=True)
    (fresh_cache / "ab" / "notes.pkl").write_bytes(b"user data too")
    (fresh_cache / "ab" / ("ab" + "0" * 30 + ".pkl")).write_bytes(b"key-shaped but not ours")
    assert cache.clear_cache() == 1
    assert (user / "model.pkl").read_bytes() == b"user data"
    assert (fresh_cache / "ab" / "notes.pkl").exists()
    assert (fresh_cache / "ab" / ("ab" + "0" * 30 + ".pkl")).exists()
    assert not [p for p in fresh_cache.glob("*/*.pkl") if p.read_bytes().startswith(b"symsph-cache")]


def test_a_folder_that_is_not_a_cache_is_refused(tmp_path):
    project = tmp_path / "project"
    project.mkdir()
    (project / "data.pkl").write_bytes(b"precious")
    cache.set_cache_dir(project)
    cache.clear_cache(memory=True, disk=False)
    try:
        with pytest.raises(SymsphError, match="not a symsph cache"):
            cache.clear_cache()
        with pytest.raises(SymsphError, match="not a symsph cache"):
            cache.cached("unit", ("x",), lambda: 1)
        assert (project / "data.pkl").read_bytes() == b"precious"
        assert sorted(p.name for p in project.iterdir()) == ["data.pkl"]
    finally:
        cache.set_cache_dir(None)
        cache._checked_dirs.clear()


def test_size_cap_prunes_least_recently_used(fresh_cache, monkeypatch):
    import os
    import time

    blob = b"x" * 200_000
    for i in range(6):
        cache.store("unit", (f"big{i}",), blob)
        path = next(
            p
            for p in fresh_cache.glob("*/*.pkl")
            if os.path.getmtime(p) >= 0 and cache.content_key("unit", (f"big{i}",))[:32] == p.stem
        )
        os.utime(path, (time.time() - 100 + i, time.time() - 100 + i))
    info = cache.info()
    assert info["entries"] == 6 and info["steps"]["unit"]["entries"] == 6
    removed = cache.prune(max_bytes=600_000)
    assert removed >= 3
    left = {p.stem for p in fresh_cache.glob("*/*.pkl")}
    newest = cache.content_key("unit", ("big5",))
    assert newest in left and cache.content_key("unit", ("big0",)) not in left
    assert cache.info()["bytes"] <= 0.8 * 600_000 + 1


def test_ledger_separates_computed_and_cached(fresh_cache):
    with cache.ledger() as log:
        cache.cached("unit", ("ledger",), lambda: 1, label="step:a")
    assert log.computed == ["step:a"] and log.cached == []
    cache.clear_cache(memory=True, disk=False)
    with cache.ledger() as log:
        cache.cached("unit", ("ledger",), lambda: 1, label="step:a")
    assert log.computed == [] and log.cached == ["step:a"]


def test_cache_command_info_prune_clear(fresh_cache, capsys):
    from symsph.studies.cli import symsph_main

    cache.cached("unit", ("cmd",), lambda: list(range(10)))
    assert symsph_main(["cache", "--info", "--cache-dir", str(fresh_cache)]) == 0
    out = capsys.readouterr().out
    assert "1 entries" in out and "unit" in out
    assert symsph_main(["cache", "--clear", "--cache-dir", str(fresh_cache)]) == 0
    assert "removed 1" in capsys.readouterr().out
    assert symsph_main(["cache", "--prune", "--cache-dir", str(fresh_cache)]) == 0
    cache.set_cache_dir(None)
