"""Exercises of ``07_engineering_checks``: the bench polarity test, the monitor, the frozen loop.

Each checker computes its reference with :mod:`mrac_lesson.monitoring` (the bench test, the
monitor on a simulated run, the eigenvalues of a fixed-gain loop) and recognises the typical
mistakes: the documented sign where the measured one belongs, the wrong power of t in the
initial-direction term, the run's own stop taken for the monitor's trip, the plant before the
rewiring, a time in milliseconds where seconds are asked. Each exercise's worked solution is a
``solve_*`` function of this module, shown only on request (``ml.exercises.solution(name)``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..core.simulation import simulate
from ..core.systems import companion_matrix
from . import Exercise, register
from .ex06_problems import numbers, one_number

NOTEBOOK = "07_engineering_checks"


def _close(a, b, rtol=1e-6, atol=1e-12) -> bool:
    return bool(np.allclose(a, b, rtol=rtol, atol=atol))


def _monitoring():
    from ..topics import monitoring

    return monitoring


def _unit_slip(value: float, times: dict, tolerance: float = 0.05) -> str | None:
    """A message when ``value`` is about 1000 times one of ``times`` (name -> seconds): milliseconds for seconds."""
    for name, seconds in times.items():
        if seconds and abs(value / 1000.0 - seconds) <= tolerance * abs(seconds):
            return (f"that looks like milliseconds: the time is asked in seconds, and {value:g} ms = "
                    f"{value / 1000.0:g} s (near {name}).")
    if times and value > 100 * max(abs(t) for t in times.values() if t):
        return (f"{value:g} s is far beyond the run: the time is asked in seconds (milliseconds would be about "
                "1000 times too large).")
    return None


# -- recall: what a reversed sensor does to the measured direction, on a plant of B- ------------------------

#: The plant on the bench: the lesson's, but documented with a negative gain (B-) and configured s_b = -1.
SENSOR_PLANT = dict(b_p=-1.5, sign_b=-1.0)


def _check_reversed_sensor_sign(answer):
    value, problem = one_number(answer, "the measured direction (+1 or -1)")
    if problem:
        return False, problem
    bench = _monitoring().bench_polarity_test(sensor_sign=-1.0, **SENSOR_PLANT)
    right = bench.measured_sign
    if value == right:
        return True, (f"the bench measures {right:+.0f}: the plant moves x1 down, the reversed sensor reads it as up, "
                      "so the loop as wired has the apparent gain -b_p = +1.5 and the configured s_b = -1 is refused.")
    if value == -right:
        return False, ("that is the documented sgn b_p = -1 of the plant; the bench measures the whole chain "
                       "actuator -> plant -> sensor, and the reversed sensor flips what it reads.")
    if value == 0:
        return False, "a first response of a nonzero gain is never flat: it moves up (+1) or down (-1)."
    if abs(value) != 1.0:
        return False, "a direction is +1 or -1, not the size of a gain."
    return False, "give +1 or -1."


def solve_bench_reversed_sensor():
    import mrac_lesson as ml

    # the bench sees the whole chain actuator -> plant -> sensor; the plant has b_p = -1.5 (B-), its x1 sensor
    # is mounted reversed
    bench = ml.monitoring.bench_polarity_test(b_p=-1.5, sign_b=-1, sensor_sign=-1)
    return bench.measured_sign


register(Exercise(
    name="bench_reversed_sensor", notebook=NOTEBOOK, level="recall",
    prompt=("A plant documented with b_p = -1.5 (B-, s_b = -1) is on the bench with its x1 sensor mounted reversed "
            "(actuator correct). Which direction, +1 or -1, does the bench polarity test measure?"),
    checker=_check_reversed_sensor_sign, wrong_answers=(-1.0, 1.5, 0.0),
    hint="answer = +1 or answer = -1", solution=solve_bench_reversed_sensor))


# -- apply: the size of the first response (initial-direction term) -----------------------------------------

BENCH_U, BENCH_T = 0.2, 0.1          # not the notebook's own 0.1 for 50 ms, whose result it prints


def _check_leading_term(answer, *, bench=None, u=BENCH_U, T=BENCH_T, k=2.0, rho=2):
    value, problem = one_number(answer, "the measured x1 at the end of the test")
    if problem:
        return False, problem
    if bench is None:
        bench = _monitoring().bench_polarity_test(u_test=u, duration=T)
    leading, exact = bench.expected[-1], bench.y[-1]
    if _close(value, leading, rtol=0.02) or _close(value, exact, rtol=0.02):
        return True, (f"the initial-direction term k_p u T^{rho}/{rho}! is {leading:.4g}; the exact response is "
                      f"{exact:.4g}, {abs(exact / leading - 1) * 100:.1f} % below: the next term of the series.")
    if _close(abs(value), abs(leading) * 1000.0 ** rho, rtol=0.02):
        return False, (f"that is {1000 ** rho:g} times too large: T went in as milliseconds; the initial-direction "
                       f"term takes T in seconds (T = {T:g} s).")
    if _close(value, -leading, rtol=0.02):
        return False, f"the size is right, the sign is not: the response starts in the direction sgn k_p = {np.sign(k):+.0f}."
    if abs(k) != 1 and _close(value, leading / k, rtol=0.02):
        return False, f"k_p is missing: the input reaches x1 multiplied by the gain k_p = b_p = {k:g}."
    if rho > 2 and _close(value, k * u * T ** rho / rho, rtol=0.02):
        return False, f"divide by rho! = {math.factorial(rho)}, not by rho = {rho}: each integrator adds its own factor."
    for power in range(0, rho + 2):
        for with_factorial in (True, False):
            guess = k * u * T ** power / (math.factorial(power) if with_factorial else 1)
            if power == rho and with_factorial:
                continue
            if _close(abs(value), abs(guess), rtol=0.02):
                if power != rho:
                    return False, (f"you used t^{power}; for relative degree rho = {rho} the input reaches x1 through "
                                   f"{rho} integrators, so the response starts as k_p u t^{rho}/{rho}!.")
                return False, f"the power is right; divide by {rho}! = {math.factorial(rho)} (the integrators' factorial)."
    return False, f"evaluate k_p u T^rho / rho! with k_p = {k:g}, u = {u:g}, T = {T:g} s and rho = {rho}."


def solve_bench_leading_term():
    import math

    k_p, u_test, T, rho = 2.0, 0.2, 0.1, 2      # the lesson's plant: relative degree 2
    # right after the input starts, x1 follows its initial-direction term k_p u t^rho / rho!
    return k_p * u_test * T ** rho / math.factorial(rho)


register(Exercise(
    name="bench_leading_term", notebook=NOTEBOOK, level="apply",
    prompt=("Bench test of the lesson's plant (k_p = b_p = 2, relative degree 2): u_test = 0.2 for T = 0.1 s from "
            "rest. Estimate the measured x1 at T from the initial-direction term."),
    checker=_check_leading_term, wrong_answers=(0.04, 4e-3, -2e-3, 2000.0),
    hint="a single number, e.g. answer = 1e-3", solution=solve_bench_leading_term))


# -- apply: when does a tighter monitor trip? ---------------------------------------------------------------

TRIP_E_MAX = 1.5


@lru_cache(maxsize=1)
def _wrong_sign_run():
    return simulate(sign_b=-1)


def _check_trip_time(answer):
    value, problem = one_number(answer, "the trip time in seconds")
    if problem:
        return False, problem
    m = _monitoring()
    run = _wrong_sign_run()
    right = m.Monitor(u_max=5.0, e_max=TRIP_E_MAX).check(run).t_trip
    slip = _unit_slip(value, {"the trip time": right, "the simulation's own stop": run.t_stop,
                              "the trip of the default e_max = 2": m.Monitor().check(run).t_trip})
    if slip:
        return False, slip
    if abs(value - right) <= 1.5 * run.dt:
        return True, (f"the monitor trips at t = {right:.3f} s, {run.t_stop - right:.2f} s before a state leaves the "
                      "bound |z| <= 1e10.")
    if abs(value - run.t_stop) <= 1.5 * run.dt:
        return False, ("that is when the simulation itself stops (the state leaves |z| <= 1e10); the monitor trips "
                       "at the first sample with ||e|| > e_max, much earlier.")
    default = m.Monitor().check(run).t_trip
    if abs(value - default) <= 1.5 * run.dt:
        return False, f"that is the trip of the default e_max = 2; with e_max = {TRIP_E_MAX:g} it comes earlier."
    if abs(value - right) <= 0.05:
        return False, (f"close, but not to the millisecond: give 3 decimals (the monitor checks every sample, "
                       f"dt = {run.dt * 1e3:g} ms).")
    return False, (f"run Monitor(u_max=5, e_max={TRIP_E_MAX:g}).check(ml.simulate(sign_b=-1)) and read t_trip "
                   "(or find the first sample with ||e|| above the limit).")


def solve_trip_time_tight_monitor():
    import mrac_lesson as ml

    wrong_sign = ml.simulate(sign_b=-1)                       # s_b = -1 on b_p = +2
    monitor = ml.monitoring.Monitor(u_max=5.0, e_max=1.5)
    return monitor.check(wrong_sign).t_trip                  # in seconds, from the start of the run


register(Exercise(
    name="trip_time_tight_monitor", notebook=NOTEBOOK, level="apply",
    prompt=("A monitor with u_max = 5 and e_max = 1.5 watches the wrong-sign run (s_b = -1 on b_p = +2). At what time "
            "does it trip? Give the time to the millisecond (3 decimals)."),
    checker=_check_trip_time, wrong_answers=(1.436, 1.026, 0.0, 0.77),
    hint="a time in seconds to the millisecond, e.g. answer = 0.512", solution=solve_trip_time_tight_monitor))


# -- analyse: the weakest actuator a control limit admits ---------------------------------------------------

WEAK_U_MAX = 5.0


def _weakest_gain():
    from ..core.spec import LESSON_EXAMPLE

    spec = LESSON_EXAMPLE
    x1 = spec.b_m / spec.a_m[0] * spec.ref_amplitude   # the model's steady state under the unit step
    return spec.a_p[0] * x1 / WEAK_U_MAX                # settled control u = a_1 x1 / b_p must not exceed u_max


def _check_weakest_gain(answer):
    value, problem = one_number(answer, "the smallest gain b_p")
    if problem:
        return False, problem
    right = _weakest_gain()
    if _close(value, right, rtol=1e-3):
        return True, (f"the gain must be at least {right:g}: once settled, u = a_1 x1 / b_p = 1 / b_p, which reaches "
                      f"u_max = 5 at b_p = {right:g}; below it the monitor must trip however well the loop tracks.")
    if _close(value, 1.0 / right, rtol=1e-3):
        return False, ("that is u_max itself, not a gain: the settled u = a_1 x1 / b_p grows as b_p shrinks, so solve "
                       "a_1 x1 / b_p <= u_max for the smallest b_p.")
    if value < 0:
        return False, "the plant is in B+ (b_p > 0): give the smallest positive gain."
    if _close(value, 0.1, rtol=1e-3):
        return False, "the gain 0.1 is the run that trips (it needs u near 10); the limit lies above it."
    if value > 1.0:
        return False, "far too strong to be the limit: a smaller gain still keeps the settled u within u_max."
    return False, "at steady state x = (1, 0): the plant's last row gives 0 = -a_1 x1 + b_p u; require |u| <= u_max."


def solve_weakest_actuator():
    a_1, x1, u_max = 1.0, 1.0, 5.0         # the lesson's plant, settled at x = (1, 0) under the unit step
    # settled, the plant's last row reads 0 = -a_1 x1 + b_p u, so u = a_1 x1 / b_p; |u| <= u_max asks for
    return a_1 * x1 / u_max                # the smallest b_p


register(Exercise(
    name="weakest_actuator", notebook=NOTEBOOK, level="analyse",
    prompt=("The lesson's loop tracks a unit step with u_max = 5. What is the smallest b_p > 0 whose settled control "
            "u stays within u_max?"),
    checker=_check_weakest_gain, wrong_answers=(5.0, 0.1, -0.2),
    hint="a single number, e.g. answer = 1.0", solution=solve_weakest_actuator))


# -- analyse: is the frozen loop stable? ---------------------------------------------------------------------

FROZEN_THETA_X = (0.73, -1.40)
FROZEN_AP, FROZEN_BP = (1.0, 1.2), -2.0
FROZEN_ATOL = 0.01                          # the task asks for 2 decimals (the notebook prints 0.80 +- 1.35j)


@lru_cache(maxsize=1)
def _run_gains():
    """The unrounded theta_x the supervisor froze in the notebook's run (lesson example, flip at 5 s)."""
    m = _monitoring()
    return tuple(m.simulate_supervised(monitor=m.Monitor(), t_flip=5.0, action="freeze").theta_trip[:2])


def _check_frozen_eigenvalues(answer):
    value, problem = numbers(answer, (2,), "the two eigenvalues (complex numbers, in a list)", complex_ok=True)
    if problem:
        return False, problem
    value = np.sort_complex(value)
    m = _monitoring()
    right = m.fixed_gain_eigenvalues(FROZEN_AP, FROZEN_BP, FROZEN_THETA_X)
    verdict_right = (True, (f"the eigenvalues {np.round(right, 4).tolist()} have a positive real part, so the "
                            "frozen loop is unstable: freezing stops the estimates drifting but cannot turn a "
                            "wrong-sign loop into a stable one."))
    if _close(value, right, rtol=0, atol=1e-4):
        return verdict_right
    if _close(value, m.fixed_gain_eigenvalues(FROZEN_AP, FROZEN_BP, _run_gains()), rtol=0, atol=1e-4):
        return False, (f"you used the run's unrounded gains ({_run_gains()[0]:.4f}, {_run_gains()[1]:.4f}); the task "
                       "fixes theta_x = (0.73, -1.40): recompute with those.")
    if _close(value, right, rtol=0, atol=FROZEN_ATOL):
        return verdict_right
    if _close(value, m.fixed_gain_eigenvalues(FROZEN_AP, -FROZEN_BP, FROZEN_THETA_X), rtol=0, atol=FROZEN_ATOL):
        return False, "you used b_p = +2, the plant before the rewiring; after the flip the plant has b_p = -2."
    if np.all(value.imag == 0) and _close(np.sort(np.abs(value.real)), np.sort(np.abs([right[0].real, right[0].imag])),
                                          rtol=0, atol=FROZEN_ATOL):
        return False, ("those look like the real and the imaginary part of one eigenvalue: give the two eigenvalues "
                       "as complex numbers (written a + bj in Python).")
    last_row = np.array([-FROZEN_AP[0] + FROZEN_BP * FROZEN_THETA_X[0], -FROZEN_AP[1] + FROZEN_BP * FROZEN_THETA_X[1]])
    if np.all(value.imag == 0) and _close(np.sort(value.real), np.sort(last_row), rtol=0, atol=FROZEN_ATOL):
        return False, "that is the last row of A_p + b_p b0 theta_x^T; the task asks for the eigenvalues of that matrix."
    open_loop = np.sort_complex(np.linalg.eigvals(companion_matrix(FROZEN_AP)).astype(complex))
    if _close(value, open_loop, rtol=0, atol=FROZEN_ATOL):
        return False, "these are the open-loop eigenvalues of A_p; add the feedback b_p b0 theta_x^T."
    if _close(value, np.sort_complex(-right), rtol=0, atol=FROZEN_ATOL):
        return False, "the sign is off: the last row of A_p + b_p b0 theta_x^T is [-a_1 + b_p theta_x1, -a_2 + b_p theta_x2]."
    if _close(np.abs(value.real), np.abs(right.real), rtol=0, atol=0.05):
        return False, "close, but not to 2 decimals: recompute the last row [-a_1 + b_p theta_x1, -a_2 + b_p theta_x2]."
    return False, "form A_p + b_p b0 theta_x^T (only the last row changes) and take its eigenvalues (to 2 decimals)."


def solve_frozen_loop_eigenvalues():
    import numpy as np
    import mrac_lesson as ml

    A_p, b_p = ml.companion_matrix((1.0, 1.2)), -2.0          # the plant after the rewiring
    theta_x = np.array([0.73, -1.40])                          # the gains held at the trip
    A_frozen = A_p + b_p * np.outer(ml.input_vector(2), theta_x)   # only the last row changes
    return np.linalg.eigvals(A_frozen)


register(Exercise(
    name="frozen_loop_eigenvalues", notebook=NOTEBOOK, level="analyse",
    prompt=("After the polarity flip the supervisor freezes theta_x = (0.73, -1.40) on the rewired plant b_p = -2 "
            "(a_p = (1, 1.2)). Give the eigenvalues of the frozen loop A_p + b_p b0 theta_x^T to 2 decimals."),
    checker=_check_frozen_eigenvalues,
    wrong_answers=([-4.11187121, 0.11187121], [0.8019344 + 1.34863111j, 0.8019344 - 1.34863111j],
                   [-0.6 + 0.8j, -0.6 - 0.8j], [-0.8 + 1.34907376j, -0.8 - 1.34907376j]),
    hint="a list of two numbers, e.g. answer = [-1 + 2j, -1 - 2j]", solution=solve_frozen_loop_eigenvalues))


# -- transfer: the bench test of a third-order plant --------------------------------------------------------

THIRD = dict(a_p=(1.0, 2.0, 2.0), a_m=(1.0, 3.0, 3.0), b_p=-0.5, sign_b=-1.0, u_test=0.2, duration=0.1)


def _check_third_order(answer):
    bench = _monitoring().bench_polarity_test(**THIRD)
    return _check_leading_term(answer, bench=bench, u=THIRD["u_test"], T=THIRD["duration"], k=THIRD["b_p"], rho=3)


def solve_bench_third_order():
    import math

    k_p, u_test, T, rho = -0.5, 0.2, 0.1, 3    # canonical form: k_p = b_p, relative degree = order = 3
    return k_p * u_test * T ** rho / math.factorial(rho)


register(Exercise(
    name="bench_third_order", notebook=NOTEBOOK, level="transfer",
    prompt=("A third-order plant in canonical form, a_p = (1, 2, 2), b_p = -0.5 (relative degree 3), is bench-tested "
            "with u_test = 0.2 for T = 0.1 s. Predict the measured x1 at T from the initial-direction term."),
    checker=_check_third_order, wrong_answers=(-5e-4, 1.6666667e-5, -1e-4),
    hint="a single number, e.g. answer = 1e-3", solution=solve_bench_third_order))
