"""docs/index.md and the site's navigation (mkdocs.yml) list every page."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def pages() -> set[str]:
    return {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}


def test_index_links_every_page():
    index = (DOCS / "index.md").read_text()
    linked = set(re.findall(r"\]\(([^)#]+\.md)\)", index))
    top = {p for p in pages() if "/" not in p} - {"index.md"}
    assert top <= linked, sorted(top - linked)
    assert "api/index.md" in linked


def test_api_index_links_every_api_page():
    api_index = (DOCS / "api" / "index.md").read_text()
    linked = {f"api/{name}" for name in re.findall(r"\]\(([^)#/]+\.md)\)", api_index)}
    api = {p for p in pages() if p.startswith("api/")} - {"api/index.md"}
    assert api <= linked, sorted(api - linked)


def test_site_navigation_lists_every_page():
    nav = (ROOT / "mkdocs.yml").read_text()
    listed = set(re.findall(r":\s*(\S+\.md)\s*$", nav, re.M))
    assert pages() == listed, (sorted(pages() - listed), sorted(listed - pages()))
