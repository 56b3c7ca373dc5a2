"""Numbers from the derived lattice sums: compiled float evaluators (bottom: the C
kernels) and the mpmath reference."""
