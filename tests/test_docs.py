"""README.md and docs/*.md point only at things a clone has, or say which command makes them.

Four kinds of reference are checked: Markdown links (the target file, and its
anchor when one is given), repository paths written as inline code in the
prose, "problem.md section N" citations anywhere in the code, tests and
docs (the section must exist in docs/problem.md), and every `compliant-grasp`
command shown (its subcommand and flags must parse, without running it).
"""

from __future__ import annotations

import argparse
import contextlib
import glob
import io
import re
import shlex
import subprocess
from pathlib import Path

import pytest

from compliant_grasp.analysis.cli.parser import build_parser

REPO = Path(__file__).resolve().parents[1]
DOCS = ("README.md", *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md")))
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


# A shown command ends at a shell separator or comment; "..." or a <placeholder> marks one shown in part.
COMMAND = re.compile(r"compliant-grasp((?:\s+[^\s;&|#`]+)*)")
ELIDED = re.compile(r"^(\.\.\.|<[^>]*>)$")


def shown_commands(text: str) -> list[str]:
    """Every `compliant-grasp ...` command in a page: in fenced blocks (continuation lines joined) and in
    inline code (which may wrap across lines)."""
    fenced = re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)
    prose = re.sub(r"^```.*?^```", "", text, flags=re.MULTILINE | re.DOTALL)
    chunks = [b.replace("\\\n", " ") for b in fenced] + [" ".join(s.split()) for s in re.findall(r"`([^`]+)`", prose)]
    found = []
    for chunk in chunks:
        for line in chunk.splitlines():
            found += [" ".join(("compliant-grasp" + m.group(1)).split()) for m in COMMAND.finditer(line.split("#", 1)[0])]
    return found


def command_problem(command: str) -> str | None:
    """Why a shown command would not parse (None when it parses): an unknown subcommand or flag, a bad value.
    A command shown in part ("...", a <placeholder>) is checked flag by flag; a whole one is parsed whole."""
    words = [w.strip("[]") for w in shlex.split(command)[1:]]
    if not words or words[0].endswith(":"):
        return None  # the program's name, or a message it prints ("compliant-grasp render: error: ...")
    if len(words) == 1 and not words[0].startswith("-"):  # a subcommand named in prose: it must exist
        words.append("...")
    words = ["1" if w.startswith("$") else w for w in words]  # a shell variable stands for a number
    parser = build_parser()
    if any(ELIDED.match(w) for w in words):
        if words and ELIDED.match(words[0]):
            return None
        subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
        if words[0] not in subs:
            return f"no subcommand {words[0]!r}"
        known = {o for a in subs[words[0]]._actions for o in a.option_strings}
        unknown = [w.split("=")[0] for w in words[1:] if w.startswith("-") and w.split("=")[0] not in known]
        return f"unknown flags {unknown}" if unknown else None
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            parser.parse_args(words)
    except SystemExit as e:
        return None if e.code == 0 else err.getvalue().strip() or f"exit {e.code}"
    return None


@pytest.mark.parametrize("doc", DOCS)
def test_every_shown_command_parses(doc):
    """Every compliant-grasp command a page shows names a real subcommand and real flags with valid values."""
    commands = shown_commands(_text(doc))
    bad = [f"{c}: {why}" for c in commands if (why := command_problem(c))]
    assert not bad, f"{doc}: stale commands:\n" + "\n".join(bad)


def test_the_command_check_catches_stale_commands():
    """A removed flag, a refused value and an unknown subcommand fail; commands shown in part still count."""
    page = ("```bash\ncompliant-grasp sensitivity --subset issue\ncompliant-grasp sweep --phi-step 15 \\\n"
            "  --no-such-flag 1   # a comment\n```\nRun `compliant-grasp frobnicate` or `compliant-grasp render ... --nope`.")
    commands = shown_commands(page)
    assert commands == ["compliant-grasp sensitivity --subset issue", "compliant-grasp sweep --phi-step 15 --no-such-flag 1",
                        "compliant-grasp frobnicate", "compliant-grasp render ... --nope"], commands
    assert all(command_problem(c) for c in commands), [command_problem(c) for c in commands]
    assert command_problem("compliant-grasp sensitivity --subset wide") is None
    assert command_problem("compliant-grasp --version") is None
    assert command_problem("compliant-grasp <command> --help") is None
    assert len(shown_commands(_text("README.md"))) >= 10
