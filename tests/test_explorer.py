"""The explorer driven headless, through its public face: the controls, the status line, the picture it sends.

The picture is the canvas's ``scene`` (each panel's limits, ticks, title and marks, and the curves'
samples, read back with ``figure.curve(i)``) and the PNG its display carries for readers without a kernel.
"""

import base64
import io
import math
import threading
import warnings

import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from IPython.core.formatters import format_display_data
from PIL import Image

import mrac_lesson
from mrac_lesson import LESSON_EXAMPLE, MRACInputError
from mrac_lesson.widgets.canvas import decade_ticks, linear_ticks, symlog
from mrac_lesson.widgets.explorer import BP_VALUES, FIGURE_BOUNDS, SIGN_CHOICES, Explorer, envelope
from conftest import LESSON_FINAL_ERROR_NORM, WRONG_SIGN_SAMPLES, WRONG_SIGN_T_STOP

CONTROLS = ("gamma_0", "gamma_1", "gamma_2", "gamma_scale", "b_p", "sign_b", "reference", "ref_amplitude",
            "ref_frequency", "t_final", "reset")


@pytest.fixture(scope="module")
def explorer():
    return Explorer()


def picture(explorer):
    """What the page is sent: the scene without its buffer, plus the buffer's bytes."""
    scene = dict(explorer.figure.scene)
    return repr({k: v for k, v in scene.items() if k != "data"}) + bytes(scene["data"]).hex()


def same_loop(a, b):
    """Two specs that set up the same run (Gamma=None and Gamma=diag(8, 8, 5) alike)."""
    plain = lambda s: s.replace(Gamma=s.Gamma_matrix, Q=s.Q_matrix, x0=s.initial_state()[:s.order])  # noqa: E731
    return plain(a) == plain(b)


def shown_spec(explorer):
    """The settings the controls say: the run on display must be the run of these."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mrac_lesson.MRACWarning)  # an unresolved multisine, said once already
        return explorer.spec.replace(**explorer.parameters())


def curves(explorer, what):
    """The curves of the picture whose name (``explorer.panels``) is ``what``: [(t, y), ...]."""
    return [explorer.figure.curve(i) for i, row in enumerate(explorer.panels) if row[1] == what]


def test_starts_on_the_lesson_example(explorer):
    explorer.reset()
    res = explorer.result
    assert sorted(explorer.controls) == sorted(CONTROLS), "the explorer's controls"
    assert res.spec == shown_spec(explorer) and same_loop(res.spec, LESSON_EXAMPLE), "it opens on the example"
    assert f"{res.final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM, "the example's final error norm"
    assert f"{float(LESSON_FINAL_ERROR_NORM):.3e}" in explorer.status_line and "held: yes" in explorer.status_line
    assert explorer.status_line == Explorer.describe(res), "the status line describes the run"
    assert explorer.status_line in explorer.status.value.replace("&#x27;", "'"), "the status widget shows it"
    assert "<" not in explorer.status_line, "the status line is plain text, for print() in a notebook"
    assert 0.0 not in BP_VALUES and min(BP_VALUES) == -5.0 and max(BP_VALUES) == 5.0, "the b_p slider skips zero"
    scene = explorer.figure.scene
    assert len(scene["panels"]) == 6 and len(scene["lines"]) == len(explorer.panels), "six panels, every curve"
    assert all(not p["marks"] for p in scene["panels"]), "a run that did not stop has no stop mark"


def test_the_picture_is_the_run_on_display(explorer):
    explorer.reset()
    explorer.controls["b_p"].value = 3.0
    res = explorer.result
    (t, x1), = curves(explorer, "x1")
    assert t[0] == 0.0 and t[-1] == np.float32(res.t[-1]) and x1[-1] == np.float32(res.x[-1, 0]), \
        "the first state's curve should run from t = 0 to the run's end, ending on its last sample"
    points = 2 * explorer.width * explorer.dpi / 3
    assert t.size <= points + 2 * res.t.size / points + 4, "at most about two samples per pixel of a panel"
    (_, star_r), = curves(explorer, "θ*r")
    np.testing.assert_allclose(star_r, [4.0 / 3.0] * 2, rtol=1e-6, err_msg="theta_r* = b_m / b_p = 4/3 at b_p = 3")
    (_, v0), = curves(explorer, "V(0)")
    assert v0[0] == np.float32(res.V[0]), "the V(0) level is the run's V at t = 0"
    for panel in explorer.figure.scene["panels"]:
        (lo, hi), (start, end) = panel["y"], panel["x"]
        assert all(lo <= v <= hi for v, _ in panel["yticks"]), f"{panel['ylabel']}: a tick outside the limits"
        assert all(start <= v <= end for v, _ in panel["xticks"]), f"{panel['ylabel']}: a time tick outside the axis"
    for index, row in enumerate(explorer.panels):
        lo, hi = explorer.figure.scene["panels"][row[0]]["y"]
        _, y = explorer.figure.curve(index)
        assert lo <= y.min() and y.max() <= hi * (1 + 1e-6), f"{row[1]} leaves its panel's limits"


def test_wrong_sign_flip_shows_the_divergence_readably(explorer):
    explorer.reset()
    before, updates = picture(explorer), explorer.updates
    explorer.controls["sign_b"].value = -1.0
    res = explorer.result
    assert explorer.updates == updates + 1, "one run per change"
    assert res.diverged and res.t_stop == pytest.approx(WRONG_SIGN_T_STOP, abs=1e-12), "the wrong sign diverges"
    assert "implemented sign opposite to sgn b_p" in explorer.status_line
    shown_peak = np.abs(res.u[:-1]).max()  # the panels leave out the sample past the bound
    assert f"{WRONG_SIGN_T_STOP:.3f} s" in explorer.status_line and "samples" not in explorer.status_line and \
        f"peak |u| before the stop = {shown_peak:.3g}" in explorer.status_line, \
        f"the stop's time and the peak |u| the panels show, no sample count: {explorer.status_line}"
    assert res.t.size == WRONG_SIGN_SAMPLES and shown_peak < np.abs(res.u).max() / 1e3, \
        "the sample past the bound is orders of magnitude further: a peak taken over it would not be the panels'"
    assert "color:#b00" in explorer.status.value, "a stop is said in red"
    assert picture(explorer) != before, "the picture changes"
    panels = explorer.figure.scene["panels"]
    assert all(p["marks"] == [res.t_stop] for p in panels), "every panel marks the stop"
    assert all(p["x"][1] == pytest.approx(1.15 * res.t_stop) for p in panels), "the time axis ends past the stop"
    for p in panels[:5]:  # readable: decades, a handful of ticks inside the limits
        labels = [label for _, label in p["yticks"]]
        assert any("10^" in label for label in labels) and len(labels) <= 11, f"{p['ylabel']}: {labels}"
        assert all(p["y"][0] <= v <= p["y"][1] for v, _ in p["yticks"]), f"{p['ylabel']}: a tick outside"
    (_, x2), = curves(explorer, "x2")
    n = res.t.size - 1  # the sample past the bound is left out
    np.testing.assert_allclose(x2[-1], symlog(res.x[n - 1, 1]), rtol=1e-5, err_msg="x2 ends on its last sample "
                               "inside the bound, on the symmetric-log scale")
    explorer.controls["sign_b"].value = 1.0
    assert explorer.result.success and "held: yes" in explorer.status_line, "the right sign again"
    assert all(not p["marks"] for p in explorer.figure.scene["panels"]), "no stop mark after a run that did not stop"


def test_every_control_redraws_once(explorer):
    explorer.reset()
    for name, value in [("gamma_0", 2.0), ("gamma_1", 30.0), ("gamma_2", 0.5), ("gamma_scale", 3.0),
                        ("b_p", 0.7), ("reference", "multisine"), ("ref_amplitude", 2.0), ("ref_frequency", 0.5),
                        ("t_final", 12.0), ("b_p", -1.3)]:
        before, updates = picture(explorer), explorer.updates
        explorer.controls[name].value = value
        assert explorer.updates == updates + 1, f"{name}: one run per change"
        assert picture(explorer) != before, f"{name}: the picture changes"
        assert explorer.last_error is None, explorer.status_line
        assert explorer.result.spec == shown_spec(explorer), f"{name}: the run is the controls' run"
    assert explorer.result.diverged and explorer.result.sign_mismatch, "b_p < 0 with s_b = +1 is the wrong sign"
    assert explorer.result.t_final == 12.0
    explorer.controls["sign_b"].value = -1.0
    assert explorer.result.success and explorer.result.t[-1] == 12.0
    assert explorer.parameters()["Gamma"] == pytest.approx([6.0, 90.0, 1.5]), "each Gamma entry times the scale"
    updates = explorer.updates
    explorer.controls["reset"].click()
    assert explorer.updates == updates + 1, "the reset moves every control back with one run"
    assert explorer.parameters()["b_p"] == 2.0 and same_loop(explorer.result.spec, LESSON_EXAMPLE)


def test_setting_a_control_to_its_value_or_a_hair_off_it_runs_nothing(explorer):
    explorer.reset()
    updates, before = explorer.updates, picture(explorer)
    explorer.controls["b_p"].value = 2.0
    explorer.controls["gamma_0"].value = 8.0 * (1 + 4e-16)  # as a page sends back 10 ** log10(8)
    assert explorer.updates == updates and picture(explorer) == before, "no new run for the same settings"


def test_frequency_is_disabled_where_it_does_nothing(explorer):
    explorer.reset()
    assert explorer.controls["ref_frequency"].disabled, "a step has no frequency"
    explorer.controls["reference"].value = "sine"
    assert not explorer.controls["ref_frequency"].disabled, "a sine has one"
    assert Explorer(reference=math.cos).controls["ref_frequency"].disabled, "the spec's own r(t) has none to set"


def test_an_unresolved_command_is_said_in_the_status_not_raised(explorer):
    explorer.reset()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        explorer.controls["reference"].value = "multisine"
        explorer.controls["ref_frequency"].value = 4.0  # harmonics up to 28 Hz: 18 samples per period
    assert not [w for w in caught if issubclass(w.category, mrac_lesson.MRACWarning)], "no warning escapes"
    assert explorer.result is not None and explorer.last_error is None
    assert explorer.status_line.startswith(Explorer.describe(explorer.result))
    assert "not resolved" in explorer.status_line and "'ref_frequency'" in explorer.status_line
    assert "color:#b00" in explorer.status.value
    explorer.reset()
    assert "not resolved" not in explorer.status_line


# --- the settings it is given are the settings it runs (issue 21, item 4) -----------------------------------------

def test_settings_outside_a_sliders_range_are_held_and_reset_returns_to_them():
    ex = Explorer(ref_amplitude=-1.0, t_final=100.0, Gamma=[1000.0, 8.0, 5.0], ref_frequency=7.0, width=7.5, height=5)
    for name, value in (("ref_amplitude", -1.0), ("t_final", 100.0), ("gamma_0", 1000.0), ("ref_frequency", 7.0)):
        assert ex.controls[name].value == value, f"{name} should show {value}, not a clamped value"
    assert ex.result.t_final == 100.0 and ex.result.spec.ref_amplitude == -1.0, "the run is the one asked for"
    assert ex.parameters()["Gamma"] == [1000.0, 8.0, 5.0]
    ex.controls["t_final"].value = 30.0
    ex.controls["gamma_0"].value = 2.0
    ex.reset()
    assert ex.parameters() == dict(Gamma=[1000.0, 8.0, 5.0], b_p=2.0, sign_b=1.0, nussbaum=None, reference="step",
                                   ref_amplitude=-1.0, ref_frequency=7.0, t_final=100.0), "reset returns to them"


def test_a_command_given_as_a_function_is_run_and_kept():
    ex = Explorer(reference=math.cos, t_final=5.0, width=7.5, height=5)
    assert ex.controls["reference"].value is math.cos and ex.result.spec.reference is math.cos, \
        "the spec's r(t) should be run, not replaced by a step"
    ex.controls["reference"].value = "square"
    ex.reset()
    assert ex.parameters()["reference"] is math.cos, "reset returns to the spec's r(t)"


@pytest.mark.parametrize("changes, parameter", [
    (dict(dpi=9000), "dpi"), (dict(dpi=1), "dpi"), (dict(width=100.0), "width"), (dict(height=0.5), "height"),
    (dict(dpi=0), "dpi"), (dict(b_p=7.0), "b_p"), (dict(Gamma=[[8, 1, 0], [1, 8, 0], [0, 0, 5]]), "Gamma")])
def test_what_no_control_can_hold_is_refused_by_name(changes, parameter):
    with pytest.raises(MRACInputError) as info:
        Explorer(**changes)
    assert info.value.parameter == parameter, f"{changes} should be refused as {parameter!r}: {info.value}"


def test_the_figure_size_bounds_are_the_ones_said():
    lo, hi = FIGURE_BOUNDS["dpi"]
    assert Explorer(dpi=lo, width=15.0, height=10.0).dpi == lo and Explorer(dpi=hi, width=4.0, height=3.0).dpi == hi
    (w_lo, _), (_, h_hi) = FIGURE_BOUNDS["width"], FIGURE_BOUNDS["height"]
    with pytest.raises(MRACInputError, match="'width'"):
        Explorer(width=(w_lo - 1) / 80)
    with pytest.raises(MRACInputError, match="'height'"):
        Explorer(height=(h_hi + 1) / 80)


def test_another_spec():
    spec = LESSON_EXAMPLE.replace(b_p=-1.0, sign_b=-1.0, t_final=5.0, Gamma=[4.0, 4.0, 2.0])
    ex = Explorer(spec, width=7.5, height=5, dpi=80)
    assert ex.result.spec == spec and ex.result.success, "the explorer runs the spec it is given"
    assert ex.parameters()["Gamma"] == pytest.approx([4.0, 4.0, 2.0])
    assert same_loop(Explorer(t_final=3.0, width=7.5, height=5).result.spec, LESSON_EXAMPLE.replace(t_final=3.0))


def test_the_sign_control_offers_the_sign_choices():
    ex = Explorer(width=7.5, height=5)
    assert tuple(ex.controls["sign_b"].options) == SIGN_CHOICES, "the sign control's choices are SIGN_CHOICES"
    assert ex.controls["sign_b"].description == "ŝ_b (law)", "the implemented sign, in the notation of 00's table"
    assert "<small>" not in ex.admissible.value and "admissible set B+ = [0.1, 5]" in ex.admissible.value, \
        "the admissible set, at the size of the other text"


def test_the_nussbaum_choice_runs_one_law_on_both_signs_and_shows_its_own_term():
    ex = Explorer(t_final=5.0, width=7.5, height=5)
    ex.controls["sign_b"].value = "nussbaum"
    for b_p in (2.0, -2.0):
        ex.controls["b_p"].value = b_p
        res = ex.result
        assert res.spec.nussbaum is not None and res.loop.plant.b_p == b_p, f"the Nussbaum law runs on b_p = {b_p}"
        assert res.success and "Nussbaum law, no sign used" in ex.status_line, f"b_p = {b_p}: {ex.status_line}"
        titles = ["".join(text for text, _ in panel["title"]) for panel in ex.figure.scene["panels"]]
        assert titles[1].startswith("Applied N(κ)×") and titles[4].startswith("Nussbaum term"), titles
        rows = {row[1]: index for index, row in enumerate(ex.panels)}
        _, applied = ex.figure.curve(rows["θ̂r"])
        np.testing.assert_allclose(applied[-1], res.N[-1] * res.theta[-1, -1], rtol=1e-5,
                                   err_msg="panel 1 shows the applied gains N(kappa) theta_hat")
        levels = [ex.figure.curve(rows[name])[1][0] for name in ("θ*x1", "θ*x2", "θ*r")]
        np.testing.assert_allclose(levels, res.theta_star, rtol=1e-6, err_msg="their dashed levels are theta*")
        _, shown = ex.figure.curve(rows["mixed term"])
        assert np.max(np.abs(shown)) == pytest.approx(np.max(np.abs(res.nussbaum_term)), rel=1e-6), \
            "panel 4 shows the Nussbaum term of V_dot"
    ex.reset()
    assert ex.controls["sign_b"].value == 1.0 and ex.result.spec.nussbaum is None, "reset returns to s_b = +1"
    assert Explorer(nussbaum=1.0, t_final=2.0, width=7.5, height=5).controls["sign_b"].value == "nussbaum", \
        "a spec with the Nussbaum law starts on that choice"


def test_a_b_p_typed_into_its_box_is_applied_or_refused_by_name(explorer):
    explorer.reset()
    updates = explorer.updates
    explorer.b_p_box.value = 0.7
    assert explorer.controls["b_p"].value == 0.7 and explorer.result.spec.b_p == 0.7, "a value of the grid is run"
    assert explorer.updates == updates + 1 and "Invalid" not in explorer.status_line, "with one run"
    for typed in (0.75, 0.0, 7.0, -5.5):
        updates, before = explorer.updates, picture(explorer)
        explorer.b_p_box.value = typed
        assert explorer.updates == updates and picture(explorer) == before, f"b_p = {typed}: no run, the same picture"
        assert explorer.controls["b_p"].value == 0.7 and explorer.b_p_box.value == 0.7, \
            f"b_p = {typed}: the slider stays and the box shows the b_p of the run on display"
        assert "Invalid input: parameter 'b_p'" in explorer.status_line and f"got {typed:g}" in explorer.status_line, \
            f"b_p = {typed} should be refused naming b_p and the value: {explorer.status_line}"
        assert explorer.status_line.startswith(Explorer.describe(explorer.result)), "the run's line is kept"
        assert "color:#b00" in explorer.status.value, "a refusal is said in red"
    explorer.controls["b_p"].value = -1.3
    assert explorer.b_p_box.value == -1.3 and "Invalid" not in explorer.status_line, "the box follows the slider"


def test_the_reset_sends_its_picture_before_moving_the_controls():
    explorer = Explorer(width=7.5, height=5)
    explorer.controls["gamma_0"].value = 2.0
    explorer.controls["sign_b"].value = -1.0
    order = []
    explorer.figure.observe(lambda change: order.append("picture"), names="scene")
    for name in ("gamma_0", "sign_b"):
        explorer.controls[name].observe(lambda change, name=name: order.append(name), names="value")
    explorer.controls["reset"].click()
    assert order[0] == "picture" and order.count("picture") == 1 and {"gamma_0", "sign_b"} <= set(order), \
        f"one picture, sent before the controls' moves (each a message the page handles before the next): {order}"
    assert explorer.result.spec == shown_spec(explorer) and same_loop(explorer.result.spec, LESSON_EXAMPLE)


@pytest.mark.parametrize("size, pixels", [(dict(), (1040, 416)), (dict(width=7.5, height=5), (1040, 693))])
def test_its_display_in_the_reading_copy_carries_a_png_of_the_panels(size, pixels, monkeypatch):
    ex = Explorer(sign_b=-1.0, **size)
    data, _metadata = format_display_data(ex)
    assert "image/png" not in data and data["text/plain"] == ex.status_line, \
        "a live page gets the app and the status line, and waits for no picture"
    monkeypatch.setenv(mrac_lesson.flags.READING_COPY, "1")
    with matplotlib.rc_context(mrac_lesson.plotting.PROJECTOR_STYLE):  # as in a notebook (savefig.dpi 150)
        data, _metadata = format_display_data(ex)  # what IPython shows of it
    assert "application/vnd.jupyter.widget-view+json" in data, "the live app"
    assert data["text/plain"] == ex.status_line, "the status line for a text viewer"
    image = Image.open(io.BytesIO(base64.b64decode(data["image/png"])))
    assert image.size == pixels, f"{size}: a PNG of {pixels} pixels (the default's as many as the live figure's), " \
                                 f"got {image.size}"
    assert min(image.info["dpi"]) >= 79.5, f"{size}: at least 80 dots per inch, or its text is too small; got " \
                                           f"{image.info['dpi']}"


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
        old_value, updates, previous = control.value, explorer.updates, explorer.result
        control.value = value
        changed = control.value != old_value and not (isinstance(old_value, float) and
                                                      abs(control.value - old_value) <= 1e-12 * abs(old_value))
        assert explorer.updates == updates + (1 if changed else 0), f"{name}: one run per change, none without"
        assert explorer.last_error is None, explorer.status_line
        assert explorer.result is not None and (explorer.result is previous or changed), name
    res, params = explorer.result, explorer.parameters()
    # a slider's value may differ from the run's in the last bits (a value the page sends back is no new run)
    scalars = ("ref_amplitude", "ref_frequency", "t_final")
    for name in scalars:
        assert getattr(res.spec, name) == pytest.approx(params[name], rel=1e-12), f"{name}: the controls' value"
    near = {name: params[name] for name in ("Gamma", *scalars)}
    assert res.spec.replace(**near) == shown_spec(explorer), "the run on display is the controls' run"
    assert res.loop.plant.b_p == params["b_p"] and res.loop.sign_b == params["sign_b"]
    np.testing.assert_allclose(np.diag(res.loop.Gamma), params["Gamma"], err_msg="Gamma is the sliders' Gamma")
    assert explorer.status_line.startswith(Explorer.describe(res)), "the run's line first, then any warning"
    (t, _), = curves(explorer, "x1")
    end = res.t[-2] if res.t_stop is not None and res.t.size > 1 else res.t[-1]
    assert t[-1] == np.float32(end), "the picture is this run's"
    marks = explorer.figure.scene["panels"][0]["marks"]
    assert marks == ([res.t_stop] if res.t_stop is not None else []), "a stop is marked, and only a stop"
    assert ("final tracking error" if res.success else res.message) in explorer.status_line
    if res.sign_mismatch:
        assert "implemented sign opposite to sgn b_p" in explorer.status_line


def test_two_threads_never_draw_at_once(explorer):
    # a kernel may deliver the widgets' messages on another thread than the cells' (JupyterLab's subshells)
    explorer.reset()
    errors = []

    def drag(name, values):
        try:
            for value in values:
                explorer.controls[name].value = value
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=drag, args=("b_p", [1.0, 1.5, 2.5, 3.0] * 3)),
               threading.Thread(target=drag, args=("sign_b", [-1.0, 1.0] * 6))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    assert not errors and explorer.last_error is None, (errors, explorer.status_line)
    explorer.update()
    assert explorer.result.spec == shown_spec(explorer), "after both drags, the controls' run is on display"


def test_an_explorer_may_open_on_a_diverging_loop():
    ex = Explorer(sign_b=-1.0, width=7.5, height=5)
    assert ex.last_error is None and ex.result.diverged and "diverged at t =" in ex.status_line, ex.status_line
    ex.controls["sign_b"].value = 1.0
    assert ex.result.success and ex.last_error is None, ex.status_line


@pytest.mark.parametrize("size", [1600, 1601, 8856, 8857, 10001, 12000, 30001])
def test_the_display_envelope_keeps_the_ends_and_the_peaks(size):
    t = np.linspace(0.0, 20.0, size)
    y = np.sin(7.0 * t) * np.exp(0.1 * t) + 1e-3 * np.cos(311.0 * t)
    te, ye = envelope(t, y)
    assert (te[0], ye[0], te[-1], ye[-1]) == (t[0], y[0], t[-1], y[-1]), "the first and last samples are drawn"
    assert ye.max() == y.max() and ye.min() == y.min(), "the peaks are drawn"
    assert np.all(np.diff(te) > 0) and te.size <= 1600 + 2 * size // 1600 + 4, "in time order, about 1600 points"


def test_ticks_end_the_limits_and_read_plainly():
    (lo, hi), ticks = linear_ticks(-0.43, 1.19)
    assert lo <= -0.43 and hi >= 1.19 and (ticks[0][0], ticks[-1][0]) == (lo, hi), "limits on ticks around the data"
    assert [label for _, label in ticks] == ["−0.5", "0", "0.5", "1.0", "1.5"], ticks
    (lo, hi), ticks = decade_ticks(-5.3, 0.2)
    assert (lo, hi) == (-6.0, 1.0) and ("10^-6", "1") == (ticks[0][1], ticks[-1][1]), ticks
    (lo, hi), ticks = decade_ticks(float(symlog(-2e3)), float(symlog(30.0)), signed=True)
    labels = [label for _, label in ticks]
    assert lo == pytest.approx(float(symlog(-1e4))) and hi == pytest.approx(float(symlog(100.0))), (lo, hi)
    assert "0" in labels and "−10^3" in labels and all(lo <= v <= hi for v, _ in ticks), labels


def test_the_png_for_readers_without_a_kernel_follows_the_nussbaum_choice():
    from mrac_lesson.widgets.plotting import explorer_figure

    res = mrac_lesson.simulate(nussbaum=1.0, t_final=2.0)
    axes = explorer_figure(res, 7.5, 5.0, 80).axes
    np.testing.assert_allclose(axes[1].lines[0].get_ydata(), res.N * res.theta[:, 0],
                               err_msg="panel 1 should show the applied gains N(kappa) theta_hat")
    np.testing.assert_allclose(axes[4].lines[0].get_ydata(), res.nussbaum_term,
                               err_msg="panel 4 should show the Nussbaum term of V_dot")
    assert "Nussbaum" in axes[4].lines[0].get_label(), axes[4].lines[0].get_label()
