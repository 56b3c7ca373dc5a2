"""Sound-wave scenes: the kinds sound_curve, sound_orders, sound_stability, sound_cheapest and
sound_spurious, their validation, laziness and cache."""

import json

import numpy as np
import pytest

from symsph.analysis.sound_dissipation import cheapest_dissipation

import symsph

from symsph import sound
from symsph.analysis.sound import CATALOGUE
from symsph.studies.scenes import run_scene
from test_scenes import refused_before_any_work, write


SCENE = """
    [select]
    formulations = ["continuity/difference/brookshaw", "summation/symmetric"]
    kernels = ["wendland_c4"]
    [[output]]
    kind = "sound_curve"
    K = {min = 2.0, max = 500.0, points = 12}
    phi = 0.1
    file = "curve.json"
    [[output]]
    kind = "sound_stability"
    phi = [0.5, 0.1]
    file = "stability.json"
    [[output]]
    kind = "sound_cheapest"
    K = 100.0
    target = 1e-3
    nu = 0.01
    models = ["viscosity:brookshaw", "delta-sph", "viscosity:direct"]
    N_max = 40
    file = "cheapest.json"
    [[output]]
    kind = "sound_spurious"
    K = {min = 5.0, max = 500.0, points = 5}
    phi = [0.1]
    file = "spurious.json"
"""


def test_sound_scene_outputs_match_the_api(tmp_path, no_disk_cache):
    result = run_scene(write(tmp_path, SCENE), tmp_path / "out")
    assert [p.name for p in result.files] == ["curve.json", "stability.json", "cheapest.json", "spurious.json"]
    # no Laplacian work: the sound blocks only
    assert not any(s.startswith(("lattice:", "expansion:")) for s in result.steps)
    curve = json.loads((tmp_path / "out" / "curve.json").read_text())["results"]
    r = curve["continuity/difference/brookshaw/wendland_c4"]
    w = sound.wave(kernel="wendland_c4", **CATALOGUE["continuity/difference/brookshaw"])
    K = np.array(r["K"])
    assert np.array_equal(r["phase_error"], w.phase_speed_error(K, np.full_like(K, 0.1)))
    assert np.array_equal(r["damping_error"], w.damping_error(K, np.full_like(K, 0.1)))
    assert curve["summation/symmetric/wendland_c4"]["damping_error"] is None  # inviscid: undefined
    st = json.loads((tmp_path / "out" / "stability.json").read_text())["results"]
    rows = st["continuity/difference/brookshaw/wendland_c4"]["spacings"]
    assert [row["verdict"] for row in rows] == ["stable", "stable"]
    assert rows[1]["dt_rk4"] == pytest.approx(w.dt_max(0.1, "rk4"), rel=1e-14)
    cheap = json.loads((tmp_path / "out" / "cheapest.json").read_text())["results"]
    assert [(c["model"], c["N"]) for c in cheap][:2] == [("delta-sph", 4), ("viscosity:brookshaw", 4)]
    # direct is reached beyond the first search range (N_max = 40): the answer is not the cap
    api = cheapest_dissipation(100.0, 1e-3, 0.01, ["wendland_c4"], models=["viscosity:direct"], N_max=400)[0]
    assert cheap[-1]["model"] == "viscosity:direct" and cheap[-1]["N"] == api.N > 40
    spur = json.loads((tmp_path / "out" / "spurious.json").read_text())["results"]["wendland_c4"]
    assert [s["model"] for s in spur] == ["monaghan", "delta-sph"]
    assert all(d > 0 for s in spur for d in s["decrement"][0])


def test_sound_orders_records_are_derive_orders_records(tmp_path, no_disk_cache):
    from symsph.studies.cli import sound_orders_table
    from symsph.studies.records import sound_record

    path = write(
        tmp_path,
        """
        [select]
        formulations = ["continuity/difference"]
        kernels = ["wendland_c4"]
        [[output]]
        kind = "sound_orders"
        file = "orders.json"
    """,
    )
    run_scene(path, tmp_path / "out")
    records = json.loads((tmp_path / "out" / "orders.json").read_text())
    assert records == [sound_record(r) for r in sound_orders_table(["continuity/difference"], ["wendland_c4"])]
    assert records[0]["stability"]["lattice"] == "stable"


def test_rerun_of_a_sound_scene_comes_from_the_cache(tmp_path, fresh_cache):
    path = write(tmp_path, SCENE)
    run_scene(path, tmp_path / "a")
    again = run_scene(path, tmp_path / "b")
    assert again.steps == [] and len(again.cached) == 3  # two formulation blocks, one per-kernel block
    for name in ("curve.json", "cheapest.json"):
        assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()


def test_a_model_that_cannot_be_analysed_is_recorded_not_fatal(tmp_path, no_disk_cache, monkeypatch):
    """A refusal (here forced for Monaghan's viscosity) becomes a row with its reason; the
    other models are still answered.  Without the refusal the Gaussian's artificial
    viscosity is analysed too (its moments are 60-digit quadratures)."""
    from symsph.analysis import sound_dissipation

    calibrated = sound_dissipation.calibrated_wave

    def refuse_monaghan(model, kern, nu):
        if model == "monaghan":
            raise symsph.SchemeError("Monaghan refused for the test")
        return calibrated(model, kern, nu)

    monkeypatch.setattr(sound_dissipation, "calibrated_wave", refuse_monaghan)
    run_scene(
        write(
            tmp_path,
            """
        [select]
        kernels = ["gaussian"]
        [[output]]
        kind = "sound_cheapest"
        K = 50.0
        target = 1e-2
        nu = 0.01
        models = ["monaghan", "viscosity:brookshaw"]
        file = "c.json"
    """,
        ),
        tmp_path / "out",
    )
    rows = json.loads((tmp_path / "out" / "c.json").read_text())["results"]
    assert rows[0]["model"] == "viscosity:brookshaw" and rows[0]["N"] is not None
    assert rows[1]["model"] == "monaghan" and rows[1]["refused"] == "Monaghan refused for the test"
    monkeypatch.setattr(sound_dissipation, "calibrated_wave", calibrated)
    rows = sound_dissipation.cheapest_dissipation(50.0, 1e-2, 0.01, ["gaussian"], models=["monaghan"])
    assert rows[0].refused is None and rows[0].N is not None and abs(rows[0].B) <= 1e-2


BAD = [
    (
        "[select]\nkernels = ['wendland_c4']\n[[output]]\nkind = 'sound_orders'\nfile = 'o.json'\n",
        "select.formulations",
        "non-empty array",
    ),
    (
        "[select]\nformulations = ['eulerian']\nkernels = ['wendland_c4']\n[[output]]\nkind = 'sound_orders'\n"
        "file = 'o.json'\n",
        "select.formulations",
        "unknown formulation",
    ),
    (
        "[select]\nformulations = ['summation/symmetric']\nkernels = ['wendland_c4']\n[[output]]\n"
        "kind = 'orders'\nfile = 'o.json'\n",
        "select.schemes",
        "non-empty array",
    ),
    (
        "[select]\nformulations = ['summation/symmetric']\nkernels = ['wendland_c4']\n[[output]]\n"
        "kind = 'sound_curve'\nfile = 'c.json'\nK = {min = 2, max = 10, points = 4}\n"
        "phi = {min = 0.1, max = 0.5, points = 4}\n",
        "output[0]",
        "one of K and phi as a range",
    ),
    (
        "[select]\nformulations = ['summation/symmetric']\nkernels = ['wendland_c4']\n[[output]]\n"
        "kind = 'sound_curve'\nfile = 'c.json'\nK = 0.1\nphi = {min = 0.1, max = 0.5, points = 4}\n",
        "output[0].K",
        "resolvable limit",
    ),
    (
        "[select]\nkernels = ['wendland_c4']\n[[output]]\nkind = 'sound_cheapest'\nfile = 'c.json'\nK = 10.0\n"
        "target = 1e-3\nnu = 0.01\nmodels = ['xsph']\n",
        "output[0].models",
        "unknown dissipation model",
    ),
    (
        "[select]\nkernels = ['wendland_c4']\n[[output]]\nkind = 'sound_cheapest'\nfile = 'c.json'\nK = 10.0\n"
        "target = 1e-3\nnu = -0.01\n",
        "output[0].nu",
        "must lie in",
    ),
    (
        "[select]\nkernels = ['wendland_c4']\n[[output]]\nkind = 'sound_spurious'\nfile = 's.json'\n"
        "K = {min = 2, max = 10, points = 4}\nphi = [0.1]\nalpha = 0\n",
        "output[0].alpha",
        "must lie in",
    ),
    (
        "[select]\nformulations = ['summation/symmetric']\nkernels = ['wendland_c4']\n[[output]]\n"
        "kind = 'sound_stability'\nfile = 's.json'\nphi = [0.5, 0.0]\n",
        "output[0].phi",
        "must lie in (0, 1]",
    ),
    (
        "[select]\nformulations = ['continuity/difference/brookshaw']\nkernels = ['wendland_c4']\n[[output]]\n"
        "kind = 'sound_finite_amplitude'\nfile = 'f.json'\nK = [8.0]\nphi = 0.3\n",
        "output[0].K",
        "integer",
    ),
    (
        "[select]\nformulations = ['continuity/difference/brookshaw']\nkernels = ['wendland_c4']\n[[output]]\n"
        "kind = 'sound_finite_amplitude'\nfile = 'f.json'\nK = [8.0]\nphi = 0.125\namplitude = 0.5\n",
        "output[0].amplitude",
        "must lie in",
    ),
]


@pytest.mark.parametrize("text, key, reason", BAD)
def test_invalid_sound_scenes_are_refused_before_any_work(tmp_path, monkeypatch, capsys, text, key, reason):
    refused_before_any_work(tmp_path, monkeypatch, capsys, text, key, reason, block="_run_sound_block")


def test_finite_amplitude_scene_refuses_what_it_cannot_model_and_runs_the_rest(tmp_path, no_disk_cache):
    run_scene(
        write(
            tmp_path,
            """
        [select]
        formulations = ["continuity/difference/brookshaw", "summation/symmetric"]
        kernels = ["wendland_c4"]
        [[output]]
        kind = "sound_finite_amplitude"
        K = [4.0]
        phi = 0.25
        periods = 0.5
        file = "f.json"
    """,
        ),
        tmp_path / "out",
    )
    res = json.loads((tmp_path / "out" / "f.json").read_text())["results"]
    assert "continuity density" in res["summation/symmetric/wendland_c4"]["refused"]
    run = res["continuity/difference/brookshaw/wendland_c4"][0]
    assert run["reference_error"] < 1e-8 and abs(run["ratio"] - 1) < 1e-3
