"""The exercises as an nbgrader course: ``mrac-lesson course DEST``.

A class of students hands in the suite's exercises as homework; nbgrader releases, collects, autogrades
and returns it. This module writes an nbgrader course folder from the exercise registry
(:mod:`mrac_lesson.exercises`), one assignment per notebook that has exercises (``hw01_high_frequency_gain``
for ``01_high_frequency_gain``, ...)::

    DEST/nbgrader_config.py
    DEST/source/hw01_high_frequency_gain/hw01_high_frequency_gain.ipynb
    ...

Each source notebook holds, per exercise, the notebook's own task text, an answer cell and a grading cell:

* the answer cell is an nbgrader *solution* cell whose solution region is the worked solution
  (``answer = ml.exercises.solution("name").answer``); ``nbgrader generate_assignment`` replaces the region
  by ``answer = ...``, the state in which a student finds every exercise of the suite;
* the grading cell is an nbgrader *autograder test* cell worth one point, locked, which calls the same
  checker a student calls alone (``ml.exercises.check``), prints its verdict and asserts it: the grade and
  the feedback a student reads are the checker's words.

The self-study notebooks are not touched: a student alone still checks an answer with
``ml.exercises.check`` and no grader. nbgrader itself is needed only by the instructor (``pip install
mrac-lesson[course]``). This module imports no numeric code until a course is written.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from ..files import write_atomically

__all__ = ["assignments", "build_course", "CourseError", "main"]

_NBGRADER = 3  # nbgrader's cell-metadata schema version

_CONFIG = '''"""nbgrader configuration of the mrac-lesson course (written by `mrac-lesson course`)."""

c = get_config()  # noqa: F821  (nbgrader's config loader defines it)

c.CourseDirectory.course_id = "mrac-lesson"
# An unanswered exercise reads `answer = ...`, as in the suite's own notebooks.
c.ClearSolutions.code_stub = {"python": "answer = ...  # your answer here"}
c.ClearSolutions.text_stub = "YOUR ANSWER HERE"
# The checkers answer within seconds; a cell that runs longer than this is stopped.
c.ExecutePreprocessor.timeout = 120
'''


class CourseError(Exception):
    """The course cannot be written; ``str()`` says why in one line."""


def _notebook_name(notebook: str) -> str:
    return f"hw{notebook}" if re.match(r"\d\d_", notebook) else f"hw_{notebook}"


def assignments() -> dict[str, list]:
    """``{assignment name: [Exercise, ...]}``, one assignment per notebook with exercises, in reading order."""
    from .. import exercises

    found: dict[str, list] = {}
    for exercise in exercises.exercises():
        found.setdefault(_notebook_name(exercise.notebook), []).append(exercise)
    return dict(sorted(found.items()))


def _cell(kind: str, source: str, **nbgrader) -> dict:
    cell = {"cell_type": kind, "metadata": {}, "source": source}
    if kind == "code":
        cell.update(execution_count=None, outputs=[])
    if nbgrader:
        cell["metadata"]["nbgrader"] = {"schema_version": _NBGRADER, "grade": False, "solution": False,
                                        "task": False, "locked": False, **nbgrader}
    return cell


def _task_texts(notebook_path: Path | None) -> dict[str, str]:
    """The markdown that introduces each exercise in its notebook (``{exercise name: text}``)."""
    if notebook_path is None or not notebook_path.is_file():
        return {}
    cells = json.loads(notebook_path.read_text(encoding="utf-8"))["cells"]
    texts = {}
    for index, cell in enumerate(cells):
        source = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        found = re.search(r'check\("([^"]+)"', source)
        if cell["cell_type"] == "code" and found and index > 0 and cells[index - 1]["cell_type"] == "markdown":
            previous = cells[index - 1]["source"]
            texts[found.group(1)] = "".join(previous) if isinstance(previous, list) else previous
    return texts


def _source_notebook(name: str, listed: list, notebook_path: Path | None) -> dict:
    tasks = _task_texts(notebook_path)
    cells = [
        _cell("markdown", f"# Homework: {listed[0].notebook.replace('_', ' ', 1)}\n\n"
                          f"The exercises of the notebook `{listed[0].notebook}`, graded. In each answer cell "
                          "replace the `...` with your answer; the cell below it checks the answer with the "
                          "same checker as the notebook, and says *right* or what to fix. You may run the check "
                          "cells as often as you like; your grade is what they say when the homework is graded.",
              grade_id="intro", locked=True),
        _cell("code", "%matplotlib inline\nimport numpy as np\n\nimport mrac_lesson as ml",
              grade_id="setup", locked=True),
    ]
    for exercise in listed:
        task = tasks.get(exercise.name) or f"**{exercise.name}** ({exercise.level}). {exercise.prompt}"
        cells.append(_cell("markdown", task, grade_id=f"{exercise.name}_task", locked=True))
        cells.append(_cell("code", "### BEGIN SOLUTION\n"
                                   f'answer = ml.exercises.solution("{exercise.name}").answer\n'
                                   "### END SOLUTION",
                           grade_id=f"{exercise.name}_answer", solution=True))
        cells.append(_cell("code", f'verdict = ml.exercises.check("{exercise.name}", answer)\n'
                                   "print(verdict)\n"
                                   "assert verdict.correct, verdict.message",
                           grade_id=f"{exercise.name}_check", grade=True, locked=True, points=1))
    return {"cells": cells, "nbformat": 4, "nbformat_minor": 5,
            "metadata": {"kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python",
                                        "name": "python3"},
                         "language_info": {"name": "python"}}}


def build_course(dest, names=None, *, notebooks=None) -> list[Path]:
    """Write the nbgrader course into ``dest``; return the source notebooks written.

    Parameters
    ----------
    dest : str or Path
        The course folder (made if missing); its ``nbgrader_config.py`` and ``source/`` are written.
    names : list of str, optional
        Assignment names (``hw01_high_frequency_gain``) or notebook names; default every assignment.
    notebooks : Path, optional
        The suite's notebooks, whose task texts the homework quotes (default: the installed suite).

    Raises
    ------
    CourseError
        ``dest`` is empty or a file, or a name is not an assignment.
    """
    from .notebook_copies import CopyRefused, notebook_source

    if not str(dest).strip():
        raise CourseError("DEST is empty: name the course folder, for instance ~/mrac-course")
    dest = Path(dest).expanduser()
    if dest.exists() and not dest.is_dir():
        raise CourseError(f"{dest}: is a file, not a folder")
    if notebooks is None:
        try:
            notebooks = notebook_source()
        except CopyRefused:
            notebooks = None
    available = assignments()
    chosen = list(available)
    if names:
        chosen = []
        for name in names:
            key = name if name in available else _notebook_name(Path(name).stem)
            if key not in available:
                raise CourseError(f"no assignment called {name!r}; the course has {', '.join(available)}")
            chosen.append(key)
    written = []
    dest.mkdir(parents=True, exist_ok=True)
    write_atomically(dest / "nbgrader_config.py", _CONFIG)
    for name in chosen:
        listed = available[name]
        path = dest / "source" / name / f"{name}.ipynb"
        path.parent.mkdir(parents=True, exist_ok=True)
        notebook_path = Path(notebooks) / f"{listed[0].notebook}.ipynb" if notebooks else None
        write_atomically(path, json.dumps(_source_notebook(name, listed, notebook_path), indent=1) + "\n")
        written.append(path)
    return written


def main(argv=None, prog: str = "mrac-lesson course") -> int:
    """``mrac-lesson course DEST [ASSIGNMENT ...]``; returns the exit status."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog=prog, description="Write the suite's exercises as an nbgrader course "
                                     "into DEST: one assignment per notebook, autograded by the suite's checkers.",
                                     epilog="Exit status: 0 written; 2 bad input.")
    parser.add_argument("dest", metavar="DEST", help="the course folder, for instance ~/mrac-course")
    parser.add_argument("names", metavar="ASSIGNMENT", nargs="*", help="only these (default: all)")
    args = parser.parse_args(argv)
    try:
        written = build_course(args.dest, args.names)
    except CourseError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{prog}: error: cannot write {exc.filename or args.dest}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    root = Path(args.dest).expanduser().resolve()
    print(f"Course in {root}: {len(written)} assignments ({', '.join(p.parent.name for p in written)}).")
    print(f"Next: cd {root} && nbgrader generate_assignment {written[0].parent.name} --force")
    return 0
