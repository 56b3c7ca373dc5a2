r"""Advice in a code's own units: one equation, one kernel, one ``h/dx``, one wave.

:func:`advise` answers the question an SPH code's user brings: with this code's equation,
kernel class and ``hdx = h_code/dx``, how wrong is the operator on a wave ``wavelength``
particle spacings long, how does that error shrink, is the operator stable, what explicit
time step does it allow, and what reaches a target error for less?

* ``B = M - 1`` of the code's operator, split into the **continuum part** (the ``phi -> 0``
  limit at this ``K = lambda/h``: it depends on ``lambda/h`` only) and the **lattice part**
  (the rest: it depends on where the particles sit).
* The derived orders: the lattice part falls like ``phi^p = (dx/h)^p`` at fixed ``lambda/h``
  (``p`` of this ``1/phi``'s residue class when ``1/phi = s h_code/dx`` is an integer, the
  generic order otherwise), the continuum part like ``(h/lambda)^q``.
* Stability at this spacing (certified sign of ``M`` over every resolvable wave), the least
  damped (or fastest growing) wave and ``M`` at the Nyquist wave ``2 dx``.
* ``dt_max = C_code h_code^2 / nu`` for an explicit method, with ``C_code = C s^2 / factor``
  (``C`` is symsph's coefficient in the support radius ``h = s h_code``); withheld (``None``)
  when the operator is unstable, since no time step is then stable.
* Alternatives: every (equation acting on the same field, kernel class, ``hdx`` on
  :data:`HDX_GRID`) of the same code that is stable and reaches ``target`` at this wave,
  cheapest first, one ``hdx`` (the cheapest) per equation and kernel.  Cost is neighbour
  evaluations per particle per unit time at the same ``dx`` and the same ``nu``:
  ``neighbours / dt_max = neighbours nu / (C_code hdx^2 dx^2)``, in units of ``nu/dx^2``
  (``neighbours`` counts each neighbour pass: twice for a gradient applied twice).  For a
  coefficient proportional to ``h`` (artificial viscosities, delta-SPH) the same ``nu`` at
  another ``hdx`` means rescaling the code's ``alpha`` or ``delta`` by the ratio of the ``hdx``.

>>> from symsph.analysis.advice import advise
>>> a = advise("pysph", "wc.viscosity.LaminarViscosity", "CubicSpline", 1.3, 20.0, alternatives=False)
>>> a.stable, round(a.B, 6), a.dt_coefficient is not None
(True, -0.005849, True)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..core.errors import DomainError
from ..core.values import deprecated
from ..core import validate
from ..core.integrators import method as check_method
from . import codes as _codes
from .dispersion import orders
from .stability import dt_coefficient, fastest_wave, stability_margin

__all__ = [
    "Advice",
    "Alternative",
    "advise",
    "SoundAdvice",
    "SoundAlternative",
    "advise_sound",
    "HDX_GRID",
    "neighbours",
    "format_advice",
    "format_sound_advice",
    "ALTERNATIVE_DT_SAMPLES",
]

#: the ``h_code/dx`` searched for alternatives: 1.0, 1.05, ..., 3.0 (the range SPH codes use)
HDX_GRID = tuple(round(1.0 + 0.05 * i, 2) for i in range(41))


def neighbours(radius_scale, hdx, passes=1):
    """Neighbour evaluations per particle per step on a 1D lattice: the neighbours inside
    the support (``|x| < s h_code``) times the neighbour passes of the operator (2 for a
    gradient applied twice).

    >>> neighbours(2, 1.3), neighbours(2, 1.5), neighbours(3, 1.0), neighbours(2, 1.3, passes=2)
    (4, 4, 4, 8)
    """
    n = float(radius_scale) * hdx
    inside = math.ceil(n - 1e-9) - 1  # j dx < n dx; a particle on the edge has W = 0
    return 2 * max(inside, 0) * passes


def _passes(op):
    return len(op.scheme.operator.chain)


@dataclass(frozen=True)
class Alternative:
    """A (equation, kernel, ``hdx``) that is stable and reaches the target at the wave."""

    equation: str
    kernel: str
    hdx: float
    B: float
    neighbours: int  # neighbour evaluations per particle per step
    dt_coefficient: float
    cost: float  # neighbours / dt_max, in nu / dx^2
    cost_ratio: float | None  # cost over the advised configuration's (None if it is unstable)
    same_operator: tuple = ()  # other equations of the code with the same operator
    flags: tuple = ()  # what codes --check flags in it (offered only with allow_flagged)

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("Alternative.as_record()", "Alternative.to_dict()")
        return self.to_dict()

    def to_dict(self):
        return asdict(self) | {"same_operator": list(self.same_operator), "flags": list(self.flags)}


@dataclass(frozen=True)
class Advice:
    """What :func:`advise` found (plain data; :meth:`to_dict` for JSON)."""

    code: str
    equation: str
    kernel: str
    hdx: float
    wavelength: float  # in dx
    K: float  # lambda / h, h = the support radius
    phi: float  # dx / h
    M: float
    B: float
    continuum_part: float
    lattice_part: float
    order_phi: int | None
    order_phi_case: str
    order_K: int | None
    converges: bool
    unconditional: bool
    limit_bias: float  # B as phi -> 0 and then K -> oo (0 when the operator converges)
    stable: bool
    certified: bool
    worst_wavelength: float  # in dx: the most negative M (stable: the least damped wave)
    worst_M: float
    M_nyquist: float
    method: str
    dt_coefficient: float | None  # C_code in dt_max = C_code h_code^2 / nu
    neighbours: int
    cost: float | None
    target: float
    alternatives: tuple = ()
    notes: tuple = field(default=())

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("Advice.as_record()", "Advice.to_dict()")
        return self.to_dict()

    def to_dict(self):
        return _record(self)


def _record(advice):
    """An advice as JSON-ready plain data (alternatives as records, notes as a list)."""
    rec = asdict(advice)
    rec["alternatives"] = [a.to_dict() for a in advice.alternatives]
    rec["notes"] = list(advice.notes)
    return rec


def _lattice_N(radius_scale, hdx):
    """``1/phi = s hdx`` when it is an integer (the residue orders apply), else ``None``."""
    n = float(radius_scale) * hdx
    return round(n) if abs(n - round(n)) < 1e-9 else None


def _order_case(o, radius_scale, hdx):
    N = _lattice_N(radius_scale, hdx)
    if N is not None:
        r = N % o.residue_modulus
        order = o.order_phi_by_residue.get(r) if o.order_phi_by_residue else o.order_phi
        case = f"1/phi = {N} (integer)" + (f", residue {r} mod {o.residue_modulus}" if o.residue_modulus > 1 else "")
        return order, case
    return o.order_phi_generic, f"1/phi = {float(radius_scale) * hdx:g} (not an integer: the generic order)"


def _multipliers(op, wavelength, hdx_values):
    """The code's ``B`` at ``wavelength`` for each ``hdx`` (float evaluator, vectorised)."""
    phis = 1.0 / (float(op.radius_scale) * np.asarray(hdx_values, dtype=float))
    B = np.asarray(op.dispersion.error(wavelength * phis, phis), dtype=float)
    return op.factor * (1.0 + B) - 1.0 if op.factor != 1 else B


def _stable_dt(op, phi_value, method):
    """``(stable, certified, C_code or None)`` of one operator at one spacing."""
    if op.factor <= 0:
        return False, True, None
    margin = stability_margin(op.scheme, op.kernel, phi_value)
    if margin.M_min < 0:
        return False, margin.certified, None
    C = dt_coefficient(op.scheme, op.kernel, phi_value, method)
    return True, margin.certified, C * float(op.radius_scale) ** 2 / op.factor


def _cost(n, C_code, hdx):
    return math.inf if not C_code else n / (C_code * hdx**2)


def _alternatives(op, wavelength, target, method, current_cost, params, count, progress, allow_flagged=False):
    entry = _codes.code(op.code)
    # equations on the same field; the advised equation keeps the user's parameters, the
    # others their defaults (the parameters that only set nu take a placeholder: M does not see them)
    groups = {}
    for name, eq in entry.equations.items():
        if eq.acts_on != op.acts_on:
            continue
        values = dict(params) if name == op.equation else {}
        if name != op.equation and ("h" in eq.required or any(_codes._factor_takes(eq, r) for r in eq.required)):
            continue  # its M depends on a length unit or a mass the user has not given
        values.update({r: 1.0 for r in eq.required if r not in values})
        probe = _codes.operator(op.code, name, op.kernel_name, op.hdx, **values)
        groups.setdefault((probe.scheme.name, probe.factor), []).append((name, values))
    kernels = {}
    for kname, ck in entry.kernels.items():
        kernels.setdefault(repr(ck.symsph), kname)  # one class per kernel (aliases dropped)
    blocks = [(members, kname) for members in groups.values() for kname in kernels.values()]
    found = []
    for i, (members, kname) in enumerate(blocks, 1):
        name, values = members[0]
        if progress:
            progress(f"[{i}/{len(blocks)}] {name.split('.')[-1]} x {kname}")
        rs = entry.kernels[kname].radius_scale
        grid = [x for x in HDX_GRID if 1.0 / (float(rs) * x) <= 1]
        probe = _codes.operator(op.code, name, kname, grid[0], **values)
        B = _multipliers(probe, wavelength, grid)
        candidates = []
        for x, b in zip(grid, B):
            if not abs(b) <= target:
                continue
            cand = _codes.operator(op.code, name, kname, x, **values)
            if (cand.scheme.name, cand.factor, cand.kernel, x) == (op.scheme.name, op.factor, op.kernel, op.hdx):
                continue  # the advised configuration itself (under another name)
            n = neighbours(rs, x, _passes(cand))
            stable, _, C_code = _stable_dt(cand, cand.phi, method)
            if stable:
                candidates.append((_cost(n, C_code, x), x, float(b), n, C_code, cand))
        # the cheapest one that codes --check does not flag (flags are derived per operator;
        # with allow_flagged the cheapest of all, its flags in the row)
        for cost, x, b, n, C_code, cand in sorted(candidates, key=lambda c: (c[0], c[1])):
            flags = tuple(dict.fromkeys(f.kind for f in _codes.operator_findings(cand) if f.kind in _codes.FLAGS))
            if flags and not allow_flagged:
                continue
            found.append(
                Alternative(
                    name,
                    kname,
                    x,
                    b,
                    n,
                    C_code,
                    cost,
                    None if current_cost is None else cost / current_cost,
                    tuple(m for m, _ in members[1:]),
                    flags,
                )
            )
            break
    found.sort(key=lambda a: a.cost)
    cheaper = [a for a in found if current_cost is None or a.cost <= current_cost]
    return tuple((cheaper or found)[:count])


def _wavelength_over_dx(value, old):
    if old is not None:
        deprecated(
            "advise(..., wavelength=)", "advise(..., wavelength_over_dx=) (lambda/dx, particle spacings)", stacklevel=4
        )
        if value is not None:
            raise DomainError("give wavelength_over_dx only (wavelength is its deprecated name)")
        value = old
    if value is None:
        raise DomainError("wavelength_over_dx (the wave's length in particle spacings, >= 2) is required")
    return validate.real(value, "wavelength_over_dx", lo=2.0)


def advise(
    code,
    equation,
    kernel,
    hdx,
    wavelength_over_dx=None,
    target=None,
    method="rk4",
    params=None,
    alternatives=True,
    count=5,
    progress=None,
    allow_flagged=False,
    wavelength=None,
):
    """:class:`Advice` for ``code``'s ``equation`` (full path or unambiguous last parts) with
    the code's kernel class ``kernel`` at ``hdx = h_code/dx`` on a wave ``wavelength_over_dx``
    particle spacings long (``lambda/dx``, at least 2; ``wavelength=`` is its deprecated name).
    ``target``: the ``|B|`` the alternatives must reach (default: this
    configuration's own ``|B|``, i.e. at least as accurate); ``method``: euler, rk2 or rk4;
    ``params``: the equation's constructor arguments; ``progress(message)`` is called
    per (equation, kernel) searched.  Alternatives that ``codes --check`` flags
    (:data:`symsph.codes.FLAGS`: an undamped ``2 dx`` wave, anti-diffusive, length-unit
    dependent, unstable) are left out unless ``allow_flagged``, and then carry their
    ``flags``."""
    equation = _codes.resolve_equation(code, equation)
    params = dict(params or {})
    check_method(method)
    wl = _wavelength_over_dx(wavelength_over_dx, wavelength)
    if target is not None:
        target = validate.real(target, "target", lo=0, lo_open=True)
    eq = _codes.code(code).equations[equation]
    values = dict(params)
    # nu etc. only say what M divides by; h (the length unit of a scale-dependent term) and a
    # parameter the factor takes (Shadloo's m) change M: those the user must give
    values.update({r: 1.0 for r in eq.required if r not in values and r != "h" and not _codes._factor_takes(eq, r)})
    op = _codes.operator(code, equation, kernel, hdx, **values)
    ph = op.phi
    K = wl * ph
    d = op.dispersion
    f = op.factor
    B_scheme = float(d.error(K, ph))
    continuum = float(d.continuum_error(K))
    M = f * (1.0 + B_scheme)
    B = M - 1.0 if f != 1 else B_scheme
    o = orders(op.scheme, op.kernel)
    order_phi, case = _order_case(o, op.radius_scale, op.hdx)
    converges = bool(o.converges) and f == 1
    b0 = 0.0 if o.converges else float(o.continuum_bias)
    bias = float(f * (1 + b0) - 1)
    stable, certified, C_code = _stable_dt(op, ph, method)
    if f > 0:
        margin = stability_margin(op.scheme, op.kernel, ph)
        worst_K, worst_M = margin.K_at_min, f * margin.M_min
    else:
        _, worst_K = fastest_wave(op.scheme, op.kernel, ph)
        worst_M = f * float(d.multiplier(min(worst_K, 1e8), ph))
    M_nyq = f * float(d.multiplier(2 * ph, ph))
    n = neighbours(op.radius_scale, op.hdx, _passes(op))
    cost = _cost(n, C_code, op.hdx) if stable else None
    if target is None:
        target = abs(B)
    alts = _alternatives(op, wl, target, method, cost, params, count, progress, allow_flagged) if alternatives else ()
    return Advice(
        code,
        equation,
        kernel,
        op.hdx,
        wl,
        K,
        ph,
        M,
        B,
        f * continuum + (f - 1),
        f * (B_scheme - continuum),
        order_phi,
        case,
        o.order_K if converges else None,
        converges,
        bool(o.unconditional) and f == 1,
        bias,
        stable,
        certified,
        worst_K / ph,
        worst_M,
        M_nyq,
        method,
        C_code,
        n,
        cost,
        target,
        alts,
        op.notes,
    )


def format_advice(a):
    """The text ``symsph advise`` prints."""
    lines = [
        f"{a.code} {a.equation} with {a.kernel}, h/dx = {a.hdx:g}, wavelength {a.wavelength:g} dx "
        f"(symsph: K = lambda/h = {a.K:.6g}, phi = dx/h = {a.phi:.6g}, h = support radius)",
        f"  multiplier M = {a.M:.10g}: damping error B = M - 1 = {a.B:.4e}",
        f"    continuum part (phi -> 0 at this lambda/h) {a.continuum_part:.4e}, lattice part {a.lattice_part:.4e}",
    ]
    if a.converges:
        op = "not derived" if a.order_phi is None else f"(dx/h)^{a.order_phi}"
        lines.append(
            f"  orders: lattice part ~ {op} [{a.order_phi_case}]; continuum part ~ (h/lambda)^{a.order_K}"
            + ("" if a.unconditional else " (conditional: phi must fall faster than 1/K)")
        )
    else:
        lines.append(f"  does not converge: B -> {a.limit_bias:.4g} as dx/h -> 0 and then lambda/h -> oo")
    if a.stable:
        lines.append(
            f"  stable at this spacing{'' if a.certified else ' (not certified)'}: smallest M on the wave "
            f"{a.worst_wavelength:.4g} dx (M = {a.worst_M:.4g}); shortest wave 2 dx has M = {a.M_nyquist:.4g}"
        )
        lines.append(
            f"  {a.method}: dt_max = {a.dt_coefficient:.4g} h^2/nu (h = the code's h); "
            f"{a.neighbours} neighbours, cost {a.cost:.4g} nu/dx^2 per particle"
        )
    else:
        lines.append(
            f"  UNSTABLE at this spacing: the wave {a.worst_wavelength:.4g} dx has M = {a.worst_M:.4g} "
            "(grows); no time step is stable"
        )
    if a.alternatives:
        lines.append(f"  reaching |B| <= {a.target:.3g} at this wave, cheapest first:")
        for alt in a.alternatives:
            ratio = "" if alt.cost_ratio is None else f" ({alt.cost_ratio:.3g}x the cost)"
            flags = f" [flagged: {', '.join(alt.flags)}]" if alt.flags else ""
            lines.append(
                f"    {alt.equation} with {alt.kernel}, h/dx = {alt.hdx:g}: B = {alt.B:.3e}, "
                f"dt_max = {alt.dt_coefficient:.4g} h^2/nu, {alt.neighbours} neighbours{ratio}{flags}"
            )
    else:
        lines.append(
            f"  no stable alternative on h/dx = {HDX_GRID[0]:g} ... {HDX_GRID[-1]:g} reaches |B| <= {a.target:.3g}"
        )
    for note in a.notes:
        lines.append(f"  note: {note}")
    return "\n".join(lines)


# ---- sound waves ------------------------------------------------------------------------------

#: samples of the dense k dx scan that screens the alternatives' dt_max (each kernel's winner,
#: and the advised configuration, use the full 2000)
ALTERNATIVE_DT_SAMPLES = 500


@dataclass(frozen=True)
class SoundAlternative:
    """A (kernel, ``hdx``) with which a code's sound equations are stable and reach the target."""

    form: str
    kernel: str
    hdx: float
    phase_error: float
    damping_error: float | None
    neighbours: int
    dt_coefficient: float  # dt_max = dt_coefficient h_code / c
    cost: float  # neighbours / dt_max, in c / dx
    cost_ratio: float | None

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("SoundAlternative.as_record()", "SoundAlternative.to_dict()")
        return self.to_dict()

    def to_dict(self):
        return asdict(self)


@dataclass(frozen=True)
class SoundAdvice:
    """What :func:`advise_sound` found (plain data; :meth:`to_dict` for JSON)."""

    code: str
    form: str
    kernel: str
    hdx: float
    wavelength: float
    K: float
    phi: float
    omega_re: float  # omega / (c k) of the forward wave
    omega_im: float
    phase_error: float  # Re omega / Re omega_exact - 1
    damping_error: float | None  # Im omega / Im omega_exact - 1 (None: the exact wave is undamped)
    continuum_phase_error: float  # the phi -> 0 limit at this K
    lattice_phase_error: float
    order_phi_phase: int | None
    order_phi_damping: int | None
    order_phi_case: str
    order_K_phase: int | None
    order_K_damping: int | None
    stable: bool
    verdict: str  # the certified lattice verdict at this spacing
    max_growth: float  # max Im(omega) h/c over resolvable waves (0 when stable)
    growth_wavelength: float | None  # in dx (None: nothing grows)
    method: str
    dt_coefficient: float | None  # C_code in dt_max = C_code h_code / c (None: unstable)
    neighbours: int
    cost: float | None
    target: float
    alternatives: tuple = ()
    notes: tuple = field(default=())

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("SoundAdvice.as_record()", "SoundAdvice.to_dict()")
        return self.to_dict()

    def to_dict(self):
        return _record(self)


def _sound_orders(o, radius_scale, hdx):
    N = _lattice_N(radius_scale, hdx)
    if N is not None:
        r_phase = N % max(len(o.order_phi_phase_by_residue or {0: 0}), 1)
        phase = (o.order_phi_phase_by_residue or {}).get(r_phase, o.order_phi_phase)
        damping = (o.order_phi_damping_by_residue or {}).get(r_phase, o.order_phi_damping)
        return phase, damping, f"1/phi = {N} (integer)"
    return (
        o.order_phi_generic,
        o.order_phi_generic,
        f"1/phi = {float(radius_scale) * hdx:g} (not an integer: the generic order)",
    )


def _sound_stable_dt(s, method, samples):
    w, ph = s.wave, s.phi
    verdict = w.lattice_stability(ph).verdict
    growth, K_g = w.max_growth(ph)
    stable = verdict == "stable" and growth <= 0
    C = w.dt_max(ph, method, samples=samples) * float(s.radius_scale) if stable else None
    return stable, verdict, growth, K_g, C


def advise_sound(
    code,
    form,
    kernel,
    hdx,
    wavelength_over_dx=None,
    target=None,
    method="rk4",
    params=None,
    alternatives=True,
    count=5,
    progress=None,
    wavelength=None,
):
    """:class:`SoundAdvice` for a code's sound-wave equations ``form``
    (:data:`symsph.analysis.codes.SOUND_FORMS`) with its kernel class at ``hdx`` on a wave
    ``wavelength_over_dx`` spacings long (``lambda/dx``; ``wavelength=`` is deprecated).
    ``target``: the ``|phase error|`` the alternatives must
    reach (default: this configuration's); alternatives are the code's kernels for this form
    on :data:`HDX_GRID`, stable (certified verdict and no growing mode) and reaching the
    target, cheapest first, one ``hdx`` per kernel.  Cost: neighbours per particle over
    ``dt_max`` (``c/dx`` units); the candidates are screened with a
    :data:`ALTERNATIVE_DT_SAMPLES`-sample scan, each kernel's cheapest recomputed with 2000."""
    check_method(method)
    wl = _wavelength_over_dx(wavelength_over_dx, wavelength)
    if target is not None:
        target = validate.real(target, "target", lo=0, lo_open=True)
    params = dict(params or {})
    s = _codes.sound(code, form, kernel, hdx, **params)
    w, ph = s.wave, s.phi
    K = wl * ph
    omega = complex(w.omega(K, ph))
    phase = float(w.phase_speed_error(K, ph))
    damping = float(w.damping_error(K, ph)) if w.dissipative else None
    exact = complex(w.exact(K))
    continuum = complex(w.continuum_omega(K)).real / exact.real - 1
    o = w.orders
    op_phase, op_damping, case = _sound_orders(o, s.radius_scale, s.hdx)
    stable, verdict, growth, K_g, C_code = _sound_stable_dt(s, method, 2000)
    n = neighbours(s.radius_scale, s.hdx)
    cost = n / (C_code * s.hdx) if stable and C_code else None
    if target is None:
        target = abs(phase)
    alts = _sound_alternatives(s, wl, target, method, cost, params, count, progress) if alternatives else ()
    return SoundAdvice(
        code,
        form,
        kernel,
        s.hdx,
        wl,
        K,
        ph,
        omega.real,
        omega.imag,
        phase,
        damping,
        continuum,
        phase - continuum,
        op_phase,
        op_damping if w.dissipative else None,
        case,
        o.order_K_phase,
        o.order_K_damping if w.dissipative else None,
        stable,
        verdict,
        growth,
        None if K_g is None else K_g / ph,
        method,
        C_code,
        n,
        cost,
        target,
        alts,
        s.notes,
    )


def _sound_alternatives(s, wavelength, target, method, current_cost, params, count, progress):
    entry = _codes.code(s.code)
    form = _codes.SOUND_FORMS[s.code][s.form]
    kernels = {}
    for kname, ck in entry.kernels.items():
        if form.kernels is None or kname in form.kernels:
            kernels.setdefault(repr(ck.symsph), kname)
    found = []
    names = list(kernels.values())
    for i, kname in enumerate(names, 1):
        if progress:
            progress(f"[{i}/{len(names)}] {s.form} x {kname}")
        rs = float(entry.kernels[kname].radius_scale)
        grid = [x for x in HDX_GRID if 1.0 / (rs * x) <= 1]
        probe = _codes.sound(s.code, s.form, kname, grid[0], **params)
        phis = 1.0 / (rs * np.asarray(grid))
        errors = np.asarray(probe.wave.phase_speed_error(wavelength * phis, phis), dtype=float)
        best = None
        for x, err in zip(grid, errors):
            if not abs(err) <= target or (kname == s.kernel_name and x == s.hdx):
                continue
            cand = _codes.sound(s.code, s.form, kname, x, **params)
            stable, _, _, _, C_code = _sound_stable_dt(cand, method, ALTERNATIVE_DT_SAMPLES)
            if not stable or not C_code:
                continue
            n = neighbours(rs, x)
            cost = n / (C_code * x)
            if best is None or cost < best.cost:
                K, ph = cand.K_phi(wavelength)
                damping = float(cand.wave.damping_error(K, ph)) if cand.wave.dissipative else None
                best = SoundAlternative(
                    s.form,
                    kname,
                    x,
                    float(err),
                    damping,
                    n,
                    C_code,
                    cost,
                    None if current_cost is None else cost / current_cost,
                )
        if best is not None:
            # the winner's time step from the full scan (the screening used a coarser one)
            cand = _codes.sound(s.code, s.form, kname, best.hdx, **params)
            stable, _, _, _, C_code = _sound_stable_dt(cand, method, 2000)
            if stable and C_code:
                cost = best.neighbours / (C_code * best.hdx)
                found.append(
                    dataclasses.replace(
                        best,
                        dt_coefficient=C_code,
                        cost=cost,
                        cost_ratio=None if current_cost is None else cost / current_cost,
                    )
                )
    found.sort(key=lambda a: a.cost)
    cheaper = [a for a in found if current_cost is None or a.cost <= current_cost]
    return tuple((cheaper or found)[:count])


def format_sound_advice(a):
    """The text ``symsph advise --sound`` prints."""
    lines = [
        f"{a.code} {a.form} with {a.kernel}, h/dx = {a.hdx:g}, wavelength {a.wavelength:g} dx "
        f"(symsph: K = {a.K:.6g}, phi = {a.phi:.6g}, h = support radius; c = 1)",
        f"  omega/(c k) = {a.omega_re:.10g} {a.omega_im:+.4e}i: phase-speed error {a.phase_error:.4e}"
        + ("" if a.damping_error is None else f", damping error {a.damping_error:.4e}"),
        f"    phase: continuum part (phi -> 0 at this lambda/h) {a.continuum_phase_error:.4e}, lattice part "
        f"{a.lattice_phase_error:.4e}",
    ]
    op = "not derived" if a.order_phi_phase is None else f"(dx/h)^{a.order_phi_phase}"
    ok = "not derived" if a.order_K_phase is None else f"(h/lambda)^{a.order_K_phase}"
    lines.append(f"  orders of the phase error: lattice part ~ {op} [{a.order_phi_case}], continuum part ~ {ok}")
    if a.stable:
        lines.append(
            f"  stable at this spacing (certified: {a.verdict}); {a.method}: dt_max = {a.dt_coefficient:.4g} "
            f"h/c (h = the code's h); {a.neighbours} neighbours, cost {a.cost:.4g} c/dx per particle"
        )
    else:
        lines.append(
            f"  UNSTABLE at this spacing (certified: {a.verdict}): growth rate {a.max_growth:.3g} c/h on the "
            f"{a.growth_wavelength:.4g} dx wave; no time step is stable"
        )
    if a.alternatives:
        lines.append(f"  reaching |phase error| <= {a.target:.3g} at this wave, cheapest first:")
        for alt in a.alternatives:
            ratio = "" if alt.cost_ratio is None else f" ({alt.cost_ratio:.3g}x the cost)"
            lines.append(
                f"    {alt.kernel}, h/dx = {alt.hdx:g}: phase error {alt.phase_error:.3e}, "
                f"dt_max = {alt.dt_coefficient:.4g} h/c, {alt.neighbours} neighbours{ratio}"
            )
    else:
        lines.append(
            f"  no stable alternative on h/dx = {HDX_GRID[0]:g} ... {HDX_GRID[-1]:g} reaches "
            f"|phase error| <= {a.target:.3g}"
        )
    for note in a.notes:
        lines.append(f"  note: {note}")
    return "\n".join(lines)
