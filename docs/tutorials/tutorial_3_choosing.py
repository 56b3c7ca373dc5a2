"""
Choosing a kernel and h/dx
==========================

For the difference Laplacian, which kernel reaches a damping error below ``1e-3`` at a
wave 20 support radii long with the fewest neighbours? The multiplier's error over
``h/dx`` shows the trade-off, and the orders say how it will scale.
"""

# %%
import matplotlib.pyplot as plt
import numpy as np

import symsph

kernels = ["wendland_c2", "wendland_c4", "cubic_spline", "quintic_spline"]
hdx = np.arange(2, 41)
fig, ax = plt.subplots(figsize=(5, 3.2))
for name in kernels:
    d = symsph.dispersion("difference", name)
    B = np.abs(d.error(20.0, 1.0 / hdx))
    ax.semilogy(hdx, B, label=name)
    first = hdx[np.argmax(B < 1e-3)] if (B < 1e-3).any() else None
    print(f"{name:15s} order_phi = {d.order_phi}, order_K = {d.order_K}, |B| < 1e-3 from h/dx = {first}")
ax.axhline(1e-3, color="0.6", lw=0.8)
ax.set_xlabel(r"$h/\Delta x$ (support radius over spacing)")
ax.set_ylabel(r"$|B|$ at $K = 20$")
ax.legend(fontsize=8)
fig.tight_layout()
