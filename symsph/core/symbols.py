"""The symbols shared by every stage of the derivation.

Conventions (see the README): the kernel support radius is ``h``,
``q = |x|/h`` lies in ``[0, 1]``, ``phi = dx/h``, ``K = lambda/h`` and
``kappa = k h = 2 pi / K``.  ``N = floor(1/phi)`` is the number of
neighbours on each side that the kernel support can reach.
"""

import sympy as sp

__all__ = ["q", "j", "K", "phi", "N", "kappa", "theta"]

q = sp.Symbol("q", nonnegative=True)  # dimensionless distance |x|/h
j = sp.Symbol("j", integer=True, positive=True)  # neighbour index
K = sp.Symbol("K", positive=True)  # wavelength in support radii
phi = sp.Symbol("phi", positive=True)  # particle spacing in support radii
N = sp.Symbol("N", integer=True, positive=True)  # floor(1/phi)
kappa = sp.Symbol("kappa", positive=True)  # k h = 2 pi / K
theta = sp.Symbol("theta", positive=True)  # k dx = kappa phi
