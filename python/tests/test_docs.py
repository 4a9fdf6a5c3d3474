"""Every ```python block of README.md and docs/*.md runs: in a directory holding the grid
family as `family.json` and `family.npz` (the files the blocks read). Blocks marked
`<!-- not run: … -->` are left out, and so are blocks that are a file of python/examples
verbatim (a test of their own runs those, e.g. test_readme.py the quickstart);
apps/tests/it/cli.rs checks that every block of the pages is covered one way or the other."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
EXAMPLES = {p.read_text() for p in (ROOT / "python/examples").glob("*.py")}
FENCE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def python_blocks():
    for page in PAGES:
        text = page.read_text()
        for m in FENCE.finditer(text):
            before = text[: m.start()].rstrip().splitlines()
            marked = bool(before) and before[-1].startswith("<!-- not run:")
            if not marked and m.group(1) not in EXAMPLES:
                line = text[: m.start()].count("\n") + 1
                yield pytest.param(m.group(1), id=f"{page.relative_to(ROOT)}:{line}")


BLOCKS = list(python_blocks())


def test_the_pages_have_python_blocks_to_run():
    assert BLOCKS, "no python block found in README.md or docs/*.md"


@pytest.mark.parametrize("code", BLOCKS)
def test_python_block_runs(code, grid, tmp_path, monkeypatch):
    grid.save(tmp_path / "family.json")
    grid.save(tmp_path / "family.npz")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "<docs block>", "exec"), {"__name__": "__docs__"})
