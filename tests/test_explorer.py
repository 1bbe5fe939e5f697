"""The explorer driven headless: every control value gives a fresh figure and an honest status."""

import asyncio
import hashlib
import io
import threading
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

import mrac_lesson
from mrac_lesson import LESSON_EXAMPLE, MRACInputError
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import mrac_lesson.widgets.explorer as explorer_module
from mrac_lesson.widgets.explorer import (BP_VALUES, FRAME_TILES, PREPARE_AFTER, Explorer, _envelope, _sticky_ylim, _tick_step,
                                  png_bytes)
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


def fresh_rendering(explorer):
    """The figure of the explorer's current state with every frame drawn anew (its frame cache emptied)."""
    tiles = dict(explorer._tiles)
    explorer._tiles.clear()
    explorer._render()
    image = explorer.image.value
    explorer._tiles.update(tiles)
    return image


def test_frames_from_the_cache_are_the_frames_drawn_anew():
    explorer = Explorer()
    reused = 0
    # the last two toggles meet the views of the first two again (a new scale takes fresh limits)
    for name, value in [("sign_b", -1.0), ("sign_b", 1.0), ("t_final", 45.0), ("t_final", 20.0),
                        ("ref_amplitude", 2.5), ("sign_b", -1.0), ("ref_amplitude", 1.0), ("sign_b", 1.0),
                        ("sign_b", -1.0), ("sign_b", 1.0)]:
        drawn, cached = explorer.frames_drawn, set(explorer._tiles)
        explorer.controls[name].value = value
        if {explorer._frame_key(i) for i in range(len(explorer._panels))} <= cached:
            assert explorer.frames_drawn == drawn, f"{name} = {value}: frames in the cache were drawn again"
            reused += 1
        assert explorer.image.value == fresh_rendering(explorer), f"{name} = {value}: cached frames differ"
    assert reused >= 2, "the toggles back and forth should have found their frames in the cache"
    assert len(explorer._tiles) <= FRAME_TILES


def test_frames_are_drawn_ahead_while_the_controls_rest():
    async def session():
        ex = Explorer()
        await ex.drawn_ahead()
        assert ex.frames_prepared > 0 and ex.preparation_error is None
        assert len(ex._tiles) <= FRAME_TILES
        drawn = ex.frames_drawn
        ex.controls["sign_b"].value = -1.0  # the view one step away: drawn ahead, so nothing to draw now
        assert ex.frames_drawn == drawn and ex.result.diverged
        # a change while the frames are being drawn ahead stops that work and starts the new view's
        ex.controls["sign_b"].value = 1.0
        await asyncio.sleep(PREPARE_AFTER + 0.01)
        generation = ex._generation
        ex.controls["ref_amplitude"].value = 2.0
        assert ex._generation == generation + 1
        await ex.drawn_ahead()
        assert ex.preparation_error is None and len(ex._tiles) <= FRAME_TILES
        drawn = ex.frames_drawn
        ex.controls["ref_amplitude"].value = 1.9  # one slider step away
        assert ex.frames_drawn == drawn
        assert ex.image.value == fresh_rendering(ex)

    asyncio.run(session())


def test_a_drag_finds_its_next_frame_drawn(monkeypatch):
    # only the drag's own next step is drawn ahead here: the views one step away wait for a rest of 60 s
    monkeypatch.setattr(explorer_module, "PREPARE_AFTER", 60.0)

    async def session():
        ex = Explorer(t_final=19.0)
        ex.controls["t_final"].value = 20.0  # the time axis stays 0-20 s; one more step (21 s) makes it 0-30 s
        nxt = ex._momentum({"owner": ex.controls["t_final"], "old": 19.0, "new": 20.0})
        assert nxt == ex._parameters_of(dict(ex._current_values(), t_final=21.0)), \
            "a slider moved from 19 to 20 should be expected at 21 next"
        for _ in range(300):  # until the drag's next frames are drawn (a few tenths of a second)
            await asyncio.sleep(0.01)
            if ex._pending is None or ex._pending[1].when() > asyncio.get_running_loop().time() + 30:
                break
        assert ex.frames_prepared >= 4 and ex.preparation_error is None, \
            "the next step's four panel frames (a new time axis) should have been drawn ahead"
        drawn = ex.frames_drawn
        ex.controls["t_final"].value = 21.0
        assert ex.frames_drawn == drawn, "the drag's next step should find every frame drawn"
        assert ex.figure.axes[0].get_xlim() == (0.0, 30.0)
        assert ex.image.value == fresh_rendering(ex), "the frames drawn ahead should be the frames drawn anew"
        # the toggle and the reset have no direction to go on in
        assert ex._momentum({"owner": ex.controls["sign_b"], "old": 1.0, "new": -1.0}) is None
        assert ex._momentum(None) is None
        # at the end of its range a slider has no next step
        top = ex.controls["t_final"].max
        assert ex._momentum({"owner": ex.controls["t_final"], "old": top - 1.0, "new": top}) is None

    asyncio.run(session())


def test_the_views_one_step_away_cover_every_enabled_control(explorer):
    explorer.reset()
    here = explorer.parameters()
    views = list(explorer._neighbours())
    changed = [tuple(sorted(k for k in view if view[k] != here[k])) for view in views]
    assert changed[0] == ("sign_b",), "the other sign should be prepared first"
    assert changed[-2:] == [("reference",), ("reference",)], "the other kinds of command should come last"
    for name in ("t_final", "ref_amplitude", "b_p"):
        assert changed.count((name,)) == 2, f"{name} one step down and one step up should be prepared"
    # a Gamma slider changes one entry of Gamma, the Gamma scale all three
    gamma_views = [view["Gamma"] for view, keys in zip(views, changed) if keys == ("Gamma",)]
    assert len(gamma_views) == 2 * 4, "each of the three Gamma sliders and the scale, one step either way"
    assert ("ref_frequency",) not in changed, "the frequency slider is disabled for a step: nothing to prepare"


def test_diverged_runs_of_nearby_settings_share_frames(monkeypatch):
    def walk(explorer):
        explorer.controls["sign_b"].value = -1.0
        drawn = explorer.frames_drawn
        for b_p in (2.1, 2.2, 2.3, 2.4, 2.5, 2.6, 2.7, 2.8):
            explorer.controls["b_p"].value = b_p
            res = explorer.result
            assert res.diverged, f"b_p = {b_p} with the wrong sign should diverge"
            n = res.t.size - 1  # the sample past the bound may leave the panel
            for ax, values in [(explorer._axes[0], res.x[:n]), (explorer._axes[1], res.theta[:n]),
                               (explorer._axes[2], res.V[:n]), (explorer._axes[4], res.u[:n])]:
                lo, hi = ax.get_ylim()
                assert lo <= values.min() and values.max() <= hi, f"b_p = {b_p}: {ax.get_ylabel()} leaves its limits"
        return explorer.frames_drawn - drawn

    shared = walk(Explorer())
    monkeypatch.setattr(Explorer, "_reuse_symlog_frames", lambda self, ranges: None)
    alone = walk(Explorer())
    assert shared < alone, f"frames in the cache should be reused: {shared} drawn with reuse, {alone} without"


def test_an_explorer_may_open_on_a_diverging_loop():
    explorer = Explorer(sign_b=-1.0)
    assert explorer.last_error is None and explorer.result.diverged, explorer.status_line
    assert "diverged at t =" in explorer.status_line, explorer.status_line
    assert all(ax.get_yscale() == "symlog" for ax in explorer._axes), "a diverged run is shown on symlog axes"
    explorer.controls["sign_b"].value = 1.0
    assert explorer.result.success and explorer.last_error is None, explorer.status_line


def test_new_y_limits_are_whole_tick_spacings():
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    _sticky_ylim(ax, -0.43, 1.19, fresh=True)
    lo, hi = ax.get_ylim()
    step = _tick_step((hi - lo) / 4)
    assert lo <= -0.43 and hi >= 1.19, "the limits should hold the data"
    assert np.isclose(lo / step, round(lo / step)) and np.isclose(hi / step, round(hi / step)), \
        f"limits {lo, hi} should be whole multiples of a tick spacing"
    _sticky_ylim(ax, -0.4, 1.1)
    assert ax.get_ylim() == (lo, hi), "limits the data still fill well should stay"
    _sticky_ylim(ax, -0.4, 2.0)
    lo, hi = ax.get_ylim()
    assert hi >= 2.0 + 0.25 * 2.4 and -1.0 <= lo <= -0.4, \
        f"data leaving at the top should get a quarter of their span as headroom there, got {lo, hi}"
    _sticky_ylim(ax, -0.01, 0.05)
    assert ax.get_ylim()[1] - ax.get_ylim()[0] < 0.2, "data filling under 30 % of the limits should get new ones"
    # data on one side of zero: a fifth of a spacing beyond it; nearby runs share their limits
    limits = set()
    for top in np.linspace(1.5, 1.7, 9):
        _sticky_ylim(ax, 0.0, top, fresh=True)
        limits.add(ax.get_ylim())
    assert limits == {(-0.1, 2.0)}, f"runs peaking at 1.5-1.7 should all get the limits (-0.1, 2.0), got {limits}"


def test_two_threads_never_draw_the_figure_at_once(explorer):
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
    explorer.update()  # the controls' final values, drawn once more
    assert explorer.result.spec == shown_spec(explorer)
    assert explorer.image.value == fresh_rendering(explorer)


def test_the_png_holds_the_canvas_pixels(explorer):
    explorer.reset()
    canvas = np.asarray(explorer.figure.canvas.buffer_rgba())
    assert (canvas[:, :, 3] == 255).all(), "the figure should be opaque"
    decoded = np.asarray(Image.open(io.BytesIO(explorer.image.value)))
    assert decoded.shape == canvas.shape and np.array_equal(decoded, canvas), "the PNG should hold the canvas"
    noise = np.random.default_rng(3).integers(0, 256, (7, 5, 4), dtype=np.uint8)
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png_bytes(noise)))), noise), "the PNG should hold any RGBA"


@pytest.mark.parametrize("size", [1600, 1601, 8856, 8857, 10001, 12000, 30001])
def test_the_display_envelope_keeps_the_ends_and_the_peaks(size):
    t = np.linspace(0.0, 20.0, size)
    y = np.sin(7.0 * t) * np.exp(0.1 * t) + 1e-3 * np.cos(311.0 * t)
    te, ye = _envelope(t, y)
    assert (te[0], ye[0], te[-1], ye[-1]) == (t[0], y[0], t[-1], y[-1]), "the first and last samples are drawn"
    assert ye.max() == y.max() and ye.min() == y.min(), "the peaks are drawn"
    assert np.all(np.diff(te) > 0) and te.size <= 1600 + 2 * size // 1600 + 4
