"""Particle lattices: the line and the five 2D/3D lattices SPH codes start from.

A lattice is a small declared value: its dimension, its primitive vectors (exact, scaled
so that the nearest-neighbour distance is 1, so that ``dx`` is the nearest-neighbour
distance on every lattice), its volume per particle (exact) and the order of its point
group.  The 1D line is one lattice among six.

========== === ============================================== ====================
name        d  primitive vectors (nearest neighbour at 1)      volume per particle
========== === ============================================== ====================
line        1  ``(1)``                                        ``1``
square      2  ``(1, 0)``, ``(0, 1)``                         ``1``
hexagonal   2  ``(1, 0)``, ``(1/2, sqrt(3)/2)``               ``sqrt(3)/2``
cubic       3  the unit vectors                               ``1``
bcc         3  ``(-1, 1, 1)/sqrt(3)`` and its permutations    ``4/(3 sqrt(3))``
fcc         3  ``(0, 1, 1)/sqrt(2)`` and its permutations     ``1/sqrt(2)``
========== === ============================================== ====================

(bcc and fcc with the conventional cube axes along x, y, z.)  Conversions to the neighbour
numbers users quote are one function each: :meth:`Lattice.neighbour_number` (``N_H =
V_d h^d / V``, the particles in the support ball of radius ``h``) and
:meth:`Lattice.h_over_dx` (a code's ``h_code/dx`` for a kernel whose support is
``radius_scale h_code``).

>>> lat = lattice("hexagonal")
>>> lat.dimension, lat.volume, lat.coordination
(2, sqrt(3)/2, 6)
>>> round(lat.neighbour_number(0.1), 2)        # pi h^2 / V at h = 10 dx
362.76
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..core import validate
from ..core.errors import DomainError, UnknownNameError

__all__ = ["Lattice", "lattice", "LATTICES", "unit_ball_volume"]


def unit_ball_volume(d):
    """``V_d``, the volume of the unit ball in ``d`` dimensions (exact: 2, pi, 4 pi/3)."""
    return sp.pi ** sp.Rational(d, 2) / sp.gamma(sp.Rational(d, 2) + 1)


@dataclass(frozen=True)
class Lattice:
    """A Bravais lattice with nearest-neighbour distance 1.

    ``vectors``: the primitive vectors (rows, exact SymPy numbers); ``point_group_order``:
    the number of its symmetry operations that fix a particle (2, 8, 12 or 48).  Declare
    another lattice by giving these; :attr:`volume` and the neighbour shells follow."""

    name: str
    vectors: tuple
    point_group_order: int
    description: str = ""

    def __post_init__(self):
        rows = tuple(tuple(sp.nsimplify(c) for c in v) for v in self.vectors)
        d = len(rows)
        if d not in (1, 2, 3) or any(len(r) != d for r in rows):
            raise DomainError(f"lattice {self.name!r}: give d primitive vectors of length d (d = 1, 2 or 3)")
        if sp.Matrix(rows).det() == 0:
            raise DomainError(f"lattice {self.name!r}: the primitive vectors are linearly dependent")
        object.__setattr__(self, "vectors", rows)
        nearest = min(np.linalg.norm(self.points(1.5), axis=1))
        if abs(nearest - 1) > 1e-12:
            raise DomainError(
                f"lattice {self.name!r}: the nearest neighbour is at {nearest:.12g}, not 1; "
                "scale the vectors so that dx is the nearest-neighbour distance"
            )

    @property
    def dimension(self):
        """``d``."""
        return len(self.vectors)

    @functools.cached_property
    def volume(self):
        """The volume per particle in units of ``dx^d`` (exact)."""
        return sp.nsimplify(sp.Abs(sp.Matrix(self.vectors).det()))

    @functools.cached_property
    def matrix(self):
        """The primitive vectors as the rows of a float64 array (read-only)."""
        out = np.array([[float(c) for c in v] for v in self.vectors])
        out.flags.writeable = False
        return out

    @functools.cached_property
    def reciprocal(self):
        """The reciprocal lattice's primitive vectors ``b_j`` (rows, ``a_i . b_j = 2 pi delta_ij``; read-only)."""
        out = 2 * np.pi * np.linalg.inv(self.matrix).T
        out.flags.writeable = False
        return out

    def points(self, radius):
        """The lattice points ``x`` with ``0 < |x| < radius`` (rows, float64, units of ``dx``)."""
        radius = validate.real(radius, "radius", lo=0, lo_open=True, hi=1e4)
        A = self.matrix
        # |n_i| <= radius |row i of A^-T|: the box of integer coordinates that holds the ball
        bounds = np.ceil(radius * np.linalg.norm(np.linalg.inv(A), axis=0)).astype(int)
        validate.check_memory(
            float(np.prod(2 * bounds + 1)) * 8 * self.dimension, "the lattice points", "use a smaller radius"
        )
        axes = [np.arange(-b, b + 1) for b in bounds]
        n = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.dimension)
        x = n @ A
        r = np.linalg.norm(x, axis=1)
        keep = (r > 0) & (r < radius)
        return x[keep]

    @functools.cached_property
    def grid(self):
        """The Cartesian grid that holds the lattice, ``(spacings, T)``, or ``None``.

        ``spacings[j]`` (exact) is the largest length such that every particle's ``j``-th
        coordinate is an integer multiple of it, and ``T`` (an integer array) gives a
        particle's grid coordinates ``g = n @ T`` from its integer lattice coordinates
        ``n``: ``(1/2, sqrt(3)/2)`` on the hexagonal lattice (every other grid point is a
        particle), ``1/sqrt(3)`` and ``1/sqrt(2)`` on bcc and fcc (half the cube side).
        ``None`` when a column of the primitive vectors has irrational ratios (no grid).
        The fast lattice sums (:mod:`symsph.numeric.folded`) fold over this grid's mirrors.

        >>> lattice("hexagonal").grid[0]
        (1/2, sqrt(3)/2)
        """
        spacings, columns = [], []
        for j in range(self.dimension):
            column = [sp.nsimplify(v[j]) for v in self.vectors]
            nonzero = [c for c in column if c != 0]
            ratios = [sp.nsimplify(c / nonzero[0]) for c in nonzero]
            if not all(q.is_rational for q in ratios):
                return None
            unit = nonzero[0] * sp.gcd_list([sp.Rational(q) for q in ratios])
            spacings.append(sp.nsimplify(abs(unit)))
            columns.append([int(sp.nsimplify(c / abs(unit))) for c in column])
        return tuple(spacings), np.array(columns, dtype=np.int64).T

    @functools.cached_property
    def _grid_membership(self):
        """``(s, adj, det)``: the grid spacings as floats and the integer adjugate and
        determinant of ``T``, so that ``g`` is a particle iff ``g @ adj = 0 (mod det)``."""
        spacings, T = self.grid
        M = sp.Matrix(T.tolist())
        adj = np.array(M.adjugate().tolist(), dtype=np.int64)
        return np.array([float(v) for v in spacings]), adj, int(M.det())

    def grid_points(self, radius):
        """``(g, n)``: the particles with ``0 < |x| < radius`` (units of ``dx``) as grid
        coordinates ``g`` and lattice coordinates ``n`` (integer rows, ``g = n @ T``),
        enumerated on the grid (:attr:`grid`; not for a lattice without one).  A particle's
        mirror images are listed with it whenever the lattice has the mirror."""
        radius = validate.real(radius, "radius", lo=0, lo_open=True, hi=1e4)
        s, adj, det = self._grid_membership
        bounds = np.floor(radius / s).astype(int)
        validate.check_memory(float(np.prod(2 * bounds + 1)) * 2, "the lattice points", "use a smaller radius")
        axes = [np.arange(-b, b + 1) for b in bounds]
        r2 = np.zeros((1,) * self.dimension)
        for j, a in enumerate(axes):  # |x|^2 on the box, axis by axis (no index arrays yet)
            shape = [1] * self.dimension
            shape[j] = len(a)
            r2 = r2 + ((a * s[j]) ** 2).reshape(shape)
        inside = (r2 < radius**2) & (r2 > 0)
        g = np.stack([a[i] for a, i in zip(axes, np.nonzero(inside))], axis=1).astype(np.int64)
        scaled = g[:, :1] * adj[0]  # g @ adj by columns (NumPy's integer matmul has no BLAS)
        for j in range(1, self.dimension):
            scaled += g[:, j : j + 1] * adj[j]
        if det == 1:
            return g, scaled
        member = np.all(scaled % det == 0, axis=1)
        return g[member], scaled[member] // det

    @functools.cached_property
    def grid_mirrors(self):
        """Whether the particles are symmetric under every axis mirror of :attr:`grid` (all
        built-in lattices): checked on a ball of radius 4, enough for a Bravais lattice,
        whose point set is mirror-symmetric as soon as its primitive cell's images are."""
        if self.grid is None:
            return False
        g, _ = self.grid_points(4.0)
        present = set(map(tuple, g.tolist()))
        for j in range(self.dimension):
            flipped = g.copy()
            flipped[:, j] *= -1
            if any(tuple(row) not in present for row in flipped.tolist()):
                return False
        return True

    def reciprocal_vectors(self, extent=2):
        """The reciprocal lattice vectors ``m . b`` with ``0 < max |m_i| <= extent`` (rows,
        units of ``1/dx``): the walls of the Brillouin zone are among those with ``extent = 1``
        on the built-in lattices, ``2`` covers any reduced basis."""
        B = self.reciprocal
        steps = range(-extent, extent + 1)
        return np.array([m @ B for m in itertools.product(steps, repeat=self.dimension) if any(m)], dtype=float)

    @functools.cached_property
    def zone_walls(self):
        """The reciprocal vectors whose bisecting planes bound the first Brillouin zone
        (rows, units of ``1/dx``, read-only): 4 on the square lattice, 6 hexagonal and
        cubic, 12 bcc (its zone is fcc's), 14 fcc.  ``G`` is a wall when ``G/2`` is no
        closer to another reciprocal vector than to ``0`` and ``G``."""
        G = self.reciprocal_vectors(2)
        half = G / 2
        dist = np.linalg.norm(half[:, None, :] - G[None, :, :], axis=2)  # to every G' (G among them)
        own = np.linalg.norm(half, axis=1)
        tol = 1e-9 * float(np.max(own))
        # G/2 is equidistant from 0 and G; a wall has no third reciprocal vector as near
        # (the square's (1, 1) is not one: its midpoint is the zone's corner, shared by four)
        crowded = np.sum(dist < own[:, None] + tol, axis=1) > 1
        out = G[~crowded].copy()
        out.flags.writeable = False
        return out

    @property
    def coordination(self):
        """The number of nearest neighbours (2, 4, 6, 6, 8, 12)."""
        r = np.linalg.norm(self.points(1.5), axis=1)
        return int(np.sum(np.abs(r - 1) < 1e-9))

    def neighbour_number(self, phi):
        """``N_H = V_d h^d / V``: the particles a support ball of radius ``h`` holds on
        average, at ``phi = dx/h`` (a float)."""
        ph = phi if isinstance(phi, float) and 0 < phi <= 1 else float(validate.spacing(phi))
        return self._ball_over_volume / ph**self.dimension

    @functools.cached_property
    def _ball_over_volume(self):
        return float(unit_ball_volume(self.dimension)) / float(self.volume)

    def phi_for_neighbour_number(self, n_h):
        """The inverse of :meth:`neighbour_number`: ``phi`` for ``N_H`` particles per support ball."""
        n_h = validate.real(n_h, "n_h", lo=0, lo_open=True)
        return (float(unit_ball_volume(self.dimension)) / (float(self.volume) * n_h)) ** (1 / self.dimension)

    @staticmethod
    def h_over_dx(phi, radius_scale):
        """A code's ``h_code/dx`` at ``phi = dx/h`` for a kernel whose support is ``radius_scale h_code``."""
        ph = float(validate.spacing(phi))
        s = validate.real(radius_scale, "radius_scale", lo=0, lo_open=True)
        return 1.0 / (s * ph)

    def __repr__(self):
        return f"<Lattice {self.name}: d = {self.dimension}, V = {self.volume} dx^{self.dimension}>"


_S3, _S2 = sp.sqrt(3), sp.sqrt(2)
_BUILTIN = {
    "line": Lattice("line", ((1,),), 2, "the uniform 1D line"),
    "square": Lattice("square", ((1, 0), (0, 1)), 8, "the square lattice"),
    "hexagonal": Lattice(
        "hexagonal", ((1, 0), (sp.Rational(1, 2), _S3 / 2)), 12, "the triangular (hexagonal close-packed) 2D lattice"
    ),
    "cubic": Lattice("cubic", ((1, 0, 0), (0, 1, 0), (0, 0, 1)), 48, "the simple cubic lattice"),
    "bcc": Lattice(
        "bcc",
        ((-1 / _S3, 1 / _S3, 1 / _S3), (1 / _S3, -1 / _S3, 1 / _S3), (1 / _S3, 1 / _S3, -1 / _S3)),
        48,
        "body-centred cubic (cube side 2/sqrt(3) dx)",
    ),
    "fcc": Lattice(
        "fcc",
        ((0, 1 / _S2, 1 / _S2), (1 / _S2, 0, 1 / _S2), (1 / _S2, 1 / _S2, 0)),
        48,
        "face-centred cubic (cube side sqrt(2) dx)",
    ),
}

#: the built-in lattices, by name
LATTICES = tuple(_BUILTIN)


def lattice(name):
    """The built-in :class:`Lattice` called ``name`` (a :class:`Lattice` passes through)."""
    if isinstance(name, Lattice):
        return name
    if name not in _BUILTIN:
        raise UnknownNameError("lattice", name, LATTICES)
    return _BUILTIN[name]
