"""Exercises of ``09_five_environments``: python-control's Lyapunov convention, the tolerance each environment is
held to, the factor a wrong sign leaves in ``V_dot``, RK4's step limit for a larger ``Gamma``, and a miswired
block diagram.

Every checker compares with values the package computes (``lyapunov_matrix``,
``cross_check.TOLERANCES``, the sympy derivation of :mod:`mrac_lesson.symbolic`,
a simulation's ``h_rho``), never with a hard-coded result. sympy and python-control
are imported only when a checker or a solution needs them, so
``import mrac_lesson.exercises`` stays light. Each exercise's worked solution is a
function of this module (``solve_<name>``), shown only on request by
``ml.exercises.solution(name)``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..core.validation import short_repr
from . import Exercise, answer_number, read_number, register
from .ex04_wrong_sign import MILLISECONDS
from .ex06_problems import expressions, values_at

import mrac_lesson as ml  # the worked solutions call the package as a reader's notebook does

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


def solve_ct_lyap_P():
    import control as ct

    A_m = ml.companion_matrix((3, 4))       # [[0, 1], [-3, -4]]
    # ct.lyap(A, Q) solves A X + X A^T + Q = 0; with A = A_m^T that is A_m^T X + X A_m = -Q, the lesson's equation
    return ct.lyap(A_m.T, np.eye(2))


register(Exercise(
    name="ct_lyap_P", notebook=NOTEBOOK, level="recall",
    prompt=("python-control's ct.lyap(A, Q) solves A X + X A^T + Q = 0. For A_m = [[0, 1], [-3, -4]] and Q = I, "
            "call it so that it returns the P of A_m^T P + P A_m = -Q, and give that P."),
    checker=_check_ct_lyap,
    wrong_answers=([[5 / 6, -1 / 2], [-1 / 2, 1 / 2]],             # ct.lyap(A_m, I)
                   [[-7 / 6, -1 / 6], [-1 / 6, -1 / 6]],           # ct.lyap(A_m.T, -I)
                   [[7 / 6, 1 / 6], [0.0, 1 / 6]]),                # not symmetric
    hint="a 2x2 nested list, e.g. answer = [[1.0, 0.0], [0.0, 1.0]], or the array ct.lyap returns",
    solution=solve_ct_lyap_P))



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


def solve_environment_tolerances():
    return {
        "plain script": 1e-12,      # the core's RK4 steps on the core's grid: only rounding (about 5e-15) differs
        "adaptive solver": 1e-6,    # other steps: their own error (rtol 1e-8) plus RK4's, up to about 1e-7
        "block diagram": 1e-6,
        "symbolic": 1e-6,
    }


register(Exercise(
    name="environment_tolerances", notebook=NOTEBOOK, level="apply",
    prompt=("Give the tolerance (relative to max(1, max |z_core|)) against the compiled core that suits each of the "
            "plain script, the adaptive solver, the block diagram and the symbolic environment, as a dict."),
    checker=_check_tolerances,
    wrong_answers=({"plain script": 1e-12, "adaptive solver": 1e-12, "block diagram": 1e-12, "symbolic": 1e-12},
                   {"plain script": 1e-6, "adaptive solver": 1e-12, "block diagram": 1e-12, "symbolic": 1e-12},
                   {"plain script": 1e-6, "adaptive solver": 1e-6, "block diagram": 1e-6, "symbolic": 1e-6}),
    hint="a dict, e.g. answer = {'plain script': 1e-3, 'adaptive solver': 1e-3, 'block diagram': 1e-3, "
         "'symbolic': 1e-3}",
    solution=solve_environment_tolerances))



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
    """The answer at each b_p of FACTOR_TEST_GAINS, or a message saying why it cannot be read (the text is read
    with the limits of :func:`.ex06_problems.expressions`, so a huge or endless expression is refused by its size)."""
    import mpmath
    import sympy as sp

    b_p = sp.Symbol("b_p")
    built, problem = expressions(answer, 1, {"b_p": b_p}, "one sympy expression in b_p (or text such as '3*b_p')")
    if problem:
        return None, problem
    values = values_at(built[0], [{b_p: mpmath.mpf(gain)} for gain in FACTOR_TEST_GAINS])
    if not all(v is not None and np.isfinite(v) and abs(v.imag) < 1e-12 for v in values):
        return None, f"the expression {built[0]} is not a finite real number for negative b_p"
    return np.array([v.real for v in values]), None


def _check_wrong_sign_factor(answer):
    given, problem = _factor_values(answer)
    if problem:
        return False, problem
    coefficient, b_p = _wrong_sign_factor()
    right = np.array([float(coefficient.subs(b_p, g)) for g in FACTOR_TEST_GAINS])
    gains = np.array(FACTOR_TEST_GAINS)
    if _close(given, right):
        return True, (f"the sympy derivation finds {coefficient}: with b_p < 0 and s_hat = +1, b_p - |b_p| s_hat = "
                      "b_p - (-b_p) = 2 b_p, negative here, and it multiplies sigma_e theta~^T omega, which has no "
                      "fixed sign. The order n does not enter.")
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


def solve_wrong_sign_factor():
    import sympy as sp

    b_p = sp.Symbol("b_p", negative=True)
    s_hat = 1                                # the implemented sign, opposite to sgn b_p = -1
    return sp.simplify(b_p - sp.Abs(b_p) * s_hat)   # |b_p| = -b_p, so c = 2 b_p (for every order n)


register(Exercise(
    name="wrong_sign_factor", notebook=NOTEBOOK, level="analyse",
    prompt=("A plant of order 3 has b_p < 0, but the law implements s_hat = +1. In V_dot = -1/2 e^T Q e + "
            "c sigma_e theta~^T omega, what is c? Give a sympy expression in b_p."),
    checker=_check_wrong_sign_factor,
    wrong_answers=("2*Abs(b_p)", "0", "b_p"),
    hint="an expression in b_p, e.g. answer = '3*b_p' or, with sympy, 3 * sp.Symbol('b_p')",
    solution=solve_wrong_sign_factor))



# -- analyse: RK4's step limit for a tenfold-larger Gamma (moved here from 05_second_order_example) -------------

STEP_LIMIT_GAMMA = (80.0, 80.0, 50.0)      # ten times the lesson's diag(8, 8, 5)
STEP_LIMIT_BAND = (0.4, 0.6)               # accepted h*rho at the answer's dt: within 20 % of the limit 0.5


@lru_cache(maxsize=None)
def step_limit_run(dt: float):
    """The lesson's example with :data:`STEP_LIMIT_GAMMA` and RK4 step ``dt``."""
    return ml.simulate(Gamma=STEP_LIMIT_GAMMA, dt=dt)


def lesson_step_limit() -> float:
    """The same limit for the lesson's own Gamma = diag(8, 8, 5) (section 4 of the notebook: about 0.12 s)."""
    from ..core.simulation import H_RHO_LIMIT

    base = ml.simulate(dt=0.002)
    return 0.002 * H_RHO_LIMIT / base.h_rho


def step_limit() -> float:
    """The dt at which ``h rho`` reaches the RK4 trust limit, scaled from a run at the lesson's dt."""
    from ..core.simulation import H_RHO_LIMIT

    base = step_limit_run(0.002)
    return 0.002 * H_RHO_LIMIT / base.h_rho


def _check_step_limit(answer):
    value, problem = answer_number(answer, "the step dt in seconds", parse_text=True)
    if problem:
        return False, problem
    if value <= 0:
        return False, "a time step is positive"
    limit = step_limit()
    if abs(value / MILLISECONDS - limit) <= 0.2 * limit:
        return False, (f"{value:g} looks like milliseconds: dt is asked in seconds, and {value:g} ms is "
                       f"{value / MILLISECONDS:g} s. Write it in seconds.")
    if value > 2.0:
        return False, f"dt = {value:g} s is more than a tenth of the 20 s run; look for a dt of a few hundredths"
    res = step_limit_run(round(value, 6))
    lo, hi = STEP_LIMIT_BAND
    lesson_limit = lesson_step_limit()
    if abs(value - lesson_limit) <= 0.1 * lesson_limit:
        return False, (f"{value:g} s is the limit for the lesson's Gamma = diag(8, 8, 5) (section 4); with ten times "
                       f"the gain RK4 measures h·rho = {res.h_rho:.3g} there. Measure h·rho with the larger Gamma.")
    if abs(value - lesson_limit / 10) <= 0.1 * lesson_limit / 10:
        return False, (f"{value:g} s is the limit for the lesson's Gamma divided by ten, as if the loop's fastest rate "
                       f"grew in proportion to Gamma; it grows more slowly (h·rho = {res.h_rho:.3g} at your step). "
                       "Measure h·rho once with the larger Gamma, then scale in dt alone.")
    where = f"at dt = {value:g} s RK4 measures h·rho = {res.h_rho:.3g} (status {res.status})"
    if lo <= res.h_rho <= hi:
        return True, (f"{where}: right at the limit h·rho = 0.5, which RK4 reaches near dt = {limit:.3g} s. "
                      "Ten times Gamma does not mean a step ten times smaller: the loop's fastest rate grows "
                      "more slowly.")
    if res.h_rho < lo:
        return False, (f"{where}: still trustworthy, with room to spare. The question is where it STOPS being "
                       "trustworthy (h·rho = 0.5); try larger steps and watch res.status and res.h_rho.")
    return False, (f"{where}: past the limit 0.5, RK4 no longer vouches for its numbers"
                   f"{' (status 2)' if res.status == 2 else ''}. Try smaller steps.")


def solve_rk4_step_limit():
    probe = ml.simulate(Gamma=[80, 80, 50])    # one run at the lesson's dt = 0.002 s
    # for a given loop h rho grows in proportion to the step h: scale it to the limit 0.5
    return probe.dt * 0.5 / probe.h_rho


register(Exercise(
    name="rk4_step_limit", notebook=NOTEBOOK, level="analyse",
    prompt=("Make Gamma ten times larger, diag(80, 80, 50). Find the RK4 step dt (in s) at which the run stops being "
            "trustworthy, i.e. h·rho reaches 0.5 (res.status turns 2); within 20 %."),
    checker=_check_step_limit,
    wrong_answers=(0.002, 0.0122, 0.12, 27.0),
    hint="one step in seconds, e.g. answer = 0.01",
    solution=solve_rk4_step_limit,
))


# -- transfer: the sign that repairs a miswired error junction --------------------------------------------------

MISWIRED_INPUTS = ("x_m", "-x")      # the colleague's junction: e' = x_m - x = -e


def _repairing_sign():
    from ..core.spec import LESSON_EXAMPLE

    # e' = -e flips sigma_e, so the law -s_hat Gamma omega sigma_e' = +s_hat Gamma omega sigma_e acts like the sign
    # -s_hat: the loop is the lesson's (sgn b_p) when -s_hat = sgn b_p
    return -float(np.sign(LESSON_EXAMPLE.b_p)), LESSON_EXAMPLE.b_p


def _check_repairing_sign(answer):
    # parse_text: "-1" as text is read too
    value, problem = answer_number(answer, "the implemented sign s_hat (+1 or -1)", parse_text=True)
    if problem:
        return False, problem
    right, b_p = _repairing_sign()
    if value == right:
        return True, (f"the sign s_hat = {right:+g}: the junction x_m - x hands the law -e, so sigma_e changes sign "
                      "and so does the law's right-hand side. Flipping s_hat flips it back: the state [x, x_m, "
                      "theta_hat] is the lesson's, sample for sample (the diagram's e output is its negative).")
    if value == -right:
        return False, (f"with s_hat = {-right:+g} the miswired law pushes theta_hat the wrong way: sigma_e has the "
                       "wrong sign, which is the wrong-sign loop of 04_wrong_sign, and it blows up near 1.44 s.")
    if value == 0:
        return False, "s_hat = 0 switches adaptation off; the law needs a sign, +1 or -1."
    return False, f"s_hat is a sign: +1 or -1, not {value:g}. Which one undoes the junction's sign flip?"


def solve_miswired_junction_sign():
    b_p = ml.LESSON_EXAMPLE.b_p
    # the junction x_m - x hands the law -e, so sigma_e and with it the law's right-hand side change sign:
    # -s_hat Gamma omega (-sigma_e) = -(-s_hat) Gamma omega sigma_e, the correct law with the sign -s_hat.
    # The loop is the lesson's when -s_hat = sgn b_p:
    return -np.sign(b_p)


register(Exercise(
    name="miswired_junction_sign", notebook=NOTEBOOK, level="transfer",
    prompt=("A colleague wires the error junction as ct.summing_junction(inputs=['x_m', '-x'], ...) in the lesson's "
            "loop (b_p = 2). Which implemented sign s_hat makes the miswired diagram track exactly like the lesson's?"),
    checker=_check_repairing_sign, wrong_answers=(1.0, 0.0, 2.0),
    hint="one number, e.g. answer = 1",
    solution=solve_miswired_junction_sign))
