"""The exercises of 09_five_environments: right answers accepted, typical wrong ones rejected with a message a
student can act on, unreadable answers answered in words (never a traceback)."""

import control as ct
import numpy as np
import pytest
import sympy as sp

from mrac_lesson.exercises import check, exercises

A_M = np.array([[0.0, 1.0], [-3.0, -4.0]])

#: A right answer to every exercise of the notebook (see the notebook's hidden solutions).
RIGHT = {
    "ct_lyap_P": ct.lyap(A_M.T, np.eye(2)),
    "environment_tolerances": {"plain script": 1e-12, "adaptive solver": 1e-6, "block diagram": 1e-6,
                               "symbolic": 1e-6},
    "wrong_sign_factor": 2 * sp.Symbol("b_p", negative=True),
    "rk4_step_limit": 0.027,
    "miswired_junction_sign": -1,
}

UNREADABLE = ["hello", None, {"x": 1}, [1, "two"], object(), float("nan")]


def test_the_notebook_has_five_graded_exercises():
    mine = exercises("09_five_environments")
    assert [e.name for e in mine] == ["ct_lyap_P", "environment_tolerances", "wrong_sign_factor", "rk4_step_limit",
                                      "miswired_junction_sign"]
    assert {e.level for e in mine} == {"recall", "apply", "analyse", "transfer"}


@pytest.mark.parametrize("name", sorted(RIGHT))
def test_right_answer_is_accepted(name):
    verdict = check(name, RIGHT[name])
    assert verdict.correct is True, verdict.message
    assert verdict.message and "could not be checked" not in verdict.message


def test_other_spellings_of_right_answers_are_accepted():
    assert check("ct_lyap_P", [[7 / 6, 1 / 6], [1 / 6, 1 / 6]]).correct
    assert check("wrong_sign_factor", "2*b_p").correct
    assert check("wrong_sign_factor", sp.Symbol("b_p") + sp.Symbol("b_p")).correct
    assert check("miswired_junction_sign", -1.0).correct
    assert check("miswired_junction_sign", "-1").correct, "a sign written as text is read"
    assert check("environment_tolerances", {"plain script": 1e-13, "adaptive solver": 1e-7, "block diagram": 1e-5,
                                            "symbolic": 1e-6, "compiled": 0}).correct


@pytest.mark.parametrize("name", sorted(RIGHT))
def test_unreadable_answers_get_a_message(name):
    for junk in UNREADABLE:
        verdict = check(name, junk)
        assert verdict.correct is False and verdict.message, (name, junk)
        assert "could not be checked" not in verdict.message, (name, junk, verdict.message)
    assert check(name, ...).correct is None


def test_the_mistakes_are_named():
    assert "ct.lyap(A_m, Q)" in check("ct_lyap_P", ct.lyap(A_M, np.eye(2))).message
    assert "+Q" in check("ct_lyap_P", ct.lyap(A_M.T, -np.eye(2))).message
    assert "|b_p|" in check("wrong_sign_factor", "2*Abs(b_p)").message
    assert "|b_p|" in check("wrong_sign_factor", "-2*b_p").message
    assert "right-sign" in check("wrong_sign_factor", 0).message
    assert "truncation" in check("environment_tolerances", {k: 1e-12 for k in RIGHT["environment_tolerances"]}).message
    assert "too loose" in check("environment_tolerances", {k: 1e-6 for k in RIGHT["environment_tolerances"]}).message
    assert "blows up" in check("miswired_junction_sign", 1).message
    assert "s_b" not in check("miswired_junction_sign", 1).message, "the implemented sign is s_hat, not s_b"
    assert "only" in check("wrong_sign_factor", "2*b_p*s_hat").message


def test_the_factor_is_one_expression_written_alone():
    """The factor's form is refused by 06's expression reader, in this exercise's words: one expression, no name."""
    assert "without a name and '='" in check("wrong_sign_factor", "c = 2*b_p").message
    assert "curly braces" in check("wrong_sign_factor", "{2*b_p}").message
    for several in ("2*b_p, 3", ("2*b_p",), ["2*b_p", "b_p"], sp.Matrix([2]), sp.ImmutableMatrix([2])):
        message = check("wrong_sign_factor", several).message
        assert message.startswith("give one sympy expression in b_p"), (several, message)
        assert "pair" not in message, (several, message)


def test_the_checkers_follow_the_package():
    """The references are computed, not stored: the factor from sympy, the tolerances from cross_check."""
    from mrac_lesson import cross_check

    assert check("environment_tolerances", {k: cross_check.TOLERANCES[k] for k in RIGHT["environment_tolerances"]})
    from mrac_lesson.exercises import ex09_five_environments as ex

    coefficient, b_p = ex._wrong_sign_factor()
    assert coefficient == 2 * b_p and b_p.is_negative


def test_step_limit_uses_status_and_h_rho():
    import mrac_lesson as ml
    from mrac_lesson.exercises.ex09_five_environments import step_limit, step_limit_run

    limit = step_limit()
    assert 0.02 < limit < 0.035
    assert step_limit_run(round(0.8 * limit, 6)).status == 0, "a step 20 % below the limit is trusted"
    assert step_limit_run(round(1.2 * limit, 6)).status == 2, "a step 20 % above the limit is not"
    lesson = ml.simulate()
    lesson_limit = lesson.dt * 0.5 / lesson.h_rho
    assert 3 < lesson_limit / limit < 6, "ten times Gamma shrinks the limit only four- to fivefold (the solution says)"
    assert "room to spare" in check("rk4_step_limit", 0.002).message
    assert "lesson's Gamma = diag(8, 8, 5)" in check("rk4_step_limit", 0.12).message, "the lesson-Gamma limit is named"
    assert "divided by ten" in check("rk4_step_limit", 0.0122).message, "the 1/Gamma scaling is named"
    assert "past the limit" in check("rk4_step_limit", 0.05).message
    assert "positive" in check("rk4_step_limit", 0).message
    slip = check("rk4_step_limit", 27)
    assert not slip.correct and "milliseconds" in slip.message and "0.027 s" in slip.message, slip.message


def test_the_hand_lyapunov_solution_is_ct_lyaps():
    assert np.allclose(RIGHT["ct_lyap_P"], [[7 / 6, 1 / 6], [1 / 6, 1 / 6]]), "the solution's hand P"
    from mrac_lesson import symbolic

    rate = symbolic.lyapunov_rate(3, gain_sign=-1, s_hat="wrong")
    assert rate.s_hat == 1 and rate.remainder == 0 and rate.coefficient == 2 * rate.symbols.b_p
