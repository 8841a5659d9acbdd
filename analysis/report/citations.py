"""problem.md citations as links: the report carries the problem definition as ``problem.html`` beside it.

The page is the Markdown text itself, escaped, with its stable section anchors (``<a id="section-2-4">``)
kept, so "problem.md section 2.4" anywhere in the report links to ``problem.html#section-2-4``. Where the
definition is not found (an installed package without the repository's docs/), citations stay plain text.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

from compliant_grasp.analysis.store import write_text_atomic
from compliant_grasp import models

PROBLEM_MD = Path(models.__file__).resolve().parents[1] / "docs" / "problem.md"
PAGE = "problem.html"
ANCHOR = re.compile(r"&lt;a id=&quot;(section-[\d-]+)&quot;&gt;&lt;/a&gt;")
CITATION = re.compile(r"problem\.md (sections?) (\d+)(?:\.(\d+))?(?:,? item (\d+))?")
TAG = re.compile(r"(<[^>]*>)")


def write_problem_page(folder: Path, source: Path = PROBLEM_MD) -> bool:
    """Write problem.html into folder from docs/problem.md; False (nothing written) where it is not found."""
    if not source.is_file():
        return False
    body = ANCHOR.sub(r'<a id="\1"></a>', html.escape(source.read_text(encoding="utf-8")))
    write_text_atomic(Path(folder) / PAGE, "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>"
                      "The problem definition (docs/problem.md)</title><style>body{max-width:60em;margin:2em auto;"
                      "padding:0 1em}pre{white-space:pre-wrap;font:0.95em/1.45 ui-monospace,monospace}</style></head>"
                      f"<body><pre>{body}</pre></body></html>")
    return True


def _link(m: re.Match) -> str:
    section, sub, item = m.group(2), m.group(3), m.group(4)
    anchor = "-".join(p for p in ("section", section, sub or item) if p)
    return f'<a href="{PAGE}#{anchor}">{m.group(0)}</a>'


def link_citations(page: str) -> str:
    """Every "problem.md section N[.M][, item K]" in the page's text (not inside a tag or a link) as a link."""
    parts, inside_link = TAG.split(page), False
    for i, part in enumerate(parts):
        if part.startswith("<"):
            inside_link = part.startswith("<a ") or (inside_link and not part.startswith("</a"))
        elif not inside_link:
            parts[i] = CITATION.sub(_link, part)
    return "".join(parts)
