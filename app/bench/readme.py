"""`shadelab bench --readme README.md`: the README's answer section and headline figure,
regenerated from a full run (the text between two marker comments is replaced; nothing else
in the file changes)."""

from __future__ import annotations

import os
from pathlib import Path

from app.errors import ShadelabError
from app.io import atomic_write

START = "<!-- bench-answer:start (written by shadelab bench --readme; edit the bench, not this) -->"
END = "<!-- bench-answer:end -->"
FIGURE = Path("docs") / "bench-headline.png"  # relative to the README


def check_readme(path) -> Path:
    """Refuse, before any work, a README the run could not update."""
    readme = Path(path)
    if not readme.is_file():
        raise ShadelabError("no such README file", readme)
    text = readme.read_text(encoding="utf-8")
    if text.count(START) != 1 or text.count(END) != 1 or text.index(START) > text.index(END):
        raise ShadelabError(f"needs exactly one answer section between {START!r} and {END!r}",
                            readme)
    figure_dir = readme.parent / FIGURE.parent
    for target in (readme.parent, figure_dir):
        if not target.is_dir() or not os.access(target, os.W_OK):
            raise ShadelabError("is not a writable folder", target)
    return readme


def replace_section(text: str, block: str) -> str:
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{START}\n{block.strip()}\n{END}{tail}"


def update_readme(readme: Path, results: dict, headline: Path) -> None:
    from app.bench.report import readme_block

    figure = readme.parent / FIGURE
    picture = headline.read_bytes()
    atomic_write(figure, lambda f: f.write(picture))
    text = replace_section(readme.read_text(encoding="utf-8"), readme_block(results))
    atomic_write(readme, lambda f: f.write(text.encode("utf-8")))
