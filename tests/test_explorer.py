"""The explorer driven headless: every control value gives a fresh figure and an honest status."""

import hashlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mrac_lesson
from mrac_lesson.explorer import BP_VALUES, Explorer


@pytest.fixture(scope="module")
def explorer():
    return Explorer()


def digest(explorer):
    return hashlib.sha256(explorer.image.value).hexdigest()


def test_starts_on_the_lesson_example(explorer):
    explorer.reset()
    res = explorer.result
    assert f"{res.final_error_norm:.6e}" == "3.254382e-06"
    assert "3.254e-06" in explorer.status.value and "held: yes" in explorer.status.value
    assert explorer.image.value[:8] == b"\x89PNG\r\n\x1a\n"
    assert 0.0 not in BP_VALUES and min(BP_VALUES) == -5.0 and max(BP_VALUES) == 5.0


def test_wrong_sign_flip_shows_the_divergence(explorer):
    explorer.reset()
    before = digest(explorer)
    explorer.controls["sign"].value = -1.0
    assert explorer.result.diverged
    assert "implemented sign opposite to sgn b_p" in explorer.status.value
    assert "1.436 s" in explorer.status.value
    assert digest(explorer) != before
    explorer.controls["sign"].value = 1.0
    assert explorer.result.success and "held: yes" in explorer.status.value


def test_every_control_redraws(explorer):
    explorer.reset()
    for name, value in [("gamma_0", 2.0), ("gamma_1", 30.0), ("gamma_2", 0.5), ("gamma_scale", 3.0),
                        ("bp", 0.7), ("reference", "multisine"), ("ref_amplitude", 2.0), ("ref_frequency", 0.5),
                        ("t_final", 12.0), ("bp", -1.3)]:
        before = digest(explorer)
        explorer.controls[name].value = value
        assert digest(explorer) != before, name
        assert explorer.last_error is None
    # b_p < 0 with s_b = +1 is the wrong sign: the explorer says so
    assert explorer.result.diverged and explorer.result.sign_mismatch
    assert explorer.result.t_final == 12.0
    explorer.controls["sign"].value = -1.0
    assert explorer.result.success and explorer.result.t[-1] == 12.0
    assert explorer.parameters()["gamma"] == pytest.approx([6.0, 90.0, 1.5])
    explorer.controls["reset"].click()
    assert explorer.parameters()["bp"] == 2.0 and explorer.result.success


def test_figure_matches_the_run_on_display(explorer):
    explorer.reset()
    explorer.controls["bp"].value = 3.0
    lines = explorer._lines
    np.testing.assert_allclose(lines["theta_star"][2].get_ydata(), [4.0 / 3.0] * 2)
    t, v = lines["V"][0].get_data()
    assert t[-1] == explorer.result.t[-1] and v[0] == explorer.result.V[0]


controls = st.fixed_dictionaries({
    "gamma_0": st.floats(0.01, 100.0), "gamma_1": st.floats(0.01, 100.0), "gamma_2": st.floats(0.01, 100.0),
    "gamma_scale": st.sampled_from([0.01, 1.0, 100.0]) | st.floats(0.01, 100.0),
    "bp": st.sampled_from(BP_VALUES), "sign": st.sampled_from([1.0, -1.0]),
    "reference": st.sampled_from(["step", "sine", "square", "multisine"]),
    "ref_amplitude": st.floats(0.1, 3.0), "ref_frequency": st.floats(0.01, 5.0), "t_final": st.floats(2.0, 60.0),
})


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(values=controls)
def test_no_control_combination_raises_or_goes_stale(explorer, values):
    for name, value in values.items():
        before = explorer.updates
        explorer.controls[name].value = value
        assert explorer.last_error is None, explorer.status.value
        assert explorer.updates >= before
    res = explorer.result
    assert res is not None
    params = explorer.parameters()
    assert res.loop.plant.b_p == params["bp"] and res.loop.sign_b == params["sign"]
    np.testing.assert_allclose(np.diag(res.loop.Gamma), params["gamma"])
    # the figure is the rendering of this very run
    t, x = explorer._lines["x"][0].get_data()
    assert t[-1] == res.t[-1]
    if res.diverged:
        assert "diverged at t =" in explorer.status.value
        assert explorer._stop_marks[0].get_visible()
        if res.sign_mismatch:
            assert "implemented sign opposite to sgn b_p" in explorer.status.value
    else:
        assert "final tracking error" in explorer.status.value
        assert not explorer._stop_marks[0].get_visible()
