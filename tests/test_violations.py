"""mrac_lesson.topics.violations: the helpers of 12_beyond_the_theorem (tuned start, linearisation, lag stability map,
saturation mask, figures).

Each test asserts something the helper could get wrong: the tuned start is an equilibrium without a lag, the
finite-difference Jacobian matches an independent calculation, the linearisation agrees with a frequency-domain
argument, the map finds a boundary that falls as the lag grows and agrees with simulation, and bad input is named.
"""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

import mrac_lesson as ml
from mrac_lesson import violations as vi

GAMMA0 = np.diag([8.0, 8.0, 5.0])


def test_set_point_and_tuned_start_are_an_equilibrium_without_violations():
    assert np.allclose(vi.set_point(), [1.0, 0.0])
    assert np.allclose(vi.set_point(ml.LESSON_EXAMPLE.replace(ref_amplitude=2.5, a_m=(2.0, 3.0), b_m=3.0)), [3.75, 0.0])
    tuned = vi.tuned_start()
    assert np.allclose(tuned.theta0, [-1.5, -1.4, 2.0]) and tuned.x0 == tuned.xm0
    res = ml.simulate(tuned, t_final=5)
    assert np.abs(res.z - res.z[0]).max() < 1e-12


def test_set_point_needs_a_step():
    with pytest.raises(ml.MRACInputError) as err:
        vi.tuned_start(reference="sine")
    assert err.value.parameter == "reference"


def test_jacobian_matches_the_hand_linearisation_without_lag():
    # at the tuned point with r = 1: de = A_m e + b_p b0 omega0' dtheta,  dtheta = -Gamma omega0 b0' P e
    loop = ml.ClosedLoop.from_spec()
    z = np.concatenate([[1.0, 0.0], [1.0, 0.0], loop.theta_star])
    J = vi.jacobian(loop, z, 1.0)
    omega0, b0 = np.array([1.0, 0.0, 1.0]), np.array([0.0, 1.0])
    # rows of x: A_p x + b_p b0 theta' omega -> d/dx = A_p + b_p b0 theta_x*' = A_m ; d/dtheta = b_p b0 omega0'
    assert np.allclose(J[:2, :2], loop.model.A_m, atol=1e-8)
    assert np.allclose(J[:2, 4:], loop.plant.b_p * np.outer(b0, omega0), atol=1e-8)
    assert np.allclose(J[4:, :2], -loop.Gamma @ np.outer(omega0, loop.Pb0), atol=1e-8)
    assert np.allclose(J[4:, 2:4], loop.Gamma @ np.outer(omega0, loop.Pb0), atol=1e-8)


def test_jacobian_rejects_a_state_of_the_wrong_size():
    loop = ml.ClosedLoop.from_spec(tau_a=0.05)
    with pytest.raises(ml.MRACInputError) as err:
        vi.jacobian(loop, np.zeros(7), 1.0)
    assert err.value.parameter == "z"


def test_no_lag_is_stable_for_any_gain_and_the_lag_is_not():
    for g in (1, 30, 300):
        assert vi.linear_growth_rate(Gamma=g * GAMMA0) <= vi.GROWTH_TOLERANCE
    assert vi.linear_growth_rate(tau_a=0.05) <= vi.GROWTH_TOLERANCE
    assert vi.linear_growth_rate(tau_a=0.05, Gamma=32 * GAMMA0) > 0.5


def test_linear_modes_has_the_family_of_equilibria():
    modes = vi.linear_modes(tau_a=0.05)
    assert modes.size == 8 and np.sum(np.abs(modes) < 1e-8) == 2       # omega0' dtheta = 0: a 2-D family
    assert modes[0].real >= modes[-1].real


def test_gain_boundary_matches_the_integral_loop_argument():
    # the linearised law is v_dot = -k sigma_e with k = omega0' Gamma omega0 = 13 g: it oscillates where the
    # path's phase passes -90 degrees, at k = w90 / |G(j w90)|
    w = np.logspace(-1, 3, 4000)
    for tau in (0.02, 0.1):
        G = vi.input_to_sigma(None, w, tau_a=tau)
        i90 = np.argmax(np.unwrap(np.angle(G)) < -np.pi / 2)
        predicted = w[i90] / abs(G[i90]) / 13.0
        assert vi.gain_boundary(tau) == pytest.approx(predicted, rel=0.02)
    assert np.isnan(vi.gain_boundary(0.05, hi=5.0))                    # still stable at the top of the range


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(rel_tol=0.0), "rel_tol"),            # looped forever: the bracket never gets below a ratio of 1
    (dict(rel_tol=-1e-3), "rel_tol"),
    (dict(rel_tol=float("nan")), "rel_tol"),   # returned the bracket's middle without bisecting
    (dict(rel_tol=1.5), "rel_tol"),
    (dict(rel_tol=1e-15), "rel_tol"),          # below what float64 can split
    (dict(lo=float("inf")), "lo"),
    (dict(lo=10.0, hi=1.0), "hi"),
    (dict(lo=0.0), "lo"),
])
def test_gain_boundary_refuses_a_tolerance_or_bracket_it_cannot_finish(kwargs, parameter, monkeypatch):
    calls = []
    monkeypatch.setattr(vi, "linear_growth_rate", lambda *a, **k: calls.append(1) or 0.0)
    with pytest.raises(ml.MRACInputError) as err:
        vi.gain_boundary(0.05, **kwargs)
    assert err.value.parameter == parameter and not calls, "refused before any linearisation"


def test_gain_boundary_takes_a_bounded_number_of_steps(monkeypatch):
    real, calls = vi.linear_growth_rate, []

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(vi, "linear_growth_rate", counted)
    fine = vi.gain_boundary(0.05, lo=1e-40, hi=1e40, rel_tol=1e-12)    # a wide bracket, the finest tolerance
    assert np.isfinite(fine) and len(calls) <= vi.MAX_BISECTION_STEPS + 4
    assert fine == pytest.approx(vi.gain_boundary(0.05), rel=2e-3)


def test_maps_and_responses_refuse_sizes_too_large(monkeypatch):
    monkeypatch.setattr(vi, "simulate_batch", lambda *a, **k: pytest.fail("nothing should run"))
    with pytest.raises(ml.MRACInputError) as err:
        vi.lag_stability_map(np.linspace(0.01, 0.2, vi.MAX_MAP_LAGS + 1), [1.0])
    assert err.value.parameter == "tau_a"
    with pytest.raises(ml.MRACInputError) as err:
        vi.lag_stability_map([0.05, 0.1], np.geomspace(1, 100, vi.MAX_MAP_POINTS))
    assert err.value.parameter == "gamma_scale" and "at most" in str(err.value)
    with pytest.raises(ml.MRACInputError) as err:
        vi.input_to_sigma(None, np.logspace(-2, 3, vi.MAX_FREQUENCY_POINTS + 1))
    assert err.value.parameter == "w"


def test_a_constant_disturbance_is_absorbed_under_a_step_not_under_a_pure_sine():
    """The answer to exit question 1 of 12: the command needs a constant part to absorb a constant offset."""
    with_sine = ml.simulate(reference=ml.Sine(amplitude=1.0, frequency=0.3), disturbance=0.3, t_final=80)
    step = ml.simulate(disturbance=0.3, t_final=80)
    late = with_sine.t > 60
    rms = np.sqrt(np.mean(np.sum(with_sine.e[late] ** 2, axis=1)))
    assert step.final_error_norm < 1e-6 and rms > 1e-3, (step.final_error_norm, rms)


def test_input_to_sigma_is_positive_real_without_lag():
    G = vi.input_to_sigma(None, np.logspace(-3, 4, 3000))
    assert np.all(G.real > 0)
    G_neg = vi.input_to_sigma(ml.LESSON_EXAMPLE.replace(b_p=-2.0, sign_b=-1.0), [0.1, 1.0, 10.0])
    assert np.all(G_neg.real < 0)                                      # b_p-signed: sgn(b_p) Re G > 0
    assert np.any(vi.input_to_sigma(None, np.logspace(-1, 3, 400), tau_a=0.05).real < 0)


@pytest.fixture(scope="module")
def small_map():
    return vi.lag_stability_map([0.02, 0.1], [1.0, 4.0, 16.0, 32.0], t_final=10)


def test_map_shapes_and_verdicts(small_map):
    m = small_map
    assert m.departure.shape == m.status.shape == m.growth_rate.shape == (2, 4)
    assert m.tolerance == pytest.approx(0.1 * np.linalg.norm([-1.5, -1.4, 2.0]))
    assert m.held[:, 0].all() and m.thrown[1, 2:].all() and m.held[0].all()   # 0.02 s: boundary ~40
    assert m.trusted.all()
    assert m.spec.t_final == 10 and m.spec.tau_a == 0.02
    assert not np.any(m.held & m.thrown)
    assert m.final_error_norm.shape == (2, 4) and np.all(m.final_error_norm[m.held] < 1e-3)


def test_thrown_runs_settle_at_another_estimate_where_the_tuned_point_is_locally_unstable(small_map):
    """Past the boundary a run is not 'unstable': the tuned equilibrium is, and the run settles elsewhere."""
    m = small_map
    assert np.all(m.linear_unstable[m.thrown]), "every thrown run should sit where the tuned point is locally unstable"
    assert np.all(m.status[m.thrown] == 0) and np.all(m.final_error_norm[m.thrown] < 0.05), (
        "the thrown runs of this map should finish and track again (settled at their new estimates)")
    assert np.all(m.departure[m.thrown] > m.tolerance)


def test_map_boundary_falls_with_the_lag_and_agrees_with_the_linearisation(small_map):
    m = small_map
    assert m.gain_boundary[1] < m.gain_boundary[0]
    assert np.allclose(m.gain_boundary * np.array([0.02, 0.1]), 0.8, rtol=0.05)
    assert np.array_equal(np.isnan(m.boundary()), np.isnan(m.linear_boundary()))
    both = ~np.isnan(m.boundary())
    assert np.all(np.abs(np.log(m.boundary()[both] / m.linear_boundary()[both])) <= np.log(4) + 1e-9)


def test_map_counts_untrusted_runs_as_neither():
    # at Gamma x 200 with tau_a = 0.2 s RK4 at 2 ms is past its step limit: status 2, not "unstable"
    m = vi.lag_stability_map([0.2], [1.0, 200.0], t_final=5)
    assert m.status[0, 1] == 2 and not m.trusted[0, 1]
    assert not m.thrown[0, 1] and not m.held[0, 1]


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(tau_a=[0.05, -0.1], gamma_scale=[1.0]), "tau_a"),
    (dict(tau_a=[0.05], gamma_scale=[0.0]), "gamma_scale"),
    (dict(tau_a=[0.05], gamma_scale=[1.0], tolerance=-1), "tolerance"),
    (dict(tau_a="fast", gamma_scale=[1.0]), "tau_a"),
])
def test_map_bad_input_is_named(kwargs, parameter):
    with pytest.raises(ml.MRACInputError) as err:
        vi.lag_stability_map(**kwargs)
    assert err.value.parameter == parameter


def test_saturated_mask():
    tight = ml.simulate(u_max=0.4, t_final=5)
    mask = vi.saturated(tight)
    assert mask.any() and not mask.all()
    assert np.array_equal(mask, np.abs(tight.u) > 0.4)
    assert np.all(tight.u_p[mask] == np.sign(tight.u[mask]) * 0.4)
    assert not vi.saturated(ml.simulate(t_final=1)).any()


def test_figures_draw_on_the_given_axes(small_map):
    fig = Figure()
    ax1, ax2, ax3 = fig.subplots(1, 3)
    mesh, markers, line = vi.plot_stability_map(ax1, small_map)
    assert ax1.get_xscale() == "log" and "tau_a" in ax1.get_ylabel() and len(markers) >= 2
    assert np.allclose(line.get_xdata(), small_map.gain_boundary)
    tight = ml.simulate(u_max=0.4, t_final=5)
    lines = vi.plot_energy_budget(ax2, tight, every=5)
    assert len(lines) == 3 and lines[0].get_xdata().size == tight.t[::5].size
    assert np.allclose(lines[0].get_ydata(), tight.extra_term[::5])
    u_line, up_line = vi.plot_saturation(ax3, tight)
    assert np.allclose(up_line.get_ydata(), tight.u_p) and "input units" in ax3.get_ylabel()
    wrong = ml.simulate(sign_b=-1, t_final=1)
    assert len(vi.plot_energy_budget(Figure().subplots(), wrong)) == 4    # the mixed term shows when present
