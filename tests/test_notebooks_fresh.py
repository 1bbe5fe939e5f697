"""The committed notebooks are executed, error-free and fresh (see mrac_lesson.notebook_runner)."""

import nbformat
import pytest

from mrac_lesson.notebook_runner import NOTEBOOK_DIR, freshness_problems, notebook_paths

PATHS = notebook_paths()


def test_the_suite_is_complete():
    names = [p.name for p in PATHS]
    assert len(names) >= 9 and names[0].startswith("00_")
    assert any("explorer" in name for name in names)
    asserts = sum(line.strip().startswith("assert")
                  for p in PATHS for cell in nbformat.read(p, as_version=4).cells if cell.cell_type == "code"
                  for line in cell.source.splitlines())
    assert asserts >= 40


@pytest.mark.parametrize("path", PATHS, ids=[p.name for p in PATHS])
def test_notebook_is_fresh(path):
    problems = freshness_problems(path)
    assert not problems, (f"{path.relative_to(NOTEBOOK_DIR.parent)} is stale: {'; '.join(problems)}. "
                          "Re-execute with: python -m mrac_lesson.notebook_runner")


@pytest.mark.parametrize("path", PATHS, ids=[p.name for p in PATHS])
def test_notebook_conventions(path):
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert "%matplotlib inline" in code[0].source.splitlines()[0]
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    for i, cell in enumerate(nb.cells[1:], start=1):
        # a code cell follows its markdown, unless it checks or plots the result of the cell before it
        if cell.cell_type == "code" and nb.cells[i - 1].cell_type == "code":
            assert "assert" in cell.source or "plt.subplots" in cell.source, f"cell {i} has no markdown before it"
    for cell in code:
        assert "def " not in cell.source, "simulation logic belongs in mrac_lesson, not in a notebook"
        if "Explorer()" in cell.source and cell.source.rstrip().endswith("explorer"):
            assert "NBVAL_IGNORE_OUTPUT" in cell.source
