"""The self-checking exercises of 04_wrong_sign and 05_second_order_example.

For each exercise: the worked answer is accepted, every registered typical wrong answer is rejected with a message a
student can act on, and unreadable input (text, None, the wrong shape) gives a message, never a traceback.
"""

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson.exercises import EXERCISES, check, exercises

NAMES_04 = ["wrong_sign_coefficient", "v_dot_sign", "mirror_symmetry", "blow_up_time"]
NAMES_05 = ["csv_final_estimate", "steady_state_sum", "pinned_sum_larger_step", "new_example_design"]
LEVELS = ["recall", "apply", "analyse", "transfer"]

#: A right answer to each exercise, worked the way a student would (not read back from the checker).
RIGHT = {
    "wrong_sign_coefficient": [b_p - abs(b_p) * s_hat for b_p, s_hat in ((2, 1), (2, -1), (-2, 1), (-2, -1))],
    "v_dot_sign": +1,
    "mirror_symmetry": lambda theta_hat: -theta_hat,
    "blow_up_time": 1.436 / np.sqrt(4),
    "csv_final_estimate": [0.11074689, -0.47507955, 0.38924899],
    "steady_state_sum": 1.0 / 2.0,
    "pinned_sum_larger_step": (2.0 / 2.0) / 2.0,
    "new_example_design": ([0.75, 2.0, -1.0], [[5 / 4, 1 / 4], [1 / 4, 1 / 4]]),
}

def test_registered_in_order_with_levels():
    assert [e.name for e in exercises("04_wrong_sign")] == NAMES_04
    assert [e.name for e in exercises("05_second_order_example")] == NAMES_05
    for names in (NAMES_04, NAMES_05):
        assert [EXERCISES[n].level for n in names] == LEVELS


@pytest.mark.parametrize("name", NAMES_04 + NAMES_05)
def test_right_answer_accepted(name):
    verdict = check(name, RIGHT[name])
    assert verdict.correct is True, verdict.message
    assert verdict.message


def test_coefficient_messages():
    assert "where the signed b_p belongs" in check("wrong_sign_coefficient", (0, 4, 4, 0)).message
    assert "only the right sign cancels" in check("wrong_sign_coefficient", (0, 0, 0, 0)).message.lower()
    assert "minus sign" in check("wrong_sign_coefficient", (4, 0, 0, -4)).message
    assert "(-2, -1) is not right" in check("wrong_sign_coefficient", (0, 4, -4, 1)).message
    assert check("wrong_sign_coefficient", [[0], [4], [-4], [0]]).correct, "a column is read as the four numbers"
    assert "4 numbers" in check("wrong_sign_coefficient", -6).message, "the one-case answer of 06 is told the form"
    assert "not the text" in check("wrong_sign_coefficient", "0, 4, -4, 0").message
    for answer in (True, (0, 4, -4, 0), (0, 4, 4, 0)):
        assert "s_b" not in check("wrong_sign_coefficient", answer).message, "the implemented sign is s_hat, not s_b"


def test_coefficient_is_computed_from_a_simulation():
    from mrac_lesson.exercises.ex04_wrong_sign import mixed_coefficient

    from mrac_lesson.exercises.ex04_wrong_sign import coefficient_cases

    assert np.allclose(coefficient_cases(), [0, 4, -4, 0], atol=1e-9)
    assert mixed_coefficient(-3.0, 1.0) == pytest.approx(-6.0, rel=1e-9)
    assert mixed_coefficient(2.0, -1.0) == pytest.approx(4.0, rel=1e-9)
    assert mixed_coefficient(2.0, 1.0) == pytest.approx(0.0, abs=1e-12)


def test_v_dot_sign_words_and_values():
    from mrac_lesson.exercises.ex04_wrong_sign import v_dot_at_state

    v_dot, dissipation, mixed = v_dot_at_state()
    assert (v_dot, dissipation, mixed) == pytest.approx((0.09, -0.02, 0.11), abs=1e-12)
    assert check("v_dot_sign", "positive").correct
    assert check("v_dot_sign", 0.09).correct
    assert not check("v_dot_sign", "negative").correct
    assert "only the dissipation" in check("v_dot_sign", -0.02).message
    assert "sign is right" in check("v_dot_sign", 0.11).message


def test_mirror_accepts_a_row_function_and_final_numbers():
    assert check("mirror_symmetry", lambda th: np.array([-th[0], -th[1], -th[2]])).correct
    assert check("mirror_symmetry", [-0.11074689, 0.47507955, -0.38924899]).correct
    assert check("mirror_symmetry", [-0.111, 0.475, -0.389]).correct, "3 decimals, as the task asks, are accepted"
    assert not check("mirror_symmetry", [-0.11, 0.48, -0.39]).correct, "2 decimals are too coarse"
    assert "returned None" in check("mirror_symmetry", lambda th: None).message
    assert "unchanged" in check("mirror_symmetry", lambda th: th).message
    assert "lesson's own" in check("mirror_symmetry", [0.11074689, -0.47507955, 0.38924899]).message


def test_mirror_premise_holds():
    from mrac_lesson.exercises.ex04_wrong_sign import mirror_runs

    lesson, mirrored = mirror_runs()
    assert np.array_equal(lesson.x, mirrored.x)
    assert np.array_equal(mirrored.theta, -lesson.theta)


def test_blow_up_messages():
    assert "1/Gamma" in check("blow_up_time", 1.436 / 4).message
    assert "not earlier" in check("blow_up_time", 1.436).message
    assert "lesson" not in check("blow_up_time", 1.436).message, "the lesson states no escape time"
    assert not check("blow_up_time", -1).correct
    slip = check("blow_up_time", 760)
    assert not slip.correct and "milliseconds" in slip.message and "0.76 s" in slip.message, slip.message


def test_blow_up_estimate_and_simulation_agree_as_the_solution_says():
    from mrac_lesson.exercises.ex04_wrong_sign import blow_up_times

    base, faster = blow_up_times()
    assert base == pytest.approx(1.436, abs=1e-9), "the wrong-sign run (lesson's Gamma) leaves the bound at 1.436 s"
    assert 0.74 < faster < 0.78, f"the solution says the simulation gives about 0.76 s; got {faster}"
    assert abs(base / 2 - faster) < 0.1 * faster and abs(base / 4 - faster) > 0.1 * faster, (
        "the 1/sqrt(Gamma) estimate should be within 10 % and the 1/Gamma one not")


def test_csv_messages():
    assert "matching values" in check("csv_final_estimate", [-1.5, -1.4, 2.0]).message
    assert "first row" in check("csv_final_estimate", [0, 0, 0]).message
    res = ml.simulate()
    shifted = [res.e[-1, 0], res.e[-1, 1], res.theta[-1, 0]]
    assert "columns e1, e2, theta_x1" in check("csv_final_estimate", shifted).message
    assert check("csv_final_estimate", np.round(res.final_theta, 4)).correct, "4 decimals are enough (atol 5e-5)"
    assert "fields 7, 8, 9" in check("csv_final_estimate", [1.0, 2.0, 3.0]).message
    assert "too coarse" in check("csv_final_estimate", np.round(res.final_theta, 2)).message


def test_steady_sum_messages():
    assert "divide by b_p" in check("steady_state_sum", 1.0).message
    assert "theta_r*" in check("steady_state_sum", 2.0).message


def test_larger_step_messages_and_run():
    assert "Divide by the step" in check("pinned_sum_larger_step", 1.0).message
    assert "twice" in check("pinned_sum_larger_step", 0.25).message
    unit, larger = ml.simulate(), ml.simulate(ref_amplitude=2.0)
    assert larger.final_theta[0] + larger.final_theta[2] == pytest.approx(0.5, abs=1e-5), (
        "the solution says the larger step pins theta_x1 + theta_r = 0.5 too")
    assert np.abs(larger.final_theta - unit.final_theta).max() > 0.1, (
        "the solution says the larger step stops the estimates at another point of the plane")


def test_design_messages():
    P = [[1.25, 0.25], [0.25, 0.25]]
    assert "|b_p|" in check("new_example_design", ([-0.75, -2.0, 1.0], P)).message
    assert "lesson's P" in check("new_example_design", ([0.75, 2.0, -1.0], [[9 / 8, 1 / 8], [1 / 8, 5 / 32]])).message
    assert "transpose" in check("new_example_design", ([0.75, 2.0, -1.0], [[1.0, -0.5], [-0.5, 0.5]])).message
    assert "symmetric" in check("new_example_design", ([0.75, 2.0, -1.0], [[1.25, 0.25], [0.2, 0.25]])).message
    assert "diagonal is right" in check("new_example_design", ([0.75, 2.0, -1.0], [[1.25, 0.3], [0.3, 0.25]])).message
    assert check("new_example_design", {"theta_star": [0.75, 2, -1], "P": P}).correct
    assert "keys" in check("new_example_design", {"P": P}).message


def test_new_example_tracks_with_its_pinned_sum():
    new = ml.simulate(a_p=(0.5, -1), b_p=-2, sign_b=-1, a_m=(2, 3), b_m=2)
    assert new.success and new.final_error_norm < 1e-6, new.summary()
    assert new.final_theta[0] + new.final_theta[2] == pytest.approx(-0.25, abs=1e-3), (
        "the solution says the new loop pins theta_x1 + theta_r = a_1 / b_p = -0.25")


def test_design_is_computed_by_the_package():
    from mrac_lesson.exercises.ex05_second_order_example import new_example_design

    theta, P = new_example_design()
    A_m = ml.companion_matrix((2.0, 3.0))
    assert np.allclose(A_m.T @ P + P @ A_m, -np.eye(2))
    assert np.allclose(ml.companion_matrix((0.5, -1.0)) + (-2.0) * np.outer([0, 1], theta[:2]), A_m)
