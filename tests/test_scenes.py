"""Scenes: validation, laziness, parallel runs, the cache under concurrency (issue: scenes)."""

import multiprocessing
import textwrap
from pathlib import Path

import pytest

import symsph
from symsph.core import cache
from symsph.studies import scenes
from symsph.studies.cli import symsph_main
from symsph.studies.scenes import SceneError, load_scene, run_scene

from helpers import PARALLEL_SCENE

DERIVATIONS = Path(__file__).resolve().parent.parent / "derivations"


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


ONE_ORDER = """
    [select]
    schemes = ["brookshaw"]
    kernels = ["wendland_c2"]
    [[output]]
    kind = "orders"
    file = "o.json"
"""

CURVE = """
    [select]
    schemes = ["difference"]
    kernels = ["wendland_c4"]
    [[output]]
    kind = "adr_curve"
    K = 100.0
    phi = {min = 0.01, max = 0.5, points = 20}
    file = "c.json"
"""


def kinds(steps):
    return {s.split(":")[0] for s in steps}


def test_one_order_derives_nothing_else(tmp_path, no_disk_cache):
    result = run_scene(write(tmp_path, ONE_ORDER), tmp_path / "out")
    assert result.steps == ["lattice:brookshaw/wendland_c2", "expansion:brookshaw/wendland_c2"]
    assert [p.name for p in result.files] == ["o.json"]


def test_steps_say_what_ran_and_what_came_from_the_cache(tmp_path, fresh_cache, monkeypatch):
    """With a cold cache the expansion runs; with a warm one it does not, and the steps say so."""
    import symsph.derivation.asymptotics as asym

    calls = []
    real = asym.analyse
    monkeypatch.setattr(asym, "analyse", lambda *a, **k: calls.append(1) or real(*a, **k))
    path = write(tmp_path, ONE_ORDER)
    cold = run_scene(path, tmp_path / "a")
    assert calls == [1] and "expansion:brookshaw/wendland_c2" in cold.steps and not cold.cached
    cache._memory.clear()
    warm = run_scene(path, tmp_path / "b")
    assert calls == [1]  # the expansion did not run again
    assert not any(s.startswith("expansion") for s in warm.steps)
    assert warm.cached == ["block:brookshaw/wendland_c2"]
    # a new block whose orders are cached: the expansion is listed as cached, not as run
    two = write(tmp_path, ONE_ORDER + "    stability = false\n", "two.toml")
    cache._memory.clear()
    third = run_scene(two, tmp_path / "c")
    assert calls == [1]
    assert "expansion:brookshaw/wendland_c2" in third.cached
    assert not any(s.startswith("expansion") for s in third.steps)


def test_rerun_reuses_the_cached_block(tmp_path, fresh_cache, monkeypatch):
    path = write(tmp_path, CURVE)
    first = run_scene(path, tmp_path / "a")
    assert "evaluator:difference/wendland_c4" in first.steps
    monkeypatch.setattr(scenes, "_run_block", lambda *a, **k: pytest.fail("recomputed a cached block"))
    cache._memory.clear()  # from disk, not from this process's memory
    second = run_scene(path, tmp_path / "b")
    assert second.steps == [] and second.cached == ["block:difference/wendland_c4"]
    assert (tmp_path / "a" / "c.json").read_bytes() == (tmp_path / "b" / "c.json").read_bytes()


def test_numeric_curves_never_run_the_expansion(tmp_path, monkeypatch, no_disk_cache):
    import symsph.derivation.asymptotics as asym

    def forbidden(*a, **k):
        raise AssertionError("the asymptotic expansion ran")

    monkeypatch.setattr(asym, "analyse", forbidden)
    result = run_scene(write(tmp_path, CURVE), tmp_path / "out")
    assert kinds(result.steps) == {"lattice", "evaluator"}
    assert (tmp_path / "out" / "c.json").stat().st_size > 100


def test_simulations_run_only_when_asked(tmp_path, no_disk_cache):
    stab = run_scene(
        out=tmp_path / "a",
        scene=write(
            tmp_path,
            """
        [select]
        schemes = ["nested"]
        kernels = ["wendland_c2"]
        [[output]]
        kind = "stability"
        phi = [0.5, 0.25]
        file = "s.json"
    """,
        ),
    )
    assert "simulation" not in kinds(stab.steps) and "stability" in kinds(stab.steps)
    sim = run_scene(
        out=tmp_path / "b",
        scene=write(
            tmp_path,
            """
        [select]
        schemes = ["nested"]
        kernels = ["wendland_c2"]
        [[output]]
        kind = "simulation"
        K = 5.0
        phi = 0.25
        file = "m.json"
    """,
            "m.toml",
        ),
    )
    assert "simulation" in kinds(sim.steps) and "expansion" not in kinds(sim.steps)


BAD = [
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'orders'\nfile = 'o.json'\n"
        "colour = 'red'\n",
        "output[0].colour",
        "unknown key",
    ),
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c9']\n[[output]]\nkind = 'orders'\nfile = 'o.json'\n",
        "select.kernels",
        "unknown kernel",
    ),
    (
        "[select]\nschemes = ['laplace']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'orders'\nfile = 'o.json'\n",
        "select.schemes",
        "unknown scheme",
    ),
    (
        "[select]\nschemes = 'difference'\nkernels = ['wendland_c2']\n[[output]]\nkind = 'orders'\nfile = 'o.json'\n",
        "select.schemes",
        "array",
    ),
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'simulation'\n"
        "file = 'm.json'\nK = 0.1\nphi = 0.25\n",
        "output[0].K",
        "resolvable limit",
    ),
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'simulation'\n"
        "file = 'm.json'\nK = 10.0\nphi = 1.5\n",
        "output[0]",
        "must lie in (0, 1]",
    ),
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'error_map'\n"
        "file = 'e.pdf'\nK = {min = 10, max = 10, points = 5}\nphi = {min = 0.1, max = 0.5, points = 4}\n",
        "output[0].K",
        "empty range",
    ),
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'adr_curve'\n"
        "file = 'c.json'\nK = '500'\nphi = {min = 0.1, max = 0.5, points = 4}\n",
        "output[0].K",
        "must be",
    ),
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'stability'\n"
        "file = 'x.json'\nphi = [0.5, 0.0]\n",
        "output[0].phi",
        "must lie in (0, 1]",
    ),
    (
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'orders'\n"
        "file = '../o.json'\n",
        "output[0].file",
        "plain file name",
    ),
    ("[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n", "output", "at least one"),
    ("[selec]\n", "selec", "unknown key"),
    ("[select\nschemes = 1", None, "not valid TOML"),
]


def refused_before_any_work(tmp_path, monkeypatch, capsys, text, key, reason, block="_run_block"):
    """``text`` as a scene is refused by load_scene and by ``symsph run`` in one line naming
    ``key`` and ``reason``, with ``block`` (the computation) never called and no output."""
    path = tmp_path / "bad.toml"
    path.write_text(text)
    monkeypatch.setattr(scenes, block, lambda *a, **k: pytest.fail("computed for an invalid scene"))
    with pytest.raises(SceneError) as exc:
        load_scene(path)
    msg = str(exc.value)
    assert str(path) in msg and reason in msg and (key is None or key in msg)
    assert symsph_main(["run", str(path), "--quiet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and reason in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("text, key, reason", BAD)
def test_invalid_scenes_are_refused_before_any_work(tmp_path, monkeypatch, capsys, text, key, reason):
    refused_before_any_work(tmp_path, monkeypatch, capsys, text, key, reason)


def test_missing_scene_file(tmp_path, capsys):
    assert symsph_main(["run", str(tmp_path / "nope.toml"), "--quiet"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_parallel_run_is_identical_to_serial(tmp_path, no_disk_cache):
    text = PARALLEL_SCENE
    path = write(tmp_path, text)
    serial = run_scene(path, tmp_path / "serial", jobs=1)
    parallel = run_scene(path, tmp_path / "parallel", jobs=2)
    # forked workers may find in memory what the serial run computed: the same steps, either way
    assert set(serial.steps) | set(serial.cached) == set(parallel.steps) | set(parallel.cached)
    for name in ("cheap.json", "map.json"):
        assert (tmp_path / "serial" / name).read_bytes() == (tmp_path / "parallel" / name).read_bytes()


def _writer(directory, barrier):
    cache.set_cache_dir(directory)
    cache.set_enabled(True)
    barrier.wait()
    return cache.cached("concurrency-test", ("same key",), lambda: list(range(200_000)))


def test_concurrent_writes_leave_one_valid_entry(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    barrier = ctx.Manager().Barrier(2)
    with ctx.Pool(2) as pool:
        results = pool.starmap(_writer, [(str(tmp_path), barrier)] * 2)
    assert results[0] == results[1] == list(range(200_000))
    entries = list(tmp_path.glob("*/*.pkl"))
    assert len(entries) == 1 and not list(tmp_path.glob("*/.tmp-*"))
    cache.set_cache_dir(tmp_path)
    try:
        cache._memory.clear()
        ok, value = cache._read(entries[0].stem)
        assert ok and value == list(range(200_000))
    finally:
        cache.set_cache_dir(None)


def test_clear_cache_command(tmp_path, capsys):
    folder = tmp_path / "cache"
    cache.set_cache_dir(folder)
    try:
        cache.cached("unit", ("clear-cache",), lambda: 1)
        (folder / "ab").mkdir(exist_ok=True)
        (folder / "ab" / "abcd.pkl").write_bytes(b"x")  # not written by symsph: kept
        assert symsph_main(["clear-cache", "--cache-dir", str(folder)]) == 0
        assert [p.name for p in folder.glob("*/*.pkl")] == ["abcd.pkl"]
        project = tmp_path / "project"
        project.mkdir()
        (project / "model.pkl").write_bytes(b"user")
        assert symsph_main(["clear-cache", "--cache-dir", str(project)]) == 2
        assert "not a symsph cache" in capsys.readouterr().err
        assert (project / "model.pkl").exists()
    finally:
        cache.set_cache_dir(None)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.name for p in DERIVATIONS.glob("*.toml")))
def test_example_scenes_run(tmp_path, name):
    result = run_scene(DERIVATIONS / name, tmp_path, jobs=2)
    assert result.files and all(p.stat().st_size > 50 for p in result.files)


def test_stability_map_carries_the_damping(tmp_path, no_disk_cache):
    """A stability map holds log10 |M| next to the sign: a stable operator's map still shows where
    short waves are barely damped (nested: M = 0 at the Nyquist wave)."""
    import json

    import numpy as np

    result = run_scene(
        out=tmp_path / "out",
        scene=write(
            tmp_path,
            """
        [select]
        schemes = ["nested", "difference"]
        kernels = ["wendland_c4_ho4"]
        [[output]]
        kind = "stability_map"
        K = {min = 0.02, max = 100.0, points = 12}
        phi = {min = 0.01, max = 1.0, points = 9}
        file = "map.json"
    """,
        ),
    )
    data = json.loads(next(p for p in result.files if p.suffix == ".json").read_text())["results"]
    for label, r in data.items():
        scheme, kern = label.split("/")
        d = symsph.dispersion(scheme, kern)
        for i, ph in enumerate(r["phi"]):
            for j, Kv in enumerate(r["K"]):
                value = r["log10_abs_M"][i][j]
                if Kv < 2 * ph:
                    assert value is None and r["sign"][i][j] == 0
                    continue
                M = float(d.multiplier(Kv, ph))
                assert value == pytest.approx(np.log10(max(abs(M), 1e-300)), abs=1e-3)  # stored to 3 decimals
                assert r["sign"][i][j] == (-1 if M < -1e-13 else 1)
    # nested's shortest resolvable waves are barely damped; difference with this kernel grows somewhere
    assert min(v for row in data["nested/wendland_c4_ho4"]["log10_abs_M"] for v in row if v is not None) < -6
    assert any(v == -1 for row in data["difference/wendland_c4_ho4"]["sign"] for v in row)
