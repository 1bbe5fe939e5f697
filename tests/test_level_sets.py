"""The picture of the proof (mrac_lesson/widgets/level_sets.py): level sets of V and a trajectory crossing them.

The drawn trajectory is V itself, recomputed from the drawn points; with the right sign it never rises above V(0)
and ends on the e = 0 axis, with the wrong sign it rises; the contours drawn are the levels asked for.
"""

import numpy as np
import pytest
from matplotlib.figure import Figure

import mrac_lesson as ml
from mrac_lesson.widgets.level_sets import draw_level_sets, weighted_sizes


@pytest.fixture(scope="module")
def example():
    return ml.simulate()


def axes():
    return Figure(figsize=(9, 5)).add_subplot()


def test_the_drawn_points_are_V_and_never_rise_above_V0(example):
    picture = draw_level_sets(axes(), example)
    x, y = picture.trajectory.get_data()
    V_drawn = 0.5 * (np.asarray(x) ** 2 + np.asarray(y) ** 2)
    assert np.allclose(V_drawn, example.V, rtol=1e-12, atol=1e-14), "the plane's radius is the package's V"
    assert V_drawn.max() <= V_drawn[0] * (1 + 1e-12), f"V rose above V(0): {V_drawn.max()} > {V_drawn[0]}"
    assert np.diff(V_drawn).max() <= 1e-12 * V_drawn[0], "V never increases along the drawn trajectory"
    assert x[-1] < 1e-4 and abs(y[-1] - np.sqrt(2 * example.V[-1])) < 1e-9, (
        "the run ends on the e = 0 axis, at the parameter error the theorem leaves")


def test_the_contours_drawn_are_the_levels_asked_for(example):
    asked = [1.5, 1.0, 1.25]
    picture = draw_level_sets(axes(), example, levels=asked)
    assert np.allclose(picture.levels, sorted(asked)) and np.allclose(picture.contours.levels, sorted(asked))
    for level, segments in zip(sorted(asked), picture.contours.allsegs):
        points = np.concatenate([seg for seg in segments if len(seg)])
        radius = np.hypot(points[:, 0], points[:, 1])
        assert np.allclose(radius, np.sqrt(2 * level), rtol=2e-3), f"the level V = {level} is a circle of radius sqrt(2V)"


def test_the_default_levels_run_from_the_last_V_to_V0(example):
    picture = draw_level_sets(axes(), example, count=4)
    assert picture.levels.size == 4
    assert np.isclose(picture.levels[0], example.V[-1]) and np.isclose(picture.levels[-1], example.V[0])


def test_with_the_wrong_sign_the_trajectory_crosses_outward():
    wrong = ml.simulate(sign_b=-1, t_final=1.2)
    picture = draw_level_sets(axes(), wrong)
    assert picture.V.max() > 1.5 * picture.V[0], "the wrong sign's run leaves the level set of V(0)"
    assert np.all(picture.t <= 1.2)


def test_t_max_cuts_the_trajectory_and_the_axes_are_labelled(example):
    ax = axes()
    picture = draw_level_sets(ax, example, t_max=5.0, view="quarter")
    assert picture.t[-1] <= 5.0 and picture.t.size == np.count_nonzero(example.t <= 5.0)
    assert ax.get_xlim()[0] == 0 and ax.get_ylim()[0] == 0, "the quarter view starts at the origin, V = 0"
    assert "e^TPe" in ax.get_xlabel() and "Gamma^{-1}" in ax.get_ylabel() and "units" in ax.get_xlabel()
    assert ax.get_legend() is not None


def test_weighted_sizes_are_the_two_parts_of_V(example):
    a, b = weighted_sizes(example)
    e, tt = example.e[0], example.theta_tilde[0]
    assert np.isclose(a[0] ** 2, e @ example.P @ e)
    assert np.isclose(b[0] ** 2, abs(example.loop.plant.b_p) * tt @ np.linalg.inv(example.loop.Gamma) @ tt)


@pytest.mark.parametrize("levels", [[-1.0], [0.0, 1.0], [np.nan], []])
def test_levels_that_are_not_values_of_V_are_refused(example, levels):
    with pytest.raises(ValueError, match="levels must be positive"):
        draw_level_sets(axes(), example, levels=levels)


def test_a_run_that_starts_with_no_tracking_error_is_drawn():
    start_on_model = ml.simulate(x0=(0.0, 0.0), t_final=5.0)
    picture = draw_level_sets(axes(), start_on_model)
    assert picture.a[0] == 0 and picture.V.max() <= picture.V[0] * (1 + 1e-12)
    assert picture.trajectory.axes.get_xlim()[1] > 0
