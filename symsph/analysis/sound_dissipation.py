r"""The dissipation question: which model damps sound as a viscosity should, at what cost,
and which models damp sound that should not be damped.

A *dissipation model* is one way an SPH code damps a sound wave; each is calibrated to
the same physical kinematic viscosity ``nu`` (in ``c h``), so that its continuum limit
is linear acoustics with viscosity ``nu``:

======================  =================================================================
model                   calibration (derived, not typed in)
======================  =================================================================
``viscosity:<scheme>``  ``nu L(v)`` in the momentum equation with a Laplacian scheme
``monaghan``            ``alpha = nu / nu_eff(alpha = 1)``, ``nu_eff`` the artificial
                        viscosity's own long-wave limit (:func:`monaghan_alpha`)
``delta-sph``           ``D = nu``: density diffusion damps sound exactly like a viscosity
                        in the continuum (same relation ``s^2 + nu k^2 s + c^2 k^2 = 0``,
                        checked symbolically by :func:`calibrated_wave`)
======================  =================================================================

:func:`cheapest_dissipation` answers "for a damping error ``|B| <= target`` at
wavelength ``K``, which model, kernel and ``h/dx`` gets there with the fewest
neighbours" (``B = Im omega / Im omega_exact - 1``, ``omega_exact`` the viscous PDE's
root; the certified lattice verdict there is part of each answer).  :func:`spurious_damping` answers the second
question: a model used as a *shock-capturing* term (artificial viscosity with ``alpha``,
delta-SPH with ``delta``) damps a sound wave that physically is undamped; its
logarithmic decrement per period ``-2 pi Im omega / Re omega`` tends in the continuum to
``2 pi^2 nu_eff / K`` (``nu_eff`` in ``c h``) as ``K -> oo``: first order in ``h/lambda``,
whatever the kernel (at fixed ``phi`` the lattice's own ``nu_eff`` differs slightly).

>>> from symsph.analysis.sound_dissipation import calibrated_wave
>>> w = calibrated_wave("monaghan", "wendland_c4", nu=0.01)
>>> abs(float(w.nu_pde) - 0.01) < 1e-15
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..core.values import deprecated
from ..core import validate
from ..core.errors import DomainError, SchemeError, UnknownNameError
from ..definitions import systems as sy
from ..definitions.systems import VISCOSITIES

__all__ = [
    "MODELS",
    "SHOCK_CAPTURING",
    "calibrated_wave",
    "monaghan_alpha",
    "monaghan_viscosity",
    "cheapest_dissipation",
    "CheapestRow",
    "spurious_damping",
    "SpuriousDamping",
    "decrement_coefficient",
]

#: the dissipation models, by name
MODELS = tuple(f"viscosity:{v}" for v in VISCOSITIES if v and v != "monaghan") + ("monaghan", "delta-sph")
#: the base formulation every model is added to (weakly compressible, no background pressure)
BASE = dict(density="continuity", pressure="difference", background=0.0)


def _check_model(model):
    if model not in MODELS:
        raise UnknownNameError("dissipation model", model, MODELS)
    return model


def calibrated_wave(model, kernel, nu, hs=0.5, eps=0.01):
    """The :class:`~symsph.analysis.sound.Wave` of ``model`` calibrated to viscosity ``nu``
    (in ``c h``) on the base formulation (continuity density, difference pressure)."""
    from .sound import wave

    _check_model(model)
    nu = validate.real(nu, "nu", lo=0, hi=1e6)
    if not nu > 0:
        raise DomainError("nu must be positive: the models are calibrated to a viscosity")
    if model.startswith("viscosity:"):
        return wave(kernel=kernel, viscosity=model.split(":", 1)[1], nu=nu, **BASE)
    if model == "delta-sph":
        w = wave(kernel=kernel, diffusion=nu, **BASE)
        reference = wave(kernel=kernel, viscosity="brookshaw", nu=nu, **BASE)
        if sp.expand(w.exact_polynomial.as_expr() - reference.exact_polynomial.as_expr()) != 0:
            raise SchemeError(
                "delta-SPH's continuum relation differs from viscous acoustics: it cannot be calibrated to a viscosity"
            )
        return w
    unit = wave(kernel=kernel, viscosity="monaghan", alpha=1.0, hs=hs, eps=eps, **BASE)
    nu_one = float(unit.nu_pde)
    return wave(kernel=kernel, viscosity="monaghan", alpha=nu / nu_one, hs=hs, eps=eps, **BASE)


def _units(units):
    return validate.choice(units, "units", ("support", "code"))


def monaghan_viscosity(kernel, alpha=1.0, hs=0.5, eps=0.01, units="support"):
    """The kinematic viscosity Monaghan's artificial viscosity with ``alpha`` acts as on long
    sound waves (derived from its linearised lattice sums, not the textbook
    ``alpha c h/(2(d+2))``): a ``float`` in ``c h`` (``units="support"``, ``h`` symsph's
    support radius) or in ``c h_code`` (``units="code"``, ``h_code = hs h`` the code's
    smoothing length).

    >>> nu = monaghan_viscosity("wendland_c4", alpha=1.0, units="code")
    >>> round(nu, 4)
    0.243
    """
    from .sound import wave

    units = _units(units)
    alpha = validate.real(alpha, "alpha", lo=0, hi=1e6)
    unit = wave(kernel=kernel, viscosity="monaghan", alpha=1.0, hs=hs, eps=eps, **BASE)
    nu = alpha * float(unit.nu_pde)
    return nu if units == "support" else nu / float(hs)


def monaghan_alpha(kernel, nu, hs=0.5, eps=0.01, units="support"):
    """Monaghan's ``alpha`` that damps long sound waves like the viscosity ``nu`` (in ``c h``,
    or in ``c h_code`` with ``units="code"``): the inverse of :func:`monaghan_viscosity`, a
    ``float``.

    >>> alpha = monaghan_alpha("wendland_c4", nu=0.01)
    >>> abs(monaghan_viscosity("wendland_c4", alpha) - 0.01) < 1e-15
    True
    """
    units = _units(units)
    nu = validate.real(nu, "nu", lo=0, hi=1e6)
    return nu / monaghan_viscosity(kernel, 1.0, hs=hs, eps=eps, units=units)


@dataclass(frozen=True)
class CheapestRow:
    """One (model, kernel) answer of :func:`cheapest_dissipation` (plain data).

    ``N = h/dx`` is the smallest integer from which ``|B| <= target`` holds on every finer
    integer lattice, searched in each residue class of the lattice error separately
    (:func:`symsph.analysis.resolution.smallest_resolution`); ``None`` when the target is
    not reached, with ``reason`` saying why (the continuum error alone exceeds it, or a
    residue class still fails at ``searched_up_to``).  ``N_by_residue``: the same per
    class; ``also_passing``: coarser lattices that meet the target although a finer one
    does not.  ``neighbours = 2 N - 1`` inside the support; ``B``, ``phase_error`` at that
    ``N``; ``stable``: the certified lattice verdict there; ``coefficient``: the calibrated
    ``alpha`` of the artificial viscosity, else ``nu`` (or ``D``); ``refused``: why the
    model cannot be analysed with this kernel (the other fields ``None``)."""

    model: str
    kernel: str
    K: float
    target: float
    N: int | None
    neighbours: int | None
    B: float | None
    phase_error: float | None
    stable: bool | None
    coefficient: float | None
    refused: str | None = None
    N_by_residue: dict = field(default_factory=dict)
    also_passing: tuple = ()
    searched_up_to: int | None = None
    reason: str | None = None

    def to_dict(self):
        out = dict(self.__dict__)
        out["N_by_residue"] = {str(r): n for r, n in self.N_by_residue.items()}
        out["also_passing"] = list(self.also_passing)
        return out

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("CheapestRow.as_record()", "CheapestRow.to_dict()")
        return self.to_dict()


def _continuum_damping_error(w, Kv):
    exact = complex(w.exact(Kv))
    return complex(w.continuum_omega(Kv)).imag / exact.imag - 1


def cheapest_dissipation(K, target, nu, kernels, models=MODELS, N_max=200):
    """``[CheapestRow]`` sorted by neighbours (unreached last), for every model and kernel.

    ``N_max`` is where the search starts; it is extended (up to
    :data:`symsph.analysis.resolution.N_LIMIT`) until every residue class of the lattice
    error has settled, so no answer is the search limit."""
    from .resolution import smallest_resolution

    Kv = float(validate.wavelength(K))
    target = validate.real(target, "target", lo=0, hi=1)
    if not 0 < target < 1:
        raise DomainError(f"target must lie in (0, 1), got {target!r}")
    N_max = validate.integer(N_max, "N_max", lo=1, hi=100_000)
    rows = []
    for model in models:
        for kern in kernels:
            try:
                w = calibrated_wave(model, kern, nu)
            except SchemeError as err:  # e.g. artificial viscosity with a Gaussian: no closed form
                rows.append(CheapestRow(model, kern, Kv, target, None, None, None, None, None, None, str(err)))
                continue
            coefficient = float(w.values[sy.alpha]) if model == "monaghan" else float(nu)
            found = smallest_resolution(
                lambda N: np.abs(w.damping_error(np.full(N.shape, Kv), 1.0 / N)),
                target,
                modulus=w.residue_modulus,
                floor=abs(_continuum_damping_error(w, Kv)),
                N_min=math.ceil(2.0 / Kv),
                start=N_max,
            )
            extra = dict(
                N_by_residue=found.N_by_residue,
                also_passing=found.also_passing,
                searched_up_to=found.searched_up_to,
                reason=found.reason,
            )
            if found.N is None:
                rows.append(
                    CheapestRow(model, w.kernel.name, Kv, target, None, None, None, None, None, coefficient, **extra)
                )
                continue
            N = found.N
            ph = 1.0 / N
            rows.append(
                CheapestRow(
                    model,
                    w.kernel.name,
                    Kv,
                    target,
                    N,
                    2 * N - 1,
                    float(w.damping_error(Kv, ph)),
                    float(w.phase_speed_error(Kv, ph)),
                    w.lattice_stability(ph).verdict == "stable",
                    coefficient,
                    **extra,
                )
            )
    return sorted(
        rows, key=lambda r: (r.refused is not None, r.neighbours is None, r.neighbours or 0, r.model, r.kernel)
    )


@dataclass(frozen=True)
class SpuriousDamping:
    """The damping a shock-capturing term puts on a sound wave that should not be damped
    (plain data): ``decrement[i][j]`` = ``-2 pi Im omega / Re omega`` (amplitude lost per
    period, logarithmic) at ``K[j]`` and ``phi[i]``; ``nu_eff`` the term's long-wave
    viscosity in ``c h`` and ``limit[j] = 2 pi^2 nu_eff / K[j]``, the decrement of its
    continuum limit as ``K -> oo``."""

    model: str
    kernel: str
    strength: float
    nu_eff: float
    K: tuple
    phi: tuple
    decrement: tuple
    limit: tuple

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("SpuriousDamping.as_record()", "SpuriousDamping.to_dict()")
        return self.to_dict()

    def to_dict(self):
        return {
            k: (list(map(list, v)) if k == "decrement" else (list(v) if isinstance(v, tuple) else v))
            for k, v in self.__dict__.items()
        }


def decrement_coefficient(w):
    """``C`` with decrement ``-> C / K`` as ``K -> oo`` in the continuum: ``2 pi^2 nu_eff``
    (``Im Omega -> -nu_eff k / 2``: the viscous root's leading damping)."""
    return 2 * math.pi**2 * float(w.nu_pde + w.D_pde)


#: the shock-capturing terms of :func:`spurious_damping`
SHOCK_CAPTURING = ("monaghan", "delta-sph", "antuono-delta-sph")


def spurious_damping(model, kernel, strength, K_values, phi_values, hs=0.5, eps=0.01):
    """:class:`SpuriousDamping` of ``"monaghan"`` (``strength = alpha``), ``"delta-sph"``
    (``strength = delta``, ``D = delta hs c``) or ``"antuono-delta-sph"`` (Antuono et al.'s
    renormalised form, the same ``D``; not a viscosity: its long-wave limit vanishes, so
    ``nu_eff = 0`` and its decrement falls faster than ``1/K``) on the base formulation."""
    from .sound import wave

    if model not in SHOCK_CAPTURING:
        raise UnknownNameError("shock-capturing model", model, SHOCK_CAPTURING)
    strength = validate.real(strength, "strength", lo=0, hi=1e6)
    if not strength > 0:
        raise DomainError("strength must be positive")
    if model == "monaghan":
        w = wave(kernel=kernel, viscosity="monaghan", alpha=strength, hs=hs, eps=eps, **BASE)
    elif model == "antuono-delta-sph":
        w = wave(kernel=kernel, diffusion=strength * hs, delta_sph="antuono", **BASE)
    else:
        w = wave(kernel=kernel, diffusion=strength * hs, **BASE)
    Ks = [float(validate.wavelength(v)) for v in np.atleast_1d(K_values)]
    phis = [float(validate.spacing(v)) for v in np.atleast_1d(phi_values)]
    rows = []
    for ph in phis:
        Kr = np.array([Kv for Kv in Ks if Kv >= 2 * ph])
        om = np.atleast_1d(w.omega(Kr, np.full_like(Kr, ph))) if Kr.size else np.array([])
        values = dict(zip(Kr.tolist(), (-2 * math.pi * om.imag / om.real).tolist()))
        rows.append(tuple(values.get(Kv) for Kv in Ks))
    C = decrement_coefficient(w)
    return SpuriousDamping(
        model,
        w.kernel.name,
        strength,
        float(w.nu_pde + w.D_pde),
        tuple(Ks),
        tuple(phis),
        tuple(rows),
        tuple(C / Kv for Kv in Ks),
    )
