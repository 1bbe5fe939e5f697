"""The self-checking exercises of 12_beyond_the_theorem.

For each exercise: the worked answer is accepted, every registered typical wrong answer is rejected with a message a
student can act on (each wrong answer with its own, specific message where the mistake can be told), and unreadable
input (text, None, the wrong shape, nan, a function that raises) gives a message, never a traceback.
"""

import pytest

from mrac_lesson.exercises import EXERCISES, check, exercises
from mrac_lesson.exercises import ex12_beyond_the_theorem as ex12
from conftest import assert_wrong_answers_named

NAMES = ["disturbance_extra_term", "windup_rate", "slower_lag_boundary", "leakage_term"]

#: A right answer to each exercise, worked the way a student would (not read back from the checker).
RIGHT = {
    "disturbance_extra_term": -2.0 * (0.2 / 8) * 0.3,
    "windup_rate": -1.0 * 5.0 * 1.0 * ((0.8 - 1.0) / 8),
    "slower_lag_boundary": 0.8 / 0.4,
    "leakage_term": lambda theta_tilde, theta_hat, theta_bar, sigma_l, b_p: (
        -sigma_l * abs(b_p) * theta_tilde @ (theta_hat - theta_bar)),
}

#: The words each typical wrong answer's message must contain (the mistake named, not just "wrong").
WRONG_MESSAGES = {
    "disturbance_extra_term": ["the sign is not", "left out b_p", "2 b_p", "cancels only the mixed term"],
    "windup_rate": ["sign is off", "theta_x1", "e_1"],
    "slower_lag_boundary": ["DOWN", "tau_a = 0.2", "too small"],
    "leakage_term": ["sign is off", "sign is off", "section 2b's term", "theta_bar = theta*", "four arguments",
                     "function"],
}

UNREADABLE = ["banana", None, [1.0, 2.0], {"x": 1}, float("nan"), True]


def test_registered_in_order_with_levels():
    assert [e.name for e in exercises("12_beyond_the_theorem")] == NAMES
    assert [EXERCISES[n].level for n in NAMES] == ["recall", "apply", "analyse", "transfer"]


@pytest.mark.parametrize("name", NAMES)
def test_right_answer_accepted(name):
    verdict = check(name, RIGHT[name])
    assert verdict.correct is True, verdict.message


@pytest.mark.parametrize("name", NAMES)
def test_each_wrong_answer_gets_its_own_message(name):
    assert_wrong_answers_named(name, WRONG_MESSAGES[name])


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("answer", UNREADABLE, ids=repr)
def test_unreadable_answers_get_words(name, answer):
    verdict = check(name, answer)
    assert verdict.correct is False and verdict.message and "Traceback" not in verdict.message


def test_checkers_use_package_numbers():
    # the recall answer is the package's diagnostics at the prompt's state; the windup slope is measured
    assert ex12.disturbance_extra_term() == pytest.approx(-0.015, rel=1e-9)
    assert ex12.windup_rate() == pytest.approx(0.125, rel=0.01)
    # the lag boundary of the slower actuator is below the faster one's (the point of the exercise)
    assert ex12.lag_boundary(0.4) < ex12.lag_boundary(0.2) < ex12.lag_boundary(0.1)


def test_tolerances_are_what_the_prompts_say():
    right = ex12.lag_boundary()
    assert check("slower_lag_boundary", right * 1.18).correct
    assert not check("slower_lag_boundary", right * 1.25).correct
    assert check("windup_rate", ex12.windup_rate() * 1.04).correct
    assert not check("windup_rate", ex12.windup_rate() * 1.1).correct
    assert not check("slower_lag_boundary", -2.0).correct


def test_leakage_function_that_raises_or_returns_a_vector_gets_words():
    def broken(theta_tilde, theta_hat, sigma_l, b_p):
        raise RuntimeError("oops")

    for answer in (broken, lambda tt, th, tb, s, b: -s * abs(b) * tt * (th - tb), lambda tt, th, tb, s, b: None):
        verdict = check("leakage_term", answer)
        assert verdict.correct is False and verdict.message


# -- the worked solutions: what their explanations claim ------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_worked_solution_is_offered_and_right(name):
    from mrac_lesson.exercises import solution

    shown = solution(name)
    assert shown.verdict.correct is True, shown.verdict.message
    assert shown.code.startswith(f"def solve_{name}("), "each solution is the function solve_<name> of its module"


def test_solution_claims_of_notebook_12():
    # exercise 3: the rule of thumb gives 2, the bisection about 2.3 (within the exercise's 20 %)
    assert ex12.lag_boundary(0.4) == pytest.approx(2.3, abs=0.1)
    assert abs(ex12.solve_slower_lag_boundary() / ex12.lag_boundary(0.4) - 1) <= ex12.LAG_TOLERANCE
    # exercise 2: theta_x1 winds up at 8 * 0.8 * 0.025 = 0.16 per second while theta_r climbs at 0.125
    import numpy as np
    import mrac_lesson as ml

    res = ml.simulate(u_max=0.4, t_final=20.0)
    window = (res.t >= 12.0) & (res.t <= 20.0)
    slope_x1 = np.polyfit(res.t[window], res.theta[window, 0], 1)[0]
    assert slope_x1 == pytest.approx(0.16, rel=0.05)


def test_more_typical_mistakes_are_named():
    assert "you multiplied" in check("slower_lag_boundary", 0.8 * 0.4).message          # 0.8 x tau_a
    assert "divide it by tau_a" in check("slower_lag_boundary", 0.8).message           # the product itself
    assert "sigma_e alone" in check("disturbance_extra_term", 0.025).message
    verdict = check("leakage_term", lambda theta_tilde, theta_hat: 0.0)                 # two arguments, not five
    assert verdict.correct is False and "stopped with an error" in verdict.message, verdict.message
    plus = lambda tt, th, tb, s, b: -s * abs(b) * tt @ (th + tb)                       # the prior's sign slipped
    assert "not theta_hat + theta_bar" in check("leakage_term", plus).message
    both_hat = lambda tt, th, tb, s, b: -s * abs(b) * (th - tb) @ (th - tb)            # theta_tilde replaced too
    assert "one factor is theta_tilde" in check("leakage_term", both_hat).message


def test_the_leak_towards_zero_is_the_prior_at_zero():
    # section 2b's term (leakage_term of a result) is the exercise's answer with theta_bar = 0
    import numpy as np
    import mrac_lesson as ml

    leak = ex12.solve_leakage_term()
    hum = lambda t: 0.3 * np.sin(2 * np.pi * 0.3 * t)
    res = ml.simulate(disturbance=hum, sigma_mod=0.01, t_final=5.0)
    k = res.t.size // 2
    assert leak(res.theta_tilde[k], res.theta[k], np.zeros(3), 0.01, res.spec.b_p) == pytest.approx(
        res.leakage_term[k], rel=1e-12)
