"""Exercises of ``10_admissible_set``: the force error ``phi = b_p theta_tilde``, the product ``|b_p| g``, the error
bound that ``V(t) <= V(0)`` gives, and how to move a run to another gain of the set.

Every checker compares with numbers the package computes (simulations, ``theta*``, ``P``), never with a
hard-coded result. Each exercise's worked solution is a function of this module (``solve_<name>``), shown only on
request by ``ml.exercises.solution(name)``. ``g`` is the Gamma scale (``Gamma = g diag(8, 8, 5)``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import Exercise, answer_number as _as_number, answer_vector as _as_vector, register

import mrac_lesson as ml  # the worked solutions call the package as a reader's notebook does

NOTEBOOK = "10_admissible_set"

# -- settings the prompts name (the checkers recompute everything from them) ------------------------------------
FORCE_B_P = 0.5                      # the gain of exercise 1
EQUIVALENT_FROM = (0.5, 4.0)         # (b_p, g) of the run to reproduce in exercise 2
EQUIVALENT_TO_B_P = 2.0              # the gain at which exercise 2 asks for g
TRANSFER_FROM = (2.0, 1.0, (0.3, -0.2, 0.5))   # (b_p, g, theta0) of exercise 4
TRANSFER_TO = (0.5, 4.0)             # (b_p, g) at which exercise 4 asks for theta0
SAME_RUN_TOL = 1e-9                  # largest |e difference| (state units) for "the same run"


def _ml():
    import mrac_lesson

    return mrac_lesson


def _gamma(g):
    return g * np.asarray(_ml().LESSON_EXAMPLE.Gamma_matrix)


@lru_cache(maxsize=None)
def _error_of(b_p: float, g: float, theta0: tuple = (0.0, 0.0, 0.0)) -> np.ndarray:
    """``e(t)`` of the lesson's example with ``b_p``, ``Gamma = g diag(8, 8, 5)`` and ``theta0`` (package run)."""
    res = _ml().simulate(b_p=b_p, Gamma=_gamma(g), theta0=list(theta0))
    return np.array(res.e) if res.success else np.full((1, 2), np.nan)


# -- 1. recall: the force error at t = 0 ------------------------------------------------------------------------
def force_error_start(b_p: float = FORCE_B_P) -> np.ndarray:
    """``phi(0) = b_p (theta_hat(0) - theta*)`` for the lesson's example with this ``b_p`` and ``theta_hat(0) = 0``."""
    loop = _ml().ClosedLoop.from_spec(b_p=b_p)
    return b_p * (np.zeros(3) - np.asarray(loop.theta_star))


def _check_force_error(answer):
    value, problem = _as_vector(answer, 3, "phi(0)")
    if problem:
        return False, problem
    right = force_error_start()
    theta_star = np.asarray(_ml().ClosedLoop.from_spec(b_p=FORCE_B_P).theta_star)
    if np.allclose(value, right, rtol=1e-6, atol=1e-9):
        return True, (f"phi(0) = -b_p theta* = {np.round(right, 6).tolist()}: -(a_p - a_m, b_m), the same for "
                      "every b_p. That is why e(t) depends on b_p only through |b_p| Gamma.")
    if np.allclose(value, -right, rtol=1e-6, atol=1e-9):
        return False, ("the sizes are right but every sign is flipped: theta_tilde = theta_hat - theta*, and theta_hat(0) = 0, so "
                       "phi(0) = -b_p theta*.")
    if np.allclose(value, -theta_star, rtol=1e-6, atol=1e-9):
        return False, ("that is theta_tilde(0) = -theta*; phi multiplies it by b_p = "
                       f"{FORCE_B_P:g}.")
    if np.allclose(value, 0.0, atol=1e-12):
        return False, "theta_hat(0) is 0, but theta_tilde(0) = theta_hat(0) - theta* is not: theta* is not 0."
    if np.allclose(value, theta_star, rtol=1e-6, atol=1e-9):
        return False, (f"that is theta* itself (at b_p = {FORCE_B_P:g}). phi(0) = b_p theta_tilde(0) with "
                       "theta_tilde(0) = theta_hat(0) - theta* = -theta*: change the sign and multiply by b_p.")
    lesson_star = np.asarray(_ml().ClosedLoop.from_spec().theta_star)
    if np.allclose(value, -lesson_star, rtol=1e-6, atol=1e-9):
        return False, (f"that is theta_tilde(0) = -theta* of the lesson's b_p = 2, without the factor b_p. theta* "
                       f"changes with b_p: recompute it at b_p = {FORCE_B_P:g}, then multiply by b_p.")
    if np.allclose(value, -FORCE_B_P * lesson_star, rtol=1e-6, atol=1e-9):
        return False, (f"you multiplied by b_p = {FORCE_B_P:g} but used theta* of the lesson's b_p = 2; theta* changes "
                       f"with b_p: recompute it at b_p = {FORCE_B_P:g}.")
    if np.allclose(np.abs(value), np.abs(right), rtol=1e-6, atol=1e-9):
        wrong = [name for name, v, r in zip(("phi_x1", "phi_x2", "phi_r"), value, right) if np.sign(v) != np.sign(r)]
        return False, (f"the sizes are right, the sign of {', '.join(wrong)} is not: phi(0) = -b_p theta* = "
                       "-(a_p - a_m, b_m), so every component has the sign opposite to theta*.")
    return False, (f"not phi(0). Compute theta* = ((a_p - a_m) / b_p, b_m / b_p) for b_p = {FORCE_B_P:g}, then "
                   "phi(0) = b_p (0 - theta*).")


def solve_force_error_start():
    loop = ml.ClosedLoop.from_spec(b_p=0.5)         # the lesson's example with b_p = 0.5
    theta_tilde0 = np.zeros(3) - loop.theta_star     # theta_tilde(0) = theta_hat(0) - theta*, theta_hat(0) = 0
    return 0.5 * theta_tilde0                        # phi(0) = b_p theta_tilde(0)


register(Exercise(
    name="force_error_start", notebook=NOTEBOOK, level="recall",
    prompt=(f"The lesson's example with b_p = {FORCE_B_P:g} (theta_hat(0) = 0). Give phi(0) = b_p theta_tilde(0), "
            "three numbers."),
    checker=_check_force_error,
    wrong_answers=((6.0, 5.6, -8.0), (-3.0, -2.8, 4.0), (0.0, 0.0, 0.0)),
    hint="three numbers, e.g. answer = [1.0, 2.0, 3.0]",
    solution=solve_force_error_start,
))


# -- 2. apply: the Gamma scale that gives the same run at another gain ------------------------------------------
def _check_equivalent_scale(answer):
    value, problem = _as_number(answer, "the Gamma scale g")
    if problem:
        return False, problem
    if value <= 0:
        return False, "Gamma must stay positive definite: give a positive scale g."
    b_from, g_from = EQUIVALENT_FROM
    target = _error_of(b_from, g_from)
    mine = _error_of(EQUIVALENT_TO_B_P, value)
    if mine.shape != target.shape or not np.all(np.isfinite(mine)):
        return False, (f"with g = {value:g} the run at b_p = {EQUIVALENT_TO_B_P:g} does not finish its 20 s (adaptation "
                       "that fast outruns the simulation's step): the g you need is far smaller. Which combination of "
                       "b_p and g does e(t) depend on?")
    if np.max(np.abs(mine - target)) <= SAME_RUN_TOL:
        return True, (f"with g = {value:g} at b_p = {EQUIVALENT_TO_B_P:g}, |b_p| g = {EQUIVALENT_TO_B_P * value:g} "
                      f"= {b_from:g}·{g_from:g}: the simulated e(t) is the same at every sample.")
    product = b_from * g_from
    if np.isclose(value, product) and not np.isclose(product, g_from):
        return False, (f"{value:g} is the product |b_p| g = {b_from:g}·{g_from:g} itself. The scale g at "
                       f"b_p = {EQUIVALENT_TO_B_P:g} must give that product: divide it by {EQUIVALENT_TO_B_P:g}.")
    if np.isclose(value, g_from):
        return False, (f"the same g gives |b_p| g = {EQUIVALENT_TO_B_P * value:g}, not {product:g}: the larger "
                       "gain adapts faster. Keep the product, not g.")
    if np.isclose(value, g_from * EQUIVALENT_TO_B_P / b_from):
        return False, ("upside down: you scaled g up with the gain. To keep |b_p| g fixed, a larger b_p needs a "
                       "smaller g.")
    return False, (f"the runs differ (the simulated e(t) are up to {np.max(np.abs(mine - target)):.2g} apart). "
                   "Which combination of b_p and g does e(t) depend on?")


def solve_equivalent_gamma_scale():
    product = 0.5 * 4.0          # e(t) depends on b_p and g only through |b_p| g
    return product / 2.0         # the g that gives b_p = 2 the same product


register(Exercise(
    name="equivalent_gamma_scale", notebook=NOTEBOOK, level="apply",
    prompt=(f"The lesson's example with b_p = {EQUIVALENT_FROM[0]:g} and Gamma scale g = {EQUIVALENT_FROM[1]:g}. Give "
            f"the scale g at b_p = {EQUIVALENT_TO_B_P:g} that gives the same tracking error e(t)."),
    checker=_check_equivalent_scale,
    wrong_answers=(4.0, 16.0),
    hint="one positive number, e.g. answer = 2.0",
    solution=solve_equivalent_gamma_scale,
))


# -- 3. analyse: the bound on the error from V(0) --------------------------------------------------------------
def error_bound_parts():
    """``(V0, V0_error_part, lambda_min(P), lambda_max(P))`` for the lesson's example (package numbers)."""
    from ..core.diagnostics import compute_diagnostics

    ml = _ml()
    loop = ml.ClosedLoop.from_spec()
    z0 = ml.LESSON_EXAMPLE.initial_state()
    V0 = float(compute_diagnostics(z0[None, :], np.array([1.0]), loop).V[0])
    e0 = z0[:2] - z0[2:4]
    eig = np.linalg.eigvalsh(loop.P)
    return V0, float(0.5 * e0 @ loop.P @ e0), float(eig[0]), float(eig[-1])


def _check_error_bound(answer):
    value, problem = _as_number(answer, "the bound on ||e(t)||")
    if problem:
        return False, problem
    V0, V0_e, lo, hi = error_bound_parts()
    right = np.sqrt(2 * V0 / lo)
    loop = _ml().ClosedLoop.from_spec()
    b_p, tt0 = abs(loop.plant.b_p), -np.asarray(loop.theta_star)
    V0_no_b = V0_e + (V0 - V0_e) / b_p                         # the factor |b_p| of the parameter part left out
    V0_gamma = V0_e + 0.5 * b_p * tt0 @ np.asarray(loop.Gamma) @ tt0   # Gamma where Gamma^-1 belongs
    if np.isclose(value, right, rtol=0.01):
        peak = float(np.max(np.linalg.norm(_ml().simulate().e, axis=1)))
        return True, (f"sqrt(2 V(0) / lambda_min(P)) = {right:.4g}; the simulated run's largest ||e|| is {peak:.3g}, "
                      "below it, as the proof promises.")
    if np.isclose(value, np.sqrt(2 * V0 / hi), rtol=0.01):
        return False, ("you used the largest eigenvalue of P. e'Pe >= lambda_min(P) ||e||^2 is the inequality that "
                       "bounds ||e|| from above.")
    if np.isclose(value, np.sqrt(V0 / lo), rtol=0.01):
        return False, "a factor sqrt(2) is missing: V contains 1/2 e'Pe, so ||e||^2 <= 2 V / lambda_min(P)."
    if np.isclose(value, np.sqrt(2 * V0_e / lo), rtol=0.01):
        return False, ("you kept only the error part of V(0). V(0) also holds 1/2 |b_p| theta_tilde'Gamma^-1 "
                       "theta_tilde, and that energy can move into e.")
    if np.isclose(value, 2 * V0 / lo, rtol=0.01):
        return False, ("that is the bound on ||e||^2: 2 V(0) / lambda_min(P) bounds the square of the norm; take the "
                       "square root.")
    if np.isclose(value, np.sqrt(2 * V0_no_b / lo), rtol=0.01):
        return False, ("the parameter part of V(0) is 1/2 |b_p| theta_tilde'Gamma^-1 theta_tilde: the factor "
                       "|b_p| = 2 is missing.")
    if np.isclose(value, np.sqrt(2 * V0_gamma / lo), rtol=0.01):
        return False, ("you used Gamma where its inverse belongs: the parameter part of V is 1/2 |b_p| theta_tilde' "
                       "Gamma^-1 theta_tilde (a large adaptation gain stores little energy).")
    if np.isclose(value, np.linalg.norm([0.7, -0.4]), rtol=0.01):
        return False, "||e(0)|| is not a bound: e may grow above its start while V falls (energy moves from theta_tilde)."
    peak = float(np.max(np.linalg.norm(_ml().simulate().e, axis=1)))
    if np.isclose(value, peak, rtol=0.03):
        return False, (f"{peak:.3g} is the simulated run's own largest ||e||. The exercise asks for the bound known "
                       "before any run, from V(0) alone: the run must stay below it.")
    return False, (f"not the bound. V(0) = 1/2 e0'P e0 + 1/2 |b_p| theta*'Gamma^-1 theta* (theta_hat(0) = 0), then "
                   "||e(t)||^2 <= 2 V(t) / lambda_min(P) <= 2 V(0) / lambda_min(P).")


def solve_error_bound_from_V0():
    loop = ml.ClosedLoop.from_spec()                           # the lesson's example
    e0 = np.array([0.7, -0.4]) - np.zeros(2)                    # e(0) = x(0) - x_m(0)
    theta_tilde0 = np.zeros(3) - loop.theta_star                # theta_hat(0) = 0
    V0 = 0.5 * e0 @ loop.P @ e0 + 0.5 * abs(loop.plant.b_p) * theta_tilde0 @ np.linalg.solve(loop.Gamma, theta_tilde0)
    return np.sqrt(2 * V0 / np.linalg.eigvalsh(loop.P)[0])      # lambda_min(P) ||e||^2 <= e'Pe <= 2 V <= 2 V(0)


register(Exercise(
    name="error_bound_from_V0", notebook=NOTEBOOK, level="analyse",
    prompt=("For the lesson's example (x0 = (0.7, -0.4), x_m(0) = 0, theta_hat(0) = 0, Gamma = diag(8, 8, 5), "
            "P of notebook 3), give the largest ||e(t)|| the inequality V(t) <= V(0) allows."),
    checker=_check_error_bound,
    # lambda_max(P) instead of lambda_min, no factor 2, the error part of V(0) only, ||e(0)||
    wrong_answers=(1.664, 3.354, 1.899, 0.806),
    hint="one number (state units), e.g. answer = 2.5",
    solution=solve_error_bound_from_V0,
))


# -- 4. transfer: the initial estimate that moves a run to another gain ----------------------------------------
def _check_equivalent_theta0(answer):
    value, problem = _as_vector(answer, 3, "theta0")
    if problem:
        return False, problem
    b_from, g_from, theta_from = TRANSFER_FROM
    b_to, g_to = TRANSFER_TO
    target = _error_of(b_from, g_from, tuple(theta_from))
    mine = _error_of(b_to, g_to, tuple(float(v) for v in value))
    if mine.shape == target.shape and np.max(np.abs(mine - target)) <= SAME_RUN_TOL:
        return True, (f"theta0' = (b_p / b_p') theta0 = {np.round(value, 6).tolist()}: the same phi(0) = b_p theta0 - "
                      "b_p theta*, and the simulated e(t) agree at every sample.")
    theta_from = np.asarray(theta_from)
    star_from = np.asarray(_ml().ClosedLoop.from_spec(b_p=b_from).theta_star)
    star_to = np.asarray(_ml().ClosedLoop.from_spec(b_p=b_to).theta_star)
    if np.allclose(value, theta_from - star_from + star_to):
        return False, ("you kept theta_tilde(0) equal. What e(t) sees is phi(0) = b_p theta_tilde(0): keep "
                       "b_p theta_hat(0) - b_p theta* equal instead (b_p theta* is the same at both gains).")
    if np.allclose(value, theta_from):
        return False, ("the same theta0 gives a different phi(0) = b_p (theta0 - theta*): b_p theta* is the same for "
                       "both gains, b_p theta0 is not.")
    if np.allclose(value, theta_from * b_to / b_from):
        return False, "upside down: phi(0) keeps b_p theta0 fixed, so theta0' = (b_p / b_p') theta0."
    return False, (f"the runs differ (up to {np.nanmax(np.abs(mine - target)):.2g} apart). Write phi(0) = b_p theta0 "
                   "- b_p theta* and note that b_p theta* = (a_p - a_m, b_m) does not depend on b_p.")


def solve_equivalent_initial_estimate():
    theta0 = np.array([0.3, -0.2, 0.5])     # the run at b_p = 2, g = 1: the product is already 0.5 * 4 = 2 * 1
    # phi(0) = b_p theta0 - b_p theta*, and b_p theta* is the same at both gains: keep b_p theta0 equal
    return (2.0 / 0.5) * theta0


register(Exercise(
    name="equivalent_initial_estimate", notebook=NOTEBOOK, level="transfer",
    prompt=(f"A run of the lesson's example with b_p = {TRANSFER_FROM[0]:g}, g = {TRANSFER_FROM[1]:g} and "
            f"theta_hat(0) = {TRANSFER_FROM[2]}. Give theta_hat(0) for b_p = {TRANSFER_TO[0]:g}, g = {TRANSFER_TO[1]:g} "
            "that gives the same e(t)."),
    checker=_check_equivalent_theta0,
    wrong_answers=((0.3, -0.2, 0.5), (0.075, -0.05, 0.125)),
    hint="three numbers, e.g. answer = [0.1, 0.2, 0.3]",
    solution=solve_equivalent_initial_estimate,
))
