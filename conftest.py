"""pytest hook for the notebooks run by nbval (``python -m pytest --nbval-lax tests notebooks``).

A notebook that the reader changed in this working copy (edited, re-run, autosaved by JupyterLab) is
not the committed one: its cells are skipped with one line saying so and how to restore it, instead
of failing on the reader's edits (see ``reader_change_note`` in ``tools/run_notebooks.py``). Under
``CI`` nothing is skipped.

This file is at the root, not in ``notebooks/``: a conftest.py there would take over the module name
``conftest`` that the tests import their lesson numbers from (``from conftest import ...``).
"""

import os
import sys
from pathlib import Path

import pytest

TOOLS = Path(__file__).resolve().parent / "tools"
if str(TOOLS) not in sys.path:
    sys.path.insert(0, str(TOOLS))
from run_notebooks import reader_change_note  # noqa: E402

IN_CI = os.environ.get("CI", "").lower() not in ("", "0", "false", "no")


def pytest_collection_modifyitems(config, items):
    if IN_CI:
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
