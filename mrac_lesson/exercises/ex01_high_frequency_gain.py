"""Exercises of ``01_high_frequency_gain``: the high-frequency gain, the relative degree and the control direction.

Five exercises, from recall to transfer:

``kp_rho_factored`` (recall)
    ``(k_p, rho)`` of a transfer function given in factored form.
``classify_gain_sets`` (apply)
    Each admissible gain interval labelled ``"B+"``, ``"B-"`` or ``"neither"``.
``all_pole_realization`` (apply)
    The canonical realization ``(a, b)`` of an all-pole plant.
``step_initial_direction`` (analyse)
    Which way a step response starts, at which derivative, and which way it settles.
``stable_plant_signs_differ`` (transfer)
    A stable, proper plant ``(num, den)`` whose DC gain and high-frequency gain differ in sign.

Every expected value is computed by the package (:func:`~mrac_lesson.systems.high_frequency_gain`,
:func:`~mrac_lesson.systems.relative_degree`, :func:`~mrac_lesson.systems.canonical_realization`,
:class:`~mrac_lesson.systems.SignDefiniteSet`, :func:`~mrac_lesson.design.is_hurwitz`), never typed in.
Polynomials are numpy-style coefficient lists, highest power first (``a`` of a realization is constant term
first, as ``a_p``); a column (or a one-row matrix) where a list is meant is read as the list, and a number
written as text (``"2"``) as the number. Each exercise's worked solution is a function of this module
(``solve_<name>``), shown only on request by ``ml.exercises.solution(name)``.
"""

from __future__ import annotations

import numpy as np

import mrac_lesson as ml  # the worked solutions call the package as a reader's notebook does

from ..core.design import is_hurwitz
from ..core.errors import MRACInputError
from ..core.systems import SignDefiniteSet, canonical_realization, companion_matrix, high_frequency_gain, relative_degree
from ..core.validation import short_repr
from . import Exercise, register

NOTEBOOK = "01_high_frequency_gain"
#: tolerance of the numeric answers; the prompts say "exact or at least 4 significant digits"
RTOL = 1e-3


def _close(x, y) -> bool:
    return bool(abs(x - y) <= RTOL * max(1.0, abs(y)))


def _number(value, what: str) -> float:
    """One finite real number, or a ValueError saying what ``what`` should be.

    A number written as text (``"2"``, ``" -3.0 "``) is read as the number: the slip is in the quotes, not the idea.
    """
    if isinstance(value, str):
        try:
            value = float(value.strip())
        except ValueError:
            raise ValueError(f"{what} must be a number, got {short_repr(value)}") from None
    if isinstance(value, bytes) or value is None or isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{what} must be a number, got {short_repr(value)}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be one real number, got {short_repr(value)}") from None
    if array.size != 1 or np.iscomplexobj(array):
        raise ValueError(f"{what} must be one real number, got {short_repr(value)}")
    try:
        number = float(array.reshape(()).item())  # a sympy or fractions number is read as its value
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be one real number, got {short_repr(value)}") from None
    if not np.isfinite(number):
        raise ValueError(f"{what} must be finite, got {number!r}")
    return number


def _flat(answer, n: int):
    """``answer`` as a flat sequence when it is ``n`` numbers written as a column or a one-row matrix.

    Anything else (a ragged pair such as ``(a, b)`` with a list inside, text, ...) is returned as given.
    """
    if isinstance(answer, (str, bytes, dict)):
        return answer
    try:
        array = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return answer
    if array.shape in ((n, 1), (1, n)):
        return array.ravel()
    return answer


def _items(answer, n: int, names: str):
    """The ``n`` items of an answer such as ``(k_p, rho)``, or a ValueError naming them (the hint gives an example)."""
    answer = _flat(answer, n)
    if isinstance(answer, (str, bytes, dict)) or not hasattr(answer, "__len__") or len(answer) != n:
        raise ValueError(f"expected {names}; got {short_repr(answer)}")
    return tuple(answer[k] for k in range(n))


def _pair(answer, names: str):
    """The two items of a pair answer, or a ValueError naming the format."""
    return _items(answer, 2, f"the pair {names}")


def _poly(value, what: str, order: str = "highest power first") -> np.ndarray:
    """A coefficient list of finite reals, in ``order`` (as the message says); a column or a one-row matrix is read
    as the list."""
    if isinstance(value, (str, bytes)) or value is None:
        raise ValueError(f"{what} must be a list of coefficients such as [1.0, 3.0, 2.0], got {short_repr(value)}")
    try:
        array = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a list of real coefficients such as [1.0, 3.0, 2.0], "
                         f"got {short_repr(value)}") from None
    if array.ndim == 2 and 1 in array.shape:
        array = array.ravel()  # a column (or a one-row matrix) of coefficients is the same list
    if array.ndim != 1 or not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be a flat list of finite coefficients, {order}; got {short_repr(value)}")
    return array


def _sign_word(x: float) -> str:
    return "positive" if x > 0 else "negative"


# --- 1. k_p and rho from a factored transfer function (recall) -------------------------------------------

#: G(s) = -3 (s - 1) / ((s + 2)(s^2 + 2 s + 5))
FACTORED_NUM = -3.0 * np.poly([1.0])
FACTORED_DEN = np.polymul([1.0, 2.0], [1.0, 2.0, 5.0])
FACTORED_TEXT = "G(s) = -3 (s - 1) / ((s + 2)(s^2 + 2 s + 5))"


def _check_kp_rho(answer):
    k_given, rho_given = _pair(answer, "(k_p, rho)")
    k_given = _number(k_given, "k_p")
    rho_given = _number(rho_given, "rho")
    k_p = high_frequency_gain(FACTORED_NUM, FACTORED_DEN)
    rho = relative_degree(FACTORED_NUM, FACTORED_DEN)
    deg_n, deg_d = len(np.trim_zeros(FACTORED_NUM, "f")) - 1, len(np.trim_zeros(FACTORED_DEN, "f")) - 1
    dc_gain = np.polyval(FACTORED_NUM, 0.0) / np.polyval(FACTORED_DEN, 0.0)
    lead_n = np.trim_zeros(FACTORED_NUM, "f")[0]
    k_ok, rho_ok = _close(k_given, k_p), rho_given == rho
    if k_ok and rho_ok:
        return True, (f"the leading coefficients give k_p = {lead_n:g}/1 = {k_p:g} and the degrees give "
                      f"rho = {deg_d} - {deg_n} = {rho}.")
    if _close(rho_given, k_p) and k_given == rho:
        return False, (f"the two are in the other order: the answer is the pair (k_p, rho), k_p first; you gave "
                       f"rho = {k_given:g} first and k_p = {rho_given:g} second.")
    parts = []
    if not rho_ok:
        if rho_given == -rho:
            parts.append(f"rho is deg D - deg N = {deg_d} - {deg_n}, not deg N - deg D: it is never negative "
                         "for a proper plant")
        elif rho_given == deg_d:
            parts.append(f"{rho_given:g} is the degree of the denominator alone; rho is deg D - deg N = "
                         f"{deg_d} - {deg_n}")
        elif rho_given != round(rho_given) or rho_given < 0:
            parts.append("rho is a whole number, deg D - deg N")
        else:
            parts.append(f"rho is deg D - deg N: multiply the factors out, the denominator has degree {deg_d} "
                         f"and the numerator degree {deg_n}")
    if not k_ok:
        if _close(k_given, -k_p):
            parts.append(f"k_p has the wrong sign: the leading coefficient of the numerator is {lead_n:g} "
                         f"(the {lead_n:g} in front times the s of (s - 1)), the denominator's is +1")
        elif _close(abs(k_given), abs(dc_gain)):
            parts.append(f"you gave the DC gain G(0) = {dc_gain:g}, not the high-frequency gain: k_p = "
                         "lim s^rho G(s) keeps the highest powers, not the constant terms")
        elif k_given != 0.0 and _close(1.0 / k_given, k_p):
            parts.append(f"the ratio is upside down: k_p is the numerator's leading coefficient over the "
                         f"denominator's, {lead_n:g}/1, not 1/({lead_n:g})")
        else:
            parts.append("k_p is the ratio of the leading coefficients of the numerator and the denominator "
                         "once the factors are multiplied out")
    if rho_ok:
        return False, "your rho is right, but " + parts[0] + "."
    if k_ok:
        return False, "your k_p is right, but " + parts[0] + "."
    return False, "two things to fix: " + "; ".join(parts) + "."


def solve_kp_rho_factored():
    num = np.polymul([-3.0], [1.0, -1.0])          # -3 (s - 1) = -3 s + 3: degree 1, leading coefficient -3
    den = np.polymul([1.0, 2.0], [1.0, 2.0, 5.0])  # (s + 2)(s^2 + 2 s + 5) = s^3 + 4 s^2 + 9 s + 10: degree 3
    k_p = ml.high_frequency_gain(num, den)          # leading coefficients: -3 / 1
    rho = ml.relative_degree(num, den)              # deg D - deg N = 3 - 1
    return k_p, rho


register(Exercise(
    name="kp_rho_factored",
    notebook=NOTEBOOK,
    level="recall",
    prompt=(f"Give (k_p, rho) for {FACTORED_TEXT}: k_p exact or to at least 4 significant digits (relative "
            "error 1e-3 allowed), rho a whole number."),
    checker=_check_kp_rho,
    wrong_answers=((3.0, 2), (0.3, 2), (-3.0, 3), (-3.0, 1), (-0.3, 3), (2, -3.0), (-1 / 3, 2), (-3.0, -2)),
    hint="answer with a pair of numbers, e.g. answer = (1.5, 1).",
    solution=solve_kp_rho_factored,
))


# --- 2. B+, B- or neither (apply) ------------------------------------------------------------------------

GAIN_SETS = ((0.5, 4.0), (-3.0, -0.2), (-1.0, 2.0), (0.0, 3.0), (1.5, 1.5))
_LABELS = {"b+": "B+", "+": "B+", "+1": "B+", "positive": "B+", "b_+": "B+", "b +": "B+", "bplus": "B+",
           "b-": "B-", "-": "B-", "-1": "B-", "negative": "B-", "b_-": "B-", "b -": "B-", "bminus": "B-",
           "neither": "neither", "none": "neither", "no": "neither", "0": "neither",
           "not sign-definite": "neither", "not sign definite": "neither"}


def _label_of(value) -> str:
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.reshape(()).item()  # one entry of a column of labels
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
        if value in (1, -1, 0):
            return {1: "B+", -1: "B-", 0: "neither"}[int(value)]
    if isinstance(value, str) and value.strip().lower() in _LABELS:
        return _LABELS[value.strip().lower()]
    raise ValueError(f"each label must be 'B+', 'B-' or 'neither', got {short_repr(value)}")


def _expected_label(lo, hi) -> str:
    try:
        return "B+" if SignDefiniteSet(lo, hi).sign_b > 0 else "B-"
    except MRACInputError:
        return "neither"


def _why(lo, hi, label) -> str:
    if label == "neither":
        if lo == 0.0 or hi == 0.0:
            return ("one end of it is b = 0, a gain with no direction at all; sign-definite needs "
                    "0 < b_lo (or b_hi < 0), so it is neither")
        return "it holds negative and positive gains, so no single s_b fits all of them: neither"
    word = "positive" if label == "B+" else "negative"
    if lo == hi:
        return (f"it is one {word} gain, known exactly; a sign-definite set may be a single point "
                f"(b_lo <= b_hi), so it is {label}")
    return f"every gain in it is {word}, so it is {label}"


def _check_gain_sets(answer):
    if isinstance(answer, (str, bytes, dict)) or not hasattr(answer, "__len__"):
        raise ValueError(f"give a list of {len(GAIN_SETS)} labels, one per interval")
    if isinstance(answer, np.ndarray) and answer.ndim == 2 and 1 in answer.shape:
        answer = answer.ravel()  # a column (or a one-row matrix) of labels is the same list
    if len(answer) != len(GAIN_SETS):
        return False, f"give one label per interval: {len(GAIN_SETS)} labels, got {len(answer)}."
    given = [_label_of(v) for v in answer]
    wrong = []
    for k, ((lo, hi), label) in enumerate(zip(GAIN_SETS, given), start=1):
        expected = _expected_label(lo, hi)
        if label != expected:
            wrong.append(f"interval {k}, [{lo:g}, {hi:g}], is not '{label}': {_why(lo, hi, expected)}")
    if wrong:
        said = "; ".join(wrong)
        return False, f"{len(GAIN_SETS) - len(wrong)} of {len(GAIN_SETS)} right. {said[:1].upper()}{said[1:]}."
    return True, ("all five right: a set is sign-definite when all its gains share one strict sign "
                  "(zero excluded), and only then does the controller know s_b.")


def solve_classify_gain_sets():
    labels = []
    for b_lo, b_hi in [(0.5, 4.0), (-3.0, -0.2), (-1.0, 2.0), (0.0, 3.0), (1.5, 1.5)]:
        if b_lo > 0:            # every gain positive (b_lo <= b_hi): one point is allowed
            labels.append("B+")
        elif b_hi < 0:          # every gain negative
            labels.append("B-")
        else:                   # holds b = 0 or gains of both signs: no single s_b
            labels.append("neither")
    return labels


register(Exercise(
    name="classify_gain_sets",
    notebook=NOTEBOOK,
    level="apply",
    prompt=("Label each admissible gain interval [b_lo, b_hi] of " + ", ".join(f"[{lo:g}, {hi:g}]" for lo, hi
                                                                             in GAIN_SETS)
            + " as 'B+', 'B-' or 'neither' (a list of five strings, in the order given)."),
    checker=_check_gain_sets,
    wrong_answers=(["B+", "B-", "neither", "B+", "B+"],
                   ["B+", "B-", "B+", "B+", "B+"],
                   ["B-", "B+", "neither", "neither", "B+"],
                   ["B+", "B-", "neither", "neither", "neither"],
                   ["B+", "B-", "neither"]),
    hint="answer with a list of five strings, e.g. answer = ['B-', 'neither', 'B+', 'B+', 'B-'] (the format, not the answer).",
    solution=solve_classify_gain_sets,
))


# --- 3. canonical realization of an all-pole plant (apply) -----------------------------------------------

#: G(s) = -4 / (2 s^3 + 6 s^2 + 10 s + 8)
ALL_POLE_NUM = np.array([-4.0])
ALL_POLE_DEN = np.array([2.0, 6.0, 10.0, 8.0])
ALL_POLE_TEXT = "G(s) = -4 / (2 s^3 + 6 s^2 + 10 s + 8)"


def _check_all_pole(answer):
    a_given, b_given = _pair(answer, "(a, b)")
    a, b = canonical_realization(ALL_POLE_NUM, ALL_POLE_DEN)
    d0 = ALL_POLE_DEN[0]
    n = a.size
    parts = []
    try:
        a_shape = np.shape(np.asarray(a_given, dtype=float))
    except (TypeError, ValueError):
        a_shape = None
    if a_shape == (n, n):
        parts.append(f"your a is a {n} x {n} matrix, A_p itself; a is the {n} numbers (a_1, ..., a_{n}) whose "
                     "negatives form its last row")
        a_given = None
    else:
        a_given = _poly(a_given, "a", "constant term first (a_1 multiplies x_1)")
    b_given = _number(b_given, "b")
    monic = np.concatenate(([1.0], a[::-1]))  # s^n + a_n s^(n-1) + ... + a_1, highest power first
    if a_given is None:
        pass
    elif a_given.size == n + 1 and (np.allclose(a_given, monic, rtol=RTOL, atol=RTOL)
                                  or np.allclose(a_given, monic[::-1], rtol=RTOL, atol=RTOL)):
        parts.append(f"leave out the leading 1 of s^{n}: a holds the {n} other coefficients of the monic "
                     "denominator, constant term first (a_1 multiplies x_1)")
    elif a_given.size != n:
        parts.append(f"your a needs one entry per state: {n} entries (a_1, ..., a_{n}), you gave {a_given.size}")
    elif not np.allclose(a_given, a, rtol=RTOL, atol=RTOL):
        if np.allclose(a_given, a[::-1], rtol=RTOL, atol=RTOL):
            parts.append("your a is in the reverse order: a_1 multiplies x_1, so it is the constant term of "
                         "the monic denominator (the last row of A_p is [-a_1, ..., -a_n])")
        elif np.allclose(a_given, d0 * a, rtol=RTOL, atol=RTOL) or np.allclose(a_given, d0 * a[::-1],
                                                                                rtol=RTOL, atol=RTOL):
            parts.append(f"divide the denominator by its leading coefficient {d0:g} first: the canonical form "
                         f"has s^{n} with coefficient 1")
        elif np.allclose(a_given, -a, rtol=RTOL, atol=RTOL) or np.allclose(a_given, -a[::-1],
                                                                            rtol=RTOL, atol=RTOL):
            parts.append("you gave the last row of A_p; a is its negative (the last row is [-a_1, ..., -a_n])")
        else:
            parts.append(f"your a should hold the coefficients of the monic denominator s^{n} + a_{n} s^{n - 1} "
                         "+ ... + a_1, constant term first")
    if not _close(b_given, b):
        if _close(b_given, -b):
            parts.append(f"your b has the wrong sign: b = {ALL_POLE_NUM[0]:g}/{d0:g} = {b:g}, and its sign is "
                         "the control direction")
        elif _close(abs(b_given), abs(b) * d0):
            parts.append(f"divide the numerator by the denominator's leading coefficient too: b = "
                         f"{ALL_POLE_NUM[0]:g}/{d0:g}")
        else:
            parts.append("your b should be the numerator constant over the denominator's leading coefficient")
    if parts:
        return False, "; ".join(parts) + "."
    return True, (f"the realization is a = {tuple(float(v) for v in a)}, b = {b:g}: the last row of A_p is "
                  f"{tuple(float(-v) for v in a)} and b = {ALL_POLE_NUM[0]:g}/{d0:g} = k_p, because the plant has "
                  "no zeros and the output is x_1.")


def solve_all_pole_realization():
    num, den = np.array([-4.0]), np.array([2.0, 6.0, 10.0, 8.0])
    monic = den / den[0]        # s^3 + 3 s^2 + 5 s + 4, after dividing by the leading 2
    a = monic[1:][::-1]         # (a_1, a_2, a_3) = (4, 5, 3): a_1, the constant term, multiplies x_1 = y
    b = num[0] / den[0]         # -4 / 2 = -2; no zeros and output x_1, so b is k_p
    return a.tolist(), float(b)


register(Exercise(
    name="all_pole_realization",
    notebook=NOTEBOOK,
    level="apply",
    prompt=(f"Give the canonical realization (a, b) of {ALL_POLE_TEXT}: x_dot = A x + b b0 u with "
            "A = companion_matrix(a) (last row [-a_1, -a_2, -a_3]) and output x_1; a and b exact or to at least 4 "
            "significant digits (relative error 1e-3 allowed)."),
    checker=_check_all_pole,
    wrong_answers=(((3.0, 5.0, 4.0), -2.0), ((4.0, 5.0, 3.0), 2.0), ((8.0, 10.0, 6.0), -4.0),
                   ((-4.0, -5.0, -3.0), -2.0), ((4.0, 5.0), -2.0), ((1.0, 3.0, 5.0, 4.0), -2.0)),
    hint="answer with a pair (a, b), e.g. answer = ((1.0, 1.2), 2.0) for 2 / (s^2 + 1.2 s + 1).",
    solution=solve_all_pole_realization,
))


# --- 4. the initial direction of a step response (analyse) -----------------------------------------------

#: G(s) = (-2 s^2 + s + 3) / (s^3 + 4 s^2 + 6 s + 4)
STEP_NUM = np.array([-2.0, 1.0, 3.0])
STEP_DEN = np.array([1.0, 4.0, 6.0, 4.0])
STEP_TEXT = "G(s) = (-2 s^2 + s + 3) / (s^3 + 4 s^2 + 6 s + 4)"


def _direction(value, what: str) -> float:
    if isinstance(value, str):
        word = value.strip().lower()
        if word in ("up", "+", "+1", "positive"):
            return 1.0
        if word in ("down", "-", "-1", "negative"):
            return -1.0
        try:
            float(word)
        except ValueError:
            raise ValueError(f"{what} must be +1 (up) or -1 (down), got {value!r}") from None
    number = _number(value, what)  # a number, or one written as text
    if number not in (1.0, -1.0):
        raise ValueError(f"{what} must be +1 (up) or -1 (down), got {number:g}")
    return number


def _stable(den) -> bool:
    """A denominator whose roots all lie in the open left half-plane (through the canonical matrix)."""
    a, _ = canonical_realization([1.0], den)
    return is_hurwitz(companion_matrix(a))


def _check_initial_direction(answer):
    first, order, settles = _items(answer, 3, "three items (first move, derivative order, settles)")
    first = _direction(first, "the first move")
    order = _number(order, "the derivative order")
    settles = _direction(settles, "the settling direction")
    k_p = high_frequency_gain(STEP_NUM, STEP_DEN)
    rho = relative_degree(STEP_NUM, STEP_DEN)
    dc_gain = np.polyval(STEP_NUM, 0.0) / np.polyval(STEP_DEN, 0.0)
    n = len(STEP_DEN) - 1
    parts = []
    if first != np.sign(k_p):
        if first == np.sign(dc_gain):
            parts.append(f"the first move follows k_p = {k_p:g} (leading coefficients {STEP_NUM[0]:g} over "
                         f"{STEP_DEN[0]:g}), not the DC gain G(0) = {dc_gain:g}: it goes "
                         f"{'up' if k_p > 0 else 'down'}")
        else:
            parts.append(f"the first move has the sign of k_p = {k_p:g}")
    if order != rho:
        if order == n:
            parts.append(f"the first nonzero derivative is the rho-th, rho = deg D - deg N = {rho}; {n} is the "
                         "plant's order")
        elif order == 0:
            parts.append(f"the output itself starts at y(0+) = 0 (a strictly proper plant at rest does not jump); "
                         f"the first nonzero derivative is the rho-th, rho = deg D - deg N = {rho}")
        else:
            parts.append(f"at t = 0+ the derivatives of y below the rho-th vanish and y^(rho)(0+) = k_p: the "
                         f"order is rho = deg D - deg N = {rho}")
    if settles != np.sign(dc_gain):
        parts.append(f"the plant is stable, so the step response settles at G(0) = {dc_gain:g}, which is "
                     f"{_sign_word(dc_gain)}")
    if parts:
        return False, "; ".join(parts) + "."
    return True, (f"the output starts {'up' if k_p > 0 else 'down'}, since y^({rho})(0+) = k_p = {k_p:g}, and, the "
                  f"plant being stable, settles at G(0) = {dc_gain:g}, on the other side.")


def solve_step_initial_direction():
    num, den = [-2.0, 1.0, 3.0], [1.0, 4.0, 6.0, 4.0]
    k_p = ml.high_frequency_gain(num, den)     # -2 / 1: y^(rho)(0+) = k_p, so the output starts down
    rho = ml.relative_degree(num, den)         # 3 - 2 = 1: the first derivative is the first nonzero one
    assert np.all(np.roots(den).real < 0), "a stable plant settles at G(0) (Routh for the cubic: 4 * 6 > 1 * 4)"
    dc_gain = np.polyval(num, 0.0) / np.polyval(den, 0.0)   # 3 / 4, positive: it settles up
    return int(np.sign(k_p)), rho, int(np.sign(dc_gain))


register(Exercise(
    name="step_initial_direction",
    notebook=NOTEBOOK,
    level="analyse",
    prompt=(f"A unit step enters {STEP_TEXT} at rest. Give (first move, order, settles): the direction the "
            "output moves first (+1 up, -1 down), the order of the first nonzero derivative of y at t = 0+, and the "
            "sign of the value it settles at. All three are exact whole numbers."),
    checker=_check_initial_direction,
    wrong_answers=((1, 1, 1), (-1, 3, 1), (-1, 1, -1), (-1, 2, 1), (1, 3, 1), (-1, 0, 1)),
    hint="answer with three numbers, e.g. answer = (+1, 2, -1).",
    solution=solve_step_initial_direction,
))


# --- 5. a stable plant whose DC gain and k_p differ in sign (transfer) -----------------------------------

#: the notebook's own counter-example, (-s + 2)/((s + 1)(s + 2))
EXAMPLE_NUM, EXAMPLE_DEN = np.array([-1.0, 2.0]), np.array([1.0, 3.0, 2.0])


def _is_notebook_example(num, den) -> bool:
    """``num/den`` is the notebook's example, up to a common factor and leading zeros."""
    num, den = np.trim_zeros(num, "f"), np.trim_zeros(den, "f")
    if num.shape != EXAMPLE_NUM.shape or den.shape != EXAMPLE_DEN.shape:
        return False
    scale = den[0]
    return bool(np.allclose(num / scale, EXAMPLE_NUM, rtol=RTOL, atol=RTOL)
                and np.allclose(den / scale, EXAMPLE_DEN, rtol=RTOL, atol=RTOL))


def _check_signs_differ(answer):
    num, den = _pair(answer, "(num, den)")
    num, den = _poly(num, "num"), _poly(den, "den")
    try:
        rho = relative_degree(num, den)
    except MRACInputError as err:
        if "improper" in str(err):
            return False, f"{err.problem}; a plant must be proper: give the denominator at least the numerator's degree."
        return False, f"your {err.parameter} {err.problem}."
    den_t = np.trim_zeros(den, "f")
    if den_t.size < 2:
        return False, "the denominator must have degree at least 1 (a constant G has no dynamics to start from)."
    if not _stable(den_t):
        poles = np.roots(den_t)
        worst = poles[np.argmax(poles.real)]
        re, im = (0.0 if abs(v) < 1e-9 * max(1.0, abs(worst)) else float(v) for v in (worst.real, worst.imag))
        pole = f"{re:.3g}" if im == 0.0 else f"{re:.3g}{im:+.3g}j"
        return False, (f"your plant is not stable: the pole {pole} has real part {re:.3g} >= 0. "
                       "An unstable plant never settles, so its G(0) is no steady state to compare with; "
                       "use a denominator with all roots in the left half-plane.")
    dc_num = np.polyval(num, 0.0)
    if dc_num == 0.0:
        return False, ("G(0) = 0: your numerator has a zero at s = 0, so the DC gain has no sign; move that zero "
                       "off the origin.")
    dc_gain = dc_num / np.polyval(den_t, 0.0)
    k_p = high_frequency_gain(num, den)
    if np.sign(dc_gain) == np.sign(k_p):
        return False, (f"stable and proper, but both signs are {'+' if k_p > 0 else '-'}: G(0) = {dc_gain:.3g} "
                       f"and k_p = {k_p:.3g}. With a stable denominator the two signs differ only when the "
                       "numerator has an odd number of zeros on the positive real axis (a non-minimum-phase "
                       "zero), e.g. a factor (-s + c) with c > 0.")
    if _is_notebook_example(num, den):
        return True, ("that is the notebook's example (-s + 2)/((s + 1)(s + 2)): stable, G(0) = +1, "
                      "k_p = -1; try another one too, e.g. with a different positive zero or other poles.")
    return True, (f"stable (all poles in the left half-plane), proper (rho = {rho}), G(0) = {dc_gain:.3g} and "
                  f"k_p = {k_p:.3g}: a step response starts {'up' if k_p > 0 else 'down'} and settles "
                  f"{'above' if dc_gain > 0 else 'below'} zero. Its zeros: "
                  f"{np.array2string(np.roots(np.trim_zeros(num, 'f')), precision=3)}.")


def solve_stable_plant_signs_differ():
    num = -np.poly([3.0])        # -(s - 3) = -s + 3: one zero, at s = +3 (an odd number on the positive axis)
    den = np.poly([-1.0, -1.0])  # (s + 1)^2: both poles at -1, stable
    return num.tolist(), den.tolist()   # G(0) = 3 > 0 and k_p = -1 < 0


register(Exercise(
    name="stable_plant_signs_differ",
    notebook=NOTEBOOK,
    level="transfer",
    prompt=("Give a stable, proper plant (num, den), coefficients highest power first, whose DC gain G(0) and "
            "high-frequency gain k_p have opposite signs (any real coefficients; they are used as given). Try one "
            "that is not the notebook's example (-s + 2)/((s + 1)(s + 2))."),
    checker=_check_signs_differ,
    wrong_answers=(([-6.0], [2.0, 0.0, 0.0, 1.0]),
                   ([1.0, 2.0], [1.0, 3.0, 2.0]),
                   ([-1.0, 0.5, 2.0], [4.0, 1.0, 1.0, 1.0]),
                   ([1.0, 0.0], [1.0, 1.0]),
                   ([1.0, -1.0, 0.0], [1.0, 1.0])),
    hint="answer with two coefficient lists, e.g. answer = ([1.0, 2.0], [1.0, 3.0, 2.0]).",
    solution=solve_stable_plant_signs_differ,
))
