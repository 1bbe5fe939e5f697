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
    "miswired_junction_sign": -1,
}

UNREADABLE = ["hello", None, {"x": 1}, [1, "two"], object(), float("nan")]


def test_the_notebook_has_four_graded_exercises():
    mine = exercises("09_five_environments")
    assert {e.name for e in mine} == set(RIGHT)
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
    assert "only" in check("wrong_sign_factor", "2*b_p*s_hat").message


def test_the_checkers_follow_the_package():
    """The references are computed, not stored: the factor from sympy, the tolerances from cross_check."""
    from mrac_lesson import cross_check

    assert check("environment_tolerances", {k: cross_check.TOLERANCES[k] for k in RIGHT["environment_tolerances"]})
    from mrac_lesson.exercises import ex09_five_environments as ex

    coefficient, b_p = ex._wrong_sign_factor()
    assert coefficient == 2 * b_p and b_p.is_negative
