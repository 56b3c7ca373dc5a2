"""The sound analysis against the independent compressible particle code."""

import numpy as np
import pytest

import symsph
from symsph import simulate, sound

FORMULATIONS = [
    dict(density="summation", pressure="difference"),
    dict(density="summation", pressure="symmetric", background=1.0),
    dict(density="summation", pressure="difference", viscosity="direct", nu=0.05, background=0.6),
    dict(density="summation", pressure="symmetric", viscosity="monaghan", alpha=1.0, switch="off"),
    dict(density="continuity", pressure="symmetric", background=1.0, viscosity="nested", nu=0.05),
    dict(density="continuity", pressure="difference", viscosity="difference", nu=0.02),
    dict(density="continuity", pressure="difference", diffusion=0.1),
    dict(density="continuity", pressure="symmetric", viscosity="brookshaw", nu=0.05, background=0.6, diffusion=0.1),
    dict(
        density="continuity",
        pressure="difference",
        viscosity="monaghan",
        alpha=0.5,
        hs=0.25,
        background=1.0,
        switch="off",
    ),
    dict(density="continuity", pressure="difference", diffusion=0.1, delta_sph="antuono"),
    dict(density="continuity", pressure="symmetric", background=1.0, diffusion=0.1, delta_sph="antuono"),
]
#: integer and non-integer 1/phi, long and short waves (K = 2 ... 50 support radii)
LATTICES = [(2.0, 0.125), (10.0, 0.1), (3.7, 0.3), (50.0, 1 / 30), (1.3, 0.13)]


def _id(f):
    return "-".join(str(v) for v in f.values())


# every formulation with four polynomial kernels; the Gaussian with the forms whose
# moments have no closed form (artificial viscosity) or a jump at the edge matters
CASES = [
    (kernel, f) for kernel in ("wendland_c4", "cubic_spline", "quintic_spline", "wendland_c2_ho4") for f in FORMULATIONS
] + [("gaussian", f) for f in (FORMULATIONS[1], FORMULATIONS[3], FORMULATIONS[8])]


@pytest.mark.slow
@pytest.mark.parametrize("kernel,f", CASES, ids=lambda v: v if isinstance(v, str) else _id(v))
def test_simulated_wave_matches_the_dispersion_relation(kernel, f):
    w = sound.wave(kernel=kernel, **f)
    # a kernel cut at W(h) != 0 has no linearisation when a neighbour sits exactly at the
    # cut (integer 1/phi): the truncated Gaussian runs on the non-integer lattices only
    lattices = (
        LATTICES
        if kernel != "gaussian"
        else [(K, ph) for K, ph in LATTICES + [(20.0, 0.07)] if abs(1 / ph - round(1 / ph)) > 1e-6]
    )
    for K, phi in lattices:
        r = simulate.sound_mode(kernel, K, phi, **f)
        om = w.omega(K, phi)
        # the contract (1e-8), and the run's own error estimate (a bound of the
        # rounding of the pair sums plus the nonlinear remainder), which the agreement must
        # respect; the float relation adds ~1e-15
        if abs(om.real) > 1e-6 * abs(om):  # overdamped: "forward" is a convention; modes below
            assert abs(r.omega - om) <= 1e-8 * abs(om), (K, phi, r.omega, om)
            assert abs(r.omega - om) <= (r.accuracy + 1e-14) * abs(om), (K, phi, r.omega, om, r.accuracy)
        ours = sorted(w.modes(K, phi), key=lambda z: (round(z.real, 6), z.imag))
        theirs = sorted(r.modes, key=lambda z: (round(z.real, 6), z.imag))
        scale = max(abs(z) for z in ours)
        assert np.allclose(ours, theirs, rtol=0, atol=(r.accuracy + 1e-14) * scale * 10)


def test_nyquist_wave_with_distinct_roots():
    """At k dx = pi the continuity system with density diffusion has three distinct roots."""
    f = dict(density="continuity", pressure="difference", diffusion=0.1)
    w = sound.wave(kernel="wendland_c4", **f)
    r = simulate.sound_mode("wendland_c4", 0.25, 0.125, **f)
    ours = sorted(w.modes(0.25, 0.125), key=lambda z: z.imag)
    theirs = sorted(r.modes, key=lambda z: z.imag)
    assert np.allclose(ours, theirs, rtol=0, atol=1e-11)


def test_result_records_the_run():
    r = simulate.sound_mode("wendland_c4", 10.0, 0.1, density="continuity", pressure="difference")
    d = r.as_dict()
    assert d["n_particles"] == 100 and d["n_wavelengths"] == 1 and len(d["modes"]) == 3
    assert d["formulation"]["density"] == "continuity"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(density="eulerian"), "density"),
        (dict(pressure="antisymmetric"), "pressure"),
        (dict(viscosity="morris"), "viscosity"),
        (dict(diffusion=0.1), "continuity"),
        (dict(viscosity="brookshaw", nu=-1.0), "nu"),
        (dict(amplitude=0.5), "amplitude"),
    ],
)
def test_bad_input_is_refused_in_one_line(kwargs, message):
    with pytest.raises(symsph.SymsphError) as info:
        simulate.sound_mode("wendland_c4", 10.0, 0.1, **kwargs)
    assert "\n" not in str(info.value) and message in str(info.value)


# the audit's PySPH grid: two kernels, PySPH's hdx 1.3 and 2 (h = half the support), waves 10
# and 40 dx long, alpha 0.1 and 1 (continuity density, difference pressure)
SWITCH_CASES = [
    (kern, hdx, wl, alpha)
    for kern in ("wendland_c4", "cubic_spline")
    for hdx in (1.3, 2.0)
    for wl in (10, 40)
    for alpha in (0.1, 1.0)
]


@pytest.mark.slow
@pytest.mark.parametrize("kern,hdx,wl,alpha", SWITCH_CASES)
def test_switched_viscosity_damps_as_the_averaged_model(kern, hdx, wl, alpha):
    """Monaghan's viscosity with its switch (approaching pairs only), run in time by the
    particle code, against the averaged linearisation (the switch's first-harmonic gain).
    The unswitched run reproduces the unswitched relation to the time-domain fit's own
    accuracy (measured at most 9e-4: the start is the continuum's wave, the lattice's
    backward wave in it averages out over whole periods); the switched run's damping is
    the averaged model's to within 2.5 % at alpha = 0.1 and 17 % at alpha = 1 (measured:
    the harmonics the switch generates, which the model leaves out, grow with alpha),
    against an error of about 50 % for the term acting on every pair."""
    phi = 1 / (2 * hdx)
    K = wl * phi
    kw = dict(density="continuity", pressure="difference", viscosity="monaghan", alpha=alpha)
    off = simulate.sound_decay(kern, K, phi, alpha=alpha, switch=False, periods=4)
    on = simulate.sound_decay(kern, K, phi, alpha=alpha, switch=True, periods=4)
    model_off = complex(sound.wave(kernel=kern, switch="off", **kw).omega(off.K_realised, phi))
    model_on = complex(sound.wave(kernel=kern, **kw).omega(on.K_realised, phi))
    assert abs(off.omega.imag / model_off.imag - 1) < 2e-3
    error = abs(on.omega.imag / model_on.imag - 1)
    assert error < (0.03 if alpha < 0.5 else 0.2), (on.omega, model_on)
    assert abs(on.omega.imag / model_off.imag - 1) > 0.4  # the unswitched model is far off
    assert abs(on.omega.real / model_on.real - 1) < 0.05


@pytest.mark.slow
def test_switched_run_is_independent_of_the_amplitude():
    """The switched term is homogeneous of degree 1: at small amplitude the damping does not
    depend on it (the kernel's and the pressure's nonlinearity are O(amplitude))."""
    rates = [
        simulate.sound_decay("wendland_c4", 10 / 2.6, 1 / 2.6, alpha=1.0, amplitude=a, periods=4).omega.imag
        for a in (1e-6, 1e-5)
    ]
    assert abs(rates[0] / rates[1] - 1) < 1e-4


def test_sound_mode_refuses_the_switched_viscosity():
    with pytest.raises(symsph.SymsphError, match="switch"):
        simulate.sound_mode("wendland_c4", 10.0, 0.1, density="continuity", pressure="difference", viscosity="monaghan")
