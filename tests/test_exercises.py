"""The suite's exercises: enough of them, each with a checker, a worked solution and typical wrong answers rejected.

Every worked solution (a function of its exercise's module, shown only when the reader asks with
``ml.exercises.solution(name)``) is run here and must satisfy its own checker; every checker is fed the
typical wrong answers its exercise lists; every exercise is found in its notebook with an answer cell, and
with no solution code a Run All would execute. And, for every checker at once (issue 21, class 6): a verdict
within a bounded time whatever the answer, a message of bounded length, and a set refused where order matters.
"""

import itertools
import re
import signal
import sys
import threading
import time
from pathlib import Path

import nbformat
import numpy as np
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


# --- every checker answers soon, briefly and in words, whatever it is given (issue 21, class 6) -----------------

class _RaisingNumber:
    def __float__(self):
        raise RuntimeError("no float here")

    def __array__(self, *args, **kwargs):
        raise RuntimeError("no array here")


#: Hostile answers: huge, deep, slow to print, or objects that raise when read.
HOSTILE = {
    "tower of powers": "9**9**9**9",
    "200-term text": " + ".join(f"{k}*x**{k}" for k in range(200)),
    "million characters": "1" * 1_000_000,
    "huge integer": 10 ** 5000,
    "million numbers": np.ones(1_000_000),
    "long list": list(range(100_000)),
    "raising number": _RaisingNumber(),
    "pair of raising numbers": (_RaisingNumber(), _RaisingNumber()),
    "bytes sign": b"+1",
    "bytearray sign": bytearray(b"-1"),
    "complex pair": (1 + 2j, 3j),
}


@pytest.fixture
def register(monkeypatch):
    """Register a throw-away exercise (removed after the test) and return its name."""
    def add(checker, name="_throwaway", ordered=None, hint=""):
        monkeypatch.setitem(exercises.EXERCISES, name, exercises.Exercise(
            name, "99_none", "recall", "a test", checker, (1, 2), hint=hint, ordered=ordered))
        return name
    return add


@pytest.fixture
def quick(monkeypatch):
    """A short time bound, so that a stopped checker ends the test soon."""
    monkeypatch.setattr(exercises, "CHECK_SECONDS", 0.3)
    monkeypatch.setattr(exercises, "CHECK_WALL_SECONDS", 1.5)


def _spin(answer):
    while True:
        pass


def _sleep(answer):
    time.sleep(600)


def _swallow(answer):            # a checker that catches everything it can
    while True:
        try:
            while True:
                pass
        except Exception:
            pass


@pytest.mark.parametrize("checker", [_spin, _sleep, _swallow], ids=["busy", "waiting", "catching"])
def test_a_checker_that_does_not_return_is_stopped_with_a_verdict_in_words(register, quick, checker):
    name = register(checker)
    before = (signal.getsignal(signal.SIGALRM), signal.getitimer(signal.ITIMER_REAL))
    start = time.monotonic()
    verdict = exercises.check(name, 1.0)
    elapsed = time.monotonic() - start
    assert verdict.correct is False and "took longer than" in verdict.message, verdict.message
    assert elapsed < exercises.CHECK_WALL_SECONDS + 1.0, f"the checker should be stopped soon, took {elapsed:.1f} s"
    assert (signal.getsignal(signal.SIGALRM), signal.getitimer(signal.ITIMER_REAL)) == before, \
        "the check should leave the alarm's handler and timer as it found them"


def test_an_import_inside_a_checker_does_not_count_against_its_time(register, quick, tmp_path, monkeypatch):
    (tmp_path / "_slow_to_import.py").write_text(
        "import time\nstart = time.process_time()\nwhile time.process_time() - start < 0.8:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "_slow_to_import", raising=False)

    def checker(answer):
        import _slow_to_import  # noqa: F401 - a first import (sympy's takes about a second) is not the checker's
        return True, "read after a slow import"
    verdict = exercises.check(register(checker), 1.0)
    assert verdict.correct is True, f"a first import should not stop the checker: {verdict.message}"


def _from_package_import(answer):   # work in importlib's frames that loads nothing (xml.dom is loaded already)
    import xml.dom  # noqa: F401
    while True:
        from xml import dom  # noqa: F401


def test_a_checker_busy_with_loaded_modules_is_stopped_on_time(register, quick):
    start = time.process_time()
    verdict = exercises.check(register(_from_package_import), 1.0)
    work = time.process_time() - start
    assert verdict.correct is False and "took longer than" in verdict.message, verdict.message
    assert work < exercises.CHECK_SECONDS + 1.0, f"only a module being loaded adds time; this took {work:.1f} s"


def test_an_import_that_never_ends_meets_the_hard_bound(register, quick, tmp_path, monkeypatch):
    monkeypatch.setattr(exercises, "CHECK_HARD_SECONDS", 2.0)
    (tmp_path / "_endless_import.py").write_text("while True:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "_endless_import", raising=False)

    def checker(answer):
        import _endless_import  # noqa: F401
        return True, "never reached"
    start = time.monotonic()
    verdict = exercises.check(register(checker), 1.0)
    elapsed = time.monotonic() - start
    assert verdict.correct is False and "took longer than" in verdict.message, verdict.message
    assert elapsed < 2.0 + 1.0, f"the hard bound should stop even an import, took {elapsed:.1f} s"


def test_a_timer_the_caller_set_is_left_alone(register):
    def checker(answer):
        return True, "checked"
    name = register(checker)
    previous = signal.signal(signal.SIGALRM, lambda *args: None)
    try:
        signal.setitimer(signal.ITIMER_REAL, 30.0)
        assert exercises.check(name, 1.0).correct is True, "the check runs under the caller's timer"
        remaining = signal.getitimer(signal.ITIMER_REAL)[0]
        assert 25.0 < remaining <= 30.0, f"the caller's timer should keep running, {remaining} s left"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def test_a_check_off_the_main_thread_runs_as_is():
    results = []
    thread = threading.Thread(target=lambda: results.append(exercises.check("P_by_hand", [[1, 0], [0, 1]])))
    thread.start()
    thread.join(30)
    assert results and results[0].correct is False and results[0].message, "a verdict in words on any thread"


def test_a_message_quoting_a_huge_answer_is_cut_in_the_middle(register):
    name = register(lambda answer: (False, "your sum " + " + ".join(f"x**{k}" for k in range(20_000))
                                    + " misses the term b_p"))
    message = exercises.check(name, 1.0).message
    assert len(message) <= exercises.MAX_MESSAGE_CHARS, f"the message is {len(message):,} characters long"
    assert message.startswith("your sum x**0") and message.endswith("misses the term b_p"), \
        "the checker's own words around the quote are kept"
    assert "characters left out" in message, "the cut is said"


def test_a_checker_returning_something_odd_still_gives_a_verdict(register):
    assert exercises.check(register(lambda a: np.array([True, False])), 1.0).correct is False
    assert exercises.check(register(lambda a: None, name="_other"), 1.0).correct is False


@pytest.mark.parametrize("exercise", ALL, ids=[e.name for e in ALL])
def test_every_checker_answers_hostile_input_soon_and_briefly(exercise):
    for label, answer in HOSTILE.items():
        start = time.process_time()  # the checker's work (the wall time depends on what else the machine runs)
        verdict = exercises.check(exercise.name, answer)
        work = time.process_time() - start
        assert verdict.correct is False, f"{exercise.name}: accepted the {label}"
        assert work < exercises.CHECK_SECONDS + 1.0, f"{exercise.name}: the {label} took {work:.1f} s of work"
        assert 0 < len(verdict.message) <= exercises.MAX_MESSAGE_CHARS + len(exercise.hint) + 10, \
            f"{exercise.name}: the {label} got a message of {len(verdict.message):,} characters"
        assert not re.search(r"\b[A-Z]\w*(Error|Exception)\b", verdict.message), \
            f"{exercise.name}: the {label} got {verdict.message}"


def _hashable_items(answer):
    """The items of an ordered answer as a list of hashables, or None when it has none (or is not a sequence)."""
    if isinstance(answer, np.ndarray):
        answer = answer.tolist()
    if not isinstance(answer, (tuple, list)) or len(answer) < 2:
        return None
    items = [tuple(item) if isinstance(item, list) and all(not isinstance(x, list) for x in item) else item
             for item in answer]
    try:
        if len(set(items)) != len(items):
            return None
    except TypeError:
        return None
    return items


def test_a_set_is_accepted_only_where_the_order_of_its_items_does_not_matter():
    tried = 0
    for exercise in ALL:
        items = _hashable_items(exercise.solution())
        if items is None:          # the worked answer is no sequence of distinct plain items
            continue
        tried += 1
        verdict = exercises.check(exercise.name, set(items))
        orders = [exercises.check(exercise.name, list(order)).correct
                  for order in itertools.islice(itertools.permutations(items), 24)]
        if verdict.correct:
            assert all(orders), f"{exercise.name}: a set was accepted where the order of its items matters"
        else:
            assert "no order" in verdict.message or not any(orders), \
                f"{exercise.name}: a set refused without saying that it has no order: {verdict.message}"
    assert tried >= 10, f"only {tried} exercises have an answer a set could be mistaken for"


def test_a_set_given_for_an_ordered_pair_is_refused_in_words():
    relation = exercises.check("step_relation_bm8", {(2.0, 0.0, 1.0), 1.0})           # (w, d) as a set
    assert relation.correct is False and "no order" in relation.message, relation.message
    pair = exercises.check("kp_rho_factored", {1.5, 1})
    assert pair.correct is False and "no order" in pair.message and "subscriptable" not in pair.message, pair.message
    letters = exercises.check("barbalat_conditions", {"A", "B", "C"})                 # a set of letters is meant
    assert letters.correct is True, letters.message


def test_an_exercise_can_say_its_answer_is_ordered_or_not(register):
    seen = []

    def checker(answer):
        seen.append(answer)
        return True, "fine"
    assert exercises.check(register(checker, ordered=True), {1, 2}).correct is False and not seen, \
        "an ordered answer's set is refused before the checker sees it"
    assert exercises.check(register(checker, name="_unordered", ordered=False), {1, 2}).correct is True
    assert seen == [{1, 2}], "an unordered answer's set goes to the checker once, as it is"


@pytest.mark.parametrize("answer", [{1.0, 2.0}, frozenset({1.0, 2.0}), [{1.0}, {2.0}], ({1.0, 2.0}, 3.0)])
def test_the_shared_readers_refuse_a_set_in_words(answer):
    with pytest.raises(ValueError, match="no order"):
        exercises.read_numbers(answer, (2,), "a pair (a, b)")
    assert exercises.read_number(answer) is None
    value, message = exercises.answer_vector(answer, 2, "the pair")
    assert value is None and "no order" in message, message


def test_the_shared_readers_refuse_complex_numbers_and_raising_objects():
    with pytest.raises(ValueError, match="complex"):
        exercises.read_numbers([1 + 2j, 3.0], (2,), "two real numbers")
    with pytest.raises(ValueError):
        exercises.read_numbers(_RaisingNumber(), (2,), "two real numbers")
    assert exercises.read_number(_RaisingNumber()) is None
    value, message = exercises.answer_number(b"+1", "the sign", parse_text=True)
    assert value is None and "not the text" in message, "bytes are no number, nor a sign"
    value, message = exercises.answer_number("x" * 100_000, "k_p", parse_text=True)
    assert value is None and len(message) < 200, "a long text is quoted in part"
