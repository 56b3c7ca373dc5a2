r"""Sound waves on the SPH lattice: phase speed and damping of every formulation.

:func:`wave` builds, for one kernel and one declared compressible SPH system
(:mod:`symsph.definitions.systems`), the exact dispersion relation derived by
:mod:`symsph.derivation.linearise`: a monic polynomial ``P(Omega)`` in
``Omega = omega/(c k)`` whose coefficients are polynomials in *blocks*, real lattice
sums ``Z_i(K, phi)``.  Each block is normalised by its continuum long-wave limit,
``Z_i = c_i k^{n_i} Y_i`` with ``Y_i -> 1`` (``c_i``, ``n_i`` exact, from the kernel's
moments), and ``Y_i`` and ``b_i = Y_i - 1`` come from the float evaluators of
:mod:`symsph.numeric.evaluator` without cancellation.  The exact relation ``P_0`` is the
continuum PDE's (linear acoustics with viscosity ``nu`` and density diffusion ``D``;
the artificial viscosity's ``nu`` is its own long-wave limit, derived).

Roots: ``P = P_0 + dP`` with ``dP`` expanded symbolically in the ``b_i`` (no constant
left to cancel), so the forward root is ``Omega_0 (1 + e)`` with ``e`` from Newton's
method on ``sum_n a0_n Omega_0^n ((1 + e)^n - 1) + sum_n da_n Omega_0^n (1 + e)^n = 0``:
the phase-speed and damping errors carry no cancellation beyond the rounding of
``Omega_0`` itself (exact for inviscid systems, ``Omega_0 = 1``).

Backgrounds: summation systems are linearised about the lattice's own summation density
``rho_hat = phi sum_j w(j phi)`` (``m = dx``), continuity systems about ``rho_0 = 1``;
``P_bg = background * rho_bg c^2``.  Units ``c = 1``, support radius ``h = 1``.

>>> from symsph import sound
>>> w = sound.wave("summation/difference", "wendland_c4")
>>> abs(complex(w.omega(40.0, 0.1)) - 1) < 1e-2
True
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import mpmath
import numpy as np
import sympy as sp

from ..core import cache, validate
from ..core.errors import DomainError, SchemeError, UnknownNameError
from ..core.settings import Memo
from ..core.values import concise_repr, deprecated, python_value
from ..core.symbols import K, kappa, q
from ..core.symbols import phi as phi_sym
from ..definitions import systems as sy
from ..definitions.kernels import kernel as get_kernel
from ..derivation import asymptotics
from ..derivation.linearise import Omega, k, linearise, pde_polynomial
from ..numeric.evaluator import Evaluator
from ..numeric.reference import ReferenceEvaluator
from .dispersion import EVALUATOR_DEPEND
from .sound_stability import continuum_stability, lattice_stability

__all__ = [
    "Wave",
    "wave",
    "NormalisedBlock",
    "SoundOrders",
    "SoundStability",
    "SOUND_DEPEND",
    "CATALOGUE",
    "STABILITY_SPACINGS",
    "catalogue_orders",
    "catalogue_stability",
    "catalogue_entry",
]

#: the modules whose code a block's evaluator depends on (its cache key)
SOUND_DEPEND = EVALUATOR_DEPEND + ("symsph.derivation.linearise", "symsph.definitions.systems", "symsph.analysis.sound")
_SERIES_ORDER = 8
_NEWTON_STEPS = 30
#: |Omega/Omega_0 - 1| up to which the root is refined in the e-form (see Wave._solve)
_E_FORM_LIMIT = 0.25


# ---- blocks ------------------------------------------------------------------------------


class NormalisedBlock:
    """A block with a kernel: ``Z = c k^n Y``, ``Y`` a lattice multiplier with ``Y -> 1``
    (``phi -> 0``, then ``K -> oo``).  ``c`` and ``n`` come from the exact continuum
    series of the block in ``kappa = k h``."""

    def __init__(self, block, kern):
        self.symbol = block.symbol
        self.origin = block.origin
        raw = asymptotics.concretise(block.multiplier, kern)
        self.order, self.coefficient = _leading_term(raw.sums[0], block.origin)
        # the normalisation goes into the prefactors, never into the radial functions: an
        # exact transcendental constant (atan, log from a regularised term's moments) inside
        # r(q) would swell every exact Taylor coefficient the evaluator builds
        scale = (K / (2 * sp.pi)) ** self.order / self.coefficient
        L0 = block.multiplier.symbols[0]
        S = sp.expand((raw.combination - L0) * scale)
        terms = tuple(dataclasses.replace(t, prefactor=sp.expand(t.prefactor * scale)) for t in raw.sums[0].terms)
        self.concrete = dataclasses.replace(
            raw, combination=S + L0, sums=(dataclasses.replace(raw.sums[0], terms=terms),)
        )
        F = block.multiplier.sums[0].integrand
        self.key = (sp.srepr(self.concrete.combination), sp.srepr(F), sp.srepr(scale), kern.name, kern.content_key)

    def continuum_mp(self, K_value):
        """``Y`` of the SPH continuum (``phi -> 0``) at ``K``, at the working precision:
        the lattice sum replaced by its integral (the Taylor series of the trigonometric
        factor on high-precision moments where ``k h`` is small, quadrature otherwise)."""
        Kv = mpmath.mpf(K_value)
        terms = self.concrete.sums[0].terms
        if all(t.nu * 2 * mpmath.pi / Kv <= 8 for t in terms):
            integral = sum((t.continuum_mp(Kv) for t in terms), mpmath.mpf(0))
        else:
            integral = mpmath.mpf(0)
            for lo, hi, expr in self.concrete.sums[0].integrand_pieces():
                if expr != 0:
                    f = sp.lambdify((q, K), expr, "mpmath")
                    integral += mpmath.quad(lambda x: f(x, Kv), [mpmath.mpf(lo.p) / lo.q, mpmath.mpf(hi.p) / hi.q])
        return self.reference._E(Kv, 0, integral)

    @property
    def evaluator(self):
        return cache.cached(
            "sound-block",
            self.key,
            lambda: Evaluator(self.concrete),
            depends=SOUND_DEPEND,
            label=f"evaluator:{self.origin}",
        )

    @functools.cached_property
    def reference(self):
        return ReferenceEvaluator(self.concrete)


def _leading_term(concrete_sum, origin):
    """``(n, c)``: the lowest nonzero term ``c kappa^n`` of the block's continuum limit."""
    series = sp.expand(concrete_sum.kappa_series(_SERIES_ORDER))
    by_power = {}
    for term in sp.Add.make_args(series):
        coeff, power = term.as_coeff_exponent(kappa)
        by_power[int(power)] = by_power.get(int(power), 0) + coeff
    for power in sorted(by_power):
        value = sp.expand(by_power[power])
        # exact (moments of rational integrands bring atan and log); zero is decided at 50 digits
        if value != 0 and abs(sp.N(value, 50)) > sp.Float(10) ** -45:
            return power, value
    raise SchemeError(
        f"block {origin} has no continuum limit up to kappa^{_SERIES_ORDER}: "
        "the term is a pure lattice artefact, which the sound analysis does not normalise"
    )


# ---- the wave --------------------------------------------------------------------------

_PARAMETER_NAMES = {sy.beta: "background", sy.nu: "nu", sy.alpha: "alpha", sy.D: "diffusion"}


class Wave:
    """The sound wave of one (system, kernel, parameter values); see the module docstring."""

    def __init__(self, system, kern, values, edge="exclude"):
        self.system = system
        self.kernel = kern
        self.values = dict(values)
        #: the convention for a neighbour exactly at q = 1 (:data:`symsph.core.validate.EDGES`)
        self.edge = edge
        self.linear = linearise(system)
        self.states = self.linear.states
        self.blocks = [NormalisedBlock(b, kern) for b in self.linear.blocks]
        Y = sp.symbols(f"Y_0:{len(self.blocks)}", real=True)
        bs = sp.symbols(f"b_0:{len(self.blocks)}", real=True)
        self._Y, self._b = Y, bs
        # the blocks' continuum constants stay symbols C_i through the algebra and are put
        # back at the end: with erf(3), exp(9) or atan(10) in them, SymPy's polynomial
        # domains (Poly, cancel) search for gcds over the constants for minutes
        C = sp.symbols(f"C_0:{len(self.blocks)}", real=True, nonzero=True)
        back = {c: blk.coefficient for c, blk in zip(C, self.blocks)}
        to_Y = {blk.symbol: c * k**blk.order * y for blk, c, y in zip(self.blocks, C, Y)}
        subs_values = {sym: sp.nsimplify(v, rational=True) for sym, v in self.values.items()}
        P = sp.expand(self.linear.polynomial.as_expr().xreplace(to_Y).xreplace(subs_values))
        polynomial = sp.Poly(P, Omega)
        self.degree = polynomial.degree()
        coeffs = [sp.cancel(polynomial.coeff_monomial(Omega**n)) for n in range(self.degree + 1)]
        # the continuum limit of the SPH relation (every Y = 1) and the PDE's
        continuum = [sp.expand(sp.cancel(c.subs({y: 1 for y in Y}))) for c in coeffs]
        # kept with the constants as symbols for exact series arithmetic (:func:`_exact_leading`)
        self._coefficients_C, self._C_values = coeffs, back
        coeffs = [c.xreplace(back) for c in coeffs]
        continuum = [sp.expand(c.xreplace(back)) for c in continuum]
        self.polynomial = sp.Poly(sum(c * Omega**n for n, c in enumerate(coeffs)), Omega, domain="EX")
        nu_pde = self._pde_viscosity(continuum, subs_values)
        D_pde = sp.nsimplify(system.pde.D.xreplace(subs_values), rational=True)
        self.nu_pde, self.D_pde = nu_pde, D_pde
        P0 = pde_polynomial(self.states, nu_pde, D_pde)
        exact = [sp.expand(P0.coeff_monomial(Omega**n)) for n in range(self.degree + 1)]
        self.exact_polynomial = P0
        self.continuum_polynomial = sp.Poly(sum(c * Omega**n for n, c in enumerate(continuum)), Omega, domain="EX")
        self._continuum_exprs = continuum
        # dP = P - P_0 in the b_i (Y_i = 1 + b_i): numerators expanded, so no constant cancels
        deltas = []
        for c, c0 in zip(coeffs, exact):
            num, den = sp.fraction(sp.together(c))
            num_b = sp.expand(num.xreplace({y: 1 + b for y, b in zip(Y, bs)}))
            den_b = sp.expand(den.xreplace({y: 1 + b for y, b in zip(Y, bs)}))
            deltas.append((sp.expand(num_b - c0 * den_b), den_b))
        self._zero_low = 0
        while self._zero_low < self.degree and coeffs[self._zero_low] == 0 and exact[self._zero_low] == 0:
            self._zero_low += 1  # an exact root Omega = 0 of both relations
        args = (k,) + tuple(Y) + tuple(bs)
        self._a = [sp.lambdify(args, c, "numpy") for c in coeffs]
        self._a0 = [sp.lambdify((k,), c, "numpy") for c in exact]
        self._da = [(sp.lambdify(args, n, "numpy"), sp.lambdify(args, d, "numpy")) for n, d in deltas]
        self._a_mp = [sp.lambdify(args, c, "mpmath") for c in coeffs]
        self._a0_mp = [sp.lambdify((k,), c, "mpmath") for c in exact]
        self._da_mp = [(sp.lambdify(args, n, "mpmath"), sp.lambdify(args, d, "mpmath")) for n, d in deltas]
        self.dissipative = any(sp.expand(c).has(sp.I) for c in exact)
        self._coefficient_exprs, self._exact_exprs = coeffs, exact

    def __repr__(self):
        edge = ", edge=include" if self.edge == "include" else ""
        return f"<Wave {self.system.name} x {self.kernel.name} {self.values}{edge}>"

    @property
    def residue_modulus(self):
        """``L``: on integer lattices the blocks' lattice errors depend on ``N mod L`` (the
        lcm of their kernels' knot denominators)."""
        return math.lcm(*[blk.concrete.residue_modulus for blk in self.blocks]) if self.blocks else 1

    def _pde_viscosity(self, continuum, subs_values):
        nu = self.system.pde.nu
        if nu != sy.EFFECTIVE:
            return sp.nsimplify(nu.xreplace(subs_values), rational=True)
        # the artificial viscosity's own long-wave limit: the Omega^(n-1) coefficient of the
        # continuum relation is i (nu + D) k
        n = len(continuum) - 1
        D_value = self.system.pde.D.xreplace(subs_values)
        total = sp.expand(continuum[n - 1] / (sp.I * k))
        if total.has(k):
            raise SchemeError(f"the effective viscosity of {self.system.pde.effective_term} depends on k")
        return sp.expand(total - D_value)

    # -- numbers ----------------------------------------------------------------------
    def _blocks_at(self, Kv, ph):
        Y = [blk.evaluator.multiplier(Kv, ph, self.edge) for blk in self.blocks]
        b = [blk.evaluator.error(Kv, ph, self.edge) for blk in self.blocks]
        return Y, b

    def _coefficients(self, Kv, ph, blocks=None):
        kk = 2 * np.pi / Kv
        Y, b = self._blocks_at(Kv, ph) if blocks is None else blocks
        args = (kk, *Y, *b)
        shape = Kv.shape
        dens = [np.asarray(d(*args), dtype=complex) for _, d in self._da]
        if any(np.any(d == 0) for d in dens):
            # a block the relation divides by vanishes: the renormalisation of Antuono's
            # delta-SPH (or a summation density) with no neighbour inside the support
            raise DomainError(
                "the relation divides by a lattice sum that vanishes here (no neighbour inside the "
                "support: 1/phi <= 1); use a smaller phi"
            )
        with np.errstate(invalid="ignore", divide="ignore"):
            a = [np.broadcast_to(np.asarray(f(*args), dtype=complex), shape) for f in self._a]
        a0 = [np.broadcast_to(np.asarray(f(kk), dtype=complex), shape) for f in self._a0]
        da = [np.broadcast_to(np.asarray(n(*args), dtype=complex) / d, shape) for (n, _), d in zip(self._da, dens)]
        return a, a0, da

    def _roots(self, a):
        """All roots of ``sum a_n Omega^n`` (monic), vectorised: an exact ``Omega = 0`` of
        multiplicity ``_zero_low``, the rest by the quadratic formula or companion eigenvalues,
        polished by Newton."""
        r = self._zero_low
        coeffs = a[r:]
        deg = len(coeffs) - 1
        shape = coeffs[0].shape
        zeros = [np.zeros(shape, dtype=complex)] * r
        if deg == 0:
            return np.stack(zeros, axis=-1)
        if deg == 1:
            rest = [-coeffs[0] / coeffs[1]]
        elif deg == 2:
            p, q_ = coeffs[1] / coeffs[2], coeffs[0] / coeffs[2]
            disc = np.sqrt(p * p / 4 - q_)
            big = np.where(np.real(np.conj(p) * disc) >= 0, -p / 2 - disc, -p / 2 + disc)
            small = np.where(big != 0, q_ / np.where(big != 0, big, 1), 0)  # Vieta: no cancellation
            rest = [big, small]
        else:
            comp = np.zeros(shape + (deg, deg), dtype=complex)
            comp[..., 0, :] = -np.stack([coeffs[deg - 1 - i] / coeffs[deg] for i in range(deg)], axis=-1)
            comp[..., np.arange(1, deg), np.arange(deg - 1)] = 1
            rest = list(np.moveaxis(np.linalg.eigvals(comp), -1, 0))
            rest = [self._polish(coeffs, x) for x in rest]
        return np.stack(zeros + rest, axis=-1)

    @staticmethod
    def _polish(coeffs, x):
        for _ in range(3):
            f = sum(c * x**n for n, c in enumerate(coeffs))
            df = sum(n * c * x ** (n - 1) for n, c in enumerate(coeffs) if n)
            step = np.where(df != 0, f / np.where(df != 0, df, 1), 0)
            x = x - step
        return x

    def _forward_exact(self, a0):
        """The continuum forward wave: the largest real part among the roots that are not an
        exact ``Omega = 0`` of both relations (the displacement mode of continuity systems);
        an overdamped relation: the least damped root."""
        roots = self._roots(a0)[..., self._zero_low :]
        # rounded so that a root whose real part is rounding (an overdamped pair) does not
        # win on its sign alone; ties go to the larger imaginary part (less damped)
        key = np.round(roots.real, 12) * 4 + roots.imag * 1e-3
        idx = np.argmax(key, axis=-1)
        return np.take_along_axis(roots, idx[..., None], axis=-1)[..., 0]

    def _solve(self, K_value, phi_value, continuum=False):
        if continuum:
            Kv = validate.wavelength(K_value)
            ph = np.zeros_like(Kv)
            b = [
                np.broadcast_to(blk.evaluator.continuum_minus_one(Kv.ravel()).reshape(Kv.shape), Kv.shape)
                for blk in self.blocks
            ]
            a, a0, da = self._coefficients(Kv, ph, ([1.0 + x for x in b], b))
        else:
            Kv, ph = validate.resolution(K_value, phi_value)
            a, a0, da = self._coefficients(Kv, ph)
        Om0 = self._forward_exact(a0)
        roots = self._roots(a)
        nontrivial = roots[..., self._zero_low :]
        idx = np.argmin(np.abs(nontrivial - Om0[..., None]), axis=-1)
        Om = np.take_along_axis(nontrivial, idx[..., None], axis=-1)[..., 0]
        e = Om / Om0 - 1
        # near Omega_0 the e-form (no cancelling P_0(Omega_0)) is the accurate one; far from
        # it (short waves) the blocks' own form is, since the b_i ~ -1 there and
        # P - P_0 cancels against P_0 instead
        near = np.abs(e) <= _E_FORM_LIMIT
        if near.any():
            e = np.where(near, self._refine(np.where(near, e, 0), Om0, a0, da), e)
        return Kv, ph, Om0, e, roots

    def _refine(self, e, Om0, a0, da):
        """Newton on ``F(e) = P(Omega_0 (1 + e))`` written without the cancelling ``P_0(Omega_0)``."""
        powers = [Om0**n for n in range(len(a0))]
        for _ in range(_NEWTON_STEPS):
            F = np.zeros_like(e)
            dF = np.zeros_like(e)
            for n in range(1, len(a0)):
                grow = sum(math.comb(n, m) * e**m for m in range(1, n + 1))  # (1+e)^n - 1
                F = F + a0[n] * powers[n] * grow
                dF = dF + n * (a0[n] + da[n]) * powers[n] * (1 + e) ** (n - 1)
            for n in range(len(da)):
                F = F + da[n] * powers[n] * (1 + e) ** n
            step = np.where(dF != 0, F / np.where(dF != 0, dF, 1), 0)
            e = e - step
            if np.all(np.abs(step) <= 1e-17 * np.maximum(np.abs(e), 1e-300)):
                break
        return e

    def omega(self, K_value, phi_value, precision=None):
        """``omega/(c k)`` of the forward wave: complex float64 (broadcasting), or mpmath at
        ``precision`` digits from the exact lattice sums."""
        if precision is not None:
            return self._omega_mp(K_value, phi_value, validate.precision(precision))
        _, _, Om0, e, _ = self._solve(K_value, phi_value)
        return python_value(Om0 * (1 + e))

    def continuum_omega(self, K_value, precision=None):
        """``omega/(c k)`` of the forward wave in the SPH continuum (``phi -> 0`` at fixed
        ``K``): the kernel's error alone, so that ``omega - continuum_omega`` is the
        lattice's.  Float64, or mpmath at ``precision`` digits (the blocks' continuum
        integrals from high-precision moments)."""
        if precision is not None:
            dps = validate.precision(precision)
            Kv = validate.wavelength(K_value)
            e_float = self._solve(Kv, None, continuum=True)[3]
            out = np.empty(Kv.shape, dtype=object)
            for idx in np.ndindex(Kv.shape):
                Kx = float(Kv[idx])
                with mpmath.workdps(dps + 15):
                    Y = [blk.continuum_mp(Kx) for blk in self.blocks]
                    out[idx] = self._root_mp(Kx, Y, [y - 1 for y in Y], dps, complex(e_float[idx]))
            return out if out.ndim else out[()]
        _, _, Om0, e, _ = self._solve(K_value, None, continuum=True)
        return python_value(Om0 * (1 + e))

    def modes(self, K_value, phi_value):
        """Every root ``omega/(c k)``, sorted by real part, descending (last axis)."""
        Kv, ph = validate.resolution(K_value, phi_value)
        a, _, _ = self._coefficients(Kv, ph)
        roots = self._roots(a)
        order = np.argsort(-roots.real - 1e-9 * roots.imag, axis=-1, kind="stable")
        return np.take_along_axis(roots, order, axis=-1)

    def exact(self, K_value, precision=None):
        """The continuum PDE's forward root ``omega/(c k)`` at ``K`` (complex); with
        ``precision`` (digits) an mpmath number: the root of the PDE's relation by mpmath's
        polynomial solver, the float root picking which."""
        if precision is not None:
            return self._exact_mp(K_value, validate.precision(precision))
        Kv = validate.wavelength(K_value)
        a0 = [np.broadcast_to(np.asarray(f(2 * np.pi / Kv), dtype=complex), Kv.shape) for f in self._a0]
        return python_value(self._forward_exact(a0))

    def _exact_mp(self, K_value, dps):
        Kv = validate.wavelength(K_value)
        out = np.empty(Kv.shape, dtype=object)
        guess = np.asarray(self.exact(Kv))
        for idx in np.ndindex(Kv.shape):
            with mpmath.workdps(dps + 15):
                kk = 2 * mpmath.pi / mpmath.mpf(float(Kv[idx]))
                coeffs = [mpmath.mpmathify(f(kk)) for f in self._a0_mp][self._zero_low :]
                roots = mpmath.polyroots(coeffs[::-1], maxsteps=200, extraprec=4 * dps)
                g = complex(guess[idx])
                root = min(roots, key=lambda z: abs(complex(z) - g))
            out[idx] = +root
        return out if out.ndim else out[()]

    def phase_speed_error(self, K_value, phi_value):
        """``Re(omega)/Re(omega_exact) - 1`` (no cancellation but the rounding of ``omega_exact``)."""
        Kv, _, Om0, e, _ = self._solve(K_value, phi_value)
        if np.any(np.abs(Om0.real) == 0):
            bad = float(Kv[np.abs(Om0.real) == 0].flat[0])
            raise DomainError(
                f"the exact wave does not propagate at K = {bad!r} (overdamped): "
                "its phase speed is 0, the relative error undefined"
            )
        out = (Om0 * e).real / Om0.real
        return out if out.ndim else float(out)

    def damping_error(self, K_value, phi_value):
        """``Im(omega)/Im(omega_exact) - 1`` (dissipative systems)."""
        if not self.dissipative:
            raise DomainError(
                f"{self.system.name} has no dissipation: the exact wave is undamped, "
                "so a relative damping error is undefined (see max_growth for growth)"
            )
        _, _, Om0, e, _ = self._solve(K_value, phi_value)
        out = (Om0 * e).imag / Om0.imag
        return out if out.ndim else float(out)

    def max_growth(self, phi_value, samples=2000):
        """``(max Im(omega) h/c, K at the max)`` over resolvable ``K`` and every mode at this
        spacing (``K`` is ``None`` when nothing grows): a dense scan in ``k dx`` (log-spaced
        long waves, uniform short ones), refined by golden sections around the largest values.  Where the certified lattice verdict
        (:meth:`lattice_stability`) is ``"stable"`` the value is at most 0: a positive scan
        value there is the rounding of a neutral pair (``sqrt(eps)`` of the root), not growth."""
        ph = float(validate.spacing(phi_value))
        g, K_at = self._scan_growth(ph, samples)
        # only a rounding-sized value is cleared (|s| <= pi/phi in c/h units; a neutral pair
        # splits by sqrt(eps) ~ 1.5e-8 of it): anything larger would contradict the certificate
        if 0 < g <= 1e-6 * math.pi / ph and self.lattice_stability(ph).verdict == "stable":
            return 0.0, None
        return g, (K_at if g > 0 else None)

    def _scan_growth(self, ph, samples):
        theta_min = 2 * math.pi * ph / validate.K_MAX
        theta = np.unique(
            np.concatenate([np.geomspace(theta_min, 0.1, samples // 4), np.linspace(0.1, math.pi, samples)])
        )

        def growth(th):
            Kv = 2 * math.pi * ph / th
            modes = self.modes(Kv, np.full_like(Kv, ph))
            return np.max((2 * math.pi / Kv)[..., None] * modes.imag, axis=-1)

        g = growth(theta)
        best = int(np.argmax(g))
        lo, hi = theta[max(best - 1, 0)], theta[min(best + 1, theta.size - 1)]
        invphi = (math.sqrt(5) - 1) / 2
        for _ in range(60):
            a1, a2 = hi - invphi * (hi - lo), lo + invphi * (hi - lo)
            g1, g2 = growth(np.array([a1, a2]))
            if g1 >= g2:
                hi = a2
            else:
                lo = a1
            if hi - lo <= 1e-12 * hi:
                break
        th = 0.5 * (lo + hi)
        g_ref = float(growth(np.array([th]))[0])
        if g_ref < g[best]:
            th, g_ref = float(theta[best]), float(g[best])
        return g_ref, 2 * math.pi * ph / th

    # -- stability and time steps -----------------------------------------------------------
    def lattice_stability(self, phi_value):
        """The certified lattice verdict at this spacing: Routh--Hurwitz conditions as cosine
        polynomials in ``k dx`` (:func:`symsph.analysis.sound_stability.lattice_stability`)."""
        key = float(validate.spacing(phi_value))
        memo = self.__dict__.setdefault("_lattice_verdicts", {})
        if key not in memo:
            memo[key] = lattice_stability(self, key)
        return memo[key]

    def long_wave_stability(self):
        """Routh--Hurwitz on the long-wave limit of the SPH relation (every block at its
        continuum limit), exact in ``k``: ``(verdict, conditions)`` with ``conditions`` the
        Hurwitz determinants (polynomials in ``k``) and ``verdict`` one of ``"damped"`` (every
        determinant ``> 0`` for every ``k > 0``: every mode decays), ``"neutral"`` (a
        conservative relation, even in ``s``, whose roots are all on the imaginary axis) or
        ``"unstable"`` (a mode grows at some ``k``).  The displacement mode ``Omega = 0`` of
        continuity systems is neutral and factored out first."""
        # P(Omega) with Omega = i s / k (s = -i omega), times k^n: the coefficient of s^m is
        # c_m (i/k)^m k^n, read off the coefficient list (no polynomial domain over the
        # constants: with erf(3) or atan(10) in them, SymPy's gcds take minutes)
        n_full = self.degree
        by_s = [sp.expand(c * sp.I**m * k ** (n_full - m)) for m, c in enumerate(self._continuum_exprs)]
        while len(by_s) > 1 and by_s[0] == 0:
            by_s = by_s[1:]  # the displacement mode s = 0
        coeffs = by_s[::-1]  # a_0 s^n + a_1 s^(n-1) + ... + a_n
        # rational constants (at k = 2 every part is a rational number) keep the verdict exact
        exact = all(
            sp.expand(part).is_Rational
            for c in self._continuum_exprs
            for part in sp.expand(c.subs(k, 2)).as_real_imag()
        )
        # transcendental constants (the Gaussians' erf(3), a regularised term's atan): the
        # verdict from 60-digit coefficients and 50-digit roots; a root within 1e-40 of the
        # real axis or of 0 is counted as on it
        num = (lambda x: sp.expand(x)) if exact else (lambda x: sp.expand(sp.N(x, 60)))

        def chop(expr, scale):
            """``expr`` with the terms below 1e-40 of ``scale`` removed (numeric branch only:
            an exact zero computed from 60-digit constants is ~1e-60 of its parts)."""
            if exact:
                return expr
            return sp.Add(
                *[t for t in sp.Add.make_args(sp.expand(expr)) if abs(t.subs(k, 1)) > sp.Float(10) ** -40 * scale]
            )

        lead = coeffs[0]
        coeffs = [num(c / lead) for c in coeffs]
        size = max([abs(sp.N(t.subs(k, 1), 50)) for c in coeffs for t in sp.Add.make_args(sp.expand(c))] + [1])
        coeffs = [chop(c, size) for c in coeffs]
        if any(
            sp.expand(sp.im(sp.expand_complex(c))) != 0
            and abs(sp.N(sp.im(sp.expand_complex(c)), 50).subs(k, 1)) > 1e-40
            for c in coeffs
        ):
            raise SchemeError("the continuum relation has complex coefficients in s: Routh-Hurwitz needs real ones")
        n = len(coeffs) - 1
        a = [num(sp.re(sp.expand_complex(c))) for c in coeffs]

        def entry(i, j):
            idx = 2 * (j + 1) - (i + 1)
            return a[idx] if 0 <= idx <= n else 0

        H = sp.Matrix(n, n, lambda i, j: entry(i, j))
        conditions = []
        for m in range(1, n + 1):
            det = sp.expand(H[:m, :m].det())
            if exact:
                conditions.append(sp.factor(det))
                continue
            # Hadamard's bound on the determinant's parts (the coefficients are homogeneous in
            # k: k = 1 is representative) sets the scale below which a term is rounding
            rows = [sp.sqrt(sum(abs(sp.N(H[i, j].subs(k, 1), 50)) ** 2 for j in range(m))) for i in range(m)]
            conditions.append(chop(num(det), sp.Mul(*rows)))
        kk = sp.Symbol("kk", positive=True)

        def real_roots(coefficients):
            """Real roots of a polynomial (highest power first): exact or at 50 digits."""
            if exact:
                return sp.Poly(coefficients, sp.Dummy()).real_roots()
            with mpmath.workdps(50):
                cs = [mpmath.mpf(sp.N(c, 50)) for c in coefficients]
                big = max(abs(c) for c in cs)
                cs = [c if abs(c) > big * mpmath.mpf(10) ** -40 else mpmath.mpf(0) for c in cs]
                while cs and cs[0] == 0:
                    cs = cs[1:]  # a vanished leading term: lower degree
                zeros = 0
                while cs and cs[-1] == 0:
                    cs, zeros = cs[:-1], zeros + 1  # roots at 0 (polyroots converges badly on them)
                roots = mpmath.polyroots(cs, maxsteps=800, extraprec=400) if len(cs) > 1 else []
            return [sp.Integer(0)] * zeros + [sp.Float(mpmath.re(r), 50) for r in roots if abs(mpmath.im(r)) <= 1e-40]

        if all(a[i] == 0 for i in range(1, n + 1, 2)):
            # even in s: s^2 = u with a real polynomial in u; neutral iff every root u <= 0
            # (the coefficients are homogeneous in k: k = 1 decides every k)
            even = [a[i].subs(k, 1) for i in range(0, n + 1, 2)]
            roots = real_roots(even)
            ok = len(roots) == len(even) - 1 and all((r <= 0) if exact else (r <= 1e-40) for r in roots)
            return ("neutral" if ok else "unstable"), conditions
        stable = True
        for c in conditions:
            c_k = c.subs(k, kk)
            if c_k.is_positive:
                continue
            # a polynomial in k: positive for all k > 0 iff no positive root with a sign change
            # and positive at some k (checked at k = 1 and in between the real roots)
            top, den = sp.fraction(sp.together(c_k))
            poly_k = sp.Poly(sp.expand(top), kk, domain="EX")
            roots = sorted(r for r in real_roots(poly_k.all_coeffs()) if r > 0)
            probes = (
                [sp.Rational(1, 2) * (roots[0] if roots else 1)]
                + [(roots[i] + roots[i + 1]) / 2 for i in range(len(roots) - 1)]
                + ([roots[-1] + 1] if roots else [])
            )
            if any(sp.N((poly_k.as_expr() / den).subs(kk, p_), 30) <= 0 for p_ in probes):
                stable = False
        return ("damped" if stable else "unstable"), conditions

    def continuum_stability(self):
        """The SPH continuum (``dx -> 0`` at fixed ``h``) over every ``K``: a
        :class:`ContinuumStability` (see :func:`continuum_stability`; the long-wave
        verdict alone is :meth:`long_wave_stability`)."""
        memo = self.__dict__.get("_continuum_verdict")
        if memo is None:
            memo = self.__dict__["_continuum_verdict"] = continuum_stability(self)
        return memo

    def continuum_growth(self, K_value):
        """The largest ``Im omega h/c`` of any mode of the SPH continuum relation at ``K``
        (float64, broadcasting; positive: a mode grows)."""
        Kv = validate.wavelength(K_value)
        flat = np.ascontiguousarray(Kv.ravel())
        b = [blk.evaluator.continuum_minus_one(flat) for blk in self.blocks]
        a, _, _ = self._coefficients(flat, np.zeros_like(flat), ([1.0 + x for x in b], b))
        roots = self._roots(a)
        out = np.max((2 * np.pi / flat)[:, None] * roots.imag, axis=-1).reshape(Kv.shape)
        return out if out.ndim else float(out)

    def dt_max(self, phi_value, method="rk4", samples=2000):
        """The largest explicit step ``dt c/h`` for which every mode of every resolvable
        wave at this spacing is inside the integrator's stability region (a dense scan in
        ``k dx``; ``0`` when a mode grows, ``inf`` for a zero spectrum).  Where the lattice
        is certified stable, a rounding-sized positive real part (a neutral pair split by
        ``sqrt(eps)``) is set to 0 rather than read as growth."""
        from ..core.integrators import max_stable_step

        ph = float(validate.spacing(phi_value))
        theta = np.unique(
            np.concatenate(
                [np.geomspace(2 * math.pi * ph / validate.K_MAX, 0.1, samples // 4), np.linspace(0.1, math.pi, samples)]
            )
        )
        Kv = 2 * math.pi * ph / theta
        modes = self.modes(Kv, np.full_like(Kv, ph))
        s_values = (-1j * (2 * math.pi / Kv)[:, None] * modes).ravel()  # s = -i omega, c = h = 1
        # rounding of a neutral mode (|Re s| ~ 1e-16 |s|) is not growth; where the lattice is
        # certified stable, neither is the sqrt(eps) split of a neutral double root
        # (relative to the spectrum's scale: at a double root, e.g. s = 0 at the Nyquist
        # wave, the split is as large as the root itself)
        neutral = np.abs(s_values.real) <= 1e-12 * np.abs(s_values)
        if self.lattice_stability(ph).verdict == "stable":
            neutral |= (s_values.real > 0) & (s_values.real <= 1e-6 * np.max(np.abs(s_values)))
        s_values = np.where(neutral, 1j * s_values.imag, s_values)
        return max_stable_step(s_values, method)

    # -- orders ----------------------------------------------------------------------------
    @functools.cached_property
    def orders(self):
        """The :class:`SoundOrders` of this wave (derived; see :func:`_derive_orders`), for the
        half-open support (``edge="exclude"``; with a kernel that vanishes at the edge the two
        conventions are the same relation)."""
        if self.edge == "include" and any(blk.evaluator.has_edge for blk in self.blocks):
            raise DomainError(
                "the orders are derived for the half-open support (edge='exclude'); with "
                f"{self.kernel.name}, which does not vanish at q = 1, edge='include' changes the "
                "integer lattices' phi^1 term"
            )
        key = _orders_parts(self.system, self.kernel, self.values)
        return cache.cached(
            "sound-orders",
            key,
            lambda: _derive_orders(self),
            depends=SOUND_DEPEND,
            label=f"sound orders:{self.system.name}/{self.kernel.name}",
        )

    # -- high precision ------------------------------------------------------------------
    def _omega_mp(self, K_value, phi_value, dps):
        Kv, ph = validate.resolution(K_value, phi_value)
        # the cost before any work: two lattice sums per block and point, ~6 us per term at 50 digits
        terms = float(np.sum(np.floor(1.0 / ph))) * 2 * len(self.blocks)
        validate.check_time(
            terms * 6e-6 * ((dps + 15) / 50) ** 1.6,
            f"the {dps}-digit sound relation",
            "use fewer points, fewer digits or a larger phi",
        )
        out = np.empty(Kv.shape, dtype=object)
        e_float = self._solve(Kv, ph)[3]
        for idx in np.ndindex(Kv.shape):
            out[idx] = self._omega_point_mp(float(Kv[idx]), float(ph[idx]), dps, complex(e_float[idx]))
        return out if out.ndim else out[()]

    def _omega_point_mp(self, Kv, ph, dps, e_guess):
        with mpmath.workdps(dps + 15):
            Y = [blk.reference.multiplier(Kv, ph, dps + 15, self.edge) for blk in self.blocks]
            b = [blk.reference.error(Kv, ph, dps + 15, self.edge) for blk in self.blocks]
            return self._root_mp(Kv, Y, b, dps, e_guess)

    def _root_mp(self, Kv, Y, b, dps, e_guess):
        """The forward root at ``dps`` digits from the blocks' values ``Y`` and errors ``b``."""
        with mpmath.workdps(dps + 15):
            kk = 2 * mpmath.pi / mpmath.mpf(Kv)
            args = (kk, *Y, *b)
            a0 = [mpmath.mpc(f(kk)) for f in self._a0_mp]
            da = [mpmath.mpc(n(*args)) / mpmath.mpc(d(*args)) for n, d in self._da_mp]
            roots = (
                mpmath.polyroots(list(reversed(a0[self._zero_low :])), maxsteps=200, extraprec=2 * dps)
                if len(a0) - self._zero_low > 1
                else []
            )
            roots = [mpmath.mpc(r) for r in roots]
            Om0 = max(roots, key=lambda r: (mpmath.nint(r.real * 10**15), r.imag))
            e = mpmath.mpc(e_guess)
            tol = mpmath.mpf(10) ** (-dps - 10)
            if abs(e) > _E_FORM_LIMIT:
                # far from Omega_0: Newton on the blocks' own form (see Wave._solve)
                # all roots (degree <= 3: cheap), the one the float solution picked; Newton from
                # the float guess would divide by zero at a double root (Omega ~ 0 at the
                # Nyquist wave of an inviscid relation)
                a = [mpmath.mpc(f(*args)) for f in self._a_mp]
                x = Om0 * (1 + e)
                full = (
                    [
                        mpmath.mpc(r)
                        for r in mpmath.polyroots(list(reversed(a[self._zero_low :])), maxsteps=400, extraprec=4 * dps)
                    ]
                    if len(a) - self._zero_low > 1
                    else []
                )
                if full:
                    # nearest to the float root; a tie (x ~ 0 between +-Omega) goes to the forward one
                    near = min(abs(r - x) for r in full)
                    x = max(
                        (r for r in full if abs(r - x) <= near * (1 + mpmath.mpf(10) ** -6) + tol * abs(Om0)),
                        key=lambda r: (r.real, r.imag),
                    )
                e = x / Om0 - 1
            else:
                for _ in range(200):
                    F = mpmath.mpc(0)
                    dF = mpmath.mpc(0)
                    for n in range(1, len(a0)):
                        F += a0[n] * Om0**n * sum(math.comb(n, m) * e**m for m in range(1, n + 1))
                        dF += n * (a0[n] + da[n]) * Om0**n * (1 + e) ** (n - 1)
                    for n in range(len(da)):
                        F += da[n] * Om0**n * (1 + e) ** n
                    step = F / dF
                    e -= step
                    if abs(step) <= tol * max(abs(e), mpmath.mpf(10) ** (-dps - 30)):
                        break
            value = Om0 * (1 + e)
        with mpmath.workdps(dps):
            return +value


# ---- orders ------------------------------------------------------------------------------

#: terms of the continuum series in kappa (orders in 1/K up to this are found)
_CONTINUUM_TERMS = 8
#: wavelengths at which a leading lattice coefficient is tested for cancellation
_TEST_K = (5.3, 17.1, 61.7)


@dataclass(frozen=True)
class SoundOrders:
    """Orders of the phase-speed and damping errors of one wave (plain data).

    ``order_K_*``: the continuum error (``phi -> 0``) is ``c (2 pi/K)^p`` (``leading_K_*``);
    ``p = 0`` means it does not vanish as ``K -> oo``.  ``order_phi_*``: the lattice part
    at fixed ``K`` is ``O(phi^p)`` for integer ``1/phi`` (``*_by_residue``: per ``N mod
    L``) and ``order_phi_*_generic`` for non-integer ``1/phi`` (``order_phi_generic``: the
    lower of the two, the order of the wave's error).  Every order comes from the blocks'
    orders by one rule (blocks absent from a part are left out, blocks that move it only
    at second order count at twice their order, and a cancellation of the blocks' leading
    terms is tested), on integer lattices and off them alike.  ``None``: no error of that
    kind (an inviscid wave has no damping error) or not found up to the orders searched.
    ``unconditional``: the lattice part's leading coefficients stay bounded as ``K`` grows.
    ``leading_K_*_exact``: the leading coefficient is exact (rational or a closed form in
    the kernel's constants), not a 60-digit number.
    """

    __repr__ = concise_repr

    system: str
    kernel: str
    background: str
    order_K_phase: int | None
    leading_K_phase: sp.Expr
    order_K_damping: int | None
    leading_K_damping: sp.Expr
    order_phi_phase: int | None
    order_phi_phase_by_residue: dict
    order_phi_damping: int | None
    order_phi_damping_by_residue: dict
    order_phi_generic: int | None
    unconditional: bool | None
    notes: tuple
    order_phi_phase_generic: int | None = None
    order_phi_damping_generic: int | None = None
    leading_K_phase_exact: bool = False
    leading_K_damping_exact: bool = False

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("SoundOrders.as_record()", "SoundOrders.to_dict()")
        return self.to_dict()

    def to_dict(self):
        """Plain JSON data (exact expressions as strings, beside their float coefficients)."""

        def s_(e):
            return sp.sstr(e) if e is not None else None

        def coefficient(e, p):
            # c in leading = c (2 pi/K)^p, as a float beside the exact string
            if e is None or e == sp.oo:
                return None
            return float(sp.N(e * (K / (2 * sp.pi)) ** p, 20)) if p else float(sp.N(e, 20))

        return {
            "system": self.system,
            "kernel": self.kernel,
            "background": self.background,
            "order_K_phase": self.order_K_phase,
            "leading_K_phase": s_(self.leading_K_phase),
            "leading_K_phase_coefficient": coefficient(self.leading_K_phase, self.order_K_phase),
            "leading_K_phase_exact": self.leading_K_phase_exact,
            "order_K_damping": self.order_K_damping,
            "leading_K_damping": s_(self.leading_K_damping),
            "leading_K_damping_coefficient": coefficient(self.leading_K_damping, self.order_K_damping),
            "leading_K_damping_exact": self.leading_K_damping_exact,
            "order_phi_phase": self.order_phi_phase,
            "order_phi_phase_by_residue": {str(r): v for r, v in self.order_phi_phase_by_residue.items()},
            "order_phi_damping": self.order_phi_damping,
            "order_phi_damping_by_residue": {str(r): v for r, v in self.order_phi_damping_by_residue.items()},
            "order_phi_generic": self.order_phi_generic,
            "order_phi_phase_generic": self.order_phi_phase_generic,
            "order_phi_damping_generic": self.order_phi_damping_generic,
            "unconditional": self.unconditional,
            "notes": list(self.notes),
        }


def _truncate(expr, n):
    """Coefficients ``[c_0 .. c_n]`` of a polynomial in ``kappa`` (higher powers dropped)."""
    # term by term, not sp.Poly: building a polynomial domain over atan, log, erf constants
    # expands them together and takes minutes
    out = [sp.Integer(0)] * (n + 1)
    for term in sp.Add.make_args(sp.expand(expr)):
        c, p = term.as_coeff_exponent(kappa)
        if c.has(kappa) or not p.is_Integer:
            raise SchemeError(f"a continuum coefficient is not a power series in k: {term}")
        if p < 0:
            raise SchemeError("a continuum coefficient has a negative power of k")
        if p <= n:
            out[int(p)] += c
    return out


def _compose(expr, block_series, Y, n, numeric):
    """The series in ``kappa`` of a rational function of ``k`` and the blocks ``Y_i`` (the
    background density of summation systems divides) with each ``Y_i`` replaced by its
    series: numerator and denominator monomial by monomial with truncated products
    (expanding the substituted polynomial in full would carry every power up to the total
    degree), then one series division."""
    num, den = sp.fraction(sp.together(sp.sympify(expr)))
    top = _compose_polynomial(num, block_series, Y, n, numeric)
    if not sp.sympify(den).has(*Y, k):
        # numeric: the constant denominator too (an exact erf(3) or atan left in it would
        # multiply through every later series product)
        return [sp.N(c / den, 60) if numeric else sp.expand(c / den) for c in top]
    return _ps_mul(top, _ps_inv(_compose_polynomial(den, block_series, Y, n, numeric), n), n)


def _compose_polynomial(expr, block_series, Y, n, numeric):
    poly = sp.Poly(sp.expand(expr), *Y, k)
    powers = {}

    def power(y, e):
        if (y, e) not in powers:
            powers[(y, e)] = (
                [sp.Integer(1)] + [sp.Integer(0)] * n if e == 0 else _ps_mul(power(y, e - 1), block_series[y], n)
            )
        return powers[(y, e)]

    out = [sp.Integer(0)] * (n + 1)
    for monom, c in poly.terms():
        term = [sp.N(c, 60) if numeric else c] + [sp.Integer(0)] * n
        for y, e in zip(Y, monom[:-1]):
            if e:
                term = _ps_mul(term, power(y, e), n)
        shift = monom[-1]
        for i in range(n, -1, -1):
            out[i] += term[i - shift] if i >= shift else 0
    return [sp.expand(c) for c in out]


def _ps_mul(a, b, n):
    out = [sp.Integer(0)] * (n + 1)
    for i, ai in enumerate(a):
        if ai != 0:
            for j in range(n + 1 - i):
                if b[j] != 0:
                    out[i + j] += ai * b[j]
    return [sp.expand(c) for c in out]


def _ps_inv(a, n):
    if a[0] == 0:
        raise SchemeError("series inverse of a series without constant term")
    out = [1 / a[0]]
    for m in range(1, n + 1):
        out.append(sp.expand(-sum(a[i] * out[m - i] for i in range(1, m + 1)) / a[0]))
    return out


def _forward_series(coeff_series, n):
    """The root ``Omega(kappa) = 1 + ...`` of ``sum_m c_m(kappa) Omega^m`` as a power
    series (Newton on truncated series: the root at ``kappa = 0`` is simple)."""
    om = [sp.Integer(1)] + [sp.Integer(0)] * n
    deg = len(coeff_series) - 1
    for _ in range(int(math.ceil(math.log2(n + 1))) + 2):
        P = list(coeff_series[deg])
        dP = [deg * c for c in coeff_series[deg]]
        for m in range(deg - 1, -1, -1):
            P = [x + y for x, y in zip(_ps_mul(P, om, n), coeff_series[m])]
            if m:
                dP = [x + m * y for x, y in zip(_ps_mul(dP, om, n), coeff_series[m])]
        step = _ps_mul(P, _ps_inv(dP, n), n)
        om = [sp.expand(x - y) for x, y in zip(om, step)]
    return om


def _first_nonzero(series, start=0):
    """``(p, c)``: the first coefficient that is not zero at 50 digits (exact constants
    from moments may carry atan, log: zero is decided numerically), or ``(None, 0)``."""
    for p in range(start, len(series)):
        c = sp.expand(series[p])
        if c != 0 and abs(sp.N(c, 50)) > sp.Float(10) ** -40:
            return p, c
    return None, sp.Integer(0)


def _relative_error_series(sph, exact, n):
    """``sph/exact - 1`` as a series (``exact`` may start at a power of kappa)."""
    shift, _ = _first_nonzero(exact)
    if shift is None:
        return None
    a, b = sph[shift:] + [0] * shift, exact[shift:] + [0] * shift
    if any(abs(sp.N(c, 50)) > sp.Float(10) ** -40 for c in sph[:shift]):
        return [sp.oo]  # the SPH wave has a lower-order term the exact one lacks
    ratio = _ps_mul(a, _ps_inv(b, n), n)
    ratio[0] -= 1
    return [sp.expand(c) for c in ratio[: n + 1 - shift]]


def _continuum_orders(w):
    n = _CONTINUUM_TERMS
    series = {y: sp.expand(blk.concrete.sums[0].kappa_series(n)) for y, blk in zip(w._Y, w.blocks)}
    # the search for the order runs on 60-digit floats of the exact moments (SymPy's
    # expression arithmetic swells even for rational constants: the summation systems'
    # density divides); the leading coefficient is then recomputed exactly
    # (:func:`_exact_leading`) in a field of the constants
    series = {y: sp.expand(sp.N(e, 60)) for y, e in series.items()}
    block_series = {y: [sp.N(c, 60) for c in _truncate(e, n)] for y, e in series.items()}
    coeffs = [_compose(c, block_series, w._Y, n, True) for c in w._coefficient_exprs]
    exact = [[sp.N(c, 60) for c in _truncate(sp.sympify(c).subs(k, kappa), n)] for c in w._exact_exprs]
    om = _forward_series(coeffs, n)
    om0 = _forward_series(exact, n)
    out = {}
    for part, take in (("phase", sp.re), ("damping", sp.im)):
        sph = [sp.expand(take(sp.expand_complex(c))) for c in om]
        ex = [sp.expand(take(sp.expand_complex(c))) for c in om0]
        err = _relative_error_series(sph, ex, n)
        if err is None:
            out[part] = (None, None, None)
            continue
        if err == [sp.oo]:
            out[part] = (0, sp.oo, None)
            continue
        p, c = _first_nonzero(err)
        if p is None:
            out[part] = (None, None, None)
            continue
        exact_c = _exact_leading(w, part, p, c)
        if exact_c is not None and exact_c.has(sp.Float):
            exact_c = None  # a quadrature's decimal in it: not a closed form
        if exact_c is not None:
            scale = (2 * sp.pi / K) ** p
            leading = sp.expand(exact_c * scale) if exact_c.is_Rational else exact_c * scale
        else:
            leading = sp.expand(c * (2 * sp.pi / K) ** p)
        out[part] = (p, leading, exact_c)
    return out


# ---- the leading continuum coefficient, exactly ------------------------------------------
# The same series arithmetic as above, on elements of SymPy's rational function field over
# the Gaussian integers generated by the constants that occur (the blocks' normalisations
# C_i, erf(3), exp(-9), atan(10), log(101), pi, ...): exact, and fast because the field's
# arithmetic is that of sparse polynomials, not of expression trees.


def _fps_mul(a, b, n, zero):
    out = [zero] * (n + 1)
    for i, ai in enumerate(a[: n + 1]):
        if ai:
            for j in range(n + 1 - i):
                if b[j]:
                    out[i + j] = out[i + j] + ai * b[j]
    return out


def _long_wave_roots(cs):
    """The nonzero roots of ``sum_m c_m(k = 0) Omega^m`` exactly (at most quadratic once the
    displacement mode's ``Omega = 0`` is divided out), or ``None``."""
    a = [sp.expand(sp.sympify(c).subs(k, 0)) for c in cs]
    while a and a[0] == 0:
        a = a[1:]  # Omega = 0 roots (the displacement mode)
    while a and a[-1] == 0:
        a = a[:-1]
    if len(a) == 2:
        return [-a[0] / a[1]]
    if len(a) == 3:  # the quadratic formula, no solver over the constants
        disc = sp.sqrt(a[1] ** 2 - 4 * a[0] * a[2])
        return [(-a[1] + disc) / (2 * a[2]), (-a[1] - disc) / (2 * a[2])]
    return None


def _exact_limit(w, part, numeric):
    """The ``K -> oo`` limit of the continuum error (order 0: a bias), exactly: the root of
    the relation with every block at its long-wave limit ``Y_i = 1``, over the PDE's."""
    rel = [sp.expand(_rationalise(c).xreplace(w._C_values).subs({y: 1 for y in w._Y})) for c in w._coefficients_C]
    pde = [_rationalise(sp.sympify(c)) for c in w._exact_exprs]
    roots = [_long_wave_roots(cs) for cs in (rel, pde)]
    if None in roots:
        return None
    value = None
    for r_sph in roots[0]:
        for r_pde in roots[1]:
            take = sp.re if part == "phase" else sp.im
            if take(sp.N(r_pde, 30)) == 0:
                continue
            candidate = take(r_sph) / take(r_pde) - 1
            if abs(sp.N(candidate - numeric, 60)) <= sp.Float(10) ** -45 * max(abs(sp.N(numeric, 60)), 1):
                value = candidate
    return None if value is None else _tidy_constant(value)


def _rationalise(expr):
    """Floats (parameters declared as 0.5 or 0.01) as the rationals they were written as."""
    expr = sp.sympify(expr)
    return expr.xreplace({f: sp.Rational(str(f)) for f in expr.atoms(sp.Float)})


def _tidy_constant(expr):
    """A closed-form constant in a shorter exact form: ``exp(n)``, ``erf(3)``, ``atan(10)``,
    ``log(101)`` and ``sqrt(pi)`` become symbols (``pi = s^2``), every rational function of
    them is cancelled (radicands too), and the constants are put back."""
    if expr.is_Rational:
        return expr
    s_ = sp.Symbol("tidy_s", positive=True)
    e_ = sp.Symbol("tidy_e", positive=True)
    names = {}

    def name_of(f):
        names.setdefault(f, sp.Symbol(f"tidy_{len(names)}", positive=True))
        return names[f]

    x = expr.subs(sp.pi, s_**2)
    x = x.replace(lambda a: isinstance(a, sp.exp) and a.args[0].is_Integer, lambda a: e_ ** a.args[0])
    x = x.replace(
        lambda a: isinstance(a, sp.Function) and not a.free_symbols - {s_, e_} and not isinstance(a, sp.exp), name_of
    )
    x = x.replace(lambda a: a.is_Pow and not a.exp.is_Integer, lambda a: sp.Pow(sp.factor(sp.cancel(a.base)), a.exp))
    x = sp.factor(sp.cancel(x))
    back = {s_: sp.sqrt(sp.pi), e_: sp.E, **{v: f for f, v in names.items()}}
    return x.xreplace(back)


def _exact_leading(w, part, p, numeric):
    """The coefficient of ``kappa^p`` of the ``part`` error series, exactly (a SymPy
    expression in the kernel's constants), or ``None`` where it cannot be formed; it must
    equal the 60-digit value ``numeric`` to 45 digits, else ``None`` (the caller keeps the
    number).

    The series arithmetic of :func:`_continuum_orders` runs in a polynomial ring over the
    Gaussian rationals whose generators stand for the constants that are not rational (a
    block's series coefficient with erf(3) or atan(10) in it, a normalisation ``C_i`` and
    its inverse, the inverse of the root's slope ``P'(1)``): no expression trees and no
    polynomial gcds, so it takes milliseconds; the generators' values are put back at the
    end.  Every division is by a constant: a relation coefficient's denominator at
    ``kappa = 0`` must be a monomial in the ``C_i``."""
    if p == 0 and part == "phase":
        return _exact_limit(w, part, numeric)
    from sympy.polys.rings import ring as poly_ring

    n = p + 2
    Y = w._Y
    values = {}  # generator -> its exact value

    def opaque(x, name):
        """``x`` itself if Gaussian-rational, else real generators for its parts."""
        x = _rationalise(x)
        parts = []
        for part_value in sp.expand_complex(x).as_real_imag():
            part_value = sp.expand(part_value)
            if part_value.is_Rational:
                parts.append(part_value)
            else:
                sym = sp.Symbol(f"{name}_{len(values)}", real=True)
                values[sym] = part_value
                parts.append(sym)
        return parts[0] + sp.I * parts[1]

    blocks = [
        [opaque(c, "y") for c in _truncate(sp.expand(blk.concrete.sums[0].kappa_series(n)), n)] for blk in w.blocks
    ]
    C_sub, C_inv = {}, {}
    for c, v in w._C_values.items():
        if v.is_Rational:
            C_sub[c] = v
        else:
            values[c] = v
            C_inv[c] = sp.Symbol(f"inv_{c.name}", real=True)
            values[C_inv[c]] = 1 / v
    rel = []
    for c in w._coefficients_C:
        num, den = sp.fraction(sp.together(_rationalise(c).xreplace(C_sub)))
        rel.append((sp.Poly(sp.expand(num), *Y, k), sp.Poly(sp.expand(den), *Y, k)))
    pde = [[opaque(c, "z") for c in _truncate(sp.sympify(c).subs(k, kappa), n)] for c in w._exact_exprs]

    # the forward roots at kappa = 0 (1 for the PDE; 1 - 2 W(h) for a kernel cut at W(h) != 0)
    # and the relations' slopes P'(Omega_0) there, exactly: divisions by the slopes are
    # products with generators standing for their inverses (rational ones inverted directly)
    def start_and_slope(cs, name):
        roots = _long_wave_roots(cs)
        if roots is None:
            raise SchemeError("no closed-form long-wave root")
        start = min(roots, key=lambda r: abs(complex(sp.N(r, 30)) - 1))
        total = sp.expand(sum(j * sp.sympify(c).subs(k, 0) * start ** (j - 1) for j, c in enumerate(cs) if j))
        if total == 0 or abs(complex(sp.N(start, 30)) - 1) > 0.5:
            raise SchemeError("the forward root is not simple at long waves")
        return opaque(start, f"start_{name}"), opaque(1 / total, f"inv_slope_{name}")

    try:
        sph_start, sph_slope = start_and_slope(
            [_rationalise(c).xreplace(w._C_values).subs({y: 1 for y in Y}) for c in w._coefficients_C], "sph"
        )
        pde_start, pde_slope = start_and_slope([_rationalise(c) for c in w._exact_exprs], "pde")
    except SchemeError:
        return None
    # the inverse of the exact wave's leading part, known only once its series is computed:
    # a generator now, its value set then
    inv_exact = sp.Symbol("inv_exact", real=True)
    R, *_ = poly_ring(list(values) + [inv_exact], sp.QQ_I)
    zero, one = R.zero, R.one

    def elem(x):
        x = sp.expand(x)
        return R.from_expr(x) if x != 0 else zero

    def inverse_of_constant(x):
        """``1/x`` for a rational or a rational times a monomial in the ``C_i``."""
        coeff, rest = sp.expand(x).as_coeff_Mul()
        if coeff == 0:
            raise SchemeError("division by zero in the exact series")
        inv = 1 / coeff
        for factor, e in rest.as_powers_dict().items() if rest != 1 else ():
            if factor not in C_inv or not e.is_Integer:
                raise SchemeError("a denominator is not a monomial in the constants")
            inv *= C_inv[factor] ** e
        return elem(inv)

    def inverse_series(a, a0_inv):
        out = [a0_inv]
        for m in range(1, n + 1):
            acc = zero
            for i in range(1, m + 1):
                acc = acc + a[i] * out[m - i]
            out.append(-acc * a0_inv)
        return out

    def ground_inverse(x):
        return elem(1 / sp.QQ_I.to_sympy(x.LC)) if x and x.is_ground else None

    try:
        block_f = [[elem(c) for c in ser] for ser in blocks]
        powers = {}

        def power(i, e):
            if (i, e) not in powers:
                powers[(i, e)] = [one] + [zero] * n if e == 0 else _fps_mul(power(i, e - 1), block_f[i], n, zero)
            return powers[(i, e)]

        def series_of(P_):
            out = [zero] * (n + 1)
            for monom, c in P_.terms():
                term = [elem(c)] + [zero] * n
                for i, e in enumerate(monom[:-1]):
                    if e:
                        term = _fps_mul(term, power(i, e), n, zero)
                shift = monom[-1]
                for i in range(n, shift - 1, -1):
                    out[i] = out[i] + term[i - shift]
            return out

        coeffs = []
        for pn, pd in rel:
            den0 = pd.as_expr().subs({y: 1 for y in Y}).subs(k, 0)
            coeffs.append(_fps_mul(series_of(pn), inverse_series(series_of(pd), inverse_of_constant(den0)), n, zero))

        def forward(cs, start, factor):
            """The root ``Omega = Omega_0 + ...`` order by order: each new coefficient enters
            linearly, times the constant ``1/P'(Omega_0)``."""
            om = [start] + [zero] * n
            deg = len(cs) - 1
            for m in range(1, n + 1):
                total, pw = list(cs[0]), [one] + [zero] * n
                for j in range(1, deg + 1):
                    pw = _fps_mul(pw, om, n, zero)
                    total = [x + y for x, y in zip(total, _fps_mul(cs[j], pw, n, zero))]
                om[m] = -total[m] * factor
            return om

        om = forward(coeffs, elem(sph_start), elem(sph_slope))
        om0 = forward([[elem(c) for c in ser] for ser in pde], elem(pde_start), elem(pde_slope))
    except SchemeError:
        return None

    def conjugate(x):  # every generator is real
        return R({m: (c.parent()(c.x, -c.y) if hasattr(c, "y") else c) for m, c in x.terms()})

    half, minus_i = elem(sp.Rational(1, 2)), elem(-sp.I)

    def take(x):
        return (x + conjugate(x)) * half if part == "phase" else (x - conjugate(x)) * half * minus_i

    sph, ex = [take(x) for x in om], [take(x) for x in om0]
    shift = next((i for i, x in enumerate(ex) if x), None)
    if shift is None or shift + p > n:
        return None
    ex_inv = ground_inverse(ex[shift])
    if ex_inv is None:  # not rational: a generator for its inverse
        values[inv_exact] = 1 / sp.sympify(ex[shift].as_expr()).xreplace(values)
        ex_inv = R(inv_exact)
    ratio = _fps_mul(sph[shift:] + [zero] * shift, inverse_series(ex[shift:] + [zero] * shift, ex_inv), n, zero)
    value = _tidy_constant(sp.sympify(ratio[p].as_expr()).xreplace(values) - (1 if p == 0 else 0))
    if abs(sp.N(value - numeric, 60)) > sp.Float(10) ** -45 * max(abs(sp.N(numeric, 60)), sp.Float(10) ** -30):
        return None
    return value


def _block_orders(blk):
    # the phi part only: the wave's continuum series is expanded by _continuum_orders
    samples = _block_generic_samples()
    return cache.cached(
        "sound-block-lattice-orders",
        (blk.key, samples),
        lambda: asymptotics.lattice_orders(blk.concrete, generic_samples=samples),
        depends=SOUND_DEPEND,
        label=f"orders:{blk.origin}",
    )


def _sensitivities(w, Kv):
    """``(Omega_c, [dOmega/dY_i])`` at the continuum SPH point (every ``Y_i`` at its
    ``phi -> 0`` value) for the forward wave at ``K``: first-order perturbation theory."""
    Yc = [1.0 + float(blk.evaluator.continuum_minus_one(np.array([Kv]))[0]) for blk in w.blocks]
    kk = 2 * math.pi / Kv
    subs = {k: kk, **{y: v for y, v in zip(w._Y, Yc)}}
    a = [complex(sp.N(c.subs(subs))) for c in w._coefficient_exprs]
    a0 = [complex(sp.N(sp.sympify(c).subs(k, kk))) for c in w._exact_exprs]
    roots0 = np.roots(list(reversed(a0[w._zero_low :])))
    om0 = max(roots0, key=lambda r: (round(r.real, 12), r.imag))
    roots = np.roots(list(reversed(a[w._zero_low :])))
    om = roots[np.argmin(np.abs(roots - om0))]
    dP = sum(m * c * om ** (m - 1) for m, c in enumerate(a) if m)
    sens = []
    for y in w._Y:
        dY = sum(complex(sp.N(sp.diff(c, y).subs(subs))) * om**m for m, c in enumerate(w._coefficient_exprs))
        sens.append(-dY / dP)
    return om0, sens


def _independent(w, i, part):
    """Whether ``part`` (phase: Re, damping: Im) of the forward root is independent of
    block ``i``: unchanged to 1e-12 relative when ``Y_i`` moves by 1% and 5% at each test
    ``K`` (a first derivative that vanishes with a second that does not changes it by ~1e-4
    and ~2.5e-3)."""
    take = (lambda z: z.real) if part == "phase" else (lambda z: z.imag)
    for Kv in _TEST_K:
        om0, _ = _sensitivities(w, Kv)
        Yc = [1.0 + float(blk.evaluator.continuum_minus_one(np.array([Kv]))[0]) for blk in w.blocks]
        kk = 2 * math.pi / Kv
        values = []
        for shift in (0.0, 0.01, 0.05):
            Y = list(Yc)
            Y[i] *= 1 + shift
            subs = {k: kk, **{y: v for y, v in zip(w._Y, Y)}}
            a = [complex(sp.N(c.subs(subs))) for c in w._coefficient_exprs]
            roots = np.roots(list(reversed(a[w._zero_low :])))
            values.append(take(roots[np.argmin(np.abs(roots - om0))]))
        if any(abs(v - values[0]) > 1e-12 * max(abs(values[0]), 1e-300) for v in values[1:]):
            return False
    return True


#: non-integer 1/phi at which the blocks' generic leading coefficients are sampled (twelve
#: consecutive integer parts cover every residue modulo 1, 2, 3, 4, 6 and 12; three
#: irrational fractions)
_GENERIC_INV_PHI = tuple(
    f"{n}.{f}" for n in range(120, 132) for f in ("2071067811865475", "6180339887498949", "1415926535897932")
)


def _block_generic_samples():
    return tuple((x, repr(Kv)) for x in _GENERIC_INV_PHI for Kv in _TEST_K)


def _combine_orders(part, label, ords, inert, lead_values, points):
    """The order of ``part`` of the wave's lattice error from its blocks' orders: one rule
    for every residue class of ``N`` and for non-integer ``1/phi``.

    ``ords[i]``: block ``i``'s order there (``None``: no lattice error, or a block absent
    from this part); ``inert[i]``: the block cannot move this part at first order, so it
    enters at twice its order; ``lead_values(i, j)``: block ``i``'s leading coefficient at
    the ``j``-th sample (list), summed with the root's sensitivities at the sample's ``K``
    (``points``) to test for a cancellation between blocks.  Returns ``(order or None,
    note or None)``."""
    finite = [p for p, dead in zip(ords, inert) if p is not None and not dead]
    second = [2 * p for p, dead in zip(ords, inert) if p is not None and dead]
    if not finite:
        if second:
            return None, (
                f"{part}: {label} only blocks that move it at second order have lattice errors; "
                f"the order is phi^{min(second)} or higher (not derived)"
            )
        return None, None
    p = min(finite)
    if second and min(second) <= p:
        return None, (
            f"{part}: {label} the second-order terms of blocks that do not move it at first order "
            f"reach phi^{min(second)} <= phi^{p}; the order there is not derived"
        )
    leading = [i for i, (o, dead) in enumerate(zip(ords, inert)) if o == p and not dead]
    # the leading coefficient of the wave's lattice error: the blocks' leading lattice terms
    # weighted by the root's sensitivity; zero at every sample = cancelled
    for j, (Kv, om0, sens) in enumerate(points):
        values = [(sens[i], lead_values(i, j)) for i in leading]
        for sample in zip(*[v for _, v in values]):
            total = sum(s_i * c for (s_i, _), c in zip(values, sample))
            scale = sum(abs(s_i * c) for (s_i, _), c in zip(values, sample))
            value = total.real / om0.real if part == "phase" else total.imag / om0.imag
            ref = scale / abs(om0.real if part == "phase" else om0.imag)
            if abs(value) > 1e-9 * max(ref, 1e-300):
                return p, None
    return (
        None,
        f"{part}: the blocks' phi^{p} terms cancel {label.rstrip(':')}; the order there is higher (not derived)",
    )


def _lattice_orders(w):
    orders = [_block_orders(blk) for blk in w.blocks]
    # blocks can differ in their residue structure (a modulus 2 block beside a modulus 1
    # one): the wave's residues are modulo the lcm, each block read at its own residue
    moduli = [o.residue_modulus for o in orders]
    modulus = math.lcm(*moduli) if moduli else 1
    points = [(Kv, *_sensitivities(w, Kv)) for Kv in _TEST_K]
    notes = []
    result, generic = {}, {}
    for part in ("phase", "damping"):
        if part == "damping" and not w.dissipative:
            result[part], generic[part] = (None, {}), None
            continue
        # a block whose (real) lattice error cannot move this part of the root at first
        # order (the inviscid blocks and the damping of an underdamped pair: Im omega is
        # set by the dissipative block alone) enters only through products of two block
        # errors, at twice its order at least
        inert = [
            all(abs((s_i[i].real if part == "phase" else s_i[i].imag)) <= 1e-9 * abs(s_i[i]) for _, _, s_i in points)
            for i in range(len(orders))
        ]
        # ... unless this part of the root does not depend on the block at all (a block the
        # relation does not contain, such as the symmetric form's W'' term without a
        # background pressure, or the exact damping of an underdamped pair): then it never
        # enters, neither on integer lattices nor on the others
        absent = [dead and _independent(w, i, part) for i, dead in enumerate(inert)]
        inert = [dead and not gone for dead, gone in zip(inert, absent)]
        present = [None if gone else o for o, gone in zip(orders, absent)]
        by_residue = {}
        for rho in range(modulus):
            ords = [o.order_phi_by_residue.get(rho % m) if o is not None else None for o, m in zip(present, moduli)]

            def exact_lead(i, j, rho=rho):
                Kv = points[j][0]
                return [complex(sp.N(orders[i].leading_term_by_residue[rho % moduli[i]].subs({K: Kv, phi_sym: 1})))]

            by_residue[rho], note = _combine_orders(
                part, f"for N = {rho} (mod {modulus}):", ords, inert, exact_lead, points
            )
            if note:
                notes.append(note)
        finite = [p for p in by_residue.values() if p is not None]
        result[part] = (min(finite) if finite else None, by_residue)

        def sampled_lead(i, j):
            Kv = repr(points[j][0])
            return [complex(orders[i].generic_samples[(x, Kv)]) for x in _GENERIC_INV_PHI]

        generic[part], note = _combine_orders(
            part,
            "for non-integer 1/phi:",
            [o.order_phi_generic if o is not None else None for o in present],
            inert,
            sampled_lead,
            points,
        )
        if note:
            notes.append(note)
    return result, generic, _unconditional(w, orders, result), notes


def _unconditional(w, orders, result):
    """Whether the wave's leading lattice coefficient stays bounded as ``K`` grows: the
    blocks' exact leading terms, weighted by the root's sensitivity to each (a block whose
    own coefficient grows may not move the root), at ``K = 1e4 ... 1e8``; bounded means it
    grows by less than a factor 10 over those four decades (a power ``K^a``, ``a > 0``,
    grows by ``1e4a``)."""
    p_phase, by_residue = result["phase"]
    if p_phase is None:
        return None
    verdict = True
    for rho, p in by_residue.items():
        if p is None:
            continue
        sizes = []
        for Kv in (1e4, 1e8):
            om0, sens = _sensitivities(w, Kv)
            total = 0j
            for o, s_i in zip(orders, sens):
                r = rho % o.residue_modulus
                if o.order_phi_by_residue.get(r) == p and r in o.leading_term_by_residue:
                    total += s_i * complex(sp.N(o.leading_term_by_residue[r].subs({K: Kv, phi_sym: 1})))
            sizes.append(abs(total))
        if sizes[1] > 10 * max(sizes[0], 1e-300):
            verdict = False
    return verdict


def _derive_orders(w):
    cont = _continuum_orders(w)
    lat, generic, unconditional, notes = _lattice_orders(w)
    notes = list(notes)
    if cont["damping"][0] == 0:
        notes.append(
            "damping: the continuum limit damps at a different rate from the PDE's "
            "(the error does not vanish as K -> oo)"
        )
    if cont["phase"][0] == 0:
        notes.append("phase: the continuum limit has a different sound speed")
    background = "summation density rho_hat = phi sum_j w(j phi)" if w.system.density == "summation" else "rho_0 = 1"
    both = [p for p in generic.values() if p is not None]
    return SoundOrders(
        w.system.name,
        w.kernel.name,
        background,
        cont["phase"][0],
        cont["phase"][1],
        cont["damping"][0],
        cont["damping"][1],
        lat["phase"][0],
        lat["phase"][1],
        lat["damping"][0],
        lat["damping"][1],
        min(both) if both else None,
        unconditional,
        tuple(notes),
        order_phi_phase_generic=generic["phase"],
        order_phi_damping_generic=generic["damping"],
        leading_K_phase_exact=cont["phase"][2] is not None,
        leading_K_damping_exact=cont["damping"][2] is not None,
    )


# ---- construction and validation ---------------------------------------------------------

_memo = Memo()


#: the coefficients a formulation name implies when it is not a catalogue entry and the keyword is not given
DEFAULT_COEFFICIENTS = dict(nu=0.05, alpha=1.0, diffusion=0.1)


def _parse_formulation(name):
    """The :func:`wave` keywords a formulation name stands for: a :data:`CATALOGUE` entry, or
    ``density/pressure[/P_bg=x][/viscosity][/delta-sph|/antuono-delta-sph]``."""
    if name in CATALOGUE:
        return dict(CATALOGUE[name])
    parts = name.split("/")
    if len(parts) < 2 or parts[0] not in sy.DENSITIES or parts[1] not in sy.PRESSURES:
        raise UnknownNameError("sound formulation", name, tuple(CATALOGUE))
    out = dict(density=parts[0], pressure=parts[1])
    for token in parts[2:]:
        if token.startswith("P_bg="):
            out["background"] = validate.real(_number(token[5:], name), "P_bg", lo=0, hi=100)
        elif token == "monaghan":
            out.update(viscosity="monaghan", alpha=DEFAULT_COEFFICIENTS["alpha"])
        elif token in sy.VISCOSITIES:
            out.update(viscosity=token, nu=DEFAULT_COEFFICIENTS["nu"])
        elif token in ("delta-sph", "antuono-delta-sph"):
            out.update(
                diffusion=DEFAULT_COEFFICIENTS["diffusion"],
                delta_sph="antuono" if token.startswith("antuono") else "molteni",
            )
        else:
            raise UnknownNameError(
                "part of a sound formulation",
                token,
                ("P_bg=<x>", *(v for v in sy.VISCOSITIES if v), "delta-sph", "antuono-delta-sph"),
            )
    return out


def _number(text, name):
    try:
        return float(text)
    except ValueError:
        raise DomainError(f"formulation {name!r}: P_bg= needs a number, got {text!r}") from None


def _is_formulation(value):
    return isinstance(value, str) and value.split("/")[0] in sy.DENSITIES


def wave(formulation=None, kernel=None, *args, **keywords):
    """The :class:`Wave` of a formulation with a kernel (memoised).

    ``formulation``: a :data:`CATALOGUE` name (``"continuity/difference/brookshaw"``, with
    its coefficients), a name built the same way (``density/pressure[/P_bg=x][/viscosity]
    [/delta-sph]``, coefficients from :data:`DEFAULT_COEFFICIENTS`), or ``None`` (the
    keywords alone, default ``summation/symmetric``); keywords override what the name says.

    Keywords: ``density`` (``"summation"``, ``"continuity"``), ``pressure``
    (``"symmetric"``, ``"difference"``); ``background = P_bg/(rho_bg c^2)`` (0: weakly
    compressible without background pressure, ``1/gamma``: adiabatic ideal gas, 1:
    isothermal); ``viscosity``: ``None``, a Laplacian scheme (with ``nu = nu/(c h)``) or
    ``"monaghan"`` (``alpha``, smoothing length ``hs`` in support radii, ``eps``, and its
    switch: ``"averaged"``, Monaghan's own, acting on approaching pairs only, linearised
    through its first-harmonic gain; ``"off"``, acting on every pair); ``diffusion = D/(c
    h)``: delta-SPH (continuity only), Molteni & Colagrossi's (``delta_sph="molteni"``, ``D
    L_brookshaw(rho)``) or Antuono et al.'s with the renormalised density gradient
    subtracted (``"antuono"``).  ``edge``: whether a neighbour exactly at ``q = 1``
    (integer ``1/phi``) interacts, ``"exclude"`` (the half-open support, the default) or
    ``"include"`` (the kernel's inside limits ``w(1-), w'(1-), w''(1-)``); they differ only
    for kernels that do not vanish at the edge (the truncated Gaussians).

    The form ``wave(kernel, density=..., ...)`` (kernel first) is deprecated.

    >>> w = wave("continuity/difference/brookshaw", "wendland_c4")
    >>> w.system.name, float(w.nu_pde)
    ('continuity/difference/brookshaw-viscosity', 0.05)
    """
    if formulation is not None and not _is_formulation(formulation):
        if kernel is not None and not _is_formulation(kernel) and not args:
            # wave(kernel, density) with density positional: the old signature
            args = (kernel,)
        elif kernel is not None:
            raise UnknownNameError("sound formulation", formulation, tuple(CATALOGUE))
        deprecated(
            "sound.wave(kernel, density=..., ...)",
            "sound.wave(formulation, kernel, ...) or sound.wave(kernel=..., density=..., ...)",
        )
        formulation, kernel = None, formulation
        for name, value in zip(("density", "pressure", "background", "viscosity", "nu"), args):
            keywords.setdefault(name, value)
    elif args:
        raise TypeError("wave() takes the formulation and the kernel positionally; give the rest as keywords")
    if kernel is None:
        raise DomainError("wave() needs a kernel")
    options = _parse_formulation(formulation) if formulation is not None else {}
    options.update(keywords)
    system, kern, values, edge = _spec(kernel, **options)
    key = (system.content_key, kern.name, kern.content_key, tuple(sorted((s.name, v) for s, v in values.items())), edge)
    value = _memo.get(key, lambda: Wave(system, kern, values, edge))
    return value


def _spec(
    kernel,
    density="summation",
    pressure="symmetric",
    background=0.0,
    viscosity=None,
    nu=0.0,
    alpha=1.0,
    hs=0.5,
    eps=0.01,
    diffusion=0.0,
    switch="averaged",
    delta_sph="molteni",
    edge="exclude",
):
    """``(system, kernel, values, edge)`` of :func:`wave`'s arguments, validated (nothing derived)."""
    kern = get_kernel(kernel)
    density = validate.choice(density, "density", sy.DENSITIES)
    pressure = validate.choice(pressure, "pressure gradient", sy.PRESSURES)
    background = validate.real(background, "background", lo=0, hi=100)
    nu = validate.real(nu, "nu", lo=0, hi=1e6)
    alpha = validate.real(alpha, "alpha", lo=0, hi=1e6)
    diffusion = validate.real(diffusion, "diffusion", lo=0, hi=1e6)
    if viscosity is not None:
        validate.choice(viscosity, "viscosity", tuple(v for v in sy.VISCOSITIES if v))
    if nu > 0 and (viscosity is None or viscosity == "monaghan"):
        raise DomainError(
            "nu is the coefficient of a physical viscosity nu L(v): give viscosity= one of "
            f"{', '.join(v for v in sy.VISCOSITIES if v and v != 'monaghan')}"
        )
    if diffusion > 0 and density != "continuity":
        raise DomainError("diffusion (delta-SPH) acts in the continuity equation: use density='continuity'")
    switch = validate.choice(switch, "switch", sy.SWITCHES)
    delta_sph = validate.choice(delta_sph, "delta_sph", sy.DELTA_SPH_FORMS)
    system = sy.formulation(
        density, pressure, viscosity, diffusion=diffusion > 0, hs=hs, eps=eps, switch=switch, delta_sph=delta_sph
    )
    values = {sy.beta: background}
    if viscosity == "monaghan":
        values[sy.alpha] = alpha
    elif viscosity is not None:
        values[sy.nu] = nu
    if diffusion > 0:
        values[sy.D] = diffusion
    edge = validate.edge(edge)
    return system, kern, values, edge


# ---- the catalogue of formulations that derive-orders --sound tabulates ---------------------

#: name -> keywords of :func:`wave` (coefficients: nu = 0.05, D = 0.1, alpha = 1 in c h units)
CATALOGUE = {
    "summation/symmetric": dict(density="summation", pressure="symmetric"),
    "summation/difference": dict(density="summation", pressure="difference"),
    "summation/symmetric/P_bg=1": dict(density="summation", pressure="symmetric", background=1.0),
    "continuity/symmetric": dict(density="continuity", pressure="symmetric"),
    "continuity/difference": dict(density="continuity", pressure="difference"),
    "continuity/symmetric/P_bg=1": dict(density="continuity", pressure="symmetric", background=1.0),
    "continuity/difference/brookshaw": dict(
        density="continuity", pressure="difference", viscosity="brookshaw", nu=0.05
    ),
    "continuity/difference/nested": dict(density="continuity", pressure="difference", viscosity="nested", nu=0.05),
    "continuity/difference/monaghan": dict(
        density="continuity", pressure="difference", viscosity="monaghan", alpha=1.0
    ),
    "continuity/difference/delta-sph": dict(density="continuity", pressure="difference", diffusion=0.1),
    "continuity/symmetric/P_bg=1/delta-sph": dict(
        density="continuity", pressure="symmetric", background=1.0, diffusion=0.1
    ),
    "continuity/difference/antuono-delta-sph": dict(
        density="continuity", pressure="difference", diffusion=0.1, delta_sph="antuono"
    ),
}


#: spacings of the stability summary: integer 1/phi from 2 to 100 and non-integer ones
STABILITY_SPACINGS = tuple(1 / N for N in (2, 2.5, 3, 3.5, 4, 4.5, 5, 6, 7.5, 8, 10, 12.5, 16, 20, 25, 32, 50, 64, 100))
#: the spacing at which the summary quotes the explicit time step
DT_SPACING = 0.1


@dataclass(frozen=True)
class SoundStability:
    """Stability of one wave (plain data).

    ``continuum``: the SPH continuum over every ``K`` (``"stable"`` or ``"unstable"``,
    :meth:`Wave.continuum_stability`), with ``continuum_bands`` where a mode grows and its
    largest rate ``continuum_growth`` (``Im omega h/c``); ``long_wave``: the exact
    Routh--Hurwitz verdict of the ``K -> oo`` limit alone.  ``lattice``: the certified
    lattice verdict at each of ``spacings``, ``unstable_spacings`` with the largest growth
    rate there; ``dt_rk4 = dt c/h`` at ``phi = DT_SPACING`` (``None`` when a mode grows
    there: no step is stable); ``dt`` the same for every integrator (0 for Euler and RK2 on
    a neutral spectrum: their stability regions touch the imaginary axis only at the
    origin).  ``edge``: the convention of these verdicts for a neighbour exactly at
    ``q = 1`` (``"exclude"``); ``edge_include``: for a kernel that does not vanish there,
    the verdicts that differ with ``edge="include"`` (``None`` otherwise)."""

    __repr__ = concise_repr

    system: str
    kernel: str
    continuum: str
    spacings: tuple
    lattice: tuple
    unstable_spacings: tuple
    max_growth: float
    K_at_max_growth: float | None
    dt_rk4: float | None
    dt_phi: float
    dt: dict = dataclasses.field(default_factory=dict)  # per integrator (euler, rk2, rk4)
    long_wave: str = ""
    continuum_bands: tuple = ()
    continuum_growth: float = 0.0
    continuum_K_at_growth: float | None = None
    edge: str = "exclude"
    edge_include: dict | None = None

    @property
    def lattice_summary(self):
        if "undecided" in self.lattice:
            return "undecided"
        return "unstable" if self.unstable_spacings else "stable"

    def to_dict(self):
        """Plain JSON data: every field, named."""
        return {
            "continuum": self.continuum,
            "long_wave": self.long_wave,
            "continuum_bands": [list(b) for b in self.continuum_bands],
            "continuum_growth": self.continuum_growth,
            "continuum_K_at_growth": self.continuum_K_at_growth,
            "lattice": self.lattice_summary,
            "edge": self.edge,
            "spacings": list(self.spacings),
            "lattice_by_spacing": list(self.lattice),
            "unstable_spacings": list(self.unstable_spacings),
            "max_growth": self.max_growth,
            "K_at_max_growth": self.K_at_max_growth,
            "dt_rk4": self.dt_rk4,
            "dt_phi": self.dt_phi,
            "dt": dict(self.dt),
            "edge_include": self.edge_include,
        }

    def as_record(self):
        """Deprecated: :meth:`to_dict`."""
        deprecated("SoundStability.as_record()", "SoundStability.to_dict()")
        return self.to_dict()


def _lattice_part(w):
    verdicts = [w.lattice_stability(ph) for ph in STABILITY_SPACINGS]
    bad = [v for v in verdicts if v.verdict == "unstable"]
    worst = max(bad, key=lambda v: v.growth, default=None)
    return verdicts, bad, worst


def _stability_summary(w):
    cont = w.continuum_stability()
    verdicts, bad, worst = _lattice_part(w)
    at_dt = w.lattice_stability(DT_SPACING)
    from ..core.integrators import METHODS

    steps = {m: (None if at_dt.verdict != "stable" else float(w.dt_max(DT_SPACING, m))) for m in METHODS}
    include = None
    if any(blk.evaluator.has_edge for blk in w.blocks):
        # a neighbour exactly on the edge of a kernel that does not vanish there: the other
        # convention, where it differs (integer 1/phi only)
        other = Wave(w.system, w.kernel, w.values, "include")
        v_inc, bad_inc, worst_inc = _lattice_part(other)
        changed = {
            repr(ph): v.verdict
            for ph, v, u in zip(STABILITY_SPACINGS, v_inc, verdicts)
            if v.verdict != u.verdict or abs(v.growth - u.growth) > 1e-9 * max(abs(u.growth), 1e-300)
        }
        if changed:
            include = {
                "lattice_by_spacing": [v.verdict for v in v_inc],
                "unstable_spacings": [v.phi for v in bad_inc],
                "growth_by_spacing": {repr(v.phi): v.growth for v in v_inc if v.verdict == "unstable"},
                "max_growth": 0.0 if worst_inc is None else worst_inc.growth,
                "K_at_max_growth": None if worst_inc is None else worst_inc.K_growth,
                "differs_at": changed,
            }
    return SoundStability(
        w.system.name,
        w.kernel.name,
        cont.verdict,
        STABILITY_SPACINGS,
        tuple(v.verdict for v in verdicts),
        tuple(v.phi for v in bad),
        0.0 if worst is None else worst.growth,
        None if worst is None else worst.K_growth,
        steps["rk4"],
        DT_SPACING,
        steps,
        long_wave=cont.long_wave,
        continuum_bands=cont.bands,
        continuum_growth=cont.max_growth,
        continuum_K_at_growth=cont.K_at_max_growth,
        edge=w.edge,
        edge_include=include,
    )


def _orders_parts(system, kern, values):
    """The cache key of a wave's orders: its declarations and parameter values, nothing derived."""
    return (
        system.content_key,
        kern.name,
        kern.content_key,
        tuple(sorted((s.name, repr(v)) for s, v in values.items())),
    )


_STABILITY_DEPEND = SOUND_DEPEND + (
    "symsph.analysis.sound_stability",
    "symsph.numeric.trigpoly",
    "symsph.core.integrators",
)


def _catalogue_spec(name, kernel):
    if name not in CATALOGUE:
        raise UnknownNameError("sound formulation", name, tuple(CATALOGUE))
    return _spec(kernel, **CATALOGUE[name])


def _catalogue_wave(name, kernel):
    """The catalogue's :class:`Wave`, or the one-line reason it is refused (the refusal is
    cached too, so that a warm table builds no wave at all)."""
    system, kern, values, _ = _catalogue_spec(name, kernel)
    parts = _orders_parts(system, kern, values)
    found, reason = cache.lookup("sound-refusal", parts, SOUND_DEPEND)
    if found:
        return reason
    try:
        return wave(name, kernel)
    except SchemeError as err:
        cache.store("sound-refusal", parts, str(err), SOUND_DEPEND)
        return str(err)


def catalogue_stability(name, kernel):
    """The :class:`SoundStability` of a catalogue formulation with ``kernel`` (cached; the
    wave is built only when the cache does not hold the result)."""
    system, kern, values, _ = _catalogue_spec(name, kernel)
    key = _orders_parts(system, kern, values) + (STABILITY_SPACINGS, DT_SPACING)
    label = f"sound stability:{name}/{kern.name}"
    found, value = cache.lookup("sound-stability", key, _STABILITY_DEPEND)
    if found:
        cache.note(label, False)
        return value
    w = _catalogue_wave(name, kernel)
    if isinstance(w, str):
        raise SchemeError(w)
    return cache.cached("sound-stability", key, lambda: _stability_summary(w), depends=_STABILITY_DEPEND, label=label)


def catalogue_entry(name, kernel):
    """``(name, kernel, SoundOrders or the reason refused, SoundStability or the reason)``."""
    _, _, orders = catalogue_orders(name, kernel)
    try:
        stability = catalogue_stability(name, kernel)
    except SchemeError as err:
        stability = str(err)
    return name, kernel, orders, stability


def catalogue_orders(name, kernel):
    """``(name, kernel, SoundOrders or the one-line reason it is refused)``."""
    system, kern, values, _ = _catalogue_spec(name, kernel)
    found, value = cache.lookup("sound-orders", _orders_parts(system, kern, values), SOUND_DEPEND)
    if found:
        cache.note(f"sound orders:{system.name}/{kern.name}", False)
        return name, kernel, value
    w = _catalogue_wave(name, kernel)
    if isinstance(w, str):
        return name, kernel, w
    try:
        return name, kernel, w.orders
    except SchemeError as err:
        return name, kernel, str(err)
