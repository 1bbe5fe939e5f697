"""The explorer driven headless: every control value gives a fresh figure and an honest status."""

import hashlib
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mrac_lesson
from mrac_lesson import LESSON_EXAMPLE, MRACInputError
from mrac_lesson.explorer import BP_VALUES, Explorer
from conftest import LESSON_FINAL_ERROR_NORM, WRONG_SIGN_SAMPLES, WRONG_SIGN_T_STOP

CONTROLS = ("gamma_0", "gamma_1", "gamma_2", "gamma_scale", "b_p", "sign_b", "reference", "ref_amplitude",
            "ref_frequency", "t_final", "reset")


@pytest.fixture(scope="module")
def explorer():
    return Explorer()


def digest(explorer):
    return hashlib.sha256(explorer.image.value).hexdigest()


def same_loop(a, b):
    """Two specs that set up the same run (Gamma=None and Gamma=diag(8, 8, 5) alike)."""
    plain = lambda s: s.replace(Gamma=s.Gamma_matrix, Q=s.Q_matrix, x0=s.initial_state()[:s.order])  # noqa: E731
    return plain(a) == plain(b)


def shown_spec(explorer):
    """The settings the controls say: the run on display must be the run of these."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mrac_lesson.MRACWarning)  # an unresolved multisine, said once already
        return explorer.spec.replace(**explorer.parameters())


def test_starts_on_the_lesson_example(explorer):
    explorer.reset()
    res = explorer.result
    assert sorted(explorer.controls) == sorted(CONTROLS)
    assert res.spec == shown_spec(explorer) and same_loop(res.spec, LESSON_EXAMPLE)
    assert f"{res.final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM
    assert f"{float(LESSON_FINAL_ERROR_NORM):.3e}" in explorer.status_line and "held: yes" in explorer.status_line
    assert explorer.status_line == Explorer.describe(res)
    assert explorer.status_line in explorer.status.value.replace("&#x27;", "'")
    assert "<" not in explorer.status_line  # plain text, for print() in a notebook
    assert explorer.image.value[:8] == b"\x89PNG\r\n\x1a\n"
    assert 0.0 not in BP_VALUES and min(BP_VALUES) == -5.0 and max(BP_VALUES) == 5.0


def test_wrong_sign_flip_shows_the_divergence(explorer):
    explorer.reset()
    before, updates = digest(explorer), explorer.updates
    explorer.controls["sign_b"].value = -1.0
    assert explorer.updates == updates + 1
    assert explorer.result.diverged and explorer.result.t_stop == pytest.approx(WRONG_SIGN_T_STOP, abs=1e-12)
    assert "implemented sign opposite to sgn b_p" in explorer.status_line
    assert f"{WRONG_SIGN_T_STOP:.3f} s" in explorer.status_line
    assert f"{WRONG_SIGN_SAMPLES} samples kept" in explorer.status_line
    assert "color:#b00" in explorer.status.value
    assert digest(explorer) != before
    assert explorer._stop_marks[0].get_visible()
    explorer.controls["sign_b"].value = 1.0
    assert explorer.result.success and "held: yes" in explorer.status_line
    assert not explorer._stop_marks[0].get_visible()


def test_every_control_redraws_once(explorer):
    explorer.reset()
    for name, value in [("gamma_0", 2.0), ("gamma_1", 30.0), ("gamma_2", 0.5), ("gamma_scale", 3.0),
                        ("b_p", 0.7), ("reference", "multisine"), ("ref_amplitude", 2.0), ("ref_frequency", 0.5),
                        ("t_final", 12.0), ("b_p", -1.3)]:
        before, updates = digest(explorer), explorer.updates
        explorer.controls[name].value = value
        assert explorer.updates == updates + 1, name
        assert digest(explorer) != before, name
        assert explorer.last_error is None
        assert explorer.result.spec == shown_spec(explorer), name
    # b_p < 0 with s_b = +1 is the wrong sign: the explorer says so
    assert explorer.result.diverged and explorer.result.sign_mismatch
    assert explorer.result.t_final == 12.0
    explorer.controls["sign_b"].value = -1.0
    assert explorer.result.success and explorer.result.t[-1] == 12.0
    assert explorer.parameters()["Gamma"] == pytest.approx([6.0, 90.0, 1.5])
    updates = explorer.updates
    explorer.controls["reset"].click()
    assert explorer.updates == updates + 1  # every control moves back, one redraw
    assert explorer.parameters()["b_p"] == 2.0 and explorer.result.success
    assert same_loop(explorer.result.spec, LESSON_EXAMPLE)


def test_setting_a_control_to_its_value_does_not_redraw(explorer):
    explorer.reset()
    updates, image = explorer.updates, explorer.image.value
    explorer.controls["b_p"].value = 2.0
    assert explorer.updates == updates and explorer.image.value == image


def test_frequency_is_disabled_for_a_step(explorer):
    explorer.reset()
    assert explorer.controls["ref_frequency"].disabled
    explorer.controls["reference"].value = "sine"
    assert not explorer.controls["ref_frequency"].disabled


def test_an_unresolved_command_is_said_in_the_status_not_raised(explorer):
    explorer.reset()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with explorer._held():
            explorer.controls["reference"].value = "multisine"
        explorer.controls["ref_frequency"].value = 4.0  # harmonics up to 28 Hz: 18 samples per period
    assert not [w for w in caught if issubclass(w.category, mrac_lesson.MRACWarning)]
    assert explorer.result is not None and explorer.last_error is None
    assert explorer.status_line.startswith(Explorer.describe(explorer.result))
    assert "not resolved" in explorer.status_line and "'ref_frequency'" in explorer.status_line
    assert "color:#b00" in explorer.status.value
    explorer.reset()
    assert "not resolved" not in explorer.status_line


def test_figure_matches_the_run_on_display(explorer):
    explorer.reset()
    explorer.controls["b_p"].value = 3.0
    lines = explorer._lines
    np.testing.assert_allclose(lines["theta_star"][2].get_ydata(), [4.0 / 3.0] * 2)
    t, v = lines["V"][0].get_data()
    assert t[-1] == explorer.result.t[-1] and v[0] == explorer.result.V[0]


def test_explorer_of_another_spec_and_its_refusals():
    spec = LESSON_EXAMPLE.replace(b_p=-1.0, sign_b=-1.0, t_final=5.0, Gamma=[4.0, 4.0, 2.0])
    ex = Explorer(spec, width=4, height=3, dpi=40)
    assert ex.result.spec == spec and ex.result.success
    assert ex.parameters()["Gamma"] == pytest.approx([4.0, 4.0, 2.0])
    assert same_loop(Explorer(t_final=3.0, width=4, height=3, dpi=40).result.spec, LESSON_EXAMPLE.replace(t_final=3.0))
    with pytest.raises(MRACInputError, match="'Gamma'.*diagonal"):
        Explorer(Gamma=[[8, 1, 0], [1, 8, 0], [0, 0, 5]])
    with pytest.raises(MRACInputError, match="'b_p'"):
        Explorer(b_p=7.0)
    with pytest.raises(MRACInputError, match="'dpi'"):
        Explorer(dpi=0)


controls = st.fixed_dictionaries({
    "gamma_0": st.floats(0.01, 100.0), "gamma_1": st.floats(0.01, 100.0), "gamma_2": st.floats(0.01, 100.0),
    "gamma_scale": st.sampled_from([0.01, 1.0, 100.0]) | st.floats(0.01, 100.0),
    "b_p": st.sampled_from(BP_VALUES), "sign_b": st.sampled_from([1.0, -1.0]),
    "reference": st.sampled_from(["step", "sine", "square", "multisine"]),
    "ref_amplitude": st.floats(0.1, 3.0), "ref_frequency": st.floats(0.01, 5.0), "t_final": st.floats(2.0, 60.0),
})


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(values=controls)
def test_no_control_combination_raises_or_goes_stale(explorer, values):
    for name, value in values.items():
        control = explorer.controls[name]
        old_value, updates = control.value, explorer.updates
        previous = explorer.result
        image, status = explorer.image.value, explorer.status_line
        control.value = value
        changed = control.value != old_value
        # one simulation and one redraw per change of a control, none when the value stayed
        assert explorer.updates == updates + (1 if changed else 0), name
        assert explorer.last_error is None, explorer.status_line
        res = explorer.result
        assert res is not None and res.spec == shown_spec(explorer), name
        if not changed:
            assert res is previous and explorer.image.value == image
        elif (res.status, round(res.t[-1], 2)) != (previous.status, round(previous.t[-1], 2)):
            # another outcome or another time span is another picture (the x axis moved) or another status
            # (a horizon that only moves the grid by a fraction of a step draws the same picture)
            assert explorer.image.value != image or explorer.status_line != status, name
    res = explorer.result
    params = explorer.parameters()
    assert res.loop.plant.b_p == params["b_p"] and res.loop.sign_b == params["sign_b"]
    np.testing.assert_allclose(np.diag(res.loop.Gamma), params["Gamma"])
    # the run's own line first, then any warning of the run (an unresolved command, ...)
    assert explorer.status_line.startswith(Explorer.describe(res))
    # the figure is the rendering of this very run
    t, x = explorer._lines["x"][0].get_data()
    assert t[-1] == res.t[-1]
    assert explorer._stop_marks[0].get_visible() == (res.t_stop is not None)
    if res.t_stop is not None:
        assert explorer._stop_marks[0].get_xdata()[0] == res.t_stop
    if res.success:
        assert "final tracking error" in explorer.status_line
    else:
        assert res.message in explorer.status_line
    if res.diverged:
        assert "diverged at t =" in explorer.status_line
    if res.sign_mismatch:
        assert "implemented sign opposite to sgn b_p" in explorer.status_line
