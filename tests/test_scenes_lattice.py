"""Scenes on 2D and 3D lattices (``[select] lattice = ...``): the kinds they run, what they
compute against the API called directly, the block cache, and one-line refusals."""

import json
import textwrap

import numpy as np
import pytest

import symsph
from symsph.studies.cli import symsph_main
from symsph.studies.scenes import SceneError, load_scene, run_scene

SQUARE = """
    [select]
    lattice = "square"
    schemes = ["difference", "nested"]
    kernels = ["wendland_c2"]
    [[output]]
    kind = "orders"
    file = "orders.json"
    [[output]]
    kind = "anisotropy"
    K = [2.0, 6.0]
    phi = 0.5
    samples = 72
    file = "aniso.json"
    [[output]]
    kind = "zone_map"
    phi = 0.4
    points = 41
    file = "zone.json"
    [[output]]
    kind = "stability"
    phi = [0.5, 0.3]
    file = "stab.json"
    [[output]]
    kind = "adr_curve"
    K = 8.0
    phi = {min = 0.1, max = 0.5, points = 5}
    direction = [1.0, 1.0]
    file = "curve.json"
    [[output]]
    kind = "zone_map"
    phi = 0.4
    points = 21
    file = "zone.png"
"""


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_a_square_scene_computes_what_the_api_does(tmp_path):
    result = run_scene(write(tmp_path, SQUARE), tmp_path / "out")
    out = tmp_path / "out"
    assert sorted(p.name for p in result.files) == sorted(
        ["orders.json", "aniso.json", "zone.json", "stab.json", "curve.json", "zone.png"]
    )
    d = symsph.dispersion("difference", "wendland_c2", lattice="square")
    orders = {r["scheme"]: r for r in json.loads((out / "orders.json").read_text())}
    assert orders["difference"]["lattice"] == "square" and orders["difference"]["order_phi"] == str(d.order_phi)
    aniso = json.loads((out / "aniso.json").read_text())["results"]["difference/wendland_c2"]
    angle = np.array(aniso["angle"])
    dirs = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    for curve in aniso["curves"]:
        expected = d.multiplier(np.full(len(dirs), curve["K"]), 0.5, dirs)
        assert np.array_equal(curve["M"], expected)  # the same call, the same floats
        lo, hi, _, _ = d.anisotropy(curve["K"], 0.5)
        assert (curve["M_min"], curve["M_max"]) == (lo, hi)
    zone = json.loads((out / "zone.json").read_text())["results"]["difference/wendland_c2"]
    k = np.array(zone["k_dx"])
    M = np.array([[np.nan if v is None else v for v in row] for row in zone["M"]])
    # a point inside the zone (square: |k_x|, |k_y| < pi) is the multiplier at K = 2 pi phi/|k dx|
    i, j = len(k) // 2 + 5, len(k) // 2 + 3
    kv = np.array([k[j], k[i]])
    assert M[i, j] == pytest.approx(d.multiplier(2 * np.pi * 0.4 / np.linalg.norm(kv), 0.4, kv), rel=1e-14)
    # blank exactly outside the zone (the square |k_x|, |k_y| < pi) and at the origin
    kx, ky = np.meshgrid(k, k)
    outside = (np.maximum(np.abs(kx), np.abs(ky)) >= np.pi * (1 - 1e-12)) | ((kx == 0) & (ky == 0))
    assert np.array_equal(np.isnan(M), outside)
    stab = json.loads((out / "stab.json").read_text())["results"]["nested/wendland_c2"]
    for phi, row in zip(stab["phi"], stab["rows"]):
        z = symsph.zone_stability("nested", "wendland_c2", "square", phi)
        assert row["verdict"] == z.verdict and row["dt_coefficient_rk4"] == z.dt_coefficient("rk4")
    curve = json.loads((out / "curve.json").read_text())["results"]["difference/wendland_c2"]
    assert curve["B"][0] == d.error(8.0, curve["phi"][0], (1.0, 1.0))


def test_lattice_blocks_are_cached_and_keyed_by_the_lattice(tmp_path):
    path = write(tmp_path, SQUARE)
    run_scene(path, tmp_path / "a")
    warm = run_scene(path, tmp_path / "b")
    assert warm.steps == [] and all("@square" in c for c in warm.cached)
    assert (tmp_path / "a" / "zone.json").read_bytes() == (tmp_path / "b" / "zone.json").read_bytes()
    hexagonal = run_scene(write(tmp_path, SQUARE.replace('"square"', '"hexagonal"'), "h.toml"), tmp_path / "c")
    # another lattice is another block (computed here, or cached under its own key)
    blocks = [label for label in hexagonal.steps + hexagonal.cached if label.startswith(("block:", "lattice:"))]
    assert blocks and all(label.endswith("@hexagonal") for label in blocks)
    a = json.loads((tmp_path / "a" / "orders.json").read_text())
    c = json.loads((tmp_path / "c" / "orders.json").read_text())
    assert [r["lattice"] for r in c] == ["hexagonal"] * 2
    # the orders do not depend on which lattice of a dimension
    assert [r["order_phi"] for r in a] == [r["order_phi"] for r in c]


@pytest.mark.parametrize(
    "edit,message",
    [
        ('lattice = "square"', 'lattice = "honeycomb"'),
        ('kind = "anisotropy"', 'kind = "cheapest"'),
        ('kernels = ["wendland_c2"]', 'kernels = ["wendland_c2_ho4"]'),
        ("direction = [1.0, 1.0]", "direction = [1.0, 1.0, 0.0]"),
        ("direction = [1.0, 1.0]", "direction = [0.0, 0.0]"),
        ("points = 41", "points = 4"),
        ("samples = 72", "samples = 3"),
    ],
)
def test_bad_lattice_scenes_are_refused_in_one_line(tmp_path, edit, message):
    text = SQUARE.replace(edit, message, 1)
    if message.startswith("kind"):
        text = text.replace("    K = [2.0, 6.0]\n", "    K = 2.0\n    target = 1e-3\n", 1).replace(
            "    phi = 0.5\n    samples = 72\n", "", 1
        )
    with pytest.raises(SceneError) as err:
        load_scene(write(tmp_path, text))
    assert "\n" not in str(err.value) and "s.toml" in str(err.value)


def test_the_line_refuses_the_multi_d_kinds(tmp_path):
    text = SQUARE.replace('    lattice = "square"\n', "")
    with pytest.raises(SceneError, match="needs a 2D or 3D lattice"):
        load_scene(write(tmp_path, text))


def test_the_cli_runs_a_lattice_scene_and_refuses_a_bad_one(tmp_path, capsys):
    assert symsph_main(["run", str(write(tmp_path, SQUARE)), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    bad = write(tmp_path, SQUARE.replace('"square"', '"cubicle"'), "bad.toml")
    assert symsph_main(["run", str(bad), "--out", str(tmp_path / "p")]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "select.lattice" in err[0]
