"""The generated LaTeX report (issue: report)."""

import json
import re
import shutil
import subprocess

import pytest

from symsph.studies import report
from symsph.studies.cli import derive_orders_main
from symsph.core.errors import SymsphError

SUBSET = dict(schemes=["difference", "brookshaw"], kernels=["wendland_c2", "quartic_spline"])


#: the progress lines of the module's build (typesetting and figure problems are reported there)
PROGRESS = []


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    report.build_report(out, jobs=1, progress=PROGRESS.append, **SUBSET)
    return out


def test_files_exist_are_nontrivial_and_referenced(built):
    tex = (built / f"{report.REPORT_NAME}.tex").read_text()
    figures = sorted(p.name for p in built.glob("*.pdf") if p.stem != report.REPORT_NAME)
    assert len(figures) >= 6
    for name in figures:
        assert (built / name).stat().st_size > 5000
        assert "{" + name + "}" in tex
    for name in re.findall(r"\\includegraphics\[[^]]*\]\{([^}]+)\}", tex):
        assert (built / name).exists()
    assert not list(built.glob(".symsph-report-*"))  # the build folder is gone


@pytest.mark.skipif(not (shutil.which("latexmk") or shutil.which("pdflatex")), reason="no TeX installation")
def test_pdf_compiles(built):
    pdf = built / f"{report.REPORT_NAME}.pdf"
    assert pdf.exists() and pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 50_000


def test_tex_is_deterministic(built, tmp_path):
    report.build_report(tmp_path, jobs=1, pdf=False, **SUBSET)
    assert (tmp_path / f"{report.REPORT_NAME}.tex").read_bytes() == (built / f"{report.REPORT_NAME}.tex").read_bytes()


def test_table_equals_derive_orders_json(built, capsys):
    args = sum((["--scheme", s] for s in SUBSET["schemes"]), []) + sum((["--kernel", k] for k in SUBSET["kernels"]), [])
    assert derive_orders_main(args + ["--json", "--quiet", "--jobs", "1"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert json.loads((built / "orders.json").read_text()) == cli
    tex = (built / f"{report.REPORT_NAME}.tex").read_text()
    for scheme in SUBSET["schemes"]:
        table = tex[tex.index("\\caption{Scheme \\texttt{" + scheme + "}.}") :]
        table = table[: table.index("\\end{tabular}")]
        rows = [line for line in table.splitlines() if line.startswith("\\texttt{")]
        mine = [r for r in cli if r["scheme"] == scheme]
        assert len(rows) == len(mine)
        for line, r in zip(rows, mine):
            assert line.startswith("\\texttt{" + r["kernel"].replace("_", "\\_") + "} & ")
            cells = [c.strip() for c in line.rstrip("\\ ").split("&")]
            assert cells[2].split()[0] == str(r["order_phi"])
            assert cells[3] == str(r["order_phi_generic"]) and cells[4] == str(r["order_K"])
            assert cells[6] == ("yes" if r["stable"] else "no")


def test_claims_section_is_computed(built):
    tex = (built / f"{report.REPORT_NAME}.tex").read_text()
    claims = tex[tex.index("against the seed's claims") :]
    assert "derived minus seed $= 0$" in claims
    assert "Order in $\\phi$ equals the kernel's smoothness" in claims


def test_bad_output_folders(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(SymsphError, match="is a file"):
        report.build_report(blocker, **SUBSET)
    assert report.report_main(["--out", str(blocker), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "is a file" in err
    assert report.report_main(["--out", "/proc/symsph-report/x", "--quiet"]) == 2
    assert "cannot create" in capsys.readouterr().err
    assert report.report_main(["--out", str(tmp_path / "r"), "--scheme", "laplace", "--quiet"]) == 2


def test_failed_build_leaves_nothing_that_looks_complete(tmp_path, monkeypatch):
    def boom(*a, **k):
        raise SymsphError("simulated failure in the last section")

    monkeypatch.setattr(report, "_section_claims", boom)
    with pytest.raises(SymsphError):
        report.build_report(tmp_path, jobs=1, pdf=False, schemes=["difference"], kernels=["wendland_c2"])
    assert list(tmp_path.iterdir()) == []


def test_every_legend_matches_its_plotted_series(built):
    assert [line for line in PROGRESS if line.startswith("figure:")] == []


def test_legend_problems_are_found():
    from symsph.studies.figures import legend_problems, pyplot

    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2)
    a.plot([1, 2], [1, 2], label="shown")
    a.plot([1, 2], [2, 1], label="missing")
    b.plot([1, 2], [1, 1], label="shown")  # the same series in the other panel
    a.legend(handles=a.get_lines()[:1])
    assert legend_problems(fig) == ["series 'missing' is in no legend"]
    fig2, ax = plt.subplots()
    ax.plot([1, 2], [1, 2], label="a")
    ax.plot([1, 2], [1, 3], label="a")
    ax.legend()
    assert legend_problems(fig2) == ["legend lists 'a' twice"]
    plt.close(fig)
    plt.close(fig2)


@pytest.mark.skipif(
    not (shutil.which("latexmk") or shutil.which("pdflatex")) or not shutil.which("pdftoppm"),
    reason="no TeX installation or no poppler-utils (.ci/run installs both)",
)
def test_every_page_renders_and_nothing_is_overfull_or_missing(built, tmp_path):
    """The log of the build: no table wider than the text, no character the fonts lack; and
    every page of the PDF renders (pdftoppm) to a page with ink on it."""
    log = (built / f"{report.REPORT_NAME}.log").read_text(errors="replace")
    assert report.typesetting_problems(log) == []
    assert [line for line in PROGRESS if line.startswith("typesetting:")] == []
    pdf = built / f"{report.REPORT_NAME}.pdf"
    info = subprocess.run(["pdfinfo", str(pdf)], capture_output=True, text=True, check=True).stdout
    pages = int(re.search(r"^Pages:\s+(\d+)", info, re.M).group(1))
    subprocess.run(["pdftoppm", "-r", "30", "-gray", str(pdf), str(tmp_path / "page")], check=True)
    rendered = sorted(tmp_path.glob("page*.pgm"))
    assert len(rendered) == pages >= 5
    for page in rendered:
        data = page.read_bytes()
        header = re.match(rb"P5\s+(\d+)\s+(\d+)\s+255\s", data)  # binary PGM
        pixels = data[header.end() :]
        # some ink on every page: a few lines of text at 30 dpi are a few hundred grey pixels
        assert sum(1 for p in pixels if p < 220) > 100, page.name


def test_a_residue_with_a_higher_order_is_listed_not_dropped(built):
    """difference x quartic spline: phi^3 for N = 1..4 (mod 5) and phi^4 for N = 0 (mod 5); the
    leading-term table names the residue whose order is higher instead of omitting it."""
    tex = (built / f"{report.REPORT_NAME}.tex").read_text()
    assert r"$N\equiv0\ (\mathrm{mod}\ 5)$: higher order ($\phi^{4}$)" in tex


def test_nyquist_table_separates_zero_rounding_and_damping():
    """The shortest wave's damping: exact zeros read 0, values below the scan's resolution are not
    given a sign they do not have, real damping is printed."""
    records = [
        {"scheme": "nested", "kernel": "wendland_c4", "M_nyquist_by_N": [0.0] * 3 + [0.0] + [-1.2e-39] * 96},
        {"scheme": "brookshaw", "kernel": "wendland_c4", "M_nyquist_by_N": [0.5] * 3 + [0.17] + [2.8e-4] * 96},
    ]
    tex = report._nyquist_table(records)
    row = next(line for line in tex.splitlines() if line.startswith(r"\texttt{Wc4}"))
    cells = [c.strip() for c in row.rstrip("\\ ").split("&")[1:]]
    assert cells[0] == "0" and cells[1] == "$<10^{-13}$", cells
    assert cells[2] == "$0.17$" and cells[3].startswith("$2.8"), cells
    assert report._nyquist_table([{"scheme": "nested", "kernel": "x"}]) == ""
