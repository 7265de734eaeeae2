"""The documentation lives in the checkout: every repository path and `docs/<file>.md#<section>`
a comment, docstring or document names exists, every relative link in a document resolves
inside the checkout, and nothing cites a source a clone does not have."""

from __future__ import annotations

import functools
import io
import re
import tokenize
from pathlib import Path

from tests.paths import REPO

TEXT_SUFFIXES = {".py", ".glsl", ".vert", ".frag", ".md", ".toml"}
SCANNED = ("app", "shaders", "tests", "benchmarks", "docs", "assets", "README.md", ".ci")
TOP_LEVEL = ("app", "shaders", "tests", "benchmarks", "docs", "assets")
# A repository path: a top-level folder of the checkout and what follows it, not preceded by
# another path character (so "examples/tests/x.py" in a citation of another project is not one).
PATH = re.compile(r"(?<![\w./-])((?:" + "|".join(TOP_LEVEL) + r")/[\w./-]*)")
ANCHORED = re.compile(r"(?<![\w./-])docs/([\w.-]+\.md)#([\w-]+)")
MD_LINK = re.compile(r"\]\(([^)\s]+)\)")
# Spelled in pieces so that this file does not cite what it forbids.
FORBIDDEN = re.compile("|".join([r"gl-" + "conformance", r"\bDE" + r"SIGN\b",
                                 r"\b[Ii]ssues? #?\d", r"shared/" + "notes"]))


def text_files() -> list[Path]:
    files = []
    for name in SCANNED:
        path = REPO / name
        if path.is_file():
            files.append(path)
        elif path.is_dir():
            files += [p for p in sorted(path.rglob("*")) if p.is_file()
                      and (p.suffix in TEXT_SUFFIXES or p.parent.name == ".ci")
                      and "__pycache__" not in p.parts]
    return files


def slug(heading: str) -> str:
    """GitHub's anchor for a Markdown heading: lower case, punctuation dropped, spaces to -."""
    text = re.sub(r"[^\w\s-]", "", heading.strip().lower())
    return re.sub(r"\s", "-", text)


@functools.cache
def anchors(markdown: Path) -> set[str]:
    return {slug(line.lstrip("#")) for line in markdown.read_text(encoding="utf-8").splitlines()
            if re.match(r"#{1,6} ", line)}


FILES = text_files()


@functools.cache
def prose(path: Path) -> str:
    """What a reader reads as text: a document whole; comments and docstrings of Python (not
    its string values, which may name paths inside a wheel); comments of GLSL. Lines keep
    their numbers (everything else is blanked)."""
    text = path.read_text(encoding="utf-8")
    if path.suffix in (".glsl", ".vert", ".frag"):
        return "\n".join(line.partition("//")[2] for line in text.splitlines())
    if path.suffix != ".py":
        return text
    lines = [""] * (text.count("\n") + 1)
    statement_start = True
    for token in tokenize.generate_tokens(io.StringIO(text).readline):
        if token.type == tokenize.COMMENT or (token.type == tokenize.STRING and statement_start):
            for offset, part in enumerate(token.string.splitlines()):
                lines[token.start[0] - 1 + offset] += " " + part
        statement_start = token.type in (tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
                                         tokenize.NL, tokenize.COMMENT, tokenize.ENCODING)
    return "\n".join(lines)


def relative(path: Path) -> str:
    return str(path.relative_to(REPO))


def test_the_scan_sees_the_code_the_docs_and_the_tests():
    names = {relative(p) for p in FILES}
    assert {"app/shading.py", "shaders/lighting.glsl", "docs/llvmpipe.md", "README.md",
            "tests/test_docs.py"} <= names


def test_slugs_follow_github():
    assert slug("Coverage and the tie rule") == "coverage-and-the-tie-rule"
    assert slug("`shadelab compare --json`") == "shadelab-compare---json"


def test_nothing_cites_a_source_outside_the_checkout():
    found = []
    for path in FILES:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            match = FORBIDDEN.search(line)
            if match:
                found.append(f"{relative(path)}:{number} cites {match.group(0)!r}")
    assert not found, "\n".join(found)


def test_every_repository_path_named_exists():
    missing = []
    for path in FILES:
        text = prose(path)
        for match in PATH.finditer(text):
            name = match.group(1).split("#")[0].rstrip(".-/")
            if text[match.end():match.end() + 1] == "<":  # a pattern: tests/test_<name>.py
                continue
            if not (REPO / name).exists() and not (REPO / f"{name}.py").exists():  # or a module
                line = text.count("\n", 0, match.start()) + 1
                missing.append(f"{relative(path)}:{line} names {name}")
    assert not missing, "\n".join(missing)


def test_every_cited_docs_section_exists():
    missing = []
    for path in FILES:
        for match in ANCHORED.finditer(prose(path)):
            document, anchor = REPO / "docs" / match.group(1), match.group(2)
            if not document.is_file() or anchor not in anchors(document):
                missing.append(f"{relative(path)} cites docs/{match.group(1)}#{anchor}")
    assert not missing, "\n".join(missing)


def test_relative_links_in_documents_resolve_inside_the_checkout():
    problems = []
    for path in (p for p in FILES if p.suffix == ".md"):
        for match in MD_LINK.finditer(path.read_text(encoding="utf-8")):
            target = match.group(1)
            if re.match(r"[a-z]+:", target):  # a web address: not a file of the checkout
                continue
            name, _, anchor = target.partition("#")
            resolved = (path.parent / name).resolve() if name else path
            where = f"{relative(path)}: {target}"
            if not resolved.is_relative_to(REPO.resolve()):
                problems.append(f"{where}: outside the checkout")
            elif not resolved.exists():
                problems.append(f"{where}: no such file")
            elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
                problems.append(f"{where}: no such section")
    assert not problems, "\n".join(problems)
