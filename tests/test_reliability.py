"""Regression tests for the reliability issue, items 3-14 (one test per defect class, over several inputs).

Items 1 (read-only install) and 2 (atomic CSV) live in ``test_readonly_install.py`` and
``test_atomic_csv.py``. Each test names the item it pins; the inputs go beyond the issue's
quoted example to cover the class of the defect. The whole file keeps to a short horizon
wherever the defect allows it.
"""

from __future__ import annotations

import contextlib
import math
import re
import signal
import time
import warnings
from math import comb

import numpy as np
import pytest

import mrac_lesson as ml
import mrac_lesson.core.simulation as sim

#: numpy >= 1.25 keeps it in numpy.exceptions, older releases at the top level
COMPLEX_WARNING = getattr(np, "exceptions", np).ComplexWarning
from mrac_lesson.cli import main as cli_main
from mrac_lesson.core.export import csv_columns
from mrac_lesson.core.simulation import H_RHO_LIMIT

SHORT_MESSAGE = 400
STEP_TOO_LARGE = re.compile(r"step (is )?too large")


# ---------------------------------------------------------------------------------------------------------------
# helpers

def binomial_coeffs(n: int, w: float) -> tuple:
    """``a`` (last row ``[-a_1 .. -a_n]``) of ``(s + w)^n``: all poles at ``-w``."""
    return tuple(float(comb(n, k) * w ** (n - k)) for k in range(n))


def butterworth_coeffs(n: int, w: float) -> tuple:
    """``a`` of the Butterworth polynomial of order ``n`` and radius ``w`` (well-spread poles)."""
    k = np.arange(n)
    poles = w * np.exp(1j * (np.pi / 2 + np.pi * (2 * k + 1) / (2 * n)))
    asc = np.poly(poles)[::-1].real
    return tuple(float(v) for v in asc[:-1])


def memory_owner(arr):
    """The object whose memory ``arr`` views (following ``.base``)."""
    owner = arr
    while isinstance(owner, np.ndarray) and owner.base is not None:
        owner = owner.base
    return owner


def kept_bytes(arr) -> int:
    owner = memory_owner(arr)
    if isinstance(owner, np.ndarray):
        return owner.nbytes
    return memoryview(owner).nbytes


def suggested_dt(message: str):
    match = re.search(r"dt\s*<=\s*([0-9.]+(?:[eE][-+]?\d+)?)", message)
    return float(match.group(1)) if match else None


def run_recording_warnings(**kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = ml.simulate(**kwargs)
        diagnostics = {name: np.asarray(getattr(res, name)) for name in
                       ("V", "V_dot", "u", "sigma_e", "dissipation", "mixed_term")}
    mrac_warnings = [w for w in caught if issubclass(w.category, ml.MRACWarning)]
    return res, diagnostics, mrac_warnings


# ---------------------------------------------------------------------------------------------------------------
# Item 3: memory is bounded; refusal before any work; a stopped run keeps only the samples it kept.

TOO_BIG = {
    "quoted_t_final_1e5": dict(t_final=1e5),
    "t_final_3e4_memory": dict(t_final=3e4),
    "tiny_dt": dict(t_final=20.0, dt=1e-6),
    "rk45_t_final_1e5": dict(t_final=1e5, solver="rk45"),
    "order10_long": dict(a_p=binomial_coeffs(10, 1.0), a_m=binomial_coeffs(10, 1.0), t_final=1e4),
}


@pytest.mark.parametrize("changes", list(TOO_BIG.values()), ids=list(TOO_BIG))
def test_item3_run_that_cannot_fit_is_refused_at_once_with_its_size(changes):
    start = time.perf_counter()
    with pytest.raises(ml.MRACInputError) as info:
        ml.simulate(**changes)
    elapsed = time.perf_counter() - start
    err = info.value
    text = str(err)
    assert elapsed < 10.0, f"refusal took {elapsed:.2f} s: work was done before the size check"
    assert err.parameter in ("t_final", "dt"), err.parameter
    assert "t_final" in text and "dt" in text, text
    assert re.search(r"\d[\d,.]*\s*(GiB|GB|MiB|MB|KiB|kB|bytes|steps)", text), f"no size in {text!r}"
    assert len(text) < SHORT_MESSAGE
    # the same rule holds where a spec is made (sweeps, explorer and CLI start from a spec)
    with pytest.raises(ml.MRACInputError):
        ml.LESSON_EXAMPLE.replace(**changes)


def test_item3_command_line_refuses_a_run_that_cannot_fit(tmp_path, capsys):
    csv = tmp_path / "huge.csv"
    start = time.perf_counter()
    code = cli_main(["--t-final", "1e5", "--csv", str(csv), "--no-plots"])
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err
    assert code == 2 and elapsed < 10.0
    assert "t_final" in err and "Traceback" not in err
    assert not csv.exists()


STOPPED = {
    "wrong_sign_rk4": dict(sign_b=-1, t_final=2000.0),
    "wrong_sign_rk45": dict(sign_b=-1, t_final=2000.0, solver="rk45"),
    "wrong_sign_no_bound": dict(sign_b=-1, t_final=2000.0, bound=np.inf),
    "step_stop_amplitude": dict(ref_amplitude=1000, t_final=2000.0),
    "step_stop_gamma": dict(Gamma=1e8, t_final=2000.0),
}


@pytest.mark.parametrize("changes", list(STOPPED.values()), ids=list(STOPPED))
def test_item3_stopped_run_keeps_only_its_samples(changes):
    res = ml.simulate(**changes)
    assert res.status != 0 and res.t.size < res.spec.steps // 10
    for name in ("t", "z", "r", "x", "theta", "u", "V", "V_dot"):
        arr = np.asarray(getattr(res, name))
        held = kept_bytes(arr)
        own = res.z.nbytes if name in ("x", "theta") else arr.nbytes  # x and theta are columns of the kept z
        assert held <= 2 * own + 4096, (
            f"res.{name}: {arr.nbytes} bytes of samples keep a buffer of {held} bytes alive "
            f"({res.t.size} of {res.spec.steps + 1} samples kept)")


# ---------------------------------------------------------------------------------------------------------------
# Item 4: RK45's work is bounded; it stops with a status and a message that say why, keeping its samples.
# A watchdog (SIGALRM, which interrupts scipy's Python-level step loop) turns a run that does not return into a
# failure after RK45_DEADLINE_S instead of a hung suite.

RK45_CASES = {
    "quoted_large_x0": dict(x0=(1e5, 0.0), solver="rk45"),
    "quoted_huge_state_no_bound": dict(ref_amplitude=1e5, x0=(2e10, 0.0), t_final=0.01, solver="rk45",
                                       bound=float("inf")),
    "huge_state_default_bound": dict(ref_amplitude=1e5, x0=(2e9, 0.0), t_final=0.01, solver="rk45"),
}
#: Only a guard against a hang (the work itself is bounded by the step budget, which the test counts).
RK45_DEADLINE_S = 300.0


class _Watchdog(Exception):
    pass


@contextlib.contextmanager
def watchdog(seconds: float):
    if not hasattr(signal, "setitimer"):  # pragma: no cover - not POSIX
        yield
        return

    def ring(signum, frame):
        raise _Watchdog()

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("changes", list(RK45_CASES.values()), ids=list(RK45_CASES))
def test_item4_rk45_work_is_bounded_and_explained(changes, monkeypatch):
    """The work is bounded by the step budget (counted, not timed); a watchdog only guards against a hang."""
    steps = []

    class CountingRK45(sim.RK45):
        def step(self):
            steps.append(1)
            return super().step()

    monkeypatch.setattr(sim, "RK45", CountingRK45)
    try:
        with watchdog(RK45_DEADLINE_S):
            res = ml.simulate(**changes)
    except _Watchdog:
        pytest.fail(f"simulate(**{changes}) had not returned after {RK45_DEADLINE_S:.0f} s")
    assert len(steps) <= sim.RK45_MAX_STEPS, f"RK45 took {len(steps)} steps, beyond its budget: {res.message}"
    assert res.status != 0, res.message
    assert res.stop_reason in ("budget", "solver", "step", "bound", "nonfinite"), res.stop_reason
    assert res.message and res.t_stop is not None and f"{res.t_stop:.3f}" in res.message, res.message
    assert res.t.size >= 1 and res.z.shape[0] == res.t.size
    assert np.all(np.isfinite(res.z)) and np.all(np.isfinite(res.t))


# ---------------------------------------------------------------------------------------------------------------
# Item 5: the fixed step is checked against the loop: "step too large", distinct from a divergence, and never
# a success with numbers RK45 contradicts.

STABLE_BUT_STIFF = {
    "quoted_amplitude_1000": dict(ref_amplitude=1000, t_final=2.0),
    "quoted_gamma_1e8": dict(Gamma=1e8, t_final=2.0),
    "quoted_x0_1e3": dict(x0=(1e3, 0.0), t_final=2.0),
    "x0_1e5": dict(x0=(1e5, 0.0), t_final=2.0),
    "stiff_model": dict(a_m=(1e6, 2e3), t_final=2.0),
    "stiff_plant": dict(a_p=(1e4, 200.0), t_final=2.0),
    "gamma_1e6_diag": dict(Gamma=[1e6] * 3, t_final=2.0),
}


@pytest.mark.parametrize("changes", list(STABLE_BUT_STIFF.values()), ids=list(STABLE_BUT_STIFF))
def test_item5_step_too_large_is_reported_as_such_not_as_divergence(changes):
    res = ml.simulate(**changes)
    assert not res.sign_mismatch
    assert res.status == 2, (res.status, res.message)
    assert res.stop_reason == "step"
    assert STEP_TOO_LARGE.search(res.message) and "diverged" not in res.message.lower(), res.message
    dt = suggested_dt(res.message)
    assert dt is not None and dt < res.dt, f"no smaller dt suggested in {res.message!r}"
    assert "rk45" in res.message
    assert np.all(np.isfinite(res.z)) and res.t.size >= 1


VERDICT_CASES = {
    # verdict vs RK45 on the same grid: a status-0 RK4 run must agree with RK45
    "quoted_gamma_1e6": dict(Gamma=[1e6] * 3, t_final=2.0),
    "gamma_1e5": dict(Gamma=1e5, t_final=2.0),
    "amplitude_100": dict(ref_amplitude=100, t_final=2.0),
    "x0_100": dict(x0=(100.0, 0.0), t_final=2.0),
    "order10": dict(a_p=butterworth_coeffs(10, 1.0), a_m=butterworth_coeffs(10, 2.0), t_final=2.0),
    "fast_model": dict(a_m=(2500.0, 100.0), t_final=2.0),
    "lesson": dict(t_final=2.0),
    "amplitude_30": dict(ref_amplitude=30, t_final=2.0),
    "order6": dict(a_p=binomial_coeffs(6, 1.0), a_m=binomial_coeffs(6, 2.0), t_final=2.0),
}


@pytest.mark.parametrize("changes", list(VERDICT_CASES.values()), ids=list(VERDICT_CASES))
def test_item5_success_means_the_numbers_are_right(changes):
    rk4 = ml.simulate(**changes)
    if rk4.status != 0:
        assert rk4.status == 2 and STEP_TOO_LARGE.search(rk4.message), rk4.message
        dt = suggested_dt(rk4.message)
        assert dt is not None and dt < rk4.dt, rk4.message
        return
    ref = ml.simulate(solver="rk45", **changes)
    assert ref.status == 0 and ref.t.size == rk4.t.size
    scale = 1.0 + np.max(np.abs(ref.z[-1]))
    diff = np.max(np.abs(rk4.z[-1] - ref.z[-1]))
    assert diff <= 1e-3 * scale, f"RK4 reported success but differs from RK45 by {diff:.3g} (h rho = {rk4.h_rho:.3g})"


GOOD_STEP = {
    "lesson_example": dict(),
    "small_gain": dict(b_p=0.5),
    "negative_plant": dict(b_p=-2.0, sign_b=-1),
    "multisine": dict(reference="multisine"),
    "order3": dict(a_p=binomial_coeffs(3, 1.0), a_m=binomial_coeffs(3, 2.0), t_final=5.0),
}


@pytest.mark.parametrize("changes", list(GOOD_STEP.values()), ids=list(GOOD_STEP))
def test_item5_good_step_stays_a_success_and_wrong_sign_stays_a_divergence(changes):
    res = ml.simulate(**changes)
    assert res.status == 0, res.message
    assert res.h_rho <= H_RHO_LIMIT
    wrong = ml.simulate(**dict(changes, sign_b=-(1.0 if res.spec.b_p > 0 else -1.0), t_final=5.0))
    assert wrong.status == 1 and "diverged" in wrong.message, wrong.message


MISDIAGNOSED = {
    # the model state itself is driven beyond the bound: not a step problem (h rho is tiny)
    "huge_b_m": dict(b_m=1e30, t_final=1.0),
    "huge_amplitude": dict(ref_amplitude=1e12, t_final=1.0),
}


@pytest.mark.parametrize("changes", list(MISDIAGNOSED.values()), ids=list(MISDIAGNOSED))
def test_item5_step_verdict_is_not_given_when_the_step_is_fine(changes):
    try:
        res = ml.simulate(**changes)
    except ml.MRACInputError:
        return  # refusing the input is a fine answer
    if res.status == 2:
        dt = suggested_dt(res.message)
        assert res.h_rho > H_RHO_LIMIT and dt is not None and dt < res.dt, (
            f"'step too large' verdict with h rho = {res.h_rho:.3g} <= {H_RHO_LIMIT} and a suggestion "
            f"{dt} >= the current dt {res.dt}: {res.message}")


# ---------------------------------------------------------------------------------------------------------------
# Item 6: a command the step does not resolve is announced.

UNRESOLVED = {
    "quoted_sine_500Hz": dict(reference="sine", ref_frequency=500.0),
    "sine_30Hz": dict(reference="sine", ref_frequency=30.0),
    "square_100Hz": dict(reference="square", ref_frequency=100.0),
    "multisine_5Hz": dict(reference="multisine", ref_frequency=5.0),
    "sine_fine_step": dict(reference="sine", ref_frequency=2000.0, dt=1e-4),
    "sine_rk45": dict(reference="sine", ref_frequency=500.0, solver="rk45"),
}


@pytest.mark.parametrize("changes", list(UNRESOLVED.values()), ids=list(UNRESOLVED))
def test_item6_unresolved_command_frequency_warns(changes):
    with pytest.warns(ml.MRACWarning, match="ref_frequency|resolved"):
        ml.simulate(t_final=0.2, **changes)


@pytest.mark.parametrize("changes", [dict(reference="sine"), dict(reference="multisine"),
                                     dict(reference="square", ref_frequency=1.0), dict()],
                         ids=["sine_0.2Hz", "multisine_0.2Hz", "square_1Hz", "step"])
def test_item6_resolved_command_does_not_warn(changes):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ml.MRACWarning)
        ml.simulate(t_final=0.2, **changes)


# ---------------------------------------------------------------------------------------------------------------
# Item 7: never a success with non-finite numbers; extreme magnitudes are refused or reported.

EXTREME = {
    "quoted_b_p_1e-160": dict(b_p=1e-160),
    "quoted_Gamma_1e-310": dict(Gamma=1e-310),
    "b_p_1e-49": dict(b_p=1e-49),
    "Gamma_1e-49": dict(Gamma=1e-49),
    "Gamma_1e49": dict(Gamma=1e49),
    "Q_1e-49": dict(Q=1e-49),
    "Q_1e49": dict(Q=1e49),
    "b_p_and_Gamma_tiny": dict(b_p=1e-49, Gamma=1e-49),
    "huge_model_no_bound": dict(b_m=1e49, b_p=1e-49, bound=np.inf),
    "huge_command_no_bound": dict(ref_amplitude=1e49, bound=np.inf),
    "huge_everything_no_bound": dict(ref_amplitude=1e49, b_m=1e49, b_p=1e-49, Gamma=1e-49, bound=np.inf),
    "huge_theta0_no_bound": dict(theta0=(1e49, 0.0, 0.0), bound=np.inf),
    "huge_x0_no_bound": dict(x0=(1e49, 0.0), bound=np.inf),
    "wrong_sign_no_bound": dict(sign_b=-1, bound=np.inf, t_final=2.0),
    "wrong_sign_no_bound_rk45": dict(sign_b=-1, bound=np.inf, solver="rk45", t_final=2.0),
}
EXTREME_PARAMETERS = {"b_p", "Gamma", "Q", "b_m", "ref_amplitude", "theta0", "x0", "bound"}


@pytest.mark.parametrize("changes", list(EXTREME.values()), ids=list(EXTREME))
def test_item7_no_success_or_sample_with_non_finite_numbers(changes):
    changes = dict({"t_final": 1.0}, **changes)
    try:
        res, diagnostics, mrac_warnings = run_recording_warnings(**changes)
    except ml.MRACInputError as err:
        assert err.parameter in EXTREME_PARAMETERS and len(str(err)) < SHORT_MESSAGE
        return
    assert res.t.size >= 1
    assert np.all(np.isfinite(res.t)) and np.all(np.isfinite(res.r))
    assert np.all(np.isfinite(res.z)), (
        f"status {res.status} ({res.stop_reason}): a kept sample is not finite; the run must stop before it "
        f"(rows {np.flatnonzero(~np.all(np.isfinite(res.z), axis=1)).tolist()} of {res.t.size})")
    bad = [name for name, values in diagnostics.items() if not np.all(np.isfinite(values))]
    if res.status == 0:
        assert not bad, f"status 0 with non-finite diagnostics {bad}"
    if bad:
        assert mrac_warnings, f"non-finite diagnostics {bad} without an MRACWarning saying they are unavailable"
        assert not any(np.isinf(diagnostics[name]).any() for name in bad), "inf passed off as a number"


# ---------------------------------------------------------------------------------------------------------------
# Item 8: P is checked (symmetric positive definite, small residual) or the design is refused.

HIGH_ORDER = {f"{family}_{n}": (family, n) for family in ("binomial", "butterworth")
              for n in (8, 12, 15, 20, 25, 30)}


def _coeffs(family, n):
    return binomial_coeffs(n, 1.0) if family == "binomial" else butterworth_coeffs(n, 1.0)


@pytest.mark.parametrize("family,n", list(HIGH_ORDER.values()), ids=list(HIGH_ORDER))
def test_item8_lyapunov_P_is_checked_or_refused(family, n):
    a = _coeffs(family, n)
    A_m = ml.companion_matrix(a)
    for attempt in ("function", "loop"):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # scipy's perturbation notice
                P = ml.lyapunov_matrix(A_m) if attempt == "function" else \
                    ml.ClosedLoop.from_spec(a_p=a, a_m=a, t_final=0.2, dt=1e-3).P
        except ml.MRACInputError as err:
            assert err.parameter in ("a_m", "A_m", "Q"), err.parameter
            assert "Lyapunov" in str(err) and len(str(err)) < SHORT_MESSAGE
            continue
        P = np.asarray(P)
        assert np.all(np.isfinite(P))
        assert np.allclose(P, P.T, rtol=0.0, atol=1e-12 * np.max(np.abs(P)))
        eig = np.linalg.eigvalsh(0.5 * (P + P.T))
        assert eig[0] > 0.0, f"P accepted with eigenvalue {eig[0]:.3g}"
        residual = np.linalg.norm(A_m.T @ P + P @ A_m + np.eye(n)) / np.linalg.norm(np.eye(n))
        assert residual <= 1e-6, f"P accepted with relative residual {residual:.2e}"
        if attempt == "loop":
            res = ml.simulate(a_p=a, a_m=a, t_final=0.2, dt=1e-3)
            if res.status == 0:
                V_dot = np.asarray(res.V_dot)
                assert np.max(V_dot) <= 1e-6 * max(1e-12, np.max(np.abs(V_dot))), "V_dot > 0 with the right sign"


# ---------------------------------------------------------------------------------------------------------------
# Item 9: the polarity-flip run keeps one time axis and one divergence time.

FLIPS = {
    "quoted_diverged_before_flip": dict(sign_b=-1),
    "step_stop_before_flip": dict(ref_amplitude=1000),
    "gamma_stop_before_flip": dict(Gamma=1e8),
    "diverges_after_flip": dict(),
    "early_flip": dict(t_flip=2.0),
    "flip_off_grid": dict(t_flip=3.001, t_final=8.0),
}


@pytest.mark.parametrize("changes", list(FLIPS.values()), ids=list(FLIPS))
def test_item9_polarity_flip_time_axis_and_divergence_time(changes):
    from mrac_lesson.topics.monitoring import simulate_polarity_flip

    flip = simulate_polarity_flip(**changes)
    t = np.asarray(flip.t)
    assert t[0] == 0.0
    steps = np.diff(t)
    h = max(flip.before.dt, flip.after.dt if flip.after is not None else 0.0)
    assert np.all(steps > 0.0), "time axis not increasing"
    assert np.max(steps) <= 1.01 * h, f"time axis jumps by {np.max(steps):.3f} s"
    for name in ("e", "u", "theta"):
        assert len(getattr(flip, name)) == t.size
    if flip.before.t_stop is not None:
        assert flip.after is None
        assert flip.t_diverged == pytest.approx(flip.before.t_stop)
        assert flip.t_diverged < flip.t_flip
    elif flip.after is not None and flip.after.t_stop is not None:
        assert flip.t_flip < flip.t_diverged <= flip.before.t_final + flip.after.t_final + 1e-9
    if flip.t_diverged is not None:
        assert t[-1] < flip.t_diverged <= t[-1] + 1.01 * h
        if flip.report.tripped:
            assert flip.report.t_trip <= flip.t_diverged + 1e-9


# ---------------------------------------------------------------------------------------------------------------
# Item 10: simulate_batch validates every column with the same named MRACInputError.

BAD_SWEEPS = {
    "no_columns": ({}, "columns"),
    "empty_list": (dict(b_p=[]), "b_p"),
    "empty_array": (dict(b_p=np.array([])), "b_p"),
    "scalar_Gamma": (dict(Gamma=5.0), "Gamma"),
    "scalar_x0": (dict(x0=0.7), "x0"),
    "zero_d_array": (dict(b_p=np.array(2.0)), "b_p"),
    "string_column": (dict(b_p="abc"), "b_p"),
    "strings_in_list": (dict(b_p=["a", "b"]), "b_p"),
    "complex_b_p": (dict(b_p=[1 + 1j, 2.0]), "b_p"),
    "complex_Gamma": (dict(Gamma=[[8, 8, 5j]]), "Gamma"),
    "complex_x0_array": (dict(x0=np.array([[0.7 + 0j, -0.4]])), "x0"),
    "N1_b_p": (dict(b_p=np.ones((3, 1))), "b_p"),
    "N1_x0": (dict(x0=np.ones((3, 1))), "x0"),
    "ragged_x0": (dict(x0=[[0.7, -0.4], [0.1]]), "x0"),
    "ragged_Gamma": (dict(Gamma=[[8, 8, 5], [8, 8]]), "Gamma"),
    "ragged_Gamma_matrix_and_short_vector": (dict(Gamma=[[[8, 0, 0], [0, 8, 0], [0, 0, 5]], [8, 8]]), "Gamma"),
    "ragged_theta0": (dict(theta0=[[0, 0, 0], [0, 0]]), "theta0"),
    "nan": (dict(b_p=[np.nan]), "b_p"),
    "masked": (dict(b_p=np.ma.masked_array([1.0, 2.0], mask=[0, 1])), "b_p"),
    "lengths_differ": (dict(b_p=[1.0, 2.0], sign_b=[1.0]), "sign_b"),
    "shared_setting": (dict(dt=[0.001]), "dt"),
    "unknown": (dict(bp=[1.0]), "bp"),
    "none_item": (dict(b_p=[None, 1.0]), "b_p"),
}


def test_item10_mixed_forms_of_gamma_are_one_sweep():
    """A full matrix in one run and a diagonal in the next are both Gamma: the sweep reads each as a matrix."""
    mixed = ml.simulate_batch(ml.LESSON_EXAMPLE.replace(t_final=1.0), progress=False,
                              Gamma=[[[8, 0, 0], [0, 8, 0], [0, 0, 5]], [8, 8, 5]])
    assert np.array_equal(mixed.Gamma[0], mixed.Gamma[1])
    assert np.array_equal(mixed.z_final[0], mixed.z_final[1])


@pytest.mark.parametrize("columns,parameter", list(BAD_SWEEPS.values()), ids=list(BAD_SWEEPS))
def test_item10_batch_inputs_get_the_named_input_error(columns, parameter):
    with pytest.raises(ml.MRACInputError) as info:
        ml.simulate_batch(progress=False, **columns)
    assert info.value.parameter == parameter
    assert len(str(info.value)) < SHORT_MESSAGE
    # a value that simulate refuses is refused by simulate with the same parameter name
    if len(columns) == 1 and parameter in ml.spec.FIELDS:
        (name, values), = columns.items()
        try:
            items = list(values) if np.ndim(values) > 0 else []
        except (TypeError, ValueError):
            items = []
        for item in items[:3]:
            try:
                ml.LESSON_EXAMPLE.replace(**{name: item.tolist() if isinstance(item, np.ndarray) else item})
            except ml.MRACInputError as err:
                assert err.parameter == parameter


# ---------------------------------------------------------------------------------------------------------------
# Item 11: references: one validation path, one clear, short message; every callable works with both solvers.

T_PROBE = np.linspace(0.0, 20.0, 10001)


class CallableObject:
    def __call__(self, t):
        return np.sin(t)


GOOD_REFERENCES = {
    "math.sin": (math.sin, np.sin),
    "np.sin": (np.sin, np.sin),
    "np.cos": (np.cos, np.cos),
    "returns_list": (lambda t: list(np.sin(t)), np.sin),
    "atleast_1d": (lambda t: np.atleast_1d(np.sin(t)), np.sin),
    "constant": (lambda t: 0.5, lambda t: np.full_like(t, 0.5)),
    "scalar_only_branch": (lambda t: 1.0 if t < 0.25 else 0.0, lambda t: np.where(t < 0.25, 1.0, 0.0)),
    "returns_tuple": (lambda t: tuple(np.cos(t)), np.cos),
    "callable_object": (CallableObject(), np.sin),
}


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
@pytest.mark.parametrize("name", list(GOOD_REFERENCES))
def test_item11_every_callable_reference_works_with_both_solvers(name, solver):
    function, expected = GOOD_REFERENCES[name]
    res = ml.simulate(reference=function, ref_amplitude=2.0, solver=solver, t_final=0.5)
    assert res.status == 0, res.message
    np.testing.assert_allclose(res.r, 2.0 * expected(res.t), rtol=0, atol=1e-12)


BAD_REFERENCES = {
    "quoted_ndarray": np.sin(T_PROBE),
    "quoted_list_of_10001": list(np.sin(T_PROBE)),
    "unknown_name": "sinus",
    "object": object(),
    "number": 3.0,
    "returns_text": lambda t: "abc",
    "returns_object": lambda t: object(),
    "returns_None": lambda t: None,
    "returns_nan": lambda t: np.full(np.shape(t), np.nan),
    "returns_text_list": lambda t: ["x"] * np.size(t),
    "returns_complex": lambda t: np.exp(1j * np.asarray(t)),
    "returns_wrong_length": lambda t: np.zeros(3),
    "returns_10001_values": lambda t: [[1.0, 2.0]] * 10001,
    "raises": lambda t: 1 / 0,
}


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
@pytest.mark.parametrize("name", list(BAD_REFERENCES))
def test_item11_bad_reference_gets_one_short_named_error(name, solver):
    with pytest.raises(ml.MRACInputError) as info:
        ml.simulate(reference=BAD_REFERENCES[name], solver=solver, t_final=0.5)
    assert info.value.parameter == "reference"
    assert len(str(info.value)) < SHORT_MESSAGE, f"{len(str(info.value))} characters"


# ---------------------------------------------------------------------------------------------------------------
# Item 12: the command line reads negative numbers in any float spelling; no traceback, right exit code.

NEGATIVE_ARGS = {
    "quoted_x0_exponent": (["--x0", "0.7", "-4e-1"], dict(x0=(0.7, -0.4))),
    "quoted_b_p_exponent": (["--b-p", "-2e0", "--sign-b", "-1"], dict(b_p=-2.0, sign_b=-1)),
    "capital_E": (["--b-p", "-2E0", "--sign-b", "-1"], dict(b_p=-2.0, sign_b=-1)),
    "leading_dot": (["--b-p", "-.5", "--sign-b", "-1"], dict(b_p=-0.5, sign_b=-1)),
    "all_negative_vector": (["--x0", "-1e-1", "-4E-1"], dict(x0=(-0.1, -0.4))),
    "sign_exponent": (["--sign-b", "-1e0", "--b-p", "-2"], dict(sign_b=-1, b_p=-2.0)),
    "explicit_plus_exponent": (["--ref-amplitude", "-1.5e+0"], dict(ref_amplitude=-1.5)),
    "theta0_mixed": (["--theta0", "-1e-3", "0", "-2."], dict(theta0=(-1e-3, 0.0, -2.0))),
}


@pytest.mark.parametrize("argv,expected", list(NEGATIVE_ARGS.values()), ids=list(NEGATIVE_ARGS))
def test_item12_negative_numbers_in_exponent_form(tmp_path, capsys, argv, expected):
    csv = tmp_path / "o.csv"
    code = cli_main(argv + ["--t-final", "0.5", "--csv", str(csv), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "error" not in err.lower()
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    res = ml.simulate(t_final=0.5, **expected)
    np.testing.assert_allclose(data[:, 1:1 + 3 * res.n], np.column_stack([res.x, res.xm, res.e]), rtol=1e-12,
                               atol=1e-14)


EXTREME_CLI = {
    "quoted_b_m_1.7e307": ["--b-m", "1.7e307", "--b-p", "0.1"],
    "b_m_1e49": ["--b-m", "1e49", "--b-p", "0.1"],
    "amplitude_1e40": ["--ref-amplitude", "1e40"],
}


@pytest.mark.parametrize("argv", list(EXTREME_CLI.values()), ids=list(EXTREME_CLI))
def test_item12_extreme_values_give_no_traceback_and_the_right_exit_code(tmp_path, capsys, argv):
    code = cli_main(argv + ["--t-final", "1", "--csv", str(tmp_path / "o.csv"), "--plots", str(tmp_path)])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and "Traceback" not in captured.out
    changes = {"b_m": None, "b_p": None, "ref_amplitude": None}
    for flag, value in zip(argv[::2], argv[1::2]):
        changes[flag[2:].replace("-", "_")] = float(value)
    try:
        res = ml.simulate(t_final=1.0, **{k: v for k, v in changes.items() if v is not None})
    except ml.MRACInputError:
        assert code == 2 and "error" in captured.err
        return
    expected = {0: 0, 1: 1}.get(res.status, 3)
    assert code == expected or (code == 2 and "cannot draw" in captured.err), (code, captured.err[-500:])


# ---------------------------------------------------------------------------------------------------------------
# Item 13: the explorer never raises after construction, and its constructor gives named errors.

BAD_EXPLORER = {
    "quoted_a_p_5": (dict(a_p=5), "a_p"),
    "quoted_dt_text": (dict(dt="x"), "dt"),
    "quoted_b_m_None": (dict(b_m=None), "b_m"),
    "quoted_width_0": (dict(width=0), "width"),
    "height_negative": (dict(height=-1), "height"),
    "dpi_text": (dict(dpi="x"), "dpi"),
    "width_nan": (dict(width=float("nan")), "width"),
    "b_m_1.7e307": (dict(b_m=1.7e307), "b_m"),
    "b_p_off_slider": (dict(b_p=0.15), "b_p"),
    "full_Gamma": (dict(Gamma=[[8, 1, 0], [1, 8, 0], [0, 0, 5]]), "Gamma"),
    "unknown": (dict(bogus=1), "bogus"),
}


@pytest.mark.parametrize("changes,parameter", list(BAD_EXPLORER.values()), ids=list(BAD_EXPLORER))
def test_item13_explorer_constructor_gives_named_errors(changes, parameter):
    from mrac_lesson.widgets.explorer import Explorer

    with pytest.raises(ml.MRACInputError) as info:
        Explorer(**changes)
    assert info.value.parameter == parameter


EXPLORER_MOVES = {
    "quoted_huge_b_m_then_b_p": (dict(b_m=1e49), [("b_p", 0.1), ("sign_b", -1.0), ("gamma_scale", 100.0)]),
    "lesson_pushed_to_the_limits": (dict(), [("gamma_scale", 100.0), ("b_p", 0.1), ("sign_b", -1.0),
                                             ("reference", "multisine"), ("ref_frequency", 5.0), ("b_p", -5.0)]),
}


@pytest.mark.parametrize("changes,moves", list(EXPLORER_MOVES.values()), ids=list(EXPLORER_MOVES))
def test_item13_explorer_never_raises(changes, moves):
    from mrac_lesson.widgets.explorer import Explorer

    explorer = Explorer(**changes)
    for name, value in moves:
        explorer.controls[name].value = value  # an exception here is the defect
        assert explorer.last_error is None, f"{name} = {value}: {explorer.last_error!r}"
        assert explorer.status_line
        assert "Internal error" not in explorer.status_line, explorer.status_line
    explorer.reset()
    assert explorer.last_error is None and explorer.result is not None


# ---------------------------------------------------------------------------------------------------------------
# Item 14: complex and masked values are refused; the matrix checks are scale-free; small functions are strict.

COMPLEX_OR_MASKED = {
    "Q_complex_zero_imag": (dict(Q=np.eye(2) * (1 + 0j)), "Q"),
    "Q_complex": (dict(Q=np.eye(2) + 1e-20j), "Q"),
    "Gamma_complex": (dict(Gamma=np.array([8.0, 8.0, 5.0]) + 1j), "Gamma"),
    "Gamma_complex_zero_imag": (dict(Gamma=np.array([8.0, 8.0, 5.0]) + 0j), "Gamma"),
    "x0_complex": (dict(x0=np.array([0.7, -0.4]) + 0j), "x0"),
    "theta0_complex": (dict(theta0=[0, 0, 0j]), "theta0"),
    "b_p_complex": (dict(b_p=np.complex128(2.0)), "b_p"),
    "reference_complex": (dict(reference=lambda t: np.sin(t) + 0j), "reference"),
    "x0_masked": (dict(x0=np.ma.masked_array([0.7, -0.4], mask=[0, 1])), "x0"),
    "Gamma_masked": (dict(Gamma=np.ma.masked_array([8.0, 8.0, 5.0], mask=[1, 0, 0])), "Gamma"),
    "Q_masked": (dict(Q=np.ma.masked_array(np.eye(2), mask=[[0, 1], [0, 0]])), "Q"),
    "a_p_masked": (dict(a_p=np.ma.masked_array([1.0, 1.2], mask=[0, 1])), "a_p"),
    "reference_masked": (dict(reference=lambda t: np.ma.masked_array(np.sin(t), mask=np.ones(np.shape(t), bool))),
                         "reference"),
}


@pytest.mark.parametrize("changes,parameter", list(COMPLEX_OR_MASKED.values()), ids=list(COMPLEX_OR_MASKED))
def test_item14_complex_and_masked_values_are_refused(changes, parameter):
    with warnings.catch_warnings():
        warnings.simplefilter("error", COMPLEX_WARNING)  # the imaginary part dropped
        with pytest.raises(ml.MRACInputError) as info:
            ml.simulate(t_final=0.1, **changes)
    assert info.value.parameter == parameter


_G = np.diag([8.0, 8.0, 5.0])
MATRICES = {
    "spd": _G,
    "quoted_asymmetry_5e-13": _G + np.array([[0, 5e-13 * 8, 0], [0, 0, 0], [0, 0, 0]]),
    "asymmetric": _G + np.array([[0, 1e-2, 0], [0, 0, 0], [0, 0, 0]]),
    "indefinite": np.array([[1.0, 2, 0], [2, 1, 0], [0, 0, 1]]),
    "semidefinite": np.array([[1.0, 1, 0], [1, 1, 0], [0, 0, 1]]),
    "barely_indefinite": np.array([[1.0, 1, 0], [1, 1 - 1e-13, 0], [0, 0, 1]]),
    "ill_conditioned_spd": np.diag([1.0, 1.0, 1e-12]),
}
SCALES = (1e-30, 1e-12, 1e-3, 1.0, 1e3, 1e12, 1e30)


@pytest.mark.parametrize("setting", ["Gamma", "Q"])
@pytest.mark.parametrize("name", list(MATRICES))
def test_item14_matrix_checks_do_not_depend_on_scale(name, setting):
    M = MATRICES[name] if setting == "Gamma" else MATRICES[name][:2, :2]
    verdicts = {}
    for scale in SCALES:
        try:
            ml.LoopSpec(**{setting: scale * M})
            verdicts[scale] = "accepted"
        except ml.MRACInputError as err:
            assert err.parameter == setting
            verdicts[scale] = "refused"
    assert len(set(verdicts.values())) == 1, f"{setting} = s * {name}: {verdicts}"


def _hfg_sign_kept(num, den):
    try:
        k = ml.high_frequency_gain(num, den)
    except ml.MRACInputError:
        return True
    lead_n = next(v for v in num if v != 0)
    lead_d = next(v for v in den if v != 0)
    return k != 0.0 and np.isfinite(k) and np.sign(k) == np.sign(lead_n) * np.sign(lead_d)


SMALL_FUNCTIONS = {
    "quoted_csv_columns_0": lambda: csv_columns(0),
    "csv_columns_negative": lambda: csv_columns(-1),
    "csv_columns_float": lambda: csv_columns(1.5),
    "csv_columns_text": lambda: csv_columns("2"),
    "csv_columns_None": lambda: csv_columns(None),
    "quoted_is_hurwitz_nan": lambda: ml.is_hurwitz([[np.nan]]),
    "is_hurwitz_inf": lambda: ml.is_hurwitz([[-1.0, 0.0], [0.0, np.inf]]),
    "is_hurwitz_text": lambda: ml.is_hurwitz("x"),
    "is_hurwitz_not_square": lambda: ml.is_hurwitz([[1.0, 2.0]]),
    "is_hurwitz_complex": lambda: ml.is_hurwitz([[-1 + 1j]]),
    "quoted_lyapunov_text": lambda: ml.lyapunov_matrix("x"),
    "lyapunov_not_hurwitz": lambda: ml.lyapunov_matrix([[1.0, 0.0], [0.0, 1.0]]),
    "lyapunov_Q_indefinite": lambda: ml.lyapunov_matrix([[-1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0], [0.0, -1.0]]),
    "lyapunov_Q_complex": lambda: ml.lyapunov_matrix([[-1.0]], [[1j]]),
}


@pytest.mark.parametrize("name", list(SMALL_FUNCTIONS))
def test_item14_small_functions_refuse_bad_values_by_name(name):
    with warnings.catch_warnings():
        warnings.simplefilter("error", COMPLEX_WARNING)
        with pytest.raises(ml.MRACInputError):
            SMALL_FUNCTIONS[name]()


@pytest.mark.parametrize("value", ["x", None, [1.5], 1.5 + 0j, np.nan, object(), b"1.5", np.array([1.5])],
                         ids=["text", "None", "list", "complex", "nan", "object", "bytes", "array1"])
def test_item14_membership_in_a_sign_definite_set_is_false_for_non_numbers(value):
    B = ml.SignDefiniteSet(1, 2)
    assert (value in B) is False
    assert 1.5 in B and 3.0 not in B


@pytest.mark.parametrize("num,den", [([1e-320], [1e300, 1]), ([-1e-320], [1e300, 1]), ([1e-300], [1e10, 1]),
                                     ([-1e-308], [1e10, 1]), ([1e-49], [-1e49, 1]), ([5.0], [-2.0, 1.0]),
                                     ([1e300], [1e-300, 1])],
                         ids=["quoted", "negative", "subnormal", "subnormal_negative", "wide", "plain", "overflow"])
def test_item14_high_frequency_gain_keeps_its_sign_or_refuses(num, den):
    assert _hfg_sign_kept(num, den)
