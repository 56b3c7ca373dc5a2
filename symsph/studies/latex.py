"""Small LaTeX helpers shared by the report's sections."""

from __future__ import annotations

import math

__all__ = ["tex_escape", "tex_number"]


def tex_escape(text):
    """``text`` safe in LaTeX's text mode."""
    # < and > are not text glyphs in LaTeX's default font encoding (they print as inverted marks)
    return (
        str(text)
        .replace("\\", r"\textbackslash{}")
        .replace("_", r"\_")
        .replace("%", r"\%")
        .replace("&", r"\&")
        .replace("#", r"\#")
        .replace("^", r"\^{}")
        .replace(">=", r"$\geq$")
        .replace("<=", r"$\leq$")
        .replace(">", r"$>$")
        .replace("<", r"$<$")
    )


def tex_number(x, digits=3):
    """A float in LaTeX, ``1.23\\times10^{-4}`` style, deterministic."""
    if x is None:
        return "--"
    x = float(x)
    if x == 0:
        return "0"
    if not math.isfinite(x):
        return r"\infty" if x > 0 else r"-\infty"
    e = int(math.floor(math.log10(abs(x))))
    if -3 <= e <= 3:
        return f"{x:.{max(0, digits - 1 - e)}f}" if e < digits else f"{x:.0f}"
    m = x / 10**e
    return f"{m:.{digits - 1}f}\\times10^{{{e}}}"
