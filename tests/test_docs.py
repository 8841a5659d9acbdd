"""README.md and docs/problem.md point only at things a clone has, or say which command makes them.

Three kinds of reference are checked: Markdown links (the target file, and its
anchor when one is given), repository paths written as inline code in the
prose, and "problem.md section N" citations anywhere in the code, tests and
docs (the section must exist in docs/problem.md).
"""

from __future__ import annotations

import glob
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/problem.md")
# Folders that commands write into and git ignores: a path under one exists only after a run.
OUTPUT_ROOTS = ("results", "report")
# Endings that make an inline-code word a file name rather than an identifier.
FILE_ENDINGS = ("py", "md", "xml", "json", "png", "gif", "mp4", "sqlite", "toml", "html", "csv", "txt")
# Text that cites a file no clone has.
NOT_IN_A_CLONE = ("SPEC.md", "SPEC section", "../shared", "shared/seed")
SOURCE_DIRS = ("models", "sim", "analysis", "videos", "tests", "docs")

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
CODE_SPAN = re.compile(r"`([^`\n]+)`")
PATHLIKE = re.compile(r"^[\w*][\w.*\-/]*$")
ANCHOR_ID = re.compile(r"<a id=\"([^\"]+)\"></a>")
CITATION = re.compile(r"problem\.md (sections?) (\d+(?:\.\d+)?)(?:,? item (\d+))?(?: (?:to|and) (\d+(?:\.\d+)?))?")
SECTION_HEADING = re.compile(r"^#{2,3} (\d+(?:\.\d+)?)[. ]", re.MULTILINE)
CLAIM_ITEM = re.compile(r"<a id=\"section-6-(\d+)\"></a>")


def _text(rel: str) -> str:
    return (REPO / rel).read_text(encoding="utf-8")


def _prose_blocks(text: str) -> list[str]:
    """The text outside fenced code, split into paragraphs and list items (a path's context)."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.MULTILINE | re.DOTALL)
    blocks = []
    for paragraph in re.split(r"\n\s*\n", text):
        blocks.extend(b for b in re.split(r"\n(?=\s*- |\s*\d+\. )", paragraph) if b.strip())
    return blocks


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(rel: str) -> set[str]:
    text = _text(rel)
    headings = re.findall(r"^#+ (.+)$", text, flags=re.MULTILINE)
    return set(ANCHOR_ID.findall(text)) | {_slug(h) for h in headings}


def _is_repo_path(word: str) -> bool:
    if not PATHLIKE.match(word) or "=" in word:
        return False
    first = word.split("/", 1)[0]
    if "/" in word and ((REPO / first).is_dir() or first in OUTPUT_ROOTS):
        return True
    return word.rsplit(".", 1)[-1] in FILE_ENDINGS and "." in word


def _exists(word: str) -> bool:
    return bool(glob.glob(str(REPO / word.rstrip("/"))))


def _sections() -> set[str]:
    """The section numbers docs/problem.md defines: '2', '2.4', ... and the claims '6.1' to '6.9'."""
    text = _text("docs/problem.md")
    return set(SECTION_HEADING.findall(text)) | {f"6.{n}" for n in CLAIM_ITEM.findall(text)}


@pytest.mark.parametrize("doc", DOCS)
def test_links_resolve(doc):
    """Every relative link names a file of the repository, and its anchor (if any) exists in that file."""
    base = (REPO / doc).parent
    links = [t for t in LINK.findall(_text(doc)) if not re.match(r"^[a-z]+:", t)]
    assert links or doc != "README.md", "the README links to docs/problem.md, so it must have links"
    bad = []
    for target in links:
        path, _, anchor = target.partition("#")
        file = (base / path).resolve() if path else REPO / doc
        if not file.exists():
            bad.append(f"{target}: no file {file.relative_to(REPO) if file.is_relative_to(REPO) else file}")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(str(file.relative_to(REPO))):
            bad.append(f"{target}: no anchor #{anchor}")
    assert not bad, f"{doc}: stale links: {bad}"


@pytest.mark.parametrize("doc", DOCS)
def test_paths_exist_or_name_their_command(doc):
    """An inline-code repository path exists, or (a run's output) its paragraph names the command writing it."""
    bad = []
    for block in _prose_blocks(_text(doc)):
        for word in CODE_SPAN.findall(block):
            if not _is_repo_path(word) or _exists(word):
                continue
            if word.split("/", 1)[0] not in OUTPUT_ROOTS and "compliant-grasp " not in block:
                bad.append(f"{word}: not in the repository")
            elif "compliant-grasp " not in block:
                bad.append(f"{word}: a run's output, but its paragraph names no compliant-grasp command")
    assert not bad, f"{doc}: {bad}"


def test_outputs_are_not_committed():
    """The output folders the docs call 'produced by a command' are ignored by git at the top level only, so a
    clone lacks them and code folders of the same name (analysis/report/) are still tracked."""
    ignored = _text(".gitignore").split()
    assert all(f"/{root}/" in ignored for root in OUTPUT_ROOTS), ignored
    tracked = subprocess.run(["git", "ls-files", "analysis/report"], cwd=REPO, capture_output=True, text=True).stdout
    assert "analysis/report/__init__.py" in tracked.split()


def test_problem_sections_are_numbered_like_the_citations():
    """docs/problem.md has sections 1 to 7, the scenario's items 2.1 to 2.5 and the claims 6.1 to 6.9."""
    sections = _sections()
    expected = {str(n) for n in range(1, 8)} | {f"2.{n}" for n in range(1, 6)} | {f"6.{n}" for n in range(1, 10)}
    assert expected <= sections, sorted(expected - sections)
    anchors = _anchors("docs/problem.md")
    missing = [s for s in sections if "section-" + s.replace(".", "-") not in anchors]
    assert not missing, f"sections without a stable anchor: {missing}"


def _cited_files():
    files = [REPO / d for d in DOCS]
    for folder in SOURCE_DIRS:
        files += sorted(p for p in (REPO / folder).rglob("*") if p.suffix in (".py", ".md", ".xml"))
    return files


def test_every_problem_citation_names_a_section():
    """'problem.md section N', 'section N.M', 'section N item M' and 'sections N to M' all exist."""
    sections = _sections()
    bad, count = [], 0
    for file in _cited_files():
        text = file.read_text(encoding="utf-8")
        for m in CITATION.finditer(re.sub(r"\s+", " ", text)):
            count += 1
            first, item, last = m.group(2), m.group(3), m.group(4)
            cited = [first if item is None else f"{first}.{item}"] + ([last] if last else [])
            bad += [f"{file.relative_to(REPO)}: {m.group(0)!r}" for c in cited if c not in sections]
    assert count > 0, "no citation found: the pattern no longer matches how the code cites the problem"
    assert not bad, bad


def test_nothing_cites_files_a_clone_lacks():
    """No code, test or doc cites SPEC.md or the seed folder outside the repository."""
    hits = [f"{f.relative_to(REPO)}: {needle}" for f in _cited_files()
            for needle in NOT_IN_A_CLONE if needle in f.read_text(encoding="utf-8") and f.name != "test_docs.py"]
    assert not hits, hits


def test_the_checks_catch_stale_references():
    """The helpers reject what they must: a missing path, a missing anchor, an unknown section."""
    assert _is_repo_path("analysis/no_such_module.py") and not _exists("analysis/no_such_module.py")
    assert _is_repo_path("results/certificate.json") and not _is_repo_path("k1/k2") and not _is_repo_path("beta_min=B")
    assert _exists("docs/problem.md") and _exists("results/") is (REPO / "results").exists()
    assert "section-2-4" in _anchors("docs/problem.md") and "section-2-9" not in _anchors("docs/problem.md")
    assert "2.4" in _sections() and "2.6" not in _sections() and "9" not in _sections()
    assert _slug("2. The scenario") == "2-the-scenario"
