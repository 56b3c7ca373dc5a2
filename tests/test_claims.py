"""The documentation's computed sentences (``<!-- claim:NAME -->`` blocks) are what the
computation says now (``symsph.studies.claims``)."""

import pytest

from stated import ROOT
from symsph.studies import claims

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def test_every_marked_block_names_a_known_claim_and_every_claim_is_used():
    used = set()
    for page in PAGES:
        for m in claims.MARKER.finditer(page.read_text()):
            assert m["name"] in claims.CLAIMS, (page, m["name"])
            used.add(m["name"])
    assert used == set(claims.CLAIMS)


def test_refresh_rewrites_a_stale_block_and_only_it():
    text = "a\n<!-- claim:report-timing -->\nold words\n<!-- /claim -->\nb\n"
    new = claims.refresh(text)
    assert new.startswith("a\n<!-- claim:report-timing -->\n") and new.endswith("\n<!-- /claim -->\nb\n")
    assert "old words" not in new and claims.render("report-timing") in new
    assert claims.refresh(new) == new
    with pytest.raises(KeyError, match="unknown claim"):
        claims.refresh("<!-- claim:no-such -->\n<!-- /claim -->")


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_computed_sentence_is_stale(page):
    assert claims.stale(page) == [], "run: python -m symsph.studies.claims"
