"""The package's objects behave like Python values: ==, hash, read-only arrays, pickling, one keyword check."""

import concurrent.futures
import inspect
import multiprocessing
import pickle

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson import (AdaptiveController, CanonicalPlant, ClosedLoop, DivergenceError, LESSON_EXAMPLE, LoopSpec,
                         MatchingError, MRACInputError, ReferenceModel)
from mrac_lesson.core.diagnostics import SIGNALS, Diagnostics
from mrac_lesson.widgets.explorer import Explorer
from mrac_lesson.topics.monitoring import simulate_polarity_flip
from mrac_lesson.core.spec import FIELDS
from conftest import WRONG_SIGN_MESSAGE, WRONG_SIGN_SAMPLES

#: One value per setting that differs from the example's (each a valid spec on its own).
OTHER_VALUE = {
    "a_p": (1.0, 1.3), "b_p": 2.5, "a_m": (4.0, 5.0), "b_m": 3.0, "sign_b": -1.0, "Gamma": (8.0, 8.0, 6.0),
    "Q": (1.0, 2.0), "x0": (0.7, -0.5), "xm0": (0.1, 0.0), "theta0": (0.0, 0.0, 0.1), "t_final": 19.0,
    "dt": 0.001, "solver": "rk45", "reference": "sine", "ref_amplitude": 1.5, "ref_frequency": 0.3, "bound": 1e9,
    "disturbance": 0.1, "u_max": 3.0, "tau_a": 0.05, "sigma_mod": 0.1, "noise": 0.01, "nussbaum": 1.0,
}


def test_every_setting_has_another_value_here():
    assert set(OTHER_VALUE) == set(FIELDS)


def assert_value_semantics(make, vary):
    """``make()`` twice gives equal objects with equal hashes; each ``vary`` gives an unequal one."""
    a, b = make(), make()
    assert a is not b
    assert a == b and not (a != b)
    assert hash(a) == hash(b)
    assert len({a, b}) == 1 and {a: "x"}[b] == "x"
    for label, other in vary:
        assert other != a, label
        assert not (other == a), label
        assert len({a, other}) == 2, label
    assert a != "something else"


# --- == and hash -----------------------------------------------------------------------------------------------

def test_loop_spec():
    assert_value_semantics(lambda: LoopSpec(b_p=3.0, Gamma=[8, 8, 5], reference="square"),
                           [(name, LoopSpec(b_p=3.0, Gamma=[8, 8, 5], reference="square").replace(**{name: value}))
                            for name, value in OTHER_VALUE.items() if name not in ("b_p", "reference")]
                           + [("b_p", LoopSpec(b_p=2.5, Gamma=[8, 8, 5], reference="square")),
                              ("reference", LoopSpec(b_p=3.0, Gamma=[8, 8, 5], reference="sine"))])
    for name, value in OTHER_VALUE.items():
        changed = LESSON_EXAMPLE.replace(**{name: value})
        assert changed != LESSON_EXAMPLE, name
        assert changed.replace(**{name: getattr(LESSON_EXAMPLE, name)}) == LESSON_EXAMPLE, name


def test_spellings_of_one_setting_are_one_value():
    assert LoopSpec(b_p=2) == LoopSpec(b_p=2.0) == LESSON_EXAMPLE
    assert LoopSpec(a_p=np.array([1, 1.2])) == LoopSpec(a_p=[1.0, 1.2]) == LESSON_EXAMPLE
    assert LoopSpec(Gamma=4.0) == LoopSpec(Gamma=[4, 4, 4]) == LoopSpec(Gamma=4.0 * np.eye(3))
    assert hash(LoopSpec(Gamma=4.0)) == hash(LoopSpec(Gamma=4.0 * np.eye(3)))


def test_the_default_spelled_out_is_the_default():
    """Gamma=diag(8, 8, 5), Q=I and x0=(0.7, -0.4) are the example's settings: the same spec, not a change."""
    for name, value in (("Gamma", [8.0, 8.0, 5.0]), ("Q", np.eye(2)), ("x0", (0.7, -0.4))):
        spelled = LESSON_EXAMPLE.replace(**{name: value})
        assert spelled == LESSON_EXAMPLE and hash(spelled) == hash(LESSON_EXAMPLE), name
        assert spelled.changes() == {}, name


def test_plant_model_and_controller():
    assert_value_semantics(lambda: CanonicalPlant((1.0, 1.2), 2.0),
                           [("a_p", CanonicalPlant((1.0, 1.3), 2.0)), ("b_p", CanonicalPlant((1.0, 1.2), -2.0))])
    assert_value_semantics(lambda: ReferenceModel((4.0, 4.0), 4.0),
                           [("a_m", ReferenceModel((4.0, 5.0), 4.0)), ("b_m", ReferenceModel((4.0, 4.0), 3.0))])
    G, Q = np.diag([8.0, 8.0, 5.0]), np.eye(2)
    assert_value_semantics(lambda: AdaptiveController(1.0, G.copy(), Q.copy()),
                           [("sign_b", AdaptiveController(-1.0, G, Q)),
                            ("Gamma", AdaptiveController(1.0, 2.0 * G, Q)),
                            ("Q", AdaptiveController(1.0, G, 2.0 * Q))])


def test_closed_loop():
    assert_value_semantics(lambda: ClosedLoop.from_spec(b_p=3.0),
                           [(name, ClosedLoop.from_spec(b_p=3.0, **{name: value}))
                            for name, value in OTHER_VALUE.items() if name != "b_p"])
    assert ClosedLoop(LESSON_EXAMPLE) == ClosedLoop.from_spec()
    assert ClosedLoop.from_spec().controller == ClosedLoop(LESSON_EXAMPLE).controller


def test_simulation_result_and_diagnostics():
    short = LESSON_EXAMPLE.replace(t_final=2.0)
    assert_value_semantics(lambda: ml.simulate(short),
                           [("b_p", ml.simulate(short, b_p=2.5)), ("sign_b", ml.simulate(short, sign_b=-1)),
                            ("t_final", ml.simulate(short, t_final=1.0))])
    assert_value_semantics(lambda: ml.simulate(short).diagnostics,
                           [("Gamma", ml.simulate(short, Gamma=[1, 1, 1]).diagnostics)])
    assert isinstance(ml.simulate(short).diagnostics, Diagnostics)


def test_batch_result():
    spec = LESSON_EXAMPLE.replace(t_final=2.0)
    assert_value_semantics(lambda: ml.simulate_batch(spec, b_p=[1.0, 2.0], progress=False),
                           [("b_p", ml.simulate_batch(spec, b_p=[1.0, 3.0], progress=False)),
                            ("spec", ml.simulate_batch(spec.replace(t_final=1.0), b_p=[1.0, 2.0], progress=False)),
                            ("sign_b", ml.simulate_batch(spec, b_p=[1.0, 2.0], sign_b=[1.0, -1.0],
                                                         progress=False))])


# --- read-only arrays ------------------------------------------------------------------------------------------

RESULT_ARRAYS = ("t", "z", "r", "x", "xm", "e", "theta", "theta_star", "P") + SIGNALS  # SIGNALS: u, ..., leakage_term


@pytest.mark.parametrize("name", RESULT_ARRAYS)
def test_the_arrays_of_a_result_are_read_only(lesson_run, name):
    arr = getattr(lesson_run, name)
    assert isinstance(arr, np.ndarray)
    assert not arr.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        arr.flat[0] = 123.0
    assert getattr(lesson_run, name).flat[0] != 123.0


def test_the_loops_matrices_are_read_only(lesson_run):
    loop = lesson_run.loop
    for name, arr in [("plant.A_p", loop.plant.A_p), ("model.A_m", loop.model.A_m), ("Gamma", loop.Gamma),
                      ("Q", loop.Q), ("Pb0", loop.Pb0)] + [(f"params.{f}", v) for f, v in loop.params._asdict().items()
                                                           if isinstance(v, np.ndarray)]:
        assert not arr.flags.writeable, name


def test_the_arrays_of_a_sweep_are_read_only():
    sweep = ml.simulate_batch(LESSON_EXAMPLE.replace(t_final=1.0), b_p=[1.0, 2.0], progress=False)
    for name in ("b_p", "sign_b", "ref_amplitude", "Gamma", "A_p", "z0", "status", "t_stop", "z_final",
                 "final_error_norm", "final_theta", "peak_e", "peak_u", "h_rho", "theta_star"):
        assert not getattr(sweep, name).flags.writeable, name
    assert not sweep.columns["b_p"].flags.writeable


def test_final_theta_is_a_copy(lesson_run):
    theta = lesson_run.final_theta
    theta[0] = 99.0
    assert lesson_run.final_theta[0] != 99.0


# --- pickling ----------------------------------------------------------------------------------------------------

def test_exceptions_survive_pickling(wrong_sign_run):
    for exc in (MRACInputError("b_p", "must be nonzero"), MatchingError("A_p", "rows differ")):
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc)
        assert (back.parameter, back.problem, str(back)) == (exc.parameter, exc.problem, str(exc))
    exc = DivergenceError(wrong_sign_run)
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is DivergenceError and str(back) == WRONG_SIGN_MESSAGE
    assert back.result == wrong_sign_run and back.result.t.size == WRONG_SIGN_SAMPLES


def test_a_result_pickles(lesson_run, wrong_sign_run):
    for res in (lesson_run, wrong_sign_run, ml.simulate(t_final=1.0, solver="rk45")):
        back = pickle.loads(pickle.dumps(res))
        assert back == res and hash(back) == hash(res)
        assert back.message == res.message and back.status == res.status and back.t_stop == res.t_stop
        np.testing.assert_array_equal(back.V, res.V)
        assert not back.z.flags.writeable


def test_a_spec_and_a_sweep_pickle():
    spec = LESSON_EXAMPLE.replace(b_p=-1.0, sign_b=-1.0, reference="multisine")
    assert pickle.loads(pickle.dumps(spec)) == spec
    sweep = ml.simulate_batch(LESSON_EXAMPLE.replace(t_final=1.0), b_p=[1.0, 2.0], progress=False)
    back = pickle.loads(pickle.dumps(sweep))
    np.testing.assert_array_equal(back.z_final, sweep.z_final)
    assert back.spec == sweep.spec


def _raise_input_error():
    ml.simulate(b_p=0.0)


def _raise_divergence():
    ml.simulate(sign_b=-1, raise_on_divergence=True)


def _short_run():
    return ml.simulate(t_final=0.5)


def test_a_process_pool_hands_the_errors_and_results_back():
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        bad, diverged, run = pool.submit(_raise_input_error), pool.submit(_raise_divergence), pool.submit(_short_run)
        with pytest.raises(MRACInputError) as info:
            bad.result(timeout=300)
        assert type(info.value) is MRACInputError and info.value.parameter == "b_p"
        assert "nonzero" in info.value.problem
        with pytest.raises(DivergenceError) as info:
            diverged.result(timeout=300)
        assert str(info.value) == WRONG_SIGN_MESSAGE and info.value.result.t.size == WRONG_SIGN_SAMPLES
        assert run.result(timeout=300) == ml.simulate(t_final=0.5)


# --- one keyword check for every entry point ---------------------------------------------------------------------

ENTRY_POINTS = {
    "simulate": lambda **kw: ml.simulate(**kw),
    "simulate with a spec": lambda **kw: ml.simulate(LESSON_EXAMPLE, **kw),
    "simulate_batch": lambda **kw: ml.simulate_batch(progress=False, **{k: [v] for k, v in kw.items()}),
    "LoopSpec.replace": lambda **kw: LESSON_EXAMPLE.replace(**kw),
    "ClosedLoop.from_spec": lambda **kw: ClosedLoop.from_spec(**kw),
    "Explorer": lambda **kw: Explorer(**kw),
    "simulate_polarity_flip": lambda **kw: simulate_polarity_flip(**kw),
}


def _unknown_keyword_error(call, **kw):
    with pytest.raises(MRACInputError) as info:
        call(**kw)
    return info.value


@pytest.mark.parametrize("entry", ENTRY_POINTS)
@pytest.mark.parametrize("wrong, right", [("bp", "b_p"), ("gamma", "Gamma"), ("sign", "sign_b"), ("tfinal", "t_final")])
def test_an_unknown_keyword_is_the_same_error_everywhere(entry, wrong, right):
    reference = _unknown_keyword_error(LESSON_EXAMPLE.replace, **{wrong: 1.0})
    assert reference.parameter == wrong and f"did you mean '{right}'?" in str(reference)
    got = _unknown_keyword_error(ENTRY_POINTS[entry], **{wrong: 1.0})
    assert type(got) is MRACInputError
    assert got.parameter == wrong
    assert str(got) == str(reference), entry


def test_simulates_signature_lists_every_setting_with_the_examples_default():
    params = inspect.signature(ml.simulate).parameters
    for name in FIELDS:
        assert name in params, name
        assert params[name].kind is inspect.Parameter.KEYWORD_ONLY
        assert params[name].default == getattr(LESSON_EXAMPLE, name), name
    assert list(params)[0] == "spec" and params["spec"].default is None
    assert "raise_on_divergence" in params
