"""Derived orders of the sound waves' errors against slopes of 50-digit lattice sums."""

import math

import numpy as np
import pytest
import sympy as sp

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
    w = sound.wave(kernel=kernel, **f)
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
    w = sound.wave(kernel=kernel, **f)
    o = w.orders
    for part, p, lead in (
        ("phase", o.order_K_phase, o.leading_K_phase),
        ("damping", o.order_K_damping, o.leading_K_damping),
    ):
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
    o = sound.wave(kernel="wendland_c4", density="continuity", pressure="difference").orders.to_dict()
    assert o["order_K_phase"] == 2 and o["order_phi_phase"] == 6 and o["order_phi_generic"] == 5
    assert o["order_K_damping"] is None and o["background"] == "rho_0 = 1"


def test_delta_sph_with_background_pressure_does_not_converge_in_damping():
    o = sound.wave(
        kernel="wendland_c4", density="continuity", pressure="symmetric", background=1.0, diffusion=0.1
    ).orders
    # the continuum damping is (nu + (1 - 2 beta) D) / (nu + D) of the PDE's: -D/D - 1 = -2
    assert o.order_K_damping == 0 and abs(float(o.leading_K_damping) + 2) < 1e-30
    assert any("does not vanish" in n for n in o.notes)


def test_derive_orders_sound_table_and_json(capsys):
    from symsph.studies.cli import derive_orders_main
    import json

    assert (
        derive_orders_main(
            ["--sound", "--formulation", "continuity/difference", "--kernel", "wendland_c4", "--quiet", "--jobs", "1"]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "continuity/difference" in text and max(len(line) for line in text.splitlines()) <= 120
    assert (
        derive_orders_main(
            [
                "--sound",
                "--formulation",
                "continuity/difference",
                "--kernel",
                "gaussian",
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
    rows = {r["kernel"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(rows) == {"gaussian", "cubic_spline"} and not any("refused" in r for r in rows.values())
    assert rows["cubic_spline"]["order_K_phase"] == 2 and rows["cubic_spline"]["order_phi_phase"] == 4
    # the truncated Gaussian: a sound-speed bias that survives K -> oo, lattice error phi^1
    assert rows["gaussian"]["order_K_phase"] == 0 and rows["gaussian"]["order_phi_phase"] == 1


@pytest.mark.parametrize(
    "name",
    [
        "summation/symmetric",
        "summation/difference",
        "continuity/symmetric",
        "continuity/difference",
        "continuity/difference/brookshaw",
    ],
)
def test_truncated_gaussian_sound_speed_bias_is_its_edge_jump(name):
    """By hand: int_{-h}^{h} W'(x) e^{-ikx} dx = ik (1 - 2 W(h)) + O(k^3) for a kernel cut at
    W(h) != 0 (the boundary term of the integration by parts). The pressure gradient and the
    density's response to a displacement (summation or continuity: both through W') each
    carry the factor, so omega = c k (1 - 2 W(h)) at long waves: the phase error -> -2 W(h),
    independent of K.  With a background pressure the symmetric form also sees W'(h)."""
    import mpmath

    o = sound.catalogue_orders(name, "gaussian")[2]
    with mpmath.workdps(50):
        edge = 3 * mpmath.exp(-9) / (mpmath.sqrt(mpmath.pi) * mpmath.erf(3))  # W(h) of exp(-(3q)^2)
        assert o.order_K_phase == 0
        assert abs(mpmath.mpf(str(sp.N(o.leading_K_phase, 60))) + 2 * edge) < mpmath.mpf(10) ** -40
        assert mpmath.nstr(-2 * edge, 3) == "-0.000418"  # the README's number
    # exact: a closed form in exp(9), erf(3) and pi, equal to -2 W(h) as an expression
    assert o.leading_K_phase_exact
    W_h = 3 * sp.exp(-9) / (sp.sqrt(sp.pi) * sp.erf(3))
    assert abs(sp.N(o.leading_K_phase + 2 * W_h, 100)) < 1e-95  # equal as numbers to 100 digits


@pytest.mark.parametrize("name", ["summation/symmetric/P_bg=1", "continuity/symmetric/P_bg=1"])
def test_truncated_gaussian_sound_speed_bias_with_background_pressure(name):
    """By hand, continuing the case above: the symmetric form's background term
    -2 P0 sum m W''(x_ab)(xi_a - xi_b) has, in the continuum, the symbol
    int W''(y)(1 - e^{-iky}) dy = k^2 (g + W'(h)) + O(k^4) with g = 1 - 2 W(h) (two
    integrations by parts, h = 1).  With delta rho = -i k g xi:
    omega^2/k^2 = (c^2 - 2 P0) g^2 + 2 P0 (g + W'(h)); for P0 = c^2 = 1 that is
    1 - 4 W(h)^2 + 2 W'(h), and W'(h) = -18 W(h) for exp(-(3q)^2)."""
    import mpmath

    o = sound.catalogue_orders(name, "gaussian")[2]
    with mpmath.workdps(50):
        edge = 3 * mpmath.exp(-9) / (mpmath.sqrt(mpmath.pi) * mpmath.erf(3))
        expected = mpmath.sqrt(1 - 4 * edge**2 - 36 * edge) - 1
        assert o.order_K_phase == 0
        assert abs(mpmath.mpf(str(sp.N(o.leading_K_phase, 60))) - expected) < mpmath.mpf(10) ** -40
        assert mpmath.nstr(expected, 3) == "-0.00377"  # the README's number
    assert o.leading_K_phase_exact
    W_h = 3 * sp.exp(-9) / (sp.sqrt(sp.pi) * sp.erf(3))
    assert abs(sp.N(o.leading_K_phase - (sp.sqrt(1 - 4 * W_h**2 - 36 * W_h) - 1), 100)) < 1e-95


@pytest.mark.parametrize(
    "argv",
    [
        ["--sound", "--formulation", "eulerian/upwind"],
        ["--formulation", "continuity/difference"],
        ["--sound", "--scheme", "nested"],
    ],
)
def test_derive_orders_sound_bad_input(argv, capsys):
    from symsph.studies.cli import derive_orders_main

    try:
        status = derive_orders_main(argv + ["--quiet"])
    except SystemExit as stop:  # argparse-level errors exit from the parser
        status = stop.code
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1


@pytest.mark.slow
def test_residue_orders_of_the_quintic_spline_are_the_slopes():
    """The quintic spline's blocks have a residue structure modulo 3: phi^6 when 3 divides
    N = 1/phi, phi^5 otherwise (the wave inherits it through one block)."""
    w = sound.wave(kernel="quintic_spline", density="continuity", pressure="difference")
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


# every formulation with every kernel of the report's orders table (scene 08: a jump at
# the edge, residue structure modulo 2 and 3), and the dissipative ones with a modulus-4 kernel
REPORT_KERNELS = ("wendland_c2", "wendland_c4", "cubic_spline", "quintic_spline", "gaussian")
SLOPE_CASES = [(name, kernel) for name in sound.CATALOGUE for kernel in REPORT_KERNELS] + [
    (name, "cubic_spline_ho4")
    for name in ("continuity/difference/brookshaw", "continuity/difference/monaghan", "continuity/difference/delta-sph")
]


def test_slope_cases_cover_the_report_table():
    import tomllib
    from pathlib import Path

    scene = tomllib.loads((Path(__file__).parent.parent / "derivations/report/08_sound_orders.toml").read_text())
    assert set(scene["select"]["kernels"]) <= set(REPORT_KERNELS)
    assert set(scene["select"]["formulations"]) <= set(sound.CATALOGUE)


@pytest.mark.slow
@pytest.mark.parametrize("name,kernel", SLOPE_CASES, ids=lambda v: v)
def test_every_derived_phi_order_is_the_slope_of_the_lattice_part(name, kernel):
    """The lattice part of the error, omega(K, 1/N) - omega(K, phi -> 0), both at 50 digits,
    at N1 >= 128 and N2 = 2 N1 - rho in one residue class rho (mod the wave's modulus): its
    local slope is the derived order of that class.  The next term is O(phi) relative to the
    leading one; at N >= 128 it moves a local slope by well under 0.2 for the coefficients
    seen here (at most ~10 times the leading one)."""
    _, _, o = sound.catalogue_orders(name, kernel)
    assert not isinstance(o, str), o  # nothing in the catalogue is refused
    w = sound.wave(kernel=kernel, **sound.CATALOGUE[name])
    K = 5.3
    exact = complex(w.exact(K))
    continuum = w.continuum_omega(K, precision=50)
    checked = 0
    for part, by_residue in (("phase", o.order_phi_phase_by_residue), ("damping", o.order_phi_damping_by_residue)):
        modulus = max(len(by_residue), 1)
        for rho, p in by_residue.items():
            assert p is not None, (part, rho, o.notes)  # every residue's order is derived
            N1 = 128 + (rho - 128) % modulus
            N2 = 2 * N1 - rho
            take = (lambda z: z.real / exact.real) if part == "phase" else (lambda z: z.imag / exact.imag)
            e1, e2 = (float(take(w.omega(K, 1.0 / N, precision=50) - continuum)) for N in (N1, N2))
            slope = math.log(abs(e1 / e2)) / math.log(N2 / N1)
            assert abs(slope - p) < 0.2, (part, rho, p, slope, e1, e2)
            checked += 1
    assert checked > 0


#: two irrational fractional parts of 1/phi; integer parts 240, 480, ... 3840 agree modulo 12,
#: so every kernel knot (halves, thirds, quarters) has the same lattice offset at each spacing
GENERIC_FRACTIONS = ("0.2071067811865475244", "0.6180339887498948482")
GENERIC_K = (5.3, 17.1)
#: the integer parts of 1/phi: the first three always, the finer ones only while the
#: Richardson estimate has not converged (see the test's docstring)
GENERIC_N = (240, 480, 960, 1920, 3840)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(sound.CATALOGUE))
def test_every_generic_phi_order_is_the_slope_of_the_lattice_part(name):
    """Every record of ``derive-orders --sound --json``: the lattice part
    e = omega(K, phi) - omega(K, phi -> 0), both from 50-digit lattice sums (not from the
    expansion), at 1/phi = n + f for an irrational f (two, alternating over the kernels) and two K.  With
    e = a phi^p (1 + c phi + ...), the ratios r1 = e(n)/e(2n), r2 = e(2n)/e(4n) give the
    Richardson-extrapolated order log2(2 r2 - r1) = p + O((c/n)^2).  At n = 240, 480, 960 the
    residual was measured below 0.025 for every record but one: Monaghan's viscosity with the
    quintic spline (damping, K = 17.1, f = 0.207), whose phi^5 coefficient nearly vanishes at
    that fraction (about 170 times smaller than at f = 0.618), so the next term dominates
    long: plain slopes 5.68, 5.52, 5.35, 5.21, 5.12 over doublings up to n = 7680 (at f = 0.618:
    5.0000); there the estimate is 5.33 at n = 240..960 and 5.06 at 960..3840.  So the sequence is refined (doubling n, up to 3840) while the estimate is off by
    0.1 or more; 0.1 tells p from p +- 1 with a wide margin and is above every converged
    residual measured.  Each refinement costs one 50-digit evaluation at the new n."""
    import mpmath
    from symsph import KERNELS

    checked = 0
    for index, kernel in enumerate(KERNELS):
        _, _, o = sound.catalogue_orders(name, kernel)
        assert not isinstance(o, str), o
        w = sound.wave(kernel=kernel, **sound.CATALOGUE[name])
        parts = [("phase", o.order_phi_phase_generic), ("damping", o.order_phi_damping_generic)]
        if not w.dissipative:
            assert parts.pop()[1] is None
        assert o.order_phi_generic == min(p for _, p in parts)
        for K in GENERIC_K:
            exact = complex(w.exact(K))
            continuum = w.continuum_omega(K, precision=50)
            # one fraction per kernel, alternating (CI time: the 50-digit sums at 1/phi up to
            # 3840 are most of the full tier), so that both are exercised in every record and
            # the quintic spline keeps the hard one (0.207, described above)
            for f in (GENERIC_FRACTIONS[(index + 1) % 2],):
                lattice = {}

                def error(n, part):
                    if n not in lattice:
                        lattice[n] = w.omega(K, float(1 / (mpmath.mpf(n) + mpmath.mpf(f))), precision=50) - continuum
                    z = lattice[n]
                    return float(z.real / exact.real) if part == "phase" else float(z.imag / exact.imag)

                for part, p in parts:
                    assert p is not None, (kernel, part, o.notes)
                    for start in range(len(GENERIC_N) - 2):
                        e = [error(n, part) for n in GENERIC_N[start : start + 3]]
                        r1, r2 = e[0] / e[1], e[1] / e[2]
                        order = math.log2(2 * r2 - r1)
                        if abs(order - p) < 0.1:
                            break
                    assert abs(order - p) < 0.1, (kernel, part, K, f, p, order, e)
                    checked += 1
    assert checked >= 2 * len(KERNELS)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(sound.CATALOGUE))
def test_leading_K_coefficients_are_exact_and_right(name):
    """Every record's leading 1/K coefficient is an exact SymPy expression (rational, or a
    closed form in the kernel's constants) whose string parses back to it, with a float
    beside it; and it is the K -> oo behaviour of the continuum error computed at 50 digits
    from the blocks' continuum integrals (not from the series that produced it): the ratio
    tends to 1 with an O((2 pi/K)^2) correction (a relative error series in kappa^2 for
    these even relations; O(2 pi/K) where the damping series is odd)."""
    import mpmath
    from symsph import KERNELS

    for kernel in KERNELS:
        o = sound.catalogue_orders(name, kernel)[2]
        rec = o.to_dict()
        w = sound.wave(kernel=kernel, **sound.CATALOGUE[name])
        for part in ("phase", "damping"):
            p, lead, exact = (
                getattr(o, f"order_K_{part}"),
                getattr(o, f"leading_K_{part}"),
                getattr(o, f"leading_K_{part}_exact"),
            )
            if p is None:
                continue
            if not exact:
                # only where a block's moments are quadratures (artificial viscosity times a
                # Gaussian: no closed form): the number is then a 60-digit decimal
                assert "monaghan" in name and "gaussian" in kernel, (kernel, part, rec[f"leading_K_{part}"])
            else:
                assert not any(isinstance(a, sp.Float) for a in lead.atoms(sp.Number)), (kernel, part, lead)
            # the record is a string: parse it with symsph's K (positive), not a plain Symbol("K")
            parsed = sp.sympify(rec[f"leading_K_{part}"], locals={"K": Ksym})
            assert abs(sp.N((parsed - lead).subs(Ksym, 3.7), 50)) < 1e-45 * (1 + abs(sp.N(lead.subs(Ksym, 3.7), 50)))
            coefficient = sp.N(lead * (Ksym / (2 * sp.pi)) ** p, 30)
            assert not coefficient.has(Ksym) and rec[f"leading_K_{part}_coefficient"] == pytest.approx(
                float(coefficient), rel=1e-15
            )
            Kv = 2000.0
            # both roots at 50 digits: the relative errors are as small as 1e-28 here
            exact_root = w.exact(Kv, precision=50)
            om = w.continuum_omega(Kv, precision=50)
            take = (
                (lambda z: mpmath.re(z) / mpmath.re(exact_root))
                if part == "phase"
                else (lambda z: mpmath.im(z) / mpmath.im(exact_root))
            )
            with mpmath.workdps(60):  # the relative errors reach 1e-28: not at 15 digits
                err = take(om) - 1
            predicted = mpmath.mpf(str(sp.N(lead.subs(Ksym, Kv), 50)))
            assert abs(err / predicted - 1) < 10 * (2 * math.pi / Kv), (kernel, part, err, predicted)
