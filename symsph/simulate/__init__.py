"""Independent periodic particle codes: the check of the dispersion and sound analyses
(1D, and the Laplacians on the 2D and 3D lattices: :func:`mode_decay`).

They share no derivation code with the rest of symsph (no schemes, lattice sums,
expansions or evaluators): the operators are written out as pairwise sums in physical
space.  The only symsph pieces used are kernel values, the lattice geometry rule, the
integrators' amplification polynomials and the validator (:mod:`symsph.core`); the test
suite checks this import graph.

>>> r = mode_multiplier("difference", "wendland_c2", K=10.0, phi=0.1)
>>> r.n_particles, r.n_wavelengths
(100, 1)
"""

from .diffusion import (
    REQUIRED_ACCURACY,
    SCHEMES,
    BurgersResult,
    GrowthResult,
    Laplacian,
    ModeResult,
    SimulationWarning,
    burgers,
    cole_hopf,
    growth_run,
    mode_multiplier,
    order_in_K,
    order_in_phi,
    stiffness_bound,
)
from .diffusion_nd import NdModeResult, mode_decay
from .particles import SAFETY, Neighbours, neighbours, realise_lattice, stable_dt, step
from .finite_amplitude import FiniteAmplitudeResult, finite_amplitude_wave, spectral_reference
from .sound import SoundDecayResult, SoundModeResult, sound_decay, sound_mode

__all__ = [
    "SCHEMES",
    "mode_decay",
    "NdModeResult",
    "SAFETY",
    "Neighbours",
    "neighbours",
    "Laplacian",
    "stiffness_bound",
    "stable_dt",
    "step",
    "ModeResult",
    "mode_multiplier",
    "realise_lattice",
    "GrowthResult",
    "growth_run",
    "cole_hopf",
    "BurgersResult",
    "burgers",
    "order_in_K",
    "order_in_phi",
    "REQUIRED_ACCURACY",
    "SimulationWarning",
    "SoundModeResult",
    "sound_mode",
    "SoundDecayResult",
    "sound_decay",
    "FiniteAmplitudeResult",
    "finite_amplitude_wave",
    "spectral_reference",
]
