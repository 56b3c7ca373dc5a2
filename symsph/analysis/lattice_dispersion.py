"""The multiplier of an SPH Laplacian on a 2D or 3D lattice: ``M(K, phi, direction)``.

``M = lambda(k) / (-|k|^2)`` with ``lambda`` the lattice symbol of the scheme
(:mod:`symsph.derivation.fourier_nd`, from the vector-form declaration), evaluated as the
exact finite lattice sum over the neighbours inside the support, with the kernel's
``d``-dimensional member (:mod:`symsph.definitions.radial`).  ``K = lambda/h`` and ``phi =
dx/h`` with ``h`` the support radius and ``dx`` the nearest-neighbour distance, as in 1D;
the wave is ``exp(i k . x)`` with ``|k| = 2 pi/lambda`` along ``direction`` (normalised
here; default the first axis).

>>> d = LatticeDispersion("brookshaw", "wendland_c2", "square")
>>> round(d.multiplier(20.0, 0.1), 6)
0.998292
>>> abs(d.multiplier(20.0, 0.1, precision=30) - d.multiplier(20.0, 0.1)) < 1e-13
True

:meth:`LatticeDispersion.continuum` is the ``phi -> 0`` limit (the kernel's ``d``-dimensional
transform for the difference form).

The orders in ``phi`` and ``1/K`` come from the Poisson summation formula
(:mod:`symsph.derivation.poisson`): in 2D and 3D the support's sphere never sits on the
lattice, so the order is the envelope of an almost-periodic function of ``1/phi``, often a
half-integer in 2D:

>>> d.order_phi, d.order_K, d.unconditional
(9/2, 2, True)

The float sums run on tables folded over the mirrors of the lattice's Cartesian grid
(:mod:`symsph.numeric.folded`, built once per spacing); the zone-wide stability
certificate is :mod:`symsph.analysis.lattice_stability`; :meth:`LatticeDispersion.error`
is ``B = M - 1`` without cancellation.  Not here yet (issue 25): a closed leading term in
``phi`` (in 2D and 3D it is an almost-periodic series over the reciprocal shells).
"""

from __future__ import annotations

import functools

import mpmath
import numpy as np
import sympy as sp

from ..core import validate
from ..core.errors import DomainError
from ..core.values import python_value
from ..definitions.lattices import lattice as get_lattice
from ..definitions.radial import member
from ..definitions.vector_schemes import vector_scheme
from ..derivation.fourier_nd import derive
from ..derivation.poisson import lattice_orders
from ..numeric import folded, native

__all__ = ["LatticeDispersion", "unit_direction"]


def unit_direction(direction, dimension):
    """``direction`` as unit vectors, shape ``(..., d)`` (default: the first axis)."""
    if direction is None:
        out = np.zeros(dimension)
        out[0] = 1.0
        return out
    v = np.asarray(direction, dtype=float)
    if v.ndim == 2 and v.shape[1] == dimension:  # the common stack: one pass, no norm() call
        norm2 = np.einsum("ij,ij->i", v, v)
        if np.all(norm2 > 0) and np.all(norm2 < np.inf):  # NaN fails the first test
            return v / np.sqrt(norm2)[:, None]
    if v.ndim == 0 or v.shape[-1] != dimension:
        raise DomainError(
            f"direction must have {dimension} components (a vector or a stack of them), got shape {v.shape}"
        )
    if not np.all(np.isfinite(v)):
        raise DomainError("direction must be finite")
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(norm == 0):
        raise DomainError("direction must not be the zero vector")
    return v / norm


class LatticeDispersion:
    """One (scheme, kernel, lattice): the exact lattice multiplier, float64 and mpmath."""

    def __init__(self, scheme, kernel, lattice="square"):
        self.lattice = get_lattice(lattice)
        self.scheme = vector_scheme(scheme)
        self.dimension = self.lattice.dimension
        self.kernel = member(kernel, self.dimension)
        self.stages = derive(self.scheme)
        self._constants = {}
        self._volume = float(self.lattice.volume)
        walls = self.lattice.zone_walls
        half = walls[[i for i, G in enumerate(walls) if tuple(G) > tuple(-G)]]  # one of each pair +-G
        self._walls = np.ascontiguousarray((2 * half / np.sum(half**2, axis=1)[:, None]).T)  # columns 2 G/|G|^2
        self._axis = np.eye(self.dimension)[0]

    @property
    def orders(self):
        """:class:`~symsph.derivation.poisson.LatticeOrders` (memoised; the same on every
        lattice of this dimension)."""
        return lattice_orders(self.scheme, self.kernel)

    order_phi = property(lambda self: self.orders.order_phi)
    order_phi_generic = property(lambda self: self.orders.order_phi_generic)
    order_K = property(lambda self: self.orders.order_K)
    unconditional = property(lambda self: self.orders.unconditional)
    converges = property(lambda self: self.orders.converges)
    condition = property(lambda self: self.orders.condition)
    continuum_leading = property(lambda self: self.orders.continuum_leading)

    @property
    def leading_term(self):
        """The leading term of ``M - 1`` that has a closed form: the continuum's, in ``1/K``
        (``continuum_leading``).  The lattice's own leading term is ``phi^order_phi`` times an
        almost periodic function of ``1/phi`` (a sum over the reciprocal lattice), which
        has none; its exponent is :attr:`order_phi`."""
        return self.continuum_leading

    def __repr__(self):
        return f"<LatticeDispersion {self.scheme.name} x {self.kernel.name} on {self.lattice.name}>"

    @functools.lru_cache(maxsize=32)
    def _points(self, phi):
        """``(n, x, r, w0, w1, w2)`` of the neighbours inside the support at this spacing."""
        # a little beyond the support, then cut by |x| < 1 computed symmetrically below
        grid = self.lattice.grid
        if grid is None:
            candidates = self.lattice.points((1.0 + 1e-9) / phi)
            n = np.rint(candidates @ np.linalg.inv(self.lattice.matrix)).astype(np.int64)
            x = phi * (n @ self.lattice.matrix)
        else:
            # enumerated on the grid, x from the grid coordinates: a mirror image is then
            # exactly the mirrored x, so a point on the support's edge is kept or dropped
            # together with its images
            g, n = self.lattice.grid_points((1.0 + 1e-9) / phi)
            x = g * (phi * np.array([float(s) for s in grid[0]]))
        r = np.sqrt(np.einsum("ij,ij->i", x, x))
        keep = r < 1.0
        n, x, r = n[keep], x[keep], r[keep]
        return n, x, r, tuple(self.kernel.radial(r, j) for j in range(3))

    def nyquist(self, direction=None):
        """``K_min/phi`` along ``direction``: the wave that reaches the Brillouin zone's edge,
        ``|k| dx = min |G|^2 / (2 e . G)`` over the reciprocal vectors with ``e . G > 0``
        (2 on the line and along a square or cubic axis, ``sqrt 2`` on the square's diagonal)."""
        e = unit_direction(direction, self.dimension)
        return self._nyquist(e)

    def _nyquist(self, e):
        # the wave along e leaves the zone through the first wall it meets: |k| = |G|^2/(2 e.G);
        # the walls come in pairs +-G, so |e.G| over one of each pair
        reach = np.abs(e @ self._walls)
        out = reach[..., 0].copy()
        for j in range(1, reach.shape[-1]):  # a few walls: faster than a reduction over the last axis
            np.maximum(out, reach[..., j], out=out)
        return 2 * np.pi * out

    def neighbours(self, phi):
        """``(n, x, r, (w, w', w''))``: the neighbours inside the support at spacing ``phi``
        (integer coordinates, positions and distances in units of ``h``, the kernel's radial
        derivatives there), as the lattice sums use them."""
        return self._points(float(phi))

    def stage_constant(self, stage, phi):
        """A scalar stage applied to ``u = 1`` at spacing ``phi`` (30 digits, as float)."""
        return self._constant(stage, float(phi))

    def compose(self, symbols):
        """The operator's symbol from its stages' symbols (product, or ``-g_out . g_in``)."""
        return self._compose(symbols)

    def _check(self, K_value, phi_value, direction):
        e = unit_direction(direction, self.dimension)
        nyquist = self._nyquist(e)
        Kv, ph = validate.wavelength(K_value), validate.spacing(phi_value)  # each in its own shape
        try:
            shape = np.broadcast_shapes(Kv.shape, ph.shape, e.shape[:-1])
            short = np.any(Kv < nyquist * ph * (1 - 4 * np.finfo(float).eps))  # as validate.resolution
        except ValueError:
            raise DomainError(
                f"K, phi and direction cannot be broadcast together (shapes {Kv.shape}, {ph.shape} "
                f"and {e.shape[:-1]} + ({self.dimension},))"
            ) from None
        if short:
            validate.resolution(K_value, phi_value, nyquist=nyquist)  # raises its one-line error
        points = self.lattice.neighbour_number(float(np.min(ph))) * float(np.prod(shape) or 1)
        validate.check_memory(points * 8 * (self.dimension + 4), "the lattice sums", "use fewer points or a larger phi")
        if ph.ndim == 0 and Kv.shape == shape and e.shape[:-1] == shape:
            return Kv, ph, e  # nothing to broadcast
        if ph.ndim == 0:
            return np.broadcast_to(Kv, shape), ph, np.broadcast_to(e, shape + (self.dimension,))
        return (np.broadcast_to(Kv, shape), np.broadcast_to(ph, shape), np.broadcast_to(e, shape + (self.dimension,)))

    def multiplier(self, K_value, phi_value, direction=None, precision=None):
        """``M(K, phi)`` along ``direction``: float64 (broadcasting over ``K``, ``phi`` and a
        stack of directions), or mpmath at ``precision`` digits."""
        if precision is None:
            fast = self._fused(K_value, phi_value, direction)
            if fast is not None:
                return fast
        Kv, ph, e = self._check(K_value, phi_value, direction)
        if precision is None and ph.ndim == 0:  # one spacing (the common call): no masks, no copies
            m = self._multiplier_float(Kv.reshape(-1), float(ph), e.reshape(-1, self.dimension))
            return python_value(m.reshape(Kv.shape))
        if precision is not None:
            dps = validate.precision(precision)
            out = np.empty(Kv.shape, dtype=object)
            for idx in np.ndindex(Kv.shape):
                out[idx] = self._multiplier_mp(float(Kv[idx]), float(ph[idx] if ph.ndim else ph), e[idx], dps)
            return out if out.ndim else out[()]
        out = np.empty(Kv.shape)
        for phi in np.unique(ph):
            sel = ph == phi
            out[sel] = self._multiplier_float(Kv[sel], float(phi), e[sel])
        return python_value(out)

    def _fused(self, K_value, phi_value, direction):
        """The common call in one compiled pass (:func:`symsph.numeric.native.folded_multiplier`:
        checks, ``t`` and the sum per wave), or ``None`` for every other call: a float
        ``phi``, a 1-D float64 array of ``K`` and ``direction`` ``None``, one float64 vector
        or one row per wave, on a small folded table.  Invalid input also gives ``None``, so
        that the checked path reports it."""
        if type(phi_value) is not float or not validate.PHI_MIN <= phi_value <= 1:
            return None
        if not (isinstance(K_value, np.ndarray) and K_value.dtype == np.float64 and K_value.ndim == 1):
            return None
        if direction is None:
            e = self._axis
        elif (
            isinstance(direction, np.ndarray)
            and direction.dtype == np.float64
            and direction.shape in ((self.dimension,), (K_value.size, self.dimension))
        ):
            e = direction
        else:
            return None
        call = self._fused_call(phi_value)
        if call is None:
            return None
        M, bad = native.folded_multiplier(call, K_value, e)
        return M if bad < 0 else None

    @functools.lru_cache(maxsize=32)
    def _fused_call(self, phi):
        folded_tables = self._tables(phi)
        if folded_tables is None:
            return None
        tables, scale = folded_tables
        ranks = [s.rank for s in self.stages]
        if tables[0].points is None:
            return None
        if ranks == [0]:
            mode, constant = 0, self._constant(self.stages[0], phi)
        elif ranks == [1, 1] and self.stages[1] == self.stages[0]:
            mode, constant = 1, 0.0
        else:
            return None
        V = self._volume * phi**self.dimension
        return native.FoldedCall(mode, self._walls, phi, scale, V, constant, validate.K_MAX, *tables[0].points)

    @functools.lru_cache(maxsize=32)
    def _tables(self, phi):
        """Per stage the mirror-folded table at this spacing (:mod:`symsph.numeric.folded`),
        with the grid's ``phi s_j``; ``None`` when the lattice has no mirror-symmetric grid."""
        grid = self.lattice.grid
        if grid is None:
            return None
        if not self.lattice.grid_mirrors:
            return None
        n, x, r, (w0, w1, w2) = self._points(phi)
        g = n @ grid[1]
        tables = []
        for i, stage in enumerate(self.stages):
            if i and stage == self.stages[0]:
                tables.append(tables[0])
                continue
            c = np.broadcast_to(stage.functions["radial_numpy"](r, self.dimension, w0, w1, w2), r.shape)
            if stage.rank == 0:
                tables.append(folded.EvenTable(g, c))
            else:
                tables.append(folded.OddTable(g, c[:, None] * x / r[:, None]))
        scale = phi * np.array([float(s) for s in grid[0]])
        return tables, scale

    def _multiplier_float(self, Kv, phi, e):
        folded_tables = self._tables(phi)
        if folded_tables is None:
            return self._multiplier_direct(Kv, phi, e)
        tables, scale = folded_tables
        V = self._volume * phi**self.dimension
        t = e * (2 * np.pi / Kv)[:, None]
        t *= scale
        symbols = []
        for i, (stage, table) in enumerate(zip(self.stages, tables)):
            if i and stage == self.stages[0]:  # nested div grad: the same vector stage twice
                symbols.append(symbols[0])
            elif stage.rank == 0:
                symbols.append(V * table.sin2(t) + self._constant(stage, phi))
            else:
                symbols.append(V * table.sin(t))
        return self._compose(symbols) / (-((2 * np.pi / Kv) ** 2))

    def error(self, K_value, phi_value, direction=None):
        """``B = M - 1`` without cancellation (float64, broadcasting like :meth:`multiplier`).

        The symbol's leading part (``k^T Q k`` of a scalar stage, ``mu k`` of a vector stage)
        is summed once per spacing at 30 digits, where the lattice's point group makes it
        isotropic (square, hexagonal and the cubic lattices), and only the remainder
        (``sin^2(theta/2) - theta^2/4``, ``theta - sin theta``, the products over axes) is
        summed in floats, each term without cancellation; so ``B`` keeps its relative
        accuracy at long waves, where ``multiplier(...) - 1`` has none left.  On a lattice
        without those symmetries, and for a product of two scalar stages, it is
        ``multiplier - 1``."""
        Kv, ph, e = self._check(K_value, phi_value, direction)
        if ph.ndim == 0:
            out = self._error_float(Kv.reshape(-1), float(ph), e.reshape(-1, self.dimension))
            return python_value(out.reshape(Kv.shape))
        out = np.empty(Kv.shape)
        for phi in np.unique(ph):
            sel = ph == phi
            out[sel] = self._error_float(Kv[sel], float(phi), e[sel])
        return python_value(out)

    @property
    def _isotropic_moments(self):
        d, order = self.dimension, self.lattice.point_group_order
        return (d == 2 and order in (8, 12)) or (d == 3 and order in (24, 48))

    def _error_float(self, Kv, phi, e):
        folded_tables = self._tables(phi)
        ranks = [s.rank for s in self.stages]
        if folded_tables is None or not self._isotropic_moments or ranks == [0, 0]:
            return self._multiplier_float(Kv, phi, e) - 1
        tables, scale = folded_tables
        V = self._volume * phi**self.dimension
        k = e * (2 * np.pi / Kv)[:, None]
        k2 = np.sum(k**2, axis=1)
        t = k * scale
        if ranks == [0]:
            stage = self.stages[0]
            # lambda + k^2 = C + k^2 (1 + m) + V rho: every part without cancellation
            total = self._constant(stage, phi) + k2 * self._moments(phi)[0] + V * tables[0].sin2_remainder(t)
            return -total / k2
        mu_out, mu_in, excess = self._moments(phi)
        eps = [V * table.sin_remainder(t) for table in tables]
        eps_in, eps_out = eps[0], eps[-1]
        # g = k mu - eps per stage: g_out . g_in - k^2, term by term
        total = k2 * excess - np.sum(k * (mu_out * eps_in + mu_in * eps_out), axis=1) + np.sum(eps_in * eps_out, axis=1)
        return total / k2

    @functools.lru_cache(maxsize=32)
    def _moments(self, phi):
        """The stages' leading moments at 30 digits (isotropic lattices): ``(1 + m,)`` for a
        scalar stage (``m = V sum c |x|^2/(4 d)``), or ``(mu_out, mu_in, mu_out mu_in - 1)``
        for two vector stages (``mu = V sum c |x|/d``), as floats."""
        n, _, _, _ = self._points(phi)
        with mpmath.workdps(30):
            ph = mpmath.mpf(phi)
            V = mpmath.mpf(sp.N(self.lattice.volume, 40)) * ph**self.dimension
            shells = [(rr, count) for rr, count in self._shells(n, ph) if rr < 1]
            values = []
            for stage in self.stages:
                f = stage.functions["radial_mpmath"]
                power = 2 if stage.rank == 0 else 1
                total = mpmath.mpf(0)
                for rr, count in shells:
                    w = [self.kernel.radial_mp(rr, j) for j in range(3)]
                    total += count * f(rr, self.dimension, *w) * rr**power
                values.append(V * total / self.dimension)
            if self.stages[0].rank == 0:
                return (float(1 + values[0] / 4),)
            mu_in, mu_out = values[0], values[-1]
            return float(mu_out), float(mu_in), float(mu_out * mu_in - 1)

    def _multiplier_direct(self, Kv, phi, e):
        """The lattice sum term by term (every neighbour, every wave): the reference the
        folded tables are checked against, and the path for a lattice without a grid."""
        n, x, r, (w0, w1, w2) = self._points(phi)
        V = float(self.lattice.volume) * phi**self.dimension
        k = (2 * np.pi / Kv)[:, None] * e  # (m, d)
        symbols = []
        for stage in self.stages:
            f = stage.functions
            out = np.empty(len(Kv)) if stage.rank == 0 else np.empty((len(Kv), self.dimension))
            for lo in range(0, len(Kv), 256):  # bounded memory: 256 waves at a time
                th = k[lo : lo + 256] @ x.T  # (m, P)
                vals = np.broadcast_to(f["numpy"](r, th, V, self.dimension, w0, w1, w2), th.shape)
                if stage.rank == 0:
                    out[lo : lo + 256] = vals.sum(axis=1) + self._constant(stage, phi)
                else:
                    out[lo : lo + 256] = vals @ (x / r[:, None])  # sum of odd(r, theta) e_ab
            symbols.append(out)
        lam = self._compose(symbols)
        return lam / (-((2 * np.pi / Kv) ** 2))

    def _constant(self, stage, phi):
        """The stage applied to ``u = 1`` (its theta-free part summed, plus the self term) at
        30 digits, once per spacing: in float64 this sum of large terms cancelling to a small
        one would cost the direct form all but a few digits of ``M`` at long waves.  The
        theta-free part depends on ``|x|`` only, so it is summed once per shell of equal
        ``|x|^2 = n^T G n`` (``G`` the lattice's Gram matrix, rational on the built-in lattices)."""
        key = (id(stage), phi)
        if key in self._constants:
            return self._constants[key]
        if stage.constant == 0 and stage.self_value == 0:
            self._constants[key] = 0.0
        else:
            n, _, _, _ = self._points(phi)
            with mpmath.workdps(30):
                f = stage.functions["constant_mpmath"]
                ph = mpmath.mpf(phi)
                V = mpmath.mpf(sp.N(self.lattice.volume, 40)) * ph**self.dimension
                total = mpmath.mpf(0)
                for rr, count in self._shells(n, ph):
                    if rr < 1:
                        total += count * f(rr, 0, V, self.dimension, *(self.kernel.radial_mp(rr, j) for j in range(3)))
                total += stage.functions["self_mpmath"](V, self.dimension, self.kernel.radial_mp(mpmath.mpf(0), 2))
                self._constants[key] = float(total)
        return self._constants[key]

    def _shells(self, n, ph):
        """``[(|x|, count)]`` of the points ``n`` (integer coordinates), at the working precision."""
        A = sp.Matrix(self.lattice.vectors)
        G = A * A.T
        if all(g.is_rational for g in G):
            den = sp.ilcm(1, 1, *[sp.Rational(g).q for g in G])
            Gint = np.array((G * den).tolist(), dtype=np.int64)
            m = np.einsum("ij,jk,ik->i", n, Gint, n)
            values, counts = np.unique(m, return_counts=True)
            return [(ph * mpmath.sqrt(mpmath.mpf(int(v)) / int(den)), int(c)) for v, c in zip(values, counts)]
        rows, _ = self._rows_mp(n, float(ph), mpmath.mp.dps)
        return [(mpmath.sqrt(sum(c * c for c in xv)), 1) for xv in rows]

    def _rows_mp(self, n, phi, dps):
        A = [[mpmath.mpf(sp.N(c, dps + 20)) for c in v] for v in self.lattice.vectors]
        ph = mpmath.mpf(phi)
        V = mpmath.mpf(sp.N(self.lattice.volume, dps + 20)) * ph**self.dimension
        rows = [[ph * sum(int(ni) * A[i][j] for i, ni in enumerate(m)) for j in range(self.dimension)] for m in n]
        return rows, V

    def _compose(self, symbols):
        if len(symbols) == 1:
            return symbols[0]
        a, b = symbols
        if a.ndim == 1:
            return a * b
        # div grad: (-i g_out) . (-i g_in) = -g_out . g_in
        return -np.sum(a * b, axis=-1)

    def _multiplier_mp(self, Kv, phi, e, dps):
        n, _, _, _ = self._points(phi)
        with mpmath.workdps(dps + 15):
            kvec = [2 * mpmath.pi / mpmath.mpf(Kv) * mpmath.mpf(float(c)) for c in e]
            dim = self.dimension
            rows, V = self._rows_mp(n, phi, dps)
            symbols = []
            for stage in self.stages:
                f = stage.functions["mpmath"]
                total = mpmath.mpf(0) if stage.rank == 0 else [mpmath.mpf(0)] * dim
                for xv in rows:
                    rr = mpmath.sqrt(sum(c * c for c in xv))
                    if rr >= 1:
                        continue
                    th = sum(kc * xc for kc, xc in zip(kvec, xv))
                    val = f(rr, th, V, dim, *(self.kernel.radial_mp(rr, j) for j in range(3)))
                    if stage.rank == 0:
                        total += val
                    else:
                        total = [t + val * xc / rr for t, xc in zip(total, xv)]
                if stage.rank == 0:
                    total += stage.functions["self_mpmath"](V, dim, self.kernel.radial_mp(mpmath.mpf(0), 2))
                symbols.append(total)
            if len(symbols) == 1:
                lam = symbols[0]
            elif self.stages[0].rank == 0:
                lam = symbols[0] * symbols[1]
            else:
                lam = -sum(a * b for a, b in zip(*symbols))
            k2 = sum(c * c for c in kvec)
            out = lam / (-k2)
        with mpmath.workdps(dps):  # rounded to the digits asked for, not the global precision
            return +out

    def continuum(self, K_value, precision=None):
        """``M_0(K) = lim_{phi -> 0} M``: the lattice sums replaced by integrals over the
        support ball, the directional averages in closed form (``<cos(z e.n)> =
        Gamma(d/2) (2/z)^nu J_nu(z)``, ``nu = d/2 - 1``; the odd part with ``J_{nu+1}``),
        the radial integral by mpmath quadrature split at the kernel's knots.  Isotropic:
        no direction.  A float (computed at 30 digits), or mpmath at ``precision`` digits."""
        Kv = validate.wavelength(K_value)
        dps = 30 if precision is None else validate.precision(precision)
        out = np.empty(Kv.shape, dtype=object)
        for idx in np.ndindex(Kv.shape):
            out[idx] = self._continuum_mp(float(Kv[idx]), dps)
        if precision is None:
            return python_value(np.array(out, dtype=float)) if out.ndim else float(out[()])
        return out if out.ndim else out[()]

    @functools.cached_property
    def _continuum_parts(self):
        """Per stage, the radial factors of the Fourier-substituted summand (``V = 1``):
        ``(constant, c)`` with ``even = constant + c sin^2(theta/2)``, or ``B`` with
        ``odd = B sin(theta)``, compiled for mpmath in ``(r, d, w0, w1, w2)``."""
        from ..derivation.fourier_nd import W0, W1, W2
        from ..definitions.vector_schemes import d as d_sym
        from ..definitions.vector_schemes import r as r_sym

        args = (r_sym, d_sym, W0, W1, W2)
        parts = []
        for stage in self.stages:
            c, const = stage.radial_factor, stage.constant_factor
            parts.append((stage.rank, sp.lambdify(args, const, "mpmath"), sp.lambdify(args, c, "mpmath")))
        return parts

    def _continuum_mp(self, Kv, dps):
        dim = self.dimension
        # 1 - <cos> ~ (k r)^2: extra digits for long waves
        extra = 10 + 2 * max(0, int(np.log10(max(Kv, 1.0))))
        with mpmath.workdps(dps + extra):
            k = 2 * mpmath.pi / mpmath.mpf(Kv)
            nu = mpmath.mpf(dim) / 2 - 1
            area = 2 * mpmath.pi ** (mpmath.mpf(dim) / 2) / mpmath.gamma(mpmath.mpf(dim) / 2)
            knots = sorted({mpmath.mpf(sp.Rational(a)) for a, _, _ in self.kernel.pieces} | {mpmath.mpf(1)})

            def mean_cos(z):
                return mpmath.gamma(nu + 1) * (2 / z) ** nu * mpmath.besselj(nu, z) if z else mpmath.mpf(1)

            def mean_odd(z):
                return mpmath.gamma(nu + 1) * (2 / z) ** nu * mpmath.besselj(nu + 1, z) if z else mpmath.mpf(0)

            symbols = []
            for rank, const, c in self._continuum_parts:

                def integrand(rr, rank=rank, const=const, c=c):
                    w = [self.kernel.radial_mp(rr, j) for j in range(3)]
                    if rank == 0:
                        return rr ** (dim - 1) * (const(rr, dim, *w) + c(rr, dim, *w) * (1 - mean_cos(k * rr)) / 2)
                    return rr ** (dim - 1) * c(rr, dim, *w) * mean_odd(k * rr)

                symbols.append(area * mpmath.quad(integrand, knots))
            if len(symbols) == 1:
                lam = symbols[0]
            elif self.stages[0].rank == 0:
                lam = symbols[0] * symbols[1]
            else:
                lam = -symbols[0] * symbols[1]  # both along k: (-i g_out) (-i g_in)
            out = lam / (-(k**2))
        with mpmath.workdps(dps):  # rounded to the digits asked for, not the global precision
            return +out

    def anisotropy(self, K_value, phi_value, samples=None):
        """``(M_min, M_max, direction_min, direction_max)`` over directions at one ``(K, phi)``:
        a scan of the unit circle (2D, ``samples`` angles, default 720) or sphere (3D, a
        Fibonacci set of ``samples`` points, default 2000), plus the lattice's axes and
        diagonals."""
        K0 = validate.real(K_value, "K", lo=0, lo_open=True)
        phi0 = float(validate.spacing(phi_value))
        dirs = self._directions(samples)
        M = np.asarray(self.multiplier(np.full(len(dirs), K0), np.full(len(dirs), phi0), dirs))
        lo, hi = int(np.argmin(M)), int(np.argmax(M))
        return float(M[lo]), float(M[hi]), dirs[lo], dirs[hi]

    def _directions(self, samples):
        d = self.dimension
        special = [row / np.linalg.norm(row) for row in self.lattice.matrix]
        if d == 1:
            return np.array([[1.0]])
        if d == 2:
            t = np.linspace(0, np.pi, samples or 720, endpoint=False)  # M(k) = M(-k): half the circle
            base = np.stack([np.cos(t), np.sin(t)], axis=1)
        else:
            m = samples or 2000
            i = np.arange(m) + 0.5
            z = 1 - i / m  # the upper hemisphere
            phi_g = np.pi * (1 + 5**0.5) * i
            s = np.sqrt(1 - z**2)
            base = np.stack([s * np.cos(phi_g), s * np.sin(phi_g), z], axis=1)
        diag = np.ones(d) / np.sqrt(d)
        return np.vstack([base, special, [diag]])
