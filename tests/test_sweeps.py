"""mrac_lesson.topics.sweeps (grids over (b_p, Gamma scale), the heat-map plot, the Monte Carlo) and the slider widget
of mrac_lesson.widgets.sliders.

Runs are kept short (a few seconds of simulated time, small grids); the claims of 10_admissible_set at full size
are asserted in the notebook itself.
"""

import io

import numpy as np
import pytest
from matplotlib.figure import Figure

import mrac_lesson as ml
from mrac_lesson import sweeps
from mrac_lesson.widgets.sliders import FigureSliders

SHORT = ml.LESSON_EXAMPLE.replace(t_final=3.0)


@pytest.fixture(scope="module")
def grid():
    """b_p in B- and B+, three Gamma scales sharing the b_p ratio 2, the right sign."""
    return sweeps.gain_grid([-2.0, -1.0, 0.5, 1.0, 2.0], [0.5, 1.0, 2.0], spec=SHORT, progress=False)


@pytest.fixture(scope="module")
def wrong():
    return sweeps.gain_grid([0.5, 1.0, 2.0], [0.5, 1.0, 2.0], sign_b="wrong", spec=SHORT, progress=False)


# -- log_grid, along_diagonals ---------------------------------------------------------------------------------
def test_log_grid_by_ratio_steps_exactly_and_stops_at_hi():
    g = sweeps.log_grid(0.1, 100.0, ratio=2.0)
    assert np.allclose(g[1:] / g[:-1], 2.0) and g[0] == 0.1
    assert g[-1] <= 100.0 < g[-1] * 2.0 and g.size == 10
    assert sweeps.log_grid(0.2, 5.0, points=15)[-1] == pytest.approx(5.0)


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(lo=1.0, hi=0.5, points=3), "grid"),
    (dict(lo=0.1, hi=1.0), "grid"),
    (dict(lo=0.1, hi=1.0, ratio=2.0, points=3), "grid"),
    (dict(lo=0.1, hi=1.0, ratio=0.5), "ratio"),
    (dict(lo=0.1, hi=1.0, points=1), "points"),
    (dict(lo=-1.0, hi=1.0, points=3), "grid lo"),
])
def test_log_grid_rejects_bad_input_naming_it(kwargs, parameter):
    with pytest.raises(ml.MRACInputError) as info:
        sweeps.log_grid(**kwargs)
    assert info.value.parameter == parameter


@pytest.mark.parametrize("kwargs, parameter, words", [
    (dict(lo=0.1, hi=1.0, points=10**9), "points", "at most"),
    (dict(lo=0.1, hi=1.0, points=np.int64(5000)), "points", "at most"),
    (dict(lo=0.1, hi=1.0, ratio=1.0 + 1e-12), "ratio", "needs a ratio of at least"),
    (dict(lo=1e-40, hi=1e40, ratio=1.01), "ratio", "at most"),
])
def test_log_grid_refuses_a_grid_too_fine_before_building_it(kwargs, parameter, words):
    """A caller's typo (a ratio of 1.000000000001, a billion points) is refused up front, naming the parameter."""
    with pytest.raises(ml.MRACInputError) as info:
        sweeps.log_grid(**kwargs)
    assert info.value.parameter == parameter and words in str(info.value)
    assert sweeps.log_grid(0.1, 1.0, points=sweeps.MAX_AXIS_POINTS).size == sweeps.MAX_AXIS_POINTS
    needed = float(str(info.value).rsplit(" ", 1)[1]) if "needs a ratio" in str(info.value) else None
    if needed is not None:                                  # the ratio the message names is accepted
        assert sweeps.log_grid(kwargs["lo"], kwargs["hi"], ratio=needed * (1 + 1e-6)).size <= sweeps.MAX_AXIS_POINTS


def test_along_diagonals_pairs_cells_of_equal_index_sum():
    m = np.arange(12.0).reshape(3, 4)
    a, b = sweeps.along_diagonals(m)
    assert a.shape == b.shape == (2, 3)
    assert a[0, 0] == m[1, 0] and b[0, 0] == m[0, 1]
    with pytest.raises(ml.MRACInputError):
        sweeps.along_diagonals(np.arange(4.0))


# -- gain_grid -------------------------------------------------------------------------------------------------
def test_grid_runs_each_point_with_its_gain_scale_and_sign(grid):
    assert grid.shape == (5, 3) and grid.sweep.runs == 15
    j = grid.index(3, 2)                                     # b_p = 1, g = 2
    assert grid.sweep.b_p[j] == 1.0 and grid.sweep.sign_b[j] == 1.0
    assert np.allclose(grid.sweep.Gamma[j], 2.0 * np.diag([8.0, 8.0, 5.0]))
    assert np.array_equal(grid.sign_b, np.sign(grid.b_p))
    assert np.allclose(grid.gain_product, np.outer([2, 1, 0.5, 1, 2], [0.5, 1, 2]))


def test_spec_at_reruns_the_same_point(grid):
    res = ml.simulate(grid.spec_at(4, 0))
    assert res.spec.b_p == 2.0 and np.allclose(res.spec.Gamma_matrix, 0.5 * np.diag([8.0, 8.0, 5.0]))
    assert np.isclose(res.final_error_norm, grid.final_error_norm[4, 0], rtol=1e-12)


def test_error_depends_on_the_product_of_gain_and_scale_only(grid):
    """|b_p| g = 1 at (b_p, g) = (0.5, 2), (1, 1), (2, 0.5): the same e(t) summaries; b_p u the same too."""
    cells = [(2, 2), (3, 1), (4, 0)]
    for name in ("final_error_norm", "peak_e"):
        values = [grid.map(name)[c] for c in cells]
        assert np.allclose(values, values[0], rtol=1e-7), (name, values)
    forces = [grid.peak_u[c] * abs(grid.b_p[c[0]]) for c in cells]
    assert np.allclose(forces, forces[0], rtol=1e-7)
    assert not np.isclose(grid.peak_u[2, 2], grid.peak_u[4, 0], rtol=0.1)    # u itself is not invariant


def test_negative_twin_with_negative_sign_mirrors_the_positive_set(grid):
    for name in ("final_error_norm", "peak_e", "peak_u"):
        m = grid.map(name)
        assert np.allclose(m[0], m[4], rtol=1e-12) and np.allclose(m[1], m[3], rtol=1e-12)


def test_right_sign_grid_finishes_and_wrong_sign_blows_up(grid, wrong):
    assert grid.success.all() and np.isnan(grid.blow_up_time).all()
    assert np.array_equal(wrong.sign_b, -np.sign(wrong.b_p))
    t_lesson = wrong.blow_up_time[2, 1]                      # b_p = 2, g = 1: the lesson's wrong-sign run
    assert t_lesson == pytest.approx(ml.simulate(sign_b=-1).t_stop)
    assert np.isnan(wrong.final_error_norm[2, 1]), "a diverged run has no final error in the maps"
    assert np.all(np.isnan(wrong.blow_up_time[~wrong.diverged]))


def test_fixed_sign_is_used_for_every_row():
    g = sweeps.gain_grid([-2.0, 2.0], [1.0], sign_b=+1, spec=SHORT, progress=False)
    assert np.array_equal(g.sign_b, [1.0, 1.0]) and g.diverged[0, 0] and g.success[1, 0]


def test_rerun_repeats_the_selected_points_with_new_settings(wrong):
    survived = ~wrong.diverged
    assert survived.any()
    again = wrong.rerun(survived, t_final=60.0)
    assert again.runs == survived.sum() and again.spec.t_final == 60.0
    rows, cols = np.nonzero(survived)
    assert np.array_equal(again.b_p, wrong.b_p[rows]) and np.array_equal(again.sign_b, wrong.sign_b[rows])
    assert again.diverged.all(), "given 60 s the slow wrong-sign runs diverge too"
    with pytest.raises(ml.MRACInputError):
        wrong.rerun(np.zeros(wrong.shape, bool))
    with pytest.raises(ml.MRACInputError):
        wrong.rerun(np.ones(3, bool))


def test_t_settle_map_is_nan_exactly_where_the_error_is_still_outside_the_tolerance(grid):
    ts = grid.t_settle
    last = np.abs(grid.map(grid.sweep.z_final[:, :2] - grid.sweep.z_final[:, 2:4])).max(axis=-1)
    assert np.array_equal(np.isnan(ts), last > grid.sweep.settle_tol)


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(b_p=[0.0, 1.0], gamma_scale=[1.0]), "b_p"),
    (dict(b_p=[], gamma_scale=[1.0]), "b_p"),
    (dict(b_p=[1.0], gamma_scale=[-1.0]), "gamma_scale"),
    (dict(b_p=[1.0], gamma_scale=[1.0], sign_b="maybe"), "sign_b"),
    (dict(b_p=[1.0], gamma_scale=[1.0], sign_b=0.5), "sign_b"),
    (dict(b_p="big", gamma_scale=[1.0]), "b_p"),
])
def test_gain_grid_rejects_bad_input_naming_it(kwargs, parameter):
    with pytest.raises(ml.MRACInputError) as info:
        sweeps.gain_grid(spec=SHORT, progress=False, **kwargs)
    assert info.value.parameter == parameter


def test_gain_grid_refuses_a_grid_too_large_before_running_it(monkeypatch):
    """A 1000 x 1000 grid (a million runs) is refused with the size it would need, and nothing is simulated."""
    ran = []
    monkeypatch.setattr(sweeps, "simulate_batch", lambda *a, **k: ran.append(1))
    with pytest.raises(ml.MRACInputError) as info:
        sweeps.gain_grid(np.linspace(0.2, 5.0, 1000), np.geomspace(0.1, 100.0, 1000), spec=SHORT, progress=False)
    assert info.value.parameter == "gamma_scale" and "1,000,000 runs" in str(info.value) and not ran
    with pytest.raises(ml.MRACInputError) as info:                    # one axis too long by itself
        sweeps.gain_grid([1.0], np.geomspace(0.1, 100.0, sweeps.MAX_AXIS_POINTS + 1), spec=SHORT, progress=False)
    assert info.value.parameter == "gamma_scale" and not ran


def test_map_rejects_unknown_names_and_wrong_lengths(grid):
    with pytest.raises(ml.MRACInputError):
        grid.map("banana")
    with pytest.raises(ml.MRACInputError):
        grid.map(np.ones(4))


# -- plot_map --------------------------------------------------------------------------------------------------
def test_plot_map_draws_labelled_axes_and_a_colour_bar(grid):
    fig = Figure()
    ax = fig.add_subplot()
    mesh, bar = sweeps.plot_map(ax, grid, "final_error_norm", rows=grid.b_p > 0)
    assert "b_p" in ax.get_xlabel() and "g" in ax.get_ylabel()
    assert "(state units)" in bar.ax.get_ylabel()
    assert ax.get_xscale() == ax.get_yscale() == "log"
    assert mesh.get_array().size == 3 * 3
    fig.savefig(io.BytesIO(), format="png")                   # it renders


def test_plot_map_names_missing_cells_in_the_colour_bar(wrong):
    fig = Figure()
    ax = fig.add_subplot()
    _, bar = sweeps.plot_map(ax, wrong, "blow_up_time", missing="still bounded")
    label = bar.ax.get_ylabel()
    assert ("hatched grey: still bounded" in label) == bool((~wrong.diverged).any())
    assert ax.get_legend() is None, "no key on the axes: it would cover cells"


def test_plot_map_rejects_bad_rows_and_shapes(grid):
    ax = Figure().add_subplot()
    with pytest.raises(ml.MRACInputError):
        sweeps.plot_map(ax, grid, "peak_e", rows=np.zeros(5, bool))
    with pytest.raises(ml.MRACInputError):
        sweeps.plot_map(ax, grid, np.ones(4))


# -- Monte Carlo -----------------------------------------------------------------------------------------------
def test_sample_runs_is_reproducible_and_respects_the_ranges():
    a = sweeps.sample_runs(500, seed=3)
    b = sweeps.sample_runs(500, seed=3)
    c = sweeps.sample_runs(500, seed=4)
    assert all(np.array_equal(a[k], b[k]) for k in a) and not np.array_equal(a["b_p"], c["b_p"])
    assert np.all((np.abs(a["b_p"]) >= 0.2) & (np.abs(a["b_p"]) <= 5.0))
    assert np.array_equal(a["sign_b"], np.sign(a["b_p"])) and 0.3 < np.mean(a["b_p"] > 0) < 0.7
    assert a["a_p"].shape == (500, 2) and a["a_p"].min() >= -1.0 and a["a_p"].max() <= 3.0
    assert a["theta0"].shape == (500, 3) and np.abs(a["x0"]).max() <= 1.0
    one_sign = sweeps.sample_runs(100, seed=3, both_signs=False, b_set=(-5.0, -0.2))
    assert np.all(one_sign["b_p"] < 0) and np.all(one_sign["sign_b"] == -1)


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(runs=0, seed=1), "runs"),
    (dict(runs=2.5, seed=1), "runs"),
    (dict(runs=True, seed=1), "runs"),
    (dict(runs=10, seed="one"), "seed"),
    (dict(runs=10, seed=1, b_set=(-1.0, 1.0)), "b_lo"),
    (dict(runs=10, seed=1, a_range=(3.0, 1.0)), "a_range"),
    (dict(runs=10, seed=1, x0_range=-1.0), "x0_range"),
])
def test_sample_runs_rejects_bad_input_naming_it(kwargs, parameter):
    with pytest.raises(ml.MRACInputError) as info:
        sweeps.sample_runs(**kwargs)
    assert info.value.parameter == parameter


def test_monte_carlo_refuses_a_run_count_too_large():
    with pytest.raises(ml.MRACInputError) as info:
        sweeps.sample_runs(sweeps.MAX_MONTE_CARLO_RUNS + 1, seed=1)
    assert info.value.parameter == "runs" and "at most" in str(info.value)
    with pytest.raises(ml.MRACInputError) as info:
        sweeps.monte_carlo(10**12, seed=1, progress=False)
    assert info.value.parameter == "runs"
    with pytest.raises(ml.MRACInputError) as info:                     # few runs, but of an absurd order
        sweeps.sample_runs(1000, seed=1, n=10**6)
    assert info.value.parameter == "n" and "at most" in str(info.value)


@pytest.fixture(scope="module")
def mc():
    return sweeps.monte_carlo(60, seed=5, spec=ml.LESSON_EXAMPLE.replace(t_final=5.0), progress=False)


def test_lyapunov_values_match_the_simulated_V_at_start_and_end(mc):
    for j in (0, 17, 41):
        res = ml.simulate(mc.sweep.spec_of(j))
        assert np.isclose(mc.V0[j], res.V[0], rtol=1e-10)
        assert np.isclose(mc.V_final[j], res.V[-1], rtol=1e-9)
    with pytest.raises(ml.MRACInputError):
        sweeps.lyapunov_values(mc.sweep, np.zeros((3, 7)))


def test_monte_carlo_keeps_the_theorem_on_every_run(mc):
    assert mc.runs == 60 and mc.sweep.success.all()
    assert np.all(mc.V_final <= mc.V0) and np.all(mc.sweep.peak_e <= mc.error_bound)
    assert mc.elapsed > 0 and mc.runs_per_second > 0 and mc.seed == 5


def test_worst_case_picks_the_largest_among_finished_runs():
    sweep = ml.simulate_batch(SHORT, b_p=[2.0, 0.3, 2.0, 1.0], sign_b=[1.0, 1.0, -1.0, 1.0], progress=False)
    assert sweep.diverged[2]
    j = sweeps.worst_case(sweep)
    assert j == 1 and j == int(np.argmax(np.where(sweep.success, sweep.final_error_norm, -1)))
    assert sweeps.worst_case(sweep, by="peak_u") == 1
    with pytest.raises(ml.MRACInputError):
        sweeps.worst_case(sweep, by="banana")


def test_lyapunov_ratios_start_at_one_and_never_rise(mc):
    t, ratios = sweeps.lyapunov_ratios(mc.sweep, [0, 1, 2], every=5)
    assert ratios.shape == (3, t.size) and np.allclose(ratios[:, 0], 1.0)
    assert np.max(np.diff(ratios, axis=1)) <= 1e-12
    with pytest.raises(ml.MRACInputError):
        sweeps.lyapunov_ratios(mc.sweep, [60])
    with pytest.raises(ml.MRACInputError):
        sweeps.lyapunov_ratios(mc.sweep, [0], every=0)
    with pytest.raises(ml.MRACInputError) as info:                     # each index is a full simulation
        sweeps.lyapunov_ratios(mc.sweep, np.zeros(sweeps.MAX_FULL_RERUNS + 1, int))
    assert info.value.parameter == "indices" and "at most" in str(info.value)
    with pytest.raises(ml.MRACInputError):
        sweeps.lyapunov_ratios(mc.sweep, ["one"])


# -- the slider widget -----------------------------------------------------------------------------------------
def test_figure_sliders_redraw_on_change_and_carry_a_png():
    import ipywidgets as widgets

    calls = []

    def draw(fig, a):
        calls.append(a)
        fig.subplots().plot([0, 1], [0, a])
        return f"a = {a}"

    sliders = FigureSliders(draw, {"a": widgets.IntSlider(value=1, min=0, max=3)}, figsize=(3, 2))
    first = bytes(sliders.image.value)
    sliders.controls["a"].value = 3
    assert calls == [1, 3] and sliders.status_line == "a = 3" and bytes(sliders.image.value) != first
    bundle = sliders._repr_mimebundle_()
    data = bundle[0] if isinstance(bundle, tuple) else bundle
    assert "image/png" in data and data["text/plain"] == "a = 3"
    with pytest.raises(ml.MRACInputError):
        FigureSliders("not a function", {})
    assert not hasattr(sweeps, "FigureSliders"), "the widget lives in mrac_lesson.widgets.sliders"


def test_figure_sliders_draw_at_the_projector_style_size():
    """The PNG is drawn at 100 dpi under the projector style, whatever style is active: 12-14 pt text."""
    import ipywidgets as widgets
    import matplotlib

    sizes = {}

    def draw(fig, a):
        ax = fig.subplots()
        ax.plot([0, 1], [0, a])
        sizes["tick"] = ax.xaxis.get_ticklabels()[0].get_fontsize()
        sizes["label"] = ax.set_xlabel("t (s)").get_fontsize()

    with matplotlib.rc_context({"font.size": 6, "xtick.labelsize": 5, "axes.labelsize": 5}):
        sliders = FigureSliders(draw, {"a": widgets.IntSlider(value=1)})
    assert sliders.figure.dpi == 100 and sizes["tick"] >= 12 and sizes["label"] >= 12, sizes


def test_grid_viewer_shows_the_chosen_run(grid):
    viewer = sweeps.grid_viewer(grid, rows=grid.b_p > 0)
    assert "reached t_final" in viewer.status_line
    viewer.controls["j"].value = 0
    assert "g = 0.5" in viewer.status_line
