"""
Sound waves and their damping
=============================

A weakly compressible SPH fluid: continuity density, symmetric pressure gradient, a
Brookshaw viscosity. symsph derives its dispersion relation from the declared particle
equations; here we read the phase-speed and damping errors along the wavelength.
"""

# %%
import matplotlib.pyplot as plt
import numpy as np

from symsph import sound

w = sound.wave("continuity/symmetric/brookshaw", "wendland_c4", nu=0.01)
K = np.geomspace(1.0, 200.0, 80)  # wavelength in support radii
phi = 0.1  # dx/h: 10 particles per support radius

# %%
# The forward root ``omega/(c k)`` against the continuum PDE's root.
phase = w.phase_speed_error(K, phi)
damping = w.damping_error(K, phi)
fig, ax = plt.subplots(figsize=(5, 3.2))
ax.loglog(K, np.abs(phase), label="phase speed")
ax.loglog(K, np.abs(damping), label="damping")
ax.set_xlabel(r"$K = \lambda/h$")
ax.set_ylabel("relative error")
ax.legend()
fig.tight_layout()

# %%
# Is the lattice stable at this spacing? The verdict is certified over every wavenumber.
v = w.lattice_stability(phi)
print(v.verdict, "| long waves:", w.long_wave_stability()[0], "| continuum:", w.continuum_stability().verdict)
