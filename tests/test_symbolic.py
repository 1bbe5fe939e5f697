"""The sympy derivations (mrac_lesson/environments/symbolic.py): the error model and V_dot for canonical plants of order 1-4 with
symbolic coefficients, the mixed term's factor against the package's, exact P and theta*, and the lambdified
right-hand side against the compiled one."""

import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import mrac_lesson as ml
from mrac_lesson import symbolic
from mrac_lesson.environments.cross_check import rhs_check
from conftest import LESSON_P, LESSON_THETA_STAR

ORDERS = (1, 2, 3, 4)


@pytest.mark.parametrize("n", ORDERS)
def test_the_error_model_is_derived_for_every_order(n):
    model = symbolic.error_model(n)
    assert model.residual == sp.zeros(n, 1), f"order {n}: e_dot - (A_m e + b_p b0 theta~^T omega) = {model.residual}"
    s = model.symbols
    expected = [(s.a_p[i] - s.a_m[i]) / s.b_p for i in range(n)] + [s.b_m / s.b_p]
    assert all(sp.simplify(got - want) == 0 for got, want in zip(model.theta_star, expected)), model.theta_star


def test_the_error_model_check_can_fail():
    model = symbolic.error_model(2)
    s = model.symbols
    wrong = symbolic.ErrorModel(s, model.theta_star, model.derived,
                                s.A_m * s.e + sp.Abs(s.b_p) * s.b0 * (s.theta_tilde.T * model.omega)[0], model.omega)
    assert wrong.residual != sp.zeros(2, 1), "|b_p| in place of b_p should leave a residual"


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("gain_sign", [1, -1])
def test_the_right_sign_cancels_the_mixed_term_exactly(n, gain_sign):
    rate = symbolic.lyapunov_rate(n, gain_sign, "right")
    assert rate.s_hat == gain_sign, "sympy should evaluate sgn b_p from the declaration"
    assert rate.mixed == 0 and rate.coefficient == 0, f"order {n}, b_p sign {gain_sign}: mixed = {rate.mixed}"
    assert sp.expand(rate.V_dot - rate.dissipation) == 0
    assert rate.dissipation != 0 and rate.V_dot != 0


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("gain_sign", [1, -1])
def test_the_wrong_sign_leaves_2_b_p_sigma_e_theta_tilde_omega(n, gain_sign):
    rate = symbolic.lyapunov_rate(n, gain_sign, "wrong")
    b_p = rate.symbols.b_p
    assert rate.s_hat == -gain_sign
    assert rate.coefficient == 2 * b_p, f"order {n}: the factor is {rate.coefficient}, not 2 b_p"
    assert rate.remainder == 0, "V_dot - dissipation should be exactly the factor times sigma_e theta~^T omega"
    assert sp.expand(rate.mixed - 2 * b_p * rate.sigma_e * rate.regressor_term) == 0


def test_the_factor_with_a_general_sign_is_the_packages_formula():
    s_hat = sp.Symbol("s_hat", real=True)
    rate = symbolic.lyapunov_rate(2, None, s_hat)
    b_p = rate.symbols.b_p
    assert sp.simplify(rate.coefficient - (b_p - sp.Abs(b_p) * s_hat)) == 0, rate.coefficient
    assert rate.remainder == 0


@pytest.mark.parametrize("n", [1, 2])
def test_a_full_symmetric_gamma_cancels_too(n):
    right = symbolic.lyapunov_rate(n, 1, "right", full_gamma=True)
    wrong = symbolic.lyapunov_rate(n, 1, "wrong", full_gamma=True)
    assert right.Gamma != right.Gamma.T or right.Gamma[0, 1] != 0, "Gamma should be a full symmetric matrix"
    assert right.mixed == 0
    assert wrong.coefficient == 2 * wrong.symbols.b_p and wrong.remainder == 0


def test_the_symbolic_mixed_term_is_the_packages_along_the_wrong_sign_run(wrong_sign_run):
    """The derived term, evaluated with the run's numbers, equals res.mixed_term (the package's own factor)."""
    res = wrong_sign_run
    derived = symbolic.mixed_term_along(res)
    size = np.abs(res.mixed_term) + 1e-12
    assert np.all(np.abs(derived - res.mixed_term) <= 1e-9 * size), np.abs(derived - res.mixed_term).max()
    assert np.abs(res.mixed_term).max() > 1.0, "the comparison needs a term that is not zero"


def test_the_symbolic_mixed_term_for_a_negative_gain_and_the_right_sign():
    wrong = ml.simulate(b_p=-2.0, sign_b=1.0, t_final=1.0)
    np.testing.assert_allclose(symbolic.mixed_term_along(wrong), wrong.mixed_term, rtol=1e-9, atol=1e-12)
    assert np.abs(wrong.mixed_term).max() > 1.0
    right = ml.simulate(b_p=-2.0, sign_b=-1.0, t_final=1.0)
    assert np.all(symbolic.mixed_term_along(right) == 0)
    with pytest.raises(ml.MRACInputError) as info:
        symbolic.mixed_term_along(ml.simulate(Gamma=[[8, 1, 0], [1, 8, 0], [0, 0, 5]], t_final=0.1))
    assert info.value.parameter == "Gamma"


def test_the_lessons_P_in_exact_rationals():
    P = symbolic.lyapunov_matrix((4, 4))
    assert P == sp.Matrix([[sp.Rational(9, 8), sp.Rational(1, 8)], [sp.Rational(1, 8), sp.Rational(5, 32)]])
    A_m = symbolic.companion((4, 4))
    assert A_m.T * P + P * A_m == -sp.eye(2)
    np.testing.assert_allclose(np.array(P, dtype=float), LESSON_P, rtol=0, atol=0)
    np.testing.assert_allclose(ml.lyapunov_matrix(ml.companion_matrix((4, 4))), np.array(P, dtype=float), atol=1e-15)


def test_exact_P_of_order_three_and_a_weighted_Q():
    Q = np.diag([1.0, 2.0, 0.5])
    P = symbolic.lyapunov_matrix((6, 11, 6), Q)
    A_m = symbolic.companion((6, 11, 6))
    assert A_m.T * P + P * A_m == -sp.diag(1, 2, sp.Rational(1, 2)) and P.is_positive_definite
    np.testing.assert_allclose(np.array(P, dtype=float), ml.lyapunov_matrix(ml.companion_matrix((6, 11, 6)), Q),
                               rtol=1e-12)


def test_the_matching_parameters_of_the_example():
    theta_star, s = symbolic.matching_parameters(2)
    values = {s.a_p[0]: 1, s.a_p[1]: sp.Rational(6, 5), s.a_m[0]: 4, s.a_m[1]: 4, s.b_p: 2, s.b_m: 4}
    exact = list(theta_star.subs(values))
    assert exact == [sp.Rational(-3, 2), sp.Rational(-7, 5), 2]
    np.testing.assert_allclose([float(v) for v in exact], LESSON_THETA_STAR, atol=1e-15)
    np.testing.assert_allclose(ml.ClosedLoop.from_spec().theta_star, [float(v) for v in exact], atol=1e-14)


@pytest.mark.parametrize("changes", [
    {}, dict(sign_b=-1.0),
    dict(a_p=(0.5,), a_m=(3.0,), b_m=3.0, b_p=-0.7, sign_b=-1.0, Gamma=2.5),
    dict(a_p=(-1.0, 2.0, 1.0), a_m=(6.0, 11.0, 6.0), b_m=6.0, Gamma=[[4, 1, 0, 0], [1, 4, 0, 0], [0, 0, 3, 0],
                                                                      [0, 0, 0, 2]], Q=[1.0, 2.0, 0.5]),
    dict(a_p=(1.0, 0.0, 2.0, 1.0), a_m=(1.0, 4.0, 6.0, 4.0), b_m=1.0, b_p=3.0),
])
def test_the_lambdified_rhs_is_the_compiled_one(changes):
    # the package's own comparison at random states (cross_check.rhs_check, the row notebook 09 shows)
    row = rhs_check(ml.LESSON_EXAMPLE.replace(**changes), samples=50, seed=1)
    assert row.passed and row.samples == 50 and row.max_deviation <= 1e-12 * row.scale, row


def test_the_lambdified_rhs_sees_a_wrong_sign():
    spec = ml.LESSON_EXAMPLE
    z, r = np.array([0.3, -0.2, 0.1, 0.4, 0.5, -0.6, 0.7]), 1.0
    right, wrong = symbolic.rhs_function(spec)(z, r), symbolic.rhs_function(spec.replace(sign_b=-1))(z, r)
    np.testing.assert_allclose(right[:4], wrong[:4], atol=0)
    np.testing.assert_allclose(right[4:], -wrong[4:], atol=0)
    assert np.abs(right[4:]).max() > 0.01


def test_bad_input_names_the_parameter():
    with pytest.raises(ml.MRACInputError) as info:
        symbolic.lyapunov_rate(2, gain_sign=2)
    assert info.value.parameter == "gain_sign"
    with pytest.raises(ml.MRACInputError) as info:
        symbolic.lyapunov_rate(2, 1, "maybe")
    assert info.value.parameter == "s_hat"
    with pytest.raises(ml.MRACInputError) as info:
        symbolic.lyapunov_matrix((-1.0, 1.0))
    assert info.value.parameter == "a_m" and "Hurwitz" in str(info.value)
    with pytest.raises(ml.MRACInputError):
        symbolic.exact(float("nan"))
    with pytest.raises(ml.MRACInputError) as info:
        symbolic.matching_parameters(0)
    assert info.value.parameter == "n"


def test_import_mrac_lesson_imports_neither_sympy_nor_control():
    code = ("import sys, mrac_lesson, mrac_lesson.exercises, mrac_lesson.widgets.diagram, mrac_lesson.environments.cross_check; "
            "print('sympy' in sys.modules, 'control' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"], out.stdout
