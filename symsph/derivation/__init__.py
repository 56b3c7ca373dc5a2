"""Symbolic derivation: Fourier substitution on the lattice (dispersion relations as
lattice sums) and their expansions in ``phi`` and ``1/K`` (orders, leading terms)."""
