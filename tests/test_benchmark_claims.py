"""The README's speed and accuracy figures, recomputed from the benchmark's results file.

Speed is measured by ``benchmarks/work_precision.py`` (not asserted here: timings are the
machine's); what is tested is that the prose quotes the file it cites, so a rerun that
changes the ratios fails until the README says what was measured.
"""

import json
from pathlib import Path
from stated import stated_text

ROOT = Path(__file__).resolve().parent.parent


def _rows():
    data = json.loads((ROOT / "benchmarks" / "results" / "work_precision.json").read_text())
    return {r["N"]: r for r in data["rows"]}


def _speed_paragraph():
    text = stated_text()
    start = text.index("Speed (`benchmarks/results/work_precision.json`")
    return " ".join(text[start : text.index("Dependencies: sympy")].split())


def _sig(v, digits):
    return f"{float(f'{v:.{digits}g}'):g}"


def test_speed_ratios_are_the_measured_ones():
    rows, prose = _rows(), _speed_paragraph()
    ratio = {N: r["ratio_symsph_over_compiled"] for N, r in rows.items()}
    small = [ratio[N] for N in (2, 4, 6)]
    assert f"{min(small):.1f} to {max(small):.1f} times faster for `N = 2 ... 6`" in prose
    for N in (10, 30, 100):
        assert f"{ratio[N]:.1f} at `N = {N}`" in prose, N
    assert f"{_sig(ratio[1000], 2)} at `N = 1000`" in prose
    assert f"about {_sig(ratio[10000], 1)} at `N = 10000`" in prose
    numpy = [r["ratio_symsph_over_numpy"] for r in rows.values()]
    assert f"ratios are {min(numpy):.1f} to {_sig(max(numpy), 2)}" in prose


def test_accuracy_at_N_1000_is_the_measured_one():
    r = _rows()[1000]
    prose = _speed_paragraph()
    assert (
        f"`{r['symsph']['max_rel_err_B']:.0e}` against `{r['compiled']['max_rel_err_B']:.0e}`".replace("e-0", "e-")
        in prose
    )
