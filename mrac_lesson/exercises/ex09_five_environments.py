"""Exercises of ``09_five_environments``: python-control's Lyapunov convention, the tolerance each environment is
held to, the factor a wrong sign leaves in ``V_dot``, and a miswired block diagram.

Every checker compares with values the package computes (``lyapunov_matrix``,
``cross_check.TOLERANCES``, the sympy derivation of :mod:`mrac_lesson.symbolic`),
never with a hard-coded result. sympy is imported only when a checker needs it,
so ``import mrac_lesson.exercises`` stays light.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..core.validation import short_repr
from . import Exercise, read_number, register

NOTEBOOK = "09_five_environments"


# -- recall: calling ct.lyap for the lesson's equation ---------------------------------------------------------

LYAP_AM = (3.0, 4.0)   # A_m = [[0, 1], [-3, -4]], poles -1 and -3


def _lyap_cases():
    from ..core.design import lyapunov_matrix
    from ..core.systems import companion_matrix

    A_m = companion_matrix(LYAP_AM)
    right = lyapunov_matrix(A_m)                  # A_m^T P + P A_m = -I
    transposed = lyapunov_matrix(A_m.T)           # A_m X + X A_m^T = -I, what ct.lyap(A_m, I) returns
    return A_m, right, transposed


def _lesson_P():
    from ..core.design import lyapunov_matrix
    from ..core.spec import LESSON_EXAMPLE
    from ..core.systems import companion_matrix

    return lyapunov_matrix(companion_matrix(LESSON_EXAMPLE.a_m))


def _matrix(answer, shape):
    if isinstance(answer, (str, bytes, dict)) or answer is None:
        return None
    try:
        value = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return None
    if value.shape != shape or not np.all(np.isfinite(value)):
        return None
    return value


def _close(a, b, rtol=1e-6, atol=1e-9) -> bool:
    return bool(np.allclose(a, b, rtol=rtol, atol=atol))


def _check_ct_lyap(answer):
    P = _matrix(answer, (2, 2))
    if P is None:
        return False, f"give the 2x2 matrix that ct.lyap returns (a nested list or an array), got {short_repr(answer)}"
    A_m, right, transposed = _lyap_cases()
    if _close(P, right):
        return True, (f"P = {np.round(right, 6).tolist()}: ct.lyap(A_m.T, Q) solves A_m^T P + P A_m + Q = 0, the "
                      "lesson's equation; scipy needs solve_continuous_lyapunov(A_m.T, -Q) for the same P.")
    if _close(P, transposed):
        return False, ("you called ct.lyap(A_m, Q): it solves A X + X A^T + Q = 0, so with A = A_m that is the "
                       "transposed equation A_m X + X A_m^T = -Q. Pass A = A_m.T.")
    if _close(P, -right):
        return False, ("the sign is off: ct.lyap(A, Q) already has Q on the left (A X + X A^T + Q = 0), so pass "
                       "+Q; the -Q belongs to scipy's solve_continuous_lyapunov, not to ct.lyap.")
    if _close(P, -transposed):
        return False, "both the transpose and the sign are off: call ct.lyap(A_m.T, Q) with +Q."
    if _close(P, _lesson_P()):
        return False, ("that is the lesson's P, for the model A_m = [[0, 1], [-4, -4]]; this exercise's model is "
                       "A_m = [[0, 1], [-3, -4]]: call ct.lyap(A_m_new.T, Q) with the new matrix.")
    if not _close(P, P.T):
        return False, "a Lyapunov matrix for a symmetric Q is symmetric; yours is not."
    residual = A_m.T @ P + P @ A_m
    return False, f"with your P, A_m^T P + P A_m = {np.round(residual, 4).tolist()}, not -I."


register(Exercise(
    name="ct_lyap_P", notebook=NOTEBOOK, level="recall",
    prompt=("python-control's ct.lyap(A, Q) solves A X + X A^T + Q = 0. For A_m = [[0, 1], [-3, -4]] and Q = I, "
            "call it so that it returns the P of A_m^T P + P A_m = -Q, and give that P."),
    checker=_check_ct_lyap,
    wrong_answers=([[5 / 6, -1 / 2], [-1 / 2, 1 / 2]],             # ct.lyap(A_m, I)
                   [[-7 / 6, -1 / 6], [-1 / 6, -1 / 6]],           # ct.lyap(A_m.T, -I)
                   [[7 / 6, 1 / 6], [0.0, 1 / 6]]),                # not symmetric
    hint="a 2x2 nested list, e.g. answer = [[1.0, 0.0], [0.0, 1.0]], or the array ct.lyap returns"))


# -- apply: which tolerance for which environment ---------------------------------------------------------------

TOLERANCE_ENVIRONMENTS = ("plain script", "adaptive solver", "block diagram", "symbolic")


def _tolerances():
    from ..environments.cross_check import TOLERANCES

    return {name: TOLERANCES[name] for name in TOLERANCE_ENVIRONMENTS}


def _same_order(value, right) -> bool:
    """Within a factor of 10 of the suite's tolerance (a tolerance is a choice of order of magnitude)."""
    return value is not None and value > 0 and abs(np.log10(value) - np.log10(right)) <= 1.0 + 1e-9


def _check_tolerances(answer):
    if not isinstance(answer, dict):
        return False, ("give a dict {environment: tolerance} with the keys "
                       f"{', '.join(repr(k) for k in TOLERANCE_ENVIRONMENTS)}, got {short_repr(answer)}")
    missing = [k for k in TOLERANCE_ENVIRONMENTS if k not in answer]
    if missing:
        return False, f"the dict needs a tolerance for {', '.join(repr(k) for k in missing)} as well"
    values = {k: read_number(answer[k]) for k in TOLERANCE_ENVIRONMENTS}
    unreadable = [k for k, v in values.items() if v is None or v <= 0]
    if unreadable:
        return False, f"each tolerance must be one positive number; check {', '.join(repr(k) for k in unreadable)}"
    right = _tolerances()
    ok = {k: _same_order(values[k], right[k]) for k in TOLERANCE_ENVIRONMENTS}
    adaptive = [k for k in TOLERANCE_ENVIRONMENTS if k != "plain script"]
    if all(ok.values()):
        return True, ("the plain script repeats the core's RK4 steps on the same grid, so only rounding separates "
                      "them (1e-12); the three adaptive integrators take other steps, so they differ by their own "
                      "integration error (set by their tolerances) plus RK4's truncation error at dt = 0.002 s: "
                      "5e-11 to 7e-8 in the table, and 1e-6 leaves room.")
    if not ok["plain script"] and all(values[k] < right[k] / 10 for k in adaptive):
        return False, ("the adaptive integrators cannot meet a rounding-level tolerance: they take other steps than "
                       "RK4, so their own integration errors (rtol 1e-8 or 1e-10) and RK4's truncation error "
                       "separate them from the core, by 5e-11 to 7e-8 in the table. Give them about 1e-6, and the "
                       "plain script the tight one.")
    if ok["plain script"] and all(values[k] < right[k] / 10 for k in adaptive):
        return False, ("the plain script's tolerance is right; the adaptive ones are too tight: an integrator that "
                       "takes other steps differs from RK4 by its own error (set by its rtol) plus RK4's truncation "
                       "error, up to 7e-8 in the table's three loops, so none can match the core to rounding.")
    if not ok["plain script"] and values["plain script"] > right["plain script"]:
        return False, ("the plain script's tolerance is too loose: it takes the same RK4 steps on the same grid as "
                       "the core, so any difference above rounding (about 1e-12) is a bug worth catching.")
    tight = [k for k in TOLERANCE_ENVIRONMENTS if k != "plain script" and not ok[k] and values[k] < right[k]]
    loose = [k for k in TOLERANCE_ENVIRONMENTS if k != "plain script" and not ok[k] and values[k] > right[k]]
    notes = []
    if not ok["plain script"]:
        notes.append(f"'plain script' at {values['plain script']:g} is too tight: the same steps done in another "
                     "order still differ by rounding, about 5e-15 here, so a mark at the rounding floor fails by "
                     "chance")
    if tight:
        notes.append(f"{', '.join(repr(k) for k in tight)} are too tight: another integrator differs from RK4 by its "
                     "own error plus RK4's, up to 7e-8 in the table")
    if loose:
        notes.append(f"{', '.join(repr(k) for k in loose)} are too loose: the integrators agree to better than "
                     "1e-7, so such a wide mark would let through a real discrepancy thousands of times larger")
    return False, "; ".join(notes) + "."


register(Exercise(
    name="environment_tolerances", notebook=NOTEBOOK, level="apply",
    prompt=("Give the tolerance (relative to max(1, max |z_core|)) against the compiled core that suits each of the "
            "plain script, the adaptive solver, the block diagram and the symbolic environment, as a dict."),
    checker=_check_tolerances,
    wrong_answers=({"plain script": 1e-12, "adaptive solver": 1e-12, "block diagram": 1e-12, "symbolic": 1e-12},
                   {"plain script": 1e-6, "adaptive solver": 1e-12, "block diagram": 1e-12, "symbolic": 1e-12},
                   {"plain script": 1e-6, "adaptive solver": 1e-6, "block diagram": 1e-6, "symbolic": 1e-6}),
    hint="a dict, e.g. answer = {'plain script': 1e-3, 'adaptive solver': 1e-3, 'block diagram': 1e-3, "
         "'symbolic': 1e-3}"))


# -- analyse: the wrong sign's factor for a negative gain of order 3 --------------------------------------------

FACTOR_ORDER = 3
FACTOR_TEST_GAINS = (-1.7, -0.3)     # the answer is compared with sympy's factor at these (negative) values of b_p


@lru_cache(maxsize=1)
def _wrong_sign_factor():
    from ..environments.symbolic import lyapunov_rate

    rate = lyapunov_rate(FACTOR_ORDER, gain_sign=-1, s_hat="wrong")
    assert rate.remainder == 0, "the sympy split of V_dot is not exact"
    return rate.coefficient, rate.symbols.b_p


def _factor_values(answer):
    """The answer at each b_p of FACTOR_TEST_GAINS, or a message saying why it cannot be read."""
    import sympy as sp

    if answer is None or isinstance(answer, (bytes, bool, dict, list, tuple)):
        return None, f"give one sympy expression in b_p (or text such as '3*b_p'), got {short_repr(answer)}"
    try:
        expr = sp.sympify(answer, locals={"b_p": sp.Symbol("b_p")}) if isinstance(answer, str) else sp.sympify(answer)
    except (sp.SympifyError, TypeError, SyntaxError):
        return None, f"give one sympy expression in b_p (or text such as '3*b_p'), got {short_repr(answer)}"
    if not isinstance(expr, sp.Expr):
        return None, f"give one sympy expression in b_p, got {short_repr(answer)}"
    others = sorted(str(s) for s in expr.free_symbols if str(s) != "b_p")
    if others:
        return None, f"the factor may contain b_p only (no state, no s_hat); yours also has {', '.join(others)}"
    values = []
    for gain in FACTOR_TEST_GAINS:
        value = expr.xreplace({s: sp.Float(gain) for s in expr.free_symbols})
        try:
            values.append(complex(value.evalf()))
        except (TypeError, ValueError):
            return None, f"the expression {expr} does not evaluate to a number for b_p = {gain}"
    if not all(np.isfinite(v) and abs(v.imag) < 1e-12 for v in values):
        return None, f"the expression {expr} is not a finite real number for negative b_p"
    return np.array([v.real for v in values]), None


def _check_wrong_sign_factor(answer):
    given, problem = _factor_values(answer)
    if problem:
        return False, problem
    coefficient, b_p = _wrong_sign_factor()
    right = np.array([float(coefficient.subs(b_p, g)) for g in FACTOR_TEST_GAINS])
    gains = np.array(FACTOR_TEST_GAINS)
    if _close(given, right):
        return True, (f"sympy finds {coefficient}: with b_p < 0 and s_hat = +1, b_p - |b_p| s_hat = b_p - (-b_p) = "
                      "2 b_p, negative here, and it multiplies sigma_e theta~^T omega, which has no fixed sign. The "
                      "order n does not enter.")
    if _close(given, -right):
        return False, ("the size is right but not the sign: for b_p < 0, |b_p| = -b_p, so b_p - |b_p| s_hat = "
                       "b_p + b_p = 2 b_p, a negative number (you used |b_p| where the signed gain belongs).")
    if _close(given, 0 * right):
        return False, ("zero is the right-sign case; here s_hat = +1 while b_p < 0, so the two mixed terms add "
                       "instead of cancelling.")
    if np.ptp(given) == 0 and np.ptp(right) != 0:
        return False, ("c is not a fixed number: it is made of the plant's gain b_p and the implemented sign, so "
                       "your expression must contain b_p.")
    if _close(given, gains):
        return False, "you kept one half only: the error model gives b_p, and the law adds -|b_p| s_hat = b_p again."
    return False, "write b_p - |b_p| s_hat with s_hat = +1 and |b_p| = -b_p (b_p < 0), then simplify."


register(Exercise(
    name="wrong_sign_factor", notebook=NOTEBOOK, level="analyse",
    prompt=("A plant of order 3 has b_p < 0, but the law implements s_hat = +1. In V_dot = -1/2 e^T Q e + "
            "c sigma_e theta~^T omega, what is c? Give a sympy expression in b_p."),
    checker=_check_wrong_sign_factor,
    wrong_answers=("2*Abs(b_p)", "0", "b_p"),
    hint="an expression in b_p, e.g. answer = '3*b_p' or, with sympy, 3 * sp.Symbol('b_p')"))


# -- transfer: the sign that repairs a miswired error junction --------------------------------------------------

MISWIRED_INPUTS = ("x_m", "-x")      # the colleague's junction: e' = x_m - x = -e


def _repairing_sign():
    from ..core.spec import LESSON_EXAMPLE

    # e' = -e flips sigma_e, so the law -s_b Gamma omega sigma_e' = +s_b Gamma omega sigma_e acts like the sign
    # -s_b: the loop is the lesson's (sgn b_p) when -s_b = sgn b_p
    return -float(np.sign(LESSON_EXAMPLE.b_p)), LESSON_EXAMPLE.b_p


def _check_repairing_sign(answer):
    value = read_number(answer)
    if value is None:
        if isinstance(answer, str):
            return False, ("give the sign as a number, not as text: answer = 1 or answer = -1 (no quotes), "
                           f"got {answer!r}")
        return False, f"give the implemented sign s_b as one number, +1 or -1, got {short_repr(answer)}"
    right, b_p = _repairing_sign()
    if value == right:
        return True, (f"s_b = {right:+g}: the junction x_m - x hands the law -e, so sigma_e changes sign and so does "
                      "the law's right-hand side. Flipping s_b flips it back: the state [x, x_m, theta_hat] is the "
                      "lesson's, sample for sample (the diagram's e output is its negative).")
    if value == -right:
        return False, (f"with s_b = {-right:+g} the miswired law pushes theta_hat the wrong way: sigma_e has the "
                       "wrong sign, which is the wrong-sign loop of 04_wrong_sign, and it blows up near 1.44 s.")
    if value == 0:
        return False, "s_b = 0 switches adaptation off; the law needs a sign, +1 or -1."
    return False, f"s_b is a sign: +1 or -1, not {value:g}. Which one undoes the junction's sign flip?"


register(Exercise(
    name="miswired_junction_sign", notebook=NOTEBOOK, level="transfer",
    prompt=("A colleague wires the error junction as ct.summing_junction(inputs=['x_m', '-x'], ...) in the lesson's "
            "loop (b_p = 2). Which implemented sign s_b makes the miswired diagram track exactly like the lesson's?"),
    checker=_check_repairing_sign, wrong_answers=(1.0, 0.0, 2.0),
    hint="one number, e.g. answer = 1"))
