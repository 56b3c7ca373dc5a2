"""The report's section "Sound waves", from the scenes ``08_sound_orders`` ...
``11_sound_stability`` (every number inserted from their results when the report is built)."""

from __future__ import annotations

import math
import re

import numpy as np
import sympy as sp

__all__ = ["section_sound"]


def _order_cell(p, by_residue):
    if p is None:
        return "--"
    values = sorted(set(v for v in by_residue.values() if v is not None))
    if len(values) <= 1:
        return str(p)
    return f"{p} ({'/'.join(str(by_residue[r]) if by_residue[r] is not None else '?' for r in sorted(by_residue))})"


def _relation_latex(name):
    """``P(Omega) = 0`` of a catalogue formulation in its blocks, and the blocks as lattice sums."""
    from ..analysis.sound import CATALOGUE, wave

    w = wave(kernel="wendland_c4", **CATALOGUE[name])
    P = sp.latex(w.linear.polynomial.as_expr())
    blocks = []
    for b in w.linear.blocks:
        m = b.multiplier
        if len(m.sums) == 1 and m.combination == m.symbols[0]:
            # the block is its one lattice sum: show the summand
            blocks.append(
                f"{sp.latex(b.symbol)}=\\phi\\sum_{{j\\ge1}}F(j\\phi),\\ F(q)={sp.latex(m.sums[0].integrand)}"
            )
        else:
            blocks.append(f"{sp.latex(b.symbol)}: \\texttt{{{b.origin}}}")
    return P, blocks


def section_sound(figs, data):
    """The LaTeX of the section (empty when none of the sound scenes ran)."""
    if not any(k in data for k in ("08_sound_orders", "09_sound_curves", "10_sound_dissipation", "11_sound_stability")):
        return ""
    from .latex import tex_escape as esc
    from .latex import tex_number as _num
    from ..analysis.sound import CATALOGUE, DT_SPACING, STABILITY_SPACINGS
    from ..analysis.sound_stability import TOLERANCE
    from .figures import scene_figure
    from .records import readable_floats

    out = [
        r"\section{Sound waves}",
        r"The source study's subject: a sound wave in a compressible SPH fluid. Each formulation is "
        r"declared as neighbour sums over the particle fields (position, velocity, and density by summation "
        r"or by the continuity equation), linearised symbolically about the lattice at rest, and a Fourier "
        r"mode substituted; every entry of the resulting symbol $A(k)$ reduces to real lattice sums "
        r"$Z_i$ (``blocks''), and $P(\Omega)=\det(-i\Omega k I-A)/(\ldots)=0$ with $\Omega=\omega/(ck)$ is "
        r"the dispersion relation. Units $c=1$, support radius $h=1$; summation-density systems are "
        r"linearised about the lattice's own density $\hat\rho=\phi\sum_j w(j\phi)$, continuity systems "
        r"about $\rho_0=1$; the exact relation is that of the continuum PDE (linear acoustics with viscosity "
        r"$\nu$ and density diffusion $D$; for the artificial viscosity, its own derived long-wave $\nu$). "
        r"Phase-speed error $\mathrm{Re}\,\Omega/\mathrm{Re}\,\Omega_0-1$, damping error "
        r"$\mathrm{Im}\,\Omega/\mathrm{Im}\,\Omega_0-1$. Coefficients of the catalogue: $\nu=0.05$, "
        r"$D=0.1$, $\alpha=1$ ($h_s=h/2$, $\epsilon=0.01$), in units of $ch$.",
    ]
    # -- derived relations
    out.append(r"\subsection{Derived relations}")
    out.append(
        r"For the Wendland C4 kernel (any kernel gives the same form; only the blocks' values change). "
        r"$\beta=P_\mathrm{bg}/(\rho c^2)$."
    )
    out.append(r"{\footnotesize\begin{itemize}")
    for name in CATALOGUE:
        P, blocks = _relation_latex(name)
        # one block per line: the inline formulas cannot break inside
        out.append(
            r"\item \texttt{"
            + esc(name)
            + r"}: $"
            + P
            + r"=0$;"
            + "".join(r"\newline " + f"${b}$" + (";" if i < len(blocks) - 1 else "") for i, b in enumerate(blocks))
        )
    out.append(r"\end{itemize}}")
    # -- orders and stability
    if "08_sound_orders" in data:
        records = data["08_sound_orders"]["orders.json"]
        out.append(r"\subsection{Orders of the phase-speed and damping errors}")
        out.append(
            r"Records of \texttt{derive-orders --sound --json} (scene \texttt{08\_sound\_orders}). $p_K$: the "
            r"continuum error is $c\,(2\pi/K)^{p_K}$ (0: the continuum limit itself differs from the PDE); "
            r"$p_\phi$: the lattice part at fixed $K$ for integer $1/\phi$ (per residue of $N=1/\phi$ where "
            r"it depends on it), $p_g$ for generic $1/\phi$. Each order is checked in the tests against the "
            r"slope of 50-digit roots. Refused: the exact analysis is not available (reasons below)."
        )
        out.append(
            r"\begin{table}[htbp]\centering\scriptsize\caption{Orders of the sound-wave errors.}"
            r"\label{tab:sound-orders}"
        )
        out.append(
            r"\begin{tabular}{llllllll}\hline formulation & kernel & $p_K$ phase & $p_K$ damp. & "
            r"$p_\phi$ phase & $p_\phi$ damp. & $p_g$ & convergence \\ \hline"
        )
        reasons = {}
        for r in records:
            if "refused" in r:
                # one reason per kind of refusal, not per formulation and kernel
                text = re.sub(r"^(orders of|block) \S+( \[\w+\])? with (the piecewise )?kernel \S+:", "", r["refused"])
                text = re.sub(r"^sound orders with the kernel \S+:", "", text).strip()
                tag = reasons.setdefault(text, len(reasons) + 1)
                out.append(
                    f"{esc(r['formulation'])} & \\texttt{{{esc(r['kernel'])}}} & \\multicolumn{{6}}{{l}}"
                    f"{{refused ({tag})}} \\\\"
                )
                continue
            conv = "--" if r["unconditional"] is None else ("uncond." if r["unconditional"] else "cond.")
            if 0 in (r["order_K_phase"], r["order_K_damping"]):
                conv = "continuum differs"
            out.append(
                f"{esc(r['formulation'])} & \\texttt{{{esc(r['kernel'])}}} & {r['order_K_phase']} & "
                f"{'--' if r['order_K_damping'] is None else r['order_K_damping']} & "
                f"{_order_cell(r['order_phi_phase'], r['order_phi_phase_by_residue'])} & "
                f"{_order_cell(r['order_phi_damping'], r['order_phi_damping_by_residue'])} & "
                f"{'--' if r['order_phi_generic'] is None else r['order_phi_generic']} & {conv} \\\\"
            )
        out.append(r"\hline\end{tabular}\end{table}")
        if reasons:
            out.append(
                r"{\footnotesize Refused: " + "; ".join(f"({i}) {esc(text)}" for text, i in reasons.items()) + ".}"
            )
        leads = [
            (r["formulation"], r["kernel"], r["leading_K_phase"], r["leading_K_damping"])
            for r in records
            if "refused" not in r and r["kernel"] == "wendland_c4"
        ]
        if leads:
            out.append(
                r"\begin{table}[htbp]\centering\footnotesize\caption{Leading continuum terms, Wendland C4 "
                r"(phase; damping).}\begin{tabular}{lll}\hline formulation & phase & damping \\ \hline"
            )
            for f, _, ph, dm in leads:
                tex = [("--" if e is None else "$" + sp.latex(readable_floats(sp.sympify(e))) + "$") for e in (ph, dm)]
                out.append(f"{esc(f)} & {tex[0]} & {tex[1]} \\\\")
            out.append(r"\hline\end{tabular}\end{table}")
        out.append(r"\subsection{Stability}")
        out.append(
            r"\emph{Continuum}: Routh--Hurwitz on the long-wave limit of the SPH relation, exact in $k$. "
            r"\emph{Lattice}: at fixed $\phi$ the relation in $s=-i\omega\Delta x/c$ has real coefficients "
            r"that are cosine polynomials in $\theta=k\Delta x$; no mode grows iff the closed Routh--Hurwitz "
            r"conditions ($c_1,c_2\ge0$; for cubics also $c_3\ge0$, $c_1c_2-c_3\ge0$) hold for every "
            r"$\theta$. Each condition, divided by its known zero at $\theta=0$, is certified by Taylor models "
            r"with rigorous remainders (the machinery of the Laplacians' stability), so a narrow band "
            r"cannot be missed; a condition counts as satisfied above $-"
            + _num(TOLERANCE)
            + r"$ of its own scale. Spacings: $1/\phi="
            + ", ".join(f"{1 / p:g}" for p in STABILITY_SPACINGS)
            + r"$. $\Delta t_\mathrm{RK4}$: the largest stable RK4 step $\Delta t\,c/h$ at $\phi="
            + _num(DT_SPACING)
            + r"$ (-- where a mode grows: no step is stable)."
        )
        out.append(
            r"\begin{table}[htbp]\centering\scriptsize\caption{Stability of the sound waves.}"
            r"\label{tab:sound-stability}"
        )
        out.append(
            r"\begin{tabular}{lllp{0.17\textwidth}rr}\hline formulation & kernel & continuum & lattice & "
            r"\shortstack{max. growth\\$\mathrm{Im}\,\omega\,h/c$} & $\Delta t_\mathrm{RK4}$ \\ \hline"
        )
        for r in records:
            st = r.get("stability")
            if st is None:
                out.append(
                    f"{esc(r['formulation'])} & \\texttt{{{esc(r['kernel'])}}} & \\multicolumn{{4}}{{l}}"
                    "{refused} \\\\"
                )
                continue
            lattice = st["lattice"]
            if st["unstable_spacings"]:
                Ns = [1 / p for p in st["unstable_spacings"]]
                lattice += f" ($h/\\Delta x\\in[{min(Ns):g},{max(Ns):g}]$: {len(Ns)} of {len(st['spacings'])})"
            out.append(
                f"{esc(r['formulation'])} & \\texttt{{{esc(r['kernel'])}}} & {st['continuum']} & {lattice} & "
                f"{_num(st['max_growth']) if st['unstable_spacings'] else '--'} & {_num(st['dt_rk4'], 4)} \\\\"
            )
        out.append(r"\hline\end{tabular}\end{table}")
    if "11_sound_stability" in data:
        res = data["11_sound_stability"]["stability.json"]["results"]
        fig, ax = figs.plt.subplots(figsize=(7.0, 0.28 * len(res) + 1.0))
        labels = []
        for row, (label, r) in enumerate(res.items()):
            labels.append(label)
            if "refused" in r:
                ax.text(2, row, "refused (no closed form)", fontsize=6, va="center")
                continue
            for sp_ in r["spacings"]:
                N = 1 / sp_["phi"]
                colour = {"stable": "C2", "unstable": "C3"}.get(sp_["verdict"], "0.5")
                size = 8 if sp_["verdict"] != "unstable" else 8 + 60 * min(sp_["growth"], 1.0)
                ax.scatter([N], [row], s=size, color=colour, marker="o" if sp_["verdict"] != "undecided" else "x")
        ax.set_yticks(range(len(labels)))
        ax.set_yticklabels([esc(x).replace(r"\_", "_") for x in labels], fontsize=6.5)
        ax.set_xscale("log")
        # plain numbers at a few spacings: log-axis minor labels (3x10^0 4x10^0 ...) run together
        from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

        Ns = [1 / sp_["phi"] for r in res.values() if "spacings" in r for sp_ in r["spacings"]]
        if Ns:
            ticks = [
                t
                for t in (1, 2, 3, 4, 5, 6, 8, 10, 15, 20, 30, 40, 60, 100, 200, 500, 1000)
                if min(Ns) / 1.05 <= t <= max(Ns) * 1.05
            ]
            ax.xaxis.set_major_locator(FixedLocator(ticks))
            ax.set_xticklabels([f"{t:g}" for t in ticks], fontsize=7)
            ax.xaxis.set_minor_locator(NullLocator())
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(r"$h/\Delta x = 1/\phi$")
        ax.invert_yaxis()
        fname = figs.save(fig, "sound_stability_map")
        out.append(
            r"\begin{figure}[htbp]\centering\includegraphics[width=\textwidth]{" + fname + r"}"
            r"\caption{Certified lattice verdicts (scene \texttt{11\_sound\_stability}): green stable, red "
            r"unstable (marker area grows with the growth rate $\mathrm{Im}\,\omega\,h/c$), grey crosses "
            r"undecided. The truncated Gaussian with background pressure grows at the shortest waves once "
            r"the support holds enough particles (pairing); delta-SPH with background pressure and no "
            r"viscosity grows on every lattice (its continuum limit is unstable for $\nu<(2\beta-1)D$).}"
            r"\end{figure}"
        )
    # -- curves
    if "09_sound_curves" in data:
        d = data["09_sound_curves"]
        for fname_json, caption in (
            ("along_K.json", "along $K$ at fixed $\\phi$"),
            ("along_phi.json", "along $\\phi$ at fixed $K$"),
        ):
            res = d[fname_json]
            payload = {k.rsplit("/", 1)[0]: v for k, v in res["results"].items()}
            fig = scene_figure("sound_curve", res["params"], payload)
            name = figs.save(fig, "sound_" + fname_json.split(".")[0])
            out.append(
                r"\begin{figure}[htbp]\centering\includegraphics[width=\textwidth]{" + name + r"}"
                r"\caption{Phase-speed and damping errors " + caption + r", Wendland C4 (scene "
                r"\texttt{09\_sound\_curves}); filled markers: positive, open: negative, so a dip of the "
                r"modulus is a sign change.}\end{figure}"
            )
        sim = d.get("simulation.json")
        if sim:
            out.append(r"\subsection{Simulation agreement}")
            out.append(
                r"\texttt{symsph.simulate.sound\_mode}: a periodic compressible particle code written from "
                r"the nonlinear equations (no derivation code), a small-amplitude travelling wave, its "
                r"complex frequency from one step per field with the integrator's error removed. "
                r"$\Omega$: the derived root from 40-digit lattice sums. The tests require "
                r"$10^{-8}$ for every linear formulation. Monaghan's viscosity with its switch "
                r"(approaching pairs only) is not linear: it runs in time "
                r"(\texttt{sound\_decay}, RK4, a travelling wave over whole periods), against the averaged "
                r"model (the switch's first-harmonic gain $1/2$), whose error is that of the model, not of "
                r"the run (marked $^\ast$)."
            )
            out.append(r"\begin{table}[htbp]\centering\scriptsize\caption{Measured against derived $\Omega$.}")
            out.append(
                r"\begin{tabular}{lrrrlr}\hline formulation & $K$ & $\phi$ & particles & "
                r"$\Omega_\mathrm{sim}$ & rel. diff. \\ \hline"
            )
            for label, runs in sim["results"].items():
                if "refused" in runs:
                    continue
                for r in runs:
                    om = complex(*r["omega_sim"])
                    star = "$^\\ast$" if r.get("method", "").startswith("time domain") else ""
                    out.append(
                        f"{esc(label.rsplit('/', 1)[0])}{star} & {_num(r['K'], 4)} & {_num(r['phi'], 4)} & "
                        f"{r['n_particles']} & ${om.real:.12f}{om.imag:+.3e}i$ & "
                        f"${_num(max(r['relative_difference'], 1e-17), 2)}$ \\\\"
                    )
            out.append(r"\hline\end{tabular}\end{table}")
    if "12_sound_finite_amplitude" in data:
        res = data["12_sound_finite_amplitude"]["finite_amplitude.json"]
        p = res["params"]
        out.append(r"\subsection{Finite amplitude: the practical order}")
        out.append(
            r"A standing wave released from rest density with $v=A\sin kx$, $A="
            + _num(p.get("amplitude", 1e-3))
            + r"$, advanced by the particle code (RK4, $\Delta t$ a tenth of both stability limits) for "
            + _num(p.get("periods", 1.25))
            + r" periods $\lambda/c$, against a pseudo-spectral solution of "
            r"the nonlinear isothermal Navier--Stokes equations in the Lagrangian mass coordinate "
            r"($\rho_t=-\rho^2v_m$, $v_t=-\rho_m+\nu\rho(\rho v_m)_m$; its own error from a run with twice "
            r"the modes). Error: the largest velocity difference at the particles, relative to $A$. Beside it, "
            r"the linear theory's prediction of that error from the derived lattice roots and the PDE's roots "
            r"(scene \texttt{12\_sound\_finite\_amplitude}). Slope: the order in $1/K$ between neighbouring "
            r"rows (the derived $p_K$ of the phase error is 2)."
        )
        out.append(
            r"\begin{table}[htbp]\centering\footnotesize\caption{Finite-amplitude error against the "
            r"nonlinear reference.}\begin{tabular}{lrrrrrrr}\hline formulation & $K$ & $\phi$ & particles & "
            r"error & linear prediction & ratio $-1$ & slope \\ \hline"
        )
        for label, runs in res["results"].items():
            if "refused" in runs:
                continue
            prev = None
            for r in runs:
                slope = "--" if prev is None else f"{math.log(prev[1] / r['error']) / math.log(r['K'] / prev[0]):.2f}"
                out.append(
                    f"{esc(label.rsplit('/', 1)[0])} & {r['K']:g} & {_num(r['phi'])} & {r['n_particles']} & "
                    f"${_num(r['error'], 4)}$ & ${_num(r['linear_prediction'], 4)}$ & ${_num(r['ratio'] - 1, 2)}$ & "
                    f"{slope} \\\\"
                )
                prev = (r["K"], r["error"])
        out.append(r"\hline\end{tabular}\end{table}")
    # -- dissipation
    if "10_sound_dissipation" in data:
        d = data["10_sound_dissipation"]
        cheap = d["cheapest.json"]
        p = cheap["params"]
        out.append(r"\subsection{The dissipation models compared}")
        out.append(
            r"Each model is calibrated to the same kinematic viscosity $\nu=" + _num(p["nu"]) + r"\,ch$ on "
            r"continuity density and the difference pressure gradient: a Laplacian $\nu L(v)$; Monaghan's "
            r"artificial viscosity with $\alpha=\nu/\nu_\mathrm{eff}(\alpha=1)$, $\nu_\mathrm{eff}$ its "
            r"derived long-wave viscosity; delta-SPH with $D=\nu$ (its continuum relation is exactly "
            r"viscous acoustics). $N$: the smallest $h/\Delta x$ from which $|B|\le"
            + _num(p["target"])
            + r"$ holds on every finer integer lattice (scene \texttt{10\_sound\_dissipation}), each residue "
            r"class of the lattice error searched separately until it has settled, so no entry is a search "
            r"limit; neighbours $2N-1$; $B$ and the phase error at that $N$; \emph{classes}: residue classes "
            r"that already pass below $N$; --: not reached (the continuum error alone exceeds the target); "
            r"every listed lattice is certified stable. A finding: delta-SPH and the Brookshaw viscosity give identical lattice relations "
            r"(the mass and momentum equations exchange the same operator), so they tie everywhere."
        )
        for Kv in p["K"] if isinstance(p["K"], list) else [p["K"]]:
            rows = [r for r in cheap["results"] if r["K"] == Kv]
            out.append(
                r"\begin{table}[htbp]\centering\scriptsize\caption{Fewest neighbours for $|B|\le"
                + _num(p["target"])
                + rf"$ at $K={Kv:g}$.}}"
            )
            out.append(
                r"\begin{tabular}{llrrrrll}\hline model & kernel & $N$ & neighbours & $B$ & phase error & "
                r"coefficient & classes \\ \hline"
            )
            for r in rows:
                if r.get("refused"):
                    out.append(
                        f"{esc(r['model'])} & \\texttt{{{esc(r['kernel'])}}} & \\multicolumn{{6}}{{l}}"
                        "{refused (no closed form)} \\\\"
                    )
                    continue
                coef = ("$\\alpha=" + _num(r["coefficient"], 4) + "$") if r["model"] == "monaghan" else "--"
                out.append(
                    f"{esc(r['model'])} & \\texttt{{{esc(r['kernel'])}}} & "
                    f"{'--' if r['N'] is None else r['N']} & {'--' if r['N'] is None else r['neighbours']} & "
                    f"${_num(r['B'], 2)}$ & ${_num(r['phase_error'], 2)}$ & {coef} & "
                    f"{esc(_classes(r))} \\\\"
                )
            out.append(r"\hline\end{tabular}\end{table}")
        spur = d["spurious.json"]
        fig = scene_figure("sound_spurious", spur["params"], spur["results"])
        name = figs.save(fig, "sound_spurious")
        out.append(
            r"\begin{figure}[htbp]\centering\includegraphics[width=\textwidth]{" + name + r"}"
            r"\caption{Damping that shock-capturing terms put on a sound wave that physically is undamped: "
            r"logarithmic decrement per period $-2\pi\,\mathrm{Im}\,\omega/\mathrm{Re}\,\omega$ of Monaghan's "
            r"viscosity ($\alpha=" + _num(spur["params"].get("alpha", 1.0)) + r"$) and delta-SPH "
            r"($\delta=" + _num(spur["params"].get("delta", 0.1)) + r"$, $D=\delta h_s c$), against "
            r"$2\pi^2\nu_\mathrm{eff}/K$ (dashed), the continuum limit: first order in $h/\lambda$, so a "
            r"wave resolved by $K$ support radii loses about $2\pi^2\nu_\mathrm{eff}/K$ of its amplitude "
            r"per period whatever the kernel (scene \texttt{10\_sound\_dissipation}).}\end{figure}"
        )
        rows = []
        for kern, models in spur["results"].items():
            for m in models:
                if "refused" in m:
                    continue
                Ks = np.array(m["K"])
                j = int(np.argmin(np.abs(Ks - 20.0)))
                rows.append(
                    f"{esc(m['model'])} & \\texttt{{{esc(kern)}}} & ${_num(m['nu_eff'], 4)}$ & "
                    f"${Ks[j]:.3g}$ & ${_num(m['decrement'][-1][j], 3)}$ \\\\"
                )
        if rows:
            out.append(
                r"\begin{table}[htbp]\centering\footnotesize\caption{Spurious damping per period near "
                r"$K=20$, $\phi=" + _num(spur["params"]["phi"][-1]) + r"$.}\begin{tabular}{llrrr}\hline "
                r"model & kernel & $\nu_\mathrm{eff}/(ch)$ & $K$ & decrement \\ \hline"
            )
            out.extend(rows)
            out.append(r"\hline\end{tabular}\end{table}")
    return "\n".join(out)


def _classes(row):
    """The residue classes that pass below a cheapest row's ``N`` (and sporadic passes)."""
    from ..analysis.resolution import classes_note

    by = {int(r): n for r, n in (row.get("N_by_residue") or {}).items()}
    return classes_note(row.get("N"), by, row.get("also_passing") or ())
