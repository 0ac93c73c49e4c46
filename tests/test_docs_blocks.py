"""Every ```python block of README.md and docs/*.md runs as written.

Each block runs on its own (a fresh namespace: it must define what it uses), in a scratch folder
that holds a copy of ``examples/`` (blocks may read ``examples/problem.json`` and write files, as
they would from the top of a checkout). A block that raises fails its test.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)


def python_blocks(text: str) -> list[tuple[int, str]]:
    """``(line, code)`` of every ```python block of a Markdown text (line: 1-based, of the fence)."""
    return [(text.count("\n", 0, m.start()) + 1, m.group(1)) for m in FENCE.finditer(text)]


def all_blocks() -> list[tuple[str, str]]:
    blocks = []
    for page in PAGES:
        for line, code in python_blocks(page.read_text()):
            blocks.append((f"{page.relative_to(ROOT)}:{line}", code))
    return blocks


BLOCKS = all_blocks()


def run_block(where: str, code: str, folder: Path) -> dict[str, object]:
    shutil.copytree(ROOT / "examples", folder / "examples")
    previous = os.getcwd()
    os.chdir(folder)
    try:
        namespace: dict[str, object] = {"__name__": "__docs_block__"}
        exec(compile(code, where, "exec"), namespace)  # noqa: S102 - our own documentation
    finally:
        os.chdir(previous)
    return namespace


def test_the_readme_has_blocks():
    readme = [where for where, _ in BLOCKS if where.startswith("README.md")]
    assert len(readme) >= 2, readme


@pytest.mark.parametrize(("where", "code"), BLOCKS, ids=[where for where, _ in BLOCKS])
def test_block_runs(where, code, tmp_path, capsys):
    run_block(where, code, tmp_path)


def test_the_extractor_finds_and_fails_a_broken_block(tmp_path):
    """The harness itself: blocks are found with their lines, and a raising block fails."""
    text = "intro\n\n```python\nx = 1\n```\n\n```sh\nnot python\n```\n\n```python\nraise KeyError(x)\n```\n"
    blocks = python_blocks(text)
    assert blocks == [(3, "x = 1\n"), (11, "raise KeyError(x)\n")]
    assert run_block("page.md:3", blocks[0][1], tmp_path / "a")["x"] == 1
    with pytest.raises(NameError):  # each block on its own: x is not defined in the second
        run_block("page.md:11", blocks[1][1], tmp_path / "b")
