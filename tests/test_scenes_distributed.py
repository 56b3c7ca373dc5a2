"""Scenes on a Dask distributed cluster: the same files as a serial run, the cache shared
through the folder the workers reach, and one-line refusals."""

import sys

import pytest

from symsph.core import cache
from symsph.studies.cli import symsph_main
from symsph.studies.scenes import run_scene

from helpers import PARALLEL_SCENE

SCENE = PARALLEL_SCENE


@pytest.mark.slow
def test_local_cluster_run_is_identical_to_serial_and_shares_the_cache(tmp_path, fresh_cache):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    cache.set_enabled(False)
    serial = run_scene(path, tmp_path / "serial", jobs=1)
    cache.set_enabled(None)
    seen = []
    distributed = run_scene(path, tmp_path / "dask", jobs=2, scheduler="local", progress=seen.append)
    for name in ("cheap.json", "map.json"):
        assert (tmp_path / "serial" / name).read_bytes() == (tmp_path / "dask" / name).read_bytes()
    # a progress line per block, in the [i/n] form of the local runs
    assert len(seen) == 4 and seen[-1].startswith("[4/4]")
    assert set(serial.steps) == set(distributed.steps) | set(distributed.cached)
    # the workers wrote the content-keyed cache in the folder they were given: a serial rerun
    # here finds every block there and computes nothing
    assert any(fresh_cache.glob("*/*.pkl"))
    again = run_scene(path, tmp_path / "again", jobs=1)
    assert again.steps == [] and again.cached
    for name in ("cheap.json", "map.json"):
        assert (tmp_path / "again" / name).read_bytes() == (tmp_path / "serial" / name).read_bytes()


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys, no_disk_cache):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    status = symsph_main(
        ["run", str(path), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9", "--quiet"]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "cannot reach the Dask scheduler" in err[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_without_dask_the_scheduler_option_says_what_to_install(tmp_path, capsys, monkeypatch, no_disk_cache):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    status = symsph_main(["run", str(path), "--out", str(tmp_path / "out"), "--scheduler", "local", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "pip install 'symsph[distributed]'" in err[0]
