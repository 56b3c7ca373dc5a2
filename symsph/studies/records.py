"""Plain records of the analysis (what ``derive-orders --json`` prints and scenes store) and
their text rendering.  Exact expressions stay SymPy objects until here; this is the edge
where they become strings.
"""

from __future__ import annotations

import math
import textwrap

import sympy as sp

__all__ = ["record", "format_table", "short_expression", "TABLE_WIDTH"]

#: the text table of ``derive-orders`` fits a terminal this wide
TABLE_WIDTH = 120


def record(orders, stability=None):
    """One JSON-ready record: the orders, and the stability verdict when it was computed."""
    rec = orders.to_dict()
    if stability is not None:
        rec.update({k: v for k, v in stability.to_dict().items() if k not in ("scheme", "kernel")})
    return rec


def readable_floats(expr, digits=10):
    """``expr`` with each high-precision float that is a rational of denominator up to
    ``10^6`` (to 1e-40 relative) replaced by it, the rest rounded to ``digits``: the sound
    orders' leading terms come from 60-digit series, and ``-2 pi^2/(15 K^2)`` reads better
    than ``-0.1333... pi^2/K^2``."""

    def tidy(f):
        r = sp.Rational(str(f)).limit_denominator(10**6)
        if abs(float(f)) == 0 or abs(sp.N(r - f, 60)) <= 1e-40 * abs(f):
            return r
        return sp.Float(f, digits)

    return expr.xreplace({f: tidy(f) for f in expr.atoms(sp.Float)})


def short_expression(expr):
    """A short text form of an exact expression (transcendental constants to 4 digits,
    high-precision floats as rationals where they are, else to 10 digits); a
    ``Piecewise`` in ``N mod L`` becomes ``N%L=r: ...`` cases."""

    def short(e):
        e = readable_floats(e)
        if e.has(sp.erf) or any(isinstance(a, sp.exp) and not a.free_symbols for a in e.atoms(sp.exp)):
            e = sp.N(e, 4)
        return sp.sstr(e)

    pw = [p for p in sp.Mul.make_args(expr) if isinstance(p, sp.Piecewise)]
    if not pw:
        return short(expr)
    rest = sp.Mul(*[f for f in sp.Mul.make_args(expr) if not isinstance(f, sp.Piecewise)])
    cases = []
    for value, cond in pw[0].args:
        if cond is sp.true:
            continue
        parts = cond.args if isinstance(cond, sp.Or) else (cond,)
        residues = [c.rhs for c in parts]
        modulus = parts[0].lhs.args[1]
        cases.append(f"N%{modulus}={','.join(map(str, residues))}: {short(rest * value)}")
    return "; ".join(cases)


def _order_cell(o):
    if o.order_phi is None:
        return "-"
    vals = sorted({v for v in o.order_phi_by_residue.values() if v is not None})
    if len(vals) > 1:
        detail = ",".join(str(o.order_phi_by_residue[r]) for r in sorted(o.order_phi_by_residue))
        return f"{o.order_phi} (N%{o.residue_modulus}: {detail})"
    return str(o.order_phi)


def _convergence_cell(o):
    if o.unconditional:
        return "unconditional"
    if o.converges:
        return f"{sp.sstr(o.condition)} -> 0"
    if o.order_K is not None and o.order_K < 0:
        return f"no: M_0 ~ K^{-o.order_K}"
    return "no: bias as K -> oo" if o.continuum_bias is not None else "no"


def _distinct(a, b):
    """``"a,b"`` with as few significant digits (at least 3) as tell the two ends apart."""
    for digits in range(3, 17):
        left, right = f"{a:.{digits}g}", f"{b:.{digits}g}"
        if left != right:
            break
    return f"{left},{right}"


def _stable_cell(st):
    if st is None:
        return "-"
    if st.stable:
        return "yes"
    wide = [iv for iv in st.failing_phi_intervals if iv[0] != iv[1]]
    parts = []
    if wide:
        a, b = wide[0]
        parts.append(f"phi in [{_distinct(a, b)}]" + (f" +{len(wide) - 1}" if len(wide) > 1 else ""))
    if st.unstable_N and not wide:
        parts.append(f"{len(st.unstable_N)} of N<={st.N_scanned}")
    return "no: " + (", ".join(parts) if parts else "continuum")


def format_table(rows, width=TABLE_WIDTH):
    """The ``derive-orders`` table: one line per pair (fits ``width`` columns), then the
    leading ``phi`` terms as ``K -> oo`` and the unstable sets, wrapped to ``width``."""
    header = ["scheme", "kernel", "C^s", "order_phi", "generic", "order_K", "convergence", "stable"]
    body, notes = [], []
    for row in rows:
        o, st = row if isinstance(row, tuple) else (row, None)
        smooth = "inf" if o.smoothness == math.inf else str(o.smoothness)
        body.append(
            [
                o.scheme,
                o.kernel,
                smooth,
                _order_cell(o),
                str(o.order_phi_generic),
                str(o.order_K),
                _convergence_cell(o),
                _stable_cell(st),
            ]
        )
        lead = f"{o.scheme} x {o.kernel}: {short_expression(o.leading_term_large_K)}"
        notes.append(lead)
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in [header] + body]
    lines.insert(1, "  ".join("-" * w for w in widths))
    lines.append("")
    lines.append("Leading term of M - M_0 in phi as K -> oo (integer 1/phi, by residue of N where it matters):")
    for text in notes:
        lines.extend(textwrap.wrap(text, width=width, subsequent_indent="    ", break_on_hyphens=False))
    unstable = [r[1] for r in rows if isinstance(r, tuple) and r[1] is not None and r[1].unstable_N]
    if unstable:
        lines.append("")
        lines.append(f"Unstable integer 1/phi = N <= {unstable[0].N_scanned} (certified):")
        for st in unstable:
            lines.extend(
                textwrap.wrap(
                    f"{st.scheme} x {st.kernel}: {st.unstable_pattern}", width=width, subsequent_indent="    "
                )
            )
    return "\n".join(lines)


def _order_text(p, by_residue=None):
    if p is None:
        return "-"
    if by_residue and len(set(v for v in by_residue.values())) > 1:
        return "/".join(str(by_residue[r]) if by_residue[r] is not None else "?" for r in sorted(by_residue))
    return str(p)


def format_sound_table(rows, width=TABLE_WIDTH):
    """The ``derive-orders --sound`` table: per (formulation, kernel) the orders of the
    phase-speed and damping errors in ``1/K`` (continuum) and ``phi`` (lattice, integer
    ``1/phi``; ``generic`` for non-integer), then the notes, wrapped to ``width``."""
    header = ["formulation", "kernel", "K:phase", "K:damp", "phi:phase", "phi:damp", "generic", "convergence"]
    body, notes, stability = [], [], []
    for row in rows:
        name, kern, o = row[:3]
        if len(row) > 3:
            stability.append([name, kern] + _stability_cells(row[3]))
        if isinstance(o, str):
            body.append([name, kern] + ["-"] * 5 + ["refused"])
            notes.append(f"{name} x {kern}: {o}")
            continue
        conv = "-" if o.unconditional is None else ("unconditional" if o.unconditional else "conditional")
        if 0 in (o.order_K_phase, o.order_K_damping):
            conv = "no: continuum differs"
        body.append(
            [
                name,
                kern,
                _order_text(o.order_K_phase),
                _order_text(o.order_K_damping),
                _order_text(o.order_phi_phase, o.order_phi_phase_by_residue),
                _order_text(o.order_phi_damping, o.order_phi_damping_by_residue),
                _order_text(o.order_phi_generic),
                conv,
            ]
        )
        lead = f"phase {short_expression(o.leading_K_phase)}"
        if o.leading_K_damping is not None:
            lead += f"; damping {short_expression(o.leading_K_damping)}"
        notes.append(f"{name} x {kern}: {lead}" + "".join(f"; {n}" for n in o.notes))
    lines = _columns(header, body)
    lines.append("")
    lines.extend(
        textwrap.wrap(
            "Sound: Omega = omega/(c k) of the forward wave; errors Re(Omega)/Re(Omega_exact) - 1 (phase) and "
            "Im/Im - 1 (damping); K:* = p for a continuum error c (2 pi/K)^p, phi:* per residue of N where it "
            "differs. Leading continuum terms:",
            width=width,
        )
    )
    for text in notes:
        lines.extend(textwrap.wrap(text, width=width, subsequent_indent="    ", break_on_hyphens=False))
    if stability:
        lines.append("")
        lines.extend(
            _columns(
                [
                    "formulation",
                    "kernel",
                    "long waves",
                    "continuum",
                    "grows at K",
                    "lattice",
                    "grows at 1/phi",
                    "max growth",
                    "dt_rk4",
                ],
                stability,
            )
        )
        lines.append("")
        lines.extend(
            textwrap.wrap(
                "Stability: long waves = Routh-Hurwitz on the K -> oo limit, exact in k (damped, neutral or "
                "unstable); continuum = the SPH continuum (dx -> 0 at fixed h) over every K, scanned down to "
                "K = 0.01 at a step resolving the kernel's oscillation and sampled to K = 2e-5 (growing bands "
                "in K: refining the particles at fixed h does not remove them); lattice = certified "
                "Routh-Hurwitz conditions (cosine polynomials in k dx) at 1/phi = "
                + ", ".join(f"{1 / p:g}" for p in _spacings(rows))
                + ", with a neighbour exactly at q = 1 "
                "excluded (* : a kernel that does not vanish there, whose verdicts differ with it included: see "
                "--json edge_include); max growth = largest Im(omega) h/c there; dt_rk4 = largest stable RK4 "
                "step dt c/h at phi = 0.1 (- when a mode grows there).",
                width=width,
            )
        )
    return "\n".join(lines)


def _columns(header, body):
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in [header] + body]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return lines


def _spacings(rows):
    for row in rows:
        if len(row) > 3 and not isinstance(row[3], str):
            return row[3].spacings
    return ()


def _stability_cells(st):
    if isinstance(st, str):
        return ["-", "-", "-", "refused", "-", "-", "-"]
    where = _ranges([round(1 / p, 6) for p in st.unstable_spacings], [round(1 / p, 6) for p in st.spacings])
    cont = (
        "-"
        if st.continuum == "stable"
        else (
            ", ".join(f"{lo:.3g}-{hi:.3g}" for lo, hi in st.continuum_bands[:2])
            + (f" +{len(st.continuum_bands) - 2}" if len(st.continuum_bands) > 2 else "")
        )
    )
    return [
        st.long_wave,
        st.continuum,
        cont,
        st.lattice_summary + ("*" if st.edge_include else ""),
        where or "-",
        f"{st.max_growth:.3g}" if st.unstable_spacings else "-",
        "-" if st.dt_rk4 is None else f"{st.dt_rk4:.4g}",
    ]


def _ranges(bad, every):
    """``"7.5-100"``: runs of consecutive entries of ``every`` that are in ``bad``."""
    out, run = [], []
    for v in every:
        if v in bad:
            run.append(v)
        elif run:
            out.append(run)
            run = []
    if run:
        out.append(run)
    return ", ".join(f"{r[0]:g}" if len(r) == 1 else f"{r[0]:g}-{r[-1]:g}" for r in out)


def sound_record(row):
    """One JSON record of ``derive-orders --sound --json`` (``stability``: the
    :class:`~symsph.analysis.sound.SoundStability` record, or ``stability_refused``)."""
    name, kern, o = row[:3]
    out = (
        {"formulation": name, "kernel": kern, "refused": o}
        if isinstance(o, str)
        else {"formulation": name, **o.to_dict()}
    )
    if len(row) > 3:
        st = row[3]
        if isinstance(st, str):
            out["stability_refused"] = st
        else:
            out["stability"] = st.to_dict()
    return out


def lattice_record(scheme_name, kernel_name, lattice_name, orders):
    """One JSON record of the ``derive-orders --lattice`` table."""
    return {"scheme": scheme_name, "kernel": kernel_name, "lattice": lattice_name, **orders.to_dict()}


def format_lattice_table(rows, lattice_name, width=TABLE_WIDTH):
    """The ``derive-orders --lattice`` table: ``rows`` of ``(scheme, kernel, LatticeOrders)``
    (or a refusal string in place of the orders)."""
    header = ["scheme", "kernel", "order_phi", "from", "order_K", "convergence", "M_0 - 1 (leading)"]
    body, refused = [], []
    for s, k, o in rows:
        if isinstance(o, str):
            refused.append((k, o))
            continue
        src = o.singularities[0] if o.singularities else None
        where = "-" if src is None else ("origin" if src.location == 0 else f"r={src.location}")
        if src is not None and src.part == "constant":
            where += " (u=1)"
        order = "-" if o.order_phi is None else str(o.order_phi) + ("" if o.absolutely_convergent else "*")
        if o.unconditional:
            conv = "unconditional"
        elif o.converges:
            conv = f"{sp.sstr(o.condition)} -> 0"
        else:
            conv = "no" if o.order_K is None or o.order_K >= 0 else f"no: M_0 ~ K^{-o.order_K}"
        body.append([s, k, order, where, str(o.order_K), conv, short_expression(o.continuum_leading)])
    lines = [
        f"Orders on the {lattice_name} lattice (Poisson summation; envelope in phi, the sphere |x| = h off the lattice):",
        "",
    ]
    lines += _columns(header, body)
    if any(r[2].endswith("*") for r in body):
        lines.append("")
        lines.append("* order <= d: the alias sum is not absolutely convergent; the exponent holds to within a log.")
    if refused:
        lines.append("")
        names = sorted({k for k, _ in refused})
        lines.extend(textwrap.wrap(f"Not on this lattice: {', '.join(names)} ({refused[0][1]}).", width=width))
    return "\n".join(lines)
