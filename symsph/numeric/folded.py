r"""Lattice sums folded over the mirrors of a Cartesian grid, as separable products.

A Laplacian's lattice symbol is made of sums over the particles ``p`` inside the support,

.. math::  S(k) = \sum_p c_p \sin^2(\theta_p/2) \quad\text{(scalar stage)},\qquad
           g_a(k) = \sum_p b_{p,a} \sin\theta_p \quad\text{(vector stage)},

with ``theta_p = k . x_p``.  Every built-in lattice sits on a Cartesian grid
(:attr:`symsph.definitions.lattices.Lattice.grid`): ``x_p = phi (s_1 g_1, ..., s_d g_d)``
with integer ``g``, so ``theta_p = sum_j g_j t_j`` with ``t_j = phi s_j k_j``.  When the
particle set is symmetric under each mirror ``g_j -> -g_j`` (all built-in lattices; checked,
not assumed) and ``c_p`` depends on ``|x_p|`` only, the sine cross terms cancel in pairs and

.. math::  \sum_p c_p \cos\theta_p = \sum_{g \ge 0} C(g) \prod_j \cos(g_j t_j),

with ``C`` the weights folded onto ``g >= 0`` (``2^d``-fold fewer terms).  The product is a
multilinear form: a matrix product over the first axis (BLAS, ``m x prod(N_j + 1)``
multiply-adds for ``m`` waves) and batched vector products over the rest.  The ``sin^2``
sum is written without ``1 - cos`` (which loses all digits at long waves): with ``u_j =
2 sin^2(g_j t_j/2)``,

.. math::  \sin^2(\theta/2) = \tfrac12\Bigl(1 - \prod_j (1 - u_j)\Bigr)
           = \tfrac12 \sum_{\emptyset \ne S \subseteq \{1..d\}} (-1)^{|S|+1} \prod_{j \in S} u_j,

every term of which is computed to its own relative accuracy; the sums over the axes
outside ``S`` are the table's marginals, computed once.  A vector stage's component ``a``
keeps ``sin(g_a t_a) prod_{j != a} cos(g_j t_j)`` (its weight is odd in ``g_a``).

Memory: the folded table holds ``prod(N_j + 1)`` floats (at most the number of particles in
the support, plus its empty grid points), its marginals fewer; evaluation works on
:data:`CHUNK` waves at a time with a workspace of ``CHUNK x prod(N_j + 1)/(N_1 + 1)`` floats.

>>> import numpy as np
>>> g = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])     # the four nearest neighbours
>>> table = EvenTable(g, np.ones(4))
>>> t = np.array([[0.3, 0.0]])
>>> float(table.sin2(t)[0] - 2 * np.sin(0.15) ** 2)  # two neighbours along x see the wave
0.0
"""

from __future__ import annotations

import itertools

import numpy as np

from . import native

__all__ = ["CHUNK", "POINTWISE_MAX", "mirror_symmetric", "EvenTable", "OddTable"]

#: waves evaluated at a time (bounds the workspace)
CHUNK = 512
#: up to this many folded terms (points, times d for a vector stage) the sum runs point by
#: point in C (per-axis tables once per wave, a few multiplications per point); above it the
#: BLAS contraction is faster (measured with 1000 waves: the two cross at 100-150 points)
POINTWISE_MAX = 120


def _pointwise(table):
    """``(g, w)``: the nonzero entries of a folded table, for the C point-by-point sums."""
    g = np.argwhere(table != 0)
    return g, table[tuple(g.T)]


def mirror_symmetric(g):
    """Whether the set of integer points ``g`` (rows) is symmetric under every ``g_j -> -g_j``."""
    g = np.asarray(g, dtype=np.int64)
    if g.size == 0:
        return True
    span = int(np.max(np.abs(g))) + 1
    base = (2 * span + 1) ** np.arange(g.shape[1], dtype=np.int64)
    keys = np.sort((g + span) @ base)
    for j in range(g.shape[1]):
        flipped = g.copy()
        flipped[:, j] *= -1
        if not np.array_equal(keys, np.sort((flipped + span) @ base)):
            return False
    return True


def _fold(g, values, shape=None):
    """``values`` summed onto ``|g|`` (a dense array over ``0..max|g_j|`` per axis)."""
    a = np.abs(np.asarray(g, dtype=np.int64))
    if shape is None:
        shape = tuple(int(v) + 1 for v in a.max(axis=0)) if len(a) else (1,) * a.shape[1]
    flat = np.ravel_multi_index(tuple(a.T), shape)
    return np.bincount(flat, weights=values, minlength=int(np.prod(shape))).reshape(shape)


def _contract(table, factors):
    """``sum_g table[g] prod_j factors[j][:, g_j]`` for each row (wave) of the factors."""
    m = factors[0].shape[0]
    out = factors[0] @ table.reshape(table.shape[0], -1)  # (m, rest): the BLAS step
    for f in factors[1:]:
        out = np.matmul(f[:, None, :], out.reshape(m, f.shape[1], -1))[:, 0]
    return out.reshape(m)


def half_chord_excess(x):
    """``sin^2(x/2) - x^2/4`` without cancellation (its Taylor series below ``|x| = 1``)."""
    x = np.asarray(x, dtype=float)
    out = np.sin(0.5 * x) ** 2 - 0.25 * x**2
    small = np.abs(x) < 1.0
    if np.any(small):
        y = x[small] ** 2
        # -x^4/48 + x^6/1440 - ...: sum_n (-1)^(n+1) 2^(2n-1) (x/2)^(2n) / (2n)!, n >= 2
        term, total = -(y**2) / 48.0, np.zeros_like(y)
        for n in range(2, 12):  # |x| < 1: the 11th term is below 1e-17 of the first
            total += term
            term = -term * y / ((2 * n + 1) * (2 * n + 2))
        out[small] = total
    return out


def sine_deficit(x):
    """``x - sin x`` without cancellation (its Taylor series below ``|x| = 1``)."""
    x = np.asarray(x, dtype=float)
    out = x - np.sin(x)
    small = np.abs(x) < 1.0
    if np.any(small):
        xs = x[small]
        y = xs**2
        term, total = xs * y / 6.0, np.zeros_like(xs)
        for n in range(1, 12):
            total += term
            term = -term * y / ((2 * n + 2) * (2 * n + 3))
        out[small] = total
    return out


class EvenTable:
    """``sum_p c_p sin^2(theta_p/2)`` for weights even under every mirror (a scalar stage).

    ``g``: the particles' grid coordinates (rows, mirror-symmetric); ``c``: their weights."""

    def __init__(self, g, c):
        self.table = _fold(g, np.asarray(c, dtype=float))
        d = self.table.ndim
        self.subsets = [
            (S, self.table.sum(axis=tuple(j for j in range(d) if j not in S)) if len(S) < d else self.table)
            for size in range(1, d + 1)
            for S in itertools.combinations(range(d), size)
        ]
        g, w = _pointwise(self.table)
        small = len(w) <= POINTWISE_MAX and sum(self.table.shape) <= native.FOLD_MAX
        self.points = (g, w, np.array(self.table.shape)) if small else None

    @property
    def nbytes(self):
        """Memory held by the table and its marginals."""
        return sum(a.nbytes for _, a in self.subsets)  # the last subset is the whole table

    def sin2(self, t):
        """The sum for each row of ``t`` (shape ``(m, d)``: ``t_j = phi s_j k_j``)."""
        t = np.atleast_2d(np.asarray(t, dtype=float))
        if self.points is not None:
            return native.folded_sin2(t, *self.points)
        out = np.empty(len(t))
        for lo in range(0, len(t), CHUNK):
            tc = t[lo : lo + CHUNK]
            # u_j(g) = 2 sin^2(g t_j/2) for every axis in one call (padded to the longest axis)
            half = np.sin((0.5 * tc)[:, :, None] * np.arange(max(self.table.shape)))
            u = [2 * half[:, j, :n] ** 2 for j, n in enumerate(self.table.shape)]
            total = np.zeros(len(tc))
            for S, marginal in self.subsets:
                sign = 1.0 if len(S) % 2 else -1.0
                total += sign * _contract(marginal, [u[j] for j in S])
            out[lo : lo + CHUNK] = 0.5 * total
        return out

    def second_moments(self):
        """``sum_p c_p g_{p,j}^2`` per axis (float; the quadratic part of the sum is
        ``sum_j t_j^2`` times these over 4)."""
        d = self.table.ndim
        return np.array(
            [
                np.sum(self.table.sum(axis=tuple(i for i in range(d) if i != j)) * np.arange(n) ** 2)
                for j, n in enumerate(self.table.shape)
            ]
        )

    def sin2_remainder(self, t):
        """``sum_p c_p (sin^2(theta_p/2) - theta_p^2/4)`` for each row of ``t``, without
        cancellation: per axis ``half_chord_excess(g_j t_j)`` (the cross terms of
        ``theta^2`` cancel over the mirrors), plus the products of two or more ``u_j``."""
        t = np.atleast_2d(np.asarray(t, dtype=float))
        out = np.empty(len(t))
        for lo in range(0, len(t), CHUNK):
            tc = t[lo : lo + CHUNK]
            half = np.sin((0.5 * tc)[:, :, None] * np.arange(max(self.table.shape)))
            u = [2 * half[:, j, :n] ** 2 for j, n in enumerate(self.table.shape)]
            total = np.zeros(len(tc))
            for S, marginal in self.subsets:
                if len(S) == 1:
                    j = S[0]
                    excess = half_chord_excess(np.outer(tc[:, j], np.arange(self.table.shape[j])))
                    total += excess @ marginal
                else:
                    sign = 1.0 if len(S) % 2 else -1.0
                    total += 0.5 * sign * _contract(marginal, [u[j] for j in S])
            out[lo : lo + CHUNK] = total
        return out


class OddTable:
    """``sum_p b_p sin(theta_p)`` (a vector, shape ``(m, d)``) for a vector stage's weights
    ``b_{p,a} = c(|x_p|) x_{p,a}/|x_p|``: odd under the mirror of axis ``a``, even under the others.

    ``g``: grid coordinates (rows, mirror-symmetric); ``b``: the weights (rows, Cartesian)."""

    def __init__(self, g, b):
        g = np.asarray(g, dtype=np.int64)
        b = np.asarray(b, dtype=float)
        # b_a sin(g_a t_a) = (b_a sign g_a) sin(|g_a| t_a): fold the even product b_a sign(g_a)
        shape = tuple(int(v) + 1 for v in np.abs(g).max(axis=0))  # one shape for every component
        self.tables = [_fold(g, b[:, a] * np.sign(g[:, a]), shape) for a in range(g.shape[1])]
        stacked = np.stack(self.tables, axis=-1)
        nonzero = np.argwhere(np.any(stacked != 0, axis=-1))
        small = len(nonzero) * g.shape[1] <= POINTWISE_MAX and sum(shape) <= native.FOLD_MAX
        self.points = (nonzero, stacked[tuple(nonzero.T)], np.array(shape)) if small else None

    @property
    def nbytes(self):
        """Memory held by the tables."""
        return sum(a.nbytes for a in self.tables)

    def sin(self, t):
        """The vector sum for each row of ``t`` (shape ``(m, d)``)."""
        t = np.atleast_2d(np.asarray(t, dtype=float))
        if self.points is not None:
            return native.folded_sin(t, *self.points)
        d = len(self.tables)
        out = np.empty((len(t), d))
        for lo in range(0, len(t), CHUNK):
            tc = t[lo : lo + CHUNK]
            shape = self.tables[0].shape
            angle = tc[:, :, None] * np.arange(max(shape))
            cos_all, sin_all = np.cos(angle), np.sin(angle)
            cos = [cos_all[:, j, :n] for j, n in enumerate(shape)]
            sin = [sin_all[:, j, :n] for j, n in enumerate(shape)]
            for a, table in enumerate(self.tables):
                out[lo : lo + CHUNK, a] = _contract(table, [sin[j] if j == a else cos[j] for j in range(d)])
        return out

    def first_moments(self):
        """``sum_p b_{p,a} g_{p,a}`` per axis (the linear part of component ``a`` is ``t_a``
        times it)."""
        d = len(self.tables)
        out = []
        for a, table in enumerate(self.tables):
            marginal = table.sum(axis=tuple(i for i in range(d) if i != a))
            out.append(np.sum(marginal * np.arange(table.shape[a])))
        return np.array(out)

    def sin_remainder(self, t):
        """``sum_p b_{p,a} (g_{p,a} t_a - sin theta_p)`` per row of ``t`` and axis ``a``, without
        cancellation: ``sine_deficit(g_a t_a)`` plus ``sin(g_a t_a)`` times the products of
        ``u_j = 2 sin^2(g_j t_j/2)`` over the other axes."""
        t = np.atleast_2d(np.asarray(t, dtype=float))
        d = len(self.tables)
        shape = self.tables[0].shape
        out = np.empty((len(t), d))
        for lo in range(0, len(t), CHUNK):
            tc = t[lo : lo + CHUNK]
            angle = tc[:, :, None] * np.arange(max(shape))
            sin_all, half = np.sin(angle), np.sin(0.5 * angle)
            sin = [sin_all[:, j, :n] for j, n in enumerate(shape)]
            u = [2 * half[:, j, :n] ** 2 for j, n in enumerate(shape)]
            for a, table in enumerate(self.tables):
                others = [j for j in range(d) if j != a]
                marginal = table.sum(axis=tuple(others))
                total = sine_deficit(np.outer(tc[:, a], np.arange(shape[a]))) @ marginal
                # sin(g_a t_a) (1 - prod_{j != a} (1 - u_j)) over the subsets of the other axes
                for size in range(1, d):
                    for S in itertools.combinations(others, size):
                        keep = tuple(sorted((a,) + S))
                        part = table.sum(axis=tuple(j for j in range(d) if j not in keep)) if len(keep) < d else table
                        factors = [sin[j] if j == a else u[j] for j in keep]
                        sign = 1.0 if size % 2 else -1.0
                        total += sign * _contract(part, factors)
                out[lo : lo + CHUNK, a] = total
        return out
