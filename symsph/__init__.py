"""symsph: exact dispersion analysis of SPH discretisations.

From a declared neighbour-sum operator symsph derives the exact lattice
multiplier ``M(K, phi) = omega_SPH / omega_exact``, its expansions in
``phi = dx/h`` and ``1/K`` (``K = lambda/h``, ``h`` the support radius), the
orders of approximation and convergence verdicts, and fast, cancellation-free
numeric evaluators checked against high-precision lattice sums.

The package is layered; each layer imports only the ones above it in this list
(``tests/test_layers.py`` checks the import graph):

* :mod:`symsph.core` -- errors, symbols, the validator, lattice geometry, integrators, cache
* :mod:`symsph.definitions` -- kernels and operators declared as neighbour sums
* :mod:`symsph.derivation` -- Fourier substitution on the lattice and the expansions
* :mod:`symsph.numeric` -- compiled float evaluators and the mpmath reference
* :mod:`symsph.analysis` -- dispersion relations, orders, stability, time steps, sound waves
* :mod:`symsph.studies` -- scenes, the report and the command line
* :mod:`symsph.simulate` -- independent particle codes (kernel values only)

Heavy layers load on first use, so ``import symsph`` costs little more than SymPy.

>>> import symsph
>>> symsph.SCHEMES
('direct', 'difference', 'nested', 'brookshaw')
>>> d = symsph.dispersion("brookshaw", "wendland_c2")
>>> d.order_phi, d.order_phi_generic
(4, 3)
"""

__version__ = "0.2.0"

import importlib as _importlib

from .core.errors import DomainError, KernelError, ResourceError, SchemeError, SymsphError, UnknownNameError
from .core.settings import settings
from .definitions.kernels import KERNELS, Kernel, kernel
from .definitions.lattices import LATTICES, Lattice, lattice
from .definitions.schemes import SCHEMES, NeighbourSum, Scheme, scheme

# name -> (module, attribute or None for the module itself), loaded on first access
_LAZY = {
    "dispersion": ("symsph.analysis.dispersion", "dispersion"),
    "Dispersion": ("symsph.analysis.dispersion", "Dispersion"),
    "orders": ("symsph.analysis.dispersion", "orders"),
    "stability_margin": ("symsph.analysis.stability", "stability_margin"),
    "dt_coefficient": ("symsph.analysis.stability", "dt_coefficient"),
    "zone_stability": ("symsph.analysis.lattice_stability", "zone_stability"),
    "clear_cache": ("symsph.core.cache", "clear_cache"),
    "stability": ("symsph.analysis.stability", None),
    "sound": ("symsph.analysis.sound", None),
    "codes": ("symsph.analysis.codes", None),
    "advise": ("symsph.analysis.advice", "advise"),
    "pysph_to_symsph": ("symsph.analysis.codes", "pysph_to_symsph"),
    "monaghan_alpha": ("symsph.analysis.sound_dissipation", "monaghan_alpha"),
    "monaghan_viscosity": ("symsph.analysis.sound_dissipation", "monaghan_viscosity"),
    "symsph_to_pysph": ("symsph.analysis.codes", "symsph_to_pysph"),
    "simulate": ("symsph.simulate", None),
    "scenes": ("symsph.studies.scenes", None),
    "cache": ("symsph.core.cache", None),
}

__all__ = [
    "dispersion",
    "Dispersion",
    "orders",
    "kernel",
    "Kernel",
    "KERNELS",
    "lattice",
    "Lattice",
    "LATTICES",
    "pysph_to_symsph",
    "symsph_to_pysph",
    "scheme",
    "Scheme",
    "NeighbourSum",
    "SCHEMES",
    "stability_margin",
    "dt_coefficient",
    "zone_stability",
    "stability",
    "sound",
    "codes",
    "advise",
    "simulate",
    "scenes",
    "monaghan_alpha",
    "monaghan_viscosity",
    "clear_cache",
    "settings",
    "SymsphError",
    "UnknownNameError",
    "KernelError",
    "SchemeError",
    "DomainError",
    "ResourceError",
]


def __getattr__(name):
    if name in _LAZY:
        module, attr = _LAZY[name]
        mod = _importlib.import_module(module)
        value = mod if attr is None else getattr(mod, attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'symsph' has no attribute {name!r}")


def __dir__():
    return sorted(set(__all__) | {"__version__"})
