"""The sound analysis against the independent compressible particle code."""

import numpy as np
import pytest

import symsph
from symsph import simulate, sound

FORMULATIONS = [
    dict(density="summation", pressure="difference"),
    dict(density="summation", pressure="symmetric", background=1.0),
    dict(density="summation", pressure="difference", viscosity="direct", nu=0.05, background=0.6),
    dict(density="summation", pressure="symmetric", viscosity="monaghan", alpha=1.0),
    dict(density="continuity", pressure="symmetric", background=1.0, viscosity="nested", nu=0.05),
    dict(density="continuity", pressure="difference", viscosity="difference", nu=0.02),
    dict(density="continuity", pressure="difference", diffusion=0.1),
    dict(density="continuity", pressure="symmetric", viscosity="brookshaw", nu=0.05, background=0.6, diffusion=0.1),
    dict(density="continuity", pressure="difference", viscosity="monaghan", alpha=0.5, hs=0.25, background=1.0),
]
#: integer and non-integer 1/phi, long and short waves (K = 2 ... 50 support radii)
LATTICES = [(2.0, 0.125), (10.0, 0.1), (3.7, 0.3), (50.0, 1 / 30), (1.3, 0.13)]


def _id(f):
    return "-".join(str(v) for v in f.values())


# every formulation with four polynomial kernels; the Gaussian with the forms whose
# moments have no closed form (artificial viscosity) or a jump at the edge matters
CASES = [(kernel, f) for kernel in ("wendland_c4", "cubic_spline", "quintic_spline", "wendland_c2_ho4")
         for f in FORMULATIONS] + [("gaussian", f) for f in (FORMULATIONS[1], FORMULATIONS[3], FORMULATIONS[8])]


@pytest.mark.slow
@pytest.mark.parametrize("kernel,f", CASES, ids=lambda v: v if isinstance(v, str) else _id(v))
def test_simulated_wave_matches_the_dispersion_relation(kernel, f):
    w = sound.wave(kernel, **f)
    # a kernel cut at W(h) != 0 has no linearisation when a neighbour sits exactly at the
    # cut (integer 1/phi): the truncated Gaussian runs on the non-integer lattices only
    lattices = LATTICES if kernel != "gaussian" else [(K, ph) for K, ph in LATTICES + [(20.0, 0.07)]
                                                      if abs(1 / ph - round(1 / ph)) > 1e-6]
    for K, phi in lattices:
        r = simulate.sound_mode(kernel, K, phi, **f)
        om = w.omega(K, phi)
        # the contract (1e-8), and the run's own error estimate (a bound of the
        # rounding of the pair sums plus the nonlinear remainder), which the agreement must
        # respect; the float relation adds ~1e-15
        if abs(om.real) > 1e-6 * abs(om):      # overdamped: "forward" is a convention; modes below
            assert abs(r.omega - om) <= 1e-8 * abs(om), (K, phi, r.omega, om)
            assert abs(r.omega - om) <= (r.accuracy + 1e-14) * abs(om), (K, phi, r.omega, om, r.accuracy)
        ours = sorted(w.modes(K, phi), key=lambda z: (round(z.real, 6), z.imag))
        theirs = sorted(r.modes, key=lambda z: (round(z.real, 6), z.imag))
        scale = max(abs(z) for z in ours)
        assert np.allclose(ours, theirs, rtol=0, atol=(r.accuracy + 1e-14) * scale * 10)


def test_nyquist_wave_with_distinct_roots():
    """At k dx = pi the continuity system with density diffusion has three distinct roots."""
    f = dict(density="continuity", pressure="difference", diffusion=0.1)
    w = sound.wave("wendland_c4", **f)
    r = simulate.sound_mode("wendland_c4", 0.25, 0.125, **f)
    ours = sorted(w.modes(0.25, 0.125), key=lambda z: z.imag)
    theirs = sorted(r.modes, key=lambda z: z.imag)
    assert np.allclose(ours, theirs, rtol=0, atol=1e-11)


def test_result_records_the_run():
    r = simulate.sound_mode("wendland_c4", 10.0, 0.1, density="continuity", pressure="difference")
    d = r.as_dict()
    assert d["n_particles"] == 100 and d["n_wavelengths"] == 1 and len(d["modes"]) == 3
    assert d["formulation"]["density"] == "continuity"


@pytest.mark.parametrize("kwargs, message", [
    (dict(density="eulerian"), "density"),
    (dict(pressure="antisymmetric"), "pressure"),
    (dict(viscosity="morris"), "viscosity"),
    (dict(diffusion=0.1), "continuity"),
    (dict(viscosity="brookshaw", nu=-1.0), "nu"),
    (dict(amplitude=0.5), "amplitude"),
])
def test_bad_input_is_refused_in_one_line(kwargs, message):
    with pytest.raises(symsph.SymsphError) as info:
        simulate.sound_mode("wendland_c4", 10.0, 0.1, **kwargs)
    assert "\n" not in str(info.value) and message in str(info.value)
