"""Foundation shared by every layer: errors, symbols, the validator, lattice geometry,
integrator polynomials and the cache.  Imports nothing else from symsph."""
