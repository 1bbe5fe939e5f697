"""Regression tests for reliability round two (issue 21): classes 3 (a sweep's total work), 7 (raw exceptions),
8 (silent conversions) and 10 (misleading results and messages).

One test per class over several inputs, beyond the issue's quoted case: every numeric setting, every sweepable
column, both integrators. The checkers' bounds (class 6) are in ``test_exercises.py``.
"""

from __future__ import annotations

import datetime
import time

import numpy as np
import pytest

import mrac_lesson as ml
import mrac_lesson.core.batch as batch
from mrac_lesson.core.references import make_reference
from mrac_lesson.core.spec import FIELDS, MAX_STEPS, MAX_TRAJECTORY_BYTES
from mrac_lesson.core.validation import MAX_MAGNITUDE, short_repr
from mrac_lesson.topics import sweeps
from mrac_lesson.topics import violations as vi

SHORT = ml.LESSON_EXAMPLE.replace(t_final=0.1)


class FloatRaises:
    """A number-like object whose conversion to float raises."""

    def __float__(self):
        raise RuntimeError("no float here")


class ArrayRaises:
    """An array-like object whose conversion to an array raises."""

    def __array__(self, *args, **kwargs):
        raise RuntimeError("no array here")


class LenRaises:
    """A sequence-like object whose len() and iteration raise."""

    def __len__(self):
        raise RuntimeError("no length here")

    def __iter__(self):
        raise RuntimeError("no items here")


class ReprRaises:
    def __repr__(self):
        raise RuntimeError("no repr here")


RAISING = [FloatRaises(), ArrayRaises(), [FloatRaises(), 1.0], [1.0, ArrayRaises()]]
#: Every numeric setting of LoopSpec (all but the solver's and the command's names), the options included.
NUMERIC_SETTINGS = tuple(name for name in FIELDS if name not in ("solver", "reference"))


def refused(call, parameter):
    """Run ``call``; it must raise MRACInputError naming ``parameter`` (and nothing else); return the error."""
    with pytest.raises(ml.MRACInputError) as info:
        call()
    assert info.value.parameter == parameter, f"expected the error to name {parameter!r}: {info.value}"
    assert len(str(info.value)) < 400, f"the message should be one short line: {info.value}"
    return info.value


# --- class 3: a sweep's total steps and memory are bounded, refused before any work --------------------------

@pytest.fixture
def no_kernel(monkeypatch):
    """The sweep kernel fails the test if it is called: a refusal must come before any work."""
    def kernel(*args, **kwargs):
        raise AssertionError("the sweep kernel ran: the refusal must come before any work")
    monkeypatch.setattr(batch, "rk4_batch", kernel)


@pytest.mark.parametrize("spec, runs, column, words", [
    (None, 1_000_000, "b_p", "10,000,000,000 steps"),                                # the case
    (None, batch.MAX_SWEEP_STEPS // 10_000 + 1, "sign_b", "more than 1,000,000,000"),   # one run past the bound
    (ml.LESSON_EXAMPLE.replace(t_final=20_000.0, dt=0.01), 600, "ref_amplitude", "1,200,000,000 steps"),
    (ml.LESSON_EXAMPLE.replace(t_final=0.004), 10_000_000, "b_p", "GiB"),            # short runs: memory
])
def test_class3_a_sweep_beyond_its_work_or_memory_is_refused_at_once(no_kernel, spec, runs, column, words):
    values = np.ones(runs)
    start = time.perf_counter()
    error = refused(lambda: ml.simulate_batch(spec, progress=False, **{column: values}), column)
    assert time.perf_counter() - start < 5.0, "the refusal should come at once, before the values are checked"
    assert words in str(error), f"the message should say the size the sweep would need: {error}"


def test_class3_the_bounds_match_what_the_message_says_and_what_the_suite_runs():
    steps, size = batch.sweep_size(ml.LESSON_EXAMPLE, sweeps.MAX_MONTE_CARLO_RUNS,
                                   ("a_p", "b_p", "sign_b", "x0", "xm0", "theta0"))
    assert steps <= batch.MAX_SWEEP_STEPS and size <= batch.MAX_SWEEP_BYTES, \
        "the largest Monte Carlo sample_runs allows must fit one sweep"
    assert batch.MAX_SWEEP_BYTES == MAX_TRAJECTORY_BYTES, "a sweep's memory is bounded as one run's trajectory"
    small = ml.simulate_batch(SHORT, b_p=[1.0, 2.0], progress=False)
    assert small.runs == 2 and small.success.all(), "a small sweep still runs"


def test_class3_memory_estimate_is_not_below_what_a_sweep_takes():
    import tracemalloc

    spec = ml.LESSON_EXAMPLE.replace(t_final=0.004)
    runs = 20_000
    columns = dict(b_p=np.ones(runs), Gamma=np.ones((runs, 3)), x0=np.zeros((runs, 2)))
    ml.simulate_batch(spec, progress=False, b_p=[1.0])          # compiled before the measurement
    tracemalloc.start()
    try:
        ml.simulate_batch(spec, progress=False, **columns)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = batch.sweep_size(spec, runs, tuple(columns))[1]
    assert peak <= estimate <= 3 * peak, f"the estimate {estimate:,} B should bound the peak {peak:,} B closely"


def test_class3_full_reruns_are_bounded_by_their_total_steps(monkeypatch):
    spec = ml.LESSON_EXAMPLE.replace(t_final=100.0)           # 50,000 steps per full run
    one = ml.simulate_batch(spec, b_p=[2.0], progress=False)

    def simulate(*args, **kwargs):
        raise AssertionError("a full run started: the refusal must come before any work")
    monkeypatch.setattr(ml.core.simulation, "simulate", simulate)
    count = MAX_STEPS // spec.steps + 1
    error = refused(lambda: sweeps.lyapunov_ratios(one, [0] * count), "indices")
    assert f"{count * spec.steps:,} steps" in str(error), f"the message should say the steps needed: {error}"


# --- class 7: whatever a value's conversion raises is the documented error, naming the parameter ---------------

@pytest.mark.parametrize("name", NUMERIC_SETTINGS)
@pytest.mark.parametrize("bad", RAISING, ids=["float", "array", "float-in-list", "array-in-list"])
def test_class7_a_conversion_that_raises_is_a_named_input_error_in_every_setting(name, bad):
    refused(lambda: ml.LoopSpec(**{name: bad}), name)


@pytest.mark.parametrize("signal_name", ["reference", "disturbance"])
@pytest.mark.parametrize("solver", ["rk4", "rk45"])
@pytest.mark.parametrize("returned", [lambda t: FloatRaises(), lambda t: ArrayRaises(),
                                      lambda t: [FloatRaises()] * np.size(t)], ids=["float", "array", "list"])
def test_class7_what_r_and_d_return_is_read_as_any_value(signal_name, solver, returned):
    refused(lambda: ml.simulate(SHORT, solver=solver, **{signal_name: returned}), signal_name)


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
def test_class7_a_command_that_fails_only_later_in_the_run_is_named_too(solver):
    def later(t):                       # scalar only; its value cannot be read after t = 0.6 s (past the probes)
        if np.ndim(t):
            raise TypeError("one time at a time")
        return FloatRaises() if t > 0.6 else 1.0

    refused(lambda: ml.simulate(SHORT, t_final=1.0, solver=solver, reference=later), "reference")


@pytest.mark.parametrize("column", batch.SWEEPABLE)
@pytest.mark.parametrize("bad", [[FloatRaises()], [ArrayRaises()], LenRaises(), ArrayRaises()],
                         ids=["float-item", "array-item", "len", "array"])
def test_class7_batch_columns_read_any_value(column, bad):
    refused(lambda: ml.simulate_batch(SHORT, progress=False, **{column: bad}), column)


@pytest.fixture(scope="module")
def objects():
    return ml.ClosedLoop(SHORT), ml.simulate_batch(SHORT, b_p=[1.0, 2.0], progress=False), ml.simulate(SHORT)


@pytest.mark.parametrize("call, parameter", [
    (lambda loop, sweep, run: vi.jacobian(loop, np.zeros(7), "abc"), "r"),
    (lambda loop, sweep, run: vi.jacobian(loop, np.zeros(7), 1.0, FloatRaises()), "d"),
    (lambda loop, sweep, run: vi.jacobian(None, np.zeros(7), 1.0), "loop"),
    (lambda loop, sweep, run: vi.jacobian(loop, ArrayRaises(), 1.0), "z"),
    (lambda loop, sweep, run: vi.saturated(sweep), "result"),
    (lambda loop, sweep, run: vi.saturated(None), "result"),
    (lambda loop, sweep, run: vi.plot_saturation(None, sweep), "result"),
    (lambda loop, sweep, run: vi.plot_energy_budget(None, sweep), "result"),
    (lambda loop, sweep, run: vi.plot_energy_budget(None, run, every=np.timedelta64(2)), "every"),
    (lambda loop, sweep, run: vi.input_to_sigma(SHORT, ArrayRaises()), "w"),
    (lambda loop, sweep, run: sweeps.lyapunov_values(sweep, ArrayRaises()), "z"),
    (lambda loop, sweep, run: sweeps.lyapunov_values(run, np.zeros((2, 7))), "sweep"),
    (lambda loop, sweep, run: sweeps.lyapunov_ratios(sweep, [ArrayRaises()]), "indices"),
    (lambda loop, sweep, run: sweeps.lyapunov_ratios(sweep, [0.5]), "indices"),
    (lambda loop, sweep, run: sweeps.worst_case(sweep, by=np.array(["a", "b"])), "by"),
    (lambda loop, sweep, run: sweeps.along_diagonals(ArrayRaises()), "values"),
    (lambda loop, sweep, run: sweeps.sample_runs(3, seed=-1), "seed"),
    (lambda loop, sweep, run: sweeps.sample_runs(3, seed=1, both_signs=np.array([True, False])), "both_signs"),
    (lambda loop, sweep, run: sweeps.sample_runs(10 ** 5000, seed=1), "runs"),
    (lambda loop, sweep, run: sweeps.log_grid(1, 10, points=10 ** 5000), "points"),
    (lambda loop, sweep, run: make_reference(np.array(["step", "sine"]), 1.0, 0.2), "reference"),
    (lambda loop, sweep, run: sweep.spec_of("a"), "j"),
    (lambda loop, sweep, run: sweep.spec_of(2), "j"),
])
def test_class7_the_topics_functions_give_the_named_error(objects, call, parameter):
    refused(lambda: call(*objects), parameter)


def test_class7_a_grid_cell_is_read_by_its_row_and_column():
    grid = sweeps.gain_grid([1.0, 2.0], [1.0, 2.0], spec=SHORT, progress=False)
    assert grid.index(1, 0) == 2, "row-major runs"
    for i, j, name in ((2, 0, "i"), (0, -1, "j"), (ArrayRaises(), 0, "i"), (0, 1.0, "j")):
        refused(lambda: grid.index(i, j), name)


# --- class 8: no silent conversion of text, dates, durations or oversized commands -------------------------------

@pytest.mark.parametrize("name, value", [
    ("a_m", ["4", "4"]),                                   # the case
    ("a_m", np.array(["4", "4"])),
    ("a_m", np.array(["4", "4"], dtype=object)),
    ("a_p", [np.str_("1"), 1.2]),
    ("Gamma", [[8, 0, 0], [0, "8", 0], [0, 0, 5]]),
    ("x0", (b"0.7", -0.4)),
    ("t_final", np.datetime64("2020-01-01")),              # the case: was 18262 s
    ("t_final", np.timedelta64(5, "s")),
    ("dt", datetime.timedelta(milliseconds=2)),
    ("t_final", datetime.datetime(2020, 1, 1)),
    ("a_p", [np.timedelta64(1, "s"), 1.2]),
    ("b_p", np.array([2], dtype="datetime64[s]")[0]),
    ("sign_b", b"+1"),                                     # bytes are not a sign
    ("bound", np.array(["1e10"])),
])
def test_class8_text_dates_and_durations_are_refused_not_converted(name, value):
    error = refused(lambda: ml.LoopSpec(**{name: value}), name)
    assert any(word in str(error) for word in ("text", "date", "duration", "+1 or -1")), \
        f"the message should say what the value is: {error}"


def test_class8_the_command_line_spelling_of_a_sign_still_reads():
    assert ml.LoopSpec(sign_b="-1").sign_b == -1.0, "the text '-1' (a command line's spelling) is a sign"


BEYOND = [("reference", lambda t: 1e300, 1.0),                                  # the case
          ("disturbance", lambda t: 1e300, 1.0),
          ("reference", lambda t: np.full(np.shape(t), -1e51), 1.0),
          ("disturbance", lambda t: np.full(np.shape(t), -1e51), 1.0),
          ("reference", lambda t: np.where(np.asarray(t) > 0.05, 1e60, 1.0), 1.0),   # beyond at some times only
          ("disturbance", lambda t: np.where(np.asarray(t) > 0.05, 1e60, 1.0), 1.0),
          ("reference", lambda t: 1e49, 100.0)]                                  # the amplitude takes it beyond


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
@pytest.mark.parametrize("signal_name, function, amplitude", BEYOND)
def test_class8_a_command_or_disturbance_beyond_1e50_is_refused(signal_name, solver, function, amplitude):
    error = refused(lambda: ml.simulate(SHORT, solver=solver, ref_amplitude=amplitude, **{signal_name: function}),
                    signal_name)
    assert f"{MAX_MAGNITUDE:g}" in str(error), f"the message should name the limit: {error}"


def test_class8_a_command_at_the_limit_is_kept():
    res = ml.simulate(SHORT, reference=lambda t: 1.0, ref_amplitude=1.0)
    assert res.status == 0, "an ordinary command still runs"
    spec = ml.LoopSpec(reference=lambda t: 1e49, ref_amplitude=10.0, t_final=0.01)   # 1e50 exactly
    assert spec.command()(np.array([0.0]))[0] == pytest.approx(1e50), "the limit itself is allowed"


@pytest.mark.parametrize("call, parameter", [
    (lambda: sweeps.log_grid(1, 10, points=np.timedelta64(5)), "points"),
    (lambda: sweeps.sample_runs(np.timedelta64(5), seed=1), "runs"),
    (lambda: sweeps.sample_runs(5, seed=np.timedelta64(1)), "seed"),
    (lambda: ml.simulate_batch(SHORT, b_p=[np.timedelta64(2)], progress=False), "b_p"),
    (lambda: sweeps.lyapunov_ratios(ml.simulate_batch(SHORT, b_p=[2.0], progress=False), [0],
                                    every=np.timedelta64(2)), "every"),
])
def test_class8_a_duration_is_no_count(call, parameter):
    refused(call, parameter)


# --- class 10: a ratio that does not exist is said so; any value can be quoted ---------------------------------

def test_class10_lyapunov_ratio_of_a_run_starting_at_rest_is_refused_by_its_number():
    theta_star = ml.ClosedLoop(SHORT).theta_star
    sweep = ml.simulate_batch(SHORT, progress=False, x0=[[0.0, 0.0], [0.7, -0.4]],
                              theta0=[list(theta_star), [0.0, 0.0, 0.0]])
    error = refused(lambda: sweeps.lyapunov_ratios(sweep, [1, 0]), "indices")
    assert "run 0" in str(error) and "V(0) = 0" in str(error), f"the message should name the run and why: {error}"
    t, ratios = sweeps.lyapunov_ratios(sweep, [1])
    assert np.all(np.isfinite(ratios)) and ratios[0, 0] == pytest.approx(1.0), "a run with V(0) > 0 has its ratio"


@pytest.mark.parametrize("value", [10 ** 5000, -(10 ** 5000), [10 ** 5000, 1], {"big": 10 ** 5000}, ReprRaises(),
                                   [ReprRaises()], np.array([10 ** 5000, 1], dtype=object), 2 ** 200,
                                   b"x" * 100_000, "y" * 100_000, np.zeros(10 ** 6)],
                         ids=["huge-int", "huge-negative-int", "list", "dict", "repr-raises", "list-repr-raises",
                              "object-array", "2**200", "bytes", "text", "array"])
def test_class10_short_repr_quotes_any_value_briefly(value):
    text = short_repr(value)
    assert isinstance(text, str) and 0 < len(text) <= 120, f"a short quote of any value, got {text!r}"


def test_class10_a_huge_integer_is_quoted_by_its_size():
    assert short_repr(10 ** 5000).startswith("1.0e+5000"), short_repr(10 ** 5000)
    error = refused(lambda: ml.LoopSpec(b_p=10 ** 5000), "b_p")
    assert "5,001 digits" in str(error), f"the refusal quotes the value by its size: {error}"
