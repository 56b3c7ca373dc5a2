"""Figures of scene outputs (matplotlib, Agg backend, deterministic PDF metadata)."""

from __future__ import annotations

import numpy as np

__all__ = ["scene_figure", "pyplot"]


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (imported on first use)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def scene_figure(kind, params, payload):
    """The figure of one scene output (``adr_curve``, ``error_map`` or ``stability_map``)."""
    plt = pyplot()
    if kind == "adr_curve":
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for label, r in payload.items():
            B = np.array(r["B"])
            ax.loglog(r["phi"], np.abs(B), "o-", ms=2.5, lw=0.8, label=label)
        ax.set_xlabel(r"$\phi = \Delta x/h$")
        ax.set_ylabel(r"$|B|$")
        ax.set_title(f"K = {params['K']:g}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        return fig
    n = len(payload)
    fig, axes = plt.subplots(1, n, figsize=(2.8 * n, 2.6), squeeze=False)
    if kind == "stability_map":
        for ax, (label, r) in zip(axes[0], payload.items()):
            sign = np.array(r["sign"], dtype=float)
            sign[sign == 0] = np.nan
            ax.pcolormesh(r["K"], r["phi"], sign, shading="auto", cmap="coolwarm_r", vmin=-1.5, vmax=1.5,
                          rasterized=True)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(label, fontsize=7)
            ax.set_xlabel("$K$")
        axes[0][0].set_ylabel(r"$\phi$")
        return fig
    im = None
    for ax, (label, r) in zip(axes[0], payload.items()):
        B = np.array([[np.nan if v is None else v for v in row] for row in r["B"]], dtype=float)
        L = np.log10(np.maximum(np.abs(B), 1e-17))
        im = ax.pcolormesh(r["K"], r["phi"], L, shading="auto", vmin=-12, vmax=0, rasterized=True)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(label, fontsize=7)
        ax.set_xlabel("$K$")
    axes[0][0].set_ylabel(r"$\phi$")
    fig.colorbar(im, ax=list(axes[0]), label=r"$\log_{10}|B|$")
    return fig
