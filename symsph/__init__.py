"""symsph: exact dispersion analysis of SPH Laplacians.

From a declared neighbour-sum operator symsph derives the exact lattice
multiplier ``M(K, phi) = omega_SPH / omega_exact``, its expansions in
``phi = dx/h`` and ``1/K`` (``K = lambda/h``, ``h`` the support radius), the
orders of approximation and convergence verdicts, and fast, cancellation-free
numeric evaluators checked against high-precision lattice sums.

>>> import symsph
>>> symsph.SCHEMES
('direct', 'difference', 'nested', 'brookshaw')
>>> d = symsph.dispersion("brookshaw", "wendland_c2")
>>> d.order_phi, d.order_phi_generic
(4, 3)
"""

__version__ = "0.1.0"

from .cache import clear_cache
from .dispersion import Dispersion, dispersion, orders
from .errors import DomainError, KernelError, SchemeError, SymsphError, UnknownNameError
from .kernels import KERNELS, Kernel, kernel, pysph_to_symsph, symsph_to_pysph
from .schemes import SCHEMES, NeighbourSum, Scheme, scheme
from .stability import dt_coefficient, stability_margin

__all__ = [
    "dispersion", "Dispersion", "orders",
    "kernel", "Kernel", "KERNELS", "pysph_to_symsph", "symsph_to_pysph",
    "scheme", "Scheme", "NeighbourSum", "SCHEMES",
    "stability_margin", "dt_coefficient",
    "clear_cache",
    "SymsphError", "UnknownNameError", "KernelError", "SchemeError", "DomainError",
]
