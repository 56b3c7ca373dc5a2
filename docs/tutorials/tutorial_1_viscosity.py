"""
How wrong is my viscosity?
==========================

A PySPH user runs ``LaminarViscosity`` with the cubic spline at ``hdx = 1.3``. How fast
does it damp a shear wave of a given length, compared with the exact ``nu k^2``? symsph
reads the operator in PySPH's own units and answers with the exact lattice sum.
"""

# %%
# The operator in the code's conventions: ``hdx = h_PySPH/dx``, PySPH's ``h`` half of
# symsph's support radius for the cubic spline.
import matplotlib.pyplot as plt
import numpy as np

from symsph import codes

op = codes.pysph("wc.viscosity.LaminarViscosity", "CubicSpline", hdx=1.3, nu=0.01)
print(op.scheme, op.kernel, op.K_phi(20.0))

# %%
# The multiplier ``M = rate / (nu k^2)`` for waves 4 to 200 particle spacings long: 1 is
# exact, below 1 the wave is damped too slowly.
lengths = np.geomspace(4, 200, 60)
M = np.array([op.wavelength_multiplier(L) for L in lengths])
fig, ax = plt.subplots(figsize=(5, 3.2))
ax.semilogx(lengths, M - 1)
ax.axhline(0, color="0.6", lw=0.8)
ax.set_xlabel(r"wavelength $\lambda/\Delta x$")
ax.set_ylabel(r"$B = M - 1$")
ax.set_title("LaminarViscosity, CubicSpline, hdx = 1.3")
fig.tight_layout()

# %%
# A 20-spacing wave: the relative error of the damping rate, in float64 and as the
# 50-digit lattice sum.
print(f"B(20 dx) = {op.wavelength_multiplier(20.0) - 1:.6f}")
