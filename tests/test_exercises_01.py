"""The exercises of notebook 01 (mrac_lesson/exercises/ex01_high_frequency_gain.py): right answers pass (also written
as a column or a one-row matrix), typical wrong answers fail with a message a student can act on, unreadable answers
give a message, not a traceback, and the worked solutions are the module's own functions."""

import re

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson.exercises import ex01_high_frequency_gain as ex01

NAMES = ["kp_rho_factored", "classify_gain_sets", "all_pole_realization", "step_initial_direction",
         "stable_plant_signs_differ"]

RIGHT = {
    "kp_rho_factored": [(-3.0, 2), [-3, 2], np.array([-3.0, 2.0]), (-3.0 + 1e-9, 2),
                        np.array([[-3.0], [2.0]]), np.array([[-3.0, 2.0]]), [[-3.0], [2]],    # a column, a row
                        (-3.0, "2"), ("-3", " 2 ")],                                             # numbers as text
    "classify_gain_sets": [["B+", "B-", "neither", "neither", "B+"],
                           ("b+", " B- ", "none", "not sign-definite", "+"),
                           [1, -1, 0, 0, 1],
                           ("B_+", "B_-", "neither", "neither", "B_+"),
                           np.array(["B+", "B-", "neither", "neither", "B+"]).reshape(5, 1)],
    "all_pole_realization": [((4.0, 5.0, 3.0), -2.0), (np.array([4, 5, 3]), -2), ([4.0, 5.0, 3.0], np.float64(-2.0)),
                             (np.array([[4.0], [5.0], [3.0]]), -2.0), (np.array([[4.0, 5.0, 3.0]]), [-2.0])],
    "step_initial_direction": [(-1, 1, 1), ("down", 1, "up"), (-1.0, 1.0, +1.0), np.array([[-1], [1], [1]]),
                               ("down", "1", "up"), ("-1", "1", "+1")],
    "stable_plant_signs_differ": [
        ([-1.0, 2.0], [1.0, 3.0, 2.0]),                    # the notebook's example
        ([-1.0, 3.0], [1.0, 2.0, 1.0]),                    # (-s + 3)/(s + 1)^2
        ([1.0, -1.0], [1.0, 2.0]),                         # biproper: (s - 1)/(s + 2), rho = 0
        (np.poly([1.0, 2.0, 3.0]), np.poly([-1.0, -2.0, -3.0, -4.0])),  # three positive zeros
        ([0.0, -1.0, 2.0], [0.0, 1.0, 3.0, 2.0]),          # leading zeros are ignored
        (np.array([[-1.0], [3.0]]), np.array([[1.0, 2.0, 1.0]])),  # a column and a row
    ],
}

#: (exercise, wrong answer, words the message must contain)
WRONG = [
    ("kp_rho_factored", (3.0, 2), "rho is right, but k_p has the wrong sign: the leading coefficient of the numerator is -3"),
    ("kp_rho_factored", (0.3, 2), "you gave the DC gain G(0)"),
    ("kp_rho_factored", (-0.3, 2), "you gave the DC gain G(0)"),
    ("kp_rho_factored", (-3.0, 3), "degree of the denominator alone"),
    ("kp_rho_factored", (-3.0, 1), "deg D - deg N"),
    ("kp_rho_factored", (-3.0, 2.5), "whole number"),
    ("kp_rho_factored", (2, -3.0), "in the other order"),
    ("kp_rho_factored", (-1 / 3, 2), "upside down"),
    ("kp_rho_factored", (-3.0, -2), "not deg N - deg D"),
    ("kp_rho_factored", (3.0, 3), "two things to fix"),
    ("classify_gain_sets", ["B+", "B-", "neither", "B+", "B+"], "interval 4, [0, 3]"),
    ("classify_gain_sets", ["B+", "B-", "B+", "B+", "B+"], "negative and positive gains"),
    ("classify_gain_sets", ["B-", "B+", "neither", "neither", "B+"], "every gain in it is positive"),
    ("classify_gain_sets", ["B+", "B-", "neither", "neither", "neither"], "single point"),
    ("classify_gain_sets", ["B+", "B-", "neither"], "one label per interval"),
    ("all_pole_realization", ((3.0, 5.0, 4.0), -2.0), "reverse order"),
    ("all_pole_realization", ((4.0, 5.0, 3.0), 2.0), "b has the wrong sign"),
    ("all_pole_realization", ((8.0, 10.0, 6.0), -4.0), "leading coefficient 2"),
    ("all_pole_realization", ((-4.0, -5.0, -3.0), -2.0), "last row of A_p"),
    ("all_pole_realization", ((4.0, 5.0), -2.0), "3 entries"),
    ("all_pole_realization", ((1.0, 3.0, 5.0, 4.0), -2.0), "leave out the leading 1"),
    ("all_pole_realization", ((4.0, 5.0, 3.0, 1.0), -2.0), "leave out the leading 1"),
    ("all_pole_realization", ([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-4.0, -5.0, -3.0]], -2.0), "A_p itself"),
    ("step_initial_direction", (1, 1, 1), "not the DC gain"),
    ("step_initial_direction", (-1, 3, 1), "plant's order"),
    ("step_initial_direction", (-1, 1, -1), "settles at G(0)"),
    ("step_initial_direction", (-1, 2, 1), "rho = deg D - deg N = 1"),
    ("step_initial_direction", (-1, 0, 1), "y(0+) = 0"),
    ("stable_plant_signs_differ", ([-6.0], [2.0, 0.0, 0.0, 1.0]), "not stable"),
    ("stable_plant_signs_differ", ([-1.0, 0.5, 2.0], [4.0, 1.0, 1.0, 1.0]), "not stable"),
    ("stable_plant_signs_differ", ([1.0], [1.0, 0.0, 1.0]), "real part 0"),
    ("stable_plant_signs_differ", ([1.0, 2.0], [1.0, 3.0, 2.0]), "both signs are +"),
    ("stable_plant_signs_differ", (np.poly([1.0, 2.0]), np.poly([-1.0, -2.0, -3.0])), "odd number of zeros"),
    ("stable_plant_signs_differ", ([1.0, 0.0], [1.0, 1.0]), "zero at s = 0"),
    ("stable_plant_signs_differ", ([1.0, -1.0, 0.0], [1.0, 1.0]), "improper"),
    ("stable_plant_signs_differ", ([0.0], [1.0, 1.0]), "zero polynomial"),
    ("stable_plant_signs_differ", ([1.0], [2.0]), "degree at least 1"),
]


def test_the_notebook_registers_five_exercises_from_recall_to_transfer():
    registered = ml.exercises.exercises("01")
    assert [e.name for e in registered] == NAMES
    assert {e.level for e in registered} == {"recall", "apply", "analyse", "transfer"}
    assert all(e.notebook == "01_high_frequency_gain" and e.prompt and e.hint for e in registered)


@pytest.mark.parametrize("name", NAMES)
def test_right_answers_are_accepted(name):
    for answer in RIGHT[name]:
        verdict = ml.exercises.check(name, answer)
        assert verdict.correct is True, f"{name}: {answer!r} was rejected: {verdict.message}"
        assert verdict.message


@pytest.mark.parametrize("name, answer, words", WRONG, ids=[f"{w[0]}-{i}" for i, w in enumerate(WRONG)])
def test_wrong_answers_say_what_is_wrong(name, answer, words):
    verdict = ml.exercises.check(name, answer)
    assert verdict.correct is False
    assert words.lower() in verdict.message.lower(), verdict.message


def test_no_message_begins_with_a_symbol_the_capital_letter_changes():
    # check() capitalises a message's first letter: a message that began with k_p, a, b or y would read K_p, A, ...
    answers = [(name, answer) for name in NAMES for answer in RIGHT[name]] + [(w[0], w[1]) for w in WRONG]
    for name, answer in answers:
        message = ml.exercises.check(name, answer).message
        assert not re.match(r"(K_p|A |B |Y[(^])", message), f"{name}: {message}"


def test_the_worked_solutions_are_the_modules_functions_and_compute_the_answer():
    for exercise in ml.exercises.exercises("01"):
        assert exercise.solution is getattr(ex01, f"solve_{exercise.name}"), exercise.name
        shown = ml.exercises.solution(exercise.name)
        assert shown.code.startswith(f"def solve_{exercise.name}()"), shown.code.splitlines()[0]
        assert shown.verdict.correct, f"{exercise.name}: {shown.verdict.message}"


def test_the_exercise_plants_are_what_the_prompts_say():
    # -3 (s - 1) / ((s + 2)(s^2 + 2 s + 5)), stable, DC gain +0.3
    np.testing.assert_allclose(ex01.FACTORED_NUM, [-3.0, 3.0])
    np.testing.assert_allclose(ex01.FACTORED_DEN, [1.0, 4.0, 9.0, 10.0])
    assert np.all(np.roots(ex01.FACTORED_DEN).real < 0)
    # the step exercise's plant is stable, so its DC gain is where the step response settles
    assert np.all(np.roots(ex01.STEP_DEN).real < 0)
    assert np.sign(np.polyval(ex01.STEP_NUM, 0) / np.polyval(ex01.STEP_DEN, 0)) == 1.0
    assert ml.high_frequency_gain(ex01.STEP_NUM, ex01.STEP_DEN) == -2.0


def test_the_checkers_follow_the_package():
    # the expected values come from the package, so a changed exercise plant changes the right answer
    a, b = ml.canonical_realization(ex01.ALL_POLE_NUM, ex01.ALL_POLE_DEN)
    assert ml.exercises.check("all_pole_realization", (a, b)).correct
    k_p = ml.high_frequency_gain(ex01.FACTORED_NUM, ex01.FACTORED_DEN)
    rho = ml.relative_degree(ex01.FACTORED_NUM, ex01.FACTORED_DEN)
    assert ml.exercises.check("kp_rho_factored", (k_p, rho)).correct


def test_the_notebooks_own_example_is_accepted_with_a_nudge_to_try_another():
    for answer in (([-1.0, 2.0], [1.0, 3.0, 2.0]), ([-2.0, 4.0], [2.0, 6.0, 4.0]), ([0.0, -1.0, 2.0], [1.0, 3.0, 2.0])):
        verdict = ml.exercises.check("stable_plant_signs_differ", answer)
        assert verdict.correct and "notebook's example" in verdict.message and "try another" in verdict.message, (
            verdict.message)
    verdict = ml.exercises.check("stable_plant_signs_differ", ([-1.0, 3.0], [1.0, 2.0, 1.0]))
    assert verdict.correct and "notebook's example" not in verdict.message


def test_the_numeric_checkers_accept_four_significant_digits_as_their_prompts_say():
    prompts = {e.name: e.prompt for e in ml.exercises.exercises("01")}
    for name in ("kp_rho_factored", "all_pole_realization"):
        assert "4 significant digits" in prompts[name], prompts[name]
    assert ml.exercises.check("kp_rho_factored", (-3.0 * (1 + 4e-4), 2)).correct
    assert not ml.exercises.check("kp_rho_factored", (-3.03, 2)).correct
    assert ml.exercises.check("all_pole_realization", ((4.0015, 5.002, 2.9988), -2.0008)).correct
    assert not ml.exercises.check("all_pole_realization", ((4.04, 5.0, 3.0), -2.0)).correct


def test_the_hint_does_not_give_the_answer_away():
    for exercise in ml.exercises.exercises("01"):
        example = exercise.hint.split("answer = ", 1)[-1].split(" (the format", 1)[0].rstrip(".")
        try:
            value = eval(example, {"np": np})
        except Exception:
            continue
        assert not ml.exercises.check(exercise.name, value).correct, f"{exercise.name}: the hint's example is right"


def test_an_unreadable_a_is_asked_for_in_its_own_order():
    # a is constant term first (a_1 multiplies x_1); the message must not say "highest power first", which is
    # the order of num and den
    message = ml.exercises.check("all_pole_realization", ([[4.0, 5.0], [3.0, 1.0]], -2.0)).message
    assert "constant term first" in message and "highest power first" not in message, message
    message = ml.exercises.check("stable_plant_signs_differ", ([[1.0, 2.0], [3.0, 4.0]], [1.0, 1.0])).message
    assert "highest power first" in message, message


def test_a_number_written_as_text_is_read_but_words_are_not():
    assert ml.exercises.check("kp_rho_factored", ("-3", "2")).correct
    for answer in (("minus three", 2), (-3.0, "two")):
        verdict = ml.exercises.check("kp_rho_factored", answer)
        assert verdict.correct is False and "must be a number" in verdict.message, verdict.message
    verdict = ml.exercises.check("step_initial_direction", ("sideways", 1, "up"))
    assert verdict.correct is False and "+1 (up) or -1 (down)" in verdict.message, verdict.message
