"""The exercises of 06_problems and 07_engineering_checks: right answers accepted, typical wrong ones rejected
with a message a student can act on, unreadable answers answered in words (never a traceback)."""

import numpy as np
import pytest
import sympy as sp

import mrac_lesson as ml
from mrac_lesson.exercises import check, exercises

a, a_m, b_p, b_m = sp.symbols("a a_m b_p b_m", real=True)

#: A right answer to every exercise of the two notebooks (worked out by hand, see the notebooks' solutions).
RIGHT = {
    "p3_mixed_coefficient": -6.0,
    "p1_theta_star_numbers": [4.0, 7.0, -8.0],
    "p4_lyapunov_P": [[1.25, 0.25], [0.25, 0.25]],
    "p5_pinned_sum": 0.25,
    "p1_first_order_symbolic": ((a - a_m) / b_p, b_m / b_p),
    "bench_reversed_sensor": -1,
    "bench_leading_term": 2.5e-4,
    "trip_time_tight_monitor": 0.774,
    "weakest_actuator": 0.2,
    "frozen_loop_eigenvalues": [0.8 + 1.34907376j, 0.8 - 1.34907376j],
    "bench_third_order": -0.5 * 0.2 * 0.1 ** 3 / 6,
}

def names(notebook):
    return [e.name for e in exercises(notebook)]


def test_each_notebook_has_at_least_four_graded_exercises():
    for notebook in ("06_problems", "07_engineering_checks"):
        mine = exercises(notebook)
        assert len(mine) >= 4, notebook
        levels = {e.level for e in mine}
        assert {"recall", "apply", "analyse", "transfer"} <= levels, (notebook, levels)
    assert set(RIGHT) == set(names("06_problems")) | set(names("07_engineering_checks"))


@pytest.mark.parametrize("name", sorted(RIGHT))
def test_right_answer_is_accepted(name):
    verdict = check(name, RIGHT[name])
    assert verdict.correct is True, verdict.message
    assert verdict.message and "could not be checked" not in verdict.message


def test_the_sign_mistakes_are_named():
    assert "|b_p|" in check("p1_theta_star_numbers", [-4.0, -7.0, 8.0]).message
    assert "wrong sign" in check("p1_theta_star_numbers", [-4.0, -7.0, -8.0]).message
    assert "|b_p|" in check("p1_first_order_symbolic", ((a - a_m) / sp.Abs(b_p), b_m / sp.Abs(b_p))).message
    assert "wrong sign" in check("p1_first_order_symbolic", ((a_m - a) / b_p, b_m / b_p)).message
    assert "transposed" in check("p4_lyapunov_P", [[1.0, -0.5], [-0.5, 0.5]]).message
    assert "symmetric" in check("p4_lyapunov_P", [[1.25, 0.25], [0.0, 0.25]]).message
    assert "documented" in check("bench_reversed_sensor", 1).message
    assert "t^1" in check("bench_leading_term", 0.01).message
    assert "2!" in check("bench_leading_term", 5e-4).message
    assert "simulation itself stops" in check("trip_time_tight_monitor", 1.436).message
    assert "before the rewiring" in check("frozen_loop_eigenvalues", [-4.11187121, 0.11187121]).message


def test_the_precision_stated_in_the_tasks():
    """frozen_loop_eigenvalues asks for 2 decimals, trip_time_tight_monitor for the millisecond."""
    assert check("frozen_loop_eigenvalues", [0.80 + 1.35j, 0.80 - 1.35j]).correct, "0.80 +- 1.35j is right to 2 decimals"
    assert "before the rewiring" in check("frozen_loop_eigenvalues", [-4.11, 0.11]).message
    from mrac_lesson.exercises.ex07_engineering_checks import _run_gains
    unrounded = ml.monitoring.fixed_gain_eigenvalues((1.0, 1.2), -2.0, _run_gains())
    verdict = check("frozen_loop_eigenvalues", unrounded)
    assert not verdict.correct and "unrounded" in verdict.message
    assert check("trip_time_tight_monitor", 0.774).correct
    assert "3 decimals" in check("trip_time_tight_monitor", 0.77).message


def test_symbolic_answer_is_read_whatever_the_readers_symbols():
    """Symbols declared with other assumptions, or text, are matched by name; foreign symbols are named."""
    a2, am2, bp2, bm2 = sp.symbols("a a_m b_p b_m")
    assert check("p1_first_order_symbolic", ((a2 - am2) / bp2, bm2 / bp2)).correct
    assert check("p1_first_order_symbolic", ("(a - a_m)/b_p", "b_m/b_p")).correct
    assert check("p1_first_order_symbolic", ((a - a_m) * b_p ** -1, b_m * (1 / b_p))).correct
    verdict = check("p1_first_order_symbolic", ((a - sp.Symbol("k")) / b_p, b_m / b_p))
    assert verdict.correct is False and "k" in verdict.message
    assert check("p1_first_order_symbolic", ((a - a_m) / b_p,)).correct is False


def test_checkers_use_the_package_values():
    """The references move with the package: theta*, P, the bench record, the monitor's trip."""
    assert np.allclose(RIGHT["p1_theta_star_numbers"], ml.matching_parameters(
        ml.companion_matrix((2.0, 0.5)), -0.5, ml.companion_matrix((4.0, 4.0)), 4.0))
    assert np.allclose(RIGHT["p4_lyapunov_P"], ml.lyapunov_matrix(ml.companion_matrix((2.0, 3.0))))
    run = ml.simulate(sign_b=-1)
    assert ml.monitoring.Monitor(e_max=1.5).check(run).t_trip == pytest.approx(RIGHT["trip_time_tight_monitor"])
    loop = ml.ClosedLoop.from_spec(b_p=4.0)
    assert loop.theta_star[0] + loop.theta_star[2] == pytest.approx(RIGHT["p5_pinned_sum"])
