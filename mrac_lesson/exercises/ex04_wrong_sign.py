"""Exercises of ``04_wrong_sign``: the uncancelled mixed term, the sign of ``V_dot``, the mirror symmetry
``(b_p, s_hat) -> (-b_p, -s_hat)`` and the blow-up time for a larger ``Gamma``.

Every checker compares with numbers the package computes (a simulation, or the
diagnostics of :mod:`mrac_lesson.diagnostics` at a state), never with a
hard-coded result. Each exercise's worked solution is a function of this module
(``solve_<name>``), shown only on request by ``ml.exercises.solution(name)``.
"""

from __future__ import annotations

from functools import lru_cache, partial

import numpy as np

from . import Exercise, answer_number, answer_vector, register

import mrac_lesson as ml  # the worked solutions call the package as a reader's notebook does

_as_number = partial(answer_number, parse_text=True)  # reads "1.5" too
_as_vector = answer_vector


NOTEBOOK = "04_wrong_sign"

# -- settings the prompts name (the checkers recompute everything from them) ------------------------------------
#: The four (b_p, s_hat) cases of the "coefficient" exercise, in the order the answer lists them.
COEFFICIENT_CASES = ((2.0, +1.0), (2.0, -1.0), (-2.0, +1.0), (-2.0, -1.0))
V_DOT_STATE = {"x": (1.2, 0.0), "x_m": (1.0, 0.0), "theta_tilde": (0.5, 0.0, 0.5), "r": 1.0}
BLOW_UP_GAMMA = (32.0, 32.0, 20.0)   # four times the lesson's diag(8, 8, 5)
BLOW_UP_TOLERANCE = 0.10             # relative
MIRROR_NUMBER_TOLERANCE = 1e-3       # absolute, for a final estimate given as three numbers (3 decimals)


#: An answer this many times the right time is the same time in milliseconds where seconds are asked.
MILLISECONDS = 1000.0


# -- helpers ----------------------------------------------------------------------------------------------------
def _ml():
    return ml


def in_milliseconds(value: float, right: float, rtol: float) -> bool:
    """True when ``value`` is ``right`` (a time in seconds) written in milliseconds, within ``rtol``."""
    return abs(value / MILLISECONDS - right) <= rtol * right


# -- 1. recall: the coefficient of the mixed term, in all four cases --------------------------------------------
@lru_cache(maxsize=None)
def mixed_coefficient(b_p=2.0, sign_b=-1.0) -> float:
    """The mixed term divided by ``sigma_e theta_tilde' omega`` along a short simulated run (package numbers)."""
    res = _ml().simulate(b_p=b_p, sign_b=sign_b, t_final=0.5)
    omega = np.column_stack([res.x, res.r])
    base = res.sigma_e * np.einsum("ki,ki->k", res.theta_tilde, omega)
    k = int(np.argmax(np.abs(base)))
    return float(res.mixed_term[k] / base[k])


def coefficient_cases() -> np.ndarray:
    """The bracket ``b_p - |b_p| s_hat`` of each of :data:`COEFFICIENT_CASES`, measured along simulated runs."""
    return np.array([mixed_coefficient(b_p, s_hat) for b_p, s_hat in COEFFICIENT_CASES])


_CASE_NAMES = ", ".join(f"({b_p:g}, {s_hat:+g})" for b_p, s_hat in COEFFICIENT_CASES)


def _check_coefficient(answer):
    if isinstance(answer, (str, bytes)):
        return False, f"give the four brackets as numbers, e.g. (1, 2, 3, 4), not the text {answer!r}"
    given, problem = _as_vector(answer, len(COEFFICIENT_CASES), "the four brackets", names=_CASE_NAMES)
    if problem:
        return False, problem
    right = coefficient_cases()
    gains = np.array([b_p for b_p, _ in COEFFICIENT_CASES])
    signs = np.array([s_hat for _, s_hat in COEFFICIENT_CASES])
    if np.allclose(given, right, atol=1e-6):
        return True, ("(0, 4, -4, 0): the right sign (s_hat = sgn b_p) cancels the mixed term whatever the sign of "
                      "b_p; the wrong one leaves 2 b_p, positive for b_p = 2 and negative for b_p = -2.")
    if np.allclose(given, np.abs(right), atol=1e-6):
        return False, ("the case (-2, +1) has the wrong sign: there b_p - |b_p| s_hat = -2 - 2 = -4. A wrong sign "
                       "leaves 2 b_p, not 2 |b_p|: you wrote |b_p| where the signed b_p belongs.")
    if np.allclose(given, -right, atol=1e-6):
        return False, ("each wrong-sign case has its sign flipped: b_p - |b_p| s_hat with b_p = 2, s_hat = -1 is "
                       "2 + 2 = +4, not -4.")
    if np.allclose(given, gains + np.abs(gains) * signs, atol=1e-6):
        return False, ("you added the law's term; it enters V_dot with a minus sign, -|b_p| s_hat, so the bracket "
                       "is b_p - |b_p| s_hat (0 when s_hat = sgn b_p).")
    if np.allclose(given, 0.0, atol=1e-6):
        return False, ("only the right sign cancels: in the cases (2, -1) and (-2, +1) the two mixed terms add up "
                       "instead of cancelling.")
    if np.allclose(given, gains, atol=1e-6):
        return False, ("that is b_p alone; the bracket has two terms: b_p from the error dynamics and -|b_p| s_hat "
                       "from the adaptive law. Substitute both.")
    wrong = [f"({b_p:g}, {s_hat:+g})" for (b_p, s_hat), ok in zip(COEFFICIENT_CASES, np.isclose(given, right, atol=1e-6))
             if not ok]
    return False, (f"the case{'s' if len(wrong) > 1 else ''} {', '.join(wrong)} {'are' if len(wrong) > 1 else 'is'} "
                   "not right. Substitute b_p, |b_p| = 2 and s_hat into b_p - |b_p| s_hat, case by case.")


def solve_wrong_sign_coefficient():
    cases = [(2, +1), (2, -1), (-2, +1), (-2, -1)]      # (b_p, s_hat): the plant's gain, the sign the law implements
    return [b_p - abs(b_p) * s_hat for b_p, s_hat in cases]   # the bracket of V_dot: 0, 4, -4, 0


register(Exercise(
    name="wrong_sign_coefficient", notebook=NOTEBOOK, level="recall",
    prompt=("Give the bracket b_p - |b_p| s_hat that multiplies sigma_e theta_tilde' omega in V_dot, for "
            f"(b_p, s_hat) = {_CASE_NAMES}, in that order (s_hat: the sign implemented in the law)."),
    checker=_check_coefficient,
    wrong_answers=((0.0, 4.0, 4.0, 0.0), (0.0, 0.0, 0.0, 0.0), (4.0, 0.0, 0.0, -4.0), (0.0, -4.0, 4.0, 0.0)),
    hint="four numbers, e.g. answer = (1, 2, 3, 4)",
    solution=solve_wrong_sign_coefficient,
))


# -- 2. apply: the sign of V_dot at a state --------------------------------------------------------------------
@lru_cache(maxsize=None)
def v_dot_at_state() -> tuple[float, float, float]:
    """``(V_dot, dissipation, mixed)`` at :data:`V_DOT_STATE` for the lesson's loop with the wrong sign ``s_hat = -1``."""
    from ..core.diagnostics import compute_diagnostics

    loop = _ml().ClosedLoop.from_spec(sign_b=-1.0)
    s = V_DOT_STATE
    z = np.concatenate([s["x"], s["x_m"], loop.theta_star + np.asarray(s["theta_tilde"])])
    d = compute_diagnostics(z[None, :], np.array([s["r"]]), loop)
    return float(d.V_dot[0]), float(d.dissipation[0]), float(d.mixed_term[0])


_SIGN_WORDS = {"positive": 1, "+": 1, "+1": 1, "grows": 1, "increases": 1, "up": 1,
               "negative": -1, "-": -1, "-1": -1, "decreases": -1, "falls": -1, "down": -1,
               "zero": 0, "0": 0}


def _check_v_dot_sign(answer):
    v_dot, dissipation, mixed = v_dot_at_state()
    if isinstance(answer, str):
        word = answer.strip().lower()
        if word not in _SIGN_WORDS:
            return False, f"write the sign as +1 or -1 (or 'positive' / 'negative'); could not read {answer!r}"
        value, given_value = float(_SIGN_WORDS[word]), False
    else:
        value, problem = _as_number(answer, "the sign of V_dot (+1 or -1), or its value")
        if problem:
            return False, problem
        given_value = value not in (1.0, -1.0, 0.0)
    if np.sign(value) != np.sign(v_dot):
        if np.sign(value) == 0:
            return False, ("the mixed term does not vanish here: with s_hat = -1 on b_p = 2 its coefficient is 2 b_p "
                           "= 4, and sigma_e theta_tilde' omega is not zero at this state.")
        if given_value and np.isclose(value, dissipation, rtol=1e-3):
            return False, (f"{value:g} is only the dissipation -1/2 e'Qe; with the wrong sign the mixed term "
                           "2 b_p sigma_e theta_tilde' omega is there too. Add it.")
        return False, ("V_dot has the other sign. V_dot = -1/2 e'Qe + 2 b_p sigma_e theta_tilde' omega here: compute "
                       "sigma_e = e'P b0 and theta_tilde' omega (omega = [x; r]), then compare the two terms. "
                       "The proof's 'V_dot <= 0' does not hold with the wrong sign.")
    if given_value and not np.isclose(value, v_dot, rtol=0.02, atol=1e-4):
        missing = " (did you leave out -1/2 e'Qe?)" if np.isclose(value, mixed, rtol=0.02) else ""
        return False, (f"the sign is right, the value is not: V_dot = {v_dot:.4g} at this state{missing}. "
                       "Give +1 if you only mean the sign.")
    return True, (f"V_dot = {dissipation:.4g} (dissipation) + {mixed:.4g} (mixed) = {v_dot:+.4g} > 0: at this state "
                  "the uncancelled term outweighs the dissipation and V grows.")


def solve_v_dot_sign():
    loop = ml.ClosedLoop.from_spec(sign_b=-1)                    # the lesson's loop with the wrong sign
    e = np.array([1.2, 0.0]) - np.array([1.0, 0.0])              # e = x - x_m
    sigma_e = e @ loop.P @ ml.input_vector(2)                    # e' P b0
    theta_tilde, omega = np.array([0.5, 0.0, 0.5]), np.array([1.2, 0.0, 1.0])   # omega = [x; r]
    dissipation = -0.5 * e @ e                                   # -1/2 e' Q e with Q = I
    mixed = 2 * loop.plant.b_p * sigma_e * (theta_tilde @ omega)  # the term the wrong sign leaves
    return np.sign(dissipation + mixed)


register(Exercise(
    name="v_dot_sign", notebook=NOTEBOOK, level="apply",
    prompt=("Lesson's loop (b_p = 2, Q = I, P from notebook 3) with the wrong sign s_hat = -1, at the state "
            "x = (1.2, 0), x_m = (1, 0), theta_hat = theta* + (0.5, 0, 0.5), r = 1. Is V_dot positive (+1) or "
            "negative (-1)? (Its value is accepted too.)"),
    checker=_check_v_dot_sign,
    wrong_answers=(-1, 0, -0.02),
    hint="answer = +1, answer = -1, or the value of V_dot",
    solution=solve_v_dot_sign,
))


# -- 3. analyse: the mirror symmetry (b_p, s_hat) -> (-b_p, -s_hat) --------------------------------------------
@lru_cache(maxsize=None)
def mirror_runs():
    """The lesson's run and the run with ``b_p`` and ``s_hat`` both negated."""
    ml = _ml()
    lesson = ml.simulate()
    mirrored = ml.simulate(lesson.spec, b_p=-lesson.spec.b_p, sign_b=-lesson.spec.sign_b)
    return lesson, mirrored


def _predicted_history(answer, theta):
    """``answer`` applied to the whole history, or row by row if it was written for one estimate at a time."""
    if answer(theta[0].copy()) is None:
        raise ValueError("it returned None (a missing return?)")
    try:
        out = np.asarray(answer(theta.copy()), dtype=float)
        if out.shape == theta.shape:
            return out
    except Exception:
        pass
    return np.array([np.asarray(answer(row.copy()), dtype=float) for row in theta])


def _check_mirror(answer):
    lesson, mirrored = mirror_runs()
    if not np.allclose(mirrored.x, lesson.x, rtol=0, atol=1e-12):  # the premise of the exercise
        return False, "the two runs' plant states differ: this is a package bug, please report it"
    if callable(answer):
        try:
            given = _predicted_history(answer, np.array(lesson.theta))
        except Exception as exc:  # a reader's function may fail in any way: say so in words
            said = str(exc).strip().rstrip(".") or "it failed"
            return False, (f"your function could not be applied to the estimates ({said}); it should take "
                           "theta_hat (an array of rows) and return the mirrored run's theta_hat")
        if given.shape != lesson.theta.shape:
            return False, (f"your function returned shape {given.shape}; it should return one row per sample, "
                           f"like its input {lesson.theta.shape}")
        target, unchanged, what = mirrored.theta, lesson.theta, "the history your function returns"
    else:
        given, problem = _as_vector(answer, lesson.n + 1, "the mirrored run's final estimate")
        if problem:
            return False, problem
        target, unchanged, what = mirrored.final_theta, lesson.final_theta, "your final estimate"
    tol = 1e-6 if callable(answer) else MIRROR_NUMBER_TOLERANCE
    if np.allclose(given, target, atol=tol):
        return True, ("the mirrored run's theta_hat is minus the lesson's, sample by sample, and x(t) is the "
                      "same: the plant only feels b_p·theta_hat, and the law's -s_hat turns the estimates round.")
    if np.allclose(given, unchanged, atol=tol):
        return False, (f"{what} is the lesson's own, unchanged. The plant feels b_p·u = b_p·theta_hat' omega: "
                       "with b_p negated and x(t) the same, what must theta_hat do?")
    if not callable(answer) and np.allclose(given, mirrored.theta_star, atol=tol):
        return False, ("that is -theta*, the mirrored loop's matching values; the estimates never reach theta* "
                       "(notebook 5). Mirror the lesson's final ESTIMATE instead.")
    if not callable(answer) and np.allclose(given, lesson.theta_star, atol=tol):
        return False, "that is theta*, the matching values; the question is about the estimates the law reaches."
    return False, (f"{what} does not match the mirrored run. Write the plant and the law with b_p -> -b_p and "
                   "s_hat -> -s_hat and look for a change of theta_hat that leaves both equations as they were.")


def solve_mirror_symmetry():
    def mirror(theta_hat):
        # with b_p -> -b_p the plant still receives b_p u when theta_hat -> -theta_hat, and the law's
        # -s_hat -> +s_hat turns theta_hat_dot round, consistent with theta_hat' = -theta_hat from theta_hat(0) = 0
        return -theta_hat
    return mirror


register(Exercise(
    name="mirror_symmetry", notebook=NOTEBOOK, level="analyse",
    prompt=("Negate b_p and s_hat together (b_p = -2, s_hat = -1, all else the lesson's). The plant states x(t) come out "
            "the same. Give mirror(theta_hat), a function mapping the lesson's estimates to the mirrored run's, or "
            "the mirrored run's final estimate (3 numbers, to 3 decimals; the lesson's final estimate is "
            "ml.simulate().final_theta)."),
    checker=_check_mirror,
    wrong_answers=(lambda theta: theta, (0.11074689, -0.47507955, 0.38924899), (1.5, 1.4, -2.0)),
    hint="a function, e.g. answer = lambda theta: 2 * theta, or three numbers",
    solution=solve_mirror_symmetry,
))


# -- 4. transfer: the blow-up time for a larger Gamma ----------------------------------------------------------
@lru_cache(maxsize=None)
def blow_up_times() -> tuple[float, float]:
    """``t_stop`` of the wrong-sign run with the lesson's Gamma and with :data:`BLOW_UP_GAMMA`."""
    ml = _ml()
    return (float(ml.simulate(sign_b=-1.0).t_stop), float(ml.simulate(sign_b=-1.0, Gamma=BLOW_UP_GAMMA).t_stop))


def _check_blow_up(answer):
    value, problem = _as_number(answer, "the stop time in seconds")
    if problem:
        return False, problem
    base, right = blow_up_times()
    if value <= 0:
        return False, "a time after the start is positive"
    if abs(value - right) <= BLOW_UP_TOLERANCE * right:
        return True, (f"the run stops at t = {right:.2f} s (you said {value:.3g} s). Four times the gain, about half "
                      "the time: the escape speeds up roughly like 1/sqrt(Gamma), not like 1/Gamma.")
    if in_milliseconds(value, right, BLOW_UP_TOLERANCE):
        return False, (f"{value:g} looks like milliseconds: the time is asked in seconds, and {value:g} ms is "
                       f"{value / MILLISECONDS:g} s. Write it in seconds.")
    if value >= base * (1 - BLOW_UP_TOLERANCE):
        return False, (f"{value:g} s is not earlier than the {base:.3f} s of the run with diag(8, 8, 5). Gamma scales how fast theta_hat "
                       "moves, and the runaway feeds on theta_hat: a larger Gamma makes it faster.")
    if abs(value - base / 4) <= BLOW_UP_TOLERANCE * base / 4:
        return False, ("that is 1.436 s / 4, as if the time scaled like 1/Gamma; it shrinks more slowly. Gamma "
                       "multiplies only the law's equation, not the plant's or the model's.")
    side = "early" if value < right else "late"
    return False, f"{value:.3g} s is too {side} (more than {BLOW_UP_TOLERANCE:.0%} off); simulate it to check."


def solve_blow_up_time():
    t_lesson = ml.simulate(sign_b=-1).t_stop     # s, with Gamma = diag(8, 8, 5): 1.436 s
    # the runaway is the loop e -> theta~ -> e, with Gamma in one of its two links: its rate grows like
    # sqrt(Gamma), so four times the gain halves the time
    return t_lesson / np.sqrt(4)


register(Exercise(
    name="blow_up_time", notebook=NOTEBOOK, level="transfer",
    prompt=("With the wrong sign (s_hat = -1 on b_p = 2) and Gamma = diag(8, 8, 5) the run (RK4, dt = 2 ms) stops at "
            "1.436 s. Estimate the stop time, in seconds, for Gamma = diag(32, 32, 20) (within 10 %)."),
    checker=_check_blow_up,
    wrong_answers=(1.436, 0.359, 5.744, 760.0),
    hint="one number of seconds, e.g. answer = 1.0",
    solution=solve_blow_up_time,
))
