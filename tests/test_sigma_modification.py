"""Sigma-modification (``sigma_mod``), the option that proves the law's one record.

``theta_hat_dot = -s_b Gamma omega sigma_e - sigma_mod Gamma theta_hat``: off by default (the lesson's numbers
unchanged to the bit), checked by its own rule, simulated by RK4, RK45 and the sweeps, refused by the
environments that run the lesson's loop only, and booked in ``V_dot`` as
``leakage_term = -sigma_mod |b_p| theta_tilde^T theta_hat``, so that ``V_dot = dissipation + mixed_term +
extra_term + leakage_term`` holds along every run. The records (kernel parameters, sweep parameters,
diagnostics, results, command line) follow from the spec's fields; the tests below that loop over
``OPTIONS`` cover an option added later with no change.
"""

import dataclasses

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson.cli import build_parser, main
from mrac_lesson.core import dynamics
from mrac_lesson.core.diagnostics import Diagnostics
from mrac_lesson.core.dynamics import (BATCH_PER_RUN, DESIGN_FIELDS, V_DOT_TERMS, BatchParams, DiagnosticBuffers,
                                       LoopParams)
from mrac_lesson.core.spec import FIELD_INFO, FIELDS, KERNEL_OPTIONS, OPTIONS, require_lesson_loop
from mrac_lesson.core.simulation import RK45_RTOL
from conftest import LESSON_FINAL_ERROR_NORM, LESSON_FINAL_THETA, cumulative_simpson, finite_difference_V_dot
from numpy_loop import assert_rhs_matches_numpy, numpy_design, numpy_rhs

SIGMA = 0.2
#: Loops with sigma-modification: the example, a negative gain (|b_p| matters), and with the violations on too.
CASES = {
    "example": dict(sigma_mod=SIGMA),
    "negative b_p": dict(sigma_mod=0.5, b_p=-1.5, sign_b=-1.0, theta0=(0.3, -0.2, 0.1)),
    "sine, full Gamma": dict(sigma_mod=0.05, reference="sine", Gamma=[[8.0, 1.0, 0.5], [1.0, 6.0, 0.0],
                                                                       [0.5, 0.0, 5.0]]),
    "with violations": dict(sigma_mod=0.1, disturbance=0.2, u_max=0.8, tau_a=0.03),
}
#: One value that switches each option on (an option added to LoopSpec needs an entry here, which the first
#: test asks for).
ON = {"disturbance": 0.1, "u_max": 1.0, "tau_a": 0.05, "sigma_mod": 0.1, "noise": 0.1, "nussbaum": 1.0}


# --- independent numpy versions of the loop and its bookkeeping -------------------------------------------------

def numpy_V_and_rate(res):
    """``V``, ``V_dot`` by the chain rule (with numpy's right-hand side) and ``-sigma |b_p| theta_tilde' theta_hat``."""
    spec = res.spec
    n = spec.order
    P, theta_star = numpy_design(spec)
    Gamma_inv = np.linalg.inv(spec.Gamma_matrix)
    e = res.z[:, :n] - res.z[:, n:2 * n]
    theta_hat = res.z[:, 2 * n:3 * n + 1]
    theta_tilde = theta_hat - theta_star
    z_dot = np.array([numpy_rhs(z, r, d, spec, P) for z, r, d in zip(res.z, res.r, res.d)])
    e_dot = z_dot[:, :n] - z_dot[:, n:2 * n]
    V = 0.5 * np.einsum("ki,ij,kj->k", e, P, e) + 0.5 * abs(spec.b_p) * np.einsum("ki,ij,kj->k", theta_tilde,
                                                                                   Gamma_inv, theta_tilde)
    V_dot = np.einsum("ki,ij,kj->k", e, P, e_dot) + abs(spec.b_p) * np.einsum(
        "ki,ij,kj->k", theta_tilde, Gamma_inv, z_dot[:, 2 * n:3 * n + 1])
    leakage = -(spec.sigma_mod or 0.0) * abs(spec.b_p) * np.sum(theta_tilde * theta_hat, axis=1)
    return V, V_dot, leakage


# --- off by default, and the lesson's numbers ------------------------------------------------------------------

def test_every_option_has_a_value_that_switches_it_on_here():
    assert set(ON) == set(OPTIONS), "add the new option to ON (one value that switches it on)"
    assert "sigma_mod" in OPTIONS and FIELD_INFO["sigma_mod"]["kind"] == "law"


def test_off_by_default_and_zero_is_off(lesson_run):
    assert ml.LESSON_EXAMPLE.sigma_mod is None and ml.LESSON_EXAMPLE.options_on == ()
    assert ml.LoopSpec(sigma_mod=0) == ml.LESSON_EXAMPLE and ml.LoopSpec(sigma_mod=0.0).sigma_mod is None
    assert ml.LoopSpec(sigma_mod=-0.0) == ml.LESSON_EXAMPLE
    assert ml.ClosedLoop(ml.LESSON_EXAMPLE).params.sigma_mod is None, "off is None: compiled without a trace"
    assert f"{lesson_run.final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM
    np.testing.assert_allclose(lesson_run.final_theta, LESSON_FINAL_THETA, rtol=0, atol=5e-9)
    assert not lesson_run.leakage_term.any(), "no leakage, no leakage term"


def test_on_is_an_option_of_the_law_not_a_violation():
    spec = ml.LoopSpec(sigma_mod=0.1, u_max=2.0)
    assert spec.options_on == ("u_max", "sigma_mod") and spec.violations == ("u_max",)
    assert spec.kernel_options() == {"u_max": 2.0, "tau_a": None, "sigma_mod": 0.1, "noise": None, "nussbaum": None}
    assert spec.changes() == {"u_max": 2.0, "sigma_mod": 0.1}


@pytest.mark.parametrize("value, words", [
    (-0.1, "zero or positive"), (float("nan"), "finite"), (float("inf"), "finite"), (1e60, "beyond"),
    ("0.1", "text"), ([0.1, 0.2], "single number"), (1j, "complex"), (object(), "a number"),
])
def test_bad_values_are_refused_naming_sigma_mod(value, words):
    for make in (lambda: ml.LoopSpec(sigma_mod=value), lambda: ml.simulate(sigma_mod=value),
                 lambda: ml.LESSON_EXAMPLE.replace(sigma_mod=value)):
        with pytest.raises(ml.MRACInputError) as info:
            make()
        assert info.value.parameter == "sigma_mod"
        assert words in str(info.value), str(info.value)


def test_a_misspelt_keyword_is_pointed_at_sigma_mod():
    with pytest.raises(ml.MRACInputError, match="did you mean 'sigma_mod'"):
        ml.simulate(sigma_m0d=0.1)


# --- the right-hand side and the runs --------------------------------------------------------------------------

@pytest.mark.parametrize("changes", CASES.values(), ids=CASES.keys())
def test_right_hand_side_matches_an_independent_numpy_one(changes):
    spec = ml.LESSON_EXAMPLE.replace(**changes)
    assert_rhs_matches_numpy(spec, draws=50, seed=11)


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
@pytest.mark.parametrize("changes", CASES.values(), ids=CASES.keys())
def test_V_dot_bookkeeping_holds_along_a_run(changes, solver):
    """V_dot = dissipation + mixed + extra + leakage at every sample, each against numpy, the leakage not zero."""
    res = ml.simulate(t_final=6.0, solver=solver, **changes)
    assert res.success, res.message
    assert tuple(res.V_dot_terms) == V_DOT_TERMS == ("dissipation", "mixed_term", "extra_term", "leakage_term",
                                                     "noise_term", "nussbaum_term")
    assert not res.noise_term.any() and not res.nussbaum_term.any(), "no noise, no Nussbaum law: their terms are 0"
    scale = np.max(np.abs(res.V_dot))
    np.testing.assert_allclose(res.V_dot, res.dissipation + res.mixed_term + res.extra_term + res.leakage_term,
                               rtol=0, atol=1e-12 * scale, err_msg="V_dot is not the sum of its terms")
    V, V_dot, leakage = numpy_V_and_rate(res)
    np.testing.assert_allclose(res.V, V, rtol=1e-11, atol=1e-14, err_msg="V differs from numpy's")
    np.testing.assert_allclose(res.V_dot, V_dot, rtol=0, atol=1e-10 * scale, err_msg="V_dot differs from numpy's")
    np.testing.assert_allclose(res.leakage_term, leakage, rtol=1e-12, atol=1e-14 * scale,
                               err_msg="the leakage term differs from -sigma |b_p| theta_tilde' theta_hat")
    assert np.max(np.abs(res.leakage_term)) > 1e-3 * scale, "the leakage should add a term that is not zero"
    assert not res.mixed_term.any(), "the sign is right: no mixed term"


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
def test_V_dot_agrees_with_a_finite_difference_of_V(solver):
    """d/dt of V (from the samples alone) is V_dot, and V(t) - V(0) its integral."""
    res = ml.simulate(sigma_mod=SIGMA, t_final=8.0, solver=solver, theta0=(0.5, -0.5, 0.5))
    error, tolerance = finite_difference_V_dot(res.t, res.V, res.V_dot)
    if solver == "rk45":  # its samples carry its own error, about rtol |V|, which the difference divides by h
        tolerance = tolerance + RK45_RTOL * np.abs(res.V[2:-2]) / res.dt
    worst = int(np.argmax(error / tolerance))
    assert np.all(error <= tolerance), (f"d/dt V differs from V_dot by {error[worst]:.3g} > {tolerance[worst]:.3g} "
                                        f"at t = {res.t[worst + 2]:.3f} s")
    integral = cumulative_simpson(np.asarray(res.V_dot), res.t)
    rise = res.V[::2][:integral.size] - res.V[0]
    bound = (1e-10 if solver == "rk4" else 1e-8) * np.max(res.V)
    assert np.max(np.abs(integral - rise)) < bound, "V(t) - V(0) should be the integral of V_dot"
    assert np.max(np.abs(res.leakage_term)) > 0.01 * np.max(np.abs(res.V_dot))


def test_rk4_and_rk45_agree_with_leakage():
    rk4, rk45 = ml.simulate(sigma_mod=SIGMA), ml.simulate(sigma_mod=SIGMA, solver="rk45")
    np.testing.assert_allclose(rk45.z, rk4.z, rtol=0, atol=1e-6)
    assert rk4.final_error_norm > 1e-2, "leakage trades exact tracking for boundedness: e does not vanish"


def test_leakage_stops_the_drift_a_hum_causes():
    """The drift of 12_beyond_the_theorem (0.3 Hz hum, unit step, 500 s): ||theta_tilde|| grows without leakage
    and stands still with sigma_mod = 0.01."""
    hum = lambda t: 0.3 * np.sin(2 * np.pi * 0.3 * t)  # noqa: E731
    marks = None
    norms = {}
    for sigma in (None, 0.01):
        res = ml.simulate(disturbance=hum, t_final=500.0, sigma_mod=sigma)
        assert res.success, res.message
        marks = np.searchsorted(res.t, [300.0, 400.0, 500.0])
        norms[sigma] = np.linalg.norm(res.theta_tilde[marks], axis=1)
    assert np.all(np.diff(norms[None]) > 0.1), f"without leakage the estimates should drift: {norms[None]}"
    assert np.ptp(norms[0.01]) < 1e-3, f"with leakage they should stay put: {norms[0.01]}"


# --- the sweeps ----------------------------------------------------------------------------------------------

def test_a_sweep_with_leakage_matches_single_runs():
    spec = ml.LESSON_EXAMPLE.replace(sigma_mod=SIGMA, t_final=10.0)
    b_p, Gamma = [0.5, 2.0, -1.0], [[8, 8, 5], [1, 2, 3], [20, 20, 20]]
    sign_b = [1.0, 1.0, -1.0]
    sweep = ml.simulate_batch(spec, b_p=b_p, Gamma=Gamma, sign_b=sign_b, progress=False)
    for j in range(3):
        single = ml.simulate(spec, b_p=b_p[j], Gamma=Gamma[j], sign_b=sign_b[j])
        assert sweep.status[j] == single.status
        np.testing.assert_allclose(sweep.z_final[j], single.z[-1], rtol=0, atol=1e-12)
        assert sweep.spec_of(j) == single.spec
    off = ml.simulate_batch(spec.replace(sigma_mod=None), b_p=b_p, Gamma=Gamma, sign_b=sign_b, progress=False)
    assert np.max(np.abs(off.z_final - sweep.z_final)) > 1e-3, "the sweep must run the leakage"


def test_sigma_mod_is_shared_by_every_run_of_a_sweep():
    with pytest.raises(ml.MRACInputError, match="shared by every run") as info:
        ml.simulate_batch(sigma_mod=[0.1, 0.2], progress=False)
    assert info.value.parameter == "sigma_mod"


# --- one record: everything else follows from the spec's fields ------------------------------------------------

def test_the_kernel_records_are_built_from_the_spec():
    assert LoopParams._fields == DESIGN_FIELDS + KERNEL_OPTIONS + ("order_tag",)
    assert KERNEL_OPTIONS == tuple(name for name in OPTIONS if name != "disturbance")
    assert set(BatchParams._fields) == set(LoopParams._fields) - {"order_tag"} | {"r_scale"}
    assert set(BATCH_PER_RUN) <= set(BatchParams._fields)
    loop = ml.ClosedLoop(ml.LoopSpec(sigma_mod=0.3, u_max=1.5))
    assert loop.params.sigma_mod == 0.3 and loop.params.u_max == 1.5 and loop.params.tau_a is None
    run = dynamics.run_params(BatchParams(**{name: np.array([getattr(loop.params, name)] * 2)
                                             if name in BATCH_PER_RUN and name != "r_scale"
                                             else np.ones(2) if name == "r_scale" else getattr(loop.params, name)
                                             for name in BatchParams._fields}), loop.params.order_tag, 1)
    assert run._fields == loop.params._fields and run.sigma_mod == 0.3


def test_the_memory_estimate_counts_every_signal_of_the_record():
    spec = ml.LoopSpec(tau_a=0.1)
    scalars = len(DiagnosticBuffers._fields) - 2  # all but z_dot and theta_tilde
    assert spec.bytes_per_sample == 8 * (2 * spec.state_size + spec.order + 1 + scalars + 4), (
        "LoopSpec.bytes_per_sample should count t, r, d, nu and one number per scalar buffer of DiagnosticBuffers")


def test_the_diagnostics_and_the_results_take_their_names_from_the_record(lesson_run):
    assert tuple(f.name for f in dataclasses.fields(Diagnostics)) == DiagnosticBuffers._fields
    assert "leakage_term" in DiagnosticBuffers._fields
    for name in DiagnosticBuffers._fields:
        assert getattr(lesson_run, name) is getattr(lesson_run.diagnostics, name), name
    assert Diagnostics.__module__ == "mrac_lesson.core.diagnostics"


@pytest.mark.parametrize("option", OPTIONS)
def test_every_option_has_its_flag_help_and_off_default(option, capsys):
    flag = "--" + option.replace("_", "-")
    action = next(a for a in build_parser()._actions if flag in a.option_strings)
    assert FIELD_INFO[option]["help"] in action.help and action.help.endswith("(default: off)")
    assert option in FIELDS


def test_the_command_line_runs_sigma_mod(tmp_path, capsys):
    csv = tmp_path / "o.csv"
    assert main(["--sigma-mod", "0.2", "--t-final", "5", "--csv", str(csv), "--no-plots"]) == 0
    expected = ml.simulate(sigma_mod=0.2, t_final=5)
    assert f"Final tracking-error norm: {expected.final_error_norm:.6e}" in capsys.readouterr().out
    np.testing.assert_array_equal(np.loadtxt(csv, delimiter=",", skiprows=1)[:, 7:10], expected.theta)
    assert main(["--sigma-mod", "-1", "--csv", str(csv), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert "'sigma_mod'" in err and "zero or positive" in err and "Traceback" not in err


@pytest.mark.parametrize("option", OPTIONS)
def test_the_environments_of_the_lesson_loop_refuse_every_option(option):
    """One guard, reading the spec's options: the plain script, sympy, the block diagram and the cross-check."""
    from mrac_lesson.environments import block_diagram, cross_check, symbolic

    spec = ml.LESSON_EXAMPLE.replace(t_final=0.1, **{option: ON[option]})
    refusals = {
        "guard": lambda: require_lesson_loop(spec, "this environment"),
        "plain script": lambda: cross_check.run_environment("plain script", spec),
        "symbolic": lambda: symbolic.rhs_function(spec),
        "rhs_check": lambda: cross_check.rhs_check(spec, samples=2),
        "block diagram": lambda: block_diagram.simulate_block_diagram(spec),
        "loop_blocks": lambda: block_diagram.loop_blocks(ml.ClosedLoop(spec)),
        "cross_check": lambda: cross_check.cross_check(spec),
    }
    for where, call in refusals.items():
        with pytest.raises(ml.MRACInputError) as info:
            call()
        assert info.value.parameter == option, where
        assert "lesson's loop only" in str(info.value), where
    for name in ("compiled", "adaptive solver"):  # they run every option
        assert option in cross_check.IMPLEMENTS[name]
        assert cross_check.run_environment(name, spec).z.shape[0] == spec.steps + 1
    require_lesson_loop(spec, "this environment", implements=OPTIONS)  # an environment that implements it
