"""Derived orders of the sound waves' errors against slopes of 50-digit lattice sums."""

import math

import numpy as np
import pytest

from symsph import sound
from symsph.core.symbols import K as Ksym

CASES = [
    ("wendland_c4", dict(density="continuity", pressure="difference")),
    ("wendland_c4", dict(density="summation", pressure="difference")),
    ("wendland_c4", dict(density="summation", pressure="symmetric", background=1.0)),
    ("wendland_c4", dict(density="continuity", pressure="difference", viscosity="brookshaw", nu=0.05)),
    ("wendland_c4", dict(density="continuity", pressure="symmetric", viscosity="nested", nu=0.05)),
    ("cubic_spline", dict(density="continuity", pressure="difference")),
    ("cubic_spline", dict(density="summation", pressure="symmetric", background=1.0)),
    ("wendland_c2_ho4", dict(density="summation", pressure="difference")),
    ("wendland_c4", dict(density="continuity", pressure="difference", viscosity="monaghan", alpha=1.0)),
]


def _id(case):
    return case[0] + "-" + "-".join(str(v) for v in case[1].values())


def _slope(xs, ys):
    return float(np.polyfit(np.log(xs), np.log(np.abs(ys)), 1)[0])


@pytest.mark.slow
@pytest.mark.parametrize("case", [c for c in CASES if c[1].get("viscosity") != "monaghan"], ids=_id)
def test_order_in_phi_is_the_slope_of_the_exact_lattice_sums(case):
    """The lattice part at fixed K: e(1/N) - e(1/2N) from 50-digit roots, for N = 16 ... 128
    (dyadic spacings: the lattices are exactly those with integer 1/phi)."""
    kernel, f = case
    w = sound.wave(kernel, **f)
    o = w.orders
    K = 5.3
    exact = complex(w.exact(K))
    for part, p in (("phase", o.order_phi_phase), ("damping", o.order_phi_damping)):
        if p is None:
            continue
        Ns = [16, 32, 64, 128]
        roots = {N: w.omega(K, 1.0 / N, precision=50) for N in Ns + [256]}
        take = (lambda z: z.real / exact.real) if part == "phase" else (lambda z: z.imag / exact.imag)
        diffs = [float(take(roots[N] - roots[2 * N])) for N in Ns]
        phis = [1.0 / N for N in Ns]
        # the last two doublings: the asymptotic regime (the next term is phi^(p+1) or smaller)
        slope = _slope(phis[-2:], diffs[-2:])
        assert abs(slope - p) < 0.2, (part, p, slope, diffs)


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=_id)
def test_order_in_K_is_the_slope_of_the_continuum_error(case):
    """At phi = 1/4096 the lattice part is below 1e-15; the continuum error's slope in K."""
    kernel, f = case
    w = sound.wave(kernel, **f)
    o = w.orders
    for part, p, lead in (("phase", o.order_K_phase, o.leading_K_phase),
                          ("damping", o.order_K_damping, o.leading_K_damping)):
        if p is None:
            continue
        Ks = np.array([24.0, 48.0]) if p <= 2 else np.array([8.0, 16.0])
        err = w.phase_speed_error if part == "phase" else w.damping_error
        e = np.array([err(Kv, 1 / 4096) for Kv in Ks])
        if p == 0:
            assert abs(e[1] - e[0]) < 1e-2 * abs(e[1])
            continue
        assert abs(_slope(Ks, e) + p) < 0.2, (part, p, e)
        # and the exact leading coefficient, to its next-order correction (~ (2 pi/K)^2 relative)
        predicted = float(lead.subs(Ksym, Ks[1]).evalf())
        assert abs(e[1] / predicted - 1) < 4 * (2 * math.pi / Ks[1]) ** 2, (part, e[1], predicted)


def test_orders_record_is_plain_data():
    o = sound.wave("wendland_c4", density="continuity", pressure="difference").orders.as_record()
    assert o["order_K_phase"] == 2 and o["order_phi_phase"] == 6 and o["order_phi_generic"] == 5
    assert o["order_K_damping"] is None and o["background"] == "rho_0 = 1"


def test_delta_sph_with_background_pressure_does_not_converge_in_damping():
    o = sound.wave("wendland_c4", density="continuity", pressure="symmetric", background=1.0,
                   diffusion=0.1).orders
    # the continuum damping is (nu + (1 - 2 beta) D) / (nu + D) of the PDE's: -D/D - 1 = -2
    assert o.order_K_damping == 0 and abs(float(o.leading_K_damping) + 2) < 1e-30
    assert any("does not vanish" in n for n in o.notes)


def test_derive_orders_sound_table_and_json(capsys):
    from symsph.studies.cli import derive_orders_main
    import json
    assert derive_orders_main(["--sound", "--formulation", "continuity/difference", "--kernel", "wendland_c4",
                               "--quiet", "--jobs", "1"]) == 0
    text = capsys.readouterr().out
    assert "continuity/difference" in text and max(len(line) for line in text.splitlines()) <= 120
    assert derive_orders_main(["--sound", "--formulation", "continuity/difference", "--kernel", "gaussian",
                               "--kernel", "cubic_spline", "--json", "--quiet", "--jobs", "1"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["kernel"] for r in rows} == {"gaussian", "cubic_spline"}
    refused = [r for r in rows if "refused" in r]
    assert len(refused) == 1 and "polynomial kernels" in refused[0]["refused"]
    done = [r for r in rows if "refused" not in r][0]
    assert done["order_K_phase"] == 2 and done["order_phi_phase"] == 4


@pytest.mark.parametrize("argv", [["--sound", "--formulation", "eulerian/upwind"],
                                  ["--formulation", "continuity/difference"],
                                  ["--sound", "--scheme", "nested"]])
def test_derive_orders_sound_bad_input(argv, capsys):
    from symsph.studies.cli import derive_orders_main
    try:
        status = derive_orders_main(argv + ["--quiet"])
    except SystemExit as stop:            # argparse-level errors exit from the parser
        status = stop.code
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1


@pytest.mark.slow
def test_residue_orders_of_the_quintic_spline_are_the_slopes():
    """The quintic spline's blocks have a residue structure modulo 3: phi^6 when 3 divides
    N = 1/phi, phi^5 otherwise (the wave inherits it through one block)."""
    w = sound.wave("quintic_spline", density="continuity", pressure="difference")
    o = w.orders
    assert o.order_phi_phase_by_residue == {0: 6, 1: 5, 2: 5} and o.order_phi_phase == 5
    K = 5.3
    exact = complex(w.exact(K))
    # differences e(1/N) - e(1/4N) stay in one residue class (4 = 1 mod 3)
    for Ns, p in (([24, 96, 384], 6), ([16, 64, 256], 5), ([20, 80, 320], 5)):
        roots = {N: w.omega(K, 1.0 / N, precision=50) for N in Ns + [4 * Ns[-1]]}
        diffs = [float((roots[N] - roots[4 * N]).real / exact.real) for N in Ns]
        slope = _slope([1.0 / N for N in Ns[-2:]], diffs[-2:])
        assert abs(slope - p) < 0.2, (p, slope, diffs)
