"""Exact SPH kernels in the shared convention.

A kernel is an even function ``W(x) = w(|x|/h) / h`` with support radius
``h``; ``w`` is stored on ``q = |x|/h in [0, 1)`` as a list of pieces
``(a, b, w_i(q))`` with exact (SymPy) breakpoints and expressions, and
``w = 0`` for ``q >= 1`` (a neighbour at exactly one support radius does not
interact).  Every kernel is normalised in 1D: ``int_{-1}^{1} w(q) dq = 1``.

>>> from symsph.definitions.kernels import kernel
>>> wc2 = kernel("wendland_c2")
>>> wc2.expression
Piecewise((5*(1 - q)**3*(3*q + 1)/4, q < 1), (0, True))
>>> wc2.moment(0), wc2.moment(2)
(1, 2/21)
>>> wc2.smoothness, wc2.edge_smoothness
(2, 2)
>>> float(wc2.value(0.5))
0.390625

User kernels are validated; a bad one is refused with a one-line message:

>>> from symsph.definitions.kernels import Kernel
>>> Kernel("bad", [(0, 1, 1 - q**2)])
Traceback (most recent call last):
...
symsph.core.errors.KernelError: kernel 'bad' is not normalised: int W dx = 4/3 (expected 1); pass normalise=True to rescale it
"""

from __future__ import annotations

import functools
import hashlib
import math
from typing import NamedTuple

import mpmath
import numpy as np
import sympy as sp

from ..core import cache, validate
from ..core.errors import KernelError, UnknownNameError
from ._integrals import integrate_q
from ..core.symbols import q

__all__ = [
    "Kernel",
    "Piece",
    "kernel",
    "KERNELS",
    "high_order",
    "Resolution",
    "PySPHResolution",
    "pysph_to_symsph",
    "symsph_to_pysph",
    "from_code_units",
    "to_code_units",
]

#: derivative orders checked when looking for the smoothness of a
#: non-polynomial kernel at a point (beyond this it is reported as C^inf).
SMOOTHNESS_CAP = 12


class Piece(NamedTuple):
    """One polynomial (or smooth) piece ``w(q) = expr`` for ``start <= q < end``."""

    start: sp.Expr
    end: sp.Expr
    expr: sp.Expr


def _exact_number(value, what):
    """A breakpoint as an exact rational (the lattice analysis needs exact residues)."""
    if isinstance(value, bool):
        raise KernelError(f"{what} must be a rational number, got {value!r}")
    if isinstance(value, float):
        if not math.isfinite(value):
            raise KernelError(f"{what} must be finite, got {value!r}")
        value = sp.Rational(repr(value))
    try:
        value = sp.sympify(value)
    except (sp.SympifyError, TypeError):
        raise KernelError(f"{what} must be a rational number, got {value!r}") from None
    if not value.is_number or not value.is_real:
        raise KernelError(f"{what} must be a real number, got {value}")
    value = sp.nsimplify(value, rational=True) if value.is_Float else value
    if not value.is_Rational:
        raise KernelError(f"{what} must be rational (the lattice residues N mod s need exact breakpoints), got {value}")
    return value


def _as_expression(expr, name):
    if expr is None or isinstance(expr, (bool, bytes)):
        raise KernelError(
            f"kernel {name!r}: give an expression in q, a Piecewise or a list of (start, end, "
            f"expression) pieces, got {expr!r}"
        )
    try:
        expr = sp.sympify(expr)
    except (sp.SympifyError, TypeError) as exc:
        raise KernelError(f"kernel {name!r}: cannot read expression {expr!r}") from exc
    free = expr.free_symbols
    if len(free) > 1:
        raise KernelError(f"kernel {name!r}: expression depends on {sorted(map(str, free))}; it must depend on q alone")
    if free:
        expr = expr.subs(next(iter(free)), q)
    if expr.has(sp.Piecewise):
        raise KernelError(f"kernel {name!r}: give a Piecewise as a whole kernel, not inside a piece")
    return expr


def _pieces_from_piecewise(expr, name):
    """Read ``Piecewise((e0, q < b0), (e1, q < b1), ..., (0, True))``."""
    pieces, start = [], sp.Integer(0)
    for e, cond in expr.args:
        if cond is sp.true:
            if sp.expand(e) != 0:
                raise KernelError(
                    f"kernel {name!r}: the kernel must vanish beyond its support radius "
                    f"(the Piecewise ends with ({e}, True)); support radius 1 means q < 1"
                )
            if start < 1:  # zero from the last condition on (compact support < 1)
                pieces.append((start, sp.Integer(1), sp.Integer(0)))
                start = sp.Integer(1)
            break
        if (
            not isinstance(cond, (sp.StrictLessThan, sp.LessThan))
            or cond.lhs.free_symbols != {cond.lhs}
            or not cond.rhs.is_number
        ):
            raise KernelError(f"kernel {name!r}: Piecewise conditions must read 'q < b', got {cond}")
        end = cond.rhs
        if end > 1 and sp.expand(e.subs(cond.lhs, q)) != 0:
            raise KernelError(
                f"kernel {name!r} is nonzero up to q = {end}: symsph kernels have support radius "
                f"1 (q = |x|/h); rescale the kernel to q -> {end} q (and normalise it)"
            )
        end = min(end, sp.Integer(1))
        if end > start:
            pieces.append((start, end, e.subs(cond.lhs, q)))
            start = end
    if start != 1:
        raise KernelError(f"kernel {name!r}: the Piecewise does not cover 0 <= q < 1")
    return pieces


def _derivative_pieces(pieces, n):
    return tuple(Piece(a, b, sp.diff(e, q, n)) for a, b, e in pieces)


class Kernel:
    """An exact, validated SPH kernel (support radius 1, 1D normalised).

    Parameters
    ----------
    name : str
    pieces : list of ``(a, b, expr)`` or a SymPy expression
        The kernel on ``q >= 0``; pieces must cover ``[0, 1)`` contiguously.
        A single expression means one piece on ``[0, 1)``; a ``Piecewise`` with
        conditions ``q < b`` is split into pieces.
    normalise : bool
        Rescale so that ``int W dx = 1`` instead of refusing a kernel that is
        not normalised.
    pysph_radius_scale : number, optional
        Support radius in units of PySPH's ``h`` (2 for the cubic spline and the
        Wendland kernels, 3 for the quintic spline and the Gaussians); used only
        by :func:`pysph_to_symsph`.
    """

    def __init__(self, name, pieces, *, description="", normalise=False, pysph_radius_scale=None, check=True):
        self.name = str(name)
        self.description = description
        if not isinstance(pieces, (list, tuple)):
            expr = _as_expression(pieces, self.name) if not isinstance(pieces, sp.Piecewise) else pieces
            pieces = _pieces_from_piecewise(expr, self.name) if isinstance(expr, sp.Piecewise) else [(0, 1, expr)]
        self.pieces = self._read_pieces(pieces)
        if normalise:
            total = self._normalisation()
            if total == 0:
                raise KernelError(f"kernel {self.name!r} integrates to zero; it cannot be normalised")
            if sp.N(total, 30) < 0:
                raise KernelError(
                    f"kernel {self.name!r} integrates to {sp.N(total, 6)} < 0; normalise=True "
                    "rescales by a positive factor only (flip the sign yourself if you mean it)"
                )
            self.pieces = tuple(Piece(a, b, e / total) for a, b, e in self.pieces)
        self.pysph_radius_scale = pysph_radius_scale
        if check:
            self._validate()

    # ---- construction and validation -------------------------------------------------
    def _read_pieces(self, pieces):
        out, expected = [], sp.Integer(0)
        if len(pieces) == 0:
            raise KernelError(f"kernel {self.name!r} has no pieces")
        for item in pieces:
            try:
                a, b, e = item
            except (TypeError, ValueError):
                raise KernelError(f"kernel {self.name!r}: each piece must be (start, end, expression)") from None
            a = _exact_number(a, f"kernel {self.name!r}: piece start")
            b = _exact_number(b, f"kernel {self.name!r}: piece end")
            if a != expected:
                raise KernelError(
                    f"kernel {self.name!r}: pieces must be contiguous from q=0; "
                    f"expected a piece starting at {expected}, got {a}"
                )
            if not b > a:
                raise KernelError(f"kernel {self.name!r}: piece [{a}, {b}) is empty")
            out.append(Piece(a, b, _as_expression(e, self.name)))
            expected = b
        if expected != 1:
            raise KernelError(
                f"kernel {self.name!r}: support must end at q=1 (support radius h); pieces end at {expected}"
            )
        return tuple(out)

    def _normalisation(self):
        """``int_{-1}^{1} w dq`` (exact when SymPy can integrate the pieces)."""
        total = sp.Integer(0)
        for a, b, e in self.pieces:
            part = integrate_q(e, a, b)
            if part.has(sp.Integral):
                f = sp.lambdify(q, e, "mpmath")
                with mpmath.workdps(40):
                    part = sp.Float(mpmath.quad(f, [a, b]), 40)
            total += part
        return sp.nsimplify(2 * total) if self.is_polynomial else sp.expand(2 * total)

    def _validate(self):
        name = self.name
        for a, b, e in self.pieces:
            for n in range(3):
                d = sp.diff(e, q, n)
                den = sp.denom(sp.together(d))
                if den.has(q) and den.is_polynomial(q):
                    roots = [r for r in sp.Poly(den, q).real_roots() if a <= r <= b]
                    if roots:
                        raise KernelError(f"kernel {name!r}: w{chr(39) * n}(q) is singular at q={roots[0]}")
                f = sp.lambdify(q, d, "mpmath")
                samples = [a, b] + [a + (b - a) * sp.Rational(k, 9) for k in range(1, 9)]
                for s in samples:
                    try:
                        with mpmath.workdps(30):
                            v = mpmath.mpmathify(f(mpmath.mpf(str(sp.N(s, 40)))))
                    except (ZeroDivisionError, ValueError, TypeError, OverflowError):
                        v = mpmath.nan
                    if not mpmath.isfinite(v) or abs(mpmath.im(v)) > 0:
                        raise KernelError(f"kernel {name!r}: w{chr(39) * n}(q) is not finite and real at q={s}")
        total = self._normalisation()
        if abs(sp.N(total - 1, 30)) > 1e-12:
            shown = total if self.is_polynomial else sp.N(total, 12)
            raise KernelError(
                f"kernel {name!r} is not normalised: int W dx = {shown} (expected 1); pass normalise=True to rescale it"
            )
        slope = sp.diff(self.pieces[0].expr, q).subs(q, 0)
        if abs(sp.N(slope, 30)) > 1e-12:
            raise KernelError(
                f"kernel {name!r}: w'(0) = {sp.N(slope, 6)}; it must vanish "
                "(the even kernel must be differentiable at the origin)"
            )

    # ---- exact structure -------------------------------------------------------------
    @property
    def is_polynomial(self):
        return all(e.is_polynomial(q) for _, _, e in self.pieces)

    @property
    def breakpoints(self):
        """``(0, interior breakpoints..., 1)``."""
        return tuple([self.pieces[0].start] + [p.end for p in self.pieces])

    @property
    def expression(self):
        """The kernel on ``q >= 0`` as a SymPy ``Piecewise``."""
        return sp.Piecewise(*[(e, q < b) for _, b, e in self.pieces], (0, True))

    def derivative_pieces(self, n):
        """Pieces of ``d^n w / dq^n`` on ``q >= 0``."""
        return _derivative_pieces(self.pieces, n)

    def derivative_expression(self, n):
        """``w^(n)(q)`` as one SymPy ``Piecewise`` over the support (0 outside)."""
        return sp.Piecewise(*[(e, q < b) for _, b, e in self.derivative_pieces(n)], (0, True))

    def jump(self, point, n):
        """Jump ``w^(n)(b+) - w^(n)(b-)`` of the even extension at breakpoint ``b``.

        At the origin the left limit is ``(-1)^n w^(n)(0+)``; at ``q = 1`` the
        right limit is 0.
        """
        bps = self.breakpoints
        if point not in bps:
            raise KernelError(f"{point} is not a breakpoint of {self.name}")
        i = bps.index(point)
        right = sp.diff(self.pieces[i].expr, q, n).subs(q, point) if i < len(self.pieces) else 0
        if i == 0:
            left = (-1) ** n * right
        else:
            left = sp.diff(self.pieces[i - 1].expr, q, n).subs(q, point)
        return sp.nsimplify(right - left) if self.is_polynomial else right - left

    def smoothness_at(self, point):
        """Largest ``s`` such that the even kernel is ``C^s`` at ``point`` (``inf`` if smooth)."""
        cap = max(sp.degree(e, q) for _, _, e in self.pieces) + 1 if self.is_polynomial else SMOOTHNESS_CAP
        for n in range(cap + 1):
            if abs(sp.N(self.jump(point, n), 30)) > 1e-25:
                return n - 1
        return math.inf

    @functools.cached_property
    def smoothness(self):
        """Global smoothness class ``C^s`` of the even kernel on the real line."""
        return min(self.smoothness_at(b) for b in self.breakpoints)

    @functools.cached_property
    def edge_smoothness(self):
        """Smoothness at the edge of the support, ``q = 1``."""
        return self.smoothness_at(self.breakpoints[-1])

    def edge_value(self, n=0):
        """``w^(n)(1-)``, the inside limit at the edge (0 for a kernel that vanishes there to
        that order): what a neighbour exactly at ``q = 1`` sees with ``edge="include"``."""
        a, b, e = self.derivative_pieces(n)[-1]
        return sp.limit(e, q, b, "-") if e.has(q) else e

    def moment(self, n):
        """Exact moment ``int_{-1}^{1} q^n w(q) dq`` (zero for odd ``n``)."""
        if n % 2:
            return sp.Integer(0)
        total = sum(integrate_q(q**n * e, a, b) for a, b, e in self.pieces)
        return sp.nsimplify(2 * total) if self.is_polynomial else sp.expand(2 * total)

    @functools.cached_property
    def order(self):
        """Order of the kernel: the first even ``n > 0`` with a nonzero moment."""
        for n in range(2, 40, 2):
            if abs(sp.N(self.moment(n), 30)) > 1e-25:
                return n
        return math.inf

    @functools.cached_property
    def content_key(self):
        """A hash of the exact definition, used to key cached derivations."""
        text = repr([(sp.srepr(a), sp.srepr(b), sp.srepr(e)) for a, b, e in self.pieces])
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    # ---- numeric evaluation ----------------------------------------------------------
    def _numeric_pieces(self, n):
        cache = self.__dict__.setdefault("_numeric_cache", {})
        if n not in cache:
            evaluators = []
            for a, b, e in self.derivative_pieces(n):
                if e.is_polynomial(q):
                    # Taylor coefficients about the right end keep relative accuracy where
                    # w ~ (1 - q)^s is small near the edge of the support.
                    t = sp.Symbol("t")
                    poly = sp.Poly(sp.expand(e.subs(q, b - t)), t)
                    coeffs = np.array([float(c) for c in poly.all_coeffs()], dtype=float)
                    evaluators.append((float(a), float(b), "poly", coeffs))
                else:
                    evaluators.append((float(a), float(b), "func", sp.lambdify(q, e, "numpy")))
            cache[n] = evaluators
        return cache[n]

    def _pieces_at(self, s, derivative, edge="exclude", reach=0.0):
        """``(mask, end, kind, f)`` for each numeric piece that holds some of ``s = |x|``
        (``edge="include"``: the last piece holds ``q = 1`` too, with its inside limit, and
        its continuation up to ``1 + reach``)."""
        pieces = self._numeric_pieces(derivative)
        for i, (a, b, kind, f) in enumerate(pieces):
            closed = edge == "include" and i == len(pieces) - 1
            mask = (s >= a) & ((s <= b + reach) if closed else (s < b))
            if mask.any():
                yield mask, b, kind, f

    def value(self, x, derivative=0, edge="exclude", reach=0.0):
        """``w^(n)(q)`` of the even extension at ``q = x`` (in units of the support radius,
        so ``x`` is ``q = |x|/h``), vectorised (NumPy).  At ``q = 1`` exactly the kernel is 0
        (``edge="exclude"``: the support is half open) or its inside limit ``w^(n)(1-)``
        (``edge="include"``); the two differ only for a kernel that does not vanish there
        (the truncated Gaussians).  ``reach`` (with ``"include"``): the last piece continued to
        ``q = 1 + reach``, so that a neighbour on the edge moved by less than ``reach`` keeps
        interacting (the particle code's linearisation of ``"include"``)."""
        x = np.asarray(x, dtype=float)
        s = np.abs(x)
        out = np.zeros_like(s)
        for mask, b, kind, f in self._pieces_at(s, derivative, edge, reach):
            if kind == "poly":
                out[mask] = np.polyval(f, b - s[mask])
            else:
                out[mask] = np.broadcast_to(f(s[mask]), s[mask].shape)
        if derivative % 2:
            out = out * np.sign(x)
        return out if out.ndim else float(out)

    def value_rounding(self, x, derivative=0):
        """A bound of ``|value(x, derivative) - w^(n)(x)|`` from float64 evaluation, for the
        particle code's own accuracy estimate.  Polynomial pieces: Horner's bound
        ``2 d eps sum |c_i| t^i`` in ``t = b - |x|`` plus the rounding of ``t`` itself times
        ``sum i |c_i| t^(i-1)``; other pieces (``exp`` and the like): ``8 eps |value|``."""
        eps = float(np.finfo(float).eps)
        x = np.asarray(x, dtype=float)
        s = np.abs(x)
        out = np.zeros_like(s)
        for mask, b, kind, f in self._pieces_at(s, derivative):
            if kind == "poly":
                t = b - s[mask]
                absf = np.abs(f)
                slope = np.polyval(np.polyder(absf), t) if absf.size > 1 else 0.0
                out[mask] = 2 * absf.size * eps * np.polyval(absf, t) + eps * b * slope
            else:
                out[mask] = 8 * eps * np.abs(np.broadcast_to(f(s[mask]), s[mask].shape))
        return out if out.ndim else float(out)

    def __call__(self, x, derivative=0):
        return self.value(x, derivative)

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_numeric_cache", None)  # lambdified functions are rebuilt on use
        return state

    def __repr__(self):
        return f"<Kernel {self.name}: {len(self.pieces)} piece(s), C^{self.smoothness}>"

    def __eq__(self, other):
        return isinstance(other, Kernel) and other.content_key == self.content_key

    def __hash__(self):
        return hash(self.content_key)


# ---- built-in kernels ------------------------------------------------------------------


def _bspline(n):
    """Centred cardinal B-spline ``M_n`` rescaled to support radius 1."""
    x = sp.Symbol("x")
    knots = [sp.Rational(2 * k - n, n) for k in range(n + 1)]  # in q units
    cuts = sorted({sp.Integer(0)} | {abs(k) for k in knots})
    pieces = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        mid_x = (a + b) / 2 * sp.Rational(n, 2)
        expr = sum(
            (-1) ** k * sp.binomial(n, k) * (x + sp.Rational(n, 2) - k) ** (n - 1)
            for k in range(n + 1)
            if mid_x + sp.Rational(n, 2) - k > 0
        ) / sp.factorial(n - 1)
        pieces.append((a, b, sp.expand(sp.Rational(n, 2) * expr.subs(x, sp.Rational(n, 2) * q))))
    return pieces


def _normalised(shape):
    c = 1 / (2 * integrate_q(shape, sp.Integer(0), sp.Integer(1)))
    return sp.simplify(c) * shape


def high_order(base, name=None, check=True):
    """Fourth-order kernel ``w4(q) = (8 w(2q) - w(q)) / 3`` with zero second moment."""
    pieces = []
    cuts = sorted(set([b / 2 for b in base.breakpoints] + list(base.breakpoints)))
    for a, b in zip(cuts[:-1], cuts[1:]):
        mid = (a + b) / 2
        inner = [e for s, t, e in base.pieces if s <= 2 * mid < t]
        outer = [e for s, t, e in base.pieces if s <= mid < t][0]
        expr = -outer / 3 + (8 * inner[0].subs(q, 2 * q) / 3 if inner else 0)
        pieces.append((a, b, sp.expand(expr)))
    return Kernel(
        name or f"{base.name}_ho4",
        pieces,
        pysph_radius_scale=base.pysph_radius_scale,
        description=f"fourth-order kernel (8 w(2q) - w(q))/3 built from {base.name}",
        check=check,
    )


def _builtin_definition(name):
    """Constructor arguments of the built-in kernel ``name`` (computed on demand)."""
    wendland = {
        "wendland_c2": ((1 - q) ** 3 * (1 + 3 * q), "Wendland C2, (5/4)(1-q)^3(1+3q)"),
        "wendland_c4": ((1 - q) ** 5 * (1 + 5 * q + 8 * q**2), "Wendland C4, (3/2)(1-q)^5(1+5q+8q^2)"),
        "wendland_c6": (
            (1 - q) ** 7 * (1 + 7 * q + 19 * q**2 + 21 * q**3),
            "Wendland C6, (55/32)(1-q)^7(1+7q+19q^2+21q^3)",
        ),
    }
    splines = {
        "cubic_spline": (4, 2, "cubic B-spline M4"),
        "quartic_spline": (5, sp.Rational(5, 2), "quartic B-spline M5"),
        "quintic_spline": (6, 3, "quintic B-spline M6"),
    }
    if name in wendland:
        shape, text = wendland[name]
        return dict(pieces=[(0, 1, _normalised(shape))], pysph_radius_scale=2, description=text)
    if name in splines:
        n, scale, text = splines[name]
        return dict(pieces=_bspline(n), pysph_radius_scale=scale, description=text)
    if name == "gaussian":
        return dict(
            pieces=[(0, 1, sp.exp(-9 * q**2))],
            normalise=True,
            pysph_radius_scale=3,
            description="Gaussian exp(-(3q)^2) truncated at q = 1 (PySPH's 3h) "
            "and renormalised on the truncated support",
        )
    if name == "super_gaussian":
        return dict(
            pieces=[(0, 1, (sp.Rational(3, 2) - 9 * q**2) * sp.exp(-9 * q**2))],
            normalise=True,
            pysph_radius_scale=3,
            description="super-Gaussian (3/2 - (3q)^2) exp(-(3q)^2) truncated at q = 1 and renormalised",
        )
    raise UnknownNameError("kernel", name, KERNELS)


_BASE_NAMES = (
    "wendland_c2",
    "wendland_c4",
    "wendland_c6",
    "cubic_spline",
    "quartic_spline",
    "quintic_spline",
    "gaussian",
    "super_gaussian",
)
_HO4_NAMES = ("wendland_c2_ho4", "wendland_c4_ho4", "cubic_spline_ho4")

#: names of the built-in kernels, in the order tables list them
KERNELS = _BASE_NAMES + _HO4_NAMES

_registry: dict[str, Kernel] = {}

#: the code a built-in kernel's construction depends on (its cache key)
KERNEL_DEPEND = ("symsph.definitions.kernels", "symsph.definitions._integrals")


def kernel(name):
    """The built-in kernel called ``name`` (a :class:`Kernel` passes through).

    The Gaussian kernels are truncated at the support radius (three PySPH
    smoothing lengths) and renormalised there.  Truncation leaves a jump
    ``w(1-) ~ 2e-4`` at the edge: it limits the order in ``phi`` to 1 and
    leaves an O(1e-3) bias in the continuum limit, so these kernels do not
    converge as ``K -> oo`` (see :mod:`symsph.asymptotics`).
    """
    if isinstance(name, Kernel):
        return name
    if name in _registry:
        return _registry[name]
    if not isinstance(name, str) or name not in KERNELS:
        raise UnknownNameError("kernel", name, KERNELS)
    # built-ins skip run-time validation (tests/test_kernels.py checks them; user kernels are
    # always validated); their exact construction is cached like any other derived result
    _registry[name] = cache.cached("kernel", (name,), lambda: _build(name), depends=KERNEL_DEPEND)
    return _registry[name]


def _build(name):
    if name in _HO4_NAMES:
        return high_order(kernel(name[:-4]), name, check=False)
    return Kernel(name, check=False, **_builtin_definition(name))


# ---- PySPH conventions -----------------------------------------------------------------


class Resolution(NamedTuple):
    """symsph's resolution: ``K = lambda/h`` and ``phi = dx/h`` with ``h`` the support radius."""

    K: float
    phi: float


class PySPHResolution(NamedTuple):
    """PySPH-style resolution: ``h_over_dx`` and ``wavelength_over_h`` with PySPH's ``h``."""

    h_over_dx: float
    wavelength_over_h: float


def _radius_scale(kern):
    kern = kernel(kern)
    if kern.pysph_radius_scale is None:
        raise KernelError(f"kernel {kern.name!r} has no pysph_radius_scale; pass one to Kernel()")
    return float(kern.pysph_radius_scale)


def from_code_units(radius_scale, h_over_dx, wavelength_over_h):
    """``(K, phi)`` of a code's ``h/dx`` and ``lambda/h`` for a kernel whose support is
    ``radius_scale`` code smoothing lengths (the one conversion both namings use).

    >>> from_code_units(2, 1.3, 20.0)
    Resolution(K=10.0, phi=0.3846153846153846)
    """
    s = validate.real(radius_scale, "radius_scale", lo=0, lo_open=True)
    h_over_dx = validate.real(h_over_dx, "h_over_dx", lo=0, lo_open=True)
    wavelength_over_h = validate.real(wavelength_over_h, "wavelength_over_h", lo=0, lo_open=True)
    phi = 1.0 / (s * h_over_dx)
    if phi > 1:
        raise KernelError(
            f"h/dx = {h_over_dx:g} gives phi = dx/h_support = {phi:.4g} > 1: fewer than one "
            f"neighbour per support radius ({s:g} h) on each side"
        )
    return Resolution(K=wavelength_over_h / s, phi=phi)


def to_code_units(radius_scale, K, phi):
    """Inverse of :func:`from_code_units`.

    >>> to_code_units(2, 10.0, 0.25)
    PySPHResolution(h_over_dx=2.0, wavelength_over_h=20.0)
    """
    s = validate.real(radius_scale, "radius_scale", lo=0, lo_open=True)
    K = validate.real(K, "K", lo=0, lo_open=True)
    phi = validate.real(phi, "phi", lo=0, lo_open=True, hi=1)
    return PySPHResolution(h_over_dx=1.0 / (s * phi), wavelength_over_h=K * s)


def pysph_to_symsph(kern, h_over_dx, wavelength_over_h):
    """Convert PySPH's ``h/dx`` and ``lambda/h`` (``h`` = support / radius_scale) to ``(K, phi)``.

    >>> pysph_to_symsph("cubic_spline", 1.3, 20.0)
    Resolution(K=10.0, phi=0.3846153846153846)
    """
    return from_code_units(_radius_scale(kern), h_over_dx, wavelength_over_h)


def symsph_to_pysph(kern, K, phi):
    """Inverse of :func:`pysph_to_symsph`.

    >>> symsph_to_pysph("cubic_spline", 10.0, 0.25)
    PySPHResolution(h_over_dx=2.0, wavelength_over_h=20.0)
    """
    return to_code_units(_radius_scale(kern), K, phi)
