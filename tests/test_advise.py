"""``symsph advise``: each number it prints re-derived from the catalogue and the stability
analysis, the alternatives checked one by one, bad input refused in one line."""

import json
import math

import pytest

from symsph import codes
from symsph.analysis.advice import HDX_GRID, advise, neighbours
from symsph.analysis.dispersion import orders
from symsph.analysis.stability import dt_coefficient, stability_margin
from symsph.studies.cli import symsph_main


def _run(capsys, *argv):
    status = symsph_main(list(argv))
    out = capsys.readouterr()
    return status, out.out, out.err


def _cost(op, method="rk4"):
    C = dt_coefficient(op.scheme, op.kernel, op.phi, method) * op.radius_scale**2 / op.factor
    passes = len(op.scheme.operator.chain)  # a gradient applied twice: two passes
    return neighbours(op.radius_scale, op.hdx, passes) / (C * op.hdx**2), C


@pytest.mark.slow
def test_json_numbers_are_the_catalogues_and_alternatives_hold(capsys):
    status, out, err = _run(
        capsys,
        "advise",
        "--code",
        "pysph",
        "--kernel",
        "WendlandQuinticC2",
        "--hdx",
        "1.3",
        "--equation",
        "LaminarViscosity",
        "--wavelength",
        "20",
        "--target",
        "0.01",
        "--json",
    )
    assert status == 0
    rec = json.loads(out)
    assert {"B", "stable", "dt_coefficient", "alternatives"} <= set(rec)
    assert "[" in err and "/" in err  # the progress bar
    op = codes.pysph("wc.viscosity.LaminarViscosity", "WendlandQuinticC2", 1.3, nu=1.0)
    assert rec["B"] == pytest.approx(float(op.wavelength_multiplier(20.0)) - 1, abs=1e-15)
    # the two parts add up, and the continuum part is the phi -> 0 limit at this K
    assert rec["continuum_part"] + rec["lattice_part"] == pytest.approx(rec["B"], abs=1e-15)
    assert rec["continuum_part"] == pytest.approx(op.dispersion.continuum_error(op.K_phi(20.0)[0]), abs=1e-15)
    assert rec["stable"] is True and stability_margin(op.scheme, op.kernel, op.phi).M_min >= 0
    cost, C = _cost(op)
    # the code's h: C s^2 with s = 2 for a support-2 kernel
    assert rec["dt_coefficient"] == pytest.approx(C, rel=1e-12) and rec["cost"] == pytest.approx(cost, rel=1e-12)
    assert rec["alternatives"]
    for alt in rec["alternatives"]:
        other = codes.pysph(
            alt["equation"],
            alt["kernel"],
            alt["hdx"],
            **{r: 1.0 for r in codes.PYSPH_EQUATIONS[alt["equation"]].required},
        )
        B = float(other.wavelength_multiplier(20.0)) * 1.0 - 1
        assert abs(B) <= 0.01 and B == pytest.approx(alt["B"], abs=1e-15)
        assert stability_margin(other.scheme, other.kernel, other.phi).M_min >= 0
        alt_cost, alt_C = _cost(other)
        assert alt["cost"] == pytest.approx(alt_cost, rel=1e-12) and alt["dt_coefficient"] == pytest.approx(alt_C)
        assert alt["cost"] <= rec["cost"] and alt["cost_ratio"] == pytest.approx(alt["cost"] / rec["cost"])
    costs = [a["cost"] for a in rec["alternatives"]]
    assert costs == sorted(costs)
    # the best h/dx of an (equation, kernel) is the cheapest on the grid that is stable and
    # reaches the target
    best = rec["alternatives"][0]
    kw = {r: 1.0 for r in codes.PYSPH_EQUATIONS[best["equation"]].required}
    for x in HDX_GRID:
        if 1 / (codes.PYSPH_KERNELS[best["kernel"]].radius_scale * x) > 1:
            continue
        other = codes.pysph(best["equation"], best["kernel"], x, **kw)
        if (
            abs(float(other.wavelength_multiplier(20.0)) - 1) <= 0.01
            and stability_margin(other.scheme, other.kernel, other.phi).M_min >= 0
        ):
            assert _cost(other)[0] >= best["cost"] * (1 - 1e-12), x


def test_an_unstable_equation_gets_no_time_step(capsys):
    status, out, _ = _run(
        capsys,
        "advise",
        "--code",
        "pysph",
        "--kernel",
        "CubicSpline",
        "--hdx",
        "1.3",
        "--equation",
        "ClearyArtificialViscosity",
        "--wavelength",
        "20",
        "--param",
        "c0=10",
        "--no-alternatives",
        "--json",
        "--quiet",
    )
    rec = json.loads(out)
    assert status == 0 and rec["stable"] is False and rec["dt_coefficient"] is None and rec["cost"] is None
    assert rec["worst_M"] < 0 and rec["M"] < 0
    status, text, _ = _run(
        capsys,
        "advise",
        "--code",
        "pysph",
        "--kernel",
        "CubicSpline",
        "--hdx",
        "1.3",
        "--equation",
        "ClearyArtificialViscosity",
        "--wavelength",
        "20",
        "--param",
        "c0=10",
        "--no-alternatives",
        "--quiet",
    )
    assert "UNSTABLE" in text and "no time step is stable" in text


def test_orders_are_the_derived_ones_for_integer_and_generic_spacings():
    # SPHinXsys's diffusion is Brookshaw's form (no regulariser): it converges
    for hdx in (1.3, 1.5):  # 1/phi = 2.6 (generic) and 3 (integer)
        a = advise("sphinxsys", "DiffusionRelaxationInner", "KernelWendlandC2", hdx, 40.0, alternatives=False)
        op = codes.sphinxsys("diffusion_reaction.DiffusionRelaxationInner", "KernelWendlandC2", hdx, D=1.0)
        o = orders(op.scheme, op.kernel)
        assert a.converges and o.converges
        if hdx == 1.5:
            assert a.order_phi == o.order_phi_by_residue[3 % o.residue_modulus] and "integer" in a.order_phi_case
        else:
            assert a.order_phi == o.order_phi_generic and "generic" in a.order_phi_case
        assert a.order_K == o.order_K
    # a regularised form does not converge: its bias is the continuum limit's
    lam = advise("pysph", "LaminarViscosity", "CubicSpline", 1.3, 20.0, alternatives=False)
    op = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=1.0)
    assert not lam.converges and lam.limit_bias == pytest.approx(float(orders(op.scheme, op.kernel).continuum_bias))
    assert lam.limit_bias == pytest.approx(op.dispersion.continuum_error(1e8), abs=1e-12)


@pytest.mark.slow  # cold, the quintic spline's stability scan takes minutes
def test_the_support_three_time_step_is_nine_times_symsphs():
    a = advise("pysph", "LaminarViscosity", "QuinticSpline", 1.0, 20.0, alternatives=False)
    op = codes.pysph("wc.viscosity.LaminarViscosity", "QuinticSpline", 1.0, nu=1.0)
    assert a.dt_coefficient == pytest.approx(9 * dt_coefficient(op.scheme, op.kernel, op.phi), rel=1e-12)
    assert a.neighbours == 4 and math.isfinite(a.cost)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--code", "gadget"], "unknown code 'gadget'"),
        (["--kernel", "Spline"], "unknown PySPH kernel"),
        (["--equation", "Nope"], "unknown PySPH equation"),
        (["--equation", "MomentumEquationViscosity"], "ambiguous"),
        (["--hdx", "0"], "hdx must be > 0"),
        (["--hdx", "-1.3"], "hdx must be > 0"),
        (["--wavelength", "1.5"], "wavelength_over_dx must be >= 2"),
        (["--target", "0"], "target must be > 0"),
        (["--method", "leapfrog"], "leapfrog"),
        (["--param", "mu=1"], "takes no parameter 'mu'"),
        (["--equation", "MonaghanSignalViscosityFluids", "--param", "alpha=1"], "needs 'h'"),
    ],
)
def test_bad_input_is_refused_in_one_line(capsys, argv, message):
    base = {
        "--code": "pysph",
        "--kernel": "CubicSpline",
        "--hdx": "1.3",
        "--equation": "LaminarViscosity",
        "--wavelength": "20",
    }
    for i in range(0, len(argv), 2):
        if argv[i] in base:
            base[argv[i]] = argv[i + 1]
    extra = [a for i in range(0, len(argv), 2) if argv[i] not in base for a in argv[i : i + 2]]
    args = [a for kv in base.items() for a in kv] + extra + ["--no-alternatives", "--quiet"]
    status, out, err = _run(capsys, "advise", *args)
    assert status == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in err


def test_codes_check_prints_the_derived_findings(capsys):
    status, out, _ = _run(capsys, "codes", "--check", "--code", "pysph", "--kernel", "CubicSpline", "--json", "--quiet")
    rec = json.loads(out)
    assert status == 0
    anti = {f["equation"] for f in rec if f["kind"] == "anti-diffusive"}
    assert anti == {"wc.viscosity.ClearyArtificialViscosity", "surface_tension.ShadlooViscosity"}
    status, out, _ = _run(capsys, "codes", "--json")
    listed = json.loads(out)
    from symsph.analysis.codes import SOUND_FORMS

    assert status == 0 and len(listed) == sum(
        len(codes.code(c).equations) + len(SOUND_FORMS.get(c, {})) for c in codes.CODES
    )
    status, _, err = _run(capsys, "codes", "--check", "--code", "pysph", "--kernel", "Spline", "--quiet")
    assert status == 2 and "unknown PySPH kernel" in err


@pytest.mark.slow
def test_sound_advice_numbers_are_the_waves_and_alternatives_hold(capsys):
    status, out, err = _run(
        capsys,
        "advise",
        "--code",
        "dualsphysics",
        "--kernel",
        "Wendland",
        "--hdx",
        "1.3",
        "--sound",
        "Artificial+DDT",
        "--wavelength",
        "40",
        "--param",
        "alpha=0.01",
        "--json",
    )
    assert status == 0 and "[" in err
    rec = json.loads(out)
    assert {"phase_error", "damping_error", "stable", "dt_coefficient", "alternatives"} <= set(rec)
    s = codes.sound("dualsphysics", "Artificial+DDT", "Wendland", 1.3, alpha=0.01)
    K, ph = s.K_phi(40.0)
    assert rec["phase_error"] == s.phase_speed_error(40.0) and rec["damping_error"] == s.damping_error(40.0)
    assert complex(rec["omega_re"], rec["omega_im"]) == complex(s.omega(40.0))
    exact = complex(s.wave.exact(K))
    assert rec["continuum_phase_error"] == pytest.approx(
        complex(s.wave.continuum_omega(K)).real / exact.real - 1, abs=1e-15
    )
    assert rec["stable"] and s.wave.lattice_stability(ph).verdict == "stable" and s.wave.max_growth(ph)[0] <= 0
    # the code's h: dt c / h_code = (dt c / h) s, s = 2
    assert rec["dt_coefficient"] == pytest.approx(2 * s.wave.dt_max(ph), rel=1e-12)
    assert rec["cost"] == pytest.approx(rec["neighbours"] / (rec["dt_coefficient"] * 1.3), rel=1e-12)
    assert rec["target"] == abs(rec["phase_error"]) and rec["alternatives"]
    # the README's reading: -4.3 %, mostly the lattice's; h/dx = 1.5 halves it for less cost
    assert round(100 * rec["phase_error"], 1) == -4.3
    assert abs(rec["lattice_phase_error"]) > abs(rec["continuum_phase_error"])
    first = rec["alternatives"][0]
    assert first["hdx"] == 1.5 and abs(first["phase_error"]) <= 0.5 * abs(rec["phase_error"])
    assert first["cost_ratio"] < 1
    for alt in rec["alternatives"]:
        other = codes.sound("dualsphysics", "Artificial+DDT", alt["kernel"], alt["hdx"], alpha=0.01)
        assert alt["phase_error"] == pytest.approx(other.phase_speed_error(40.0), abs=1e-15)
        assert abs(alt["phase_error"]) <= rec["target"]
        assert other.wave.lattice_stability(other.phi).verdict == "stable"
        assert alt["dt_coefficient"] == pytest.approx(2 * other.wave.dt_max(other.phi), rel=1e-12)
        assert alt["cost"] == pytest.approx(alt["neighbours"] / (alt["dt_coefficient"] * alt["hdx"]), rel=1e-12)
        assert alt["cost"] <= rec["cost"]


def test_sound_advice_refuses_bad_input_in_one_line(capsys):
    for argv, message in (
        (["--sound", "Laminar"], "unknown DualSPHysics sound form"),
        (["--kernel", "Cubic"], "Wendland only"),
        (["--hdx", "0"], "hdx must be > 0"),
        (["--wavelength", "1"], "wavelength_over_dx must be >= 2"),
        (["--param", "nu=1"], "takes no parameter 'nu'"),
    ):
        base = {
            "--code": "dualsphysics",
            "--kernel": "Wendland",
            "--hdx": "1.3",
            "--sound": "Artificial+DDT",
            "--wavelength": "20",
        }
        extra = []
        for i in range(0, len(argv), 2):
            if argv[i] in base:
                base[argv[i]] = argv[i + 1]
            else:
                extra += argv[i : i + 2]
        status, out, err = _run(
            capsys, "advise", *[a for kv in base.items() for a in kv], *extra, "--no-alternatives", "--quiet"
        )
        lines = err.strip().splitlines()
        assert status == 2 and out == "" and len(lines) == 1 and message in lines[0], (argv, err)
    with pytest.raises(SystemExit) as stop:  # argparse's own one-line error
        symsph_main(["advise", "--code", "pysph", "--kernel", "CubicSpline", "--hdx", "1.3", "--wavelength", "20"])
    assert stop.value.code == 2
    assert "one of the arguments --equation --sound is required" in capsys.readouterr().err


@pytest.mark.slow
def test_flagged_alternatives_are_offered_only_when_asked_and_carry_their_flags(capsys):
    """PySPH's LaminarViscosity with the cubic spline at h/dx = 1.3 on a 20 dx wave: the
    cheapest way to reach its |B| is VelocityGradient2D applied twice (the nested
    Laplacian), whose 2 dx wave is never damped: M = 0 there, computed here from the
    operator's own multiplier, not from the check."""
    argv = [
        "advise",
        "--code",
        "pysph",
        "--kernel",
        "CubicSpline",
        "--hdx",
        "1.3",
        "--equation",
        "LaminarViscosity",
        "--wavelength",
        "20",
        "--json",
        "--quiet",
    ]
    status, out, _ = _run(capsys, *argv)
    plain = json.loads(out)
    status_flagged, out_flagged, _ = _run(capsys, *argv, "--allow-flagged")
    flagged = json.loads(out_flagged)
    assert status == status_flagged == 0
    assert all(a["flags"] == [] for a in plain["alternatives"])
    assert not any(a["equation"].endswith(".twice") for a in plain["alternatives"])
    twice = [a for a in flagged["alternatives"] if a["equation"] == "basic_equations.VelocityGradient2D.twice"]
    assert twice and all("undamped-nyquist" in a["flags"] for a in twice)
    for a in twice:
        op = codes.pysph(a["equation"], a["kernel"], a["hdx"])
        assert abs(float(op.wavelength_multiplier(2.0))) <= 1e-14  # the 2 dx wave: not damped
    # every alternative offered without the option is unflagged by the check's own rule
    for a in plain["alternatives"]:
        op = codes.pysph(
            a["equation"], a["kernel"], a["hdx"], **{r: 1.0 for r in codes.PYSPH_EQUATIONS[a["equation"]].required}
        )
        assert abs(float(op.wavelength_multiplier(2.0))) > 1e-6
