"""Engineering checks (lesson section 15, ``07_engineering_checks``): monitors that act, the polarity flip,
the bench polarity test and the sensor / actuator conventions."""

import math

import numpy as np
import pytest
from scipy import signal

import mrac_lesson
from mrac_lesson.topics.monitoring import (FREEZE_GAIN, BenchTest, Monitor, MonitorReport, PolarityFlipResult,
                                    SupervisedRun, bench_polarity_test, fixed_gain_eigenvalues,
                                    simulate_polarity_flip, simulate_supervised, wired_spec)


@pytest.fixture(scope="module")
def wrong_sign():
    """The lesson's example with the implemented sign reversed (s_b = -1 on b_p = +2)."""
    return mrac_lesson.simulate(sign_b=-1)


@pytest.fixture(scope="module")
def flip():
    return simulate_polarity_flip(t_flip=5.0, t_final=20.0)


# --- Monitor -----------------------------------------------------------------------------------------------

def test_nominal_run_does_not_trip(lesson_run):
    report = Monitor().check(lesson_run)
    assert report == MonitorReport(False) and str(report) == "monitor: no limit exceeded"


def test_tight_limits_trip_at_the_first_violation(lesson_run):
    report = Monitor(u_max=0.5, e_max=10.0).check(lesson_run)
    index = int(np.argmax(np.abs(lesson_run.u) > 0.5))
    assert report.tripped and report.index == index and report.t_trip == lesson_run.t[index]
    assert "u_max" in report.reason and f"t = {report.t_trip:.3f} s" in str(report)
    assert np.all(np.abs(lesson_run.u[:index]) <= 0.5)


def test_wrong_sign_trips_before_the_run_stops(wrong_sign):
    report = Monitor().check(wrong_sign)
    assert report.tripped and report.t_trip < wrong_sign.t_stop - 0.3 and "e_max" in report.reason


def test_a_run_that_stops_by_itself_trips_at_its_stop(wrong_sign):
    report = Monitor(u_max=1e30, e_max=1e30).check(wrong_sign)
    assert report.tripped and report.t_trip == wrong_sign.t_stop and report.index == wrong_sign.t.size
    assert report.reason == wrong_sign.message


def test_bad_monitor_arguments_are_named(lesson_run):
    for kwargs, name in [(dict(u_max=0.0), "u_max"), (dict(e_max=-1.0), "e_max"), (dict(u_max="big"), "u_max"),
                         (dict(e_max=np.inf), "e_max")]:
        with pytest.raises(mrac_lesson.MRACInputError, match=f"'{name}'"):
            Monitor(**kwargs)
    with pytest.raises(mrac_lesson.MRACInputError, match="'result'"):
        Monitor().check(lesson_run.u)


# --- polarity flip --------------------------------------------------------------------------------------------

def test_polarity_flip_is_caught_before_the_blow_up(flip):
    assert isinstance(flip, PolarityFlipResult)
    assert flip.before.success and flip.after.diverged and flip.after.sign_mismatch and not flip.success
    assert flip.after.loop.plant.b_p == -2.0 and flip.after.loop.sign_b == 1.0
    assert 5.0 < flip.report.t_trip < flip.t_diverged < 7.0
    # the second segment starts where the first ended
    np.testing.assert_array_equal(flip.after.z[0], flip.before.z[-1])
    assert flip.t.size == flip.e.shape[0] == flip.u.size == flip.z.shape[0] == flip.x.shape[0]
    assert np.all(np.diff(flip.t) > 0)


def test_polarity_flip_speaks_in_one_time_base(flip):
    """Every time is counted from the start of the run: 6.030 s, not the second segment's own 1.030 s."""
    assert flip.t_stop == flip.t_diverged == pytest.approx(6.030)
    assert "t = 6.030 s" in flip.message and "1.030" not in flip.message
    assert "reversed at t = 5 s" in flip.message
    assert flip.report.t_trip == pytest.approx(5.702)
    assert flip.report == Monitor().check(flip)        # the report is the monitor's check of the joined run


def test_flip_from_a_negative_gain_breaks_the_loop_too():
    """B- plant with s_b = -1, rewired to b_p = +2 while s_b stays -1."""
    flip = simulate_polarity_flip(t_flip=5.0, t_final=20.0, b_p=-2.0, sign_b=-1.0)
    assert flip.before.success and flip.after.diverged and flip.after.loop.plant.b_p == 2.0
    assert flip.report.tripped and flip.report.t_trip < flip.t_diverged


def test_flip_after_a_failed_first_segment_says_so():
    flip = simulate_polarity_flip(t_flip=5.0, sign_b=-1)
    assert flip.after is None and flip.t_stop == flip.before.t_stop
    assert "was not reached" in flip.message and flip.report.t_trip < flip.t_stop


@pytest.mark.parametrize("t_flip, segment", [(19.999, "after the flip"), (19.9999, "after the flip"),
                                             (0.0005, "before the flip")])
def test_a_flip_that_leaves_a_segment_shorter_than_a_step_names_t_flip(t_flip, segment):
    """Not "parameter 'dt': must not exceed t_final = 0.001": the caller passed t_flip, and that is what is wrong."""
    for run in (simulate_polarity_flip, simulate_supervised):
        with pytest.raises(mrac_lesson.MRACInputError) as err:
            run(t_flip=t_flip)
        assert err.value.parameter == "t_flip" and segment in str(err.value) and "shorter than one step" in str(err.value)
        assert "t_final = 0.00" not in str(err.value), str(err.value)


def test_a_flip_one_step_from_either_end_runs():
    early = simulate_polarity_flip(t_flip=0.002)
    assert early.before.t.size == 2 and early.after is not None and early.after.diverged
    late = simulate_polarity_flip(t_flip=19.998)         # 20 - 19.998 is a step up to rounding
    assert late.success and late.t[-1] == pytest.approx(20.0) and late.after.t.size == 2
    with pytest.raises(mrac_lesson.MRACInputError, match="'t_flip'.*after the flip"):
        simulate_polarity_flip(t_flip=9.9995, t_final=10.0, dt=0.001)


def test_a_segment_that_cannot_run_is_said_of_the_caller_s_parameter():
    """Any refusal of a segment's own settings (its t_final, its dt) is reported as a refusal of t_flip."""
    from mrac_lesson.topics.monitoring import _segment
    with pytest.raises(mrac_lesson.MRACInputError, match="'t_flip'") as err:
        _segment(mrac_lesson.LESSON_EXAMPLE.replace, 3.0, dt=50.0)
    assert "cannot be run" in str(err.value)
    with pytest.raises(mrac_lesson.MRACInputError, match="'sign_b'"):       # the caller's own setting stays named
        _segment(mrac_lesson.LESSON_EXAMPLE.replace, 3.0, sign_b=0.5)


def test_bench_refusal_is_what_require_raises():
    assert bench_polarity_test().refusal is None
    for kwargs, name in [(dict(sign_b=-1), "sign_b"), (dict(actuator_sign=-1, sensor_sign=-1), "sensor_sign")]:
        bench = bench_polarity_test(**kwargs)
        assert bench.refusal.parameter == name
        with pytest.raises(mrac_lesson.MRACInputError, match=f"'{name}'"):
            bench.require()


def test_the_figures_draw_on_the_callers_axes():
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from mrac_lesson.topics.monitoring import plot_bench, plot_supervised
    fig = Figure()
    ax = fig.subplots()
    lines = plot_bench(ax, {"documented": bench_polarity_test(), "reversed": bench_polarity_test(sensor_sign=-1)})
    assert len(lines) == 3 and "ms" in ax.get_xlabel() and ax.get_legend() is not None
    run = simulate_supervised(t_flip=5.0)
    axes = Figure().subplots(2, 1)
    plot_supervised(axes, run)
    assert axes[0].get_yscale() == "log" and axes[1].get_xlabel() == "time t (s)"
    assert axes[0].get_xlim()[1] == pytest.approx(run.t_unsupervised_stop + 0.5)
    with pytest.raises(mrac_lesson.MRACInputError, match="'run'"):
        plot_supervised(axes, run.watched)
    with pytest.raises(mrac_lesson.MRACInputError, match="'tests'"):
        plot_bench(ax, {})


def test_bad_flip_arguments_are_named():
    with pytest.raises(mrac_lesson.MRACInputError, match="'t_flip'"):
        simulate_polarity_flip(t_flip=25.0, t_final=20.0)
    with pytest.raises(mrac_lesson.MRACInputError, match="'monitor'"):
        simulate_polarity_flip(t_flip=5.0, monitor={"u_max": 5})
    with pytest.raises(mrac_lesson.MRACInputError, match="'sign_b'"):
        simulate_polarity_flip(t_flip=5.0, sign=-1)      # the old keyword names the new one


# --- supervised runs: the monitor acts ------------------------------------------------------------------------

def test_supervised_right_sign_completes(lesson_run):
    run = simulate_supervised()
    assert isinstance(run, SupervisedRun) and run.status == "completed" and not run.tripped
    np.testing.assert_array_equal(run.t, lesson_run.t)
    assert run.message.startswith("Run completed to t = 20 s within the limits")


def test_supervised_wrong_sign_is_stopped_at_the_trip(wrong_sign):
    run = simulate_supervised(sign_b=-1)
    assert run.status == "stopped" and run.t[-1] == run.t_trip < wrong_sign.t_stop
    assert run.kept == run.report.index + 1 == run.t.size == run.e.shape[0] == run.u.size
    np.testing.assert_array_equal(run.x, wrong_sign.x[: run.kept])      # the samples up to the trip are kept
    assert np.linalg.norm(run.e[-1]) > 2.0 >= np.max(np.linalg.norm(run.e[:-1], axis=1))
    assert f"at t = {run.t_trip:.3f} s" in run.message and "e_max" in run.message
    assert f"would have stopped at t = {wrong_sign.t_stop:.3f} s" in run.message


def test_supervised_polarity_flip_stops_in_absolute_time():
    run = simulate_supervised(t_flip=5.0)
    assert run.status == "stopped" and run.t_trip == pytest.approx(5.702) and run.t[-1] == run.t_trip
    assert run.t_unsupervised_stop == pytest.approx(6.030)
    assert "5.702" in run.message and "6.030" in run.message and "1.030" not in run.message


def test_supervised_run_trips_on_excessive_control():
    """A weak actuator (b_p = 0.1) tracks, but needs |u| near 10 > u_max = 5: the monitor stops it on u."""
    run = simulate_supervised(b_p=0.1)
    assert run.status == "stopped" and "u_max" in run.report.reason
    assert abs(run.u[-1]) > 5.0 >= np.max(np.abs(run.u[:-1]))
    assert np.max(np.linalg.norm(run.e, axis=1)) < 2.0


def test_freeze_holds_the_estimate_and_cannot_rescue_a_wrong_sign():
    run = simulate_supervised(t_flip=5.0, action="freeze")
    assert run.status == "frozen" and run.frozen.spec.b_p == -2.0 and run.frozen.spec.Gamma_matrix[0, 0] == FREEZE_GAIN
    np.testing.assert_array_equal(run.frozen.theta, np.broadcast_to(run.theta_trip, run.frozen.theta.shape))
    assert np.all(np.diff(run.t) > 0) and run.t[-1] == pytest.approx(20.0)
    assert np.all(run.frozen_eigenvalues.real > 0)                       # the frozen loop is unstable ...
    assert np.linalg.norm(run.e[-1]) > 1e3                              # ... and the simulation agrees
    assert "Adaptation frozen" in run.message


def test_freeze_with_the_right_sign_can_hold():
    run = simulate_supervised(b_p=0.1, action="freeze")
    assert run.status == "frozen" and np.all(run.frozen_eigenvalues.real < 0)
    assert np.linalg.norm(run.e[-1]) < np.linalg.norm(run.e[run.kept - 1])


def test_bad_supervision_arguments_are_named():
    with pytest.raises(mrac_lesson.MRACInputError, match="'action'"):
        simulate_supervised(action="panic")
    with pytest.raises(mrac_lesson.MRACInputError, match="'monitor'"):
        simulate_supervised(monitor=5.0)
    with pytest.raises(mrac_lesson.MRACInputError, match="'t_flip'"):
        simulate_supervised(t_flip=-1.0)
    with pytest.raises(mrac_lesson.MRACInputError, match="'b_p'"):
        simulate_supervised(b_p=0.0)


# --- fixed-gain (frozen) loop ---------------------------------------------------------------------------------

def test_fixed_gain_eigenvalues():
    # at the matching gains the plant becomes the reference model: s^2 + 4 s + 4, a double pole at -2
    np.testing.assert_allclose(fixed_gain_eigenvalues((1.0, 1.2), 2.0, (-1.5, -1.4)), [-2.0, -2.0], atol=1e-6)
    # the same gains on the reversed plant: last row (-1 + 3, -1.2 + 2.8), so s^2 - 1.6 s - 2: unstable
    eig = fixed_gain_eigenvalues((1.0, 1.2), -2.0, (-1.5, -1.4))
    np.testing.assert_allclose(np.sort(eig.real), np.sort(np.roots([1.0, -1.6, -2.0])), atol=1e-12)
    for kwargs, name in [(dict(b_p=0.0), "b_p"), (dict(theta_x=(1.0,)), "theta_x"), (dict(a_p="1 1.2"), "a_p")]:
        args = {**dict(a_p=(1.0, 1.2), b_p=2.0, theta_x=(0.0, 0.0)), **kwargs}
        with pytest.raises(mrac_lesson.MRACInputError, match=f"'{name}'"):
            fixed_gain_eigenvalues(**args)


# --- before operation: the bench polarity test ----------------------------------------------------------------

def test_bench_right_sign_passes():
    bench = bench_polarity_test()
    assert isinstance(bench, BenchTest) and bench.passed and bench.sign_ok and bench.require() is bench
    assert bench.measured_sign == bench.sensor_sign == bench.actuator_sign == 1.0
    assert bench.message.startswith("Bench test passed")


def test_bench_response_is_the_plants_step_response():
    """Independent check: scipy's step response of 2 / (s^2 + 1.2 s + 1), scaled by u_test."""
    bench = bench_polarity_test(u_test=0.1, duration=0.05)
    _, y = signal.step(([2.0], [1.0, 1.2, 1.0]), T=bench.t)
    np.testing.assert_allclose(bench.y, 0.1 * y, rtol=1e-6, atol=1e-12)
    # and it starts as k u t^2 / 2!: within 3 % at the end of a 50 ms test
    np.testing.assert_allclose(bench.expected[-1], 2.0 * 0.1 * 0.05 ** 2 / math.factorial(2))
    assert abs(bench.y[-1] / bench.expected[-1] - 1.0) < 0.03


def test_bench_negative_gain_with_negative_sign_passes():
    bench = bench_polarity_test(b_p=-2.0, sign_b=-1.0)
    assert bench.passed and bench.measured_sign == -1.0 and bench.y[-1] < 0


@pytest.mark.parametrize("changes", [dict(sign_b=-1.0), dict(b_p=-2.0, sign_b=1.0)])
def test_bench_wrong_configured_sign_is_refused(changes):
    bench = bench_polarity_test(**changes)
    assert not bench.sign_ok and not bench.passed and bench.message.startswith("Refuse to start")
    with pytest.raises(mrac_lesson.MRACInputError, match="'sign_b'") as err:
        bench.require()
    assert err.value.parameter == "sign_b" and "configured s_b" in str(err.value)


def test_bench_catches_a_reversed_sensor_and_names_it():
    bench = bench_polarity_test(sensor_sign=-1.0)
    assert bench.measured_sign == -1.0 and bench.sensor_sign == -1.0 and bench.actuator_sign == 1.0
    assert "sensor" in bench.message and "not s_b" in bench.message
    with pytest.raises(mrac_lesson.MRACInputError, match="'sign_b'"):
        bench.require()
    # started anyway, the loop the controller closes has the reversed gain and diverges
    wired = wired_spec(sensor_sign=-1.0)
    assert wired.b_p == -2.0 and wired.x0 == (-0.7, 0.4) and mrac_lesson.simulate(wired).diverged


def test_bench_catches_a_reversed_actuator_and_names_it():
    bench = bench_polarity_test(actuator_sign=-1.0)
    assert bench.measured_sign == -1.0 and bench.sensor_sign == 1.0 and bench.actuator_sign == -1.0
    assert "actuator" in bench.message
    with pytest.raises(mrac_lesson.MRACInputError, match="'sign_b'"):
        bench.require()


def test_two_reversals_keep_the_loop_stable_but_are_still_refused():
    """Sensor and actuator both reversed: the signs cancel, the loop converges -- and moves the plant the wrong way."""
    bench = bench_polarity_test(actuator_sign=-1.0, sensor_sign=-1.0)
    assert bench.sign_ok and not bench.passed
    with pytest.raises(mrac_lesson.MRACInputError, match="'sensor_sign'"):
        bench.require()
    wired = wired_spec(actuator_sign=-1.0, sensor_sign=-1.0)
    res = mrac_lesson.simulate(wired)
    assert res.success and abs(res.x[-1, 0] - 1.0) < 1e-3        # the measured x1 tracks r = 1 ...
    assert -1.0 * res.x[-1, 0] < 0                              # ... so the true x1 = -x1_measured goes to -1


@pytest.mark.parametrize("actuator", [1.0, -1.0])
@pytest.mark.parametrize("sensor", [1.0, -1.0])
def test_bench_measures_the_sign_of_the_wired_loop(actuator, sensor):
    bench = bench_polarity_test(actuator_sign=actuator, sensor_sign=sensor)
    wired = wired_spec(actuator_sign=actuator, sensor_sign=sensor)
    assert bench.measured_sign == np.sign(wired.b_p) == actuator * sensor


def test_bench_bad_inputs_are_named():
    cases = [(dict(u_test=0.0), "u_test"), (dict(u_test="0.1"), "u_test"), (dict(duration=-0.1), "duration"),
             (dict(duration=5.0), "duration"), (dict(displacement=0.0), "displacement"),
             (dict(sensor_sign=0.5), "sensor_sign"), (dict(actuator_sign="reversed"), "actuator_sign"),
             (dict(samples=1), "samples"), (dict(samples=2.5), "samples"), (dict(sign=-1), "sign_b")]
    for kwargs, name in cases:
        with pytest.raises(mrac_lesson.MRACInputError, match=f"'{name}'"):
            bench_polarity_test(**kwargs)


def test_wired_spec_right_wiring_is_the_spec_and_bad_signs_are_named():
    assert wired_spec() is mrac_lesson.LESSON_EXAMPLE
    assert wired_spec(actuator_sign=-1).b_p == -2.0 and tuple(wired_spec(actuator_sign=-1).initial_state()[:2]) == (0.7, -0.4)
    assert wired_spec(b_p=-3.0, sensor_sign=-1).b_p == 3.0
    for kwargs, name in [(dict(sensor_sign=2), "sensor_sign"), (dict(actuator_sign=None), "actuator_sign")]:
        with pytest.raises(mrac_lesson.MRACInputError, match=f"'{name}'"):
            wired_spec(**kwargs)
