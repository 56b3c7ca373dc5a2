"""The API convention (docs/developer.md), checked by walking the public API.

Argument order and names, scalar in -> Python float/complex out, array in -> ndarray out,
results with ``to_dict()`` giving JSON data, concise reprs, and the old spellings warning.
"""

import inspect
import json
import warnings

import numpy as np
import pytest

import symsph
from symsph import codes, sound, stability

#: the public namespaces a user reaches from ``import symsph``
NAMESPACES = {"symsph": symsph, "symsph.sound": sound, "symsph.codes": codes, "symsph.stability": stability}
#: the one name per meaning: parameter names that are ambiguous or spelled two ways
FORBIDDEN_PARAMETERS = {
    "wavelength": "lambda/h or lambda/dx? use K (lambda/h) or wavelength_over_dx",
    "kern": "kernel",
    "sch": "scheme",
    "ph": "phi_value",
    "Kv": "K_value",
}
#: deprecated spellings kept one release; they are allowed to carry the old names
DEPRECATED_PARAMETERS = {("advise", "wavelength"), ("advise_sound", "wavelength")}


def _public_callables():
    seen = set()
    for ns_name, ns in NAMESPACES.items():
        for name in getattr(ns, "__all__", ()):
            obj = getattr(ns, name)
            if id(obj) in seen or inspect.ismodule(obj):
                continue
            seen.add(id(obj))
            if inspect.isfunction(obj):
                yield f"{ns_name}.{name}", obj
            elif inspect.isclass(obj):
                for meth_name, meth in vars(obj).items():
                    if inspect.isfunction(meth) and not meth_name.startswith("_"):
                        yield f"{ns_name}.{name}.{meth_name}", meth


PUBLIC = list(_public_callables())


def test_the_walk_finds_the_api():
    names = {n.rsplit(".", 1)[-1] for n, _ in PUBLIC}
    assert {"dispersion", "wave", "multiplier", "omega", "advise", "to_dict", "settings"} <= names
    assert len(PUBLIC) > 60


@pytest.mark.parametrize("qualname,func", PUBLIC, ids=[n for n, _ in PUBLIC])
def test_public_names_follow_the_convention(qualname, func):
    assert inspect.getdoc(func), f"{qualname} has no docstring"
    params = list(inspect.signature(func).parameters)
    for p in params:
        if (func.__name__, p) in DEPRECATED_PARAMETERS:
            continue
        assert p not in FORBIDDEN_PARAMETERS, f"{qualname}({p}): {FORBIDDEN_PARAMETERS[p]}"
    # the coordinate pair is (K, phi), in that order
    ks = [i for i, p in enumerate(params) if p in ("K", "K_value")]
    phis = [i for i, p in enumerate(params) if p in ("phi", "phi_value")]
    if ks and phis:
        assert ks[0] < phis[0], f"{qualname}: K comes before phi"
    # what is analysed comes first, then the kernel
    if "kernel" in params and params[0] not in ("self", "kernel"):
        assert params[0] in (
            "scheme",
            "formulation",
            "equation",
            "code",
            "code_name",
            "model",
            "name",
            "system",
            "scene",
        ), f"{qualname}: first argument {params[0]!r}"
        assert params.index("kernel") <= 3, qualname


def _evaluators():
    d = symsph.dispersion("brookshaw", "wendland_c2")
    w = sound.wave("continuity/difference/brookshaw", "wendland_c4")
    op = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=1.0)
    return {
        "Dispersion.multiplier": (lambda K, ph: d.multiplier(K, ph), float),
        "Dispersion.error": (lambda K, ph: d.error(K, ph), float),
        "Dispersion.continuum_error": (lambda K, ph: d.continuum_error(K), float),
        "Wave.omega": (lambda K, ph: w.omega(K, ph), complex),
        "Wave.continuum_omega": (lambda K, ph: w.continuum_omega(K), complex),
        "Wave.exact": (lambda K, ph: w.exact(K), complex),
        "Wave.phase_speed_error": (lambda K, ph: w.phase_speed_error(K, ph), float),
        "Wave.damping_error": (lambda K, ph: w.damping_error(K, ph), float),
        "CodeOperator.multiplier": (lambda K, ph: op.multiplier(K, ph), float),
    }


def test_scalar_in_python_number_out_array_in_ndarray_out():
    for name, (f, kind) in _evaluators().items():
        value = f(20.0, 0.1)
        assert type(value) is kind, f"{name}: {type(value).__name__}, not {kind.__name__}"
        K = np.array([[10.0, 20.0, 40.0]])
        arr = f(K, np.full_like(K, 0.1))
        assert isinstance(arr, np.ndarray) and arr.shape == K.shape, name
        assert arr[0, 1] == pytest.approx(value, rel=1e-14, abs=1e-15), name


def test_precision_gives_mpmath_numbers_with_the_digits_asked_for():
    import mpmath

    d = symsph.dispersion("brookshaw", "wendland_c2")
    value = d.multiplier(20.0, 0.1, precision=40)
    assert isinstance(value, mpmath.mpf)
    with mpmath.workdps(40):
        text = mpmath.nstr(value, 40)
    assert len(text.replace("0.", "").lstrip("0")) >= 38


def test_results_are_frozen_and_their_to_dict_is_json():
    w = sound.wave("continuity/difference/brookshaw", "wendland_c4")
    results = [
        symsph.orders("brookshaw", "wendland_c2"),
        stability.analyse_stability("brookshaw", "wendland_c2"),
        sound.catalogue_orders("summation/symmetric", "wendland_c4")[2],
        sound.catalogue_stability("summation/symmetric", "wendland_c4"),
    ]
    for r in results:
        json.dumps(r.to_dict())
        assert len(repr(r)) < 2500, f"{type(r).__name__} repr is {len(repr(r))} characters"
        with pytest.raises(Exception):
            r.kernel = "x"
    assert w.max_growth(0.1)[1] is None  # damped everywhere: no wavenumber of a growth


def test_old_spellings_warn_and_still_answer():
    w_new = sound.wave("continuity/difference/brookshaw", "wendland_c4", nu=0.05)
    with pytest.warns(DeprecationWarning, match="formulation"):
        w_old = sound.wave("wendland_c4", density="continuity", pressure="difference", viscosity="brookshaw", nu=0.05)
    assert w_old is w_new
    op = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, nu=1.0)
    with pytest.warns(DeprecationWarning, match="wavelength_multiplier"):
        old = op.multiplier(20.0)
    assert old == op.multiplier(*op.K_phi(20.0)) == op.wavelength_multiplier(20.0)
    o = symsph.orders("brookshaw", "wendland_c2")
    with pytest.warns(DeprecationWarning, match="to_dict"):
        assert o.as_record() == o.to_dict()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sound.wave("continuity/difference/brookshaw", "wendland_c4")  # the new forms do not warn
        sound.wave(kernel="wendland_c4", density="continuity", pressure="difference")


def test_formulation_names_parse_like_the_catalogue():
    for name, keywords in sound.CATALOGUE.items():
        assert sound.wave(name, "wendland_c4") is sound.wave(kernel="wendland_c4", **keywords)
    with pytest.raises(symsph.UnknownNameError, match="did you mean 'brookshaw'"):
        sound.wave("continuity/difference/brookshow", "wendland_c4")


def test_mistyped_names_get_a_suggestion():
    with pytest.raises(symsph.UnknownNameError, match=r"did you mean 'wendland_c2'\?"):
        symsph.kernel("wendland_2")
    with pytest.raises(symsph.UnknownNameError, match=r"did you mean 'brookshaw'\?"):
        symsph.scheme("brookshw")


def test_pysph_conversion_takes_either_name():
    assert symsph.pysph_to_symsph("CubicSpline", 1.3, 20.0) == symsph.pysph_to_symsph("cubic_spline", 1.3, 20.0)
    assert symsph.pysph_to_symsph("QuinticSpline", 1.0, 30.0).K == pytest.approx(10.0)
    back = symsph.symsph_to_pysph("WendlandQuinticC2", *symsph.pysph_to_symsph("WendlandQuinticC2", 1.7, 12.0))
    assert back.h_over_dx == pytest.approx(1.7) and back.wavelength_over_h == pytest.approx(12.0)


def test_the_namespace_shows_only_the_api():
    shown = set(dir(symsph))
    assert "importlib" not in shown and "_importlib" not in shown
    assert set(symsph.__all__) <= shown


def test_settings_restore_on_exit_and_bound_the_memos(tmp_path):
    before = symsph.settings()["cache_dir"]
    with symsph.settings(cache_dir=tmp_path, memo_size=2):
        assert symsph.settings()["cache_dir"] == str(tmp_path)
        for k in ("wendland_c2", "wendland_c4", "wendland_c6"):
            symsph.dispersion("direct", k)
        from symsph.analysis import dispersion as module

        assert len(module._memo) == 2
    assert symsph.settings()["cache_dir"] == before
    with pytest.raises(symsph.DomainError, match="memo_size"):
        symsph.settings(memo_size=0)


def test_the_artificial_viscosity_calibration_is_public_and_in_code_units():
    nu_support = symsph.monaghan_viscosity("wendland_c4", 1.0)
    nu_code = symsph.monaghan_viscosity("wendland_c4", 1.0, hs=0.5, units="code")
    assert type(nu_support) is float and nu_code == pytest.approx(nu_support / 0.5, rel=1e-15)
    w = sound.wave("continuity/difference/monaghan", "wendland_c4", alpha=symsph.monaghan_alpha("wendland_c4", 0.01))
    # the calibrated alpha makes the wave's PDE viscosity nu exactly (to rounding of one division)
    assert float(w.nu_pde) == pytest.approx(0.01, rel=1e-14)
