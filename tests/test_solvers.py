"""RK4 and RK45 stop the same way: refused up front, stopped on the grid, failures reported as failures."""

import numpy as np
import pytest

import mrac_lesson
import mrac_lesson.core.simulation
from mrac_lesson import MRACInputError
from conftest import LESSON_DT, WRONG_SIGN_T_NONFINITE, WRONG_SIGN_T_STOP

SOLVERS = ("rk4", "rk45")


# --- an initial state outside the bound is refused up front ------------------------------------------------

@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("changes, parameter", [
    (dict(x0=[2e10, 0.0]), "x0"),
    (dict(xm0=[0.0, -2e10]), "xm0"),
    (dict(theta0=[0.0, 0.0, 1e11]), "theta0"),
    (dict(x0=[0.7, -0.4], bound=0.5), "x0"),
    (dict(bound=0.5), "x0"),  # the default x0 = (0.7, -0.4) is outside |z| <= 0.5 just as well
])
def test_initial_state_outside_the_bound_is_refused(solver, changes, parameter):
    with pytest.raises(MRACInputError) as info:
        mrac_lesson.simulate(solver=solver, **changes)
    assert info.value.parameter == parameter
    assert "outside the bound" in str(info.value)


def test_initial_state_on_the_bound_is_accepted():
    res = mrac_lesson.simulate(x0=[0.7, -0.4], bound=0.7, t_final=0.1)
    assert res.t.size >= 1 and res.z[0, 0] == 0.7


# --- t_stop is the first grid sample not kept ---------------------------------------------------------------

STOPS = [
    dict(sign_b=-1.0),
    dict(sign_b=-1.0, bound=np.inf),
    dict(b_p=-2.0, sign_b=1.0),
    dict(Gamma=[80.0, 80.0, 50.0], sign_b=-1.0),
    dict(b_p=0.5, sign_b=-1.0, reference="sine"),
    dict(bound=1.0),                      # a stable loop that crosses a tight bound
    dict(Gamma=1e7, t_final=4.0),         # RK4: the step's fault (status 2)
]


def assert_stops_on_the_grid(res):
    grid = res.spec.time_grid()
    kept = res.t.size
    assert res.t_stop is not None and res.stop_reason is not None
    assert 0 < kept < grid.size
    np.testing.assert_array_equal(res.t, grid[:kept])           # the kept samples are the grid's first ones
    assert res.t_stop == grid[kept]                               # t_stop lies on the grid, right after them
    assert np.all(res.t < res.t_stop)
    assert np.all(np.isfinite(res.z)) and np.max(np.abs(res.z)) <= res.spec.bound
    assert f"t = {res.t_stop:.3f} s" in res.message
    assert res.z.shape == (kept, 3 * res.n + 1) and res.r.shape == (kept,)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("changes", STOPS)
def test_t_stop_is_the_first_grid_sample_not_kept(solver, changes):
    res = mrac_lesson.simulate(solver=solver, **changes)
    if solver == "rk45" and "Gamma" in changes and np.ndim(changes["Gamma"]) == 0:
        assert res.success  # an adaptive step has no "step too large": it finishes
        return
    assert not res.success
    assert_stops_on_the_grid(res)


def test_the_lesson_stop_times():
    rk4 = mrac_lesson.simulate(sign_b=-1)
    assert rk4.t_stop == pytest.approx(WRONG_SIGN_T_STOP, abs=1e-12) and rk4.stop_reason == "bound"
    unbounded = mrac_lesson.simulate(sign_b=-1, bound=np.inf)
    assert unbounded.t_stop == pytest.approx(WRONG_SIGN_T_NONFINITE, abs=1e-12)
    assert unbounded.stop_reason == "nonfinite"


# --- a solver failure is status -1, whatever the sign ----------------------------------------------------------

@pytest.mark.parametrize("b_p, sign_b", [(2.0, 1.0), (2.0, -1.0), (-2.0, -1.0), (-2.0, 1.0)])
def test_rk45_out_of_budget_is_status_minus_1_whatever_the_sign(monkeypatch, b_p, sign_b):
    monkeypatch.setattr(mrac_lesson.core.simulation, "RK45_MAX_STEPS", 5)
    res = mrac_lesson.simulate(solver="rk45", b_p=b_p, sign_b=sign_b)
    assert res.status == -1 and res.stop_reason == "budget"
    assert not res.success and not res.diverged
    assert "budget of 5 steps" in res.message
    assert ("implemented sign opposite to sgn b_p" in res.message) == (np.sign(b_p) != sign_b)
    assert_stops_on_the_grid(res)


def test_rk45_that_cannot_step_on_is_status_minus_1():
    """Without a bound the wrong-sign run blows up; the adaptive integrator's failure is reported as such."""
    res = mrac_lesson.simulate(solver="rk45", sign_b=-1, bound=np.inf)
    assert res.status == -1 and res.stop_reason == "solver"
    assert "adaptive integrator failed" in res.message and "implemented sign opposite" in res.message
    assert_stops_on_the_grid(res)


def test_status_codes_of_the_stop_reasons():
    status_of = mrac_lesson.core.simulation.status_of
    assert [status_of(r) for r in (None, "nonfinite", "bound", "step", "solver", "budget")] == [0, 1, 1, 2, -1, -1]


# --- RK4 and RK45 agree ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("changes", [c for c in STOPS if c.get("sign_b") == -1.0 or c.get("b_p", 2.0) < 0])
def test_rk4_and_rk45_agree_on_the_wrong_sign_stop(changes):
    rk4 = mrac_lesson.simulate(solver="rk4", **changes)
    rk45 = mrac_lesson.simulate(solver="rk45", **changes)
    assert rk4.sign_mismatch and rk45.sign_mismatch
    assert rk4.t_stop is not None and rk45.t_stop is not None
    assert abs(rk4.t_stop - rk45.t_stop) <= 3 * LESSON_DT, (rk4.message, rk45.message)
    # and until shortly before the stop they run the same trajectory
    upto = min(rk4.t.size, rk45.t.size) - 60
    np.testing.assert_allclose(rk45.z[:upto], rk4.z[:upto], rtol=1e-5, atol=1e-6)


def test_rk4_and_rk45_agree_on_the_example(lesson_run):
    adaptive = mrac_lesson.simulate(solver="rk45")
    assert adaptive.success and adaptive.t_stop is None and np.isnan(adaptive.h_rho)
    np.testing.assert_array_equal(adaptive.t, lesson_run.t)
    assert np.max(np.abs(adaptive.z - lesson_run.z)) < 1e-7


@pytest.mark.parametrize("t_final", [40.0, 50.0, 60.0])
def test_a_converged_loop_does_not_look_too_fast_for_rk4(lesson_run, t_final):
    """The example over a longer horizon (the explorer's t_final slider goes to 60 s) is as trustworthy as over
    20 s: once e and theta_dot have decayed to rounding level, h rho must not be read off the rounding noise."""
    res = mrac_lesson.simulate(t_final=t_final)
    np.testing.assert_array_equal(res.z[:lesson_run.t.size], lesson_run.z)  # the same run, extended
    assert np.max(np.abs(res.z - mrac_lesson.simulate(t_final=t_final, solver="rk45").z)) < 1e-7
    assert res.status == 0, res.message
    assert res.h_rho < 0.1


# --- the solver is one of two names, whatever else is given (issue 21, class 7) ------------------------------

@pytest.mark.parametrize("solver", [np.array(["rk4", "rk45"]), ["rk4"], ("rk45",), 4, None, "RK4 "])
def test_a_solver_that_is_not_one_name_is_refused_by_name(solver):
    for make in (lambda: mrac_lesson.LoopSpec(solver=solver), lambda: mrac_lesson.simulate(solver=solver)):
        with pytest.raises(MRACInputError) as info:
            make()
        assert info.value.parameter == "solver" and "must be one of rk4, rk45" in str(info.value)
        assert "ambiguous" not in str(info.value)
