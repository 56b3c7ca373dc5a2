"""High-precision reference: the exact lattice sum evaluated with mpmath.

This path shares only the derived lattice integrands ``F_i(q; K)`` with the
fast evaluators: it sums ``phi * sum_{j=1}^{N} F_i(j phi)`` term by term at the
requested precision (no continuum split, no Euler--Maclaurin series, no
closed form), so it is the yardstick the orders and the float evaluators are
tested against.  Its cost grows like ``N = floor(1/phi)``.

The lattice geometry is :mod:`symsph.core.geometry`'s: a float ``1/phi`` within
``SNAP_ULPS`` ulps of an integer ``n`` means ``phi = 1/n`` exactly; other floats are
taken at their exact binary value.
"""

from __future__ import annotations

import mpmath
import numpy as np
import sympy as sp

from ..core import validate
from ..core.geometry import SNAP_ULPS, exact_phi
from ..core.symbols import K, phi, q

__all__ = ["ReferenceEvaluator"]


class ReferenceEvaluator:
    """mpmath lattice sums for one :class:`~symsph.asymptotics.ConcreteMultiplier`."""

    def __init__(self, cm):
        self.cm = cm
        self._pieces = []
        for s in cm.sums:
            pieces = []
            for a, b, expr in s.integrand_pieces():
                pieces.append((sp.Rational(a), sp.Rational(b), sp.lambdify((q, K), expr, "mpmath")))
            self._pieces.append(pieces)
        self._E = sp.lambdify((K, phi) + tuple(cm.symbols), cm.combination, "mpmath")

    @staticmethod
    def exact_phi(ph):
        """``(phi, N)`` with ``phi`` an mpmath number at the working precision
        (``1/n`` exactly on integer lattices, :func:`symsph.core.geometry.exact_phi`)."""
        fr, N = exact_phi(ph)
        return mpmath.mpf(fr.numerator) / fr.denominator, N

    def _lattice_sum(self, pieces, Kv, ph, N, edge="exclude"):
        tol = mpmath.mpf(SNAP_ULPS) * mpmath.mpf(2) ** -52
        bounds = [(mpmath.mpf(a.p) / a.q, mpmath.mpf(b.p) / b.q, f) for a, b, f in pieces]
        total = mpmath.mpf(0)
        for jj in range(1, N + 1):
            x = jj * ph
            for i, (a, b, f) in enumerate(bounds):
                # a lattice point within a few ulps of a breakpoint lies on it (right piece);
                # one on the edge q = 1 interacts only with edge="include" (the inside limit)
                on_b = abs(x - b) <= tol * b
                if (x >= a or abs(x - a) <= tol * a) and x < b and not on_b:
                    total += f(x, Kv)
                    break
                if on_b and edge == "include" and i == len(bounds) - 1 and b == 1:
                    total += f(b, Kv)
                    break
        return ph * total

    def multiplier(self, K_value, phi_value, dps=50, edge="exclude"):
        """``M`` to ``dps`` significant digits (scalar).  The ``mpf`` returned carries that
        precision (it is rounded inside the working precision, not on the way out).
        ``edge="include"``: a neighbour exactly at ``q = 1`` interacts (inside limits)."""
        with mpmath.workdps(dps + 10):
            ph, N = self.exact_phi(phi_value)
            Kv = mpmath.mpf(float(K_value)) if not isinstance(K_value, mpmath.mpf) else K_value
            sums = [self._lattice_sum(p, Kv, ph, N, edge) for p in self._pieces]
            value = self._E(Kv, ph, *sums)
        with mpmath.workdps(dps):
            return +value

    def error(self, K_value, phi_value, dps=50, edge="exclude"):
        """``B = M - 1`` to ``dps`` significant digits (precision raised when ``B`` is tiny)."""
        extra = 10
        for _ in range(6):
            with mpmath.workdps(dps + extra):
                B = self.multiplier(K_value, phi_value, dps + extra, edge) - 1
                if B == 0 or mpmath.log10(abs(B)) > -extra + 5:
                    break
                extra = int(-mpmath.log10(abs(B))) + 20
        with mpmath.workdps(dps):
            return +B

    def evaluate(self, K_in, phi_in, dps=50, what="multiplier", edge="exclude"):
        """Vectorised wrapper: an object array of mpmath numbers (or a scalar).

        The cost is ``N = floor(1/phi)`` kernel evaluations per point at ``dps`` digits; the
        work is estimated and refused above the time budget before it starts."""
        dps = validate.precision(dps)
        Kv, ph = validate.resolution(K_in, phi_in)
        terms = float(np.sum(np.floor(1.0 / ph))) * len(self._pieces)
        # measured: about 6 microseconds per lattice term at 50 digits, growing like dps^1.6
        validate.check_time(
            terms * 6e-6 * (dps / 50) ** 1.6,
            f"the {dps}-digit reference sum",
            "use fewer points, fewer digits or a larger phi",
        )
        fn = self.multiplier if what == "multiplier" else self.error
        out = np.empty(Kv.shape, dtype=object)
        for idx in np.ndindex(Kv.shape):
            out[idx] = fn(Kv[idx], ph[idx], dps, edge)
        return out if out.ndim else out[()]
