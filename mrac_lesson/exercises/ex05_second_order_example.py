"""Exercises of ``05_second_order_example``: reading the CSV, the steady-state combination
``theta_x1 + theta_r``, that combination under a larger step, and the design of a new example.

Every checker compares with numbers the package computes (a simulation, the
matching equations, the Lyapunov equation), never with a hard-coded result.
Each exercise's worked solution is a function of this module (``solve_<name>``),
shown only on request by ``ml.exercises.solution(name)``. (RK4's step limit,
once exercise 3 here, is an exercise of ``09_five_environments`` now.)
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import Exercise, answer_number, answer_vector, register

import mrac_lesson as ml  # the worked solutions call the package as a reader's notebook does

NOTEBOOK = "05_second_order_example"

#: The step of the analyse exercise: the lesson's command made this many times larger.
LARGER_STEP = 2.0
#: The new example of the transfer exercise (a_p, b_p, a_m, b_m); a_p = (a_1, a_2), last row of A is -a.
NEW_EXAMPLE = {"a_p": (0.5, -1.0), "b_p": -2.0, "a_m": (2.0, 3.0), "b_m": 2.0}


def _ml():
    return ml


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
    given, problem = answer_vector(answer, res.n + 1, "the final estimate")
    if problem:
        return False, problem
    right = res.final_theta
    if np.allclose(given, right, atol=CSV_ATOL):
        return True, (f"the final estimate is theta_hat(20) = ({', '.join(f'{v:.8f}' for v in right)}): columns "
                      "theta_x1, theta_x2, theta_r of the last row.")
    if np.allclose(given, right, atol=0.01):
        return False, ("close, but too coarse: the task asks for 4 decimals or more, and the CSV gives 17 significant "
                       "digits. Copy more of each field.")
    if np.allclose(given, res.theta_star, atol=CSV_ATOL):
        return False, ("those are the matching values theta*, not the estimates: the CSV's estimates do not reach "
                       "theta* (a step command pins only theta_x1 + theta_r).")
    if np.allclose(given, res.theta[0], atol=CSV_ATOL):
        return False, "that is the first row (theta_hat(0) = 0); the final estimate is in the LAST row."
    if np.allclose(np.sort(given), np.sort(right), atol=CSV_ATOL):
        return False, ("the numbers are right, their order is not: give (theta_x1, theta_x2, theta_r) as the columns "
                       "are named.")
    row = _final_row(res)
    names = _ml().csv_columns(res.n)
    for k in range(len(row) - res.n):
        if np.allclose(given, row[k:k + res.n + 1], atol=CSV_ATOL):
            return False, (f"those are the columns {', '.join(names[k:k + res.n + 1])}; the estimates are the columns "
                           "theta_x1, theta_x2, theta_r.")
    return False, ("those are not the last row's theta_x1, theta_x2, theta_r (to 4 decimals or more); print "
                   "csv_lines[-1] and read its fields 7, 8, 9 counting from 0 (field 0 is t).")


def solve_csv_final_estimate():
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:                     # the same CSV as the notebook's
        lines = ml.simulate().to_csv(Path(folder) / "mrac_example.csv").read_text().splitlines()
    columns, last = lines[0].split(","), lines[-1].split(",")
    return [float(last[columns.index(name)]) for name in ("theta_x1", "theta_x2", "theta_r")]


register(Exercise(
    name="csv_final_estimate", notebook=NOTEBOOK, level="recall",
    prompt=("Read the final estimate (theta_x1, theta_x2, theta_r) off the last row of the CSV written above, to 4 "
            "decimals or more: fields 7, 8, 9 counting from 0."),
    checker=_check_csv_estimate,
    wrong_answers=((-1.5, -1.4, 2.0), (0.0, 0.0, 0.0), (0.38924899, -0.47507955, 0.11074689)),
    hint=("three numbers, e.g. answer = [0.1, -0.2, 0.3]; fields 7, 8, 9 of the last row, counting from 0 "
          "(field 0 is t)"),
    solution=solve_csv_final_estimate,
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
    value, problem = answer_number(answer, "theta_x1 + theta_r", parse_text=True)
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
        return False, ("the sign is off: at rest the plant's last row is -1·x_1 - 1.2·x_2 + b_p u = 0, so "
                       "u = +x_1 / b_p pushes against the spring term.")
    if np.isclose(value, 2.0, atol=1e-3):
        return False, ("that is theta_r* = b_m / b_p alone; the estimates do not reach theta*, and theta_x1 + theta_r "
                       "is what the step pins. Use the control law at rest.")
    return False, ("that is not the pinned combination. At steady state x = (1, 0) and r = 1: what u holds the plant "
                   "still, and what is u = theta_hat' omega there?")


def solve_steady_state_sum():
    spec = ml.LESSON_EXAMPLE
    x_rest = np.array([1.0, 0.0])                        # x = x_m at rest under the unit step
    # the plant's last row at rest: -a_1 x_1 - a_2 x_2 + b_p u = 0, so u = (a_1 x_1 + a_2 x_2) / b_p
    u = (spec.a_p[0] * x_rest[0] + spec.a_p[1] * x_rest[1]) / spec.b_p
    return u        # = theta_x1 * 1 + theta_x2 * 0 + theta_r * 1, since omega = (1, 0, 1)


register(Exercise(
    name="steady_state_sum", notebook=NOTEBOOK, level="apply",
    prompt=("With the unit step, at steady state x = x_m = (1, 0). From the plant and the control law u = "
            "theta_hat' omega, what must theta_x1 + theta_r equal?"),
    checker=_check_steady_sum,
    wrong_answers=(1.0, 2.0, -0.5),
    hint="one number, e.g. answer = 0.3",
    solution=solve_steady_state_sum,
))


# -- 3. analyse: the pinned combination under a larger step ----------------------------------------------------
@lru_cache(maxsize=None)
def larger_step_sum(amplitude: float = LARGER_STEP) -> float:
    """``theta_x1 + theta_r`` that holds the plant at the model's rest state under a step of ``amplitude``.

    At rest ``x = x_m = -A_m^-1 b0 b_m r`` (``= (r, 0)`` for the lesson) and ``A_p x + b_p b0 u = 0``; with
    ``omega = (r, 0, r)``, ``u = (theta_x1 + theta_r) r``.
    """
    loop = ml.ClosedLoop.from_spec()
    n = loop.order
    b0 = np.eye(n)[-1]
    x_ss = -np.linalg.solve(loop.model.A_m, loop.model.b_m * amplitude * b0)
    if not np.allclose(x_ss, amplitude * np.eye(n)[0]):  # the reduction u = (theta_x1 + theta_r) r needs x = (r, 0)
        raise RuntimeError(f"the model's rest state is {x_ss}, not ({amplitude:g}, 0)")
    u = float(-(loop.plant.A_p @ x_ss)[-1] / loop.plant.b_p)
    return u / amplitude


def _check_larger_step(answer):
    value, problem = answer_number(answer, "theta_x1 + theta_r", parse_text=True)
    if problem:
        return False, problem
    right, r = larger_step_sum(), LARGER_STEP
    if np.isclose(value, right, atol=1e-3):
        return True, (f"at rest x = ({r:g}, 0), so u = x_1 / b_p = {right * r:g}, and omega = ({r:g}, 0, {r:g}) "
                      f"makes u = (theta_x1 + theta_r)·{r:g}: the sum is {right:g} again. The step's size moves "
                      "the point where the estimates stop, not the plane they stop on, so no step identifies theta*.")
    if np.isclose(value, right * r, atol=1e-3):
        return False, (f"{value:g} is the control u that holds the plant at x = ({r:g}, 0); the regressor is "
                       f"omega = ({r:g}, 0, {r:g}) now, so u = (theta_x1 + theta_r)·{r:g}. Divide by the step.")
    if np.isclose(value, right / r, atol=1e-3):
        return False, (f"you divided by the step twice: u = x_1 / b_p = {right * r:g} already holds one factor "
                       f"{r:g}, and u = (theta_x1 + theta_r)·{r:g} takes it away again.")
    if np.isclose(value, right * r * r, atol=1e-3):
        return False, ("the step multiplies both the state the plant must hold and the regressor omega: its "
                       "factors cancel instead of adding up.")
    return False, (f"that is not the pinned sum. At rest x = x_m = ({r:g}, 0) and r = {r:g}: which u holds the plant, "
                   "and what is theta_hat' omega there?")


def solve_pinned_sum_larger_step():
    spec, r = ml.LESSON_EXAMPLE, 2.0
    x_rest = np.array([r, 0.0])                          # the model's rest state under the step r
    u = (spec.a_p[0] * x_rest[0] + spec.a_p[1] * x_rest[1]) / spec.b_p   # the u that holds the plant there
    return u / r       # u = theta_x1 * r + theta_x2 * 0 + theta_r * r, since omega = (r, 0, r)


register(Exercise(
    name="pinned_sum_larger_step", notebook=NOTEBOOK, level="analyse",
    prompt=(f"Make the step {LARGER_STEP:g} times larger (ref_amplitude = {LARGER_STEP:g}); the loop then rests at "
            f"x = x_m = ({LARGER_STEP:g}, 0). What does theta_x1 + theta_r equal there?"),
    checker=_check_larger_step,
    wrong_answers=(1.0, 0.25, 2.0),
    hint="one number, e.g. answer = 0.3",
    solution=solve_pinned_sum_larger_step,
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
    theta, problem = answer_vector(theta_answer, len(theta_right), "theta*")
    if problem:
        return False, problem
    try:
        P = np.atleast_2d(np.asarray(P_answer, dtype=float))
    except (TypeError, ValueError):
        return False, f"give P as a 2x2 matrix of numbers, e.g. [[1, 0], [0, 1]]; could not read {P_answer!r}"
    problems = [p for p in (_check_theta(theta, theta_right), _check_P(P, P_right)) if p]
    if not problems:
        return True, (f"both are right: theta* = ({', '.join(f'{v:g}' for v in theta_right)}) and P = "
                      f"{np.round(P_right, 6).tolist()}, from the same two equations as the lesson's example.")
    verdicts = []
    if not _check_theta(theta, theta_right):
        verdicts.append("theta* is right")
    if not _check_P(P, P_right):
        verdicts.append("P is right")
    return False, "; ".join(verdicts + [p.rstrip(".") for p in problems]) + "."


def solve_new_example_design():
    a_p, b_p, a_m, b_m = (0.5, -1.0), -2.0, (2.0, 3.0), 2.0
    # Problem 1's matching formulas, with the sign of b_p kept
    theta_star = [(a_p[0] - a_m[0]) / b_p, (a_p[1] - a_m[1]) / b_p, b_m / b_p]
    # A_m' P + P A_m = -I entry by entry, for A_m = [[0, 1], [-a, -b]] and P = [[p1, p2], [p2, p3]]:
    # (1,1): -2 a p2 = -1;  (2,2): 2 p2 - 2 b p3 = -1;  (1,2): p1 - b p2 - a p3 = 0
    a, b = a_m
    p2 = 1 / (2 * a)
    p3 = (1 + 2 * p2) / (2 * b)
    p1 = b * p2 + a * p3
    return theta_star, [[p1, p2], [p2, p3]]


register(Exercise(
    name="new_example_design", notebook=NOTEBOOK, level="transfer",
    prompt=("New example: a_p = (0.5, -1) (A_p's last row is [-0.5, 1]), b_p = -2, a_m = (2, 3), b_m = 2, Q = I. "
            "Give (theta_star, P)."),
    checker=_check_design,
    wrong_answers=(((-0.75, -2.0, 1.0), ((1.25, 0.25), (0.25, 0.25))),
                   ((0.75, 2.0, -1.0), ((9 / 8, 1 / 8), (1 / 8, 5 / 32))),
                   ((0.75, 2.0, -1.0), ((1.0, -0.5), (-0.5, 0.5)))),
    hint="a pair, e.g. answer = ([1, 2, 3], [[1, 0], [0, 1]])",
    solution=solve_new_example_design,
))
