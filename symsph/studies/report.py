"""The generated LaTeX report: every number and figure computed when it is built.

``symsph-report [--out reports/]`` writes ``symsph_report.tex``, its figures (PDF),
``orders.json`` (the same records as ``derive-orders --json``) and, when ``latexmk`` or
``pdflatex`` is on the PATH, ``symsph_report.pdf``.  Everything is built in a
temporary folder next to the output and moved into place only when complete, the
``.tex`` last, so an interrupted or failed build never leaves a report that looks
finished.  The symbolic work (orders, stability) comes from the disk cache when it
is warm, so rebuilding with nothing changed is fast.

Every table and figure comes from a scene in ``derivations/report/`` (run with
:func:`symsph.scenes.run_scene`, so only the steps those scenes need are computed),
plus the output files of the benchmark and the practical-convergence study, which the
report reuses (or, for the study, runs in its quick form when the file is missing).
The sections:

1. the schemes as neighbour sums and their derived ADRs, with the seed's formulas;
2. the seed's Fig. 1 and Fig. 2 reproduced, derived slopes and leading terms drawn in;
3. the orders table (the records of ``derive-orders --json``);
4. error maps of ``B`` over ``(K, phi)`` and the cheapest resolution for a target error;
5. stability: the sign of ``M`` over ``(K, phi)``, verdicts and time-step coefficients;
6. verification: ADR against particle simulation, practical orders, work-precision;
7. sound waves (:mod:`symsph.studies.report_sound`): derived relations, orders, stability,
   error curves, simulation agreement, the dissipation models compared;
8. two and three dimensions (:mod:`symsph.studies.report_lattices`): the lattices, the orders
   by Poisson summation, anisotropy, the multiplier over the Brillouin zone and its certified
   sign, the fast evaluators' benchmark;
9. the derived results held against the seed's claims.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp

from ..core.errors import SymsphError
from .latex import tex_escape as _tex_escape
from .latex import tex_number as _num

__all__ = ["build_report", "report_main", "REPORT_NAME"]

REPORT_NAME = "symsph_report"
#: The report's scenes, relative to the project root (a checkout of symsph).
SCENES_SUBDIR = Path("derivations") / "report"
WORK_PRECISION_JSON = Path("benchmarks") / "results" / "work_precision.json"
PRACTICAL_JSON = Path("derivations") / "results" / "practical_orders.json"


def project_root(start=None):
    """The folder holding ``derivations/report`` (``$SYMSPH_PROJECT_ROOT``, else the
    current folder or one of its parents, else this source tree)."""
    env = os.environ.get("SYMSPH_PROJECT_ROOT")
    candidates = [Path(env)] if env else []
    here = Path(start or os.getcwd()).resolve()
    candidates += [here, *here.parents, Path(__file__).resolve().parents[2]]
    for c in candidates:
        if (c / SCENES_SUBDIR).is_dir():
            return c
    raise SymsphError(
        "the report is built from the scenes in derivations/report/: run symsph-report in a "
        "checkout of symsph or pass --project DIR"
    )


# ---- small helpers ---------------------------------------------------------------------
def _tidy_latex(expr_latex):
    """Kernel derivatives as ``W'_{ab}``, ``W''_{ab}``: what a person writes."""
    s = expr_latex
    s = re.sub(r"\\frac\{d\^\{2\}\}\{d x_\{ab\}\^\{2\}\} W\{\\left\(x_\{ab\} \\right\)\}", "W''_{ab}", s)
    s = re.sub(r"\\frac\{d\}\{d x_\{ab\}\} W\{\\left\(x_\{ab\} \\right\)\}", "W'_{ab}", s)
    s = s.replace(r"W{\left(x_{ab} \right)}", "W_{ab}").replace("dx", r"\Delta x")
    return s


def _progress(fn):
    return fn or (lambda message: None)


class _Figures:
    """Writes deterministic PDF figures into the build folder."""

    def __init__(self, folder):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        self.plt = plt
        self.folder = folder
        self.names = []
        self.problems = []  # legend entries that do not match the plotted series
        plt.rcParams.update(
            {
                "font.size": 9,
                "axes.grid": True,
                "grid.alpha": 0.3,
                "savefig.dpi": 150,
                "pdf.fonttype": 42,
                "svg.hashsalt": "symsph",
            }
        )

    def save(self, fig, name):
        from .figures import legend_problems

        self.problems.extend(f"{name}: {p}" for p in legend_problems(fig))
        path = self.folder / f"{name}.pdf"
        fig.savefig(
            path,
            metadata={"CreationDate": None, "ModDate": None, "Producer": "symsph", "Creator": "symsph"},
            bbox_inches="tight",
        )
        self.plt.close(fig)
        self.names.append(path.name)
        return path.name


# ---- sections -----------------------------------------------------------------------------
def _section_schemes(schemes):
    from ..derivation.lattice import SEED_FORMULAS, derive, seed_agreement
    from ..definitions.schemes import scheme

    out = [
        r"\section{The four SPH Laplacians and their dispersion relations}",
        r"Each scheme is declared once as a sum over neighbours with an abstract kernel $W$. "
        r"symsph substitutes $u_b = e^{i k x_b}$ on the lattice $x_b = x_a - j\Delta x$, folds $j$ and $-j$, "
        r"and divides by $\omega_\mathrm{exact} = -iA^2k^2$. With $w$ the kernel on $q=|x|/h\in[0,1)$, "
        r"$\phi=\Delta x/h$, $K=\lambda/h$ and $N=\lfloor 1/\phi\rfloor$, the derived multipliers are:",
    ]
    for name in schemes:
        sch = scheme(name)
        ops = r";\quad ".join(
            (r"g_a = " if i == 0 and len(sch.operator.chain) > 1 else r"L_a = ")
            + r"\sum_b "
            + _tidy_latex(sp.latex(ns.summand))
            + (r"\ (b=a\ \text{included})" if ns.self_term else "")
            for i, ns in enumerate(sch.operator.chain)
        )
        if len(sch.operator.chain) > 1:
            ops = ops.replace(
                r"L_a = \sum_b \Delta x \left(- u_{a} + u_{b}\right)",
                r"L_a = \sum_b \Delta x \left(- g_{a} + g_{b}\right)",
            )
        out.append(rf"\paragraph{{{_tex_escape(name)}}} {_tex_escape(sch.reference)}.")
        out.append(r"\begin{equation*}" + ops + r"\end{equation*}")
        out.append(r"\begin{equation*}M(K,\phi) = " + sp.latex(derive(name).expression) + r"\end{equation*}")
        if name in SEED_FORMULAS:
            diff = seed_agreement(name)
            out.append(
                r"The seed's formula for this scheme is $" + sp.latex(SEED_FORMULAS[name]) + r"$; "
                rf"derived minus seed simplifies to ${sp.latex(diff)}$"
                + (r" (they agree)." if diff == 0 else r" (\textbf{they differ}).")
            )
    return "\n".join(out)


def _leading_curve(leading_term, K_value, Ns):
    """``|c(K) phi^p|`` of the derived leading term at each integer ``N``."""
    from ..core.symbols import K as Ksym, N as Nsym, phi as phisym

    expr = sp.sympify(leading_term, locals={"K": Ksym, "N": Nsym, "phi": phisym}).subs(Ksym, K_value)
    return np.array([abs(float(sp.N(expr.subs({Nsym: int(n), phisym: sp.Rational(1, int(n))})))) for n in Ns])


def _section_seed_figures(figs, data, orders_by):
    from ..analysis.dispersion import dispersion, orders

    out = [r"\section{The seed's figures reproduced}"]
    specs = [
        ("02_fig1", "fig1", r"Fig.~1 of the seed: $B(K=500,\phi)$ for the difference scheme with Wendland C2 and C4."),
        ("03_fig2", "fig2", r"Fig.~2 of the seed: $B(K=1000,\phi)$ with Wendland C2, difference against Brookshaw."),
    ]
    for scene_name, name, caption in specs:
        if scene_name not in data:
            out.append(rf"(Scene \texttt{{{_tex_escape(scene_name)}}} is not part of this build.)")
            continue
        curves = data[scene_name]["curve.json"]["results"]
        fig, ax = figs.plt.subplots(figsize=(5.2, 3.8))
        notes = []
        for i, ((label, c), color) in enumerate(zip(curves.items(), ("C0", "C3", "C2", "C1"))):
            s, k = label.split("/")
            Kv = c["K"]
            phis, B = np.array(c["phi"]), np.array(c["B"])
            Ns = np.round(1 / phis).astype(int)
            B0 = float(np.ravel(dispersion(s, k).continuum_error(Kv))[0])
            rec = orders_by.get((s, k)) or orders(s, k).to_dict()
            lead = _leading_curve(rec["leading_term"], Kv, Ns)
            ax.loglog(phis, np.abs(B), "o", ms=3, color=color, label=f"{s}, {k}: $|B|$")
            # the line styles are explained once (first pair); the colours name the pairs
            ax.loglog(
                phis,
                np.abs(B - B0),
                "-",
                lw=0.8,
                color=color,
                alpha=0.6,
                label="$|B - B_0|$ (lattice part)" if i == 0 else "_lattice part",
            )
            ax.loglog(
                phis, lead, "--", lw=1.2, color=color, label=f"{s}, {k}: derived leading term, order {rec['order_phi']}"
            )
            ax.axhline(
                abs(B0),
                color=color,
                lw=0.6,
                ls=":",
                label=r"$|B_0|$ (continuum error, $\phi\to0$)" if i == 0 else "_continuum error",
            )
            sel = Ns >= 40
            fit = np.polyfit(np.log(phis[sel]), np.log(np.abs(B - B0)[sel]), 1)[0]
            notes.append((s, k, rec, B0, fit, Kv))
        ax.set_xlabel(r"$\phi = \Delta x / h$")
        ax.set_ylabel(r"$|B(K,\phi)|$")
        ax.set_title(f"K = {Kv:g}")
        ax.legend(fontsize=6.5, loc="lower right")
        fname = figs.save(fig, name)
        out.append(r"\begin{figure}[htbp]\centering\includegraphics[width=0.75\textwidth]{" + fname + "}")
        out.append(
            r"\caption{" + caption + r" Dots: $|B|$ at integer $1/\phi$; thin lines: the lattice part "
            r"$|B-B_0|$; dashed: the derived leading term $c(K)\phi^p$; dotted: the continuum error "
            r"$|B_0(K)|$. Scene \texttt{" + _tex_escape(scene_name) + r"}.}\label{fig:" + name + "}\\end{figure}"
        )
        for s, k, rec, B0, fit, Kv in notes:
            out.append(
                rf"For {_tex_escape(s)} with {_tex_escape(k)} at $K={Kv:g}$: derived order "
                rf"$p={rec['order_phi']}$, fitted slope of $|B-B_0|$ for $N\ge40$: ${fit:.2f}$; "
                rf"leading term ${rec['leading_term_latex']}$; continuum error $B_0={_num(B0)}$."
            )
            out.append("")
    return "\n".join(out)


def _short_latex(e, limit=160):
    text = sp.latex(e)
    if len(text) > limit:
        text = sp.latex(sp.N(e, 4))
    return text if len(text) <= limit else None


def _leading_latex(text, order_by_residue=None):
    """The large-K leading term in LaTeX; residue cases of ``N`` on separate lines (a residue
    whose leading order is higher says so, with that order when the record has it)."""
    from ..core.symbols import K as Ksym, N as Nsym, phi as phisym

    expr = sp.sympify(text, locals={"K": Ksym, "N": Nsym, "phi": phisym})
    pw = [f for f in sp.Mul.make_args(expr) if isinstance(f, sp.Piecewise)]
    if not pw:
        t = _short_latex(expr)
        return "$" + t + "$" if t else r"(see \texttt{orders.json})"
    rest = sp.Mul(*[f for f in sp.Mul.make_args(expr) if not isinstance(f, sp.Piecewise)])
    cases = []
    covered, modulus = set(), len(order_by_residue or {}) or None
    for value, cond in pw[0].args:
        higher = value is sp.nan or (value.is_number and value.has(sp.nan))
        if cond is sp.true:
            # SymPy's catch-all: the residues no condition above names (their order is higher)
            missing = [r for r in (order_by_residue or {}) if r not in covered]
            if higher:
                if missing:
                    orders = sorted({order_by_residue[r] for r in missing if order_by_residue[r] is not None})
                    cases.append(
                        rf"$N\equiv{','.join(missing)}\ (\mathrm{{mod}}\ {modulus})$: higher order"
                        + (f" ($\\phi^{{{','.join(map(str, orders))}}}$)" if orders else "")
                    )
                continue
            label = "otherwise"
        else:
            parts = cond.args if isinstance(cond, sp.Or) else (cond,)
            try:
                modulus = parts[0].lhs.args[1]
                covered.update(str(c.rhs) for c in parts)
                label = rf"$N\equiv{','.join(str(c.rhs) for c in parts)}\ (\mathrm{{mod}}\ {modulus})$"
            except (AttributeError, IndexError):
                label = "$" + sp.latex(cond) + "$"
        if higher:
            cases.append(label + ": higher order")
            continue
        t = _short_latex(rest * value)
        cases.append(label + ": " + ("$" + t + "$" if t else r"(see \texttt{orders.json})"))
    return r"\begin{tabular}[t]{@{}l@{}}" + r" \\ ".join(cases) + r"\end{tabular}"


def _condition_math(cond):
    """A convergence condition ``expr -> 0`` as LaTeX math, or the record's words."""
    lhs, arrow, _ = cond.partition("->")
    try:
        return sp.latex(sp.sympify(lhs.strip())) + r"\to0" if arrow else r"\text{" + _tex_escape(cond) + "}"
    except (sp.SympifyError, SyntaxError, TypeError):
        return r"\text{" + _tex_escape(cond) + "}"


def _condition_latex(cond):
    if not cond:
        return "no"
    if cond.startswith("does not converge"):
        # the record says why: a bias, a limit that grows like a power of K, or M = 0
        grows = re.search(r"grows like K\*\*(\d+)", cond)
        if grows:
            return rf"no ($M_0\sim K^{{{grows.group(1)}}}$)"
        if "bias" in cond:
            return r"no (bias as $K\to\infty$)"
        return r"no (\texttt{" + _tex_escape(cond.split(": ", 1)[-1]) + "})" if ": " in cond else "no"
    lhs, arrow, rhs = cond.partition("->")
    try:
        text = sp.latex(sp.sympify(lhs.strip()))
    except (sp.SympifyError, SyntaxError, TypeError):
        return r"\texttt{" + _tex_escape(cond) + "}"
    return "$" + text + (r"\to " + rhs.strip() if arrow else "") + "$"


def _orders_table(records):
    out = [
        r"\section{Orders of approximation and stability}",
        r"Generated by the code behind \texttt{derive-orders --json} (scene \texttt{01\_orders}; the same "
        r"records are written to \texttt{orders.json} next to this report). $C^s$: the kernel's smoothness on "
        r"the whole line, its cut at $q=1$ included ($s=-1$: $w(1)\ne0$, a jump there, as for the truncated "
        r"Gaussians). $p$: order in $\phi$ for integer "
        r"$1/\phi$ (the values over the residues of $N$ where it depends on them); $p_g$: for generic $1/\phi$; "
        r"$p_K$: order in $1/K$ of the continuum error; conv.: unconditional, or the condition; stable: $M\ge0$ "
        r"at every resolvable $K$ for every $\phi\in(0,1]$ (failing intervals in Table~\ref{tab:stability}); "
        r"$C$: RK4 time-step coefficient $\Delta t_\mathrm{max}=C h^2/A^2$ at "
        + rf"$\phi={_num(records[0]['dt_coefficient_phi']) if records and 'dt_coefficient_phi' in records[0] else '--'}$"
        + r" (-- where the operator is unstable there: no time step is stable).",
    ]
    by_scheme = {}
    for r in records:
        by_scheme.setdefault(r["scheme"], []).append(r)
    for s, rows in by_scheme.items():
        out.append(r"\begin{table}[htbp]\centering\footnotesize")
        out.append(r"\caption{Scheme \texttt{" + _tex_escape(s) + r"}.}")
        out.append(r"\begin{tabular}{llllllll}\hline")
        out.append(r"kernel & $C^s$ & $p$ & $p_g$ & $p_K$ & conv. & stable & $C$ \\ \hline")
        for r in rows:
            res = sorted(set(v for v in r["order_phi_by_residue"].values() if v is not None))
            p = str(r["order_phi"]) if len(res) <= 1 else f"{r['order_phi']} ({'/'.join(map(str, res))})"
            conv = "uncond." if r["unconditional"] else _condition_latex(r.get("condition"))
            smooth = r["smoothness"] if r["smoothness"] != "inf" else r"$\infty$"
            stable = "--" if "stable" not in r else ("yes" if r["stable"] else "no")
            C = "--" if not r.get("dt_coefficient") else _num(r["dt_coefficient"]["rk4"])
            out.append(
                f"\\texttt{{{_tex_escape(r['kernel'])}}} & {smooth} & {p} & {r['order_phi_generic']} & "
                f"{r['order_K']} & {conv} & {stable} & {C} \\\\"
            )
        out.append(r"\hline\end{tabular}\end{table}")
        out.append(r"\begin{table}[htbp]\centering\footnotesize")
        out.append(
            r"\caption{Leading term in $\phi$ of $M-M_0$ for \texttt{"
            + _tex_escape(s)
            + r"} (integer $1/\phi$), its coefficient in its large-$K$ form; a residue of $N$ whose "
            r"leading order is higher is listed with that order.}"
        )
        out.append(r"\begin{tabular}{ll}\hline kernel & leading term \\ \hline")
        for r in rows:
            out.append(
                f"\\texttt{{{_tex_escape(r['kernel'])}}} & "
                f"{_leading_latex(r['leading_term_large_K'], r.get('order_phi_by_residue'))} \\\\"
            )
        out.append(r"\hline\end{tabular}\end{table}")
    return "\n".join(out)


def _nyquist_table(records, Ns=(4, 100)):
    """``M`` at the Nyquist wave (``k dx = pi``) per kernel and scheme at a few ``N``: how strongly
    grid-scale noise is damped (``M = 0``: not at all; it neither grows nor decays)."""
    have = [r for r in records if r.get("M_nyquist_by_N")]
    if not have:
        return ""
    schemes = list(dict.fromkeys(r["scheme"] for r in have))
    kernels = list(dict.fromkeys(r["kernel"] for r in have))
    by = {(r["scheme"], r["kernel"]): r["M_nyquist_by_N"] for r in have}
    Ns = [n for n in Ns if all(len(v) >= n for v in by.values())]

    from ..analysis.stability import TOLERANCE

    resolution = rf"10^{{{round(np.log10(TOLERANCE))}}}"

    def cell(v):
        # below the scan's resolution the float's sign and size are rounding (nested: M = 0 exactly)
        return "0" if v == 0 else (rf"$<{resolution}$" if abs(v) < TOLERANCE else f"${_num(v, 2)}$")

    out = [
        r"\begin{table}[htbp]\centering\footnotesize\caption{Damping of the shortest wave: $M$ at $k\Delta x=\pi$ "
        r"(relative to the exact operator's $A^2k^2$) on integer lattices $N=h/\Delta x$, from "
        r"\texttt{M\_nyquist\_by\_N} in the records (every $N\le"
        + str(min(len(v) for v in by.values()))
        + r"$ there). 0, or below the scan's resolution $"
        + resolution
        + r"$: grid-scale noise is "
        r"practically not damped (nested: $M=L_0^2$ and $L_0=0$ there exactly); negative: it grows.}"
        r"\label{tab:nyquist}",
        r"\begin{tabular}{l" + "r" * (len(schemes) * len(Ns)) + r"}\hline",
        " & " + " & ".join(rf"\multicolumn{{{len(Ns)}}}{{c}}{{{_tex_escape(s)}}}" for s in schemes) + r" \\",
        "kernel & " + " & ".join(f"$N={n}$" for _ in schemes for n in Ns) + r" \\ \hline",
    ]
    for k in kernels:
        cells = [cell(by[(s, k)][n - 1]) if (s, k) in by else "--" for s in schemes for n in Ns]
        out.append(rf"\texttt{{{_tex_escape(k.replace('wendland_', 'W'))}}} & " + " & ".join(cells) + r" \\")
    out.append(r"\hline\end{tabular}\end{table}")
    return "\n".join(out)


def _panel_figure(figs, panels, draw, name):
    fig, axes = figs.plt.subplots(1, len(panels), figsize=(2.6 * len(panels), 2.6), sharey=True, squeeze=False)
    im = None
    for ax, (label, r) in zip(axes[0], panels):
        im = draw(ax, r)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(label.split("/")[0], fontsize=8)
        ax.set_xlabel("$K$")
    axes[0][0].set_ylabel(r"$\phi$")
    return fig, axes, im


def _section_error_maps(figs, data):
    out = [r"\section{Error maps and the cheapest resolution}"]
    if "04_error_maps" in data:
        out.append(
            r"$\log_{10}|B|$ over $(K,\phi)$ (scene \texttt{04\_error\_maps}), with labelled contours "
            r"at $|B|=10^{-2},10^{-4},10^{-6}$; grey: unresolvable, $K<2\phi$. The colour range is the "
            r"data's. The stripes along $\phi$ are the lattice error's dependence on where the support's "
            r"edge falls between particles: at non-integer $1/\phi$ the error follows the generic order "
            r"$p_g$, on integer lattices the residue orders $p$ (Table~1)."
        )
        results = data["04_error_maps"]["map.json"]["results"]
        kernels = list(dict.fromkeys(label.split("/")[1] for label in results))

        from .figures import grid

        def log_b(r):
            return np.log10(np.maximum(np.abs(grid(r["B"])), 1e-17))

        for kern in kernels:
            panels = [(label, r) for label, r in results.items() if label.endswith("/" + kern)]
            values = np.concatenate([log_b(r)[np.isfinite(log_b(r))] for _, r in panels])
            lo, hi = (float(np.floor(values.min())), float(np.ceil(values.max()))) if values.size else (-12.0, 0.0)

            def draw(ax, r, lo=lo, hi=hi):
                L = log_b(r)
                ax.set_facecolor("0.8")  # NaN cells (K < 2 phi) show the background
                im = ax.pcolormesh(
                    r["K"], r["phi"], L, shading="auto", cmap="viridis", vmin=lo, vmax=max(hi, lo + 1), rasterized=True
                )
                levels = [v for v in (-6, -4, -2) if lo < v < hi]
                if levels:
                    cs = ax.contour(r["K"], r["phi"], L, levels=levels, colors="k", linewidths=0.6)
                    ax.clabel(cs, fmt=lambda v: f"$10^{{{int(v)}}}$", fontsize=5, inline=True)
                return im

            fig, axes, im = _panel_figure(figs, panels, draw, kern)
            fig.colorbar(im, ax=list(axes[0]), label=r"$\log_{10}|B|$", shrink=0.9)
            fname = figs.save(fig, f"errormap_{kern}")
            out.append(r"\begin{figure}[htbp]\centering\includegraphics[width=\textwidth]{" + fname + "}")
            out.append(r"\caption{Error maps for \texttt{" + _tex_escape(kern) + r"}.}\end{figure}")
    if "05_cheapest" in data:
        res = data["05_cheapest"]["cheapest.json"]
        target = res["params"]["target"]
        Ks = res["params"]["K"]
        out.append(
            r"\begin{table}[htbp]\centering\footnotesize\caption{Cheapest resolution (scene "
            r"\texttt{05\_cheapest}): smallest $N=h/\Delta x$ (about $2N$ neighbours per support) with "
            rf"$|B|\le{_num(target)}$ for it and every finer lattice, each residue class of the lattice "
            r"error searched until it has settled (no entry is a search limit); in brackets the class that "
            r"passes from a smaller $N$; -- : not reached (the continuum error alone exceeds the target, "
            r"as for the classical kernels at small $K$; for direct the lattice error grows with $K$).}"
            r"\label{tab:cheapest}"
        )
        out.append(
            r"\begin{tabular}{ll"
            + "r" * len(Ks)
            + r"}\hline scheme & kernel & "
            + " & ".join(f"$K={k:g}$" for k in Ks)
            + r" \\ \hline"
        )
        for label, rows in res["results"].items():
            s, k = label.split("/")
            cells = ["--" if r["N"] is None else str(r["N"]) + _early_classes(r) for r in rows]
            out.append(f"{_tex_escape(s)} & \\texttt{{{_tex_escape(k)}}} & " + " & ".join(cells) + r" \\")
        out.append(r"\hline\end{tabular}\end{table}")
    return "\n".join(out)


def _early_classes(row):
    """`` (N = 0 mod 2: 2)`` for a class of a cheapest row that passes below its ``N``."""
    by = {int(r): n for r, n in (row.get("N_by_residue") or {}).items()}
    early = [
        f"$N\\equiv{rho}\\ (\\mathrm{{mod}}\\ {len(by)})$: {n}"
        for rho, n in sorted(by.items())
        if n is not None and n < row["N"]
    ]
    return f" ({'; '.join(early)})" if early else ""


def _section_stability(figs, data, records, schemes):
    from ..analysis.stability import continuum_condition

    out = [
        r"\section{Stability}",
        r"The Fourier modes are eigenvectors of every scheme on a uniform lattice, with eigenvalue "
        r"$-A^2k^2M$. So $M\ge0$ at every resolvable wave ($K\ge2\phi$) is necessary for stability (a "
        r"mode with $M<0$ grows for any time step: the tensile instability), and an explicit method with "
        r"real stability interval $[-\beta,0]$ needs $\Delta t\le\beta h^2/(A^2\max_K (kh)^2M)$. In the "
        r"continuum limit the sign is that of an integral transform of the kernel:",
    ]
    out.append(r"\begin{itemize}")
    for s in schemes:
        words, latex = continuum_condition(s)
        out.append(rf"\item {_tex_escape(s)}: {_tex_escape(words)}, ${latex}$.")
    out.append(r"\end{itemize}")
    out.append(
        r"Each is an integral operator with a bounded kernel ($\cos\kappa q$ or $1-\cos\kappa q$ on "
        r"$[0,1]$), i.e. a Fredholm operator of the first kind, applied to a function built from the "
        r"kernel ($w$, or $-w'(q)/q$), whose image must be nonnegative for every $\kappa$: this is our "
        r"reading of the journal abstract's necessary condition, and the derivation gives it for each "
        r"scheme from its own multiplier (the tests check it against the lattice sums as $\phi\to0$)."
    )
    if "06_stability_maps" in data:
        from .figures import damping_range, draw_damping_map

        results = data["06_stability_maps"]["sign.json"]["results"]
        for kern in dict.fromkeys(label.split("/")[1] for label in results):
            panels = [(label, r) for label, r in results.items() if label.endswith("/" + kern)]

            lo, hi = damping_range(r for _, r in panels)

            def draw(ax, r, lo=lo, hi=hi):
                phis = np.array(r["phi"])
                ax.plot(2 * phis, phis, "k-", lw=0.8)
                return draw_damping_map(ax, r, lo, hi)

            fig, axes, im = _panel_figure(figs, panels, draw, kern)
            fig.colorbar(im, ax=list(axes[0]), label=r"$\log_{10}M$ ($M\geq0$)", shrink=0.9)
            fname = figs.save(fig, f"stability_{kern}")
            out.append(r"\begin{figure}[htbp]\centering\includegraphics[width=\textwidth]{" + fname + "}")
            out.append(
                r"\caption{$M(K,\phi)$ for \texttt{" + _tex_escape(kern) + r"} (scene "
                r"\texttt{06\_stability\_maps}): colour $\log_{10}M$ where $M\ge0$, i.e.\ how strongly "
                r"each mode is damped relative to the exact operator (dark: short waves that are barely "
                rf"damped, clipped at $10^{{{int(lo)}}}$; nested has $M=0$ at the Nyquist wave); red: $M<0$ "
                r"(tensile-unstable); grey: unresolvable ($K<2\phi$, left of the black line).}\end{figure}"
            )
    scanned = [r for r in records if "stable" in r]
    if scanned:
        r0 = scanned[0]
        out.append(
            r"\begin{table}[htbp]\centering\footnotesize\caption{Where $\min_K M<0$ ("
            + rf"every integer $1/\phi=N\le{r0['N_scanned']}$ and {r0['phi_scanned'] - r0['N_scanned']} "
            r"non-integer $\phi$ down to " + f"${_num(r0['phi_scan_min'])}$" + r"; the sign of each is "
            r"certified by Taylor models of $\theta^2M$ with bounded remainders, or left undecided): the "
            r"unstable integer lattices and the failing $\phi$ intervals that contain non-integer spacings "
            r"(ends bracketed to $10^{-3}$; lower end 0 when the continuum condition fails).}"
            r"\label{tab:stability}"
        )
        out.append(
            r"\begin{tabular}{llp{0.31\textwidth}p{0.26\textwidth}r}\hline scheme & kernel & unstable "
            r"$N$ & failing $\phi$ intervals & certified \\ \hline"
        )
        for r in scanned:
            if r["stable"]:
                continue
            iv = [v for v in r["failing_phi_intervals"] if v[0] != v[1]]
            text = ", ".join(f"$[{_num(a)}, {_num(b)}]$" for a, b in iv[:3]) + (
                f" and {len(iv) - 3} more" if len(iv) > 3 else ""
            )
            out.append(
                f"{_tex_escape(r['scheme'])} & \\texttt{{{_tex_escape(r['kernel'])}}} & "
                f"{_tex_escape(r['unstable_pattern'])} & {text or '--'} & "
                f"{r['phi_certified']}/{r['phi_scanned']} \\\\"
            )
        out.append(r"\hline\end{tabular}\end{table}")
    out.append(_nyquist_table(records))
    analysed = {r["scheme"] for r in records if "stable" in r}
    failing = {r["scheme"] for r in records if r.get("stable") is False}
    ho4_unstable = sorted({r["scheme"] for r in records if r["kernel"].endswith("_ho4") and r.get("stable") is False})
    out.append(
        r"Schemes stable with every kernel analysed: "
        + (", ".join(map(_tex_escape, sorted(analysed - failing))) or "none")
        + r". Schemes that become unstable with a high-order (\_ho4) kernel: "
        + (", ".join(map(_tex_escape, ho4_unstable)) or "none")
        + "."
    )
    return "\n".join(out)


def _section_verification(figs, data, root, progress):
    out = [r"\section{Verification}", r"\subsection{ADR against direct particle simulation}"]
    if "07_simulation" in data:
        results = data["07_simulation"]["simulation.json"]["results"]
        from ..simulate.particles import SAFETY

        out.append(
            r"\texttt{symsph.simulate} shares no code with the derivation: pairwise sums over neighbours "
            r"found by a sorted sweep over periodic images, RK4 at "
            + f"{_num(SAFETY)}"
            + r" times the Gershgorin bound of its stability limit, the "
            r"rate of a seeded mode $\epsilon\sin kx$ measured by projection and corrected for the "
            r"integrator's amplification polynomial. $M_\mathrm{ADR}$ is the 40-digit lattice sum (scene "
            r"\texttt{07\_simulation})."
        )
        out.append(r"\begin{table}[htbp]\centering\footnotesize\caption{Measured against derived $M$.}")
        out.append(
            r"\begin{tabular}{llrrrrrr}\hline scheme & kernel & $K$ & $\phi$ & particles & "
            r"$M_\mathrm{sim}$ & $M_\mathrm{ADR}$ & rel. diff. \\ \hline"
        )
        diffs, labels = [], []
        for label, runs in results.items():
            s, k = label.split("/")
            for r in runs:
                diffs.append(max(r["relative_difference"], 1e-17))
                labels.append(f"{s[:4]}/{k}/K={r['K']:g}")
                out.append(
                    f"{_tex_escape(s)} & \\texttt{{{_tex_escape(k)}}} & {_num(r['K'], 4)} & "
                    f"{_num(r['phi'], 4)} & {r['n_particles']} & ${_num(r['M_sim'], 10)}$ & "
                    f"${_num(r['M_adr'], 10)}$ & ${_num(r['relative_difference'], 2)}$ \\\\"
                )
        out.append(r"\hline\end{tabular}\end{table}")
        fig, ax = figs.plt.subplots(figsize=(6.0, 2.8))
        ax.semilogy(range(len(diffs)), diffs, "o", ms=3)
        ax.axhline(1e-8, color="C3", ls="--", label="required agreement $10^{-8}$")
        ax.set_xticks(range(len(diffs)))
        ax.set_xticklabels(labels, rotation=80, fontsize=4.5)
        ax.set_ylabel(r"$|M_\mathrm{sim}/M_\mathrm{ADR}-1|$")
        ax.legend(fontsize=7)
        fname = figs.save(fig, "simulation_vs_adr")
        out.append(
            r"\begin{figure}[htbp]\centering\includegraphics[width=0.8\textwidth]{" + fname + r"}"
            r"\caption{Relative difference between simulated and derived $M$ (floored at $10^{-17}$; "
            r"exact zeros, such as nested at the Nyquist wave, show as $|M_\mathrm{sim}|$).}\end{figure}"
        )
    out.append(_practical_orders_text(figs, root, progress))
    out.append(_work_precision_text(root))
    return "\n".join(out)


def _practical_orders_text(figs, root, progress):
    from .practical import practical_orders

    out = [r"\subsection{Practical convergence: Lagrangian viscous Burgers}"]
    path = root / PRACTICAL_JSON
    if path.exists():
        data = json.loads(path.read_text())
        source = r"reused from \texttt{derivations/results/practical\_orders.json}"
    else:
        progress("  running the practical-order study (quick) ...")
        data = practical_orders(quick=True)
        source = "computed for this build (quick variant)"
    flow = data["flow"]
    out.append(
        rf"$u_t+uu_x=\nu u_{{xx}}$ with moving particles, $u(x,0)={flow['U']}\sin 2\pi x$, "
        rf"$\nu={flow['nu']}$, to $t={flow['t_end']}$, against Cole--Hopf ({source}). Order in $1/K$ at "
        + rf"$\phi={_num(data['rows'][0]['order_in_K']['phi'])}$; order in $\phi$ at "
        + rf"$K={_num(data['rows'][0]['order_in_phi']['K'])}$"
        + r" from differences of successive resolutions at the same "
        r"material particles; error with random initial displacements of $0.1$ and $0.3\,\Delta x$. "
        r"At fixed $\phi$ the measured order in $1/K$ is the continuum order only while the continuum "
        r"error dominates: where the lattice error at that $\phi$ takes over, the local order falls (for "
        r"direct it turns negative, its lattice error growing like $K^2$: the conditional convergence in the "
        r"orders tables)."
    )
    out.append(
        r"\begin{table}[htbp]\centering\footnotesize\caption{Measured (last local) orders against "
        r"derived ones, and the effect of disorder (max error).}"
    )
    out.append(
        r"\begin{tabular}{llrrrrrrr}\hline scheme & kernel & $1/K$ meas. & derived & $\phi$ meas. & "
        r"derived & regular & $0.1\Delta x$ & $0.3\Delta x$ \\ \hline"
    )
    for r in data["rows"]:
        dv = r["derived"]
        dis = r["disorder"]
        out.append(
            f"{_tex_escape(r['scheme'])} & \\texttt{{{_tex_escape(r['kernel'])}}} & "
            f"{r['order_in_K']['local_orders'][-1]:.2f} & {dv['order_K']} & "
            f"{r['order_in_phi']['local_orders'][-1]:.2f} & {dv['order_phi']}/{dv['order_phi_generic']} & "
            f"${_num(dis['regular_error_max'], 2)}$ & ${_num(dis['perturbed_error_max']['0.1'], 2)}$ & "
            f"${_num(dis['perturbed_error_max']['0.3'], 2)}$ \\\\"
        )
    out.append(r"\hline\end{tabular}\end{table}")
    fig, axes = figs.plt.subplots(1, 2, figsize=(7.0, 3.4))
    colours = figs.plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["o-", "s--"]
    for i, r in enumerate(data["rows"]):
        lbl = f"{r['scheme']}/{r['kernel'].replace('wendland_', 'W')}"
        colour, style = colours[i % len(colours)], styles[(i // len(colours)) % 2]
        for ax, xs, ys, order, sign in (
            (axes[0], r["order_in_K"]["K"], r["order_in_K"]["error_max"], r["derived"]["order_K"], -1),
            (axes[1], r["order_in_phi"]["phi"], r["order_in_phi"]["difference_max"], r["derived"]["order_phi"], 1),
        ):
            ax.loglog(xs, ys, style, ms=3, lw=0.9, color=colour, label=lbl)
            if isinstance(order, (int, float)) and len(xs) >= 2:
                # the derived order's slope through the finest point, over the last step (dotted)
                x = np.array([xs[-2], xs[-1]], dtype=float)
                ax.loglog(x, ys[-1] * (x / x[-1]) ** (sign * order), ":", lw=1.2, color=colour)
    axes[0].set_xlabel("$K$")
    axes[0].set_ylabel("max error vs Cole-Hopf")
    axes[1].set_xlabel(r"$\phi$")
    axes[1].set_ylabel("max change to next resolution")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=6.5, frameon=False)
    fig.subplots_adjust(bottom=0.3, wspace=0.4, left=0.09, right=0.98, top=0.96)
    fname = figs.save(fig, "practical_orders")
    nK, nphi = len(data["rows"][0]["order_in_K"]["K"]), len(data["rows"][0]["order_in_phi"]["phi"])
    out.append(
        r"\begin{figure}[htbp]\centering\includegraphics[width=\textwidth]{"
        + fname
        + r"}"
        + rf"\caption{{Practical convergence in $1/K$ (left, $\phi={_num(data['rows'][0]['order_in_K']['phi'])}$, "
        + rf"{nK} resolutions) and in $\phi$ (right, $K={_num(data['rows'][0]['order_in_phi']['K'])}$, "
        + rf"{nphi} differences of successive resolutions at the same material particles). Dotted: the "
        r"derived order's slope through the finest point.}"
        r"\end{figure}"
    )
    return "\n".join(out)


def _work_precision_text(root):
    out = [r"\subsection{Numeric evaluators: work and precision}"]
    path = root / WORK_PRECISION_JSON
    if not path.exists():
        out.append(r"(\texttt{benchmarks/work\_precision.py} has not been run on this checkout.)")
        return "\n".join(out)
    data = json.loads(path.read_text())
    out.append(
        rf"From \texttt{{benchmarks/results/work\_precision.json}} ({_tex_escape(data['scheme'])}, "
        rf"\texttt{{{_tex_escape(data['kernel'])}}}, {data['K_points']} values of $K$ from $2\phi$ to "
        r"$10^8$ per $N$; errors against 50-digit lattice sums; all timings in one run).  The anchor is the "
        r"direct lattice sum compiled with numba; next to it the same sum as one broadcast NumPy expression."
    )
    out.append(
        r"\begin{table}[htbp]\centering\footnotesize\caption{Points per second, largest relative errors of "
        r"$M$ and $B$, and the speed ratio of symsph to the compiled direct sum.}"
        r"\begin{tabular}{rrrrrrrrr}\hline $N$ & symsph pts/s & err $M$ & err $B$ & compiled pts/s & "
        r"err $M$ & err $B$ & NumPy pts/s & ratio \\ \hline"
    )
    for r in data["rows"]:
        a, c, n = r["symsph"], r["compiled"], r["numpy"]
        out.append(
            f"{r['N']} & ${_num(a['points_per_s'])}$ & ${_num(a['max_rel_err_M'], 2)}$ & "
            f"${_num(a['max_rel_err_B'], 2)}$ & ${_num(c['points_per_s'])}$ & "
            f"${_num(c['max_rel_err_M'], 2)}$ & ${_num(c['max_rel_err_B'], 2)}$ & "
            f"${_num(n['points_per_s'])}$ & {r['ratio_symsph_over_compiled']:.2f} \\\\"
        )
    out.append(r"\hline\end{tabular}\end{table}")
    worst_large = max(r["symsph"]["max_rel_err_M_where_M_ge_1e-8"] for r in data["rows"])
    worst_abs = max(r["symsph"]["max_abs_err_M"] for r in data["rows"])
    out.append(
        r"The relative error of $M$ above $10^{-12}$ at large $N$ occurs only at the Nyquist wave, where "
        r"$M$ itself is tiny (a near-total cancellation): where $|M|\ge10^{-8}$ the largest relative error "
        rf"is ${_num(worst_large, 2)}$, and the largest absolute error anywhere is ${_num(worst_abs, 2)}$."
    )
    return "\n".join(out)


def _section_claims(records, schemes):
    from ..derivation.lattice import SEED_FORMULAS, seed_agreement

    by = {(r["scheme"], r["kernel"]): r for r in records}
    out = [r"\section{The derived results against the seed's claims}", r"\begin{enumerate}"]
    for s in schemes:
        every = [r for (sc, _), r in by.items() if sc == s and isinstance(r["smoothness"], int)]
        # a kernel cut where it is not zero (the truncated Gaussians) jumps there: C^-1, no
        # smoothness for an order to equal; said apart, not counted as a failure of the claim
        cut = [r for r in every if r["smoothness"] < 0]
        rows = [r for r in every if r["smoothness"] >= 0]
        if not every:
            continue
        match = [r for r in rows if r["order_phi"] == r["smoothness"]]
        differ = [r for r in rows if r["order_phi"] != r["smoothness"]]
        text = (
            rf"\item \emph{{Order in $\phi$ equals the kernel's smoothness}} ({_tex_escape(s)}): holds for "
            rf"{len(match)} of the {len(rows)} kernels with a smoothness $C^s$, $s\ge0$"
        )
        if cut:
            text += (
                "; the truncated "
                + ", ".join(rf"\texttt{{{_tex_escape(r['kernel'])}}}" for r in cut)
                + (r" is" if len(cut) == 1 else r" are")
                + r" $C^{-1}$ ($w(1)\ne0$: a jump where cut), order "
                + ", ".join(dict.fromkeys(str(r["order_phi"]) for r in cut))
            )
        if differ:
            text += (
                "; differs for "
                + ", ".join(
                    rf"\texttt{{{_tex_escape(r['kernel'])}}} ($C^{{{r['smoothness']}}}$, order {r['order_phi']}"
                    rf" integer / {r['order_phi_generic']} generic)"
                    for r in differ[:6]
                )
                + (" and more" if len(differ) > 6 else "")
            )
        out.append(text + ".")
    uncond = sorted({s for (s, k), r in by.items() if r["unconditional"] and k in ("wendland_c2", "wendland_c4")})
    text = (
        r"\item \emph{Two of the four schemes converge independently of $K$ and $\phi$}: with the Wendland "
        rf"kernels the derivation finds {len(uncond)} unconditional ({', '.join(map(_tex_escape, uncond))})"
    )
    if len(uncond) != 2:
        text += (
            r". The seed singles out its schemes (1) and (2), difference and brookshaw, and does not "
            r"discuss the others; with the four operators as declared in the first section (nested: the "
            r"SPH gradient, in difference form, of the SPH gradient) the derivation finds nested "
            r"unconditional too (its multiplier is the square of the gradient's, as the stability "
            r"section shows). The derivation wins where this differs from the seed"
        )
        conditional = sorted(
            {
                (s, r.get("condition"))
                for (s, k), r in by.items()
                if k in ("wendland_c2", "wendland_c4")
                and s in schemes
                and not r["unconditional"]
                and r.get("condition")
            }
        )
        if conditional:
            text += "; conditional: " + ", ".join(rf"{_tex_escape(s)} (${_condition_math(c)}$)" for s, c in conditional)
    out.append(text + ".")
    for name in SEED_FORMULAS:
        diff = seed_agreement(name)
        out.append(
            rf"\item \emph{{The seed's dispersion relation of the {_tex_escape(name)} scheme}}: derived "
            rf"minus seed $= {sp.latex(diff)}$, " + ("agreement." if diff == 0 else "disagreement.")
        )
    if any("stable" in r for r in records):
        ho4 = sorted({s for (s, k), r in by.items() if k.endswith("_ho4") and r.get("stable") is False})
        always = sorted({s for (s, _) in by} - {s for (s, k), r in by.items() if r.get("stable") is False})
        out.append(
            r"\item \emph{High-order kernels make some SPH Laplacians tensile-unstable; one scheme stays "
            r"stable with classical and high-order kernels}: unstable with a \_ho4 kernel: "
            + (", ".join(map(_tex_escape, ho4)) or "none")
            + "; stable with every kernel analysed: "
            + (", ".join(map(_tex_escape, always)) or "none")
            + "."
        )
    out.append(r"\end{enumerate}")
    return "\n".join(out)


# ---- the build --------------------------------------------------------------------------
_OVERFULL = re.compile(
    r"^Overfull \\hbox \(([\d.]+)pt too wide\) (?:in (paragraph|alignment) at lines (\d+)--(\d+)"
    r"|detected at line (\d+))"
)
_MISSING = re.compile(r"^Missing character: There is no (.+?) in font (.+?)!")


def _table_lines(tex_text):
    """The line numbers (1-based) inside ``tabular`` environments of a ``.tex`` source."""
    inside, depth = set(), 0
    for number, line in enumerate(tex_text.splitlines(), 1):
        depth += line.count(r"\begin{tabular}")
        if depth > 0:
            inside.add(number)
        depth -= line.count(r"\end{tabular}")
    return inside


def typesetting_problems(log_text, tex_text="", tolerance_pt=1.0):
    r"""The problems a reader sees, from a LaTeX log (and its ``.tex``, to tell tables from
    prose): lines wider than the text by more than ``tolerance_pt`` (``Overfull \hbox``; a
    table's too-wide row or whole table is reported "in alignment" or "in paragraph" at
    lines inside its ``tabular``) and characters the fonts do not have (``Missing
    character``, printed as nothing).  One line each.

    >>> typesetting_problems("Overfull \\hbox (12.5pt too wide) in alignment at lines 40--52\n"
    ...                      "Missing character: There is no ^^bf in font cmr10!\n")
    ['table at lines 40--52 is 12.5pt too wide', 'missing character ^^bf in font cmr10']
    """
    tables = _table_lines(tex_text)
    out = []
    for line in log_text.splitlines():
        m = _OVERFULL.match(line)
        if m and float(m.group(1)) > tolerance_pt:
            a, b = (int(m.group(3)), int(m.group(4))) if m.group(3) else (int(m.group(5)), int(m.group(5)))
            what = (
                "table"
                if m.group(2) == "alignment" or tables & set(range(a, b + 1))
                else ("paragraph" if m.group(2) else "box")
            )
            out.append(f"{what} at lines {a}--{b} is {m.group(1)}pt too wide")
        m = _MISSING.match(line)
        if m:
            out.append(f"missing character {m.group(1)} in font {m.group(2)}")
    return out


def _compile(folder, progress):
    tex = f"{REPORT_NAME}.tex"
    if shutil.which("latexmk"):
        cmd = ["latexmk", "-pdf", "-interaction=nonstopmode", "-halt-on-error", "-quiet", tex]
    elif shutil.which("pdflatex"):
        cmd = ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", tex]
    else:
        progress("no latexmk/pdflatex on the PATH: the .tex is written, the PDF is not")
        return None
    progress("compiling the PDF ...")
    for _ in range(1 if cmd[0] == "latexmk" else 2):
        proc = subprocess.run(cmd, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if proc.returncode != 0:
            log = folder / f"{REPORT_NAME}.log"
            lines = log.read_text(errors="replace").splitlines() if log.exists() else proc.stdout.splitlines()
            raise SymsphError("LaTeX failed: " + " | ".join(line for line in lines[-15:] if line.strip())[-400:])
    return folder / f"{REPORT_NAME}.pdf"


def _report_scenes(root, schemes, kernels):
    """The report's scenes, restricted to the requested schemes and kernels."""
    import dataclasses
    from .scenes import load_scene

    out = []
    for path in sorted((root / SCENES_SUBDIR).glob("*.toml")):
        sc = load_scene(path)
        keep_s = tuple(s for s in sc.schemes if schemes is None or s in schemes)
        keep_k = tuple(k for k in sc.kernels if kernels is None or k in kernels)
        if (keep_s or not sc.schemes) and keep_k:  # sound scenes select formulations, not schemes
            out.append(dataclasses.replace(sc, schemes=keep_s, kernels=keep_k))
    return out


def build_report(
    out="reports",
    schemes=None,
    kernels=None,
    jobs=1,
    pdf=True,
    progress=None,
    cache_dir=None,
    use_cache=True,
    project=None,
):
    """Build the report into ``out`` from the scenes in ``derivations/report``; returns the paths written."""
    from ..core import cache
    from ..definitions.kernels import kernel
    from .scenes import output_folder, run_scene
    from .report_lattices import section_lattices
    from .report_sound import section_sound
    from ..definitions.schemes import SCHEMES, scheme

    progress = _progress(progress)
    for s in schemes or ():
        scheme(s)
    for k in kernels or ():
        kernel(k)
    out = output_folder(out, probe_write=True)
    root = Path(project).resolve() if project else project_root()
    if project and not (root / SCENES_SUBDIR).is_dir():
        raise SymsphError(f"{str(root)!r} has no {SCENES_SUBDIR}/ folder")
    scenes = _report_scenes(root, schemes, kernels)
    if cache_dir:
        cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)
    start = time.perf_counter()
    build = Path(tempfile.mkdtemp(prefix=".symsph-report-", dir=out))
    try:
        data = {}
        for sc in scenes:
            progress(f"scene {sc.stem}: {len(sc.schemes or sc.formulations) or 1} x {len(sc.kernels)} pairs ...")
            res = run_scene(sc, build / "scenes" / sc.stem, jobs=jobs, progress=lambda m: progress("  " + m))
            data[sc.stem] = {p.name: json.loads(p.read_text()) for p in res.files if p.suffix == ".json"}
        records = data.get("01_orders", {}).get("orders.json", [])
        orders_by = {(r["scheme"], r["kernel"]): r for r in records}
        used_schemes = [s for s in SCHEMES if schemes is None or s in schemes]
        figs = _Figures(build)
        parts = [
            _section_schemes(used_schemes),
            _section_seed_figures(figs, data, orders_by),
            _orders_table(records),
            _section_error_maps(figs, data),
            _section_stability(figs, data, records, used_schemes),
            _section_verification(figs, data, root, progress),
            section_sound(figs, data),
            section_lattices(figs, data, root),
            _section_claims(records, used_schemes),
        ]
        from .. import __version__

        head = (
            r"\documentclass[10pt]{article}"
            "\n"
            r"\usepackage[margin=2cm]{geometry}\usepackage{amsmath,amssymb,graphicx}"
            "\n"
            r"\tracinglostchars=1\emergencystretch=2em"
            "\n"  # lost characters logged; no prose overfull
            # floats: more per page, float-only pages at least 3/4 full (no half-empty pages)
            r"\renewcommand{\topfraction}{0.9}\renewcommand{\bottomfraction}{0.8}"
            r"\renewcommand{\textfraction}{0.07}\renewcommand{\floatpagefraction}{0.75}"
            r"\setcounter{topnumber}{4}\setcounter{bottomnumber}{2}\setcounter{totalnumber}{6}"
            "\n"
            r"\title{symsph: dispersion analysis of SPH Laplacians and sound waves}"
            "\n"
            rf"\author{{generated by symsph {__version__} with SymPy {sp.__version__}}}"
            "\n"
            r"\date{}"
            "\n"
            r"\begin{document}\maketitle"
            "\n"
            r"\noindent Every number, table and figure below was computed by symsph when this document was "
            r"built, from the scenes in \texttt{derivations/report/} and the output files of the benchmarks; "
            r"the parameters quoted in the prose are the code's own, inserted when the document is built. "
            r"Conventions: support radius $h$, $q=|x|/h$, $\int W\,dx=1$, "
            r"$\phi=\Delta x/h$, $K=\lambda/h$, $B=M-1$."
            "\n"
        )
        tex = head + "\n\n".join(parts) + "\n\\end{document}\n"
        (build / f"{REPORT_NAME}.tex").write_text(tex)
        (build / "orders.json").write_text(json.dumps(records, indent=1) + "\n")
        for problem in figs.problems:
            progress(f"figure: {problem}")
        pdf_path = _compile(build, progress) if pdf else None
        log = build / f"{REPORT_NAME}.log"
        if pdf_path is not None and log.exists():
            for problem in typesetting_problems(log.read_text(errors="replace"), tex):
                progress(f"typesetting: {problem}")
        # move into place: figures and data first, the PDF and its log, the .tex last
        names = (
            list(figs.names)
            + ["orders.json"]
            + ([pdf_path.name] if pdf_path else [])
            + ([log.name] if pdf_path is not None and log.exists() else [])
            + [f"{REPORT_NAME}.tex"]
        )
        for stale in (f"{REPORT_NAME}.pdf", f"{REPORT_NAME}.log"):
            if pdf_path is None and (out / stale).exists():
                (out / stale).unlink()  # a stale PDF (or its log) would not match the new .tex
        written = []
        for name in names:
            os.replace(build / name, out / name)
            written.append(out / name)
        progress(f"report written to {out} in {time.perf_counter() - start:.1f} s")
        return written
    finally:
        shutil.rmtree(build, ignore_errors=True)


def report_main(argv=None):
    """``symsph-report``: build the LaTeX report."""
    from .console import Parser

    parser = Parser(prog="symsph-report", description="Build the symsph LaTeX report (tex, figures, PDF).")
    parser.add_argument("--out", default="reports", help="output folder (default: reports/)")
    parser.add_argument("--scheme", action="append", metavar="NAME", help="restrict to these schemes")
    parser.add_argument("--kernel", action="append", metavar="NAME", help="restrict to these kernels")
    parser.add_argument(
        "--project", help="the symsph checkout holding derivations/report (default: found from the current folder)"
    )
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--no-pdf", action="store_true", help="write the .tex and figures only")
    parser.add_argument("--cache-dir")
    parser.add_argument("--no-cache", action="store_true")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    progress = None if args.quiet else (lambda m: print(f"symsph-report: {m}", file=sys.stderr, flush=True))
    from .console import guarded

    status, _ = guarded(
        "symsph-report",
        lambda: build_report(
            args.out,
            args.scheme,
            args.kernel,
            jobs=args.jobs,
            pdf=not args.no_pdf,
            progress=progress,
            cache_dir=args.cache_dir,
            use_cache=not args.no_cache,
            project=args.project,
        ),
    )
    return status or 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(report_main())
