"""The self-checking exercises of 13_unknown_sign.

For each exercise: a right answer worked the way a student would is accepted, in the forms a student types;
every registered typical wrong answer is rejected with a message that names the mistake; unreadable input gets
words, never a traceback; and the checkers agree with what the package computes (the defining-property check,
a run of the regulation law, runs with a one-sided N).
"""

import numpy as np
import pytest

from conftest import assert_wrong_answers_named
from mrac_lesson.exercises import EXERCISES, check, exercises, solution
from mrac_lesson.exercises import ex13_unknown_sign as ex13
from mrac_lesson.topics import nussbaum as nb

NAMES = ["nussbaum_functions", "search_from_a_start", "one_sided_integral"]

#: Right answers, in the forms a student may type them.
RIGHT = {
    "nussbaum_functions": [{"A", "D"}, ["d", "a"], "A, D", "AD", ("A", "D")],
    "search_from_a_start": [1, 1.0, np.int64(1)],
    "one_sided_integral": [(1, "c"), (+1.0, "C"), ["+1", "c)"], ("positive", "c")],
}

#: The words each typical wrong answer's message must contain (the mistake named, not just "wrong").
WRONG_MESSAGES = {
    "nussbaum_functions": ["only as fast as kappa", "never negative", "stays between 0 and 2", "A, kappa^2 sin kappa",
                           "D, kappa^3 cos kappa"],
    "search_from_a_start": ["25 cos 5 = +7.1", "negative and large", "count the zeros of cos kappa"],
    "one_sided_integral": ["with b_p < 0", "step a cannot break", "identity", "earlier step"],
}

UNREADABLE = ["banana", None, [1.0, 2.0], {"x": 1}, float("nan"), True, -1, 2.5, ("up", "c"), (1, "e")]


def test_registered_in_order_with_levels():
    assert [e.name for e in exercises("13_unknown_sign")] == NAMES
    assert [EXERCISES[n].level for n in NAMES] == ["apply", "analyse", "analyse"]


@pytest.mark.parametrize("name", NAMES)
def test_right_answers_accepted_in_every_form(name):
    for answer in RIGHT[name]:
        verdict = check(name, answer)
        assert verdict.correct is True, f"{name}: {answer!r} -> {verdict.message}"


@pytest.mark.parametrize("name", NAMES)
def test_each_wrong_answer_gets_its_own_message(name):
    assert_wrong_answers_named(name, WRONG_MESSAGES[name])


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("answer", UNREADABLE, ids=repr)
def test_unreadable_answers_get_words(name, answer):
    verdict = check(name, answer)
    assert verdict.correct is False and len(verdict.message) > 15, verdict.message
    assert "Traceback" not in verdict.message and "Error" not in verdict.message


def test_the_checkers_agree_with_the_package():
    """The answers are what the package computes, not numbers written in the checkers."""
    assert ex13.nussbaum_letters() == {"A", "D"}
    for letter, (name, N) in ex13.CANDIDATES.items():
        assert nb.check_nussbaum(N).is_nussbaum == (letter in {"A", "D"}), name
    run = nb.regulation(2.0, "nussbaum", x0=1.0, kappa0=5.0)
    assert run.success, run.message
    assert nb.sign_changes_along(run) == 1 == nb.sign_changes_between(5.0, run.kappa[-1])
    assert ex13.breaking_sign() == 1
    assert nb.regulation(2.0, "nussbaum", function_name="kappa^2", t_final=5.0).diverged
    assert nb.regulation(-2.0, "nussbaum", function_name="kappa^2", t_final=5.0).success


@pytest.mark.parametrize("name", NAMES)
def test_the_worked_solution_is_shown_only_on_request_and_is_right(name):
    shown = solution(name)
    assert shown.verdict.correct is True, shown.verdict.message
    assert shown.code.startswith("def solve_") and "nussbaum" in shown.code
