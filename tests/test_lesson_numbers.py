"""The lesson's example (section 7) reproduced to the digits its programs print."""

import math

import numpy as np
import pytest
from scipy import linalg

import mrac_lesson
from mrac_lesson import design, systems
from conftest import (LESSON_DT, LESSON_FINAL_ERROR_NORM, LESSON_FINAL_THETA, LESSON_FINAL_THETA_TEXT, LESSON_P,
                      LESSON_SAMPLES, LESSON_T_FINAL, LESSON_THETA_STAR, cumulative_simpson, finite_difference_V_dot)


def test_companion_matrices_are_the_lessons():
    np.testing.assert_array_equal(systems.companion_matrix([1, 1.2]), [[0, 1], [-1, -1.2]])
    np.testing.assert_array_equal(systems.companion_matrix([4, 4]), [[0, 1], [-4, -4]])


def test_the_example_is_the_default():
    spec = mrac_lesson.LESSON_EXAMPLE
    assert spec == mrac_lesson.LoopSpec() and hash(spec) == hash(mrac_lesson.LoopSpec())
    assert (spec.a_p, spec.b_p, spec.a_m, spec.b_m, spec.sign_b) == ((1.0, 1.2), 2.0, (4.0, 4.0), 4.0, 1.0)
    np.testing.assert_array_equal(spec.Gamma_matrix, np.diag([8.0, 8.0, 5.0]))
    np.testing.assert_array_equal(spec.Q_matrix, np.eye(2))
    np.testing.assert_array_equal(spec.initial_state(), [0.7, -0.4, 0, 0, 0, 0, 0])
    assert (spec.t_final, spec.dt, spec.h, spec.steps) == (LESSON_T_FINAL, LESSON_DT, LESSON_DT, LESSON_SAMPLES - 1)
    assert spec.order == 2 and not spec.sign_mismatch and spec.changes() == {}
    np.testing.assert_array_equal(spec.time_grid(), np.linspace(0.0, LESSON_T_FINAL, LESSON_SAMPLES))


def test_matching_parameters():
    loop = mrac_lesson.ClosedLoop.from_spec()
    assert loop == mrac_lesson.ClosedLoop(mrac_lesson.LESSON_EXAMPLE)
    np.testing.assert_allclose(loop.theta_star, LESSON_THETA_STAR, rtol=0, atol=1e-15)
    A_p, b_p, A_m = loop.plant.A_p, loop.plant.b_p, loop.model.A_m
    b0 = systems.input_vector(2)
    np.testing.assert_allclose(A_p + b_p * np.outer(b0, loop.theta_star[:2]), A_m, atol=1e-15)
    assert b_p * loop.theta_star[2] == pytest.approx(4.0)


def test_lyapunov_matrix_is_the_lessons_and_sign_convention():
    A_m = systems.companion_matrix([4, 4])
    P = design.lyapunov_matrix(A_m, np.eye(2))
    np.testing.assert_allclose(P, LESSON_P, rtol=0, atol=1e-14)
    np.testing.assert_allclose(A_m.T @ P + P @ A_m, -np.eye(2), atol=1e-14)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    np.testing.assert_allclose(P @ systems.input_vector(2), [1 / 8, 5 / 32], atol=1e-15)
    # The other convention (A X + X A^T = -Q, python-control's lyap) gives a different matrix here.
    X = linalg.solve_continuous_lyapunov(A_m, -np.eye(2))
    assert not np.allclose(X, LESSON_P)


def test_final_numbers_match_the_lesson(lesson_run):
    assert lesson_run.success and lesson_run.status == 0
    assert f"{lesson_run.final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM
    np.testing.assert_allclose(lesson_run.final_theta, LESSON_FINAL_THETA, rtol=0, atol=5e-9)
    assert lesson_run.t.size == LESSON_SAMPLES and lesson_run.t[-1] == LESSON_T_FINAL
    assert not lesson_run.sign_mismatch
    assert lesson_run.t_stop is None and lesson_run.stop_reason is None and lesson_run.h_rho < 0.5
    assert lesson_run.summary() == (f"Final tracking-error norm: {LESSON_FINAL_ERROR_NORM}\n"
                                    f"Final parameter estimate: {LESSON_FINAL_THETA_TEXT}")
    np.testing.assert_allclose(lesson_run.theta_star, LESSON_THETA_STAR, rtol=0, atol=1e-15)
    np.testing.assert_allclose(lesson_run.P, LESSON_P, rtol=0, atol=1e-14)


def test_result_arrays_have_one_row_per_sample(lesson_run):
    N = lesson_run.t.size
    for name, cols in [("x", 2), ("xm", 2), ("e", 2), ("theta", 3)]:
        assert getattr(lesson_run, name).shape == (N, cols)
    assert lesson_run.u.shape == (N,)
    np.testing.assert_allclose(lesson_run.e, lesson_run.x - lesson_run.xm)
    omega = np.column_stack([lesson_run.x, lesson_run.r])
    np.testing.assert_allclose(lesson_run.u, np.einsum("ki,ki->k", lesson_run.theta, omega), atol=1e-14)


def test_rk4_and_rk45_agree(lesson_run):
    adaptive = mrac_lesson.simulate(solver="rk45")
    assert adaptive.success
    np.testing.assert_array_equal(adaptive.t, lesson_run.t)
    assert np.max(np.abs(adaptive.z - lesson_run.z)) < 1e-7
    assert f"{adaptive.final_error_norm:.4e}" == "3.2544e-06"


def test_estimates_do_not_reach_theta_star_but_combination_is_pinned(lesson_run):
    assert np.linalg.norm(lesson_run.final_theta - LESSON_THETA_STAR) > 1.0
    # At steady state u = x1 / b_p with x1 = r = 1, so theta_x1 + theta_r = 1/2.
    assert lesson_run.final_theta[0] + lesson_run.final_theta[2] == pytest.approx(0.5, abs=1e-5)


def test_proof_holds_along_the_lesson_run(lesson_run):
    V = lesson_run.V
    assert np.max(np.diff(V)) <= 1e-12 * V[0]
    np.testing.assert_allclose(lesson_run.V_dot, lesson_run.dissipation, atol=1e-12)
    # the energy identity V(0) - V(t) = 1/2 int_0^t e'Qe dt, at every other sample, to Simpson's accuracy
    dissipated = -cumulative_simpson(lesson_run.dissipation, lesson_run.t)
    np.testing.assert_allclose(V[0] - V[::2], dissipated, rtol=0, atol=1e-9 * V[0])
    assert V[0] - V[-1] > 0.3 * V[0]  # much of V(0) is dissipated: the identity is not 0 = 0


def test_V_dot_is_the_derivative_of_V_along_the_run(lesson_run):
    """The chain-rule V_dot against an independent finite difference of V, within the O(h^2) error."""
    error, tolerance = finite_difference_V_dot(lesson_run.t, lesson_run.V, lesson_run.V_dot)
    assert np.all(error <= tolerance), np.max(error / tolerance)
    assert np.max(tolerance) < 1e-3 * np.max(np.abs(lesson_run.V_dot))  # a tight check, not a loose one


def test_csv_schema_and_precision(lesson_run, tmp_path):
    path = lesson_run.to_csv(tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "t,x1,x2,xm1,xm2,e1,e2,theta_x1,theta_x2,theta_r,u"
    assert len(lines) == LESSON_SAMPLES + 1
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 0], lesson_run.t)
    np.testing.assert_array_equal(data[:, 7:10], lesson_run.theta)  # 17 digits round-trip exactly
    np.testing.assert_array_equal(data[:, 10], lesson_run.u)


def test_csv_columns_for_order_n():
    assert mrac_lesson.csv_columns(3) == ["t", "x1", "x2", "x3", "xm1", "xm2", "xm3", "e1", "e2", "e3",
                                          "theta_x1", "theta_x2", "theta_x3", "theta_r", "u"]


def test_references_are_vectorised_and_named():
    t = np.linspace(0, 5, 11)
    for kind in ("step", "sine", "square", "multisine"):
        ref = mrac_lesson.make_reference(kind, 2.0, 0.5)
        values = ref(t)
        assert values.shape == t.shape and np.all(np.abs(values) <= 2.0 + 1e-12)
    assert mrac_lesson.Step(1.0)(-0.1) == 0.0 and mrac_lesson.Step(1.0)(0.0) == 1.0
    assert mrac_lesson.Square(1.0, 0.5)(1.5) == -1.0
    np.testing.assert_allclose(mrac_lesson.make_reference("sine", 2.0, 0.5)(t), 2.0 * np.sin(np.pi * t), atol=1e-15)


@pytest.mark.parametrize("reference, unit", [
    (lambda t: 0.5, lambda t: np.full(t.shape, 0.5)),                  # a constant
    (math.cos, np.cos),                                                # scalar only
    (lambda t: [0.5 * math.cos(v) for v in np.atleast_1d(t)], lambda t: 0.5 * np.cos(t)),  # a list
    (np.cos, np.cos),                                                  # vectorised
])
def test_any_callable_is_a_command_and_ref_amplitude_scales_it(reference, unit):
    res = mrac_lesson.simulate(reference=reference, ref_amplitude=2.0, t_final=1.0)
    assert res.success
    np.testing.assert_allclose(res.r, 2.0 * unit(res.t), rtol=0, atol=1e-15)


@pytest.mark.parametrize("reference", ["sine", "square", "multisine", lambda t: 0.5 + 0.0 * t])
def test_other_references_track(reference):
    res = mrac_lesson.simulate(reference=reference, t_final=200.0)
    assert res.success
    early = np.max(np.abs(res.e[res.t < 50.0]))
    late = np.max(np.abs(res.e[res.t > 150.0]))
    assert late < 0.2 * early


def test_rich_command_drives_estimates_towards_theta_star(lesson_run):
    """A multisine excites every parameter: the estimates move much closer to theta* than under a step."""
    res = mrac_lesson.simulate(reference="multisine", t_final=200.0)
    assert np.linalg.norm(res.final_theta - LESSON_THETA_STAR) < 0.25 * np.linalg.norm(
        lesson_run.final_theta - LESSON_THETA_STAR)


def test_the_package_attributes_no_printed_number_to_the_lesson():
    """The lesson prints no output: a number computed here is the suite's (issue 21, class 7)."""
    from mrac_lesson.core import simulation

    doc = simulation.SimulationResult.final_error_norm.__doc__ or ""
    assert "lesson prints" not in doc and "3.254382e-06 for the lesson's example" in doc
    assert "lesson prints" not in (simulation.__doc__ or "")
