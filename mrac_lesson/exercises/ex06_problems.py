"""Exercises of ``06_problems``: variants of the lesson's Problems 1-5 with new numbers.

Every checker computes its reference answer with the package (``companion_matrix``,
``lyapunov_matrix``, ``ClosedLoop``) or from the equations, never from a stored result, and
names the typical mistakes: a flipped sign, ``|b_p|`` where the sign belongs, right and wrong
sign swapped, an inverted gain, the transposed Lyapunov equation, a factor of 2, the two entries
of a pair swapped. Each exercise's worked
solution is a ``solve_*`` function of this module, shown only on request
(``ml.exercises.solution(name)``).

The readers here take whatever a student may type and answer in words within a fraction of a
second: a number or a matrix (:func:`one_number`, :func:`numbers`), and an expression written in
sympy or as text (:func:`expressions`). Text is never evaluated: it is parsed into a syntax tree,
limited in length, size of its numbers and exponents, and rebuilt from the operations
``+ - * / **`` and ``Abs``; two expressions are compared by their values at fixed points, in
bounded time, not by ``simplify``. A long answer is quoted shortened (:func:`quote`).
"""

from __future__ import annotations

import ast
import time
from numbers import Number

import numpy as np

from ..core.closed_loop import ClosedLoop
from ..core.design import lyapunov_matrix
from ..core.systems import companion_matrix, input_vector
from ..core.validation import short_repr
from . import Exercise, register

NOTEBOOK = "06_problems"


# -- reading an answer ----------------------------------------------------------------------------------------

def quote(answer) -> str:
    """``answer`` shortened for a message: a long list, a huge number or a long text is never printed whole."""
    try:
        text = short_repr(answer)
    except (ValueError, TypeError, RecursionError):  # an integer too long to print, an object whose repr fails
        text = None
    if text is None or len(text) > 80:
        if isinstance(answer, int) and not isinstance(answer, bool):
            return f"a whole number of about {int(answer.bit_length() * 0.30103)} digits"
        if text is None:
            return f"a {type(answer).__name__}"
        text = text[:60] + " ... " + text[-12:]
    return text


_UNORDERED = (set, frozenset, dict)


def _unordered(answer, what: str) -> str | None:
    """A message for a set or a dict given where an ordered sequence is meant, else None."""
    kind = type(answer).__name__
    if isinstance(answer, _UNORDERED) or kind == "FiniteSet":
        noun = "dict" if isinstance(answer, dict) else "set"
        return (f"a {noun} has no order, so it cannot say which entry is which: give {what} in a list or a tuple, "
                "in the order asked")
    return None


def one_number(answer, what: str):
    """``(value, None)`` for an answer that is one finite real number, else ``(None, message)``.

    Text (also numpy text and byte arrays), True/False, sets, several numbers and numbers too large for a
    float get a message saying so; a complex number with a zero imaginary part is its real part.
    """
    if answer is None:
        return None, f"the answer is None: give {what} as a number (a function that forgot to return?)"
    if isinstance(answer, (bool, np.bool_)):
        return None, f"give {what} as a number, not True/False"
    if isinstance(answer, (str, bytes, bytearray, memoryview)):
        return None, f"give {what} as a number without quotes (e.g. -1.5), not the text {quote(answer)}"
    unordered = _unordered(answer, what)
    if unordered:
        return None, f"give {what} as one number, not a {type(answer).__name__}"
    try:
        arr = np.asarray(answer)
    except (TypeError, ValueError, OverflowError, RecursionError):
        return None, f"give {what} as one number; could not read {quote(answer)}"
    if arr.dtype.kind in "SUa" or arr.dtype.kind == "V":
        return None, f"give {what} as a number without quotes, not text"
    if arr.dtype.kind == "b":
        return None, f"give {what} as a number, not True/False"
    if arr.size != 1:
        return None, f"give {what} as ONE number; you gave {arr.size} values"
    item = arr.reshape(()).item() if arr.dtype.kind != "O" else arr.reshape(())[()]
    if isinstance(item, (str, bytes)):
        return None, f"give {what} as a number without quotes, not text"
    try:
        number = complex(item)
    except OverflowError:
        return None, f"{quote(item)} is far too large for {what}"
    except (TypeError, ValueError):
        return None, f"give {what} as a number; {quote(item)} is not one (a symbol left in it?)"
    if number.imag != 0:
        return None, f"{what} is a real number; you gave the complex {number:g}"
    if not np.isfinite(number.real):
        return None, f"give {what} as a finite number (yours is too large, infinite or not a number)"
    return float(number.real), None


def numbers(answer, shape: tuple, what: str, *, complex_ok: bool = False):
    """``(array, None)`` for ``answer`` read as finite numbers of ``shape``, else ``(None, message)``.

    A column or a one-row matrix where a vector is meant is the vector; text, sets (when ``complex_ok`` is
    False: an ordered answer is meant), ragged lists and numbers too large for a float get a message.
    """
    if answer is None:
        return None, f"the answer is None: give {what} (a function that forgot to return?)"
    if isinstance(answer, (str, bytes, bytearray, memoryview)):
        return None, f"give {what} as numbers without quotes, not the text {quote(answer)}"
    if isinstance(answer, (set, frozenset)) and complex_ok:
        answer = list(answer)  # eigenvalues have no order: a set of them is as good as a list
    unordered = _unordered(answer, what)
    if unordered:
        return None, unordered
    try:
        raw = np.asarray(answer)
    except (TypeError, ValueError, OverflowError, RecursionError):
        return None, (f"give {what} as a regular list of numbers (each row as long as the others); could not "
                      f"read {quote(answer)}")
    if raw.dtype.kind in "SUaV" or (raw.dtype.kind == "O" and any(
            isinstance(v, (str, bytes)) for v in raw.reshape(-1)[:1000])):
        return None, f"give {what} as numbers without quotes, not text"
    if raw.dtype.kind == "b":
        return None, f"give {what} as numbers, not True/False"
    try:
        arr = raw.astype(complex)
    except OverflowError:
        return None, f"a number in your answer is far too large for a float: give {what}"
    except (TypeError, ValueError):
        return None, f"give {what} as numbers; could not read {quote(answer)}"
    if not complex_ok:
        if np.any(arr.imag != 0):
            return None, f"give {what} as real numbers, not complex ones"
        arr = arr.real
    if len(shape) == 1 and arr.ndim == 2 and 1 in arr.shape and arr.size == shape[0]:
        arr = arr.reshape(-1)  # a column (or a one-row matrix) where a vector is meant
    if arr.shape != tuple(shape):
        if len(shape) == 2:
            rows, cols = shape
            return None, (f"give {what} as a {rows}x{cols} matrix, {rows} rows of {cols} numbers each; your answer "
                          f"has shape {arr.shape}")
        given = f"you gave {arr.size}" if arr.ndim <= 1 else f"your answer has shape {arr.shape}"
        return None, f"give {what} as {shape[0]} numbers; {given}"
    if not np.all(np.isfinite(arr)):
        return None, f"give {what} as finite numbers (yours are too large or not numbers)"
    return arr, None


def _close(a, b, rtol=1e-6, atol=1e-9) -> bool:
    return bool(np.allclose(a, b, rtol=rtol, atol=atol))


# -- expressions: read with limits, compared by value ---------------------------------------------------------

#: Limits on an expression a student types: characters of text, nodes of the tree, size of a number, size of an
#: exponent, seconds of work. Beyond them the answer is refused in words, in well under a second.
MAX_TEXT = 300
MAX_NODES = 400
MAX_NUMBER = 10 ** 12
MAX_EXPONENT = 64
TIME_LIMIT = 1.0


class _Refused(Exception):
    """An expression the reader will not evaluate; its text is the message for the student."""


def _sympy():
    import sympy as sp

    return sp


_BINARY = {ast.Add: "add", ast.Sub: "sub", ast.Mult: "mul", ast.Div: "div", ast.Pow: "pow", ast.BitXor: "pow"}
_FUNCTIONS = ("Abs", "abs", "sqrt", "sign")


def _from_text(text: str, names: dict, deadline: float, size: int = 2):
    """The expression (or the tuple of expressions) written in ``text``, built without evaluating any text.

    ``size`` is how many expressions the answer holds; it only words the messages for a name and ``=`` in front
    and for curly braces.
    """
    sp = _sympy()
    if len(text) > MAX_TEXT:
        raise _Refused(f"the text is {len(text)} characters long; write the answer in at most {MAX_TEXT}")
    if "=" in text.replace("==", ""):
        if size == 1:
            raise _Refused("write only the expression, without a name and '=' in front: the answer is the expression "
                           "itself, not 'c = ...'")
        raise _Refused("write only the expressions, without a name and '=' in front: the answer is the pair itself, "
                       "(expression_1, expression_2)")
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        raise _Refused(f"the text {quote(text)} is not an expression sympy could read "
                       "(check the brackets and the operators)") from None
    count = [0]

    def build(node, top=False):
        count[0] += 1
        if count[0] > MAX_NODES:
            raise _Refused("the expression is too long: the answer is short")
        if time.monotonic() > deadline:
            raise _Refused("the expression takes too long to read: the answer is short")
        if isinstance(node, (ast.Tuple, ast.List)) and top:
            return tuple(build(item) for item in node.elts)
        if isinstance(node, (ast.Set, ast.Dict)):
            if size == 1:
                raise _Refused("write the expression alone, without curly braces (they make a set)")
            raise _Refused("a set has no order, so it cannot say which entry is which: write the pair in round "
                           "brackets, (theta_x, theta_r)")
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            if not abs(node.value) <= MAX_NUMBER:
                raise _Refused(f"the number {quote(node.value)} is larger than the answer needs")
            return sp.Rational(repr(node.value)) if isinstance(node.value, float) else sp.Integer(node.value)
        if isinstance(node, ast.Name):
            if node.id in names:
                return names[node.id]
            if node.id in _FUNCTIONS:
                raise _Refused(f"{node.id} is a function: write {node.id}(...)")
            raise _Refused(f"use only the symbols {', '.join(names)}; your answer also has {node.id}")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            inner = build(node.operand)
            return sp.Mul(-1, inner, evaluate=False) if isinstance(node.op, ast.USub) else inner
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = build(node.left), build(node.right)
            kind = _BINARY[type(node.op)]
            if kind == "add":
                return sp.Add(left, right, evaluate=False)
            if kind == "sub":
                return sp.Add(left, sp.Mul(-1, right, evaluate=False), evaluate=False)
            if kind == "mul":
                return sp.Mul(left, right, evaluate=False)
            if kind == "div":
                return sp.Mul(left, sp.Pow(right, -1, evaluate=False), evaluate=False)
            _exponent_ok(right)
            return sp.Pow(left, right, evaluate=False)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS:
            if len(node.args) != 1 or node.keywords:
                raise _Refused(f"{node.func.id}(...) takes one argument")
            inner = build(node.args[0])
            if node.func.id == "sqrt":
                return sp.Pow(inner, sp.Rational(1, 2), evaluate=False)
            return (sp.sign if node.func.id == "sign" else sp.Abs)(inner, evaluate=False)
        raise _Refused("write the expressions with + - * / ** and brackets, the symbols "
                       f"{', '.join(names)} and numbers (Abs(...) allowed)")

    return build(tree, top=True)


def _exponent_ok(exponent) -> None:
    """Refuse an exponent that is not a plain, small number (``b_p**-1`` is fine; ``9**9**9`` is not)."""
    sp = _sympy()
    if not (isinstance(exponent, sp.Basic) and exponent.is_Rational):
        raise _Refused("a power needs a plain number as its exponent (like b_p**-1 or b_p**2)")
    if abs(exponent.p) > MAX_EXPONENT or exponent.q > MAX_EXPONENT:
        raise _Refused(f"the exponent {exponent} is larger than the answer needs (at most {MAX_EXPONENT})")


def _checked(expr, names: dict, deadline: float):
    """``expr`` (a sympy object) after a bounded walk: known symbols, small numbers, small exponents only."""
    sp = _sympy()
    allowed = set(names.values())
    by_name = {str(s): s for s in allowed}
    unknown, replace = set(), {}
    for count, node in enumerate(sp.preorder_traversal(expr)):
        if count > MAX_NODES:
            raise _Refused("the expression is too long: the answer is short")
        if time.monotonic() > deadline:
            raise _Refused("the expression takes too long to read: the answer is short")
        if node.is_Symbol:
            if node in allowed:
                continue
            if str(node) in by_name:
                replace[node] = by_name[str(node)]  # the student's own symbol of that name (other assumptions)
            else:
                unknown.add(str(node))
        elif node.is_Rational:
            if abs(node.p) > MAX_NUMBER or node.q > MAX_NUMBER:
                raise _Refused("a number in the expression is far larger than the answer needs")
        elif node.is_Float:
            if not abs(float(node)) <= MAX_NUMBER:
                raise _Refused("a number in the expression is far larger than the answer needs")
        elif node.is_Pow:
            _exponent_ok(node.exp)
        elif isinstance(node, (sp.Add, sp.Mul, sp.Abs, sp.sign)):
            continue
        else:
            raise _Refused(f"write the expressions with + - * / ** and the symbols {', '.join(names)} only "
                           f"({type(node).__name__} is not needed here)")
    if unknown:
        raise _Refused(f"use only the symbols {', '.join(names)}; your answer also has {', '.join(sorted(unknown))}")
    return expr.xreplace(replace) if replace else expr


def expressions(answer, size: int, names: dict, what: str, *, time_limit: float = TIME_LIMIT):
    """``(tuple_of_expressions, None)`` for ``size`` expressions in ``names``, else ``(None, message)``.

    ``answer`` may be a tuple or list (of sympy expressions, numbers or text), a sympy ``Matrix`` or
    ``Tuple``, or one text holding the whole tuple. Sets and dicts are refused (the order matters). With
    ``size == 1`` the answer is the one expression itself (a sympy expression, a number or text), not a
    tuple; ``what`` then names it as the exercise does ("one expression in b_p"), and an answer of another
    form (a tuple, a list, a matrix, several expressions in one text) is refused with "give {what}".
    """
    sp = _sympy()
    deadline = time.monotonic() + time_limit
    original = answer
    try:
        if size == 1:
            single = (isinstance(answer, (str, Number, sp.Expr)) and not isinstance(answer, bool)
                      and not isinstance(answer, sp.MatrixBase))   # an ImmutableMatrix is an Expr to sympy
            if single and not isinstance(answer, str):
                answer = (answer,)
            elif not single:
                return None, f"give {what}, got {short_repr(original)}"
        if isinstance(answer, str):
            answer = _from_text(answer, names, deadline, size)
            if not isinstance(answer, tuple):
                answer = (answer,)
            elif size == 1:
                return None, f"give {what}, got {short_repr(original)}"
        unordered = _unordered(answer, what)
        if unordered:
            return None, unordered
        if isinstance(answer, (bytes, bytearray)):
            return None, "give the pair as sympy expressions or as text, not bytes"
        if isinstance(answer, sp.MatrixBase):
            answer = tuple(answer)
        if isinstance(answer, np.ndarray):
            answer = tuple(answer.reshape(-1))
        if not isinstance(answer, (tuple, list, sp.Tuple)):
            return None, f"give {what}: a pair in round brackets, like (expression_1, expression_2)"
        if len(answer) != size:
            return None, f"give {what}: {size} expressions; your answer has {len(answer)}"
        built = []
        for item in answer:
            if isinstance(item, str):
                item = _from_text(item, names, deadline)
                if isinstance(item, tuple):
                    raise _Refused("each entry is one expression, not a tuple")
            elif isinstance(item, (bool, np.bool_, bytes, bytearray)) or item is None:
                raise _Refused(f"each entry is an expression in {', '.join(names)}, not {quote(item)}")
            elif not isinstance(item, sp.Basic):
                try:
                    item = sp.sympify(item, strict=True)
                except (sp.SympifyError, TypeError, ValueError, AttributeError):
                    raise _Refused(f"each entry is a sympy expression (or text) in {', '.join(names)}; "
                                   f"{quote(item)} is not one") from None
            if not isinstance(item, sp.Expr):
                raise _Refused(f"each entry is one expression in {', '.join(names)}, not {quote(item)}")
            built.append(_checked(item, names, deadline))
        return tuple(built), None
    except _Refused as refused:
        return None, str(refused)


def _value(expr, point: dict, deadline: float):
    """``expr`` at ``point`` (symbol -> mpmath number), in mpmath: bounded time whatever the exponents."""
    import mpmath

    sp = _sympy()
    if time.monotonic() > deadline:
        raise _Refused("the expression takes too long to evaluate: the answer is short")
    if expr.is_Symbol:
        return point[expr]
    if expr.is_Rational:
        return mpmath.mpf(int(expr.p)) / int(expr.q)
    if expr.is_Float:
        return mpmath.mpf(str(expr))
    args = [_value(arg, point, deadline) for arg in expr.args]
    if isinstance(expr, sp.Add):
        return mpmath.fsum(args)
    if isinstance(expr, sp.Mul):
        return mpmath.fprod(args)
    if expr.is_Pow:
        return mpmath.power(args[0], args[1])
    if isinstance(expr, sp.Abs):
        return abs(args[0])
    if isinstance(expr, sp.sign):
        return mpmath.sign(args[0])
    raise _Refused(f"{type(expr).__name__} is not needed here")


def values_at(expr, points, *, time_limit: float = TIME_LIMIT):
    """The values of a checked expression at ``points`` (``None`` where it is undefined, e.g. 1/0)."""
    import mpmath

    deadline = time.monotonic() + time_limit
    values = []
    with mpmath.workdps(40):
        for point in points:
            try:
                values.append(complex(_value(expr, point, deadline)))
            except (ZeroDivisionError, ValueError, OverflowError):
                values.append(None)
    return values


def same_values(left, right, rtol: float = 1e-12) -> bool:
    """True when two lists of :func:`values_at` agree at every point where the second is defined."""
    pairs = [(a, b) for a, b in zip(left, right) if b is not None]
    return bool(pairs) and all(a is not None and abs(a - b) <= rtol * (1 + abs(b)) for a, b in pairs)


# -- recall: the mixed term's coefficient in four cases (Problems 2 and 3) ---------------------------------

#: (b_p, s_hat): the plant's gain and the sign the law implements, in the order the task lists them.
P3_CASES = ((2.0, 1.0), (2.0, -1.0), (-3.0, 1.0), (-3.0, -1.0))


def _p3_coefficients(magnitude=abs):
    return np.array([b_p - magnitude(b_p) * s_hat for b_p, s_hat in P3_CASES])


def _case(i: int) -> str:
    b_p, s_hat = P3_CASES[i]
    return f"case {i + 1} (b_p = {b_p:g}, s_hat = {s_hat:+g})"


def _check_mixed_coefficient(answer):
    value, problem = numbers(answer, (4,), "the four coefficients (one per case, in order)")
    if problem:
        return False, problem
    right = _p3_coefficients()
    if _close(value, right):
        return True, ("0, 4, -6, 0: the term cancels exactly when s_hat = sgn b_p (Problem 2), and a wrong sign "
                      "leaves 2 b_p, of the sign of b_p (Problem 3).")
    matched = [i for i in (0, 3) if _close(value[i], 0.0)]
    if len(matched) < 2 and _close(value[[1, 2]], 0.0):
        return False, ("you swapped right and wrong: with s_hat = sgn b_p (cases 1 and 4) the two halves cancel to 0; "
                       "with the wrong sign (cases 2 and 3) they add.")
    if _close(value, -right):
        return False, "every sign is reversed: the coefficient is b_p - |b_p| s_hat, not |b_p| s_hat - b_p."
    if _close(value, right / 2):
        return False, "the two halves add when the sign is wrong: b_p - |b_p| s_hat = 2 b_p there, not b_p."
    if _close(value, np.abs(right)):
        return False, (f"{_case(2)}: b_p is negative, so 2 b_p = -6; you used |b_p| where the signed gain belongs "
                       "(|b_p| is only in the law's term).")
    if _close(value, _p3_coefficients(magnitude=lambda b: b)):
        return False, "you wrote b_p for |b_p|: |b_p| = 3 when b_p = -3, so the law's term is 3 s_hat there."
    wrong = [_case(i) for i in range(4) if not _close(value[i], right[i])]
    return False, f"evaluate b_p - |b_p| s_hat again for {' and '.join(wrong)}."


def solve_p3_mixed_coefficient():
    cases = [(2.0, +1.0), (2.0, -1.0), (-3.0, +1.0), (-3.0, -1.0)]   # (b_p, the sign s_hat the law implements)
    # the two mixed terms of V_dot add to (b_p - |b_p| s_hat) sigma_e theta_tilde^T omega
    return [b_p - abs(b_p) * s_hat for b_p, s_hat in cases]


register(Exercise(
    name="p3_mixed_coefficient", notebook=NOTEBOOK, level="recall",
    prompt=("Give the coefficient b_p - |b_p| s_hat of the mixed term in V_dot for (b_p, s_hat) = (2, +1), (2, -1), "
            "(-3, +1), (-3, -1): four numbers, in that order."),
    checker=_check_mixed_coefficient,
    wrong_answers=([0.0, 4.0, 6.0, 0.0], [4.0, 0.0, 0.0, -6.0], [0.0, -4.0, 6.0, 0.0], [0.0, 2.0, -3.0, 0.0],
                   [0.0, 4.0, 0.0, -6.0]),
    hint="four numbers in a list, e.g. answer = [1, 0, -1, 2]", solution=solve_p3_mixed_coefficient))


# -- apply: the plant behind a design (Problem 1 backwards) -------------------------------------------------

P1_THETA, P1_AM, P1_BM = (4.0, 7.0, -8.0), (4.0, 4.0), 4.0


def _p1_reference():
    """(a_1, a_2, b_p) of the plant that the design P1_THETA matches to the model, by the package's matrices."""
    b_p = P1_BM / P1_THETA[2]                                     # b_p theta_r* = b_m
    A_p = companion_matrix(P1_AM) - b_p * np.outer(input_vector(2), P1_THETA[:2])   # A_p = A_m - b_p b0 theta_x*^T
    a_p = -A_p[-1]
    return np.array([a_p[0], a_p[1], b_p])


def _check_theta_star_numbers(answer):
    value, problem = numbers(answer, (3,), "the plant [a_1, a_2, b_p]")
    if problem:
        return False, problem
    right = _p1_reference()
    if _close(value, right):
        return True, (f"the plant is a_p = ({right[0]:g}, {right[1]:g}), b_p = {right[2]:g}, a plant of B-: with "
                      "b_m > 0, theta_r* = b_m / b_p has the sign of b_p.")
    if _close(np.sort(value), np.sort(right)):
        return False, "these are the right numbers in another order: give [a_1, a_2, b_p]."
    if _close(value[2], P1_THETA[2] / P1_BM):
        return False, "b_p is inverted: b_p theta_r* = b_m gives b_p = b_m / theta_r*, not theta_r* / b_m."
    if _close(value[2], -right[2]):
        return False, ("the sign of b_p is off: theta_r* = b_m / b_p is negative while b_m is positive, so b_p is "
                       "negative (a plant of B-).")
    if _close(value[2], right[2]) and _close(value[:2], 2 * np.array(P1_AM) - right[:2]):
        return False, ("b_p is right; the a_i are not: the term b_p theta_xi* has the wrong sign in them (solve "
                       "-a_i + b_p theta_xi* = -a_mi for a_i once more).")
    if _close(value[2], right[2]):
        wrong = [name for name, v, r in zip(("a_1", "a_2"), value[:2], right[:2]) if not _close(v, r)]
        return False, f"b_p is right; recompute {' and '.join(wrong)} from the last row, -a_i + b_p theta_xi* = -a_mi."
    return False, "start from b_p theta_r* = b_m for b_p, then solve the last row -a_i + b_p theta_xi* = -a_mi for a_i."


def solve_p1_theta_star_numbers():
    theta_x1, theta_x2, theta_r = 4.0, 7.0, -8.0     # the design
    a_m1, a_m2, b_m = 4.0, 4.0, 4.0                  # the model
    b_p = b_m / theta_r                              # Problem 1's b_p theta_r* = b_m, solved for b_p
    # the last row, -a_i + b_p theta_xi* = -a_mi, solved for a_i
    # (ml.matching_parameters(ml.companion_matrix((a_1, a_2)), b_p, ml.companion_matrix((4, 4)), 4) gives theta* back)
    return [a_m1 + b_p * theta_x1, a_m2 + b_p * theta_x2, b_p]


register(Exercise(
    name="p1_theta_star_numbers", notebook=NOTEBOOK, level="apply",
    prompt=("A loop designed for the model a_m = (4, 4), b_m = 4 has theta* = (4, 7, -8). Which plant is it? Give "
            "[a_1, a_2, b_p]."),
    checker=_check_theta_star_numbers, wrong_answers=([-4.0, -10.0, -2.0], [6.0, 7.5, 0.5], [6.0, 7.5, -0.5],
                                                      [-0.5, 2.0, 0.5]),
    hint="three numbers in a list, e.g. answer = [1.0, 2.0, 3.0]", solution=solve_p1_theta_star_numbers))


# -- apply: a Lyapunov matrix for a new model (Problem 4) ---------------------------------------------------

P4_AM = (2.0, 3.0)


def _check_lyapunov_P(answer):
    P, problem = numbers(answer, (2, 2), "P (a nested list or an array)")
    if problem:
        return False, problem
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
    return False, f"with your P, A_m^T P + P A_m = {np.round(residual, 4).tolist()}, not -I."


def solve_p4_lyapunov_P():
    import sympy as sp

    p1, p2, p3 = sp.symbols("p1 p2 p3")
    A_m = sp.Matrix([[0, 1], [-2, -3]])
    P = sp.Matrix([[p1, p2], [p2, p3]])                       # symmetric: three unknowns
    equations = list(A_m.T * P + P * A_m + sp.eye(2))          # A_m^T P + P A_m = -I, entry by entry
    entries = sp.solve(equations, [p1, p2, p3], dict=True)[0]
    return P.subs(entries)


register(Exercise(
    name="p4_lyapunov_P", notebook=NOTEBOOK, level="apply",
    prompt="For A_m = [[0, 1], [-2, -3]] and Q = I, find the P with A_m^T P + P A_m = -Q.",
    checker=_check_lyapunov_P,
    wrong_answers=([[1.0, -0.5], [-0.5, 0.5]], [[-1.25, -0.25], [-0.25, -0.25]], [[2.5, 0.5], [0.5, 0.5]],
                   [[1.25, 0.25], [0.0, 0.25]]),
    hint="a 2x2 nested list, e.g. answer = [[1.0, 0.0], [0.0, 1.0]]", solution=solve_p4_lyapunov_P))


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
    value, problem = one_number(answer, "the value of theta_x1 + theta_r at the end of the run")
    if problem:
        return False, problem
    right, loop = _p5_reference()
    if _close(value, right, rtol=1e-4, atol=1e-6):
        return True, (f"once settled, theta_x1 + theta_r = u/x1 = a_1 / b_p = {right:g}: the step pins this sum, "
                      "and theta* lies on the same plane, while theta_x2 is not pinned at all.")
    if _close(value, 0.5, rtol=1e-4):
        return False, ("0.5 is the sum for the lesson's b_p = 2; at steady state u = a_1 x1 / b_p, so the pinned "
                       "sum changes with b_p.")
    for name, single in (("theta_r*", loop.theta_star[-1]), ("theta_x1*", loop.theta_star[0])):
        if _close(value, single, rtol=1e-4):
            return False, f"that is {name} alone; the step pins only the sum theta_x1 + theta_r, not each estimate."
    if _close(value, 1 / right, rtol=1e-4):
        return False, f"inverted: the settled control is u = a_1 x1 / b_p = 1/{1 / right:g}, not b_p / a_1."
    if _close(value, -right, rtol=1e-4):
        return False, "the sign is off: with b_p > 0 the steady-state control u = a_1 x1 / b_p is positive."
    return False, ("at steady state x = (1, 0) and r = 1; the plant's last row gives 0 = -a_1 x1 + b_p u, and "
                   "u = theta_x1 x1 + theta_r r.")


def solve_p5_pinned_sum():
    import mrac_lesson as ml

    run = ml.simulate(b_p=4.0)                  # the lesson's example with b_p = 4, unit step, 20 s
    theta_x1, theta_x2, theta_r = run.final_theta
    # settled: x = (1, 0), r = 1, and the plant's last row 0 = -x1 + b_p u asks for u = 1 / b_p;
    # u = theta_x1 x1 + theta_x2 x2 + theta_r r = theta_x1 + theta_r, so that sum is pinned at 1 / 4
    return theta_x1 + theta_r


register(Exercise(
    name="p5_pinned_sum", notebook=NOTEBOOK, level="analyse",
    prompt=("Run the example with b_p = 4 instead of 2 (unit step, everything else as in the lesson). To which value "
            "does theta_x1 + theta_r settle?"),
    checker=_check_pinned_sum, wrong_answers=(0.5, 1.0, -0.25),
    hint="a single number, e.g. answer = 0.3", solution=solve_p5_pinned_sum))


# -- transfer: symbolic matching parameters of a general first-order plant ----------------------------------

FIRST_ORDER_SYMBOLS = ("a", "a_m", "b_p", "b_m")


def _first_order_names():
    sp = _sympy()
    return {name: sp.Symbol(name, real=True) for name in FIRST_ORDER_SYMBOLS}


def _first_order_points(names):
    """Fixed points (a, a_m, b_p, b_m) at which answers are compared: b_p of both signs, no special values."""
    import mpmath

    rows = [(1.37, 2.71, 0.83, 1.9), (-0.52, 3.3, 1.7, -2.2), (2.9, 0.61, 3.1, 0.45),
            (0.77, 1.13, -0.91, 2.6), (-1.8, 2.4, -2.7, -0.35), (3.6, -0.29, -0.47, 1.21)]
    symbols = [names[n] for n in FIRST_ORDER_SYMBOLS]
    with mpmath.workdps(40):
        return [dict(zip(symbols, map(mpmath.mpf, map(str, row)))) for row in rows]


def _first_order_reference(names):
    a, a_m, b_p, b_m = (names[n] for n in FIRST_ORDER_SYMBOLS)
    # plant x_dot = -a x + b_p u, model x_m_dot = -a_m x_m + b_m r: -a + b_p theta_x = -a_m, b_p theta_r = b_m
    return (a - a_m) / b_p, b_m / b_p


def _check_first_order_symbolic(answer):
    names = _first_order_names()
    given, problem = expressions(answer, 2, names, "(theta_x*, theta_r*) as expressions in a, a_m, b_p, b_m")
    if problem:
        return False, problem
    points = _first_order_points(names)
    positive = [i for i, p in enumerate(points) if p[names["b_p"]] > 0]
    negative = [i for i, p in enumerate(points) if p[names["b_p"]] < 0]
    try:
        right = [values_at(r, points) for r in _first_order_reference(names)]
        mine = [values_at(g, points) for g in given]
    except _Refused as refused:
        return False, str(refused)
    same = [same_values(m, r) for m, r in zip(mine, right)]
    if all(same):
        return True, "both right: theta_x* = (a - a_m)/b_p and theta_r* = b_m/b_p, the signed b_p dividing both."
    if same_values(mine[0], right[1]) and same_values(mine[1], right[0]):
        return False, "the two are swapped: give the pair in the order (theta_x*, theta_r*)."
    pick = lambda values, rows: [values[i] for i in rows]  # noqa: E731
    only_positive = all(same_values(pick(m, positive), pick(r, positive)) for m, r in zip(mine, right)) and \
        not all(same_values(pick(m, negative), pick(r, negative)) for m, r in zip(mine, right))
    if only_positive:
        return False, ("you used |b_p| where the sign belongs: that is right for b_p > 0 only, and the matching "
                       "equations -a + b_p theta_x = -a_m and b_p theta_r = b_m hold for b_p < 0 too.")
    a_, a_m_, b_p_ = names["a"], names["a_m"], names["b_p"]
    if not same[0] and same_values(mine[0], values_at(a_ - a_m_ / b_p_, points)):
        return False, "mind the brackets: in a - a_m/b_p only a_m is divided by b_p."
    flipped = same_values([-v if v is not None else None for v in mine[0]], right[0])
    if not same[0] and flipped:
        return False, "your theta_x has the wrong sign: -a + b_p theta_x = -a_m gives theta_x = (a - a_m)/b_p."
    if same[0]:
        return False, "your theta_x is right; theta_r comes from b_p theta_r = b_m."
    if same[1]:
        return False, "your theta_r is right; for theta_x solve -a + b_p theta_x = -a_m."
    return False, "write the matching equations -a + b_p theta_x = -a_m and b_p theta_r = b_m and solve them."


def solve_p1_first_order_symbolic():
    import sympy as sp

    a, a_m, b_p, b_m = sp.symbols("a a_m b_p b_m", real=True)
    theta_x, theta_r = sp.symbols("theta_x theta_r")
    # matching: the loop's pole -a + b_p theta_x must be the model's -a_m, and b_p theta_r must be b_m
    found = sp.solve([-a + b_p * theta_x + a_m, b_p * theta_r - b_m], [theta_x, theta_r], dict=True)[0]
    return found[theta_x], found[theta_r]


register(Exercise(
    name="p1_first_order_symbolic", notebook=NOTEBOOK, level="transfer",
    prompt=("For the first-order plant x_dot = -a x + b_p u and model x_m_dot = -a_m x_m + b_m r, give "
            "(theta_x*, theta_r*) as sympy expressions in a, a_m, b_p, b_m (declared real, b_p nonzero)."),
    checker=_check_first_order_symbolic,
    wrong_answers=("((a_m - a)/b_p, b_m/b_p)", "((a - a_m)/Abs(b_p), b_m/Abs(b_p))", "((a - a_m)/b_p, b_p/b_m)"),
    hint="a pair (expression_for_theta_x, expression_for_theta_r) built from the symbols a, a_m, b_p, b_m",
    solution=solve_p1_first_order_symbolic))
