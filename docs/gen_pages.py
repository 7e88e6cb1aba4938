"""Write the guide's pages (docs/*.md): each includes one section of the README.

Run ``python docs/gen_pages.py`` after adding, renaming or moving a ``## `` section of
the README, then list a new page in mkdocs.yml's nav (tests/test_docs.py checks both).
``index.md`` is the README's opening paragraph and its "Architecture" section.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
README = DOCS.parent / "README.md"
FIRST = "Architecture"  # the first page, index.md
NOT_PAGES = ("License",)


def _slug(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") + ".md"


def _include(start: str, end: str | None) -> str:
    until = f' end="{end}"' if end else ""
    return f'{{% include-markdown "../README.md" start="{start}"{until} %}}\n'


def pages(readme: str | None = None) -> dict[str, str]:
    """The pages by file name (``index.md`` first, then the README's order)."""
    text = README.read_text(encoding="utf-8") if readme is None else readme
    heads = re.findall(r"^## (.+)$", text, flags=re.M)
    after = {h: (f"## {heads[i + 1]}" if i + 1 < len(heads) else None) for i, h in enumerate(heads)}
    note = "<!-- {}: edit the README, then python docs/gen_pages.py -->\n\n"
    out = {
        "index.md": "# hinav\n\n"
        + note.format("the README's opening paragraph and its Architecture section")
        + _include("# hinav", f"## {heads[0]}")
        + f"\n## {FIRST}\n\n"
        + _include(f"## {FIRST}", after[FIRST])
    }
    for h in heads:
        if h != FIRST and h not in NOT_PAGES:
            body = note.format(f"the README's section '{h}'") + _include(f"## {h}", after[h])
            out[_slug(h)] = f"# {h}\n\n{body}"
    return out


if __name__ == "__main__":
    for name, body in pages().items():
        (DOCS / name).write_text(body, encoding="utf-8")
        print(f"wrote docs/{name}")
    sys.exit(0)
