"""The suite's exercises: enough of them, each with a checker, a worked solution and typical wrong answers rejected.

Every worked solution (a function of its exercise's module, shown only when the reader asks with
``ml.exercises.solution(name)``) is run here and must satisfy its own checker; every checker is fed the
typical wrong answers its exercise lists; every exercise is found in its notebook with an answer cell, and
with no solution code a Run All would execute.
"""

import re
from pathlib import Path

import nbformat
import pytest

from mrac_lesson import exercises

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
CONTENT = ["01", "02", "03", "04", "05", "06", "07"]
ALL = exercises.exercises()


def notebook_of(exercise):
    matches = sorted(NOTEBOOKS.glob(f"{exercise.notebook}.ipynb"))
    assert matches, f"exercise {exercise.name!r} names notebook {exercise.notebook!r}, which does not exist"
    return nbformat.read(matches[0], as_version=4)


def test_enough_exercises_in_every_content_notebook():
    counts = {prefix: len(exercises.exercises(prefix)) for prefix in CONTENT}
    assert all(count >= 3 for count in counts.values()), f"each content notebook needs 3 or more exercises: {counts}"
    assert len(ALL) >= 25, f"the suite needs 25 or more exercises, has {len(ALL)}"
    levels = {e.level for e in ALL}
    assert {"recall", "apply", "transfer"} <= levels, f"exercises should range from recall to transfer: {levels}"


#: Exercises whose typical mistakes share one explanation by design (two sign slips named alike, say).
SHARED_EXPLANATION = {"closed_loop_rhs", "gamma_hundredfold", "leakage_term"}

#: Answers no checker can read: each must get words, never a traceback.
UNREADABLE = ["banana", "abc", "hello", "not an answer", None, 3.0, {"x": 1}, {"k": 1}, {"k_p": -3}, [[1, 2], [3, 4], [5, 6]],
              (float("nan"), 2), ("x", "y"), ("down", "up", "sideways"), [1.0, 2.0, 3.0, 4.0, 5.0], [1, "two"],
              object(), float("nan"), True]


@pytest.mark.parametrize("exercise", ALL, ids=[e.name for e in ALL])
def test_checker_rejects_every_typical_wrong_answer(exercise):
    assert len(exercise.wrong_answers) >= 2
    messages = set()
    for wrong in exercise.wrong_answers:
        verdict = exercises.check(exercise.name, wrong)
        assert verdict.correct is False, f"{exercise.name}: accepted the wrong answer {wrong!r}"
        assert len(verdict.message) > 20 and "Traceback" not in verdict.message, verdict.message
        assert "could not be checked" not in verdict.message, f"{exercise.name}: {wrong!r} read as unreadable"
        messages.add(verdict.message)
    if exercise.name in SHARED_EXPLANATION:
        assert len(messages) < len(exercise.wrong_answers), f"{exercise.name} left SHARED_EXPLANATION: remove it there"
    else:
        assert len(messages) == len(exercise.wrong_answers), \
            f"{exercise.name}: each typical mistake should get its own message"


@pytest.mark.parametrize("exercise", ALL, ids=[e.name for e in ALL])
def test_unanswered_and_unreadable_answers_get_words_not_tracebacks(exercise):
    not_attempted = exercises.check(exercise.name, ...)
    assert not_attempted.correct is None and not not_attempted.attempted
    assert "replace the ..." in not_attempted.message
    for junk in UNREADABLE:
        verdict = exercises.check(exercise.name, junk)
        assert verdict.correct is False and verdict.message, f"{exercise.name}: {junk!r} -> {verdict.message!r}"
        assert "Traceback" not in verdict.message, f"{exercise.name}: {junk!r} -> {verdict.message!r}"


@pytest.mark.parametrize("exercise", ALL, ids=[e.name for e in ALL])
def test_every_worked_solution_satisfies_its_checker(exercise):
    shown = exercises.solution(exercise.name)
    assert shown.verdict.correct is True, f"{exercise.name}: the worked solution is rejected: {shown.verdict.message}"
    assert shown.code.startswith("def ") and "return" in shown.code, f"{exercise.name}: the solution shows no code"
    assert exercise.name in shown._repr_html_() and str(shown), "the solution displays its name, code and verdict"


@pytest.mark.parametrize("exercise", ALL, ids=[e.name for e in ALL])
def test_exercise_has_an_answer_cell_and_no_solution_that_run_all_would_show(exercise):
    nb = notebook_of(exercise)
    call = f'check("{exercise.name}"'
    answers = [c for c in nb.cells if c.cell_type == "code" and "exercise" in c.metadata.get("tags", [])
               and call in c.source]
    assert answers, f"{exercise.notebook} has no answer cell (tag 'exercise') calling {call})"
    for cell in answers:
        assert "answer = ..." in cell.source, f"{exercise.name}: the answer cell starts unanswered (answer = ...)"
    solutions = [c for c in nb.cells if c.cell_type == "code" and (
        "solution" in c.metadata.get("tags", []) or f'solution("{exercise.name}")' in c.source)]
    assert not solutions, f"{exercise.notebook}: a code cell runs the solution of {exercise.name} under Run All"
    offered = [c for c in nb.cells if c.cell_type == "markdown" and f'solution("{exercise.name}")' in c.source]
    assert offered and all(c.source.lstrip().startswith("<details>") for c in offered), (
        f"{exercise.notebook}: a collapsed <details> block should say how to see {exercise.name}'s worked "
        "solution (ml.exercises.solution(...))")


def test_the_answer_cells_run_as_committed_show_only_not_attempted():
    for exercise in ALL:
        verdict = exercises.check(exercise.name, ...)
        assert "Not attempted yet" in verdict._repr_html_() and "Right" not in str(verdict)


def test_feedback_names_no_python_exception_and_says_its_verdict_once():
    for exercise in ALL:
        for answer in (*exercise.wrong_answers, *UNREADABLE):
            message = exercises.check(exercise.name, answer).message
            assert not re.search(r"\b[A-Z]\w*(Error|Exception)\b", message), f"{exercise.name}: {message}"
            assert not re.match(r"(?i)\s*(not yet|right)\b", message), f"{exercise.name}: says its verdict twice"


def test_a_name_that_is_not_text_gets_words():
    verdict = exercises.check(["P_by_hand"], 1.0)
    assert verdict.correct is False and "name as text" in verdict.message
    assert exercises.solution(42).verdict.correct is False


def test_unknown_exercise_is_named_not_raised():
    verdict = exercises.check("no_such_exercise", 1)
    assert verdict.correct is False and "no exercise called" in verdict.message
