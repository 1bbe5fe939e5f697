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


# -- the worked solutions: what their explanations claim ------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES_10 + NAMES_11)
def test_worked_solution_is_offered_and_right(name):
    shown = ml.exercises.solution(name)
    assert shown.verdict.correct is True, shown.verdict.message
    assert shown.code.startswith(f"def solve_{name}("), "each solution is the function solve_<name> of its module"


def test_solution_claims_of_notebook_10():
    # exercise 2: the same e(t), but the weak plant's peak |u| is four times the strong one's
    weak, strong = ml.simulate(b_p=0.5, Gamma=[32, 32, 20]), ml.simulate()
    assert np.isclose(np.abs(weak.u).max(), 4 * np.abs(strong.u).max(), rtol=1e-6)
    assert np.abs(weak.e - strong.e).max() < 1e-9
    # exercise 3: V(0) = 0.2531 + 1.3263, lambda_min(P) = 0.1404, bound 4.74; the run's largest ||e|| is about 1.2
    bound = ml.exercises.solution("error_bound_from_V0").answer
    peak = np.linalg.norm(ml.simulate().e, axis=1).max()
    assert bound == pytest.approx(4.74, abs=0.01) and 1.1 < peak < 1.3
    loop = ml.ClosedLoop.from_spec()
    assert np.linalg.eigvalsh(loop.P)[0] == pytest.approx(0.1404, abs=1e-4)


def test_solution_claims_of_notebook_11():
    from mrac_lesson import excitation

    # exercise 3: the free direction, normalised, is about (-0.079, -0.705, 0.705) (up to sign)
    d = ml.exercises.solution("unpinned_direction").answer
    d = d / np.linalg.norm(d) * np.sign(d[2])
    assert np.allclose(d, [-0.0788, -0.7049, 0.7049], atol=1e-3)
    # exercise 4: r = 1 + 2 sin(2 pi 0.3 t) cuts the parameter error more than tenfold in 60 s, slower than two sines
    mixed = excitation.parameter_error_norm(ml.simulate(reference=lambda t: 1 + 2 * np.sin(2 * np.pi * 0.3 * t),
                                                        t_final=60))
    two = excitation.parameter_error_norm(ml.simulate(reference=excitation.sum_of_sines(2), t_final=60))
    assert mixed[-1] < mixed[0] / 10 and mixed[-1] > two[-1]


def test_more_typical_mistakes_are_named():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # a run that does not finish gives words, not a warning
        verdict = check("equivalent_gamma_scale", 1e6)
    assert verdict.correct is False and "does not finish" in verdict.message, verdict.message
    peak = np.linalg.norm(ml.simulate().e, axis=1).max()
    assert "own largest" in check("error_bound_from_V0", round(peak, 2)).message   # the run's peak, not the bound
    near = check("unpinned_direction", [0.0, -1.0, 1.0])                          # rounded: 4.5 degrees off
    assert near.correct is False and "close, but" in near.message and "degrees" in near.message, near.message
    far = check("unpinned_direction", [1.0, 0.0, 1.0])
    assert "degrees off" in far.message and "cosine" not in far.message, far.message
