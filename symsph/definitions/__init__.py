"""What an SPH discretisation is made of: exact kernels and operators declared as
neighbour sums (schemes for one field, systems of equations for sound waves)."""
