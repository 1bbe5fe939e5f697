"""pytest hooks for the notebooks run by nbval (``python -m pytest --nbval-lax tests notebooks``).

The notebooks are committed without outputs; nbval executes every cell, and these hooks add two things.

* **A reader's edits are not the suite's failures.** A notebook whose cells (their kinds and sources) differ
  from the committed ones, because the reader edited it, is skipped with one line saying so and how to
  restore it. Outputs a reader saved by running it do not count: nbval executes the cells anyway. Under
  CI (:func:`mrac_lesson.flags.in_ci`) nothing is skipped.
* **What a cell shows is checked as a student would see it** (:func:`shown_output_problems`): no text on
  stderr (a warning, a progress bar), no file-system path, an exercise cell shows only its "not attempted
  yet" verdict, and a prediction prompt's run shows nothing of the run before the prediction is written.

This file is at the root, not in ``notebooks/``: a conftest.py there would take over the module name
``conftest`` that the tests import their lesson numbers from (``from conftest import ...``).
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

from mrac_lesson.flags import in_ci

ROOT = Path(__file__).resolve().parent
#: Text in an output that is a file-system path of this machine.
_PATHS = re.compile(r"site-packages|/\.venv/|" + re.escape(str(ROOT)))


def _cells(text: str) -> list[tuple[str, str]]:
    """A notebook's cells as (kind, source) pairs: what a reader can change, not the outputs."""
    cells = json.loads(text)["cells"]
    return [(c["cell_type"], "".join(c["source"]) if isinstance(c["source"], list) else c["source"]) for c in cells]


def reader_change_note(path: Path) -> str | None:
    """One line saying that the reader changed the cells of the notebook at ``path``, or None.

    The committed notebook is git's ``HEAD``; outside a git checkout, or for a notebook git does not
    know, nothing is said (the notebook is checked as it is).
    """
    path = Path(path).resolve()
    try:
        rel = path.relative_to(ROOT).as_posix()
        committed = subprocess.run(["git", "show", f"HEAD:{rel}"], cwd=ROOT, capture_output=True, text=True,
                                   timeout=30)
    except (ValueError, OSError, subprocess.SubprocessError):
        return None
    if committed.returncode != 0:
        return None
    try:
        changed = _cells(path.read_text(encoding="utf-8")) != _cells(committed.stdout)
    except (OSError, ValueError, KeyError, TypeError):
        changed = True
    if not changed:
        return None
    return (f"{rel} was edited in this working copy, so it is not checked; "
            f"`git checkout -- {rel}` restores the committed one")


def pytest_collection_modifyitems(config, items):
    if in_ci():
        return
    notes = {}
    for item in items:
        path = Path(str(item.fspath))
        if path.suffix != ".ipynb":
            continue
        if path not in notes:
            notes[path] = reader_change_note(path)
        if notes[path]:
            item.add_marker(pytest.mark.skip(reason=notes[path]))


#: The package's own progress lines (a kernel compiled on first use), which may precede any cell's output.
_NOTICE = re.compile(r"^mrac_lesson: .*$\n?", re.M)


def _texts(output) -> list[str]:
    if output.get("output_type") == "stream":
        return [_NOTICE.sub("", output.get("text", ""))]
    data = output.get("data", {})
    return [data[kind] for kind in ("text/plain", "text/html", "text/markdown") if kind in data]


def shown_output_problems(cell, outputs) -> list[str]:
    """What a student would trip over in the outputs of ``cell`` after running it as committed.

    Parameters
    ----------
    cell : nbformat.NotebookNode
        The committed cell (its source and tags).
    outputs : list of dict
        The outputs nbval received when it ran the cell.

    Returns
    -------
    list of str
        One line per problem; empty when the cell shows nothing it should not.
    """
    problems = []
    tags = cell.get("metadata", {}).get("tags", [])
    texts = [text for out in outputs for text in _texts(out)]
    if any(out.get("output_type") == "stream" and out.get("name") == "stderr" for out in outputs):
        stderr = "".join(out.get("text", "") for out in outputs if out.get("name") == "stderr")
        problems.append(f"it writes to stderr (a warning or a progress bar reads as an error): {stderr[:200]!r}")
    if any(_PATHS.search(text) for text in texts):
        problems.append("its output shows a file-system path of this machine")
    if "exercise" in tags and any("Not attempted yet" not in text for text in texts if text.strip()):
        problems.append("an exercise cell, run as committed, should show only its 'not attempted yet' verdict")
    if "reveal(prediction" in cell.get("source", ""):
        if any("image/png" in out.get("data", {}) for out in outputs) or \
                any("Prediction first" not in text for text in texts if text.strip()):
            problems.append("a prediction prompt's run shows its result before the prediction is written")
    return problems


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    yield
    cell, outputs = getattr(item, "cell", None), getattr(item, "test_outputs", None)  # an nbval cell
    if cell is None or outputs is None or item.path.suffix != ".ipynb":
        return
    problems = shown_output_problems(cell, outputs)
    if problems:
        raise AssertionError(f"{item.path.name}, cell {getattr(item, 'cell_num', '?')}: " + "; ".join(problems))
