"""The committed notebooks are executed, error-free, fresh and follow the suite's conventions.

Freshness and the runner are in ``tools/run_notebooks.py``. A notebook that the reader changed in this
working copy (edited, re-run, autosaved by JupyterLab) is not the committed one: its tests skip with one
line saying so and how to restore it (``notebooks/conftest.py`` does the same for its nbval cells).
Under ``CI`` nothing is skipped. The runner's own tests are at the end; two of them start a kernel.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "tools") not in sys.path:
    sys.path.insert(0, str(ROOT / "tools"))
import run_notebooks as runner  # noqa: E402

PATHS = runner.notebook_paths(runner.NOTEBOOK_DIR)
IN_CI = os.environ.get("CI", "").lower() not in ("", "0", "false", "no")


def skip_if_changed_by_reader(path):
    note = None if IN_CI else runner.reader_change_note(path)
    if note:
        pytest.skip(note)


def python_of(source):
    """A code cell's Python: IPython magics (``%...``) and shell escapes (``!...``) blanked out."""
    lines = source.splitlines()
    if lines and lines[0].lstrip().startswith("%%"):  # a cell magic: not Python at all
        return ""
    return "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in lines)


# --- the committed notebooks ---------------------------------------------------------------------------

def test_the_suite_is_complete():
    names = [p.name for p in PATHS]
    assert len(names) >= 9 and names[0].startswith("00_"), f"the suite in {runner.NOTEBOOK_DIR} is {names}"
    assert any("explorer" in name for name in names), "no explorer notebook"


def test_claims_are_asserted():
    for path in PATHS:
        skip_if_changed_by_reader(path)
    asserts = sum(isinstance(node, ast.Assert)
                  for p in PATHS for cell in nbformat.read(p, as_version=4).cells if cell.cell_type == "code"
                  for node in ast.walk(ast.parse(python_of(cell.source))))
    assert asserts >= 40, f"only {asserts} assert statements in the suite"


@pytest.mark.parametrize("path", PATHS, ids=[p.name for p in PATHS])
def test_notebook_is_fresh(path):
    skip_if_changed_by_reader(path)
    problems = runner.freshness_problems(path, ROOT / "mrac_lesson")
    if problems:
        shown = path.relative_to(ROOT).as_posix()
        pytest.fail(f"{shown} is stale: {'; '.join(problems)}. Re-execute it: {runner.COMMAND} {shown}",
                    pytrace=False)


@pytest.mark.parametrize("path", PATHS, ids=[p.name for p in PATHS])
def test_notebook_conventions(path):
    skip_if_changed_by_reader(path)
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert "%matplotlib inline" in code[0].source.splitlines()[0], "the first code cell starts with %matplotlib inline"
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# "), "no title cell"
    for i, cell in enumerate(nb.cells[1:], start=1):
        # a code cell follows its markdown, unless it checks or plots the result of the cell before it
        if cell.cell_type == "code" and nb.cells[i - 1].cell_type == "code":
            assert "assert" in cell.source or "plt.subplots" in cell.source, f"cell {i} has no markdown before it"
    for cell in code:
        tags = set(cell.metadata.get("tags", []))
        if not tags & {"exercise", "solution"}:  # a reader's answer may be a function; nothing else defines one
            assert "def " not in cell.source, "simulation logic belongs in mrac_lesson, not in a notebook"
        if "solution" in tags:
            assert cell.metadata.get("jupyter", {}).get("source_hidden"), "a solution cell is hidden until opened"
        if "Explorer()" in cell.source and cell.source.rstrip().endswith("explorer"):
            assert "NBVAL_IGNORE_OUTPUT" in cell.source, "the explorer's output differs on every run"


@pytest.mark.parametrize("path", PATHS, ids=[p.name for p in PATHS])
def test_asserts_have_messages(path):
    """A claim that stops holding says which claim, not a bare AssertionError."""
    skip_if_changed_by_reader(path)
    bare = []
    for i, cell in enumerate(nbformat.read(path, as_version=4).cells):
        if cell.cell_type != "code":
            continue
        source = python_of(cell.source)
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Assert) and node.msg is None:
                bare.append(f"cell {i} line {node.lineno}: `{ast.get_source_segment(source, node).splitlines()[0]}`")
    if bare:
        pytest.fail(f"{len(bare)} assert statements without a message: {'; '.join(bare)}", pytrace=False)


# --- the package digest ----------------------------------------------------------------------------------

BEFORE = '''\
"""The module."""
import numpy as np


def gain(a, b):
    """Docstring."""
    if a > 0:
        return np.sign(b) * a
    return f"no gain for {a!r:>8}"


class Loop:
    "One-line docstring."
    names = ("x", "y")
'''

AFTER = '''\
"""The module, rewritten: a longer docstring
over two lines."""
import numpy as np  # the array library

def gain(
    a,
    b,
):
    # a comment in a new place
    if a \\
            > 0:
        return np.sign(b) \\
            * a

    return f"no gain for {a!r:>8}"


class Loop:
    names = ('x',
             "y",)
'''


def test_the_code_digest_ignores_layout():
    assert runner.normalized_code(BEFORE) == runner.normalized_code(AFTER)
    split = 'message = ("first part, "\n           "second part")\n'
    assert runner.normalized_code(split) == runner.normalized_code("message = ('first part, second part')\n")


@pytest.mark.parametrize("edit", [
    ("return np.sign(b) * a", "return np.sign(b) * 2 * a"),
    ("if a > 0:", "if a >= 0:"),
    ('f"no gain for {a!r:>8}"', 'f"no gain for {a!r:>9}"'),
    ('("x", "y")', '("x", "z")'),
    ('("x", "y")', '("x",)'),
    ("    return f\"no gain", "        return f\"no gain"),  # into the if-block
])
def test_the_code_digest_sees_code_changes(edit):
    old, new = edit
    assert old in BEFORE
    assert runner.normalized_code(BEFORE) != runner.normalized_code(BEFORE.replace(old, new))


def test_a_one_item_tuple_keeps_its_comma():
    assert runner.normalized_code("t = (1,)\n") != runner.normalized_code("t = (1)\n")


def test_the_code_digest_is_the_same_on_every_python():
    # Python 3.12 tokenizes f-strings differently (PEP 701); the digest must not see it.
    source = 'x = f"{a!r:>{w}} {{literal}} {\'inner\' + f\'{b}\'}"  # comment\ny = rb"\\d" b"\\\\"\n'
    assert runner.normalized_code(source) == (
        'x = f"{a!r:>{w}} {{literal}} {\'inner\' + f\'{b}\'}" <newline> y = ' + repr(rb"\d" b"\\") + " <newline>")


def test_the_package_digest_covers_every_module(tmp_path):
    package = tmp_path / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text('"""Package."""\nfrom .core import f\n')
    (package / "core.py").write_text("def f(x):\n    return x + 1\n")
    (package / "sub" / "__init__.py").write_text("")
    digest = runner.package_digest(package)
    (package / "core.py").write_text('def f(x):\n    """Docstring."""\n    return x \\\n        + 1  # one\n')
    assert runner.package_digest(package) == digest, "a docstring, a comment or a line break changed it"
    (package / "sub" / "extra.py").write_text("Y = 2\n")
    assert runner.package_digest(package) != digest, "a new module in a subpackage did not change it"


# --- a notebook the reader changed, told apart from a stale committed one ----------------------------------

def stamped_notebook(path):
    """A notebook as the runner would leave it (stamped by hand: no kernel)."""
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Title"),
                                         nbformat.v4.new_code_cell("x = 1", execution_count=1)])
    nb.metadata[runner.STAMP_KEY] = {"cells_sha256": runner.cells_digest(nb),
                                     "package_sha256": runner.package_digest(),
                                     "notebook_sha256": runner.notebook_digest(nb)}
    nbformat.write(nb, path)
    return nb


def rerun(path):
    nb = nbformat.read(path, as_version=4)
    nb.cells[1].execution_count = 2
    nbformat.write(nb, path)


def test_a_notebook_as_the_runner_left_it_is_neither_stale_nor_changed(tmp_path):
    path = tmp_path / "01_demo.ipynb"
    stamped_notebook(path)
    assert runner.freshness_problems(path) == []
    assert runner.reader_change_note(path) is None


def test_a_notebook_rerun_outside_git_is_changed_by_the_reader(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "01_demo.ipynb"
    stamped_notebook(path)
    rerun(path)
    assert "did not run once each in order" in "; ".join(runner.freshness_problems(path))
    note = runner.reader_change_note(path)
    assert note is not None and "01_demo.ipynb was changed in this working copy" in note


@pytest.mark.skipif(shutil.which("git") is None, reason="no git")
def test_git_tells_the_readers_change_from_a_stale_commit(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org", "-c", "commit.gpgsign=false"]
    subprocess.run(git + ["init", "-q"], check=True)
    path = tmp_path / "01_demo.ipynb"
    stamped_notebook(path)
    rerun(path)  # committed as it is: stale, but not the reader's doing
    subprocess.run(git + ["add", path.name], check=True)
    subprocess.run(git + ["commit", "-q", "-m", "notebook"], check=True)
    assert runner.git_state(path) == "committed"
    assert runner.reader_change_note(path) is None
    nb = nbformat.read(path, as_version=4)
    nb.cells[1].source = "x = 2"
    nbformat.write(nb, path)
    assert runner.git_state(path) == "changed"
    assert "its cells changed since it was executed" in runner.freshness_problems(path)
    note = runner.reader_change_note(path)
    assert note == ("01_demo.ipynb was changed in this working copy (edited or re-run), so it is not checked; "
                    "`git checkout -- 01_demo.ipynb` restores the committed one")


# --- the runner ------------------------------------------------------------------------------------------

def run_runner(script, *args, env=None, cwd=None):
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120,
                          env=env, cwd=cwd)


def test_the_runner_outside_a_checkout_says_where_it_looked(tmp_path):
    (tmp_path / "tools").mkdir()
    script = shutil.copy(ROOT / "tools" / "run_notebooks.py", tmp_path / "tools")
    reply = run_runner(script, cwd=tmp_path)
    assert reply.returncode == 2, reply
    assert str(tmp_path / "notebooks") in reply.stderr and "Traceback" not in reply.stderr
    assert len(reply.stderr.strip().splitlines()) == 1 and reply.stdout == ""


def test_the_runner_refuses_a_package_that_is_not_the_checkouts(tmp_path):
    installed = tmp_path / "site-packages" / "mrac_lesson"
    installed.mkdir(parents=True)
    (installed / "__init__.py").write_text("")
    env = dict(os.environ, PYTHONPATH=str(tmp_path / "site-packages"))
    reply = run_runner(ROOT / "tools" / "run_notebooks.py", env=env, cwd=tmp_path)
    assert reply.returncode == 2, reply
    assert f"imports mrac_lesson from {installed}" in reply.stderr and "pip install -r environment.txt" in reply.stderr
    assert "Traceback" not in reply.stderr


def test_the_runner_reports_the_failing_cell_in_one_line(tmp_path, capsys):
    path = tmp_path / "01_fails.ipynb"
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("# Fails"),
        nbformat.v4.new_code_cell("x = 1"),
        nbformat.v4.new_code_cell("# a comment first\ny = 2\nassert x == 2"),
        nbformat.v4.new_code_cell("print('never reached')"),
    ])
    nbformat.write(nb, path)
    before = path.read_bytes()
    assert runner.main([str(path), "--timeout", "60"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].strip() == ("01_fails.ipynb, cell 2 (`y = 2`): AssertionError: (no message), "
                              "at cell line 3: `assert x == 2`"), err
    assert len(err) == 2 and "Traceback" not in "\n".join(err)
    assert path.read_bytes() == before, "a failed run rewrote the notebook"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["01_fails.ipynb"], "a temporary file was left"


def test_the_runner_leaves_a_fresh_notebook_without_noise(tmp_path, capsys):
    path = tmp_path / "01_works.ipynb"
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Works"),
                                         nbformat.v4.new_code_cell("x = 21\nprint(2 * x)")])
    nb.cells[1].metadata["execution"] = {"iopub.status.busy": "2026-01-01T00:00:00Z"}
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {}}}
    nbformat.write(nb, path)
    assert runner.main([str(path)]) == 0, capsys.readouterr()
    nb = nbformat.read(path, as_version=4)
    assert nb.cells[1].outputs[0].text == "42\n" and nb.cells[1].execution_count == 1
    assert "execution" not in nb.cells[1].metadata and "widgets" not in nb.metadata
    assert runner.freshness_problems(path) == [] and runner.reader_change_note(path) is None
