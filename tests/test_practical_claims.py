"""The README's claims about the practical-convergence study, recomputed from its results file.

``derivations/results/practical_orders.json`` is written by ``derivations/practical_orders.py``
(Lagrangian Burgers runs, minutes); the report and the README quote it.  These tests read the
file and check every number the README states about it, so a rerun that changes them fails
here instead of leaving the prose behind.
"""

import json
import re
from pathlib import Path

import pytest
from stated import stated_text

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "derivations" / "results" / "practical_orders.json"


@pytest.fixture(scope="module")
def rows():
    data = json.loads(RESULTS.read_text())
    assert not data["quick"], "the committed results must come from the full study"
    return {(r["scheme"], r["kernel"]): r for r in data["rows"]}


@pytest.fixture(scope="module")
def claims():
    text = stated_text()
    start = text.index("* Lagrangian viscous Burgers against Cole-Hopf")
    end = text.find("\n# ", start)  # the next page of the documentation
    return " ".join(text[start : end if end > 0 else len(text)].split())


def test_resolutions_are_the_stated_ones(rows, claims):
    for r in rows.values():
        assert r["order_in_K"]["K"] == [4, 8, 16, 32] and r["order_in_K"]["phi"] == 1 / 32
        assert r["order_in_phi"]["K"] == 16 and len(r["order_in_phi"]["local_orders"]) == 3
        assert len(r["order_in_phi"]["difference_max"]) == 4  # four differences of successive phi
    assert "`K = 4 ... 32` at `phi = 1/32`" in claims and "`n = 64 ... 1024`" in claims


def test_orders_in_phi(rows, claims):
    for r in rows.values():
        assert abs(r["order_in_phi"]["local_orders"][-1] - r["derived"]["order_phi"]) <= 0.6, r["order_in_phi"]
    assert f"{rows[('difference', 'wendland_c4')]['order_in_phi']['local_orders'][-1]:.2f} for 4" in claims
    assert f"{rows[('nested', 'wendland_c4_ho4')]['order_in_phi']['local_orders'][-1]:.2f} for 6" in claims


def test_orders_in_inverse_K(rows, claims):
    for s in ("difference", "nested", "brookshaw"):
        assert all(abs(v - 2) <= 0.07 for v in rows[(s, "wendland_c4")]["order_in_K"]["local_orders"])
    nested = rows[("nested", "wendland_c4_ho4")]["order_in_K"]["local_orders"]
    assert f"({min(nested):.2f} ... {max(nested):.2f})" in claims
    diff = rows[("difference", "wendland_c4_ho4")]["order_in_K"]
    brook = rows[("brookshaw", "wendland_c4_ho4")]["order_in_K"]["local_orders"]
    assert f"reach {max(diff['local_orders']):.2f} and {max(brook):.2f}" in claims
    assert abs(diff["local_orders"][-1]) < 0.1  # the error stops falling at K = 16
    assert all(abs(v + 2) < 0.15 for v in rows[("direct", "wendland_c4_ho4")]["order_in_K"]["local_orders"][1:])


def test_disorder_factors(rows, claims):
    def factor(s, k):
        dis = rows[(s, k)]["disorder"]
        return dis["perturbed_error_max"]["0.3"] / dis["regular_error_max"]

    ho4 = {s: factor(s, "wendland_c4_ho4") for s in ("direct", "brookshaw", "nested", "difference")}
    stated = "(" + ", ".join(f"{s} {v:.0f}" for s, v in ho4.items()) + ")"
    assert stated in claims, stated
    assert f"by {min(ho4.values()):.0f} to {max(ho4.values()):.0f} with WC4_ho4" in claims.replace("\n", " ")
    wc4 = [factor(s, "wendland_c4") for s in ("direct", "brookshaw", "nested", "difference")]
    assert f"by {min(wc4):.2f} to {max(wc4):.0f} with WC4" in claims
    d_ho4 = rows[("difference", "wendland_c4_ho4")]["disorder"]["perturbed_error_max"]["0.3"]
    d_wc4 = rows[("difference", "wendland_c4")]["disorder"]["perturbed_error_max"]["0.3"]
    assert f"{d_ho4:.2g} against {d_wc4:.2g}" in claims
    assert re.search(r"no better than WC4", claims) and d_ho4 > d_wc4
