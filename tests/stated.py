"""What the documentation states: the README and every page of ``docs/`` as one text, so a
test that checks a stated number or runs a stated example finds it wherever it lives."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def stated_text():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    return "\n".join(p.read_text() for p in pages)
