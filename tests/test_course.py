"""The exercises as an nbgrader course (mrac-lesson course): the grade and the feedback are the checkers' own.

The source notebooks are checked here without nbgrader; the whole path (generate_assignment, three
submissions — all right, some wrong, blank — autograde, generate_feedback) runs where nbgrader is installed
(``pip install -e .[course]``; CI's course job does it).
"""

from __future__ import annotations

import html
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mrac_lesson import exercises
from mrac_lesson.cli import main
from mrac_lesson.classroom.course import assignments, build_course

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
ASSIGNMENT = "hw01_high_frequency_gain"


def cells_of(path):
    return json.loads(Path(path).read_text(encoding="utf-8"))["cells"]


def test_every_exercise_is_graded_once_by_its_checker(tmp_path):
    written = build_course(tmp_path / "course", notebooks=NOTEBOOKS)
    assert {p.parent.name for p in written} == set(assignments())
    graded = []
    for path in written:
        for cell in cells_of(path):
            meta = cell["metadata"].get("nbgrader", {})
            source = cell["source"]
            if meta.get("solution"):
                assert source.startswith("### BEGIN SOLUTION") and source.endswith("### END SOLUTION"), source
            if meta.get("grade"):
                assert meta["locked"] and meta["points"] == 1 and "assert verdict.correct" in source, source
                graded.append(source.split('"')[1])
    assert sorted(graded) == sorted(e.name for e in exercises.exercises()), "each exercise graded exactly once"


def test_the_homework_quotes_the_notebooks_own_task(tmp_path):
    (path,) = build_course(tmp_path / "course", [ASSIGNMENT], notebooks=NOTEBOOKS)
    text = "\n".join(c["source"] for c in cells_of(path) if c["cell_type"] == "markdown")
    notebook = "\n".join(c["source"] if isinstance(c["source"], str) else "".join(c["source"])
                         for c in cells_of(NOTEBOOKS / "01_high_frequency_gain.ipynb"))
    tasks = [line for line in text.splitlines() if line.startswith("**Exercise")]
    assert len(tasks) == len(exercises.exercises("01")) and all(t in notebook for t in tasks), tasks


def test_bad_destinations_are_one_line_errors(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    for argv in (["course", ""], ["course", str(tmp_path / "file")], ["course", str(tmp_path / "c"), "hw99"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err


def nbgrader(course: Path, *args):
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    reply = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=course, env=env, capture_output=True,
                           text=True, timeout=900)
    assert reply.returncode == 0, f"nbgrader {' '.join(args)} failed:\n{reply.stdout[-3000:]}{reply.stderr[-3000:]}"
    return reply


def submit(course: Path, student: str, answers: dict[str, str]):
    """The released notebook with some answer cells filled in, as ``student`` would hand it in."""
    release = course / "release" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
    nb = json.loads(release.read_text(encoding="utf-8"))
    for cell in nb["cells"]:
        grade_id = cell["metadata"].get("nbgrader", {}).get("grade_id", "")
        name = grade_id.removesuffix("_answer")
        if grade_id.endswith("_answer") and name in answers:
            cell["source"] = f"answer = {answers[name]}"
    folder = course / "submitted" / student / ASSIGNMENT
    folder.mkdir(parents=True)
    (folder / f"{ASSIGNMENT}.ipynb").write_text(json.dumps(nb), encoding="utf-8")


def test_nbgrader_grades_three_submissions_with_the_checkers_words(tmp_path):
    pytest.importorskip("nbgrader", reason="nbgrader is the instructor's (pip install -e .[course]); "
                                           "CI's course job runs this test")
    course = tmp_path / "course"
    build_course(course, [ASSIGNMENT], notebooks=NOTEBOOKS)
    nbgrader(course, "generate_assignment", ASSIGNMENT, "--force")
    released = (course / "release" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb").read_text(encoding="utf-8")
    assert "solution(" not in released and released.count("answer = ...") == len(exercises.exercises("01")), (
        "the released homework keeps no solution and leaves every answer as ...")
    names = [e.name for e in exercises.exercises("01")]
    right = {name: f'ml.exercises.solution("{name}").answer' for name in names}
    wrong = {name: f'ml.exercises.EXERCISES["{name}"].wrong_answers[0]' for name in names[:2]}
    submit(course, "all_right", right)
    submit(course, "some_wrong", {**right, **wrong})
    submit(course, "blank", {})
    for student in ("all_right", "some_wrong", "blank"):
        nbgrader(course, "autograde", ASSIGNMENT, "--create", "--student", student)
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gradebook:
        scores = {s: gradebook.find_submission(ASSIGNMENT, s).score for s in ("all_right", "some_wrong", "blank")}
    assert scores == {"all_right": len(names), "some_wrong": len(names) - 2, "blank": 0}, scores
    nbgrader(course, "generate_feedback", ASSIGNMENT, "--student", "some_wrong")
    feedback = html.unescape(next((course / "feedback" / "some_wrong" / ASSIGNMENT).glob("*.html")).read_text())
    for name in names[:2]:
        said = exercises.check(name, exercises.EXERCISES[name].wrong_answers[0]).message
        assert said[:60] in feedback, f"the feedback should carry the checker's words for {name}: {said[:60]!r}"
    shutil.rmtree(course)
