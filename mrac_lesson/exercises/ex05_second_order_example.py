"""Exercises of ``05_second_order_example``: reading the CSV, the steady-state combination
``theta_x1 + theta_r``, RK4's step limit for a larger ``Gamma``, and the design of a new example.

Every checker compares with numbers the package computes (a simulation, the
matching equations, the Lyapunov equation), never with a hard-coded result.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import Exercise, register
from .ex04_wrong_sign import _as_number, _as_vector

NOTEBOOK = "05_second_order_example"

STEP_LIMIT_GAMMA = (80.0, 80.0, 50.0)      # ten times the lesson's diag(8, 8, 5)
STEP_LIMIT_BAND = (0.4, 0.6)               # accepted h*rho at the answer's dt: within 20 % of the limit 0.5
#: The new example of the transfer exercise (a_p, b_p, a_m, b_m); a_p = (a_1, a_2), last row of A is -a.
NEW_EXAMPLE = {"a_p": (0.5, -1.0), "b_p": -2.0, "a_m": (2.0, 3.0), "b_m": 2.0}


def _ml():
    import mrac_lesson

    return mrac_lesson


# -- 1. recall: the final estimate in the CSV ------------------------------------------------------------------
@lru_cache(maxsize=None)
def lesson_run():
    return _ml().simulate()


def _final_row(res):
    """The last CSV row of ``res`` in the common column order."""
    return np.concatenate([[res.t[-1]], res.x[-1], res.xm[-1], res.e[-1], res.theta[-1], [res.u[-1]]])


CSV_ATOL = 5e-5                            # the task asks for 4 decimals or more


def _check_csv_estimate(answer):
    res = lesson_run()
    given, problem = _as_vector(answer, res.n + 1, "the final estimate")
    if problem:
        return False, problem
    right = res.final_theta
    if np.allclose(given, right, atol=CSV_ATOL):
        return True, (f"theta_hat(20) = ({', '.join(f'{v:.8f}' for v in right)}): columns theta_x1, theta_x2, "
                      "theta_r of the last row.")
    if np.allclose(given, res.theta_star, atol=CSV_ATOL):
        return False, ("those are the matching values theta*, not the estimates: the CSV's estimates do not reach "
                       "theta* (a step command pins only theta_x1 + theta_r).")
    if np.allclose(given, res.theta[0], atol=CSV_ATOL):
        return False, "that is the first row (theta_hat(0) = 0); the final estimate is in the LAST row."
    if np.allclose(np.sort(given), np.sort(right), atol=CSV_ATOL):
        return False, "right numbers, wrong order: give (theta_x1, theta_x2, theta_r) as the columns are named."
    row = _final_row(res)
    names = _ml().csv_columns(res.n)
    for k in range(len(row) - res.n):
        if np.allclose(given, row[k:k + res.n + 1], atol=CSV_ATOL):
            return False, (f"those are the columns {', '.join(names[k:k + res.n + 1])}; the estimates are the columns "
                           "theta_x1, theta_x2, theta_r.")
    return False, ("not the last row's theta_x1, theta_x2, theta_r (to 4 decimals or more); print csv_lines[-1] "
                   "and read its fields 7, 8, 9 counting from 0 (field 0 is t).")


register(Exercise(
    name="csv_final_estimate", notebook=NOTEBOOK, level="recall",
    prompt=("Read the final estimate (theta_x1, theta_x2, theta_r) off the last row of the CSV written above, to 4 "
            "decimals or more: fields 7, 8, 9 counting from 0."),
    checker=_check_csv_estimate,
    wrong_answers=((-1.5, -1.4, 2.0), (0.0, 0.0, 0.0), (0.38924899, -0.47507955, 0.11074689)),
    hint="three numbers, e.g. answer = [0.1, -0.2, 0.3]; fields 7, 8, 9 of the last row, counting from 0 (field 0 is t)",
))


# -- 2. apply: theta_x1 + theta_r at steady state --------------------------------------------------------------
@lru_cache(maxsize=None)
def steady_state_sum() -> float:
    """The control that holds the plant at the model's steady state for r = 1, from the loop's matrices.

    At rest ``A_p x + b_p b0 u = 0`` with ``x = x_m(inf) = -A_m^-1 b_m b0``; for the lesson ``x = (1, 0)``, so
    ``u = theta_x1 x_1 + theta_x2 x_2 + theta_r r = theta_x1 + theta_r``.
    """
    loop = _ml().ClosedLoop.from_spec()
    n = loop.order
    b0 = np.eye(n)[-1]
    x_ss = -np.linalg.solve(loop.model.A_m, loop.model.b_m * b0)
    if not np.allclose(x_ss, np.eye(n)[0]):  # the exercise's reduction u = theta_x1 + theta_r needs x = (1, 0)
        raise RuntimeError(f"the model's steady state is {x_ss}, not (1, 0)")
    return float(-(loop.plant.A_p @ x_ss)[-1] / loop.plant.b_p)


def _check_steady_sum(answer):
    value, problem = _as_number(answer, "theta_x1 + theta_r")
    if problem:
        return False, problem
    right = steady_state_sum()
    if np.isclose(value, right, atol=1e-3):
        return True, (f"at rest x = x_m = (1, 0) and the plant's last row needs -x_1 + b_p u = 0, so u = x_1 / b_p = "
                      f"{right:g} = theta_x1·1 + theta_x2·0 + theta_r·1. Both theta* and the final estimate "
                      "satisfy it.")
    if np.isclose(value, 2 * right, atol=1e-3):
        return False, "you forgot to divide by b_p: the plant receives b_p·u, so u itself is x_1 / b_p."
    if np.isclose(value, -right, atol=1e-3):
        return False, ("wrong sign: at rest the plant's last row is -1·x_1 - 1.2·x_2 + b_p u = 0, so u = +x_1 / b_p "
                       "pushes against the spring term.")
    if np.isclose(value, 2.0, atol=1e-3):
        return False, ("that is theta_r* = b_m / b_p alone; the estimates do not reach theta*, and theta_x1 + theta_r "
                       "is what the step pins. Use the control law at rest.")
    return False, ("not the pinned combination. At steady state x = (1, 0) and r = 1: what u holds the plant still, "
                   "and what is u = theta_hat' omega there?")


register(Exercise(
    name="steady_state_sum", notebook=NOTEBOOK, level="apply",
    prompt=("With the unit step, at steady state x = x_m = (1, 0). From the plant and the control law u = "
            "theta_hat' omega, what must theta_x1 + theta_r equal?"),
    checker=_check_steady_sum,
    wrong_answers=(1.0, 2.0, -0.5),
    hint="one number, e.g. answer = 0.3",
))


# -- 3. analyse: RK4's step limit for a tenfold-larger Gamma ---------------------------------------------------
@lru_cache(maxsize=None)
def step_limit_run(dt: float):
    """The lesson's example with :data:`STEP_LIMIT_GAMMA` and RK4 step ``dt``."""
    return _ml().simulate(Gamma=STEP_LIMIT_GAMMA, dt=dt)


def step_limit() -> float:
    """The dt at which ``h rho`` reaches the RK4 trust limit, scaled from a run at the lesson's dt."""
    from ..core.simulation import H_RHO_LIMIT

    base = step_limit_run(0.002)
    return 0.002 * H_RHO_LIMIT / base.h_rho


def _check_step_limit(answer):
    value, problem = _as_number(answer, "the step dt in seconds")
    if problem:
        return False, problem
    if value <= 0:
        return False, "a time step is positive"
    if value > 2.0:
        return False, f"dt = {value:g} s is more than a tenth of the 20 s run; look for a dt of a few hundredths"
    res = step_limit_run(round(value, 6))
    lo, hi = STEP_LIMIT_BAND
    where = f"at dt = {value:g} s RK4 measures h·rho = {res.h_rho:.3g} (status {res.status})"
    if lo <= res.h_rho <= hi:
        return True, (f"{where}: right at the limit h·rho = 0.5, which RK4 reaches near dt = {step_limit():.3g} s. "
                      "Ten times Gamma does not mean a step ten times smaller: the loop's fastest rate grows "
                      "more slowly.")
    if res.h_rho < lo:
        return False, (f"{where}: still trustworthy, with room to spare. The question is where it STOPS being "
                       "trustworthy (h·rho = 0.5); try larger steps and watch res.status and res.h_rho.")
    return False, (f"{where}: past the limit 0.5, RK4 no longer vouches for its numbers"
                   f"{' (status 2)' if res.status == 2 else ''}. Try smaller steps.")


register(Exercise(
    name="rk4_step_limit", notebook=NOTEBOOK, level="analyse",
    prompt=("Make Gamma ten times larger, diag(80, 80, 50). Find the RK4 step dt (in s) at which the run stops being "
            "trustworthy, i.e. h·rho reaches 0.5 (res.status turns 2); within 20 %."),
    checker=_check_step_limit,
    wrong_answers=(0.002, 0.0122, 0.12),
    hint="one step in seconds, e.g. answer = 0.01",
))


# -- 4. transfer: theta* and P of a new second-order example ---------------------------------------------------
@lru_cache(maxsize=None)
def new_example_design():
    """``(theta*, P)`` of :data:`NEW_EXAMPLE` from the package's matching equations and Lyapunov solver."""
    ml = _ml()
    A_p, A_m = ml.companion_matrix(NEW_EXAMPLE["a_p"]), ml.companion_matrix(NEW_EXAMPLE["a_m"])
    theta = ml.matching_parameters(A_p, NEW_EXAMPLE["b_p"], A_m, NEW_EXAMPLE["b_m"])
    return np.asarray(theta, dtype=float), np.asarray(ml.lyapunov_matrix(A_m), dtype=float)


def _split_design(answer):
    if isinstance(answer, dict):
        missing = {"theta_star", "P"} - set(answer)
        if missing:
            raise ValueError(f"the dict needs the keys 'theta_star' and 'P' (missing {sorted(missing)})")
        return answer["theta_star"], answer["P"]
    if isinstance(answer, (tuple, list)) and len(answer) == 2:
        return answer
    raise ValueError("give (theta_star, P): a pair of a 3-vector and a 2x2 matrix")


def _check_theta(theta, right):
    if np.allclose(theta, right, atol=1e-6):
        return None
    b_p = NEW_EXAMPLE["b_p"]
    if np.allclose(theta, -right, atol=1e-6):
        return f"theta* has the wrong sign throughout: you divided by |b_p|; b_p = {b_p:g} is negative."
    if np.allclose(theta[:-1], -right[:-1], atol=1e-6) and np.isclose(theta[-1], right[-1], atol=1e-6):
        return ("theta_r* is right, theta_x* has the wrong sign: the last row of A_p + b_p b0 theta_x*' = A_m gives "
                "theta_xi* = (a_i - a_mi) / b_p.")
    if np.isclose(theta[-1], right[-1], atol=1e-6):
        return "theta_r* is right; theta_x* is not: match the last rows, -a_i + b_p theta_xi* = -a_mi."
    return "theta* is not right: solve A_p + b_p b0 theta_x*' = A_m (last row) and b_p theta_r* = b_m."


def _check_P(P, right):
    if P.shape != right.shape:
        return f"P must be {right.shape[0]}x{right.shape[1]}; you gave shape {P.shape}"
    if np.allclose(P, right, atol=1e-6):
        return None
    if not np.allclose(P, P.T, atol=1e-9):
        return "P must be symmetric (p12 = p21)"
    ml = _ml()
    A_m = ml.companion_matrix(NEW_EXAMPLE["a_m"])
    if np.allclose(A_m @ P + P @ A_m.T, -np.eye(len(P)), atol=1e-6):
        return "that P solves A_m P + P A_m' = -I; the proof needs A_m' P + P A_m = -Q (the transpose comes first)."
    if np.allclose(P, ml.lyapunov_matrix(ml.companion_matrix((4.0, 4.0))), atol=1e-6):
        return "that is the lesson's P; solve the Lyapunov equation for the NEW A_m."
    if np.allclose(np.diag(P), np.diag(right), atol=1e-6):
        return "the diagonal is right; check p12 (entry (1,1) of A_m' P + P A_m = -I gives it)."
    residual = A_m.T @ P + P @ A_m + np.eye(len(P))
    return f"P does not solve A_m' P + P A_m = -I (the residual's largest entry is {np.max(np.abs(residual)):.3g})."


def _check_design(answer):
    theta_right, P_right = new_example_design()
    try:
        theta_answer, P_answer = _split_design(answer)
    except (TypeError, ValueError) as exc:
        return False, str(exc)
    theta, problem = _as_vector(theta_answer, len(theta_right), "theta*")
    if problem:
        return False, problem
    try:
        P = np.atleast_2d(np.asarray(P_answer, dtype=float))
    except (TypeError, ValueError):
        return False, f"give P as a 2x2 matrix of numbers, e.g. [[1, 0], [0, 1]]; could not read {P_answer!r}"
    problems = [p for p in (_check_theta(theta, theta_right), _check_P(P, P_right)) if p]
    if not problems:
        return True, (f"theta* = ({', '.join(f'{v:g}' for v in theta_right)}) and P = "
                      f"{np.array2string(P_right, separator=', ')}: the same two equations as the lesson's example.")
    verdicts = []
    if not _check_theta(theta, theta_right):
        verdicts.append("theta* is right")
    if not _check_P(P, P_right):
        verdicts.append("P is right")
    return False, "; ".join(verdicts + [p.rstrip(".") for p in problems]) + "."


register(Exercise(
    name="new_example_design", notebook=NOTEBOOK, level="transfer",
    prompt=("New example: a_p = (0.5, -1) (A_p's last row is [-0.5, 1]), b_p = -2, a_m = (2, 3), b_m = 2, Q = I. "
            "Give (theta_star, P)."),
    checker=_check_design,
    wrong_answers=(((-0.75, -2.0, 1.0), ((1.25, 0.25), (0.25, 0.25))),
                   ((0.75, 2.0, -1.0), ((9 / 8, 1 / 8), (1 / 8, 5 / 32))),
                   ((0.75, 2.0, -1.0), ((1.0, -0.5), (-0.5, 0.5)))),
    hint="a pair, e.g. answer = ([1, 2, 3], [[1, 0], [0, 1]])",
))
