"""Exercises of ``11_persistent_excitation``: frequencies against parameters, the step's relation for another
model, the direction one sinusoid leaves free, and a one-frequency command that pins everything.

Every checker compares with what :mod:`mrac_lesson.excitation` computes from the reference model (ranks,
steady-state regressors, the step-fit plane), never with a hard-coded result. Each exercise's worked solution is a
function of this module (``solve_<name>``), shown only on request by ``ml.exercises.solution(name)``.
"""

from __future__ import annotations

import numpy as np

from . import Exercise, register
from ..core.validation import short_repr

import mrac_lesson as ml  # the worked solutions call the package as a reader's notebook does

NOTEBOOK = "11_persistent_excitation"

#: A third-order loop for exercise 1: model (s + 2)^3, plant a_p = (1, 2, 1.5).
ORDER_THREE = dict(a_p=(1.0, 2.0, 1.5), b_p=1.0, a_m=(8.0, 12.0, 6.0), b_m=8.0)
STEP_B_M = 8.0           # the model's b_m in exercise 2 (a_m stays (4, 4): DC gain 2)
ONE_SINE_HZ = 0.3        # the frequency of exercise 3
HIGHEST_HZ = 2.0         # exercise 4: frequencies the lesson's RK4 step resolves comfortably


def _ml():
    import mrac_lesson

    return mrac_lesson


def _ex():
    from ..topics import excitation

    return excitation


def _vector(answer, n, what):
    if answer is None or isinstance(answer, (str, bytes, dict)):
        return None, f"give {what} as {n} numbers, e.g. [1, 0, -1], not {short_repr(answer)}"
    try:
        value = np.asarray(answer, dtype=float).ravel()
    except (TypeError, ValueError):
        return None, f"give {what} as {n} numbers; could not read {short_repr(answer)}"
    if value.size != n or not np.all(np.isfinite(value)):
        return None, f"give {what} as {n} finite numbers; you gave {value.size}"
    return value, None


def _count(answer, what):
    if isinstance(answer, (bool, np.bool_)) or answer is None or isinstance(answer, (str, bytes)):
        return None, f"give {what} as a whole number, e.g. 3, not {short_repr(answer)}"
    try:
        value = float(np.asarray(answer, dtype=float).reshape(()))
    except (TypeError, ValueError):
        return None, f"give {what} as ONE whole number; could not read {short_repr(answer)}"
    if not np.isfinite(value) or value != round(value) or value < 0:
        return None, f"give {what} as a whole number >= 0, not {value:g}"
    return int(value), None


# -- 1. recall: frequencies for a third-order loop -------------------------------------------------------------
def frequencies_for_all(spec=None, k_max: int = 6) -> int:
    """Fewest distinct frequencies (odd harmonics of 0.3 Hz) whose steady-state regressor pins every parameter."""
    ex = _ex()
    spec = _ml().LoopSpec(**ORDER_THREE) if spec is None else spec
    for k in range(1, k_max + 1):
        if ex.excitation(spec, ex.sum_of_sines(k).frequencies).pins_all:
            return k
    raise RuntimeError("no number of frequencies up to k_max pins every parameter")


def _check_frequencies(answer):
    value, problem = _count(answer, "the number of frequencies")
    if problem:
        return False, problem
    right = frequencies_for_all()
    n_params = len(ORDER_THREE["a_p"]) + 1
    if value == right:
        return True, (f"{right} frequencies give {2 * right} real directions (a sine and a cosine part each) for "
                      f"{n_params} parameters: the steady-state regressor has full rank.")
    if value == n_params:
        return False, (f"one frequency per parameter is more than needed: each sinusoid pins TWO combinations "
                       f"(its sine and cosine parts), so {n_params} parameters need {right}.")
    if value == n_params - 1:
        return False, f"that is the order n; the count is over the n + 1 = {n_params} parameters, two per frequency."
    if value < right:
        return False, (f"{value} frequenc{'y' if value == 1 else 'ies'} pin{'s' if value == 1 else ''} only {2 * value} of {n_params} combinations; some direction of "
                       "theta_tilde stays free.")
    return False, f"more than needed: {right} frequencies already pin all {n_params} parameters."


def solve_frequencies_for_order_three():
    from mrac_lesson import excitation

    spec3 = ml.LoopSpec(a_p=(1.0, 2.0, 1.5), b_p=1.0, a_m=(8.0, 12.0, 6.0), b_m=8.0)   # model (s + 2)^3
    count = excitation.frequencies_needed(spec3.order + 1)       # two directions per frequency: ceil(4 / 2)
    assert excitation.excitation(spec3, excitation.sum_of_sines(count).frequencies).pins_all, "they pin all four"
    return count


register(Exercise(
    name="frequencies_for_order_three", notebook=NOTEBOOK, level="recall",
    prompt=("A loop of order n = 3 (model (s + 2)^3) has n + 1 = 4 parameters. How many distinct frequencies must a "
            "sum of sines (no constant part) have, at least, to pin all of them?"),
    checker=_check_frequencies,
    wrong_answers=(4, 3, 1),
    hint="one whole number, e.g. answer = 5",
    solution=solve_frequencies_for_order_three,
))


# -- 2. apply: the step's relation for a model of DC gain 2 -----------------------------------------------------
def step_relation():
    """``StepFit`` of the lesson's plant with the model's ``b_m = STEP_B_M``."""
    return _ex().step_fit(_ml().LESSON_EXAMPLE.replace(b_m=STEP_B_M))


def _read_relation(answer):
    if isinstance(answer, (str, bytes, dict)) or answer is None:
        return None, None, "give (w, d): three weights w = (w_x1, w_x2, w_r) and a number d, e.g. ([1, 0, 1], 0.5)"
    try:
        w, d = answer
        w = np.asarray(w, dtype=float).ravel()
        d = float(d)
    except (TypeError, ValueError):
        return None, None, "give (w, d): three weights and one number, e.g. ([1, 0, 1], 0.5)"
    if w.size != 3 or not np.all(np.isfinite(w)) or not np.isfinite(d) or not np.any(w):
        return None, None, "w must be three finite weights, not all zero, and d a finite number"
    return w, d, None


def _same_plane(w, d, normal, offset):
    """True when ``w . theta = d`` and ``normal . theta = offset`` are the same plane (proportional)."""
    scale = (w @ normal) / (normal @ normal)
    return np.allclose(w, scale * normal, atol=1e-6 * np.abs(w).max()) and np.isclose(d, scale * offset, rtol=1e-6,
                                                                                         atol=1e-9)


def _check_step_relation(answer):
    w, d, problem = _read_relation(answer)
    if problem:
        return False, problem
    fit = step_relation()
    if _same_plane(w, d, fit.normal, fit.offset):
        return True, (f"{fit.normal[0]:g} theta_x1 + theta_r = {fit.offset:g}: at rest x1 = b_m / a_m1 = "
                      f"{fit.normal[0]:g}, x2 = 0, and the plant needs u = a_p1 x1 / b_p = {fit.offset:g}.")
    if np.allclose(w / w[np.argmax(np.abs(w))], [1, 0, 1]):
        d1 = d / w[0]
        if np.isclose(d1, fit.theta_star[0] + fit.theta_star[2]):
            return False, ("theta_x1 + theta_r = theta*_x1 + theta*_r holds for the lesson's model only, where x1 = 1 "
                           "at rest. With b_m = 8 the model settles at x1 = b_m / a_m1 = 2, and theta_x1 multiplies "
                           "x1: its weight is 2.")
        return False, ("theta_x1 + theta_r is the lesson's relation because there x1 = 1 at rest. With b_m = 8 the "
                       "model settles at x1 = b_m / a_m1 = 2: theta_x1 multiplies x1, so its weight is 2, and the "
                       "right-hand side changes too.")
    if np.allclose(w / w[np.argmax(np.abs(w))], fit.normal / fit.normal[np.argmax(np.abs(fit.normal))]):
        return False, (f"the weights are right (proportional to omega_ss = {fit.normal.tolist()}); d is not. d must be "
                       "w . theta*, with theta* = ((a_p - a_m) / b_p, b_m / b_p) for b_m = 8: the input that holds "
                       "the plant at rest.")
    if abs(w[1]) > 1e-9 * np.abs(w).max():
        return False, "theta_x2 has no weight: x2 = 0 at rest, so the step says nothing about theta_x2."
    return False, ("not the plane: the weights should be the steady-state regressor. At rest omega = (x1, 0, 1); require "
                   "theta' omega = theta*' omega, with theta* = ((a_p - a_m) / b_p, b_m / b_p).")


def solve_step_relation_bm8():
    spec = ml.LESSON_EXAMPLE.replace(b_m=8.0)
    A_m = ml.companion_matrix(spec.a_m)
    x_rest = np.linalg.solve(-A_m, ml.input_vector(2) * spec.b_m)  # where the model rests: (b_m / a_m1, 0) = (2, 0)
    omega_ss = np.append(x_rest, 1.0)                               # the regressor at rest, r = 1
    return omega_ss, omega_ss @ ml.ClosedLoop(spec).theta_star      # theta' omega_ss = theta*' omega_ss


register(Exercise(
    name="step_relation_bm8", notebook=NOTEBOOK, level="apply",
    prompt=(f"The lesson's plant and A_m, but b_m = {STEP_B_M:g} (the model's DC gain is 2), unit step. Give (w, d) such "
            "that exactly the estimates with w . theta = d fit the step as well as theta* does."),
    checker=_check_step_relation,
    wrong_answers=(([1, 0, 1], 2.5), ([1, 0, 1], 0.5), ([2, 1, 1], 1.0)),
    hint="a pair, e.g. answer = ([1, 0, 1], 0.5)",
    solution=solve_step_relation_bm8,
))


# -- 3. analyse: the direction one sinusoid leaves free ---------------------------------------------------------
def unpinned_direction() -> np.ndarray:
    """The unit direction of ``theta_tilde`` that a sine at ``ONE_SINE_HZ`` does not pin (lesson's model)."""
    basis = _ex().excitation(None, [ONE_SINE_HZ]).unpinned
    return basis[0]


def _check_unpinned(answer):
    value, problem = _vector(answer, 3, "the direction")
    if problem:
        return False, problem
    norm = np.linalg.norm(value)
    if norm == 0:
        return False, "the zero vector is no direction: give a nonzero vector."
    d = unpinned_direction()
    cosine = abs(value @ d) / norm
    if cosine > 0.999:
        return True, (f"along {np.round(d, 4).tolist()} (or any multiple): orthogonal to both Re v and Im v, the "
                      "sine and cosine parts of the steady-state regressor, so the sine cannot see it.")
    if np.allclose(np.abs(value / norm), [1, 0, 1] / np.sqrt(2)) and value[0] * value[2] < 0:
        return False, ("that keeps theta_x1 + theta_r fixed: the direction a STEP leaves free in the (theta_x1, "
                       "theta_r) plane. A sine also sees x1(t) and r(t) separately, with different phases.")
    if np.allclose(value / norm, [0, 1, 0]) or np.allclose(value / norm, [0, -1, 0]):
        return False, ("theta_x2 alone is what a STEP leaves free (x2 = 0 at rest); under a sine x2 oscillates, so "
                       "theta_x2 is seen.")
    angle = float(np.degrees(np.arccos(min(cosine, 1.0))))
    if angle < 10:
        return False, (f"close, but {angle:.1f} degrees off the free direction, and the sine sees every other "
                       "direction. Compute v = excitation.steady_regressor(None, 0.3) and take the cross product of "
                       "Re v and Im v.")
    return False, (f"not free: your vector is {angle:.0f} degrees off the free direction, and the sine pins the part "
                   "of it that is not along that direction. Compute v = excitation.steady_regressor(None, 0.3) and "
                   "take a vector orthogonal to Re v and Im v (a cross product).")


def solve_unpinned_direction():
    from mrac_lesson import excitation

    v = excitation.steady_regressor(None, 0.3)   # omega_ss(t) = Re v sin + Im v cos: both directions are pinned
    return np.cross(v.real, v.imag)              # the one direction orthogonal to both


register(Exercise(
    name="unpinned_direction", notebook=NOTEBOOK, level="analyse",
    prompt=(f"The lesson's loop driven by one sine at {ONE_SINE_HZ:g} Hz. Give a vector (3 numbers) along which "
            "theta_tilde may stop without any tracking error."),
    checker=_check_unpinned,
    wrong_answers=((0, 1, 0), (1, 0, -1), (1, 0, 1)),
    hint="three numbers, e.g. answer = [1, 2, 3]",
    solution=solve_unpinned_direction,
))


# -- 4. transfer: a one-frequency command that pins every parameter ----------------------------------------------
def _check_one_frequency(answer):
    if isinstance(answer, (str, bytes, dict)) or answer is None:
        return False, "give (c, f): the constant part c and the frequency f in Hz of r = c + A sin(2 pi f t)"
    try:
        c, f = (float(v) for v in answer)
    except (TypeError, ValueError):
        return False, "give (c, f): two numbers, the constant part and the frequency in Hz, e.g. (0.5, 0.2)"
    if not (np.isfinite(c) and np.isfinite(f)):
        return False, "c and f must be finite numbers"
    if f < 0:
        return False, "a frequency is >= 0 Hz (the sign of a sine's frequency only flips its phase)"
    if f > HIGHEST_HZ:
        return False, f"keep f at most {HIGHEST_HZ:g} Hz: faster, the model barely moves and RK4 needs a finer step"
    ex = _ex()
    found = ex.excitation(None, [f] if f > 0 else [], constant=c != 0 or f == 0)
    if found.pins_all:
        return True, (f"rank {found.rank} of {found.n_params}: the constant pins one direction and the sine at "
                      f"{f:g} Hz two more, so theta_hat -> theta* with a single frequency.")
    if f == 0:
        return False, "f = 0 is no sinusoid: r is then a constant, which pins ONE combination (the step's plane)."
    if c == 0:
        return False, (f"with c = 0 the sine alone pins {found.rank} of {found.n_params}: one direction stays free. "
                       "Which other kind of signal pins one more?")
    return False, f"that command pins {found.rank} of {found.n_params} combinations."


def solve_one_frequency_pins_all():
    c, f = 1.0, 0.3     # a constant part pins one direction, one sine two more: 1 + 2 = 3 parameters
    return c, f


register(Exercise(
    name="one_frequency_pins_all", notebook=NOTEBOOK, level="transfer",
    prompt=("Design r(t) = c + A sin(2 pi f t) with ONE frequency that drives theta_hat to theta* in the lesson's "
            f"loop. Give (c, f), f in Hz (0 < f <= {HIGHEST_HZ:g})."),
    checker=_check_one_frequency,
    wrong_answers=((0.0, 0.3), (1.0, 0.0)),
    hint="a pair of numbers, e.g. answer = (0.0, 0.5)",
    solution=solve_one_frequency_pins_all,
))
