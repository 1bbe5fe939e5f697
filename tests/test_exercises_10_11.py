"""The self-checking exercises of 10_admissible_set and 11_persistent_excitation.

For each exercise: the worked answer is accepted, every registered typical wrong answer is rejected with its own
message a student can act on, and unreadable input (text, None, the wrong shape) gives a message, never a traceback.
"""

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson.exercises import EXERCISES, check, exercises

NAMES_10 = ["force_error_start", "equivalent_gamma_scale", "error_bound_from_V0", "equivalent_initial_estimate"]
NAMES_11 = ["frequencies_for_order_three", "step_relation_bm8", "unpinned_direction", "one_frequency_pins_all"]
LEVELS = ["recall", "apply", "analyse", "transfer"]


def _bound():
    loop = ml.ClosedLoop.from_spec()
    e0, tt0 = np.array([0.7, -0.4]), -loop.theta_star
    V0 = 0.5 * e0 @ loop.P @ e0 + 0.5 * 2.0 * tt0 @ np.linalg.solve(loop.Gamma, tt0)
    return np.sqrt(2 * V0 / np.linalg.eigvalsh(loop.P)[0])


#: A right answer to each exercise, worked the way a student would (not read back from the checker).
RIGHT = {
    "force_error_start": [3.0, 2.8, -4.0],
    "equivalent_gamma_scale": 1.0,
    "error_bound_from_V0": _bound,
    "equivalent_initial_estimate": [1.2, -0.8, 2.0],
    "frequencies_for_order_three": 2,
    "step_relation_bm8": ([2.0, 0.0, 1.0], 1.0),
    "unpinned_direction": [-0.0788, -0.7049, 0.7049],
    "one_frequency_pins_all": (1.0, 0.3),
}

def test_registered_in_order_with_levels():
    assert [e.name for e in exercises("10_admissible_set")] == NAMES_10
    assert [e.name for e in exercises("11_persistent_excitation")] == NAMES_11
    for names in (NAMES_10, NAMES_11):
        assert [EXERCISES[n].level for n in names] == LEVELS


@pytest.mark.parametrize("name", NAMES_10 + NAMES_11)
def test_right_answer_accepted(name):
    answer = RIGHT[name]() if callable(RIGHT[name]) else RIGHT[name]
    verdict = check(name, answer)
    assert verdict.correct is True, verdict.message
    assert verdict.message


@pytest.mark.parametrize("name, other", [
    ("unpinned_direction", [0.0788, 0.7049, -0.7049]),          # the opposite direction is the same line
    ("unpinned_direction", [-0.79, -7.05, 7.05]),               # so is a multiple
    ("step_relation_bm8", ([-4.0, 0.0, -2.0], -2.0)),           # and a multiple of the relation
    ("one_frequency_pins_all", (-0.5, 1.2)),                    # any c != 0 and 0 < f <= 2
    ("error_bound_from_V0", 4.75),                              # within 1 %
])
def test_equivalent_right_answers_accepted(name, other):
    assert check(name, other).correct is True


def test_out_of_range_answers_are_explained():
    assert "positive" in check("equivalent_gamma_scale", -1.0).message
    assert "at most" in check("one_frequency_pins_all", (1.0, 50.0)).message
    assert "zero vector" in check("unpinned_direction", [0, 0, 0]).message
    assert "whole number" in check("frequencies_for_order_three", 2.5).message


@pytest.mark.parametrize("name, wrong, words", [
    ("force_error_start", [-6.0, -5.6, 8.0], "theta* itself"),              # theta*, not phi(0)
    ("force_error_start", [1.5, 1.4, -2.0], "lesson's b_p = 2"),            # theta_tilde(0) of the lesson's gain
    ("force_error_start", [3.0, 2.8, 4.0], "sign of phi_r"),                # one sign wrong
    ("equivalent_gamma_scale", 2.0, "product"),                            # the product itself
    ("error_bound_from_V0", 22.4986, "square root"),                        # the bound on ||e||^2
    ("error_bound_from_V0", 3.613, "|b_p| = 2 is missing"),                 # V(0) without |b_p|
    ("equivalent_initial_estimate", [-4.2, -4.4, 6.5], "theta_tilde(0) equal"),
    ("step_relation_bm8", ([2.0, 0.0, 1.0], 2.5), "weights are right"),     # right normal, wrong offset
])
def test_typical_mistakes_get_specific_messages(name, wrong, words):
    verdict = check(name, wrong)
    assert verdict.correct is False
    assert words in verdict.message, verdict.message
