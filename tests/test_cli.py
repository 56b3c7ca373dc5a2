import json
import shutil
import subprocess

import pytest

from symsph.studies.cli import derive_orders_main

REQUIRED = {
    "scheme",
    "kernel",
    "order_phi",
    "order_phi_generic",
    "order_K",
    "unconditional",
    "leading_term",
    "stable",
    "failing_phi_intervals",
    "dt_coefficient",
    "dt_coefficient_phi",
}


def test_json_subset(capsys):
    assert (
        derive_orders_main(
            [
                "--scheme",
                "difference",
                "--kernel",
                "wendland_c2",
                "--kernel",
                "cubic_spline",
                "--json",
                "--quiet",
                "--jobs",
                "1",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    records = json.loads(out)
    assert [(r["scheme"], r["kernel"]) for r in records] == [
        ("difference", "wendland_c2"),
        ("difference", "cubic_spline"),
    ]
    for r in records:
        assert REQUIRED <= set(r)
        assert isinstance(r["unconditional"], bool) and isinstance(r["leading_term"], str)
        assert r["stable"] is True and r["failing_phi_intervals"] == []
        assert set(r["dt_coefficient"]) == {"euler", "rk2", "rk4"}


def test_json_unstable_pair_and_no_stability_flag(capsys):
    assert (
        derive_orders_main(["--scheme", "difference", "--kernel", "quartic_spline", "--json", "--quiet", "--jobs", "1"])
        == 0
    )
    (rec,) = json.loads(capsys.readouterr().out)
    assert rec["stable"] is False and rec["failing_phi_intervals"][0][0] == 0.0
    assert rec["continuum_stable"] is False
    assert (
        derive_orders_main(
            ["--scheme", "difference", "--kernel", "wendland_c2", "--json", "--quiet", "--jobs", "1", "--no-stability"]
        )
        == 0
    )
    (rec,) = json.loads(capsys.readouterr().out)
    assert "stable" not in rec


def test_table_default_format(capsys):
    assert derive_orders_main(["--scheme", "brookshaw", "--kernel", "wendland_c4", "--quiet", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "order_phi" in out.splitlines()[0] and "brookshaw" in out


@pytest.mark.parametrize(
    "args,word", [(["--scheme", "laplace"], "scheme"), (["--kernel", "m4"], "kernel"), (["--jobs", "0"], "jobs")]
)
def test_bad_names_one_line_and_nonzero(args, word, capsys):
    code = derive_orders_main(args + ["--quiet"]) if "--jobs" not in args else None
    if code is None:
        with pytest.raises(SystemExit) as exc:
            derive_orders_main(args)
        code = exc.value.code
    err = capsys.readouterr().err.strip()
    assert code == 2 and word in err and len(err.splitlines()) == 1


def test_console_script_runs():
    """The installed entry point (not ``python -m``) prints a table, and exits 2 with one
    line on a bad name and no traceback."""
    exe = shutil.which("derive-orders")
    assert exe, "console script derive-orders is not installed (pip install .)"
    proc = subprocess.run([exe, "--scheme", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "Traceback" not in proc.stderr and "valid schemes" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    proc = subprocess.run(
        [exe, "--scheme", "difference", "--kernel", "wendland_c2", "--no-stability", "--quiet", "--jobs", "1"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0 and "difference" in proc.stdout and proc.stderr == ""
