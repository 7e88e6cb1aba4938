"""The reference stays whole: a guide page includes each README section (docs/gen_pages.py
wrote them), mkdocs.yml lists every page, and each subpackage has its API page."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import yaml

import hinav

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _gen_pages() -> dict[str, str]:
    spec = importlib.util.spec_from_file_location("gen_pages", DOCS / "gen_pages.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    pages: dict[str, str] = module.pages()
    return pages


def _nav_files(nav: list[object]) -> list[str]:
    out: list[str] = []
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        out += _nav_files(value) if isinstance(value, list) else [str(value)]
    return out


def _nav() -> list[str]:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    return _nav_files(config["nav"])


def test_the_guide_pages_are_the_readme_sections() -> None:
    stale = [n for n, body in _gen_pages().items() if (DOCS / n).read_text() != body]
    assert not stale, f"re-run python docs/gen_pages.py ({stale})"


def test_mkdocs_lists_every_page_architecture_first() -> None:
    nav = _nav()
    assert nav[0] == "index.md"
    pages = [*_gen_pages(), "measurements.md"]
    api = sorted(str(p.relative_to(DOCS)) for p in (DOCS / "api").glob("*.md"))
    assert sorted(nav) == sorted([*pages, *api])
    assert all((DOCS / n).is_file() for n in nav)


def test_every_subpackage_has_an_api_page() -> None:
    root = Path(hinav.__file__).parent
    subpackages = {p.parent.name for p in root.glob("*/__init__.py")} - {"data"}
    subpackages |= {p.stem for p in root.glob("*.py")} - {"__init__", "_types", "errors"}
    subpackages -= {"config", "registry"}  # with errors: on the base page
    documented = {
        m.split(".")[1]
        for page in (DOCS / "api").glob("*.md")
        for m in re.findall(r"^::: (hinav\.\w+)", page.read_text(), flags=re.M)
    }
    assert subpackages <= documented
