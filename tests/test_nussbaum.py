"""The Nussbaum law (``nussbaum``) and measurement noise (``noise``): one setting each, through the same loop.

``nussbaum`` replaces the sign ``s_b`` by a gain ``N(kappa)`` that searches for it (``13_unknown_sign``):
off by default (the lesson's numbers unchanged), checked by its own rule with errors naming it, simulated by
RK4, RK45 and the sweeps, and booked in ``V_dot`` so that ``V(t) - V(0)`` is the integral of ``V_dot``
along every run, against independent numpy versions of the loop and of ``V``. The module the notebook calls
(``topics.nussbaum``) is checked at the end.
"""

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson.core.dynamics import V_DOT_TERMS
from mrac_lesson.core.simulation import RK45_ATOL, RK45_RTOL
from mrac_lesson.core.spec import (FIELD_INFO, NUSSBAUM_FUNCTIONS, OPTIONS, SIGN_CHOICES, Nussbaum, sign_settings)
from mrac_lesson.topics import nussbaum as nb
from conftest import LESSON_FINAL_ERROR_NORM, LESSON_FINAL_THETA, cumulative_simpson, finite_difference_V_dot
from numpy_loop import assert_rhs_matches_numpy, numpy_design

#: Regulation of the unstable scalar plant x_dot = x + b_p u (P = 1 from a_m = 1, Q = 2).
SCALAR = dict(a_p=(-1.0,), a_m=(1.0,), b_m=1.0, Q=2.0, x0=(1.0,), ref_amplitude=0.0, dt=2.5e-4)
CASES = {
    "tracking, b_p > 0": dict(nussbaum=1.0),
    "tracking, b_p < 0": dict(nussbaum=Nussbaum(gamma=2.0, kappa0=0.5), b_p=-2.0, theta0=(0.3, -0.2, 0.1)),
    "tracking, sine, full Gamma, leakage": dict(nussbaum=0.5, reference="sine", sigma_mod=0.05,
                                                Gamma=[[8.0, 1.0, 0.5], [1.0, 6.0, 0.0], [0.5, 0.0, 5.0]]),
    "tracking, order 3": dict(nussbaum=1.0, a_p=(-1.0, 2.0, 1.0), b_p=-1.5, a_m=(6.0, 11.0, 6.0), b_m=6.0),
    "tracking, limit and lag": dict(nussbaum=1.0, u_max=1.5, tau_a=0.02),
    "regulation, b_p > 0": dict(SCALAR, b_p=2.0, nussbaum=Nussbaum(law="regulation")),
    "regulation, b_p < 0": dict(SCALAR, b_p=-2.0, nussbaum=Nussbaum(law="regulation", gamma=0.5, kappa0=1.0)),
}
NOISY = {
    "lesson's law, noise": dict(noise=lambda t: 0.05 * np.sin(7.0 * t) + 0.02 * np.cos(23.0 * t)),
    "tracking, noise": dict(nussbaum=1.0, b_p=-2.0, noise=lambda t: 0.05 * np.sin(7.0 * t)),
    "regulation, noise": dict(SCALAR, b_p=2.0, nussbaum=Nussbaum(law="regulation"),
                              noise=lambda t: 0.1 * np.sin(5.0 * t)),
}


def F(kappa):
    """An antiderivative of kappa^2 cos kappa."""
    return kappa ** 2 * np.sin(kappa) + 2 * kappa * np.cos(kappa) - 2 * np.sin(kappa)


# --- independent numpy versions ------------------------------------------------------------------------------

def numpy_V(res):
    """``V`` of the law the run used, from the state alone."""
    spec = res.spec
    n = spec.order
    if spec.nussbaum is not None and spec.nussbaum.law == "regulation":
        return 0.5 * res.z[:, 0] ** 2
    P, theta_star = numpy_design(spec)
    e = res.z[:, :n] - res.z[:, n:2 * n]
    weight, target = (abs(spec.b_p), theta_star) if spec.nussbaum is None else (1.0, spec.b_p * theta_star)
    theta_tilde = res.z[:, 2 * n:3 * n + 1] - target
    return (0.5 * np.einsum("ki,ij,kj->k", e, P, e)
            + 0.5 * weight * np.einsum("ki,ij,kj->k", theta_tilde, np.linalg.inv(spec.Gamma_matrix), theta_tilde))


# --- off by default, the settings and their rules ------------------------------------------------------------

def test_off_by_default_and_the_lessons_numbers(lesson_run):
    assert ml.LESSON_EXAMPLE.nussbaum is None and ml.LESSON_EXAMPLE.noise is None
    assert ml.ClosedLoop(ml.LESSON_EXAMPLE).params.nussbaum is None, "off is None: compiled without a trace"
    assert f"{lesson_run.final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM
    np.testing.assert_allclose(lesson_run.final_theta, LESSON_FINAL_THETA, rtol=0, atol=5e-9)
    assert not lesson_run.nussbaum_term.any() and not lesson_run.noise_term.any()
    assert lesson_run.kappa is None and lesson_run.N is None and not lesson_run.nu.any()


def test_the_settings_are_one_option_of_the_law_and_one_violation():
    assert FIELD_INFO["nussbaum"]["kind"] == "law" and FIELD_INFO["noise"]["kind"] == "violation"
    assert {"nussbaum", "noise"} <= set(OPTIONS)
    spec = ml.LoopSpec(nussbaum=2.0, noise=0.1)
    assert spec.nussbaum == Nussbaum(gamma=2.0) and spec.options_on == ("noise", "nussbaum")
    assert spec.violations == ("noise",)
    assert ml.LoopSpec(nussbaum=dict(gamma=2.0)) == spec.replace(noise=None)
    np.testing.assert_array_equal(spec.kernel_options()["nussbaum"], [2.0, 0.0, 0.0])
    assert spec.kernel_options()["noise"] == 1.0
    assert ml.LoopSpec(noise=0) == ml.LESSON_EXAMPLE, "0 is no noise"


def test_the_state_gains_kappa_last():
    spec = ml.LoopSpec(nussbaum=Nussbaum(kappa0=1.5), tau_a=0.1)
    assert spec.state_size == 3 * 2 + 1 + 2
    np.testing.assert_array_equal(spec.initial_state(), [0.7, -0.4, 0, 0, 0, 0, 0, 0.0, 1.5])
    res = ml.simulate(spec, t_final=0.5)
    assert res.kappa[0] == 1.5 and res.N[0] == pytest.approx(1.5 ** 2 * np.cos(1.5))
    np.testing.assert_array_equal(res.kappa, res.z[:, -1])


@pytest.mark.parametrize("value, words", [
    (-1.0, "positive"), (0.0, "positive"), (float("nan"), "finite"), (float("inf"), "finite"), (True, "True"),
    ("fast", "text"), ("regulation", "Nussbaum(law='regulation')"), ([1.0, 2.0], "single number"),
    (dict(gama=1.0), "did you mean 'gamma'"), (dict(gamma=-2.0), "gamma must be positive"),
    (dict(kappa0=float("nan")), "kappa0 must be finite"), (dict(law="tracing"), "did you mean 'tracking'"),
    (dict(function="k^2 cos k"), "must be one of"), (dict(kappa0=1e11), "outside the bound"),
])
def test_bad_values_are_refused_naming_nussbaum(value, words):
    for make in (lambda: ml.LoopSpec(nussbaum=value), lambda: ml.simulate(nussbaum=value),
                 lambda: ml.LESSON_EXAMPLE.replace(nussbaum=value)):
        with pytest.raises(ml.MRACInputError) as info:
            make()
        assert info.value.parameter == "nussbaum", str(info.value)
        assert words in str(info.value), str(info.value)


@pytest.mark.parametrize("changes, parameter, words", [
    (dict(a_p=(1.0, 1.2)), "a_p", "first-order plant"),
    (dict(ref_amplitude=1.0), "ref_amplitude", "ref_amplitude=0"),
    (dict(xm0=(0.1,)), "xm0", "leave xm0 unset"),
    (dict(theta0=(0.1, 0.0)), "theta0", "no estimate"),
    (dict(sigma_mod=0.1), "sigma_mod", "no estimate to leak"),
])
def test_the_regulation_law_refuses_what_its_proof_does_not_cover(changes, parameter, words):
    settings = dict(SCALAR, b_p=2.0, nussbaum=Nussbaum(law="regulation"))
    settings.update(changes)
    if parameter == "a_p":
        settings.update(a_m=(4.0, 4.0), x0=None, Q=None)
    with pytest.raises(ml.MRACInputError) as info:
        ml.LoopSpec(**settings)
    assert info.value.parameter == parameter and words in str(info.value), str(info.value)


def test_noise_is_refused_by_name_and_never_with_a_disturbance():
    for bad, words in [(float("nan"), "finite"), ("loud", "text"), (lambda t: np.where(t > 0.2, np.inf, 0.0),
                                                                    "not finite")]:
        with pytest.raises(ml.MRACInputError) as info:
            ml.LoopSpec(noise=bad)
        assert info.value.parameter == "noise" and words in str(info.value), str(info.value)
    with pytest.raises(ml.MRACInputError, match="one signal channel") as info:
        ml.LoopSpec(noise=0.1, disturbance=0.2)
    assert info.value.parameter == "noise"


def test_the_nussbaum_law_implements_no_sign():
    for sign in (1.0, -1.0):
        spec = ml.LoopSpec(b_p=-2.0, sign_b=sign, nussbaum=1.0)
        assert not spec.sign_mismatch and not ml.ClosedLoop(spec).sign_mismatch and not spec.V_bounded
    assert ml.simulate(b_p=-2.0, sign_b=1.0, nussbaum=1.0).z.tobytes() == \
        ml.simulate(b_p=-2.0, sign_b=-1.0, nussbaum=1.0).z.tobytes(), "sign_b is not read by the Nussbaum law"
    assert SIGN_CHOICES[-1] == ("unknown (Nussbaum)", "nussbaum")
    assert sign_settings(-1.0) == {"sign_b": -1.0, "nussbaum": None}
    assert sign_settings("nussbaum") == {"nussbaum": Nussbaum()}
    with pytest.raises(ml.MRACInputError):
        sign_settings(0.0)


# --- the right-hand side and the bookkeeping -----------------------------------------------------------------

@pytest.mark.parametrize("changes", list(CASES.values()) + list(NOISY.values()), ids=list(CASES) + list(NOISY))
def test_right_hand_side_matches_an_independent_numpy_one(changes):
    spec = ml.LESSON_EXAMPLE.replace(**changes)
    assert_rhs_matches_numpy(spec, draws=40, seed=13)


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
@pytest.mark.parametrize("changes", list(CASES.values()) + list(NOISY.values()), ids=list(CASES) + list(NOISY))
def test_V_bookkeeping_holds_along_a_run(changes, solver):
    """V against numpy, V_dot = the sum of its terms, d/dt V = V_dot, and V(t) - V(0) = the integral of V_dot."""
    res = ml.simulate(**{**dict(t_final=6.0, solver=solver), **changes})
    assert res.success, res.message
    assert tuple(res.V_dot_terms) == V_DOT_TERMS
    np.testing.assert_allclose(res.V, numpy_V(res), rtol=1e-11, atol=1e-14, err_msg="V differs from numpy's")
    scale = np.max(np.abs(res.V_dot))
    np.testing.assert_allclose(res.V_dot, sum(res.V_dot_terms.values()), rtol=0, atol=1e-11 * scale,
                               err_msg="V_dot is not the sum of its terms")
    error, tolerance = finite_difference_V_dot(res.t, np.asarray(res.V), np.asarray(res.V_dot))
    if solver == "rk45":  # its samples carry its own error: about rtol |V|, and atol |grad V| near V = 0
        V = np.abs(res.V[2:-2])
        tolerance = tolerance + (RK45_RTOL * V + 10 * RK45_ATOL * np.sqrt(V)) / res.dt
    worst = int(np.argmax(error / tolerance))
    assert np.all(error <= tolerance), f"d/dt V differs from V_dot by {error[worst]:.3g} at t = {res.t[worst + 2]} s"
    integral = cumulative_simpson(np.asarray(res.V_dot), res.t)
    rise = res.V[::2][:integral.size] - res.V[0]
    bound = (1e-8 if solver == "rk4" else 1e-7) * max(1.0, np.max(np.abs(res.V)))  # the integrators' accuracy
    assert np.max(np.abs(integral - rise)) < bound, "V(t) - V(0) should be the integral of V_dot"
    if res.spec.nussbaum is not None:
        assert np.max(np.abs(res.nussbaum_term)) > 1e-3 * scale, "the Nussbaum law's term should not vanish"
        assert not res.mixed_term.any(), "the Nussbaum law has no sign, so no mixed term"
    if res.spec.noise is not None:
        assert np.max(np.abs(res.noise_term)) > 1e-4 * scale, "the noise should add a term"


@pytest.mark.parametrize("b_p", [2.0, -2.0])
def test_regulation_V_is_a_function_of_kappa_alone(b_p):
    """The proof's step: V(t) - V(0) = (1/gamma) [-a_1 (kappa - kappa0) + b_p (F(kappa) - F(kappa0))]."""
    law = Nussbaum(gamma=0.7, kappa0=0.3, law="regulation")
    res = ml.simulate(**dict(SCALAR, b_p=b_p, nussbaum=law, t_final=8.0))
    kappa = res.kappa
    predicted = (-res.spec.a_p[0] * (kappa - kappa[0]) + b_p * (F(kappa) - F(kappa[0]))) / law.gamma
    np.testing.assert_allclose(res.V - res.V[0], predicted, rtol=0, atol=1e-8 * np.max(res.V))  # RK4's accuracy
    assert np.all(np.diff(kappa) >= 0), "kappa_dot = gamma x^2 never decreases"
    assert abs(res.x[-1, 0]) < 1e-8 and np.max(np.abs(res.x)) < 20, "bounded, and x -> 0"


def test_tracking_V_is_the_dissipation_plus_a_function_of_kappa():
    """V(t) - V(0) = -1/2 int e'Qe + (1/gamma) [b_p (F(kappa) - F(kappa0)) - (kappa - kappa0)], kappa up and down."""
    res = ml.simulate(nussbaum=Nussbaum(gamma=1.5), b_p=-2.0, t_final=10.0)
    kappa = res.kappa[::2]
    dissipated = cumulative_simpson(np.asarray(res.dissipation), res.t)
    predicted = dissipated + (-2.0 * (F(kappa) - F(kappa[0])) - (kappa - kappa[0])) / 1.5
    np.testing.assert_allclose(res.V[::2] - res.V[0], predicted[:res.V[::2].size], rtol=0, atol=1e-8)


# --- both signs, one law ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("b_p", [2.0, 0.5, -0.5, -2.0])
def test_one_law_for_both_signs(b_p):
    tracking = ml.simulate(nussbaum=1.0, b_p=b_p, t_final=40.0)
    assert tracking.success and tracking.final_error_norm < 1e-4, tracking.message
    regulation = nb.regulation(b_p, "nussbaum")
    assert regulation.success and abs(regulation.x[-1, 0]) < 1e-8, regulation.message
    wrong = nb.regulation(b_p, "wrong")
    assert wrong.diverged and wrong.sign_mismatch, "the lesson's law with the wrong sign escapes"


@pytest.mark.parametrize("changes", [CASES["tracking, b_p < 0"], CASES["regulation, b_p > 0"]],
                         ids=["tracking", "regulation"])
def test_rk4_and_rk45_agree(changes):
    rk4 = ml.simulate(**{**dict(t_final=8.0), **changes})
    rk45 = ml.simulate(**{**dict(t_final=8.0, solver="rk45"), **changes})
    np.testing.assert_allclose(rk45.z, rk4.z, rtol=0, atol=1e-6 * max(1.0, np.abs(rk4.z).max()))


def test_a_sweep_runs_the_nussbaum_law_and_the_noise():
    spec = ml.LoopSpec(**dict(SCALAR, b_p=2.0, nussbaum=Nussbaum(law="regulation"), t_final=5.0))
    x0 = [[0.1], [1.0], [8.0]]
    sweep = ml.simulate_batch(spec, x0=x0, progress=False)
    for j in range(3):
        single = ml.simulate(spec, x0=x0[j])
        np.testing.assert_allclose(sweep.z_final[j], single.z[-1], rtol=0, atol=1e-12)
    noisy = ml.LESSON_EXAMPLE.replace(noise=nb.measurement_noise(0.05), t_final=5.0)
    sweep = ml.simulate_batch(noisy, b_p=[1.0, 3.0], progress=False)
    for j, b_p in enumerate([1.0, 3.0]):
        np.testing.assert_allclose(sweep.z_final[j], ml.simulate(noisy, b_p=b_p).z[-1], rtol=0, atol=1e-12)


def test_the_result_carries_the_noise_and_not_a_disturbance():
    noise = nb.measurement_noise(0.1, seed=3)
    res = ml.simulate(noise=noise, t_final=4.0)
    np.testing.assert_array_equal(res.nu, noise(res.t))
    assert not res.d.any() and np.array_equal(res.u_p, res.u), "noise reaches the controller, not the plant input"
    assert abs(np.sqrt(np.mean(noise(np.linspace(0, 200, 200_001)) ** 2)) - 0.1) < 0.01, "rms as asked"


# --- what the notebook calls -----------------------------------------------------------------------------------

def test_nussbaum_functions_by_their_defining_property():
    assert nb.check_nussbaum(nb.function("kappa^2 cos kappa")).is_nussbaum
    assert nb.check_nussbaum(lambda k: k ** 3 * np.cos(k)).is_nussbaum
    kcos = nb.check_nussbaum(nb.function("kappa cos kappa"))
    assert kcos.integral_swings and not kcos.is_nussbaum, "kappa cos kappa: the integral swings, the average not"
    for name, N in [("kappa^2", nb.function("kappa^2")), ("cos", np.cos), ("1 + cos", lambda k: 1 + np.cos(k))]:
        assert not nb.check_nussbaum(N).is_nussbaum, name
    assert nb.check_nussbaum(lambda k: float(k) ** 2 * np.cos(float(k)), points=20_001).is_nussbaum, "scalar-only N"
    kappa, average = nb.running_average(nb.function("kappa^2 cos kappa"), 30.0)
    np.testing.assert_allclose(average, F(kappa) / kappa, rtol=0, atol=1e-4)
    with pytest.raises(ml.MRACInputError):
        nb.check_nussbaum("kappa^2 cos kappa")
    assert set(nb.FUNCTIONS) == set(NUSSBAUM_FUNCTIONS)


def test_sign_changes():
    assert nb.sign_changes([1.0, 0.0, 2.0, -1.0, -3.0, 0.0, 4.0]) == 2, "zeros are skipped"
    assert nb.sign_changes_between(0.0, 1.0) == 0, "kappa^2 touching 0 at 0 is no change"
    assert nb.sign_changes_between(2.0, 14.5) == 4 and nb.sign_changes_between(0.0, 14.5) == 5
    res = nb.regulation(2.0, "nussbaum", kappa0=5.0)
    assert nb.sign_changes_along(res) == nb.sign_changes_between(5.0, res.kappa[-1]) == 1
    with pytest.raises(ml.MRACInputError):
        nb.sign_changes_along(ml.simulate(t_final=0.1))


def test_the_scalar_laws_are_the_lesson_law_and_the_nussbaum_law():
    right = nb.regulation(2.0, "right")
    kappa = np.concatenate([[0.0], np.cumsum(0.5 * (right.x[1:, 0] ** 2 + right.x[:-1, 0] ** 2) * np.diff(right.t))])
    np.testing.assert_allclose(nb.applied_gain(right), -kappa, rtol=0, atol=1e-6), "theta_hat = -s_b gamma int x^2"
    nuss = nb.regulation(-2.0, "nussbaum")
    np.testing.assert_allclose(nuss.u, nb.applied_gain(nuss) * nuss.x[:, 0], rtol=1e-12, atol=1e-300)
    with pytest.raises(ml.MRACInputError):
        nb.regulation(2.0, "unknown")


def test_the_applied_gains_and_the_sign_term_of_each_law():
    """u = applied_theta^T omega under every law (theta_hat, N(kappa) theta_hat, [N(kappa), 0]); sign_term is the
    term of V_dot the sign decides (the mixed term, or the Nussbaum term)."""
    runs = [*nb.three_laws(-2.0).values(), nb.regulation(-2.0, "nussbaum"), nb.regulation(2.0, "right")]
    for res in runs:
        omega = np.column_stack([res.x, res.r])
        scale = max(1.0, float(np.abs(res.u).max()))
        np.testing.assert_allclose(np.sum(res.applied_theta * omega, axis=1), res.u, rtol=1e-12, atol=1e-12 * scale,
                                   err_msg=res.message)
        law_term = res.nussbaum_term if res.spec.nussbaum is not None else res.mixed_term
        np.testing.assert_array_equal(res.sign_term, law_term)
    assert np.array_equal(runs[0].applied_theta, runs[0].theta), "the lesson's law applies its estimate"
    assert not np.array_equal(runs[2].applied_theta, runs[2].theta), "the Nussbaum law applies N(kappa) theta_hat"


def test_three_laws_and_the_explorer():
    runs = nb.three_laws(-2.0)
    assert runs["right"].success and runs["wrong"].diverged and runs["nussbaum"].success
    explorer = nb.law_explorer()
    lines = []
    for choice in ("nussbaum", -1.0, 1.0):
        explorer.controls["choice"].value = choice
        lines.append(explorer.status_line)
        assert len(explorer.figure.axes) == 2 and bytes(explorer.image.value)[:4] == b"\x89PNG"
    explorer.controls["b_p"].value = -2.0
    assert "Nussbaum" in lines[0] and "stopped" in explorer.status_line



def test_zeros_of_N_are_the_odd_multiples_of_half_pi():
    np.testing.assert_allclose(nb.zeros_of_N(0.0, 8.0), [np.pi / 2, 3 * np.pi / 2, 5 * np.pi / 2], rtol=1e-15)
    np.testing.assert_allclose(nb.zeros_of_N(-2.0, 2.0), [-np.pi / 2, np.pi / 2], rtol=1e-15)
    assert nb.zeros_of_N(0.0, 1.0).size == 0, "no zero of cos kappa below pi/2"
    zeros = nb.zeros_of_N(0.0, 20.0)
    assert np.max(np.abs(nb.function()(zeros))) < 1e-12, "N vanishes there"
    assert nb.sign_changes_between(0.0, 20.0) == zeros.size, "each zero is one sign change"
    with pytest.raises(ml.MRACInputError, match="kappa_low"):
        nb.zeros_of_N("low", 1.0)


def test_start_sweep_runs_both_laws_from_each_start():
    sweep = nb.start_sweep(2.0, starts=[0.01, 1.0], kappa_starts=[0.0, 4.5, 4.75])
    assert isinstance(sweep, nb.StartSweep) and sweep.b_p == 2.0
    assert set(sweep.runs) == {"right", "nussbaum"} and all(len(r) == 2 for r in sweep.runs.values())
    assert sweep.runs["right"][1].spec.sign_b == 1.0 and sweep.runs["nussbaum"][1].spec.nussbaum is not None
    np.testing.assert_allclose(sweep.peaks["nussbaum"][1], np.abs(nb.regulation(2.0, "nussbaum").x).max())
    assert sweep.kappa_runs[0].spec.nussbaum.kappa0 == 0.0 and sweep.kappa_runs[2].spec.nussbaum.kappa0 == 4.75
    peaks = sweep.kappa_peaks
    assert peaks[1] <= 1.01 and peaks[2] > 15, f"a kappa_0 past 3 pi/2 starts in a lobe of the wrong sign: {peaks}"


def test_the_sweep_and_noise_figures_draw_what_they_say():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep = nb.start_sweep(2.0, starts=[0.1, 1.0, 3.0], kappa_starts=[0.0, 2.0, 5.0])
    fig, (ax_s, ax_k) = plt.subplots(1, 2)
    nb.plot_start_sweep(ax_s, ax_k, sweep)
    assert [line.get_label() for line in ax_s.get_lines()] == ["right sign", "Nussbaum", "peak = start"]
    assert ax_s.get_xlabel() and ax_s.get_ylabel() and ax_k.get_xlabel() and ax_s.get_legend() is not None
    dotted = [line for line in ax_k.get_lines() if line.get_linestyle() == ":"]
    assert len(dotted) == 2, "the zeros pi/2 and 3 pi/2 of N between kappa_0 = 0 and 5 are dotted"
    plt.close(fig)
    noise = nb.measurement_noise(0.2, seed=1)
    runs = {"right sign": nb.regulation(2.0, "right", noise=noise, t_final=5.0),
            "Nussbaum": nb.regulation(2.0, "nussbaum", noise=noise, t_final=5.0)}
    fig, (ax_x, ax_k) = plt.subplots(1, 2)
    nb.plot_noisy_runs(ax_x, ax_k, runs)
    assert [line.get_label() for line in ax_x.get_lines()] == ["right sign", "Nussbaum"]
    kappa_line = ax_k.get_lines()[0]
    np.testing.assert_allclose(kappa_line.get_ydata(), runs["Nussbaum"].kappa[::40])
    assert ax_x.get_yscale() == "log" and "(s)" in ax_x.get_xlabel() and ax_k.get_ylabel()
    plt.close(fig)


def test_plot_runs_ends_a_curve_below_its_floor():
    values = np.array([1.0, -1e-3, 1e-12, 0.0])
    shown = nb._above(values, 1e-10)
    np.testing.assert_array_equal(shown[:2], [1.0, 1e-3])
    assert np.isnan(shown[2:]).all(), "below the floor a curve ends instead of running along the axis"


# --- issue 21, class 7: the constructor and the solver --------------------------------------------------------

def test_the_constructor_refuses_an_unknown_keyword_with_a_suggestion():
    with pytest.raises(ml.MRACInputError) as info:
        ml.LoopSpec(gamma=1)
    assert info.value.parameter == "gamma" and "did you mean 'Gamma'?" in str(info.value)
    with pytest.raises(ml.MRACInputError, match="did you mean 'nussbaum'"):
        ml.LoopSpec(nusbaum=1.0)
    assert ml.LoopSpec((1.0, 1.2), 2.0) == ml.LESSON_EXAMPLE, "values in order still work"


def test_N_of_a_result_is_the_kernels_N():
    from mrac_lesson.core.dynamics import nussbaum_value
    from mrac_lesson.core.simulation import nussbaum_values

    kappa = np.linspace(-20.0, 20.0, 801)
    for code, name in enumerate(NUSSBAUM_FUNCTIONS):
        np.testing.assert_allclose(nussbaum_values(kappa, name), [nussbaum_value(k, float(code)) for k in kappa],
                                   rtol=1e-15, atol=1e-12)
        np.testing.assert_allclose(nussbaum_values(kappa, name), nb.function(name)(kappa), rtol=1e-15, atol=1e-12)
