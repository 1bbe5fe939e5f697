"""Engineering checks (lesson section 15): monitors and the polarity flip."""

import numpy as np
import pytest

import mrac_lesson
from mrac_lesson.monitoring import Monitor, simulate_polarity_flip


def test_nominal_run_does_not_trip(lesson_run):
    assert not Monitor().check(lesson_run).tripped


def test_tight_limits_trip_at_the_first_violation(lesson_run):
    report = Monitor(u_max=0.5, e_max=10.0).check(lesson_run)
    first = lesson_run.t[np.argmax(np.abs(lesson_run.u) > 0.5)]
    assert report.tripped and report.t_trip == first and "u_max" in report.reason


def test_wrong_sign_trips_before_the_run_stops(wrong_sign_run):
    report = Monitor().check(wrong_sign_run)
    assert report.tripped and report.t_trip < wrong_sign_run.t_stop - 0.3


def test_polarity_flip_is_caught_before_the_blow_up():
    flip = simulate_polarity_flip(t_flip=5.0, t_final=20.0)
    assert flip.before.success and flip.after.diverged and flip.after.sign_mismatch
    assert flip.after.loop.plant.b_p == -2.0 and flip.after.loop.sign_b == 1.0
    assert 5.0 < flip.report.t_trip < flip.t_diverged < 7.0
    # the second segment starts where the first ended
    np.testing.assert_array_equal(flip.after.z[0], flip.before.z[-1])
    assert flip.t.size == flip.e.shape[0] == flip.u.size
    assert np.all(np.diff(flip.t) > 0)


def test_flip_from_a_negative_gain_breaks_the_loop_too():
    """B- plant with s_b = -1, rewired to b_p = +2 while s_b stays -1."""
    flip = simulate_polarity_flip(t_flip=5.0, t_final=20.0, bp=-2.0, sign=-1.0)
    assert flip.before.success and flip.after.diverged and flip.after.loop.plant.b_p == 2.0
    assert flip.report.tripped and flip.report.t_trip < flip.t_diverged


def test_bad_monitor_and_flip_arguments():
    with pytest.raises(mrac_lesson.MRACInputError, match="'u_max'"):
        Monitor(u_max=0.0)
    with pytest.raises(mrac_lesson.MRACInputError, match="'t_flip'"):
        simulate_polarity_flip(t_flip=25.0, t_final=20.0)
