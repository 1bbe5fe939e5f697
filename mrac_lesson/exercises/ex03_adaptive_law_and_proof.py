"""Exercises of ``03_adaptive_law_and_proof``: Barbalat, ``V_dot``, ``V``, ``P``, ``sigma_e``, the gain, the hypotheses.

* ``barbalat_conditions`` (recall): the three facts the lesson's Barbalat argument uses to give ``e -> 0``;
* ``V_dot_derivation`` (apply): ``V_dot`` derived by the reader, as a formula in named scalars, checked
  symbolically for both signs of ``b_p`` and of the sign in the law (sympy, with the work bounded);
* ``V_value`` (apply): ``V`` for a given ``e`` and ``theta_tilde`` with a negative gain;
* ``P_by_hand`` (apply): ``P`` for ``Q = diag(2, 1)`` and the lesson's ``A_m``;
* ``sigma_e_coefficients`` (apply): the coefficients of ``sigma_e = e^T P b0`` for that ``P``;
* ``gamma_hundredfold`` (analyse): what a further tenfold ``Gamma`` does to the transient;
* ``failed_hypothesis`` (transfer): which hypothesis of the theorem each scenario breaks.

Each exercise's worked solution is a function of this module (``*_solution``), shown by
``ml.exercises.solution(name)``. The expected values come from the package (:func:`~mrac_lesson.design.lyapunov_matrix`,
:func:`~mrac_lesson.diagnostics.compute_diagnostics`, :func:`~mrac_lesson.simulate`,
:class:`~mrac_lesson.systems.SignDefiniteSet`, :func:`~mrac_lesson.design.is_hurwitz`,
:func:`~mrac_lesson.design.matching_parameters`), never typed in.
"""

from __future__ import annotations

import ast
import re
from functools import lru_cache

import numpy as np

from ..core.closed_loop import ClosedLoop
from ..core.design import is_hurwitz, lyapunov_matrix, matching_parameters
from ..core.diagnostics import compute_diagnostics
from ..core.errors import MatchingError, MRACInputError
from ..core.simulation import simulate
from ..core.spec import LESSON_EXAMPLE
from ..core.systems import SignDefiniteSet, companion_matrix, input_vector
from . import Exercise, read_numbers as _numbers, register

NOTEBOOK = "03_adaptive_law_and_proof"


def _close(a, b, tol=1e-6) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=tol, atol=tol))


# ---------------------------------------------------------------------------------------------------------------
# 1. recall: Barbalat's lemma

BARBALAT_OPTIONS = {
    "A": "e is in L2: the integral of e'Qe from 0 to infinity is at most 2 V(0)",
    "B": "e is in L-infinity (bounded)",
    "C": "e_dot is bounded",
    "D": "theta_tilde -> 0",
    "E": "the command r is persistently exciting",
}
_BARBALAT_RIGHT = {"A", "B", "C"}
_BARBALAT_WHY = {
    "A": ("integrating V_dot = -1/2 e'Qe gives the integral of e'Qe at most 2 V(0), so e is in L2: without it "
          "nothing makes e small on average"),
    "B": "e bounded (in L-infinity) comes from V(t) <= V(0)",
    "C": ("without a bound on e_dot, e could keep returning in ever narrower spikes of finite total energy; "
          "e_dot = A_m e + b_p b0 theta_tilde'omega is bounded because every signal is"),
    "D": "theta_tilde -> 0 is not needed (and does not hold under a step command): the argument is about e",
    "E": "persistent excitation is what parameter convergence needs, not what e -> 0 needs",
}


def _check_barbalat(answer):
    if isinstance(answer, (str, bytes)):
        words = re.findall(r"[A-Za-z]+", answer.decode() if isinstance(answer, bytes) else answer)
        letters = set()
        for word in words:   # "ABC", in the options' capitals, is three letters; any other word is one answer
            letters |= set(word) if set(word) <= set(BARBALAT_OPTIONS) else {word.upper()}
    else:
        try:
            letters = {str(item).strip().upper() for item in answer}
        except TypeError:
            raise ValueError("give the letters as a set or a list, e.g. {'A', 'D'}") from None
    unknown = letters - set(BARBALAT_OPTIONS)
    if unknown or not letters:
        raise ValueError(f"choose among the letters {', '.join(BARBALAT_OPTIONS)}; got {sorted(unknown) or 'none'}")
    if letters == _BARBALAT_RIGHT:
        return True, ("with e in L2 and in L-infinity and e_dot bounded, Barbalat's lemma gives e -> 0. The estimates "
                      "need not converge, and no special command is needed")
    missing = sorted(_BARBALAT_RIGHT - letters)
    extra = sorted(letters - _BARBALAT_RIGHT)
    parts = [f"{k} is needed: {_BARBALAT_WHY[k]}" for k in missing] + [f"{k}: {_BARBALAT_WHY[k]}" for k in extra]
    return False, "; ".join(parts)


def barbalat_conditions_solution():
    # V_dot = -1/2 e'Qe <= 0, integrated from 0 to infinity: the integral of e'Qe is at most 2 V(0), e in L2  (A)
    # V(t) <= V(0) bounds e                                                                        (B)
    # every signal is bounded, so e_dot = A_m e + b_p b0 theta_tilde' omega is bounded              (C)
    # Barbalat's lemma: e in L2 and L-infinity with e_dot bounded gives e -> 0 (no theta_tilde -> 0, no PE)
    return {"A", "B", "C"}


register(Exercise(
    name="barbalat_conditions", notebook=NOTEBOOK, level="recall",
    prompt=("The lesson concludes e -> 0 with Barbalat's lemma from three facts. Which three? "
            + "; ".join(f"{k}) {v}" for k, v in BARBALAT_OPTIONS.items()) + ". Give the letters as a set."),
    checker=_check_barbalat,
    wrong_answers=({"A", "B"}, {"A", "B", "C", "E"}, {"B", "C", "D"}),
    hint="a set of letters such as {'A', 'D'}",
    solution=barbalat_conditions_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 2. apply: V_dot derived by the reader, checked symbolically

#: The scalars a V_dot may be written in, with what each stands for.
V_DOT_SYMBOLS = {
    "eQe": "e'Qe",
    "sigma_e": "sigma_e = e'P b0",
    "theta_tilde_omega": "theta_tilde'omega",
    "b_p": "the plant's gain",
    "abs_b_p": "|b_p|, also written abs(b_p)",
    "s_b": "the sign in the law, sgn(b_p), also written sign(b_p)",
}
#: Bounds on what the checker reads, so that any answer gets its verdict at once.
V_DOT_MAX_CHARS = 400
V_DOT_MAX_NODES = 160
V_DOT_MAX_DEGREE = 6
V_DOT_MAX_CONSTANT = 1e6

#: Characters a formula copied from rendered mathematics may hold, read as Python's.
_TYPESET = {"\u2212": "-", "\u2013": "-", "\u00b7": "*", "\u22c5": "*", "\u00d7": "*", "\u00bd": "(1/2)"}
#: The notebook's own ways of writing the scalars (e'Qe, e^T Q e, theta_tilde'omega, |b_p|), read as their names.
_WRITTEN = (
    (re.compile(r"\be\s*(?:\^\s*T|'|\u1d40)\s*Q\s*e\b"), "eQe"),
    (re.compile(r"\btheta_tilde\s*(?:\^\s*T|'|\u1d40)\s*omega\b"), "theta_tilde_omega"),
    (re.compile(r"\|\s*b_p\s*\|"), "abs_b_p"),
)
#: "V_dot = ..." in front of the formula, and a ";" after it, are not part of it.
_LEFT_SIDE = re.compile(r"^\s*(?:V_dot|Vdot|V_dot\(t\)|dV/dt|dVdt)\s*=\s*")
_FUNCTIONS = {"abs", "Abs", "sign", "sgn"}


def _explicit_products(text: str) -> str:
    """``text`` with a ``*`` between factors written side by side (``-1/2 eQe``, ``b_p sigma_e``, ``2b_p``, ``(a)b``).

    A name directly before a parenthesis is a call (``abs(b_p)``), left for the parser to judge, as is anything
    Python would not tokenize.
    """
    import io
    import keyword
    import tokenize

    if "\n" in text:
        return text
    try:
        tokens = [t for t in tokenize.generate_tokens(io.StringIO(text).readline)
                  if t.type not in (tokenize.NEWLINE, tokenize.NL, tokenize.ENDMARKER, tokenize.INDENT,
                                    tokenize.DEDENT)]
    except (tokenize.TokenError, SyntaxError, IndentationError):
        return text

    def ends_factor(t):
        return (t.type == tokenize.NAME and not keyword.iskeyword(t.string)) or t.type == tokenize.NUMBER \
            or t.string == ")"

    def starts_factor(t):
        return (t.type == tokenize.NAME and not keyword.iskeyword(t.string)) or t.type == tokenize.NUMBER \
            or t.string == "("

    def product(left, right):
        if not (ends_factor(left) and starts_factor(right)):
            return False
        if left.type == tokenize.NAME and right.string == "(":   # a call, unless a space parts a factor from it
            return left.end[1] < right.start[1] and left.string not in _FUNCTIONS
        return left.end[1] < right.start[1] or left.type != tokenize.NAME   # "b_p s_b"; "2b_p", "(a)b"

    out, last = [], 0
    for left, right in zip(tokens, tokens[1:]):
        if product(left, right):
            out.append(text[last:left.end[1]] + "*")
            last = left.end[1]
    out.append(text[last:])
    return "".join(out)


def _read_v_dot(answer):
    """The reader's ``V_dot`` as a syntax tree of allowed pieces only (names, numbers, + - * / and small powers).

    Nothing is evaluated: the text is parsed by :mod:`ast` and every node is checked, so a huge power or an
    unknown name gets words, not a long computation. Written as a student writes it (``-1/2 e'Qe + ...``,
    a minus sign copied from the rendered notebook, ``V_dot = ...``) it is read as the formula meant.
    """
    if isinstance(answer, (bool, type(None))) or not isinstance(answer, (str, int, float)) and \
            type(answer).__module__.split(".")[0] != "sympy":
        raise ValueError("give V_dot as text, a formula in " + ", ".join(V_DOT_SYMBOLS)
                         + ", e.g. \"2*eQe - b_p*sigma_e\"")
    text = str(answer).strip()
    if len(text) > V_DOT_MAX_CHARS:
        raise ValueError(f"the formula is {len(text)} characters long; V_dot fits in well under "
                         f"{V_DOT_MAX_CHARS}: simplify it")
    for typeset, python in _TYPESET.items():
        text = text.replace(typeset, python)
    for written, name in _WRITTEN:
        text = written.sub(name, text)
    text = _LEFT_SIDE.sub("", text).rstrip().rstrip(";").strip()
    if not text:
        raise ValueError("the formula is empty")
    text = _explicit_products(text)
    try:
        tree = ast.parse(text.replace("^", "**"), mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        raise ValueError(f"{text!r}: write the formula as Python would, with * for products and only the named "
                         "scalars, e.g. \"-eQe/2 + b_p*sigma_e\"") from None
    nodes = sum(1 for _ in ast.walk(tree))
    if nodes > V_DOT_MAX_NODES:
        raise ValueError("the formula is too long to be V_dot: simplify it")
    return tree.body


def _v_dot_expression(node, names):
    """The sympy polynomial of an allowed syntax tree (degree at most ``V_DOT_MAX_DEGREE``); a ValueError otherwise."""
    import sympy as sp

    def build(n):
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)) and not isinstance(n.value, bool):
            if not abs(n.value) <= V_DOT_MAX_CONSTANT:
                raise ValueError(f"the number {n.value!r} is far too large to appear in V_dot")
            return sp.Rational(repr(n.value)) if isinstance(n.value, float) else sp.Integer(n.value), 0
        if isinstance(n, ast.Name):
            if n.id not in names:
                raise ValueError(f"{n.id!r} is not one of the named scalars: write V_dot in "
                                 + ", ".join(V_DOT_SYMBOLS))
            return names[n.id], 1
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and len(n.args) == 1 and not n.keywords \
                and isinstance(n.args[0], ast.Name) and n.args[0].id == "b_p":
            if n.func.id in ("abs", "Abs"):
                return names["abs_b_p"], 1
            if n.func.id in ("sign", "sgn"):
                return names["s_b"], 1
        if isinstance(n, ast.Call):
            raise ValueError("the only functions V_dot needs are abs(b_p) and sign(b_p); write the rest with "
                             "the named scalars and + - * /")
        if isinstance(n, ast.UnaryOp) and isinstance(n.op, (ast.USub, ast.UAdd)):
            value, degree = build(n.operand)
            return (-value if isinstance(n.op, ast.USub) else value), degree
        if isinstance(n, ast.BinOp) and isinstance(n.op, ast.Pow):
            base, degree = build(n.left)
            exponent = n.right
            sign = 1
            if isinstance(exponent, ast.UnaryOp) and isinstance(exponent.op, ast.USub):
                sign, exponent = -1, exponent.operand
            if not (isinstance(exponent, ast.Constant) and isinstance(exponent.value, int)
                    and not isinstance(exponent.value, bool) and abs(exponent.value) <= 4):
                raise ValueError("V_dot needs no powers beyond small whole ones (at most 4)")
            power = sign * exponent.value
            if power < 0 and degree > 0:
                raise ValueError("V_dot has no negative powers of the named scalars")
            return base ** power, degree * abs(power)
        if isinstance(n, ast.BinOp) and isinstance(n.op, (ast.Add, ast.Sub, ast.Mult, ast.Div)):
            (left, dl), (right, dr) = build(n.left), build(n.right)
            if isinstance(n.op, ast.Add):
                return left + right, max(dl, dr)
            if isinstance(n.op, ast.Sub):
                return left - right, max(dl, dr)
            if isinstance(n.op, ast.Mult):
                return left * right, dl + dr
            if dr > 0:
                raise ValueError("V_dot has no division by e'Qe, sigma_e, theta_tilde'omega or the gains: divide "
                                 "by numbers only")
            if right == 0:
                raise ValueError("the formula divides by zero")
            return left / right, dl
        raise ValueError("write V_dot with the named scalars, numbers and + - * / only")

    value, degree = build(node)
    if degree > V_DOT_MAX_DEGREE:
        raise ValueError("the formula has products of far more factors than V_dot has: simplify it")
    return value


#: Where the mixed terms of a reader's V_dot stand, as a function of the plant's sign s = sgn(b_p) and the sign
#: s_hat written in the law (s_b in the reader's formula): coefficient of sigma_e theta_tilde'omega, over |b_p|,
#: = A + B s + C s_hat + D s s_hat. The derivation gives B = 1 (the error model's +b_p), C = -1 (the law's
#: -|b_p| s_b), A = D = 0; with s_hat = s the two cancel. Trying s_hat = -s as well (the lesson's section 6)
#: tells apart a line that cancels for the right reason from two slips that cancel each other.
_RIGHT_MIX = (0, 1, -1, 0)


def _v_dot_analysis(answer):
    """The reader's ``V_dot`` taken apart: its ``e'Qe`` coefficients, its mixed-term coordinates, its stray terms.

    Returns
    -------
    dict
        ``eQe``: the coefficient of ``e'Qe`` for each ``(s, s_hat)`` of {+1, -1}^2 (``b_p = s |b_p|``,
        ``s_b = s_hat`` substituted); ``mix``: ``(A, B, C, D)`` as in ``_RIGHT_MIX``, or ``None`` when a mixed
        term carries no gain; ``stray``: the terms that are neither a multiple of ``e'Qe`` nor of
        ``sigma_e theta_tilde'omega``, as written; ``used``: the reader's symbols; ``names``.
    """
    import sympy as sp

    eQe, sigma, tw = sp.symbols("eQe sigma_e theta_tilde_omega", real=True)
    m = sp.Symbol("abs_b_p", positive=True)
    b_p, s_b = sp.symbols("b_p s_b", real=True)
    names = {"eQe": eQe, "sigma_e": sigma, "theta_tilde_omega": tw, "b_p": b_p, "abs_b_p": m, "s_b": s_b}
    signals = {eQe, sigma, tw}
    expression = _v_dot_expression(_read_v_dot(answer), names)

    def split(expr):
        c_eQe, c_mix, stray = sp.Integer(0), sp.Integer(0), []
        for term in sp.Add.make_args(sp.expand(expr)):
            if not (term / eQe).free_symbols & signals:
                c_eQe += term / eQe
            elif not (term / (sigma * tw)).free_symbols & signals:
                c_mix += term / (sigma * tw)
            elif term != 0:
                stray.append(term)
        return sp.expand(c_eQe), sp.expand(c_mix), stray

    stray = split(expression)[2]
    coefficients, mixed = {}, {}
    for s in (1, -1):
        for s_hat in (1, -1):
            c_eQe, c_mix, _ = split(expression.subs({b_p: s * m, s_b: s_hat}, simultaneous=True))
            coefficients[s, s_hat] = c_eQe
            mixed[s, s_hat] = sp.expand(c_mix / m)
    if any(value.free_symbols for value in mixed.values()):
        mix = None
    else:
        f = {key: sp.nsimplify(value) for key, value in mixed.items()}
        mix = tuple(sp.Rational(sum(f[s, h] * w(s, h) for s in (1, -1) for h in (1, -1)), 4)
                    for w in (lambda s, h: 1, lambda s, h: s, lambda s, h: h, lambda s, h: s * h))
    return dict(eQe=coefficients, mix=mix, stray=stray, used=expression.free_symbols, names=names)


_CANCELLED = ("-1/2 e'Qe is right, and it is where the derivation ends. Now write the line before it, with the two "
              "mixed terms still apart (one from the error model, one from the law): that line shows where s_b is "
              "used")
_WRONG_SIGN_LEFT = ("your mixed terms add up to 2 b_p sigma_e theta_tilde'omega instead of cancelling: that is what "
                    "a law of the wrong sign leaves (notebook 4). With the law's -s_b they cancel: write both, "
                    "+b_p sigma_e theta_tilde'omega from the error model and -|b_p| s_b sigma_e theta_tilde'omega "
                    "from the law")


def _error_model_term(A, B) -> str | None:
    """What is wrong with the error model's mixed term (coordinate ``B``, expected 1), or None."""
    import sympy as sp

    half = sp.Rational(1, 2)
    if B == 1:
        return None
    if B == 0 and A == 1:
        return ("your mixed terms cancel only for a positive gain: the error model carries b_p itself (the plant "
                "multiplies u by b_p), not |b_p|; the magnitude |b_p| enters only through V")
    if B == 0:
        return ("the error model's term b_p sigma_e theta_tilde'omega is missing: insert e_dot = A_m e + "
                "b_p b0 theta_tilde'omega into e'P e_dot")
    if B == -1:
        return ("the sign of the error model's term is off: e_dot = A_m e + b_p b0 theta_tilde'omega puts "
                "+b_p sigma_e theta_tilde'omega into e'P e_dot")
    if B in (2, half):
        return (f"the error model's term is b_p sigma_e theta_tilde'omega, not {B} times it: d/dt 1/2 e'Pe = "
                "e'P e_dot (both factors e are differentiated, and the 2 cancels the 1/2)")
    return f"the error model's term should be +b_p sigma_e theta_tilde'omega; yours is {B} times that"


def _law_term(A, C, D) -> str | None:
    """What is wrong with the law's mixed term (coordinate ``C``, expected -1), or None."""
    import sympy as sp

    half = sp.Rational(1, 2)
    if C == -1:
        return None
    if C == 0 and D == -1:
        return ("your mixed terms cancel only for a positive gain: V weights the parameter part by |b_p|, not b_p "
                "(with b_p < 0 that V would not be positive), so the parameter part is -|b_p| s_b sigma_e "
                "theta_tilde'omega")
    if C == 0 and A == -1:
        return ("your mixed terms cancel only for a positive gain: the law's sign s_b is missing; the parameter "
                "part is -|b_p| s_b sigma_e theta_tilde'omega")
    if C == 0:
        return ("the parameter part is missing: d/dt of 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde is "
                "|b_p| theta_tilde' Gamma^-1 theta_hat_dot, with the law inserted")
    if C == 1:
        return ("the law has a minus sign, theta_hat_dot = -s_b Gamma omega sigma_e, so the parameter part is "
                "-|b_p| s_b sigma_e theta_tilde'omega")
    if C in (-2, -half):
        return (f"the parameter part is -|b_p| s_b sigma_e theta_tilde'omega, not {-C} times it: d/dt 1/2 "
                "theta_tilde' Gamma^-1 theta_tilde = theta_tilde' Gamma^-1 theta_hat_dot, and Gamma^-1 Gamma = I")
    return f"the law's term should be -|b_p| s_b sigma_e theta_tilde'omega; yours is {-C} times that"


def _check_V_dot(answer):
    import sympy as sp

    found = _v_dot_analysis(answer)
    names, used = found["names"], found["used"]
    problems = []
    if found["stray"]:
        shown = ", ".join(str(term) for term in found["stray"][:3])
        problems.append(f"{shown}: terms V_dot does not have; each of its terms is a number times e'Qe, or a gain "
                        "(b_p, |b_p|, s_b) times sigma_e*theta_tilde_omega")
    values = set(found["eQe"].values())
    k = next(iter(values))                                      # the reader's coefficient of e'Qe
    if len(values) > 1 or not k.is_number:
        problems.append("the dissipation term is -1/2 e'Qe: a fixed number times e'Qe, with no b_p, |b_p| or s_b "
                        "in it")
    elif k == -1:
        problems.append("the factor 1/2 is missing: d/dt 1/2 e'Pe = e'P e_dot, and e'P A_m e = "
                        "1/2 e'(A_m'P + P A_m)e = -1/2 e'Qe")
    elif k == sp.Rational(1, 2):
        problems.append("the dissipation term has the wrong sign: A_m'P + P A_m = -Q, so it is -1/2 e'Qe")
    elif k == 0:
        problems.append("there is no e'Qe term: the tracking part gives the dissipation term -1/2 e'Qe")
    elif k != sp.Rational(-1, 2):
        problems.append(f"the dissipation term should be -1/2 e'Qe; yours is {k} e'Qe")
    mix = found["mix"]
    if mix is None:
        problems.append("a mixed term carries no gain: the error model's term carries b_p, the law's term |b_p| "
                        "(from V's weight), so each is a gain times sigma_e theta_tilde'omega")
    elif mix != _RIGHT_MIX and not found["stray"]:
        A, B, C, D = mix
        if mix == (0, 0, 0, 0):
            if not problems:
                problems.append(_CANCELLED)
        elif mix == (0, 2, 0, 0):
            problems.append(_WRONG_SIGN_LEFT)
        elif mix == (0, -1, 1, 0):
            problems.append("your two mixed terms cancel, but only because two slips cancel each other: the error "
                            "model gives +b_p sigma_e theta_tilde'omega and the law -|b_p| s_b sigma_e "
                            "theta_tilde'omega, and you have both signs the other way round (with a wrong s_b, "
                            "notebook 4, your line would not leave 2 b_p)")
        else:
            said = [m for m in (_error_model_term(A, B), _law_term(A, C, D)) if m]
            problems.extend(said or ["the two mixed terms should be +b_p sigma_e theta_tilde'omega (the error model) "
                                     "and -|b_p| s_b sigma_e theta_tilde'omega (the law)"])
    if problems:
        return False, "; ".join(problems)
    return True, ("V_dot = -1/2 e'Qe + b_p sigma_e theta_tilde'omega - |b_p| s_b sigma_e theta_tilde'omega, "
                  "and |b_p| s_b = b_p cancels the mixed terms, for either sign of b_p. With the wrong sign in the "
                  "law they would leave 2 b_p sigma_e theta_tilde'omega (notebook 4)")


def V_dot_derivation_solution():
    # tracking part: d/dt 1/2 e'Pe = e'P e_dot = e'P A_m e + b_p (e'P b0) theta_tilde'omega
    #                = -1/2 e'Qe + b_p sigma_e theta_tilde'omega        (e'P A_m e = 1/2 e'(A_m'P + P A_m)e)
    tracking = "-eQe/2 + b_p*sigma_e*theta_tilde_omega"
    # parameter part: d/dt 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde = |b_p| theta_tilde' Gamma^-1 theta_hat_dot,
    #                 with theta_hat_dot = -s_b Gamma omega sigma_e: Gamma^-1 Gamma = I
    parameter = "-abs_b_p*s_b*sigma_e*theta_tilde_omega"
    return f"{tracking} + ({parameter})"


register(Exercise(
    name="V_dot_derivation", notebook=NOTEBOOK, level="apply",
    prompt=("Differentiate V = 1/2 e'Pe + 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde along the loop (the error "
            "model and the law theta_hat_dot = -s_b Gamma omega sigma_e inserted) and give V_dot as text, a formula "
            "in the scalars " + ", ".join(f"{k} ({v})" for k, v in V_DOT_SYMBOLS.items())
            + ". Write the line before the mixed terms cancel."),
    checker=_check_V_dot,
    wrong_answers=(
        "-eQe + b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",      # the 1/2 lost
        "-eQe/2 + b_p*sigma_e*theta_tilde_omega + abs_b_p*s_b*sigma_e*theta_tilde_omega",    # the law's minus lost
        "-eQe/2 + abs_b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",  # |b_p| for b_p
        "-eQe/2 + b_p*sigma_e*theta_tilde_omega - b_p*s_b*sigma_e*theta_tilde_omega",        # b_p in V for |b_p|
        "-eQe/2 + b_p*sigma_e*theta_tilde_omega - abs_b_p*sigma_e*theta_tilde_omega",        # s_b left out
        "eQe/2",                                                                              # sign of e'Qe
        "-eQe/2 - abs_b_p*s_b*sigma_e*theta_tilde_omega",                                    # error model's term lost
        "-eQe/2 - b_p*sigma_e*theta_tilde_omega + abs_b_p*s_b*sigma_e*theta_tilde_omega",    # two slips that cancel
        "-eQe/2",                                                                             # after the cancellation
    ),
    hint=("a formula as text, e.g. \"2*eQe - b_p*sigma_e\", in eQe, sigma_e, theta_tilde_omega, b_p, abs_b_p, "
          "s_b"),
    solution=V_dot_derivation_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 3. apply: V for a given e and theta_tilde

V_RTOL = 1e-3   # V to 4 significant digits, as the prompt asks
V_CASE = dict(changes=dict(b_p=-2.0, sign_b=-1.0), e=(0.4, -0.2), theta_tilde=(1.0, -0.5, 0.5))


def v_case_loop() -> ClosedLoop:
    return ClosedLoop(LESSON_EXAMPLE.replace(**V_CASE["changes"]))


def v_case_value(loop: ClosedLoop | None = None) -> float:
    """The package's ``V`` at the exercise's ``e`` and ``theta_tilde`` (``x_m = 0``, so ``x = e``)."""
    loop = v_case_loop() if loop is None else loop
    z = np.concatenate([V_CASE["e"], np.zeros(loop.order), loop.theta_star + np.asarray(V_CASE["theta_tilde"])])
    return float(compute_diagnostics(z[None, :], np.array([1.0]), loop).V[0])


def _check_V_value(answer):
    if isinstance(answer, str):
        try:
            answer = float(answer)
        except ValueError:
            raise ValueError(f"give V as one number, e.g. 0.5, not the text {answer!r}") from None
    if np.size(answer) == 1 and not isinstance(answer, (dict, bytes)):
        answer = np.ravel(np.asarray(answer, dtype=object))[0]   # [0.29] or [[0.29]]: the one number inside
    value = float(_numbers(answer, (), "V as one number"))
    loop = v_case_loop()
    right = v_case_value(loop)
    e, tt = np.asarray(V_CASE["e"]), np.asarray(V_CASE["theta_tilde"])
    state = 0.5 * e @ loop.P @ e
    G_inv = np.linalg.inv(loop.Gamma)
    param = 0.5 * tt @ G_inv @ tt
    b_p = loop.plant.b_p
    if np.isclose(value, right, rtol=V_RTOL, atol=0):
        return True, (f"V = 1/2 e'Pe + 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde = {state:.6g} + "
                      f"{abs(b_p) * param:.6g}"
                      f" = {right:.6g}: positive, as a Lyapunov function must be")
    candidates = [
        (state + b_p * param, ("V cannot be negative, and yours is: you used b_p = -2 where |b_p| = 2 belongs "
                               "(V carries |b_p| = s_b b_p so that its parameter part is never negative)")),
        (state + param, "the parameter part is weighted by |b_p| = 2: 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde"),
        (state + abs(b_p) * 0.5 * tt @ loop.Gamma @ tt, "use Gamma^-1, not Gamma, in the parameter part"),
        (2 * right, "you left out the factors 1/2"),
        (state, "you have only the tracking part 1/2 e'Pe; add 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde"),
        (abs(b_p) * param, "you have only the parameter part; add 1/2 e'Pe with the lesson's P"),
    ]
    for candidate, message in candidates:
        if np.isclose(value, candidate, rtol=V_RTOL, atol=0):
            return False, message
    if value < 0:
        return False, ("V cannot be negative: 1/2 e'Pe >= 0 because P > 0, and 1/2 |b_p| theta_tilde' Gamma^-1 "
                       "theta_tilde >= 0 because |b_p| > 0 and Gamma > 0; check the signs in your sum")
    if value == 0:
        return False, "V is zero only at e = 0 and theta_tilde = 0, and here neither is zero"
    if np.isclose(value, right, rtol=0.02, atol=0):
        return False, (f"close, but rounded too coarsely: {value:g} is within 2 % of V. Give V to 4 significant "
                       "digits (or exactly); the arithmetic is right so far")
    for power in (-3, -2, -1, 1, 2, 3):
        if np.isclose(value, right * 10.0 ** power, rtol=V_RTOL, atol=0):
            return False, f"the digits are right but the decimal point has slipped: yours is 10^{power} times V"
    return False, (f"the tracking part 1/2 e'Pe is {state:.4g}; check the parameter part "
                   "1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde with Gamma = diag(8, 8, 5)")


def V_value_solution():
    e = np.array([0.4, -0.2])
    theta_tilde = np.array([1.0, -0.5, 0.5])
    P = np.array([[9 / 8, 1 / 8], [1 / 8, 5 / 32]])
    Gamma = np.diag([8.0, 8.0, 5.0])
    b_p = -2.0
    tracking_part = 0.5 * e @ P @ e                                                    # 0.083125
    parameter_part = 0.5 * abs(b_p) * theta_tilde @ np.linalg.inv(Gamma) @ theta_tilde   # 0.20625: |b_p|, not b_p
    return tracking_part + parameter_part


register(Exercise(
    name="V_value", notebook=NOTEBOOK, level="apply",
    prompt=("For the lesson's loop but with b_p = -2 (and s_b = -1): P = [[9/8, 1/8], [1/8, 5/32]], "
            "Gamma = diag(8, 8, 5). Compute V for e = (0.4, -0.2) and theta_tilde = (1, -0.5, 0.5), to 4 "
            "significant digits (or exactly)."),
    checker=_check_V_value,
    wrong_answers=(-0.123125, 0.18625, 11.333125, 0.57875, -0.289375),
    hint="one number, e.g. 0.5",
    solution=V_value_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 4. apply: P by hand for Q = diag(2, 1)

P_Q = np.diag([2.0, 1.0])


def p_case() -> np.ndarray:
    """``P`` solving ``A_m^T P + P A_m = -diag(2, 1)`` for the lesson's ``A_m``, by the package."""
    return lyapunov_matrix(ClosedLoop(LESSON_EXAMPLE).model.A_m, P_Q)


def _transposed_convention(Q) -> np.ndarray:
    """The solution of ``A_m P + P A_m^T = -Q`` (the other convention), as a student might compute it."""
    A_m = ClosedLoop(LESSON_EXAMPLE).model.A_m
    return lyapunov_matrix(A_m.T, Q)


P_ATOL = 5e-5   # exact fractions or at least 4 decimals, as the prompt asks


def _check_P_by_hand(answer):
    if not isinstance(answer, (str, bytes, dict)) and answer is not None and np.size(answer) == 4 \
            and np.ndim(answer) in (1, 2) and np.shape(answer) != (2, 2):
        answer = np.reshape(np.asarray(answer, dtype=object), (2, 2))   # four numbers, row by row
    P = _numbers(answer, (2, 2), "P as a 2 x 2 matrix [[p11, p12], [p21, p22]]")
    right = p_case()
    A_m = ClosedLoop(LESSON_EXAMPLE).model.A_m
    if np.allclose(P, right, rtol=0, atol=P_ATOL):
        return True, (f"P = {np.round(right, 6).tolist()}: symmetric, positive definite and A_m'P + PA_m = -Q "
                      "(p12 = 1/4 from the (1,1) entry, p22 = 3/16 from the (2,2) entry, then p11)")
    if np.allclose(P, right, rtol=0, atol=5e-3):
        return False, ("close, but rounded too coarsely: give each entry as an exact fraction (e.g. 7/4) or to at "
                       "least 4 decimals")
    if not np.allclose(P, P.T, rtol=1e-9, atol=1e-12):
        diag = "the diagonal is right; " if np.allclose(np.diag(P), np.diag(right), rtol=0, atol=P_ATOL) else ""
        return False, (f"{diag}P must be symmetric (p12 = p21): the Lyapunov equation is symmetric, so is its "
                       "solution")
    if np.allclose(P, _transposed_convention(P_Q), rtol=0, atol=P_ATOL):
        return False, ("this P solves A_m P + P A_m' = -Q, the other convention (python-control's lyap, scipy with "
                       "A_m); the proof needs A_m' P + P A_m = -Q")
    if np.allclose(P, lyapunov_matrix(A_m, None), rtol=0, atol=P_ATOL):
        return False, "that is the lesson's P, for Q = I; here Q = diag(2, 1) changes the (1,1) equation"
    if np.allclose(-P, right, rtol=0, atol=P_ATOL):
        return False, ("every sign is flipped: that P solves A_m'P + PA_m = +Q and is negative definite; the "
                       "equation has -Q on the right, and P > 0")
    if np.allclose(P[[1, 0]][:, [1, 0]], right, rtol=0, atol=P_ATOL):
        return False, ("p11 and p22 are swapped: p11 multiplies e1^2 in e'Pe; the (1,1) entry of A_m'P + PA_m is "
                       "-8 p12, the (2,2) entry 2 p12 - 8 p22")
    ratio = float(np.sum(P * right) / np.sum(right * right))
    if ratio > 0.05 and abs(ratio - 1) > 1e-3 and np.allclose(P, ratio * right, rtol=0, atol=P_ATOL):
        return False, (f"your P is {ratio:.4g} times the solution: the shape is right; check the right-hand side, "
                       "-Q with Q = diag(2, 1), and the factor 2 in 2 p12 and 2 p22")
    residual = A_m.T @ P + P @ A_m + P_Q
    return False, (f"A_m'P + PA_m + Q should be zero, but is {np.round(residual, 4).tolist()}: write the three "
                   "distinct entries of A_m'P + PA_m = -Q and solve for p12, p22, p11")


def P_by_hand_solution():
    # P = [[p1, p2], [p2, p3]]; the distinct entries of A_m'P + P A_m for A_m = [[0, 1], [-4, -4]] are
    # (1,1): -8 p2,   (2,2): 2 p2 - 8 p3,   (1,2): p1 - 4 p2 - 4 p3;   set them to -2, -1, 0 (Q = diag(2, 1))
    p2 = 2 / 8
    p3 = (1 + 2 * p2) / 8
    p1 = 4 * p2 + 4 * p3
    return np.array([[p1, p2], [p2, p3]])          # [[7/4, 1/4], [1/4, 3/16]]


register(Exercise(
    name="P_by_hand", notebook=NOTEBOOK, level="apply",
    prompt=("Solve A_m' P + P A_m = -Q by hand for the lesson's A_m = [[0, 1], [-4, -4]] and Q = diag(2, 1). "
            "Give P as a 2 x 2 matrix, in exact fractions (e.g. 7/4) or to at least 4 decimals."),
    checker=_check_P_by_hand,
    wrong_answers=(
        [[1.28125, -1.0], [-1.0, 1.125]],             # A_m P + P A_m' = -Q
        [[1.125, 0.125], [0.125, 0.15625]],           # P for Q = I
        [[1.75, 0.5], [0.0, 0.1875]],                 # asymmetric: 2 p12 written once
    ),
    hint="a 2 x 2 matrix such as [[1, 0], [0, 1]]",
    solution=P_by_hand_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 5. apply: sigma_e for that P

def _check_sigma_e(answer):
    c = _numbers(answer, (2,), "the two coefficients [c1, c2] of sigma_e = c1 e1 + c2 e2")
    P = p_case()
    right = P @ input_vector(2)
    if _close(c, right):
        return True, (f"the filtered error is sigma_e = e'P b0 = {right[0]:g} e1 + {right[1]:g} e2: "
                      "b0 = [0, 1]' picks the last column "
                      "of P")
    if _close(c, P @ np.array([1.0, 0.0])):
        return False, "that is the first column of P; b0 = [0, 1]' picks the last column"
    if _close(c[::-1], right):
        return False, "the numbers are right but in the wrong order: c1 multiplies e1, c2 multiplies e2"
    if np.allclose(c, right, rtol=0, atol=5e-3):
        return False, "close, but rounded too coarsely: give c1 and c2 exactly (fractions) or to 4 decimals"
    if _close(c, lyapunov_matrix(ClosedLoop(LESSON_EXAMPLE).model.A_m, None) @ input_vector(2)):
        return False, "those are the lesson's coefficients 1/8, 5/32, for Q = I; use the P of Q = diag(2, 1)"
    if _close(c, _transposed_convention(P_Q) @ input_vector(2)):
        return False, "that is the last column of the P of A_m P + P A_m' = -Q, the other convention"
    return False, "sigma_e = e'P b0: multiply P by b0 = [0, 1]' (the P of the previous exercise)"


def sigma_e_coefficients_solution():
    A_m = companion_matrix([4.0, 4.0])
    P = lyapunov_matrix(A_m, np.diag([2.0, 1.0]))  # the P of the previous exercise
    return P @ input_vector(2)                     # b0 = [0, 1]' picks P's last column: (1/4, 3/16)


register(Exercise(
    name="sigma_e_coefficients", notebook=NOTEBOOK, level="apply",
    prompt=("With the P of Q = diag(2, 1) from the previous exercise, sigma_e = e'P b0 = c1 e1 + c2 e2. "
            "Give [c1, c2]."),
    checker=_check_sigma_e,
    wrong_answers=([1.75, 0.25], [0.125, 0.15625], [-1.0, 1.125]),
    hint="two numbers, e.g. [0.5, 0.25]",
    solution=sigma_e_coefficients_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 6. analyse: a further tenfold Gamma

GAMMA_BASE = np.array([8.0, 8.0, 5.0])
GAMMA_SCALES = (10.0, 100.0)
SETTLE_THRESHOLD = 0.01
#: Changes smaller than this fraction count as "same".
SAME_WITHIN = 0.05


def settling_time(result, threshold: float = SETTLE_THRESHOLD) -> float:
    """The first time after which ``||e(t)||`` stays below ``threshold`` (``inf`` if it never does)."""
    norm = np.linalg.norm(result.e, axis=1)
    above = np.flatnonzero(norm >= threshold)
    if above.size == 0:
        return float(result.t[0])
    if above[-1] + 1 >= norm.size:
        return float("inf")
    return float(result.t[above[-1] + 1])


@lru_cache(maxsize=None)
def gamma_runs():
    """``(settling time, peak |u|)`` of the lesson's loop at ``Gamma = s diag(8, 8, 5)`` for each scale ``s``."""
    out = {}
    for scale in GAMMA_SCALES:
        res = simulate(Gamma=tuple(scale * GAMMA_BASE))
        out[scale] = (settling_time(res), float(np.max(np.abs(res.u))))
    return out


def _trend(new: float, old: float, words) -> str:
    if abs(new - old) <= SAME_WITHIN * abs(old):
        return "same"
    return words[1] if new > old else words[0]


_WORDS = {"settling": ("shorter", "longer"), "peak_u": ("smaller", "larger")}
_SYNONYMS = {"faster": "shorter", "slower": "longer", "sooner": "shorter", "later": "longer", "less": "smaller",
             "more": "larger", "bigger": "larger", "higher": "larger", "lower": "smaller", "unchanged": "same",
             "about the same": "same", "the same": "same", "stays the same": "same", "no change": "same",
             "similar": "same", "equal": "same", "increases": "larger", "grows": "larger", "rises": "larger",
             "decreases": "smaller", "falls": "smaller", "drops": "smaller"}


def _check_gamma_hundredfold(answer):
    if not isinstance(answer, dict) or set(answer) != set(_WORDS):
        raise ValueError("give a dict {'settling': ..., 'peak_u': ...}")
    runs = gamma_runs()
    (t10, u10), (t100, u100) = runs[GAMMA_SCALES[0]], runs[GAMMA_SCALES[1]]
    truth = {"settling": _trend(t100, t10, _WORDS["settling"]), "peak_u": _trend(u100, u10, _WORDS["peak_u"])}
    wrong = []
    for key, (low, high) in _WORDS.items():
        said = str(answer[key]).strip().lower()
        said = _SYNONYMS.get(said, said)
        if said not in (low, high, "same"):
            raise ValueError(f"{key} must be '{low}', 'same' or '{high}', got {answer[key]!r}")
        if said != truth[key]:
            wrong.append(key)
    facts = (f"time to ||e|| < {SETTLE_THRESHOLD}: {t10:.2f} s at 10x, {t100:.2f} s at 100x; peak |u|: "
             f"{u10:.2f} at 10x, {u100:.2f} at 100x")
    if not wrong:
        return True, f"{facts}. Here the tenfold larger gain buys control effort, not speed"
    hints = {"settling": ("the settling time does not fall steadily as Gamma grows (3x settled sooner than 10x): "
                          "compare 10x with 100x"),
             "peak_u": "the peak |u| grows: a faster theta_hat makes u = theta_hat' omega swing harder early on"}
    return False, "; ".join(hints[key] for key in wrong) + f" (run it: {facts})"


def gamma_hundredfold_solution():
    runs = {scale: simulate(Gamma=[8.0 * scale, 8.0 * scale, 5.0 * scale]) for scale in (10, 100)}
    settle = {scale: settling_time(run) for scale, run in runs.items()}       # ||e|| stays below 0.01 after
    peak_u = {scale: np.abs(run.u).max() for scale, run in runs.items()}
    return {"settling": "same" if abs(settle[100] - settle[10]) <= 0.05 * settle[10] else
            ("shorter" if settle[100] < settle[10] else "longer"),
            "peak_u": "larger" if peak_u[100] > peak_u[10] else "smaller"}


register(Exercise(
    name="gamma_hundredfold", notebook=NOTEBOOK, level="analyse",
    prompt=("Going from Gamma = 10 diag(8, 8, 5) to Gamma = 100 diag(8, 8, 5) on the lesson's loop: does the time "
            "for ||e|| to stay below 0.01 get 'shorter', stay the 'same' (within 5 %) or get 'longer'? Does the peak "
            "|u| get 'smaller', stay the 'same' or get 'larger'? Answer {'settling': ..., 'peak_u': ...}, then run "
            "it."),
    checker=_check_gamma_hundredfold,
    wrong_answers=({"settling": "shorter", "peak_u": "larger"}, {"settling": "shorter", "peak_u": "smaller"},
                   {"settling": "longer", "peak_u": "same"}),
    hint="a dict such as {'settling': 'shorter', 'peak_u': 'same'}",
    solution=gamma_hundredfold_solution,
))


# ---------------------------------------------------------------------------------------------------------------
# 7. transfer: which hypothesis fails?

#: The theorem's hypotheses, numbered in the lesson's order.
HYPOTHESES = {
    1: "A_m is Hurwitz",
    2: "constant matching parameters theta* exist",
    3: "b_p is constant and nonzero, with a known sign s_b = sgn(b_p)",
    4: "r is bounded and piecewise continuous",
    5: "the states the controller uses (x, and x_m) are available",
}
SCENARIOS = {
    "a": "the gain is only known to lie in [-0.5, 3] (a rewirable actuator)",
    "b": "the command is a ramp, r(t) = t",
    "c": "only x1 has a sensor; x2 is not measured",
    "d": "the reference model is chosen with a_m = (-3, 2), i.e. poles at s = 1 and s = -3",
    "e": "the plant has A_p = [[-1, 1], [0, -2]] (not in canonical form) and the lesson's A_m",
}


def failed_hypotheses() -> dict[str, int]:
    """The hypothesis each scenario breaks, established with the package where it can be computed.

    (a), (d) and (e) are computed: the interval is refused by :class:`SignDefiniteSet`, the model is not
    Hurwitz, :func:`matching_parameters` refuses the plant. (b) and (c) are facts about the signals
    (a ramp grows without bound; a missing sensor), stated.
    """
    out = {"b": 4, "c": 5}
    try:
        SignDefiniteSet(-0.5, 3.0)
    except MRACInputError:
        out["a"] = 3
    if not is_hurwitz(companion_matrix((-3.0, 2.0))):
        out["d"] = 1
    try:
        matching_parameters([[-1.0, 1.0], [0.0, -2.0]], 2.0, companion_matrix(LESSON_EXAMPLE.a_m), LESSON_EXAMPLE.b_m)
    except MatchingError:
        out["e"] = 2
    return out


_FAILED_WHY = {
    "a": "an interval that contains 0 holds gains of both signs: no single s_b is known (hypothesis 3)",
    "b": "a ramp is not bounded, so x_m and the proof's bounds on omega and u are lost (hypothesis 4)",
    "c": "the law needs omega = [x; r] and e = x - x_m, i.e. the whole state (hypothesis 5)",
    "d": "a model pole at s = +1 means A_m is not Hurwitz: no P > 0 solves the Lyapunov equation (hypothesis 1)",
    "e": "the first row of A_p differs from A_m's, which b_p b0 theta_x' cannot change: no theta* (hypothesis 2)",
}


def _check_failed_hypothesis(answer):
    if not isinstance(answer, dict):
        raise ValueError("give a dict from scenario letter to hypothesis number, e.g. {'a': 1, 'b': 2, ...}")
    answer = {str(key).strip().strip("()").lower(): value for key, value in answer.items()}
    right = failed_hypotheses()
    missing = sorted(set(right) - set(answer))
    if missing:
        raise ValueError(f"give a hypothesis number for every scenario; missing {missing}")
    wrong = []
    for key in sorted(right):
        given = answer[key]
        digits = re.fullmatch(r"\s*\(?\s*(?:hypothesis|h)?\s*(\d)\s*\)?\s*", given, re.IGNORECASE) \
            if isinstance(given, str) else None
        try:
            number = int(digits.group(1)) if digits else int(given)
            if isinstance(given, bool) or number != float(given if not digits else number):
                raise ValueError
        except (TypeError, ValueError):
            raise ValueError(f"scenario {key}: give the hypothesis as a number 1-5, got {given!r}") from None
        if number != right[key]:
            wrong.append(f"({key}) is not hypothesis {number}: {_FAILED_WHY[key]}")
    if not wrong:
        return True, "all five: " + "; ".join(f"({k}) {_FAILED_WHY[k]}" for k in sorted(right))
    return False, f"{len(right) - len(wrong)} of {len(right)} right. " + "; ".join(wrong)


def failed_hypothesis_solution():
    answer = {"b": 4, "c": 5}                  # (b) a ramp is unbounded; (c) the law needs the whole state
    try:
        SignDefiniteSet(-0.5, 3.0)             # an interval holding 0 has no single sign
    except MRACInputError:
        answer["a"] = 3
    if not is_hurwitz(companion_matrix([-3.0, 2.0])):
        answer["d"] = 1                        # a model pole at s = +1
    try:
        matching_parameters([[-1.0, 1.0], [0.0, -2.0]], 2.0, companion_matrix([4.0, 4.0]), 4.0)
    except MatchingError:
        answer["e"] = 2                        # no theta* exists
    return answer


register(Exercise(
    name="failed_hypothesis", notebook=NOTEBOOK, level="transfer",
    prompt=("The theorem's hypotheses: " + "; ".join(f"({k}) {v}" for k, v in HYPOTHESES.items())
            + ". For each scenario give the number of the hypothesis it breaks: "
            + "; ".join(f"({k}) {v}" for k, v in SCENARIOS.items()) + "."),
    checker=_check_failed_hypothesis,
    wrong_answers=({"a": 3, "b": 5, "c": 4, "d": 1, "e": 2}, {"a": 2, "b": 4, "c": 5, "d": 1, "e": 3},
                   {"a": 3, "b": 4, "c": 5, "d": 2, "e": 2}),
    hint="a dict such as {'a': 1, 'b': 2, 'c': 3, 'd': 4, 'e': 5}",
    solution=failed_hypothesis_solution,
))
