"""Exercises of ``12_beyond_the_theorem``: the disturbance's extra term, the wind-up rate under saturation,
the stability boundary of a slower actuator lag, and the term a leakage towards a prior guess adds to ``V_dot``
(section 2b of the notebook derives the leakage towards zero, sigma-modification).

Every checker compares with numbers the package computes (the diagnostics at a state, a simulation, the
linearisation of :mod:`mrac_lesson.violations`, the loop's ``Gamma``), never with a hard-coded result. Each
exercise's worked solution is a function of this module (``solve_<name>``), shown only on request by
``ml.exercises.solution(name)``. A multiplier of ``Gamma`` is the Gamma scale (``k_p`` is kept for the
high-frequency gain).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import Exercise, answer_number as _as_number, register

import mrac_lesson as ml  # the worked solutions call the package as a reader's notebook does

NOTEBOOK = "12_beyond_the_theorem"

# -- settings the prompts name (the checkers recompute everything from them) ------------------------------------
EXTRA_STATE = {"b_p": -2.0, "sign_b": -1.0, "d": 0.3, "x": (1.2, 0.0), "x_m": (1.0, 0.0), "r": 1.0}
WINDUP_U_MAX = 0.4
WINDUP_WINDOW = (12.0, 20.0)        # s, where the slope of theta_r is measured
WINDUP_TOLERANCE = 0.05             # relative
LAG_TAU = 0.4                       # s, the slower actuator of the "slower lag" exercise
LAG_TOLERANCE = 0.20                # relative, on the Gamma scale
LEAK_B_P = -2.0                     # the leakage exercise is checked on a negative gain (|b_p| matters)
LEAK_SIGMA = 0.1


def _ml():
    import mrac_lesson

    return mrac_lesson


# -- 1. recall: the extra term of a disturbance ----------------------------------------------------------------
@lru_cache(maxsize=None)
def disturbance_extra_term() -> float:
    """``extra_term`` of the package's diagnostics at the prompt's state (``theta_hat = theta*``)."""
    ml = _ml()
    from ..core.diagnostics import compute_diagnostics

    s = EXTRA_STATE
    loop = ml.ClosedLoop.from_spec(b_p=s["b_p"], sign_b=s["sign_b"], disturbance=s["d"])
    z = np.concatenate([s["x"], s["x_m"], loop.theta_star])[None, :]
    diag = compute_diagnostics(z, np.array([s["r"]]), loop, d=np.array([s["d"]]))
    return float(diag.extra_term[0])


def _check_extra(answer):
    value, problem = _as_number(answer, "the extra term")
    if problem:
        return False, problem
    right = disturbance_extra_term()
    if np.isclose(value, right, rtol=1e-3, atol=1e-9):
        return True, (f"b_p sigma_e d = {right:.4g}. It is negative here because b_p < 0 and sigma_e d > 0; "
                      "at other states it is positive. No sign is fixed, and the law cannot cancel it.")
    if np.isclose(value, -right, rtol=1e-3):
        return False, ("the size is right, the sign is not: the term carries b_p itself (here -2), not |b_p|; and e = x - x_m "
                       "(plant minus model), so sigma_e > 0 here")
    if np.isclose(value, right / EXTRA_STATE["b_p"], rtol=1e-3):
        return False, "you left out b_p: the disturbance enters the error equation as b_p b0 d, like the input"
    if np.isclose(value, right / EXTRA_STATE["d"], rtol=1e-3):
        return False, "you left out d: the term is b_p sigma_e d, with d = 0.3 here"
    if np.isclose(value, 8 * right, rtol=1e-3):
        return False, ("you used e_1 = 0.2 where sigma_e = e^T P b0 belongs: sigma_e = e_1 / 8 + 5 e_2 / 32 = 0.025, "
                       "eight times smaller")
    if np.isclose(value, 2 * right, rtol=1e-3):
        return False, "twice too large: 2 b_p belongs to the wrong-sign mixed term, not to the disturbance's term"
    if np.isclose(value, 0.0, atol=1e-9):
        return False, ("the right sign cancels only the mixed term (theta_tilde here is zero anyway); "
                       "the disturbance's term b_p sigma_e d is still there")
    if np.isclose(abs(value), abs(right / (EXTRA_STATE["b_p"] * EXTRA_STATE["d"])), rtol=1e-3):
        return False, "that is sigma_e alone (0.025); the term is b_p sigma_e d: multiply by b_p = -2 and d = 0.3"
    return False, "compute sigma_e = e^T P b0 with e = x - x_m and P b0 = (1/8, 5/32), then multiply by b_p and d"


def solve_disturbance_extra_term():
    P_b0 = ml.ClosedLoop.from_spec().Pb0                 # the lesson's model and Q = I: (1/8, 5/32)
    e = np.array([1.2, 0.0]) - np.array([1.0, 0.0])      # e = x - x_m
    sigma_e = e @ P_b0
    return -2.0 * sigma_e * 0.3                          # b_p sigma_e d, with b_p = -2 itself (not |b_p|)


register(Exercise(
    name="disturbance_extra_term",
    notebook=NOTEBOOK,
    level="recall",
    prompt=("b_p = -2 with s_b = -1, d = 0.3, at x = (1.2, 0), x_m = (1, 0), theta_hat = theta*: "
            "the value of the extra term in V_dot"),
    checker=_check_extra,
    wrong_answers=(0.015, 0.0075, -0.03, 0.0),
    hint="give one number: the extra term b_p sigma_e d at that state",
    solution=solve_disturbance_extra_term,
))


# -- 2. apply: the wind-up rate under saturation ----------------------------------------------------------------
@lru_cache(maxsize=None)
def windup_rate() -> float:
    """Slope of theta_r (1/s) over :data:`WINDUP_WINDOW` in the lesson's example with ``u_max = 0.4``."""
    res = _ml().simulate(u_max=WINDUP_U_MAX, t_final=WINDUP_WINDOW[1])
    window = (res.t >= WINDUP_WINDOW[0]) & (res.t <= WINDUP_WINDOW[1])
    return float(np.polyfit(res.t[window], res.theta[window, -1], 1)[0])


def _check_windup(answer):
    value, problem = _as_number(answer, "the slope of theta_r (1/s)")
    if problem:
        return False, problem
    right = windup_rate()
    if abs(value - right) <= WINDUP_TOLERANCE * abs(right):
        return True, (f"the simulation's slope is {right:.4f} 1/s. The law keeps integrating a constant "
                      "sigma_e = -0.025 that no estimate can remove: the actuator cannot deliver more.")
    if abs(value + right) <= WINDUP_TOLERANCE * abs(right):
        return False, ("the sign is off: sigma_e is negative (the plant sits below the model) and the law has a "
                       "minus sign, theta_r_dot = -s_b Gamma_r r sigma_e")
    if abs(value - right * 8 * 0.8 / 5) <= WINDUP_TOLERANCE * abs(right):
        return False, "that is the slope of theta_x1 (gain 8, regressor x1 = 0.8); theta_r has gain 5 and r = 1"
    if abs(value - right * 8 / 5) <= WINDUP_TOLERANCE * abs(right):
        return False, ("you used the gain 8; theta_r is the last estimate, and its entry of Gamma = diag(8, 8, 5) "
                       "is 5 (the regressor r = 1)")
    if abs(value - right * 8) <= 0.1 * abs(right * 8):
        return False, "you used e_1 where sigma_e = e^T P b0 belongs: sigma_e = e_1 / 8 + 5 e_2 / 32"
    return False, ("at rest under the limit x_1 = b_p u_max / a_1 = 0.8, so e = (-0.2, 0); then "
                   "theta_r_dot = -s_b Gamma_r r sigma_e with sigma_e = e^T P b0")


def solve_windup_rate():
    P_b0 = ml.ClosedLoop.from_spec().Pb0
    sigma_e = np.array([0.8 - 1.0, 0.0]) @ P_b0          # plant held at x1 = 0.8, model at 1
    return -1.0 * 5.0 * 1.0 * sigma_e                    # theta_r_dot = -s_b Gamma_r r sigma_e


register(Exercise(
    name="windup_rate",
    notebook=NOTEBOOK,
    level="apply",
    prompt="with u_max = 0.4 the lesson's loop winds up: the slope of theta_r (1/s) once x_1 has settled at 0.8",
    checker=_check_windup,
    wrong_answers=(-0.125, 0.16, 1.0),
    hint="give one number in 1/s",
    solution=solve_windup_rate,
))


# -- 3. analyse: does a slower actuator allow more adaptation gain? ------------------------------------------
@lru_cache(maxsize=None)
def lag_boundary(tau_a: float = LAG_TAU) -> float:
    """The Gamma scale where the tuned loop with lag ``tau_a`` starts to grow (the package's linearisation)."""
    from ..topics.violations import gain_boundary

    return gain_boundary(tau_a)


def _check_lag(answer):
    value, problem = _as_number(answer, "the Gamma scale at the boundary")
    if problem:
        return False, problem
    if value <= 0:
        return False, "a Gamma scale is positive: it multiplies diag(8, 8, 5)"
    right = lag_boundary()
    if np.isclose(value, 0.8 * LAG_TAU, rtol=0.1):
        return False, (f"you multiplied: along the boundary the product (Gamma scale) x tau_a stays near 0.8, so the "
                       f"scale is 0.8 / tau_a, not 0.8 x tau_a = {0.8 * LAG_TAU:g}")
    if np.isclose(value, 0.8, rtol=0.05):
        return False, ("0.8 is the product (Gamma scale) x tau_a that stayed constant along the boundary, not the "
                       "scale itself: divide it by tau_a = 0.4 s")
    if abs(value - right) <= LAG_TOLERANCE * right:
        return True, (f"the linearisation puts the boundary at a Gamma scale of {right:.2f}. A slower "
                      "actuator allows LESS adaptation gain: the boundary scales roughly like 1/tau_a.")
    at_02 = lag_boundary(0.2)
    if value > right:
        if abs(value - at_02) <= LAG_TOLERANCE * at_02:
            return False, "that is the boundary for tau_a = 0.2 s: the lag's size does matter, look at the map's trend"
        return False, ("too large: a slower actuator lets the adaptation outrun it sooner, so the boundary moves "
                       "DOWN as tau_a grows, not up")
    return False, ("too small: the boundary falls roughly like 1/tau_a, not faster; compare tau_a = 0.1 and 0.2 "
                   "on the map")


def solve_slower_lag_boundary():
    product = 0.8                # Gamma scale x tau_a stayed near 0.8 along the map's boundary
    return product / 0.4         # check: violations.gain_boundary(0.4) is about 2.3


register(Exercise(
    name="slower_lag_boundary",
    notebook=NOTEBOOK,
    level="analyse",
    prompt=("the Gamma scale at which the tuned equilibrium with an actuator lag tau_a = 0.4 s loses local stability "
            "(within 20 %)"),
    checker=_check_lag,
    wrong_answers=(8.4, 4.2, 0.5),
    hint="give one number: a factor of diag(8, 8, 5)",
    solution=solve_slower_lag_boundary,
))


# -- 4. transfer: leakage towards a prior guess instead of towards zero ---------------------------------------------
def _leak_chain_rule(theta_tilde, theta_hat, theta_bar, sigma_l, loop) -> float:
    """``dV/dtheta_hat . (-sigma_l Gamma (theta_hat - theta_bar))`` with the package's V gradient
    ``|b_p| Gamma^-1 theta_tilde``."""
    grad = abs(loop.plant.b_p) * np.linalg.solve(loop.Gamma, theta_tilde)
    return float(grad @ (-sigma_l * loop.Gamma @ (theta_hat - theta_bar)))


def _positional_arity(func) -> int | None:
    """How many positional arguments ``func`` takes (None when it takes any number or cannot be told)."""
    import inspect

    try:
        params = inspect.signature(func).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_POSITIONAL for p in params):
        return None
    return sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in params)


def _check_leak(answer):
    if not callable(answer):
        return False, ("give a function leak(theta_tilde, theta_hat, theta_bar, sigma_l, b_p) that returns the added "
                       "term, e.g. lambda theta_tilde, theta_hat, theta_bar, sigma_l, b_p: ...")
    if _positional_arity(answer) == 4:
        return False, ("your function takes four arguments, like the leak towards zero of section 2b; the leak towards "
                       "a prior also needs theta_bar: leak(theta_tilde, theta_hat, theta_bar, sigma_l, b_p)")
    ml = _ml()
    loop = ml.ClosedLoop.from_spec(b_p=LEAK_B_P, sign_b=-1.0, Gamma=[8.0, 3.0, 5.0])
    rng = np.random.default_rng(12)
    for _ in range(5):
        theta_hat = rng.normal(size=3) * 2
        theta_bar = loop.theta_star + rng.normal(size=3)          # a prior guess, not theta* itself
        theta_tilde = theta_hat - loop.theta_star
        right = _leak_chain_rule(theta_tilde, theta_hat, theta_bar, LEAK_SIGMA, loop)
        try:
            returned = answer(theta_tilde, theta_hat, theta_bar, LEAK_SIGMA, LEAK_B_P)
        except Exception as exc:  # a reader's function may fail in any way: say so in words
            said = str(exc).strip() or "no message"
            return False, (f"your function stopped with an error when called as leak(theta_tilde, theta_hat, "
                           f"theta_bar, sigma_l, b_p) with three three-vectors and two numbers ({said}); it must take "
                           "those five arguments and return one number")
        got, problem = _as_number(returned, "the term")
        if problem:
            return False, problem
        if not np.isclose(got, right, rtol=1e-6, atol=1e-12):
            scale = -LEAK_SIGMA * abs(LEAK_B_P)
            if np.isclose(got, -right, rtol=1e-6):
                return False, ("the sign is off: either the leakage's minus sign got lost, or you wrote b_p where V "
                               "has |b_p| (the check uses b_p = -2, where the two differ)")
            if np.isclose(got, right / abs(LEAK_B_P), rtol=1e-6):
                return False, ("you left out |b_p|: the estimates' part of V is |b_p|/2 theta_tilde' Gamma^-1 "
                               "theta_tilde, so its gradient carries |b_p| (the check uses b_p = -2)")
            if np.isclose(got, scale * theta_tilde @ theta_hat, rtol=1e-6):
                return False, ("that is section 2b's term, the leak towards zero; this leak pulls towards theta_bar, "
                               "so the second factor is theta_hat - theta_bar")
            if np.isclose(got, scale * theta_tilde @ theta_tilde, rtol=1e-6):
                return False, ("that holds only for theta_bar = theta*, where theta_hat - theta_bar = theta_tilde; the "
                               "check uses a prior that is not theta*: keep theta_hat - theta_bar")
            if np.isclose(got, scale * theta_tilde @ (theta_hat + theta_bar), rtol=1e-6):
                return False, ("the leak pulls theta_hat towards theta_bar, so it acts on theta_hat - theta_bar, "
                               "not theta_hat + theta_bar")
            if np.isclose(got, scale * (theta_hat - theta_bar) @ (theta_hat - theta_bar), rtol=1e-6):
                return False, ("V measures theta_tilde = theta_hat - theta*, so one factor is theta_tilde; the other, "
                               "from the law, is theta_hat - theta_bar")
            return False, (f"at theta_hat = {np.round(theta_hat, 3)}, theta_bar = {np.round(theta_bar, 3)} the term "
                           f"is {right:.4g}, you gave {got:.4g}; differentiate |b_p|/2 theta_tilde' Gamma^-1 "
                           "theta_tilde along -sigma_l Gamma (theta_hat - theta_bar)")
    return True, ("-sigma_l |b_p| theta_tilde' (theta_hat - theta_bar); Gamma cancels as in section 2b. With "
                  "theta_hat - theta_bar = theta_tilde + (theta* - theta_bar) it is at most -sigma_l |b_p| "
                  "|theta_tilde| (|theta_tilde| - |theta* - theta_bar|): the closer the prior, the smaller the region "
                  "where V_dot <= 0 is lost")


def solve_leakage_term():
    # dV/dtheta_hat = |b_p| Gamma^-1 theta_tilde, along -sigma_l Gamma (theta_hat - theta_bar): Gamma^-1 Gamma cancels
    def leak(theta_tilde, theta_hat, theta_bar, sigma_l, b_p):
        return -sigma_l * abs(b_p) * theta_tilde @ (theta_hat - theta_bar)

    return leak


register(Exercise(
    name="leakage_term",
    notebook=NOTEBOOK,
    level="transfer",
    prompt=("with leakage towards a prior guess theta_bar, theta_hat_dot = -s_b Gamma omega sigma_e - sigma_l Gamma "
            "(theta_hat - theta_bar): the term it adds to V_dot, as a function "
            "leak(theta_tilde, theta_hat, theta_bar, sigma_l, b_p)"),
    checker=_check_leak,
    wrong_answers=(
        lambda theta_tilde, theta_hat, theta_bar, sigma_l, b_p: sigma_l * abs(b_p) * theta_tilde @ (theta_hat - theta_bar),
        lambda theta_tilde, theta_hat, theta_bar, sigma_l, b_p: -sigma_l * b_p * theta_tilde @ (theta_hat - theta_bar),
        lambda theta_tilde, theta_hat, theta_bar, sigma_l, b_p: -sigma_l * abs(b_p) * theta_tilde @ theta_hat,
        lambda theta_tilde, theta_hat, theta_bar, sigma_l, b_p: -sigma_l * abs(b_p) * theta_tilde @ theta_tilde,
        lambda theta_tilde, theta_hat, sigma_l, b_p: -sigma_l * abs(b_p) * theta_tilde @ theta_hat,
        -0.1,
    ),
    hint="give a function of (theta_tilde, theta_hat, theta_bar, sigma_l, b_p) returning one number",
    solution=solve_leakage_term,
))
