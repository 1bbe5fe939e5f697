"""The cross-implementation check (mrac_lesson/environments/cross_check.py): every environment agrees with the compiled core at
its tolerance on the three loops of the table, a wrong implementation is caught, the ode45 role is scipy's
solve_ivp RK45 at the lesson's tolerances, and the table and figures say what they show."""

import numpy as np
import pytest
from matplotlib.figure import Figure
from scipy.integrate import solve_ivp

import mrac_lesson as ml
from mrac_lesson import cross_check as cc
from mrac_lesson.environments.plain_loop import plain_mrac_rk4
from conftest import LESSON_FINAL_ERROR_NORM, LESSON_SAMPLES

CASES = cc.standard_cases()


@pytest.fixture(scope="module")
def checks():
    return {name: cc.cross_check(spec, case=name) for name, spec in CASES.items()}


def test_the_three_cases_are_the_ones_the_table_states():
    assert CASES["lesson example"] == ml.LESSON_EXAMPLE
    wrong = CASES["wrong sign, 1.3 s"]
    assert wrong.sign_mismatch and wrong.t_final == 1.3
    blow_up = ml.simulate(wrong.replace(t_final=2.0))
    assert blow_up.diverged and 1.3 < blow_up.t_stop < 1.5, blow_up.message
    third = ml.ClosedLoop(CASES["order 3"])
    assert third.order == 3 and not third.sign_mismatch and third.plant.b_p < 0
    assert np.max(np.linalg.eigvals(third.plant.A_p).real) > 0, "the third-order plant should be open-loop unstable"
    np.testing.assert_allclose(sorted(np.linalg.eigvals(third.model.A_m).real), [-3, -2, -1], atol=1e-9)


@pytest.mark.parametrize("case", list(CASES))
def test_every_environment_agrees_with_the_compiled_core(checks, case):
    check = checks[case]
    assert [row.environment for row in check.rows] == list(cc.ENVIRONMENTS)
    for row in check.rows:
        assert row.passed, f"{case}: {row.environment} deviates by {row.max_deviation:.3g} (scale {row.scale:.3g})"
        assert row.samples == check.spec.steps + 1
        assert row.final_deviation <= row.max_deviation
        assert row.seconds >= 0
    plain, core = check.row("plain script"), check.row("compiled")
    assert core.max_deviation == 0.0
    assert plain.max_deviation <= 1e-12 * plain.scale and plain.tolerance == 1e-12
    for name in ("adaptive solver", "block diagram", "symbolic"):
        row = check.row(name)
        assert row.tolerance == 1e-6 and row.max_deviation <= 1e-6 * row.scale
        assert row.max_deviation > plain.max_deviation, f"{name} should not agree to rounding: another integrator"


def test_the_example_prints_the_lessons_number_in_the_fixed_step_environments(checks):
    check = checks["lesson example"]
    assert check.row("compiled").samples == LESSON_SAMPLES
    for name in ("plain script", "compiled", "block diagram"):
        assert f"{check.runs[name].final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM, name
    assert check.passed


def test_the_wrong_sign_run_is_large_but_still_agrees(checks):
    check = checks["wrong sign, 1.3 s"]
    assert check.row("compiled").scale > 3, "the wrong-sign state has grown by 1.3 s"
    assert check.runs["compiled"].final_error_norm > 1.0
    assert check.passed


def test_a_wrong_implementation_is_caught():
    spec = ml.LESSON_EXAMPLE.replace(t_final=2.0)
    loop = ml.ClosedLoop(spec)
    core = ml.simulate(spec)
    t, z = plain_mrac_rk4(spec.a_p, spec.b_p * (1 + 1e-7), spec.a_m, spec.b_m, spec.sign_b, loop.Gamma, loop.P,
                          (0.7, -0.4), lambda t: 1.0, t_final=spec.t_final, dt=spec.h)
    worst, final, scale = cc.deviation(z, core.z)
    assert worst > cc.TOLERANCES["plain script"] * scale, "a gain off by 1e-7 should fail the plain-script tolerance"
    t, z = plain_mrac_rk4(spec.a_p, spec.b_p, spec.a_m, spec.b_m, spec.sign_b, loop.Gamma, loop.P.T * [[1, 1.01],
                          [1, 1]], (0.7, -0.4), lambda t: 1.0, t_final=spec.t_final, dt=spec.h)
    worst, _, scale = cc.deviation(z, core.z)
    assert worst > cc.TOLERANCES["adaptive solver"] * scale, "a 1 % error in P should fail every tolerance"
    assert cc.deviation(z[:-5], core.z)[0] <= worst and cc.deviation(np.full_like(z, np.nan), core.z)[0] == np.inf


def test_the_ode45_role_is_solve_ivp_rk45_at_the_lessons_tolerances():
    spec = ml.LESSON_EXAMPLE.replace(t_final=5.0)
    loop = ml.ClosedLoop(spec)
    command = spec.command()
    fun = lambda t, z: cc.compiled_rhs(loop, z, command.at(t))[0]
    direct = solve_ivp(fun, (0.0, spec.t_final), spec.initial_state(), method="RK45", rtol=1e-8, atol=1e-10,
                       t_eval=spec.time_grid())
    package = ml.simulate(spec, solver="rk45")
    assert ml.simulation.RK45_RTOL == 1e-8 and ml.simulation.RK45_ATOL == 1e-10
    assert np.max(np.abs(direct.y.T - package.z)) <= 1e-12


def test_the_symbolic_rhs_agrees_with_the_compiled_one_at_random_states():
    for name, spec in CASES.items():
        row = cc.rhs_check(spec, samples=100, case=name)
        assert row.passed and row.samples == 100 and row.max_deviation <= 1e-12 * row.scale, (name, row)
    first = ml.LESSON_EXAMPLE.replace(a_p=(0.5,), a_m=(3.0,), b_m=3.0, Gamma=2.0)
    assert cc.rhs_check(first, samples=20).passed


def test_compiled_rhs_is_the_derivative_of_the_integrated_trajectory(lesson_run):
    """Central differences of the compiled run's z (error O(h^2), about 1e-6 here) against the wrapper's z_dot."""
    t, z, r = lesson_run.t, lesson_run.z, lesson_run.r
    z_dot = cc.compiled_rhs(lesson_run.loop, z[1:-1], r[1:-1])
    difference = (z[2:] - z[:-2]) / (t[2:, None] - t[:-2, None])
    assert z_dot.shape == difference.shape
    assert np.max(np.abs(z_dot - difference)) <= 1e-4 * np.max(np.abs(z_dot))
    other = cc.compiled_rhs(ml.ClosedLoop.from_spec(sign_b=-1.0), z[1:-1], r[1:-1])
    assert np.max(np.abs(other - difference)) > 1e-2, "the derivative of another loop should not fit"


def test_bad_input_names_the_parameter():
    with pytest.raises(ml.MRACInputError) as info:
        cc.run_environment("matlab")
    assert info.value.parameter == "environment"
    with pytest.raises(ml.MRACInputError) as info:
        cc.run_environment("plain script", xm0=(0.1, 0.0))
    assert info.value.parameter == "xm0"
    with pytest.raises(ml.MRACInputError) as info:
        cc.cross_check(environments=("plain script", "octave"))
    assert info.value.parameter == "environments"
    with pytest.raises(ml.MRACInputError) as info:
        cc.rhs_check(samples=0)
    assert info.value.parameter == "samples"


def test_the_table_and_the_figures(checks):
    text = cc.table_text(list(checks.values()) + [cc.rhs_check(samples=10)])
    lines = text.splitlines()
    assert len(lines) == 2 + 3 * len(cc.ENVIRONMENTS) + 1
    for name in cc.ENVIRONMENTS:
        assert name in text and cc.ROLES[name] in text
    assert " NO " not in text and "reference" in text
    check = checks["order 3"]
    ax = Figure().add_subplot()
    lines = cc.plot_error_overlay(ax, check, component=2)
    assert len(lines) == len(cc.ENVIRONMENTS) and "(s)" in ax.get_xlabel() and "state units" in ax.get_ylabel()
    np.testing.assert_array_equal(lines[0].get_ydata(), check.runs["plain script"].e[:, 2])
    ax = Figure().add_subplot()
    lines = cc.plot_deviations(ax, check)
    assert len(lines) == len(cc.ENVIRONMENTS) - 1 and ax.get_yscale() == "log"
    with pytest.raises(ml.MRACInputError) as info:
        cc.plot_error_overlay(Figure().add_subplot(), check, component=3)
    assert info.value.parameter == "component"


def test_the_plain_script_csv_is_the_common_schema_and_matches_the_core(tmp_path):
    spec = CASES["order 3"].replace(t_final=2.0)
    plain = cc.write_plain_script_csv(tmp_path / "plain.csv", spec)
    core = ml.simulate(spec).to_csv(tmp_path / "core.csv")
    assert plain.read_text().splitlines()[0] == ",".join(ml.csv_columns(3))
    gaps = cc.csv_column_differences(core, plain)
    assert list(gaps) == ml.csv_columns(3) and max(gaps.values()) <= 1e-12, gaps
    other = ml.simulate(spec, b_p=-1.5 * (1 + 1e-6)).to_csv(tmp_path / "other.csv")
    assert cc.csv_column_differences(other, plain)["x1"] > 1e-12
    with pytest.raises(ml.MRACInputError):
        cc.csv_column_differences(ml.simulate(t_final=1.0).to_csv(tmp_path / "n2.csv"), plain)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["core.csv", "n2.csv", "other.csv", "plain.csv"]


def test_every_environment_writes_the_common_schema(checks, tmp_path):
    check = checks["wrong sign, 1.3 s"]
    core = check.to_csv("compiled", tmp_path / "compiled.csv")
    cli_writer = ml.simulate(check.spec).to_csv(tmp_path / "cli_writer.csv")
    assert max(cc.csv_column_differences(core, cli_writer).values()) <= 1e-12
    for name in cc.ENVIRONMENTS:
        gaps = cc.csv_column_differences(check.to_csv(name, tmp_path / f"{name}.csv"), core)
        assert max(gaps.values()) <= 10 * cc.TOLERANCES[name] * check.row(name).scale, (name, gaps)
    with pytest.raises(ml.MRACInputError) as info:
        check.to_csv("octave", tmp_path / "octave.csv")
    assert info.value.parameter == "environment"


def test_the_violations_of_notebook_12_are_refused():
    with pytest.raises(ml.MRACInputError) as info:
        cc.cross_check(u_max=1.0)
    assert info.value.parameter == "u_max"


def test_the_symbolic_role_is_the_lessons_ndsolvevalue_and_the_table_stays_aligned(checks):
    assert cc.ROLES["symbolic"] == "Mathematica NDSolveValue", "the lesson's notebook calls NDSolveValue"
    text = cc.table_text(list(checks.values()) + [cc.rhs_check(samples=10)])
    header, rule, *rows = text.splitlines()
    assert len(rule) == len(header) and all(len(row) == len(header) for row in rows), \
        "every row of the table should line up with its header"


def test_the_tolerance_labels_are_legible_and_off_the_curves(checks):
    """The labels at the projector style's size, each clear of every curve of its panel (the wrong-sign panel
    too, where the adaptive solvers come close to the 1e-12 line)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from mrac_lesson.widgets.plotting import PROJECTOR_STYLE

    fig = Figure(figsize=(15, 4.8), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3, sharey=True)
    for ax, check in zip(axes, checks.values()):
        cc.plot_deviations(ax, check, legend=ax is axes[-1])
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax, (case, check) in zip(axes, checks.items()):
        labels = [text for text in ax.texts if text.get_text().startswith("tolerance")]
        assert len(labels) == 2, f"{case}: one label per tolerance line"
        for label in labels:
            assert label.get_fontsize() >= PROJECTOR_STYLE["legend.fontsize"], f"{case}: a label too small to project"
            box = label.get_window_extent(renderer).transformed(ax.transData.inverted())
            for line in ax.get_lines()[:len(cc.ENVIRONMENTS) - 1]:
                t, gap = line.get_xdata(), line.get_ydata()
                inside = (t >= box.x0) & (t <= box.x1) & (gap >= box.y0) & (gap <= box.y1)
                assert not inside.any(), f"{case}: the label {label.get_text()!r} covers the {line.get_label()} curve"
            assert ax.get_ylim()[1] >= box.y1, f"{case}: the label {label.get_text()!r} leaves the axes"
