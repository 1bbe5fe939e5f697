"""Sweeps agree run by run with single simulations."""

import numpy as np
import pytest

import mrac_lesson


def test_batch_matches_single_runs():
    bp = np.array([0.5, 2.0, -1.0, 3.0])
    sign = np.array([1.0, 1.0, -1.0, -1.0])
    gamma = np.array([[8, 8, 5], [1, 2, 3], [20, 20, 20], [8, 8, 5]], dtype=float)
    x0 = np.array([[0.7, -0.4], [0.0, 1.0], [-1.0, 0.2], [0.7, -0.4]])
    amp = np.array([1.0, -2.0, 0.5, 1.0])
    sweep = mrac_lesson.simulate_batch(bp=bp, sign=sign, gamma=gamma, x0=x0, ref_amplitude=amp, t_final=10.0)
    assert sweep.runs == 4
    np.testing.assert_array_equal(sweep.sign_mismatch, [False, False, False, True])
    for j in range(4):
        single = mrac_lesson.simulate(bp=bp[j], sign=sign[j], gamma=gamma[j], x0=x0[j], t_final=10.0,
                                      ref_amplitude=amp[j])
        assert sweep.status[j] == single.status
        np.testing.assert_allclose(sweep.z_final[j], single.z[-1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(sweep.peak_u[j], np.max(np.abs(single.u)), rtol=1e-12)
        np.testing.assert_allclose(sweep.peak_e[j], np.max(np.abs(single.e)), rtol=1e-12)
        np.testing.assert_allclose(sweep.theta_star[j], single.theta_star)
        if single.diverged:
            assert sweep.t_stop[j] == pytest.approx(single.t_stop)
        else:
            assert np.isnan(sweep.t_stop[j])


def test_batch_of_the_lesson_example():
    sweep = mrac_lesson.simulate_batch(bp=np.full(3, 2.0))
    assert np.all(sweep.status == 0)
    assert all(f"{v:.6e}" == "3.254382e-06" for v in sweep.e_final_norm)


def test_batch_rejects_bad_sweeps():
    with pytest.raises(mrac_lesson.MRACInputError, match="'bp'"):
        mrac_lesson.simulate_batch(bp=[1.0, 0.0])
    with pytest.raises(mrac_lesson.MRACInputError, match="'sign'"):
        mrac_lesson.simulate_batch(sign=[1.0, 0.5])
    with pytest.raises(mrac_lesson.MRACInputError, match="sweep lengths disagree"):
        mrac_lesson.simulate_batch(bp=[1.0, 2.0], sign=[1.0, 1.0, 1.0])
    with pytest.raises(mrac_lesson.MRACInputError, match="'gamma'"):
        mrac_lesson.simulate_batch(gamma=[[1.0, 1.0, -1.0]])
