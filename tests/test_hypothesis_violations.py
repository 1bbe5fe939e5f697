"""The theorem's hypotheses broken on purpose (``12_beyond_the_theorem``): disturbance, saturation, actuator lag.

Each option is off by default and leaves the lesson's loop untouched; switched on, it is simulated exactly
(checked against an independent numpy right-hand side) and the energy bookkeeping
``V_dot = dissipation + mixed_term + extra_term`` holds along the trajectory with a term that is not zero.
"""

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson.cli import main
from mrac_lesson.topics.monitoring import simulate_polarity_flip
from conftest import LESSON_FINAL_ERROR_NORM
from numpy_loop import assert_rhs_matches_numpy

VIOLATIONS = {
    "disturbance": dict(disturbance=0.3),
    "disturbance(t)": dict(disturbance=lambda t: 0.4 * np.sin(0.7 * t)),
    "saturation": dict(u_max=0.5),
    "lag": dict(tau_a=0.05),
    "all three": dict(disturbance=0.2, u_max=0.6, tau_a=0.03),
}


def test_off_by_default_and_the_example_unchanged(lesson_run):
    assert ml.LESSON_EXAMPLE.violations == ()
    assert ml.LoopSpec(disturbance=0.0) == ml.LESSON_EXAMPLE  # no disturbance spelled out is none
    assert f"{lesson_run.final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM
    assert lesson_run.z.shape[1] == 7 and lesson_run.u_a is None
    assert np.array_equal(lesson_run.u_p, lesson_run.u)
    assert not lesson_run.extra_term.any() and not lesson_run.d.any()


@pytest.mark.parametrize("changes", VIOLATIONS.values(), ids=VIOLATIONS.keys())
def test_right_hand_side_matches_an_independent_numpy_one(changes):
    assert_rhs_matches_numpy(ml.LESSON_EXAMPLE.replace(**changes), draws=50, seed=7)


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
@pytest.mark.parametrize("changes", VIOLATIONS.values(), ids=VIOLATIONS.keys())
def test_energy_bookkeeping_holds_with_the_extra_term(changes, solver):
    res = ml.simulate(t_final=8.0, solver=solver, **changes)
    assert res.success, res.message
    scale = np.max(np.abs(res.V_dot))
    np.testing.assert_allclose(res.V_dot, res.dissipation + res.mixed_term + res.extra_term, rtol=0,
                               atol=1e-12 * scale)
    assert np.max(np.abs(res.extra_term)) > 1e-3 * scale, "the violation should add a term that is not zero"
    np.testing.assert_allclose(res.extra_term, res.spec.b_p * res.sigma_e * (res.u_p - res.u), rtol=1e-12,
                               atol=1e-15)
    assert not res.mixed_term.any(), "the sign is right: no mixed term"


def test_saturation_clips_what_the_plant_receives():
    res = ml.simulate(u_max=0.8, t_final=5.0)
    assert np.max(np.abs(res.u)) > 0.8, "the command must exceed the limit for the test to mean something"
    np.testing.assert_array_equal(res.u_p, np.clip(res.u, -0.8, 0.8))


def test_disturbance_adds_to_the_plant_input_and_a_callable_equals_a_constant():
    constant = ml.simulate(disturbance=0.25)
    callable_ = ml.simulate(disturbance=lambda t: 0.25 + 0.0 * np.asarray(t))
    np.testing.assert_array_equal(constant.z, callable_.z)
    np.testing.assert_allclose(constant.u_p - constant.u, 0.25, rtol=0, atol=1e-15)
    assert np.all(constant.d == 0.25)
    assert constant.final_error_norm > 2 * ml.simulate().final_error_norm, "a disturbance degrades the tracking"


def test_lag_adds_a_state_that_starts_at_zero_and_follows_its_equation():
    res = ml.simulate(tau_a=0.1, t_final=4.0)
    assert res.z.shape[1] == 8 and res.theta.shape[1] == 3
    assert res.u_a[0] == 0.0
    rate = np.gradient(res.u_a, res.t)
    np.testing.assert_allclose(rate[5:-5], ((res.u - res.u_a) / 0.1)[5:-5], atol=2e-3 * np.max(np.abs(rate)))
    np.testing.assert_array_equal(res.u_p, res.u_a)


def test_with_a_lag_a_larger_gain_tracks_a_sine_worse():
    base = ml.LESSON_EXAMPLE.replace(tau_a=0.1, reference="sine", ref_frequency=0.5, t_final=40.0, dt=0.001)
    errors = [ml.simulate(base, Gamma=[8 * g, 8 * g, 5 * g]).final_error_norm for g in (10.0, 100.0)]
    assert errors[1] > 1000 * errors[0], errors


@pytest.mark.parametrize("name, value, words", [
    ("u_max", -1.0, "positive"), ("u_max", 0.0, "positive"), ("u_max", float("nan"), "finite"),
    ("u_max", float("inf"), "finite"), ("tau_a", 0.0, "positive"), ("tau_a", -0.1, "positive"),
    ("disturbance", float("inf"), "finite"), ("disturbance", "abc", ""),
    ("disturbance", lambda t: np.full(np.shape(t), np.nan), "not finite"),
    ("disturbance", lambda t: 1 / 0, "ZeroDivisionError"),
])
def test_bad_values_name_the_parameter(name, value, words):
    with pytest.raises(ml.MRACInputError) as info:
        ml.simulate(**{name: value})
    assert info.value.parameter == name
    assert words in str(info.value)


def test_a_sweep_with_a_violation_equals_single_runs():
    spec = ml.LESSON_EXAMPLE.replace(u_max=1.2, tau_a=0.02, disturbance=lambda t: 0.1 * np.cos(t), t_final=6.0)
    sweep = ml.simulate_batch(spec, b_p=[0.7, 2.0, 4.0], progress=False)
    for j, b_p in enumerate([0.7, 2.0, 4.0]):
        single = ml.simulate(spec, b_p=b_p)
        np.testing.assert_allclose(sweep.z_final[j], single.z[-1], rtol=1e-12, atol=1e-14)
        assert sweep.peak_u[j] == pytest.approx(np.max(np.abs(single.u)), rel=1e-12)


def test_settling_time_of_a_sweep_agrees_with_the_trajectory():
    sweep = ml.simulate_batch(b_p=[0.5, 2.0, 5.0], sign_b=[1, 1, -1], settle_tol=0.05, progress=False)
    for j in range(2):
        res = ml.simulate(sweep.spec_of(j))
        outside = np.flatnonzero(np.max(np.abs(res.e), axis=1) > 0.05)
        assert sweep.t_settle[j] == pytest.approx(res.t[outside[-1] + 1])
        assert 0 < sweep.t_settle[j] < 20
    assert np.isnan(sweep.t_settle[2]), "a run that diverged has no settling time"
    assert ml.simulate_batch(x0=[[0.0, 0.0]], settle_tol=1.0, progress=False).t_settle[0] == 0.0  # never outside
    with pytest.raises(ml.MRACInputError) as info:
        ml.simulate_batch(b_p=[1.0], settle_tol=-1)
    assert info.value.parameter == "settle_tol"


def test_command_line_flags(tmp_path, capsys):
    assert main(["--u-max", "1", "--tau-a", "0.05", "--disturbance", "0.1", "--t-final", "3", "--no-plots",
                 "--csv", str(tmp_path / "run.csv")]) == 0
    assert "Final tracking-error norm" in capsys.readouterr().out
    assert main(["--u-max", "-1", "--no-plots", "--csv", str(tmp_path / "bad.csv")]) == 2
    assert "u_max" in capsys.readouterr().err


def test_runs_in_segments_refuse_the_violations():
    with pytest.raises(ml.MRACInputError) as info:
        simulate_polarity_flip(u_max=1.0)
    assert info.value.parameter == "u_max"
