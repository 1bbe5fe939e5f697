"""How the notebooks are kept: without outputs, spoiler-free by construction, every claim asserted with a message.

The notebooks are committed stripped (``nbstripout``); nbval executes them, so a change to the package
touches no notebook. What a student meets is fixed by the cells themselves: every prediction prompt asks
for the prediction in a cell of its own and its run goes through ``ml.exercises.reveal``; every exercise's
solution is offered inside a collapsed ``<details>`` block, never in a code cell Run All would execute; the
checks of a section sit in one collapsed cell whose first line says what it is. What the cells *show*
when run is checked under nbval by the root conftest (``shown_output_problems``).
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PATHS = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
CORE_PATH_WORDS = 8500  # notebooks 00-06, markdown
PREDICT = re.compile(r"(^|\n)\s*(>\s*)?\*\*Predict", re.IGNORECASE)


def read(path):
    return nbformat.read(path, as_version=4)


def code_without_magics(source: str) -> str:
    return "\n".join(line for line in source.splitlines() if not line.lstrip().startswith(("%", "!")))


def hidden(cell) -> bool:
    return bool(cell.metadata.get("jupyter", {}).get("source_hidden"))


def test_the_notebooks_are_committed_stripped():
    reply = subprocess.run([sys.executable, "-m", "nbstripout", "--verify", *map(str, PATHS)],
                           capture_output=True, text=True, timeout=120)
    assert reply.returncode == 0, ("a notebook is committed with outputs or execution counts; strip it with "
                                   f"`nbstripout notebooks/*.ipynb`:\n{reply.stdout}{reply.stderr}")
    for path in PATHS:
        nb = read(path)
        nbformat.validate(nb)
        assert "widgets" not in nb.metadata, f"{path.name} stores widget state"


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_a_notebook_reads_as_a_lesson(path):
    nb = read(path)
    first_code = next(c for c in nb.cells if c.cell_type == "code")
    assert re.search(r"^%matplotlib (inline|widget)", first_code.source, re.M), (
        f"{path.name}: the first code cell sets the plotting backend (%matplotlib inline)")
    markdown = [c.source for c in nb.cells if c.cell_type == "markdown"]
    assert any("you will be able to" in text.lower() for text in markdown[:3]), (
        f"{path.name}: the opening says what the reader will be able to do")
    tail = "\n".join(markdown[-4:])
    assert re.search(r"(?im)^#+ .*recap", tail), f"{path.name}: it ends with a recap"
    assert re.search(r"(?i)exit question", tail) and "<details>" in tail, (
        f"{path.name}: it ends with exit questions whose answers are collapsed in <details>")


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_every_assert_has_a_message_and_checks_are_folded(path):
    nb = read(path)
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        tree = ast.parse(code_without_magics(cell.source))
        bare = [node.lineno for node in ast.walk(tree) if isinstance(node, ast.Assert) and node.msg is None]
        assert not bare, f"{path.name}, cell {index}: an assert without a message (line {bare[0]})"
        if hidden(cell):
            assert "check" in cell.metadata.get("tags", []), f"{path.name}, cell {index}: a collapsed cell is a check"
            assert cell.source.lstrip().startswith("#"), (
                f"{path.name}, cell {index}: a collapsed check cell begins with a comment saying what it checks "
                "(its first line is all a reader sees)")
        if "check" in cell.metadata.get("tags", []):
            assert hidden(cell), f"{path.name}, cell {index}: a check cell is collapsed"


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_every_prediction_is_asked_before_its_run_is_shown(path):
    cells = read(path).cells
    for index, cell in enumerate(cells):
        if cell.cell_type != "markdown" or not PREDICT.search(cell.source):
            continue
        following = [c for c in cells[index + 1:] if c.cell_type == "code"]
        assert following and "prediction" in following[0].metadata.get("tags", []), (
            f"{path.name}, cell {index}: a prediction prompt is followed by a cell of the reader's own "
            "(tag 'prediction')")
        assert re.match(r"\s*prediction\s*=\s*\.\.\.", following[0].source), (
            f"{path.name}, cell {index}: the prediction cell starts as `prediction = ...`")
        assert len(following) > 1 and "reveal(prediction" in following[1].source, (
            f"{path.name}, cell {index}: the run after a prediction shows its result through "
            "ml.exercises.reveal(prediction, ...)")
    for index, cell in enumerate(cells):
        if cell.cell_type == "code" and "reveal(prediction" in cell.source:
            assert not re.search(r"^\s*(print\(|display\(|plt\.show\(\))", cell.source, re.M), (
                f"{path.name}, cell {index}: a prediction's run shows nothing but through reveal()")


def test_the_core_path_is_short_enough_to_read():
    words = {p.stem: sum(len(c.source.split()) for c in read(p).cells if c.cell_type == "markdown")
             for p in PATHS if re.match(r"0[0-6]_", p.name)}
    assert sum(words.values()) <= CORE_PATH_WORDS, (
        f"notebooks 00-06 hold {sum(words.values())} words of markdown (at most {CORE_PATH_WORDS}): {words}")
