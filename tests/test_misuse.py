"""Safe under misuse: every public entry point and console script refuses bad input with one
line (no traceback, no file written), and work that would not fit is refused before it starts.
Resource limits are tested with small budgets, never by exhausting the machine."""

import math
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
import sympy as sp

import symsph
from symsph import simulate, stability
from symsph.core import validate
from symsph.core.errors import ResourceError, SymsphError
from symsph.core.symbols import q

D = symsph.dispersion("difference", "wendland_c2")

# (callable, what the one-line message must contain)
API_CASES = [
    (lambda: D.multiplier("abc", 0.1), "K must be"),
    (lambda: D.multiplier([[1.0, 2.0], [3.0]], 0.1), "rectangular"),
    (lambda: D.multiplier(np.ones(3), np.full(2, 0.1)), "broadcast"),
    (lambda: D.multiplier(10.0 + 1j, 0.1), "complex"),
    (lambda: D.multiplier(True, 0.1), "booleans"),
    (lambda: D.multiplier(np.ma.masked_array([10.0, 20.0], [0, 1]), 0.1), "masked"),
    (lambda: D.multiplier(10.0, 0.0), "phi"),
    (lambda: D.multiplier(10.0, 1.5), "phi"),
    (lambda: D.multiplier(10.0, 1e-19), "validated range"),
    (lambda: D.multiplier(1e200, 0.1), "validated range"),
    (lambda: D.multiplier(float("nan"), 0.1), "finite"),
    (lambda: D.multiplier(0.05, 0.1), "resolvable"),
    (lambda: D.multiplier(10.0, 0.1, precision="50"), "precision"),
    (lambda: D.multiplier(10.0, 0.1, precision=0), "precision"),
    (lambda: D.multiplier(10.0, 0.1, precision=-5), "precision"),
    (lambda: D.multiplier(10.0, 0.1, precision=2.5), "precision"),
    (lambda: D.error(10.0, 0.1, precision=True), "precision"),
    (lambda: D.continuum_error(0), "positive"),
    (lambda: D.continuum_error(-1), "positive"),
    (lambda: D.continuum_error(float("nan")), "finite"),
    (lambda: D.closed_form(20, -0.1), "phi"),
    (lambda: D.closed_form(0.1), "both"),
    (lambda: symsph.dispersion("laplace", "wendland_c2"), "valid schemes"),
    (lambda: symsph.dispersion("difference", "wendland_c9"), "valid kernels"),
    (lambda: symsph.orders("difference", 42), "valid kernels"),
    (lambda: stability.stability_margin("difference", "wendland_c2", 0.0), "phi"),
    (lambda: stability.dt_coefficient("difference", "wendland_c2", 0.25, "rk3"), "integrator"),
    (lambda: stability.dt_coefficient("difference", "wendland_c2_ho4", 0.5), "unstable"),
    (lambda: symsph.pysph_to_symsph("cubic_spline", float("nan"), 20.0), "finite"),
    (lambda: symsph.pysph_to_symsph("cubic_spline", 0.4, 20.0), "fewer than one neighbour"),
    (lambda: symsph.pysph_to_symsph("cubic_spline", 1.3, -1.0), "wavelength_over_h"),
    (lambda: symsph.Kernel("n", None), "give an expression"),
    (
        lambda: symsph.Kernel("g3", sp.Piecewise((sp.exp(-(q**2)), q < 3), (0, True)), normalise=True),
        "nonzero up to q = 3",
    ),
    (lambda: symsph.Kernel("neg", -((1 - q**2) ** 2), normalise=True), "< 0"),
    (lambda: symsph.Kernel("irr", [(0, 1 / sp.sqrt(2), 1), (1 / sp.sqrt(2), 1, 1)], normalise=True), "rational"),
    (
        lambda: symsph.Kernel("irr2", sp.Piecewise(((1 - q**2) ** 2, q < 1 / sp.sqrt(2)), (0, True)), normalise=True),
        "rational",
    ),
    (lambda: simulate.mode_multiplier("difference", "wendland_c2", 10.0, 1.0), "operator is zero"),
    (lambda: simulate.mode_multiplier("difference", "wendland_c2", 10.0, 0.1, A=1e200), "A must be"),
    (lambda: simulate.mode_multiplier("difference", "wendland_c2", 10.0, 0.1, safety=0), "safety"),
    (lambda: simulate.mode_multiplier("difference", "wendland_c2", 10.0, 0.1, method="rk3"), "integrator"),
    (lambda: simulate.growth_run("difference", "wendland_c2", 0.1, n_particles=2.5), "integer"),
    (lambda: simulate.burgers("difference", "wendland_c2", K=16, n_particles=64, volume="mass"), "volume"),
]


@pytest.mark.parametrize("call, words", API_CASES, ids=[w for _, w in API_CASES])
def test_api_refuses_bad_input_in_one_line(call, words):
    with pytest.raises(SymsphError) as exc:
        call()
    message = str(exc.value)
    assert words in message and "\n" not in message, message


def test_validated_range_holds_at_its_edges():
    """The edges of the validated range are accepted and give finite numbers."""
    K = np.array([2 * validate.PHI_MIN, validate.K_MAX, 2.0, validate.K_MAX])
    phi = np.array([validate.PHI_MIN, validate.PHI_MIN, 1.0, 1.0])
    for name in symsph.SCHEMES:
        d = symsph.dispersion(name, "wendland_c4")
        assert np.all(np.isfinite(d.multiplier(K, phi))) and np.all(np.isfinite(d.error(K, phi)))


def test_the_zero_operator_has_an_infinite_time_step():
    assert stability.dt_coefficient("difference", "wendland_c2", 1.0) == math.inf


def test_user_kernel_keeps_its_name():
    """A kernel with Wendland C2's expression but its own name is not the cached built-in."""
    mine = symsph.Kernel("my_wendland", symsph.kernel("wendland_c2").expression)
    assert mine == symsph.kernel("wendland_c2")  # same content
    d = symsph.dispersion("difference", mine)
    assert d.kernel.name == "my_wendland" and d.orders.kernel == "my_wendland"
    assert symsph.dispersion("difference", "wendland_c2").kernel.name == "wendland_c2"


def test_top_hat_kernel_gets_a_verdict_not_a_crash():
    top_hat = symsph.Kernel("top_hat", sp.Rational(1, 2))
    o = symsph.orders("difference", top_hat)
    assert o.order_phi is None and not o.converges and "vanishes" in o.verdict


# ---- resources -----------------------------------------------------------------------------
def test_simulation_refused_before_it_starts_when_memory_would_not_fit(monkeypatch):
    monkeypatch.setenv("SYMSPH_MEMORY_BUDGET", str(50e6))
    start = time.perf_counter()
    with pytest.raises(ResourceError) as exc:
        simulate.mode_multiplier("brookshaw", "wendland_c4", 10.0, 1e-3)
    assert time.perf_counter() - start < 1.0  # refused up front, nothing allocated
    assert "memory budget" in str(exc.value) and "larger phi" in str(exc.value)


def test_simulation_refused_when_it_would_take_too_long(monkeypatch):
    monkeypatch.setenv("SYMSPH_TIME_BUDGET", "0.01")
    with pytest.raises(ResourceError, match="time budget"):
        simulate.mode_multiplier("brookshaw", "wendland_c4", 10.0, 0.01)


def test_reference_sum_refused_when_it_would_take_too_long(monkeypatch):
    monkeypatch.setenv("SYMSPH_TIME_BUDGET", "0.001")
    with pytest.raises(ResourceError, match="time budget"):
        D.multiplier(np.full(100, 10.0), validate.PHI_MIN, precision=50)


def test_workers_are_capped_by_blocks_and_cores():
    assert validate.worker_count(1_000_000, 3) <= min(3, os.cpu_count() or 1)
    assert validate.worker_count(1_000_000, 1) == 1
    with pytest.raises(SymsphError):
        validate.worker_count(0, 3)


def test_simulation_warns_when_it_cannot_measure_accurately():
    with pytest.warns(simulate.diffusion.SimulationWarning, match="only accurate"):
        r = simulate.mode_multiplier("difference", "wendland_c2", 10.0, 0.1, safety=1e-12)
    assert r.accuracy > simulate.diffusion.REQUIRED_ACCURACY
    with pytest.warns(simulate.diffusion.SimulationWarning, match="exceeds 1"):
        simulate.mode_multiplier("difference", "wendland_c2", 10.0, 0.1, safety=1.5)


# ---- console scripts -------------------------------------------------------------------------
SCRIPT_CASES = [
    (["derive-orders", "--scheme", "laplace"], "valid schemes"),
    (["derive-orders", "--kernel", "m4"], "valid kernels"),
    (["derive-orders", "--jobs", "0"], "jobs"),
    (["derive-orders", "--jobs", "many"], "jobs"),
    (["derive-orders", "--cache-dir", "{project}"], "not a symsph cache"),
    (
        ["symsph-simulate", "--scheme", "difference", "--kernel", "wendland_c2", "--K", "10", "--phi", "1"],
        "operator is zero",
    ),
    (
        ["symsph-simulate", "--scheme", "brookshaw", "--kernel", "wendland_c4", "--K", "10", "--phi", "1e-4"],
        "memory budget",
    ),
    (["symsph-simulate", "--scheme", "difference", "--kernel", "wendland_c2", "--K", "nan", "--phi", "0.1"], "finite"),
    (
        [
            "symsph-simulate",
            "--scheme",
            "difference",
            "--kernel",
            "wendland_c2",
            "--K",
            "10",
            "--phi",
            "0.1",
            "--A",
            "1e200",
        ],
        "A must be",
    ),
    (["symsph", "run", "{binary}"], "binary"),
    (["symsph", "run", "{latin1}"], "UTF-8"),
    (["symsph", "run", "{missing}"], "no such file"),
    (["symsph", "run", "{scene}", "--out", "{readonly}/out"], "not writable"),
    (["symsph", "run", "{bigmap}"], "limit"),
    (["symsph", "clear-cache", "--cache-dir", "{project}"], "not a symsph cache"),
    (["symsph", "cache", "--clear", "--cache-dir", "{project}"], "not a symsph cache"),
    (["symsph-report", "--out", "{file}"], "is a file"),
]


@pytest.fixture
def script_env(tmp_path):
    project = tmp_path / "project"
    project.mkdir()
    (project / "model.pkl").write_bytes(b"user data")
    (tmp_path / "binary.toml").write_bytes(b"\x00\x01\x02 not text")
    (tmp_path / "latin1.toml").write_bytes("[scene]\ntitle = 'caf\xe9'\n".encode("latin-1"))
    (tmp_path / "scene.toml").write_text(
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'orders'\nfile = 'o.json'\n"
    )
    (tmp_path / "bigmap.toml").write_text(
        "[select]\nschemes = ['difference']\nkernels = ['wendland_c2']\n[[output]]\nkind = 'error_map'\n"
        "file = 'm.json'\nK = {min = 2.0, max = 1000.0, points = 100000}\n"
        "phi = {min = 0.01, max = 1.0, points = 100000}\n"
    )
    readonly = tmp_path / "readonly"
    readonly.mkdir()
    readonly.chmod(0o500)
    (tmp_path / "file").write_text("x")
    names = {
        "project": project,
        "binary": tmp_path / "binary.toml",
        "latin1": tmp_path / "latin1.toml",
        "missing": tmp_path / "nope.toml",
        "scene": tmp_path / "scene.toml",
        "readonly": readonly,
        "bigmap": tmp_path / "bigmap.toml",
        "file": tmp_path / "file",
    }
    yield tmp_path, {k: str(v) for k, v in names.items()}
    readonly.chmod(0o700)


@pytest.mark.parametrize("argv, words", SCRIPT_CASES, ids=[" ".join(a[:2]) + ":" + w for a, w in SCRIPT_CASES])
def test_console_scripts_refuse_bad_input_in_one_line(script_env, argv, words):
    if os.geteuid() == 0 and "{readonly}" in " ".join(argv):
        pytest.skip("root writes into read-only folders")
    tmp, names = script_env
    exe = shutil.which(argv[0])
    assert exe, f"console script {argv[0]} is not installed"
    args = [a.format(**names) for a in argv[1:]]
    before = sorted(p.name for p in tmp.rglob("*"))
    env = dict(os.environ, SYMSPH_MEMORY_BUDGET=str(2e9), SYMSPH_CACHE_DIR=str(tmp / "cache"))
    proc = subprocess.run([exe, *args], capture_output=True, text=True, cwd=tmp, env=env, timeout=300)
    err = proc.stderr.strip()
    assert proc.returncode == 2, (proc.returncode, err)
    assert "Traceback" not in err and len(err.splitlines()) == 1 and words in err, err
    assert proc.stdout == ""
    after = sorted(p.name for p in tmp.rglob("*") if p.name != "cache" and "cache" not in p.parts)
    assert [n for n in after if n not in before] == [], "files written by a refused command"
    assert (tmp / "project" / "model.pkl").read_bytes() == b"user data"


@pytest.mark.slow
def test_ctrl_c_stops_parallel_work_at_once(tmp_path):
    """SIGINT to a run with two workers and a queue of long blocks exits within seconds."""
    exe = shutil.which("derive-orders")
    env = dict(os.environ, SYMSPH_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.Popen(
        [
            exe,
            "--jobs",
            "2",
            "--no-cache",
            "--quiet",
            "--kernel",
            "cubic_spline",
            "--kernel",
            "quintic_spline",
            "--kernel",
            "cubic_spline_ho4",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
    )
    time.sleep(4.0)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole group
    start = time.perf_counter()
    out, err = proc.communicate(timeout=30)
    assert time.perf_counter() - start < 5.0, "the workers finished the queue instead of stopping"
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
