"""Lesson section 6: the wrong sign breaks the proof, and the run stops keeping every sample."""

import numpy as np
import pytest

import mrac_lesson
from mrac_lesson import DivergenceError
from conftest import (LESSON_DT, WRONG_SIGN_BOUND, WRONG_SIGN_MESSAGE, WRONG_SIGN_SAMPLES, WRONG_SIGN_T_NONFINITE,
                      WRONG_SIGN_T_STOP, cumulative_simpson, finite_difference_V_dot)


def test_wrong_sign_stops_at_1_436_s(wrong_sign_run):
    res = wrong_sign_run
    assert res.status == 1 and res.diverged and not res.success
    assert res.sign_mismatch and res.loop.sign_b == -1.0 and res.loop.plant.sgn_b_p == 1.0
    assert res.stop_reason == "bound"
    assert res.t_stop == pytest.approx(WRONG_SIGN_T_STOP, abs=1e-12)
    assert res.message == WRONG_SIGN_MESSAGE
    assert res.spec.bound == WRONG_SIGN_BOUND


def test_wrong_sign_keeps_every_sample_before_the_stop(wrong_sign_run, lesson_run):
    res = wrong_sign_run
    kept = res.t.size
    assert kept == WRONG_SIGN_SAMPLES
    np.testing.assert_array_equal(res.t, lesson_run.t[:kept])
    assert res.t[-1] < res.t_stop and res.t_stop - res.t[-1] == pytest.approx(LESSON_DT)
    assert np.all(np.isfinite(res.z)) and np.max(np.abs(res.z)) <= WRONG_SIGN_BOUND
    for name in ("u", "V", "V_dot", "mixed_term", "sigma_e", "dissipation"):
        assert getattr(res, name).shape == (kept,)
    # the suite's figures of the blow-up (computed here; the lesson prints none)
    at = lambda t: np.linalg.norm(res.e[np.argmin(np.abs(res.t - t))])  # noqa: E731
    assert at(0.5) == pytest.approx(1.31, abs=0.01)
    assert at(1.4) == pytest.approx(18.8, abs=0.05)
    assert at(1.434) == pytest.approx(5e5, rel=0.1)


def test_without_bound_the_state_turns_non_finite_at_1_438_s():
    res = mrac_lesson.simulate(sign_b=-1, bound=np.inf)
    assert res.status == 1 and res.stop_reason == "nonfinite"
    assert res.t_stop == pytest.approx(WRONG_SIGN_T_NONFINITE, abs=1e-12)
    assert f"t = {WRONG_SIGN_T_NONFINITE:.3f} s" in res.message and "non-finite" in res.message
    assert res.t.size == round(WRONG_SIGN_T_NONFINITE / LESSON_DT)
    assert np.all(np.isfinite(res.z))


def test_wrong_sign_mixed_term_and_growing_V(wrong_sign_run):
    res = wrong_sign_run
    b_p = res.loop.plant.b_p
    omega = np.column_stack([res.x, res.r])
    expected = 2 * b_p * res.sigma_e * np.einsum("ki,ki->k", res.theta_tilde, omega)
    np.testing.assert_allclose(res.mixed_term, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.V_dot, res.dissipation + res.mixed_term, rtol=1e-9, atol=1e-9)
    assert res.V[-1] > 1e3 * res.V[0]
    assert np.max(res.V_dot) > 0
    # the chain-rule V_dot is the derivative of V along the run, up to the stop (independent finite difference)
    error, tolerance = finite_difference_V_dot(res.t, res.V, res.V_dot)
    assert np.all(error <= tolerance), np.max(error / tolerance)


def test_wrong_sign_energy_balance_includes_the_mixed_term(wrong_sign_run):
    """V(t) - V(0) = int (-1/2 e'Qe + mixed) dt: the growth of V is the uncancelled term, to Simpson's accuracy."""
    res = wrong_sign_run
    upto = np.searchsorted(res.t, 1.0)  # before the blow-up, where the signals are smooth on the grid
    t, V = res.t[:upto + 1], res.V[:upto + 1]
    balance = cumulative_simpson(res.dissipation[:upto + 1] + res.mixed_term[:upto + 1], t)
    rise = V[::2][:balance.size] - V[0]
    np.testing.assert_allclose(rise, balance, rtol=1e-6, atol=1e-8 * np.max(np.abs(V)))
    # and without the mixed term the balance fails by far: the term is what makes V grow
    no_mixed = cumulative_simpson(res.dissipation[:upto + 1], t)
    assert abs(rise[-1] - no_mixed[-1]) > 0.5 * abs(rise[-1])


def test_raise_on_divergence_carries_the_result(wrong_sign_run):
    with pytest.raises(DivergenceError) as info:
        mrac_lesson.simulate(sign_b=-1, raise_on_divergence=True)
    assert info.value.result == wrong_sign_run
    assert info.value.result.t.size == WRONG_SIGN_SAMPLES
    assert str(info.value) == WRONG_SIGN_MESSAGE


def test_rk45_wrong_sign_also_stops():
    res = mrac_lesson.simulate(sign_b=-1, solver="rk45")
    assert res.diverged and abs(res.t_stop - WRONG_SIGN_T_STOP) <= 3 * LESSON_DT
    assert np.all(np.isfinite(res.z))
    assert "implemented sign opposite to sgn b_p" in res.message


def test_negative_gain_with_negative_sign_is_stable():
    res = mrac_lesson.simulate(b_p=-2.0, sign_b=-1)
    assert res.success and res.final_error_norm < 1e-4
    assert not res.sign_mismatch and res.loop.plant.sgn_b_p == -1.0 == res.loop.sign_b
    np.testing.assert_allclose(res.theta_star, [1.5, 1.4, -2.0])
    # the proof with the right (negative) sign: V_dot = -1/2 e'Qe, V(0) - V(t) = 1/2 int e'Qe dt
    np.testing.assert_allclose(res.V_dot, res.dissipation, rtol=1e-9, atol=1e-12 * res.V[0])
    dissipated = -cumulative_simpson(res.dissipation, res.t)
    np.testing.assert_allclose(res.V[0] - res.V[::2], dissipated, rtol=0, atol=1e-9 * res.V[0])
    assert np.all(np.diff(res.V) <= 1e-12 * res.V[0])
