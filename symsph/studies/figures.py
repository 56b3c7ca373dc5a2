"""Figures of scene outputs (matplotlib, Agg backend, deterministic PDF metadata)."""

from __future__ import annotations

import numpy as np

__all__ = ["scene_figure", "pyplot", "legend_problems", "grid"]


def grid(rows):
    """A JSON array (nested lists; ``null`` where there is no value) as floats with NaN."""
    return np.array([[np.nan if v is None else v for v in row] for row in rows], dtype=float)


def legend_problems(fig):
    """What a reader of ``fig``'s legends would miss or misread: a labelled series whose
    label is in no legend of the figure, a legend entry that names no plotted series, a
    label listed twice in one legend, and a figure with labelled series but no legend.
    (Series a legend should skip are unlabelled, or labelled with a leading ``_``.)"""
    series = {}
    for ax in fig.axes:
        for artist in ax.get_legend_handles_labels()[0]:
            series.setdefault(artist.get_label(), []).append(ax)
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    legends += list(getattr(fig, "legends", []))
    shown = []
    problems = []
    for leg in legends:
        texts = [t.get_text() for t in leg.get_texts()]
        for text in sorted({t for t in texts if texts.count(t) > 1}):
            problems.append(f"legend lists {text!r} twice")
        shown.extend(texts)
    if series and not legends:
        problems.append(f"{len(series)} labelled series and no legend")
    elif legends:
        problems += [f"series {label!r} is in no legend" for label in series if label not in shown]
        problems += [f"legend entry {text!r} names no series" for text in dict.fromkeys(shown) if text not in series]
    return problems


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def scene_figure(kind, params, payload):
    """The figure of one scene output (``adr_curve``, ``error_map``, ``stability_map``,
    ``anisotropy``, ``zone_map``, ``sound_curve`` or ``sound_spurious``)."""
    plt = pyplot()
    if kind == "anisotropy":
        return anisotropy_figure(plt, payload)
    if kind == "zone_map":
        return zone_map_figure(plt, payload)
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
    if kind == "sound_curve":
        return _sound_curve(plt, params, payload)
    if kind == "sound_spurious":
        return _sound_spurious(plt, params, payload)
    n = len(payload)
    fig, axes = plt.subplots(1, n, figsize=(2.8 * n, 2.6), squeeze=False)
    if kind == "stability_map":
        lo, hi = damping_range(payload.values())
        im = None
        for ax, (label, r) in zip(axes[0], payload.items()):
            im = draw_damping_map(ax, r, lo, hi)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(label, fontsize=7)
            ax.set_xlabel("$K$")
        axes[0][0].set_ylabel(r"$\phi$")
        fig.colorbar(im, ax=list(axes[0]), label=r"$\log_{10}M$ ($M\geq0$)")
        return fig
    im = None
    for ax, (label, r) in zip(axes[0], payload.items()):
        B = grid(r["B"])
        L = np.log10(np.maximum(np.abs(B), 1e-17))
        im = ax.pcolormesh(r["K"], r["phi"], L, shading="auto", vmin=-12, vmax=0, rasterized=True)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(label, fontsize=7)
        ax.set_xlabel("$K$")
    axes[0][0].set_ylabel(r"$\phi$")
    fig.colorbar(im, ax=list(axes[0]), label=r"$\log_{10}|B|$")
    return fig


DAMPING_FLOOR = -8.0  # log10 M below this is drawn as the floor colour (M = 0 exactly included)


def damping_range(maps):
    """``(lo, hi)`` of ``log10 M`` over the stable cells of stability maps, clipped at DAMPING_FLOOR."""
    values = []
    for r in maps:
        L = grid(r["log10_abs_M"])
        values.append(L[(np.array(r["sign"]) > 0) & np.isfinite(L)])
    values = np.concatenate(values) if values else np.array([])
    if not values.size:
        return DAMPING_FLOOR, 0.0
    return max(DAMPING_FLOOR, float(np.floor(values.min()))), float(np.ceil(values.max()))


def draw_damping_map(ax, r, lo, hi):
    """One stability map: ``log10 M`` where ``M >= 0`` (how strongly the mode is damped relative to
    the exact operator), red where ``M < 0`` (tensile-unstable), grey where unresolvable."""
    from matplotlib.colors import ListedColormap

    sign = np.array(r["sign"])
    L = grid(r["log10_abs_M"])
    ax.set_facecolor("0.8")
    stable = np.where(sign > 0, np.clip(L, lo, hi), np.nan)
    im = ax.pcolormesh(
        r["K"], r["phi"], stable, shading="auto", cmap="viridis", vmin=lo, vmax=max(hi, lo + 1), rasterized=True
    )
    if (sign < 0).any():
        ax.pcolormesh(
            r["K"],
            r["phi"],
            np.where(sign < 0, 1.0, np.nan),
            shading="auto",
            cmap=ListedColormap(["tab:red"]),
            vmin=0,
            vmax=2,
            rasterized=True,
        )
    return im


def _signed_loglog(ax, x, y, style, label):
    """``|y|`` on log axes, filled markers where ``y > 0`` and open ones where ``y < 0``
    (a dip of ``|y|`` is then visibly a sign change)."""
    x, y = np.asarray(x, dtype=float), np.array([np.nan if v is None else v for v in y], dtype=float)
    (line,) = ax.loglog(x, np.abs(y), style, lw=0.9, label=label)
    neg = y < 0
    ax.loglog(x[~neg], np.abs(y[~neg]), "o", ms=2.5, color=line.get_color(), ls="none")
    ax.loglog(x[neg], np.abs(y[neg]), "o", ms=2.5, mfc="none", color=line.get_color(), ls="none")


def _sound_curve(plt, params, payload):
    """Phase-speed and damping errors against ``K`` or ``phi`` (two panels)."""
    along = "K" if isinstance(params["K"], dict) else "phi"
    damped = any(r.get("damping_error") is not None for r in payload.values())
    fig, axes = plt.subplots(1, 2 if damped else 1, figsize=(9 if damped else 5, 3.4), squeeze=False)
    for label, r in payload.items():
        if "refused" in r:
            continue
        _signed_loglog(axes[0][0], r[along], r["phase_error"], "-", label)
        if damped and r["damping_error"] is not None:
            _signed_loglog(axes[0][1], r[along], r["damping_error"], "-", label)
    xlabel = "$K = \\lambda/h$" if along == "K" else r"$\phi = \Delta x/h$"
    fixed = f"$\\phi = {params['phi']:g}$" if along == "K" else f"$K = {params['K']:g}$"
    for ax, name in zip(axes[0], ("phase-speed error", "damping error")):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"|{name}|")
        ax.set_title(f"{name}, {fixed} (open: negative)", fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=6)  # the phase panel has every formulation
    fig.tight_layout()
    return fig


def _sound_spurious(plt, params, payload):
    """Logarithmic decrement per period of the shock-capturing terms against ``K``."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), squeeze=False)
    for ax, idx, name in ((axes[0][0], 0, "artificial viscosity"), (axes[0][1], 1, "delta-SPH")):
        strength = None
        for kern, rows in payload.items():
            r = rows[idx]
            strength = r["strength"]
            if "refused" in r:
                continue
            for ph, dec in zip(r["phi"], r["decrement"]):
                d = np.array([np.nan if v is None else v for v in dec], dtype=float)
                ax.loglog(r["K"], d, "-", lw=0.9, label=f"{kern}, $\\phi$ = {ph:g}")
            ax.loglog(r["K"], r["limit"], "k--", lw=0.8, label=f"$2\\pi^2\\nu_{{eff}}/K$ ({kern})")
        ax.set_title(f"{name} ({'alpha' if idx == 0 else 'delta'} = {strength:g})", fontsize=8)
        ax.set_xlabel(r"$K = \lambda/h$")
        ax.set_ylabel("amplitude lost per period (log)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=5)
    fig.tight_layout()
    return fig


def anisotropy_figure(plt, payload):
    """``M`` over directions, one panel per (scheme, kernel): polar curves per ``K`` on a 2D
    lattice; on a 3D lattice ``M`` along the axis, face and body diagonals against ``K``."""
    n = len(payload)
    first = next(iter(payload.values()))
    polar = "angle" in first
    cols = min(n, 4)
    rows = -(-n // cols)
    fig = plt.figure(figsize=(2.6 * cols, 2.7 * rows))
    for i, (label, r) in enumerate(payload.items()):
        ax = fig.add_subplot(rows, cols, i + 1, projection="polar" if polar else None)
        if polar:
            theta = np.append(r["angle"], r["angle"][0])
            for c in r["curves"]:
                ax.plot(theta, np.append(c["M"], c["M"][0]), lw=0.9, label=f"$K={c['K']:g}$")
            ax.set_rlabel_position(22.5)
            ax.tick_params(labelsize=6)
        else:
            K = [c["K"] for c in r["curves"]]
            for j, e in enumerate(r["directions"]):
                name = "(" + ",".join(str(int(v)) for v in e) + ")"
                ax.semilogx(K, [c["M"][j] for c in r["curves"]], "o-", ms=3, lw=0.8, label=name)
            ax.set_xlabel("$K$")
            ax.set_ylabel("$M$")
        ax.set_title(label, fontsize=7)
        if i == 0:
            ax.legend(fontsize=6, loc="lower left", bbox_to_anchor=(-0.25, -0.3) if polar else None)
    fig.tight_layout()
    return fig


def zone_map_figure(plt, payload):
    """``M`` over the Brillouin zone (``k dx`` in the plane ``k_z = 0``), one panel per
    (scheme, kernel), one colour scale; the contour ``M = 0`` where ``M`` changes sign."""
    n = len(payload)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.5 * cols + 0.8, 2.4 * rows), squeeze=False)
    lo = min(r["M_min"] for r in payload.values())
    # M = 1 is exact: the scale stops a little above it (the direct form's M grows without
    # bound at long waves, K^2 phi^beta, and would flatten every other panel's colours)
    hi = min(max(r["M_max"] for r in payload.values()), 1.25)
    clipped = max(r["M_max"] for r in payload.values()) > hi
    im = None
    for ax, (label, r) in zip(axes.ravel(), payload.items()):
        M = grid(r["M"])
        k = np.array(r["k_dx"])
        im = ax.pcolormesh(k, k, M, shading="auto", vmin=min(lo, 0.0), vmax=hi, cmap="viridis", rasterized=True)
        if np.nanmin(M) < 0 < np.nanmax(M):
            ax.contour(k, k, np.ma.masked_invalid(M), levels=[0.0], colors="red", linewidths=0.8)
        ax.set_aspect("equal")
        ax.set_title(label, fontsize=7)
        ax.set_xlabel(r"$k_x\,\Delta x$")
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    axes[0][0].set_ylabel(r"$k_y\,\Delta x$")
    fig.colorbar(im, ax=list(axes.ravel()[:n]), label="$M$", extend="max" if clipped else "neither")
    return fig
