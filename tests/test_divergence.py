"""Lesson section 6: the wrong sign breaks the proof, and the run stops keeping every sample."""

import numpy as np
import pytest

import mrac_lesson
from mrac_lesson import DivergenceError


def test_wrong_sign_stops_near_1_44_s(wrong_sign_run):
    res = wrong_sign_run
    assert res.status == 1 and res.diverged and not res.success
    assert res.sign_mismatch
    assert 1.42 <= res.t_stop <= 1.44
    assert "t = 1.436 s" in res.message
    assert "implemented sign opposite to sgn b_p" in res.message


def test_wrong_sign_keeps_every_sample_before_the_stop(wrong_sign_run, lesson_run):
    res = wrong_sign_run
    kept = res.t.size
    np.testing.assert_array_equal(res.t, lesson_run.t[:kept])
    assert res.t[-1] < res.t_stop and res.t_stop - res.t[-1] == pytest.approx(0.002)
    assert np.all(np.isfinite(res.z))
    for name in ("u", "V", "V_dot", "mixed_term", "sigma_e"):
        assert getattr(res, name).shape == (kept,)
    # the lesson's landmarks of the blow-up
    at = lambda t: np.linalg.norm(res.e[np.argmin(np.abs(res.t - t))])
    assert at(0.5) == pytest.approx(1.31, abs=0.01)
    assert at(1.4) == pytest.approx(18.8, abs=0.05)
    assert at(1.434) == pytest.approx(5e5, rel=0.1)


def test_without_bound_the_state_turns_non_finite_at_1_438_s():
    res = mrac_lesson.simulate(sign=-1, bound=np.inf)
    assert res.stop_reason == "nonfinite"
    assert res.t_stop == pytest.approx(1.438, abs=1e-12)
    assert np.all(np.isfinite(res.z))


def test_wrong_sign_mixed_term_and_growing_V(wrong_sign_run):
    res = wrong_sign_run
    expected = 2 * 2.0 * res.sigma_e * np.einsum("ki,ki->k", res.theta_tilde, np.column_stack([res.x, res.r]))
    np.testing.assert_allclose(res.mixed_term, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.V_dot, res.dissipation + res.mixed_term, rtol=1e-9, atol=1e-9)
    assert res.V[-1] > 1e3 * res.V[0]
    assert np.max(res.V_dot) > 0


def test_raise_on_divergence_carries_the_result():
    with pytest.raises(DivergenceError) as info:
        mrac_lesson.simulate(sign=-1, raise_on_divergence=True)
    assert info.value.result.t.size > 700
    assert "1.436" in str(info.value)


def test_rk45_wrong_sign_also_stops():
    res = mrac_lesson.simulate(sign=-1, solver="rk45")
    assert res.diverged and 1.42 <= res.t_stop <= 1.44
    assert np.all(np.isfinite(res.z))


def test_negative_gain_with_negative_sign_is_stable():
    res = mrac_lesson.simulate(bp=-2.0, sign=-1)
    assert res.success and res.final_error_norm < 1e-4
    assert np.max(np.abs(res.mixed_term)) == 0.0
    np.testing.assert_allclose(res.theta_star, [1.5, 1.4, -2.0])
