"""Exercises of ``06_problems``: variants of the lesson's Problems 1-5 with new numbers.

Every checker computes its reference answer with the package (``matching_parameters``,
``lyapunov_matrix``, ``ClosedLoop``) or with sympy from the equations, never from a stored
result, and names the typical mistakes: a flipped sign, ``|b_p|`` where the sign belongs, the
transposed Lyapunov equation, a factor of 2.
"""

from __future__ import annotations

import numpy as np

from ..core.closed_loop import ClosedLoop
from ..core.design import lyapunov_matrix, matching_parameters
from ..core.systems import companion_matrix
from . import Exercise, read_number, register

NOTEBOOK = "06_problems"


def _vector(answer, size):
    if isinstance(answer, (str, bytes)) or answer is None:
        return None
    try:
        value = np.asarray(answer, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    if value.size != size or not np.all(np.isfinite(value)):
        return None
    return value


def _close(a, b, rtol=1e-6, atol=1e-9) -> bool:
    return bool(np.allclose(a, b, rtol=rtol, atol=atol))


# -- recall: the uncancelled coefficient (Problem 3 with a negative gain) ------------------------------------

P3_BP, P3_S_HAT = -3.0, 1.0


def _check_mixed_coefficient(answer):
    value = _number(answer)
    if value is None:
        return False, f"give one number (the coefficient b_p - |b_p| s_hat), got {answer!r}"
    right = P3_BP - abs(P3_BP) * P3_S_HAT
    if _close(value, right):
        return True, (f"b_p - |b_p| s_hat = {P3_BP:g} - {abs(P3_BP):g} x (+1) = {right:g} = 2 b_p: the two halves "
                      "add instead of cancelling, and the term has no fixed sign.")
    if _close(value, -right):
        return False, (f"the size is right but not the sign: b_p = {P3_BP:g} is negative, so 2 b_p = {right:g} "
                       "(you used |b_p| where the sign belongs).")
    if _close(value, 0.0):
        return False, ("the term cancels only when s_hat = sgn b_p; here b_p < 0 but the law implements s_hat = +1, "
                       "so the two halves add.")
    if _close(abs(value), abs(P3_BP)):
        return False, "you kept one half only: b_p - |b_p| s_hat = b_p + b_p here (|b_p| s_hat = -b_p)."
    return False, f"evaluate b_p - |b_p| s_hat with b_p = {P3_BP:g} and s_hat = +1."


register(Exercise(
    name="p3_mixed_coefficient", notebook=NOTEBOOK, level="recall",
    prompt=("A plant has b_p = -3, but the law implements s_hat = +1. What is the coefficient "
            "b_p - |b_p| s_hat of the mixed term in V_dot?"),
    checker=_check_mixed_coefficient, wrong_answers=(6.0, 0.0, -3.0),
    hint="a single number, e.g. answer = -1.5"))


# -- apply: matching parameters with new numbers (Problem 1) ------------------------------------------------

P1_AP, P1_BP, P1_AM, P1_BM = (2.0, 0.5), -0.5, (4.0, 4.0), 4.0


def _p1_reference(b_p=P1_BP):
    return matching_parameters(companion_matrix(P1_AP), b_p, companion_matrix(P1_AM), P1_BM)


def _check_theta_star_numbers(answer):
    value = _vector(answer, 3)
    if value is None:
        return False, f"give three numbers [theta_x1*, theta_x2*, theta_r*], got {answer!r}"
    right = _p1_reference()
    if _close(value, right):
        return True, f"theta* = {np.round(right, 6).tolist()}: with b_p < 0 every matching gain changes sign."
    if _close(value, _p1_reference(abs(P1_BP))):
        return False, ("you used |b_p| = 0.5 where the sign belongs: the matching equations hold with the signed "
                       "b_p = -0.5, which flips every gain (theta_r* = b_m / b_p is negative).")
    if _close(value[:2], -right[:2]) and _close(value[2], right[2]):
        return False, ("theta_r* is right; theta_x* has the wrong sign: from -a_i + b_p theta_xi* = -a_mi, "
                       "theta_xi* = (a_i - a_mi) / b_p, not (a_mi - a_i) / b_p.")
    if _close(value[:2], right[:2]):
        return False, "theta_x* is right; theta_r* comes from b_p theta_r* = b_m, so theta_r* = b_m / b_p."
    return False, "solve the last row of A_p + b_p b0 theta_x*^T = A_m entry by entry, and b_p theta_r* = b_m."


register(Exercise(
    name="p1_theta_star_numbers", notebook=NOTEBOOK, level="apply",
    prompt=("Plant a_p = (2, 0.5) with b_p = -0.5, model a_m = (4, 4) with b_m = 4: give theta* = "
            "[theta_x1*, theta_x2*, theta_r*]."),
    checker=_check_theta_star_numbers, wrong_answers=([-4.0, -7.0, 8.0], [-4.0, -7.0, -8.0], [4.0, 7.0, -0.125]),
    hint="three numbers in a list, e.g. answer = [1.0, 2.0, 3.0]"))


# -- apply: a Lyapunov matrix for a new model (Problem 4) ---------------------------------------------------

P4_AM = (2.0, 3.0)


def _check_lyapunov_P(answer):
    if isinstance(answer, (str, bytes)) or answer is None:
        return False, f"give P as a 2x2 matrix (a nested list or an array), got {answer!r}"
    try:
        P = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return False, f"give P as a 2x2 matrix of numbers, got {answer!r}"
    if P.shape != (2, 2) or not np.all(np.isfinite(P)):
        return False, f"P must be a 2x2 matrix of finite numbers, got shape {P.shape}"
    A_m = companion_matrix(P4_AM)
    right = lyapunov_matrix(A_m)
    if _close(P, right):
        return True, f"P = {np.round(right, 6).tolist()}: symmetric, positive definite, and A_m^T P + P A_m = -I."
    if not _close(P, P.T):
        return False, "P must be symmetric: the Lyapunov equation with a symmetric Q has a symmetric solution."
    if _close(P, lyapunov_matrix(A_m.T)):
        return False, ("you solved the transposed equation A_m P + P A_m^T = -Q: scipy's "
                       "solve_continuous_lyapunov(a, q) solves a X + X a^T = q, so pass a = A_m^T.")
    if _close(P, -right):
        return False, "the sign is off: P must be positive definite; the right-hand side is -Q."
    if _close(P, 2 * right) or _close(P, 0.5 * right):
        return False, "off by a factor of 2: check that you solved A_m^T P + P A_m = -Q with Q = I, not -Q/2 or -2Q."
    residual = A_m.T @ P + P @ A_m
    return False, f"A_m^T P + P A_m = {np.round(residual, 4).tolist()} with your P, not -I."


register(Exercise(
    name="p4_lyapunov_P", notebook=NOTEBOOK, level="apply",
    prompt="For A_m = [[0, 1], [-2, -3]] and Q = I, find the P with A_m^T P + P A_m = -Q.",
    checker=_check_lyapunov_P,
    wrong_answers=([[1.0, -0.5], [-0.5, 0.5]], [[-1.25, -0.25], [-0.25, -0.25]], [[2.5, 0.5], [0.5, 0.5]],
                   [[1.25, 0.25], [0.0, 0.25]]),
    hint="a 2x2 nested list, e.g. answer = [[1.0, 0.0], [0.0, 1.0]]"))


# -- analyse: which combination a step pins, with another gain (Problem 5) ----------------------------------

P5_BP = 4.0


def _p5_reference():
    loop = ClosedLoop.from_spec(b_p=P5_BP)
    spec = loop.spec
    # at steady state x1 = (b_m / a_m1) r, x2 = 0 and u = a_1 x1 / b_p = theta_x1 x1 + theta_r r; theta* lies on
    # that plane, so the pinned value of theta_x1 (b_m / a_m1) + theta_r is theta*'s value of it
    dc = spec.b_m / spec.a_m[0]
    return dc * loop.theta_star[0] + loop.theta_star[-1], loop


def _check_pinned_sum(answer):
    value = _number(answer)
    if value is None:
        return False, f"give one number (the value of theta_x1 + theta_r at the end of the run), got {answer!r}"
    right, loop = _p5_reference()
    if _close(value, right, rtol=1e-4, atol=1e-6):
        return True, (f"theta_x1 + theta_r -> u/x1 = a_1 / b_p = {right:g}: the step pins this sum, and theta* lies "
                      "on the same plane, while theta_x2 is not pinned at all.")
    if _close(value, 0.5, rtol=1e-4):
        return False, ("0.5 is the lesson's value for b_p = 2; at steady state u = a_1 x1 / b_p, so the pinned sum "
                       "changes with b_p.")
    if _close(value, loop.theta_star[-1], rtol=1e-4):
        return False, "that is theta_r* alone; the step pins only the sum theta_x1 + theta_r, not each estimate."
    if _close(value, -right, rtol=1e-4):
        return False, "the sign is off: with b_p > 0 the steady-state control u = a_1 x1 / b_p is positive."
    return False, ("at steady state x = (1, 0) and r = 1; the plant's last row gives 0 = -a_1 x1 + b_p u, and "
                   "u = theta_x1 x1 + theta_r r.")


register(Exercise(
    name="p5_pinned_sum", notebook=NOTEBOOK, level="analyse",
    prompt=("Run the example with b_p = 4 instead of 2 (unit step, everything else as in the lesson). To which value "
            "does theta_x1 + theta_r settle?"),
    checker=_check_pinned_sum, wrong_answers=(0.5, 1.0, -0.25),
    hint="a single number, e.g. answer = 0.3"))


# -- transfer: symbolic matching parameters of a general first-order plant ----------------------------------

FIRST_ORDER_SYMBOLS = ("a", "a_m", "b_p", "b_m")


def _first_order_reference():
    import sympy as sp

    a, a_m, b_p, b_m = sp.symbols("a a_m b_p b_m", real=True, nonzero=True)
    tx, tr = sp.symbols("theta_x theta_r")
    # plant x_dot = -a x + b_p u, model x_m_dot = -a_m x_m + b_m r: -a + b_p theta_x = -a_m, b_p theta_r = b_m
    solution = sp.solve([-a + b_p * tx + a_m, b_p * tr - b_m], [tx, tr], dict=True)[0]
    names = {"a": a, "a_m": a_m, "b_p": b_p, "b_m": b_m}
    return sp, names, (solution[tx], solution[tr])


def _as_expression(sp, names, item):
    """One entry of the answer as a sympy expression over the checker's symbols (matched by name)."""
    if isinstance(item, str):
        expr = sp.sympify(item, locals=dict(names))
    else:
        expr = sp.sympify(item)
    unknown = sorted(str(s) for s in expr.free_symbols if str(s) not in names)
    if unknown:
        raise LookupError(", ".join(unknown))
    return expr.xreplace({s: names[str(s)] for s in expr.free_symbols})


def _check_first_order_symbolic(answer):
    sp, names, right = _first_order_reference()
    if isinstance(answer, str):  # the pair written as text, "((a - a_m)/b_p, b_m/b_p)"
        try:
            answer = tuple(sp.sympify(answer, locals=dict(names)))
        except (sp.SympifyError, TypeError, SyntaxError):
            answer = None
    if isinstance(answer, bytes) or not hasattr(answer, "__len__") or len(answer) != 2:
        return False, "give a pair (theta_x, theta_r) of sympy expressions in a, a_m, b_p, b_m"
    try:
        given = [_as_expression(sp, names, item) for item in answer]
    except LookupError as unknown:
        return False, f"use only the symbols a, a_m, b_p, b_m; your answer also has {unknown}"
    except (sp.SympifyError, TypeError, SyntaxError):
        return False, "each entry must be a sympy expression (or text sympy can read) in a, a_m, b_p, b_m"
    same = [sp.simplify(g - r) == 0 for g, r in zip(given, right)]
    if all(same):
        return True, "theta_x* = (a - a_m)/b_p and theta_r* = b_m/b_p: the signed b_p divides both, as in Problem 1."
    if any(g.has(sp.Abs) for g in given):
        return False, ("you used |b_p| where the sign belongs: the matching equations -a + b_p theta_x = -a_m and "
                       "b_p theta_r = b_m hold with the signed gain, so the result must be right for b_p < 0 too.")
    if not same[0] and sp.simplify(given[0] + right[0]) == 0:
        return False, "theta_x has the wrong sign: -a + b_p theta_x = -a_m gives theta_x = (a - a_m)/b_p."
    if same[0]:
        return False, "theta_x is right; theta_r comes from b_p theta_r = b_m."
    if same[1]:
        return False, "theta_r is right; for theta_x solve -a + b_p theta_x = -a_m."
    return False, "write the matching equations -a + b_p theta_x = -a_m and b_p theta_r = b_m and solve them."


register(Exercise(
    name="p1_first_order_symbolic", notebook=NOTEBOOK, level="transfer",
    prompt=("For the first-order plant x_dot = -a x + b_p u and model x_m_dot = -a_m x_m + b_m r, give "
            "(theta_x*, theta_r*) as sympy expressions in a, a_m, b_p, b_m (declared real, b_p nonzero)."),
    checker=_check_first_order_symbolic,
    wrong_answers=("((a_m - a)/b_p, b_m/b_p)", "((a - a_m)/Abs(b_p), b_m/Abs(b_p))", "((a - a_m)/b_p, b_p/b_m)"),
    hint="a pair (expression_for_theta_x, expression_for_theta_r) built from the symbols a, a_m, b_p, b_m"))


def _number(answer, what="a number"):
    """``answer`` as one float, or ``None`` (the shared reader; ``what`` is for the caller's message)."""
    return read_number(answer)
