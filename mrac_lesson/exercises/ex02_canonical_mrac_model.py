"""Exercises of ``02_canonical_mrac_model``: the matching equations, the error model, the closed loop.

* ``matching_rows`` (recall): which rows of ``A_p`` the feedback ``b_p b0 theta_x^T`` can change;
* ``matching_new_plant`` (apply): ``theta*`` for a new plant and model, with a negative gain;
* ``error_model_rate`` (apply): ``e_dot`` from the error model at one instant;
* ``closed_loop_rhs`` (analyse): the closed-loop right-hand side written by the reader, compared at
  random states with :func:`mrac_lesson.dynamics.closed_loop_rhs`;
* ``unmatchable_entries`` (transfer): a plant that is not in canonical form, and the entries no
  ``theta_x`` can match.

Every checker compares the answer with values computed by the package (``matching_parameters``,
``closed_loop_rhs``, ``ClosedLoop``), never with a number written here. Each exercise's worked solution is
a function of this module (``*_solution``), shown by ``ml.exercises.solution(name)``.
"""

from __future__ import annotations

import numpy as np

from ..core.closed_loop import ClosedLoop
from ..core.design import matching_parameters
from ..core.dynamics import closed_loop_rhs
from ..core.errors import MatchingError
from ..core.spec import LESSON_EXAMPLE
from ..core.systems import companion_matrix, input_vector
from . import Exercise, read_numbers as _numbers, register

NOTEBOOK = "02_canonical_mrac_model"


#: relative (and absolute) tolerance of the numeric answers: "exact or at least 4 significant digits"
RTOL = 1e-3


def _close(a, b, tol=RTOL) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=tol, atol=tol))


def _whole_numbers(answer, what: str) -> list[int]:
    """A whole number or a list of them (row numbers, entries)."""
    if isinstance(answer, (str, bytes)):
        raise ValueError(f"give {what} as whole numbers, not as text")
    try:
        arr = np.atleast_1d(np.asarray(answer, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"give {what} as a flat list of whole numbers, e.g. [1, 2]") from None
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.ravel()            # [[4]] or a column: the same list
    if arr.ndim != 1 or not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
        raise ValueError(f"give {what} as whole numbers, e.g. [1, 2]")
    return sorted({int(v) for v in arr})


# ---------------------------------------------------------------------------------------------------------------
# 1. recall: which rows of A_p can matching change?

ROWS_ORDER = 4


def _check_matching_rows(answer):
    rows = _whole_numbers(answer, "the row numbers")
    if not rows:
        raise ValueError("the list is empty: give the numbers of the rows theta_x can change, e.g. [1, 2]")
    b0 = input_vector(ROWS_ORDER)
    changed = sorted(int(i) + 1 for i in np.flatnonzero(b0))          # the rows where b0 is not zero
    if rows == changed:
        return True, (f"the outer product b0 theta_x^T is zero except in row {changed[0]}, so the first {ROWS_ORDER - 1} rows "
                      "of A_p must already equal those of A_m")
    if rows == [c - 1 for c in changed]:
        return False, (f"you seem to count rows from 0; count from 1: the last of {ROWS_ORDER} rows is row "
                       f"{ROWS_ORDER}")
    if len(rows) > 1:
        return False, (f"the vector b0 = {b0.astype(int).tolist()}^T has zeros in its first {ROWS_ORDER - 1} entries, so the "
                       "outer product b0 theta_x^T has zero rows there: only one row can change")
    return False, (f"row {rows[0] if rows else '?'} is a chain row (x_i_dot = x_(i+1)) that the input never reaches; "
                   "the input enters where b0 has its 1")


def matching_rows_solution():
    b0 = input_vector(4)                       # [0, 0, 0, 1]
    # row i of the outer product b0 theta_x^T is b0[i] * theta_x^T: zero except where b0 has its 1
    return [int(i) + 1 for i in np.flatnonzero(b0)]


register(Exercise(
    name="matching_rows", notebook=NOTEBOOK, level="recall",
    prompt=(f"A plant of order {ROWS_ORDER} in controllable canonical form, x_dot = A_p x + b_p b0 u with "
            "b0 = [0, 0, 0, 1]^T, is given the feedback u = theta_x^T x. Which rows of A_p + b_p b0 theta_x^T "
            "can the choice of theta_x change? Give the row numbers, counted from 1, as a list of whole numbers "
            "(exact)."),
    checker=_check_matching_rows,
    wrong_answers=([1, 2, 3, 4], [3], [1]),
    hint="a list of whole numbers such as [1, 2]",
    solution=matching_rows_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 2. apply: theta* for a new plant and model

NEW_PLANT = dict(a_p=(3.0, 1.0), b_p=-0.5, a_m=(9.0, 6.0), b_m=9.0)


def new_plant_theta_star(b_p=None) -> np.ndarray:
    """``theta*`` of the exercise's plant and model (with another ``b_p`` if given), by the package."""
    p = NEW_PLANT
    return matching_parameters(companion_matrix(p["a_p"]), p["b_p"] if b_p is None else b_p,
                               companion_matrix(p["a_m"]), p["b_m"])


def _check_matching_new_plant(answer):
    theta = _numbers(answer, (3,), "three numbers [theta_x1*, theta_x2*, theta_r*]")
    star = new_plant_theta_star()
    b_p = NEW_PLANT["b_p"]
    if _close(theta, star):
        return True, "each theta_xi* = (a_i - a_mi) / b_p and theta_r* = b_m / b_p, with b_p = -0.5 itself"
    if _close(theta, new_plant_theta_star(abs(b_p))):
        return False, ("every sign is flipped: you divided by |b_p| = 0.5, but the matching equations contain b_p "
                       "itself, which is negative here")
    if _close(theta, star * b_p):
        return False, "these are b_p theta*: divide by b_p = -0.5 to get theta*"
    if _close(theta, star * b_p * b_p):
        return False, ("you multiplied by b_p = -0.5 where the matching equations divide by it: b_p theta_xi* = "
                       "a_i - a_mi gives theta_xi* = (a_i - a_mi) / b_p")
    if _close(theta[:2], -star[:2]) and _close(theta[2], star[2]):
        return False, ("your theta_r* is right; theta_x* has the wrong sign: the last row gives -a_i + b_p theta_xi* = "
                       "-a_mi, so theta_xi* = (a_i - a_mi) / b_p (not a_mi - a_i)")
    if _close(theta[[1, 0, 2]], star):
        return False, "the numbers are right but in the wrong order: [theta_x1*, theta_x2*, theta_r*]"
    if _close(theta[:2], star[:2]):
        return False, "your theta_x* is right; theta_r* solves b_p theta_r* = b_m"
    if _close(theta[2], star[2]):
        return False, "your theta_r* is right; theta_x* solves the last row: -a_i + b_p theta_xi* = -a_mi"
    return False, ("write the last row of A_p + b_p b0 theta_x^T = A_m entry by entry "
                   "(-a_i + b_p theta_xi* = -a_mi), and b_p theta_r* = b_m")


def matching_new_plant_solution():
    a_p, b_p, a_m, b_m = np.array([3.0, 1.0]), -0.5, np.array([9.0, 6.0]), 9.0
    theta_x = (a_p - a_m) / b_p                # the last row: -a_i + b_p theta_xi* = -a_mi
    theta_r = b_m / b_p                        # b_p theta_r* = b_m
    return np.append(theta_x, theta_r)         # ml.matching_parameters gives the same


register(Exercise(
    name="matching_new_plant", notebook=NOTEBOOK, level="apply",
    prompt=("Plant coefficients a_p = (3, 1) (last row of A_p is [-3, -1]) with b_p = -0.5; reference model "
            "a_m = (9, 6) with b_m = 9. Compute theta* = [theta_x1*, theta_x2*, theta_r*] by hand: three numbers, exact "
            "or to at least 4 significant digits (relative error 1e-3 allowed)."),
    checker=_check_matching_new_plant,
    wrong_answers=([-12.0, -10.0, 18.0], [-6.0, -5.0, 9.0], [-12.0, -10.0, -18.0]),
    hint="three numbers, e.g. [1.0, 2.0, 3.0]",
    solution=matching_new_plant_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 3. apply: e_dot from the error model at one instant

RATE_POINT = dict(x=(0.3, 0.1), xm=(0.2, 0.3), theta_hat=(0.5, -1.0, 1.0), r=1.0)


def error_rate_at_point(loop: ClosedLoop | None = None) -> np.ndarray:
    """``e_dot = x_dot - x_m_dot`` of the lesson's loop at the exercise's instant, from ``closed_loop_rhs``."""
    loop = ClosedLoop(LESSON_EXAMPLE) if loop is None else loop
    p = RATE_POINT
    z = np.concatenate([p["x"], p["xm"], p["theta_hat"]]).astype(float)
    dz = np.empty_like(z)
    closed_loop_rhs(z, float(p["r"]), loop.params, dz)
    n = loop.order
    return dz[:n] - dz[n:2 * n]


def _check_error_model_rate(answer):
    e_dot = _numbers(answer, (2,), "two numbers [e1_dot, e2_dot]")
    loop = ClosedLoop(LESSON_EXAMPLE)
    right = error_rate_at_point(loop)
    p = RATE_POINT
    e = np.subtract(p["x"], p["xm"])
    omega = np.append(p["x"], p["r"])
    A_m, b_p, b0 = loop.model.A_m, loop.plant.b_p, input_vector(2)
    if _close(e_dot, right):
        return True, "the error model gives e_dot = A_m e + b_p b0 theta_tilde^T omega, whose first row is just e1_dot = e2"
    if _close(e_dot, A_m @ e + b_p * b0 * float(np.dot(p["theta_hat"], omega))):
        return False, ("you used theta_hat where the error model has theta_tilde = theta_hat - theta*, "
                       f"theta* = {loop.theta_star.tolist()}")
    if _close(e_dot, A_m @ e + b_p * float(np.dot(np.subtract(p["theta_hat"], loop.theta_star), omega))):
        return False, "the parameter-error term enters through b0 = [0, 1]^T: only the second row gets it"
    if _close(e_dot, A_m @ e + b0 * float(np.dot(np.subtract(p["theta_hat"], loop.theta_star), omega))):
        return False, "the parameter-error channel is multiplied by b_p = 2"
    if _close(e_dot, -A_m @ e + b_p * b0 * float(np.dot(np.subtract(p["theta_hat"], loop.theta_star), omega))):
        return False, "the tracking error is e = x - x_m (plant minus model); you used x_m - x"
    if _close(e_dot[::-1], right):
        return False, "the numbers are right but in the wrong order: [e1_dot, e2_dot]"
    if _close(e_dot[0], right[0]):
        return False, "your e1_dot is right; in e2_dot combine -4 e1 - 4 e2 with b_p theta_tilde^T omega"
    return False, ("first e = x - x_m, theta_tilde = theta_hat - theta*, omega = [x; r], then "
                   "e_dot = A_m e + b_p b0 theta_tilde^T omega")


def error_model_rate_solution():
    loop = ClosedLoop(LESSON_EXAMPLE)
    x, x_m, theta_hat, r = np.array([0.3, 0.1]), np.array([0.2, 0.3]), np.array([0.5, -1.0, 1.0]), 1.0
    e = x - x_m                                               # (0.1, -0.2)
    theta_tilde = theta_hat - loop.theta_star                 # (2, 0.4, -1)
    omega = np.append(x, r)                                   # (0.3, 0.1, 1)
    return loop.model.A_m @ e + loop.plant.b_p * input_vector(2) * (theta_tilde @ omega)


register(Exercise(
    name="error_model_rate", notebook=NOTEBOOK, level="apply",
    prompt=("In the lesson's loop (A_m = [[0, 1], [-4, -4]], b_p = 2, theta* = (-1.5, -1.4, 2)) at one instant "
            "x = (0.3, 0.1), x_m = (0.2, 0.3), theta_hat = (0.5, -1, 1) and r = 1. Compute e_dot = "
            "[e1_dot, e2_dot] from the error model: two numbers, exact or to at least 4 significant digits (relative "
            "error 1e-3 allowed)."),
    checker=_check_error_model_rate,
    wrong_answers=([-0.2, 2.5], [-0.92, -0.32], [-0.2, 0.04], [0.2, -1.12]),
    hint="two numbers, e.g. [0.1, -0.2]",
    solution=error_model_rate_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 4. analyse: the closed-loop right-hand side, by the reader

def _rhs_variant(z, r, p, *, law="right", plant_gain=True, error_sign=1.0, sigma="e_P_b0"):
    """The closed loop with one typical mistake (``law``: how theta_hat_dot is formed; ``sigma``: sigma_e)."""
    n = p.A_p.shape[0]
    x, x_m, theta_hat = z[:n], z[n:2 * n], z[2 * n:]
    b0 = input_vector(n)
    omega = np.append(x, r)
    u = float(theta_hat @ omega)
    e = error_sign * (x - x_m)
    sigma_e = float({"e_P_b0": e @ p.Pb0, "e1": e[0], "e_b0": e[-1]}[sigma])
    x_dot = p.A_p @ x + (p.b_p if plant_gain else 1.0) * b0 * u
    x_m_dot = p.A_m @ x_m + p.b_m * b0 * r
    scale, Gamma = {
        "right": (-p.sign_b, p.Gamma),
        "no sign": (-1.0, p.Gamma),
        "b_p": (-p.b_p, p.Gamma),
        "|b_p|": (-abs(p.b_p), p.Gamma),
        "sgn b_p": (-np.sign(p.b_p), p.Gamma),
        "no Gamma": (-p.sign_b, np.eye(n + 1)),
        "diagonal Gamma": (-p.sign_b, np.diag(np.diag(p.Gamma))),
    }[law]
    return np.concatenate([x_dot, x_m_dot, scale * (Gamma @ omega) * sigma_e])


#: Loops the reader's function is tried on: the lesson's, a negative gain, a sign mismatch, a full Gamma, n = 3.
RHS_LOOPS = (
    ("the lesson's loop (b_p = 2, s_b = +1)", {}),
    ("a negative gain (b_p = -3, s_b = -1)", dict(b_p=-3.0, sign_b=-1.0)),
    ("a loop whose implemented sign is wrong (b_p = 2, s_b = -1)", dict(sign_b=-1.0)),
    ("a full adaptation gain (b_p = 0.5, Gamma with off-diagonal entries)",
     dict(b_p=0.5, Gamma=((8.0, 2.0, 1.0), (2.0, 6.0, 0.5), (1.0, 0.5, 5.0)))),
    ("a third-order plant (a_p = (2, 3, 1), a_m = (8, 12, 6), b_p = 1.5)",
     dict(a_p=(2.0, 3.0, 1.0), a_m=(8.0, 12.0, 6.0), b_m=8.0, b_p=1.5)),
)

#: Typical mistakes, tried in this order. Where two give the same numbers on one loop, the one the earlier loops
#: would already have caught comes second (on the wrong-sign loop sgn(b_p) = +1 looks like "no sign", but a law
#: without s_b fails the negative-gain loop first).
_RHS_DIAGNOSES = {
    ("law", "sgn b_p"): ("your law reads the plant's sign from b_p; the controller implements s_b (p.sign_b), "
                         "which is all it knows, even when it is wrong"),
    ("law", "no sign"): "your theta_hat_dot ignores s_b: the law is theta_hat_dot = -s_b Gamma omega sigma_e",
    ("law", "|b_p|"): ("your law uses the plant's gain (b_p or |b_p|), which the controller does not know: only "
                       "the known sign enters, theta_hat_dot = -s_b Gamma omega sigma_e"),
    ("law", "b_p"): ("your law uses the plant's gain b_p, which the controller does not know: only the known sign "
                     "enters, theta_hat_dot = -s_b Gamma omega sigma_e"),
    ("law", "no Gamma"): "your theta_hat_dot leaves out Gamma: theta_hat_dot = -s_b Gamma omega sigma_e",
    ("law", "diagonal Gamma"): ("you used only the diagonal of Gamma (elementwise product); Gamma is a matrix: "
                                "use Gamma @ omega"),
    ("error_sign", -1.0): "your sigma_e has the wrong sign: e = x - x_m (plant minus model), sigma_e = e^T P b0",
    ("sigma", "e1"): ("your sigma_e is e_1, the first component of the error alone; the filtered error weighs every "
                      "component by P b0: sigma_e = e^T P b0, i.e. (x - x_m) @ p.Pb0"),
    ("sigma", "e_b0"): ("your sigma_e is e^T b0, the last component of the error: P is missing, "
                        "sigma_e = e^T P b0, i.e. (x - x_m) @ p.Pb0"),
    ("plant_gain", False): "your plant row leaves out b_p: x_dot = A_p x + b_p b0 u",
}


def _rhs_mismatch(f, rng):
    """``None`` if ``f`` agrees with ``closed_loop_rhs`` everywhere tried, else ``(loop description, message)``."""
    for description, changes in RHS_LOOPS:
        loop = ClosedLoop(LESSON_EXAMPLE.replace(**changes))
        p = loop.params
        m = 3 * loop.order + 1
        for _ in range(4):
            z = rng.uniform(-1.5, 1.5, m)
            r = float(rng.uniform(-1.5, 1.5))
            expected = np.empty(m)
            closed_loop_rhs(z, r, p, expected)
            try:
                returned = f(z.copy(), r, p)
            except Exception as exc:  # the reader's function: say where it stopped, in words
                assumed = (" Did your code assume n = 2? Take n = p.A_p.shape[0] and slice z with it."
                           if loop.order != 2 else "")
                raise ValueError(f"your function stopped when called for {description}: "
                                 f"{str(exc).rstrip('.')}.{assumed}") from None
            if returned is None:
                raise ValueError("your function returned nothing (None): end it with "
                                 "return np.concatenate([x_dot, x_m_dot, theta_hat_dot])")
            if isinstance(returned, (list, tuple)) and len(returned) == 3 and all(np.ndim(part) == 1
                                                                                 for part in returned):
                returned = np.concatenate([np.asarray(part, dtype=float) for part in returned])  # the three parts
            got = _numbers(returned, (m,), f"z_dot for {description} as {m} numbers (3n + 1 with n = "
                                           f"{loop.order})")
            if _close(got, expected, 1e-9):
                continue
            for (key, value), message in _RHS_DIAGNOSES.items():
                if _close(got, _rhs_variant(z, r, p, **{key: value}), 1e-9):
                    return description, message
            n = loop.order
            wrong = [name for name, sl in (("x_dot", slice(0, n)), ("x_m_dot", slice(n, 2 * n)),
                                           ("theta_hat_dot", slice(2 * n, m)))
                     if not _close(got[sl], expected[sl], 1e-9)]
            return description, (f"{' and '.join(wrong)} {'differ' if len(wrong) > 1 else 'differs'} from the "
                                 "package's at z = "
                                 f"{np.round(z, 3).tolist()}, r = {r:.3f}")
    return None


def _check_closed_loop_rhs(f):
    if not callable(f):
        raise ValueError("give a function f(z, r, p) that returns z_dot")
    found = _rhs_mismatch(f, np.random.default_rng(2024))
    if found is None:
        return True, (f"your right-hand side agrees with the package's at 20 random states of "
                      f"{len(RHS_LOOPS)} loops, negative gain, wrong sign and n = 3 included")
    description, message = found
    return False, f"for {description}: {message}"


def _wrong_rhs(**mistake):
    def f(z, r, p):
        return _rhs_variant(np.asarray(z), r, p, **mistake)
    f.__name__ = f"rhs_with_{'_'.join(str(v) for v in mistake.values())}"
    return f


def closed_loop_rhs_solution():
    def rhs(z, r, p):
        n = p.A_p.shape[0]
        x, x_m, theta_hat = z[:n], z[n:2 * n], z[2 * n:]
        b0 = input_vector(n)
        omega = np.append(x, r)                     # regressor [x; r]
        u = theta_hat @ omega                       # control
        sigma_e = (x - x_m) @ p.Pb0                 # filtered error e^T P b0
        x_dot = p.A_p @ x + p.b_p * b0 * u          # the simulated plant knows b_p
        x_m_dot = p.A_m @ x_m + p.b_m * b0 * r
        theta_hat_dot = -p.sign_b * (p.Gamma @ omega) * sigma_e   # the law knows only the sign s_b
        return np.concatenate([x_dot, x_m_dot, theta_hat_dot])
    return rhs


register(Exercise(
    name="closed_loop_rhs", notebook=NOTEBOOK, level="analyse",
    prompt=("Write the closed loop's right-hand side yourself: a function f(z, r, p) returning z_dot for "
            "z = [x, x_m, theta_hat] and the command r, where p holds A_p, b_p, A_m, b_m, Pb0, Gamma and "
            "sign_b (p = loop.params). It is compared at random states with the package's, on several loops, and "
            "must agree to rounding (relative 1e-9)."),
    checker=_check_closed_loop_rhs,
    wrong_answers=(_wrong_rhs(law="no sign"), _wrong_rhs(law="|b_p|"), _wrong_rhs(law="b_p"),
                   _wrong_rhs(law="no Gamma"), _wrong_rhs(law="diagonal Gamma"), _wrong_rhs(error_sign=-1.0),
                   _wrong_rhs(sigma="e1"), _wrong_rhs(sigma="e_b0")),
    hint="a function of (z, r, p) returning an array of 3n + 1 numbers",
    solution=closed_loop_rhs_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 5. transfer: a plant that is not in canonical form

SKEW_PLANT = dict(A_p=((-1.0, 1.0), (0.0, -2.0)), b_p=2.0)


def unmatchable() -> list[tuple[int, int]]:
    """Entries (row, column), from 1, of ``A_p - A_m`` that no ``theta_x`` reaches (the first n-1 rows)."""
    loop = ClosedLoop(LESSON_EXAMPLE)
    gap = np.asarray(SKEW_PLANT["A_p"]) - loop.model.A_m
    rows, cols = np.nonzero(np.abs(gap[:-1]) > 1e-12)
    return [(int(i) + 1, int(j) + 1) for i, j in zip(rows, cols)]


def _entries(answer) -> list[tuple[int, int]]:
    if isinstance(answer, (str, bytes)):
        raise ValueError("give the entries as (row, column) pairs of whole numbers, not as text")
    try:
        arr = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("give the entries as a list of (row, column) pairs, e.g. [(2, 1)]") from None
    if arr.size == 0:
        return []
    arr = arr.reshape(-1, 2) if 1 <= arr.ndim <= 2 and arr.shape[-1] == 2 else None
    if arr is None or not np.all(arr == np.round(arr)):
        raise ValueError("give the entries as a list of (row, column) pairs, e.g. [(2, 1)]")
    return sorted({(int(i), int(j)) for i, j in arr})


def _check_unmatchable_entries(answer):
    entries = _entries(answer)
    right = unmatchable()
    loop = ClosedLoop(LESSON_EXAMPLE)
    try:
        matching_parameters(SKEW_PLANT["A_p"], SKEW_PLANT["b_p"], loop.model.A_m, loop.model.b_m)
        refused = False
    except MatchingError:
        refused = True
    if entries == right:
        return True, ("the product b_p b0 theta_x^T only writes into the last row, so the first row of A_p must already "
                      "equal A_m's; here it does not, and ml.matching_parameters refuses this plant"
                      + ("" if refused else " (it should; please report)"))
    if entries == [(i - 1, j - 1) for i, j in right]:
        return False, "count rows and columns from 1, as in the prompt"
    if not entries:
        return False, ("if every entry could be matched, theta* would exist, but ml.matching_parameters refuses "
                       "this plant: compare the first row of A_p with the first row of A_m")
    last = [e for e in entries if e[0] == 2]
    if last:
        return False, (f"{last} are in the last row, which theta_x sets freely (one free entry of theta_x per "
                       "column): the trouble is elsewhere")
    extra = [e for e in entries if e not in right]
    if extra:
        return False, f"{extra} already agree with A_m (compare the numbers), so nothing needs matching there"
    return False, "some entries are missing: check every entry of the first row"


def unmatchable_entries_solution():
    A_p = np.array([[-1.0, 1.0], [0.0, -2.0]])
    A_m = companion_matrix([4.0, 4.0])
    gap = A_p - A_m
    # b_p b0 theta_x^T writes into the last row only, where theta_x sets both entries freely;
    # the entries of the other rows that differ can never be matched
    rows, cols = np.nonzero(gap[:-1])
    return [(int(i) + 1, int(j) + 1) for i, j in zip(rows, cols)]


register(Exercise(
    name="unmatchable_entries", notebook=NOTEBOOK, level="transfer",
    prompt=("A plant x_dot = A_p x + b_p b0 u with A_p = [[-1, 1], [0, -2]], b_p = 2 and b0 = [0, 1]^T (not in "
            "canonical form) should match the lesson's A_m = [[0, 1], [-4, -4]]. Which entries (row, column), "
            "counted from 1, of A_p + b_p b0 theta_x^T - A_m can no choice of theta_x make zero? Give a list of "
            "(row, column) pairs of whole numbers (exact)."),
    checker=_check_unmatchable_entries,
    wrong_answers=([], [(2, 1), (2, 2)], [(1, 1), (1, 2)], [(0, 0)]),
    hint="a list of (row, column) pairs such as [(2, 1)]",
    solution=unmatchable_entries_solution,
))
