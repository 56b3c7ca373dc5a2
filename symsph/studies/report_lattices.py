"""The report's section "Two and three dimensions", from the scenes ``13_lattice_orders_square``
... ``17_lattice_fcc`` and ``benchmarks/results/lattice_sums.json`` (every number inserted from
their results when the report is built)."""

from __future__ import annotations

import json

import sympy as sp

__all__ = ["section_lattices", "LATTICE_SUMS_JSON"]

LATTICE_SUMS_JSON = ("benchmarks", "results", "lattice_sums.json")
_SCENES = ("13_lattice_orders_square", "14_lattice_orders_cubic", "15_lattice_square", "16_lattice_hexagonal")


def _lattice_table():
    from ..definitions.lattices import LATTICES, lattice

    rows = []
    for name in LATTICES:
        lat = lattice(name)
        rows.append(
            rf"{name} & {lat.dimension} & ${sp.latex(lat.volume)}$ & {lat.coordination} & "
            rf"{lat.neighbour_number(0.5):.1f} & {lat.neighbour_number(0.25):.1f} \\"
        )
    return (
        r"\begin{table}[htbp]\centering\footnotesize\caption{The lattices: volume per particle $V$ in units "
        r"of $\Delta x^d$ ($\Delta x$ the nearest-neighbour distance), nearest neighbours, and the neighbour "
        r"number $N_H=V_dh^d/V$ at $\phi=1/2$ and $1/4$.}"
        r"\begin{tabular}{lrlrrr}\hline lattice & $d$ & $V$ & neighbours & $N_H(\tfrac12)$ & $N_H(\tfrac14)$ \\ \hline"
        + "\n"
        + "\n".join(rows)
        + "\n"
        + r"\hline\end{tabular}\end{table}"
    )


def _convergence(r):
    if r["unconditional"]:
        return "unconditional"
    if r["converges"]:
        return f"${sp.latex(sp.sympify(r['condition']))}\\to0$"
    return "no"


def _order(r):
    if r["order_phi"] is None:
        return "--"
    text = sp.latex(sp.Rational(r["order_phi"]))
    return f"${text}$" + ("" if r["absolutely_convergent"] else "$^*$")


def _orders_table(two, three):
    by3 = {(r["scheme"], r["kernel"]): r for r in three}
    lines = [
        r"\begin{table}[htbp]\centering\footnotesize\caption{Orders on 2D and 3D lattices, derived by "
        r"Poisson summation from the declared operators and the kernels' $d$-dimensional members: the "
        r"envelope order of $M-M_0$ in $\phi$ at fixed $K$, and the order of $M_0-1$ in $1/K$. "
        r"$^*$: not above $d$, so the alias sum converges only conditionally and the exponent holds to "
        r"within a logarithm.}",
        r"\begin{tabular}{llllll}\hline scheme & kernel & $\phi$ (2D) & $\phi$ (3D) & $1/K$ & convergence (2D / 3D) \\ \hline",
    ]
    for r in two:
        r3 = by3.get((r["scheme"], r["kernel"]))
        conv = _convergence(r)
        if r3 is not None and _convergence(r3) != conv:
            conv += " / " + _convergence(r3)
        lines.append(
            rf"{r['scheme']} & \texttt{{{r['kernel'].replace('_', chr(92) + '_')}}} & {_order(r)} & "
            rf"{_order(r3) if r3 else '--'} & {r['order_K'] if r['order_K'] is not None else '--'} & {conv} \\"
        )
    lines.append(r"\hline\end{tabular}\end{table}")
    return "\n".join(lines)


def _stability_table(results, lattice_name, num):
    phis = next(iter(results.values()))["phi"]
    lines = [
        rf"\begin{{table}}[htbp]\centering\footnotesize\caption{{Certified stability over the whole Brillouin "
        rf"zone on the {lattice_name} lattice: the verdict at each $\phi$, with $\min M$ over the zone and, "
        rf"where stable, the RK4 time-step coefficient $C$ in $\Delta t\le C h^2/A^2$.}}",
        r"\begin{tabular}{ll"
        + "l" * len(phis)
        + r"}\hline scheme & kernel & "
        + " & ".join(f"$\\phi={p:g}$" for p in phis)
        + r" \\ \hline",
    ]
    for label, res in results.items():
        scheme, kernel = label.split("/")
        cells = []
        for row in res["rows"]:
            if row["verdict"] == "stable":
                cells.append(f"$C={num(row['dt_coefficient_rk4'], 3)}$")
            else:
                cells.append(f"{row['verdict']} (${num(row['M_min'], 2)}$)")
        lines.append(rf"{scheme} & \texttt{{{kernel.replace('_', chr(92) + '_')}}} & " + " & ".join(cells) + r" \\")
    lines.append(r"\hline\end{tabular}\end{table}")
    return "\n".join(lines)


def _benchmark_text(root, num):
    path = root.joinpath(*LATTICE_SUMS_JSON)
    if not path.exists():
        return r"(\texttt{benchmarks/lattice\_sums.py} has not been run on this checkout.)"
    data = json.loads(path.read_text())
    rows = data["rows"]

    def ratio(lattice, h):
        sel = [r["ratio_compiled_over_symsph_warm"] for r in rows if r["lattice"] == lattice and r["h_over_dx"] == h]
        return min(sel) if sel else None

    small = [r["ratio_compiled_over_symsph_warm"] for r in rows if r["h_over_dx"] == 2]
    rest = [r["ratio_compiled_over_symsph_warm"] for r in rows if r["h_over_dx"] > 2]
    errors = [r["max_scaled_error_vs_mpmath30"] for r in rows if r["max_scaled_error_vs_mpmath30"] is not None]
    return (
        r"\paragraph{Fast evaluation.} Every built-in lattice lies on a Cartesian grid (the hexagonal one "
        r"on $(\Delta x/2,\sqrt3\Delta x/2)$, bcc and fcc on half the cube side), so the lattice sums fold "
        r"over its mirrors onto $g\ge0$ ($2^d$ fewer terms) and become separable products: a matrix "
        r"product for large supports, a compiled point-by-point sum for small ones, with $\sin^2$ "
        r"written as $\tfrac12(1-\prod_j(1-u_j))$, $u_j=2\sin^2(g_jt_j/2)$, so long waves keep their "
        r"digits. From \texttt{benchmarks/results/lattice\_sums.json} (1000 wave vectors per spacing, "
        r"difference and nested forms, Wendland C2; the anchor is the term-by-term sum compiled with "
        r"numba and parallel over the waves): "
        rf"the call is ${num(min(rest), 2)}$ to ${num(max(rest), 3)}$ times faster than the anchor "
        r"for $h/\Delta x\ge5$, "
        rf"${num(ratio('square', 100), 3)}$ and ${num(ratio('hexagonal', 100), 3)}$ times at 2D $h/\Delta x=100$ "
        rf"(square, hexagonal) and ${num(min(ratio(n, 30) for n in ('cubic', 'bcc', 'fcc')), 3)}$ or more "
        r"at 3D $h/\Delta x=30$; at $h/\Delta x=2$ (8 to 50 neighbours) it is "
        rf"${num(min(small), 2)}$ to ${num(max(small), 2)}$ times the anchor's speed, the argument "
        r"checks of a call outweighing the sum itself. The largest error against 30-digit sums, "
        r"$|M-M_{30}|/\max(|M_{30}|,10^{-4})$, is "
        rf"${num(max(errors), 2)}$."
    )


def section_lattices(figs, data, root):
    """The LaTeX of the section (empty when none of its scenes ran)."""
    if not any(k in data for k in _SCENES):
        return ""
    from .figures import anisotropy_figure, zone_map_figure
    from .latex import tex_number as num

    out = [
        r"\section{Two and three dimensions}",
        r"The four Laplacians in the vector form SPH codes write them (direct $\sum V u_b\nabla^2W$, "
        r"difference $\sum V(u_b-u_a)\nabla^2W$ with $\nabla^2W=W''+(d-1)W'/r$, Brookshaw "
        r"$2\sum V(u_a-u_b)W'/r$, nested $\nabla\cdot\nabla$ with the SPH gradient twice) are "
        r"Fourier-substituted on each lattice of Table~\ref{tab:lattices}; a wave is "
        r"$e^{i\mathbf k\cdot\mathbf x}$ with $|\mathbf k|=2\pi/\lambda$ and a direction, "
        r"$\phi=\Delta x/h$ and $K=\lambda/h$ with $h$ the support radius and $\Delta x$ the nearest-neighbour "
        r"distance, and each kernel is normalised in its own dimension.",
        _lattice_table().replace(r"\caption{The lattices", r"\caption{\label{tab:lattices}The lattices"),
    ]
    two = data.get("13_lattice_orders_square", {}).get("orders.json")
    three = data.get("14_lattice_orders_cubic", {}).get("orders.json", [])
    if two:
        out += [
            r"\subsection{Orders, derived by Poisson summation}",
            r"In 2D and 3D the error of a lattice sum is a sum over the reciprocal lattice of the "
            r"kernel's transform, which decays with a power of $|G|h$ set by the kernel's singularities "
            r"(its knots, the support's edge, the origin's odd powers). The order is that of an envelope "
            r"over $\phi$ (an almost-periodic function of $1/\phi$ below it), half-integers appear in 2D, "
            r"and it is the same on every lattice of a dimension; the direct form's $u=1$ part makes it "
            r"conditional ($K^2\phi^\beta\to0$) as in 1D. The tests confirm the exponents by envelope fits of "
            r"the exact lattice sums over $1/\phi=16\ldots256$ (2D) and $8\ldots48$ (3D).",
            _orders_table(two, three),
        ]
    for stem, name in (("15_lattice_square", "square"), ("16_lattice_hexagonal", "hexagonal")):
        scene = data.get(stem, {})
        if "anisotropy.json" in scene:
            res = scene["anisotropy.json"]["results"]
            picked = {k: v for k, v in res.items() if k.endswith("/wendland_c2")}
            fig = anisotropy_figure(figs.plt, picked)
            fname = figs.save(fig, f"anisotropy_{name}")
            phi = next(iter(res.values()))["phi"]
            spread = {k: max(c["M_max"] - c["M_min"] for c in v["curves"]) for k, v in res.items()}
            worst = max(spread, key=spread.get)
            out += [
                rf"\begin{{figure}}[htbp]\centering\includegraphics[width=\textwidth]{{{fname}}}"
                rf"\caption{{Anisotropy on the {name} lattice: $M$ over the directions of the wave at "
                rf"$\phi={phi:g}$ (Wendland C2; radius $M$, angle the direction). The largest spread "
                rf"$\max M-\min M$ over directions and these $K$ is ${num(spread[worst], 3)}$ "
                rf"({worst.replace('_', chr(92) + '_')}).}}\end{{figure}}"
            ]
        if "zone_map.json" in scene:
            res = scene["zone_map.json"]["results"]
            fig = zone_map_figure(figs.plt, res)
            fname = figs.save(fig, f"zone_map_{name}")
            phi = next(iter(res.values()))["phi"]
            negative = [k for k, v in res.items() if v["negative_fraction"] > 0]
            note = (
                "$M<0$ (red contour) for " + ", ".join(k.replace("_", r"\_") for k in negative)
                if negative
                else "$M>0$ over the whole zone for every pair"
            )
            out += [
                rf"\begin{{figure}}[htbp]\centering\includegraphics[width=\textwidth]{{{fname}}}"
                rf"\caption{{$M$ over the first Brillouin zone of the {name} lattice at $\phi={phi:g}$ "
                rf"($k\,\Delta x$; outside the zone blank): {note}.}}\end{{figure}}"
            ]
        if "stability.json" in scene:
            out.append(_stability_table(scene["stability.json"]["results"], name, num))
    fcc = data.get("17_lattice_fcc", {}).get("anisotropy.json")
    if fcc:
        res = fcc["results"]
        first = next(iter(res.values()))
        Ks = [c["K"] for c in first["curves"]]
        lines = [
            r"\begin{table}[htbp]\centering\footnotesize\caption{$M$ on the fcc lattice at "
            rf"$\phi={first['phi']:g}$ along the cube axis (100), the face diagonal (110) and the body "
            r"diagonal (111).}",
            r"\begin{tabular}{ll"
            + "r" * len(Ks)
            + r"}\hline scheme & direction & "
            + " & ".join(f"$K={k:g}$" for k in Ks)
            + r" \\ \hline",
        ]
        for label, r in res.items():
            if not label.endswith("/wendland_c2"):
                continue
            for j, e in enumerate(r["directions"]):
                name = "(" + "".join(str(int(v)) for v in e) + ")"
                cells = " & ".join(f"{c['M'][j]:.5f}" for c in r["curves"])
                lines.append(rf"{label.split('/')[0] if j == 0 else ''} & {name} & {cells} \\")
        lines.append(r"\hline\end{tabular}\end{table}")
        out.append("\n".join(lines))
    out.append(_benchmark_text(root, num))
    return "\n\n".join(out)
