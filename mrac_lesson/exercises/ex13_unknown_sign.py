"""Exercises of ``13_unknown_sign``: which functions are Nussbaum functions, how many sign changes the gain
makes from a given start, and what breaks when the integral of ``N`` is bounded on one side.

The checkers compare with what the package computes (:func:`mrac_lesson.topics.nussbaum.check_nussbaum` on
the candidates, a run of the regulation law, runs with a one-sided ``N``), never with a number written
here. Each exercise's worked solution is a function of this module (``solve_<name>``), shown only on
request by ``ml.exercises.solution(name)``. ``kappa`` is the Nussbaum gain's state (``k`` is kept for
``k_p``).
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np

from . import Exercise, answer_number as _as_number, register

NOTEBOOK = "13_unknown_sign"

#: The candidates of the first exercise, by letter, with the text the prompt shows.
CANDIDATES = {
    "A": ("kappa^2 sin kappa", lambda k: np.square(k) * np.sin(k)),
    "B": ("kappa cos kappa", lambda k: np.asarray(k) * np.cos(k)),
    "C": ("kappa^2 (1 + cos kappa)", lambda k: np.square(k) * (1.0 + np.cos(k))),
    "D": ("kappa^3 cos kappa", lambda k: np.asarray(k) ** 3 * np.cos(k)),
    "E": ("sin kappa", lambda k: np.sin(k)),
}
#: The start of the second exercise: the regulation law on x_dot = x + 2 u from x(0) = 1, kappa(0) = 5.
SEARCH_START = {"b_p": 2.0, "x0": 1.0, "kappa0": 5.0}
#: The steps of the argument of section 3, as the third exercise names them.
STEPS = {
    "a": "V = x^2/2 >= 0",
    "b": "V(t) = V(0) + (1/gamma) [-a_1 (kappa - kappa0) + b_p int N]",
    "c": "kappa stays bounded",
    "d": "x -> 0",
}


def _nussbaum():
    from ..topics import nussbaum

    return nussbaum


# -- 1. apply: which are Nussbaum functions? ------------------------------------------------------------------
def _letters(answer) -> set:
    """The letters of an answer: a set or list of letters, or text such as "A, D", "A and D" or "AD"."""
    if isinstance(answer, str):
        words = [w for w in re.findall(r"[A-Za-z]+", answer) if w.lower() not in ("and", "or")]
        if len(words) == 1 and len(words[0]) > 1 and set(words[0].upper()) <= set(CANDIDATES):
            words = list(words[0])
    elif isinstance(answer, (set, frozenset, list, tuple)):
        words = list(answer)
    else:
        raise ValueError(f"give the letters of the Nussbaum functions among {', '.join(CANDIDATES)}, "
                         "for instance {\"A\", \"B\"}")
    letters = set()
    for word in words:
        if not isinstance(word, str) or word.strip().upper() not in CANDIDATES:
            raise ValueError(f"choose among the letters {', '.join(CANDIDATES)}; got {word!r}")
        letters.add(word.strip().upper())
    return letters


@lru_cache(maxsize=None)
def nussbaum_letters() -> frozenset:
    """The candidates :func:`~mrac_lesson.topics.nussbaum.check_nussbaum` finds to be Nussbaum functions."""
    check = _nussbaum().check_nussbaum
    return frozenset(letter for letter, (_, N) in CANDIDATES.items() if check(N).is_nussbaum)


def _check_functions(answer):
    chosen, right = _letters(answer), nussbaum_letters()
    if chosen == right:
        return True, (f"{' and '.join(sorted(right))}: their running averages swing to both +inf and -inf. B's "
                      "integral swings too, but its average stays near [-1, 1], and on a plant with -a_1 > |b_p| the "
                      "term -a_1 kappa of step 3 outgrows it.")
    if not chosen:
        return False, ("you chose none, but kappa^2 cos kappa of section 2 has relatives among the five: work out "
                       "each integral and ask whether its average reaches every height, above and below")
    if "B" in chosen:
        return False, ("B, kappa cos kappa: its integral kappa sin kappa + cos kappa - 1 does swing both ways, but "
                       "only as fast as kappa; its average stays between about -1 and 1, and on a plant with -a_1 > |b_p| "
                       "the term -a_1 kappa of step 3 outgrows it. Try nussbaum.check_nussbaum on it")
    if "C" in chosen:
        return False, ("C, kappa^2 (1 + cos kappa), is never negative: its integral only grows, so b_p times it "
                       "heads to -inf for one sign of b_p only")
    if "E" in chosen:
        return False, "E, sin kappa: its integral 1 - cos kappa stays between 0 and 2, and its average tends to 0"
    if "A" not in chosen:
        return False, ("one is missing. Look again at A, kappa^2 sin kappa: its integral is -kappa^2 cos kappa "
                       "+ 2 kappa sin kappa + 2 cos kappa - 2. What does that divided by kappa do?")
    return False, ("one is missing. Look again at D, kappa^3 cos kappa: its integral begins kappa^3 sin kappa "
                   "+ 3 kappa^2 cos kappa. What does that divided by kappa do?")


def solve_nussbaum_functions():
    from mrac_lesson.topics import nussbaum
    from mrac_lesson.exercises.ex13_unknown_sign import CANDIDATES

    # the defining property: the average (1/kappa) int_0^kappa N swings to both +inf and -inf
    return {letter for letter, (name, N) in CANDIDATES.items() if nussbaum.check_nussbaum(N).is_nussbaum}


register(Exercise(
    name="nussbaum_functions",
    notebook=NOTEBOOK,
    level="apply",
    prompt=("which of A) kappa^2 sin kappa, B) kappa cos kappa, C) kappa^2 (1 + cos kappa), D) kappa^3 cos kappa, "
            "E) sin kappa are Nussbaum functions? Give the letters as a set"),
    checker=_check_functions,
    wrong_answers=({"A", "B", "D"}, {"A", "C", "D"}, {"A", "D", "E"}, {"D"}, {"A"}),
    hint='give the letters as a set, for instance {"A", "B"}',
    solution=solve_nussbaum_functions,
))


# -- 2. analyse: how many sign changes from a given start? ----------------------------------------------------
@lru_cache(maxsize=None)
def search_sign_changes() -> int:
    """The sign changes of N(kappa(t)) along the run of :data:`SEARCH_START`."""
    nb = _nussbaum()
    res = nb.regulation(SEARCH_START["b_p"], "nussbaum", x0=SEARCH_START["x0"], kappa0=SEARCH_START["kappa0"])
    return nb.sign_changes_along(res)


_COUNT_WORDS = {"zero": 0, "none": 0, "one": 1, "once": 1, "two": 2, "twice": 2, "three": 3, "four": 4, "five": 5}


def _check_search(answer):
    if isinstance(answer, (bool, np.bool_)):
        return False, "give the number of sign changes as a whole number, not True/False"
    if isinstance(answer, str) and answer.strip().lower() in _COUNT_WORDS:
        answer = _COUNT_WORDS[answer.strip().lower()]
    value, problem = _as_number(answer, "the number of sign changes", parse_text=True)
    if problem:
        return False, ("give the number of sign changes as one whole number, for instance 2"
                       if isinstance(answer, str) else problem)
    if value < 0 or value != round(value):
        return False, f"a number of sign changes is a whole number, 0 or more; got {value:g}"
    right = search_sign_changes()
    if value == right:
        return True, ("one: at kappa = 5, N = 25 cos 5 = +7.1 pushes x away (b_p > 0), so x grows and kappa runs on "
                      "to the zero of cos at 5 pi/2 = 7.85; beyond it N is negative and large, x collapses, and "
                      "kappa_dot = x^2 stops the search in that lobe")
    if value == 0:
        return False, ("at kappa = 5, N = 25 cos 5 = +7.1: with b_p > 0 the loop is x_dot = (1 + 2 N) x, pushed away "
                       "from 0, and kappa_dot = x^2 keeps kappa moving. Where must kappa get to?")
    if value == right + 1:
        return False, ("after the first change N is negative and large (down to about -90 between 7.85 and 11.0): "
                       "with b_p > 0 that holds x, x collapses, and kappa_dot = x^2 stops the search in that lobe")
    return False, ("the search stops in the first lobe where b_p N(kappa) is negative and beats the plant; count the "
                   "zeros of cos kappa that kappa must cross from 5 to reach it")


def solve_search_from_a_start():
    from mrac_lesson.topics import nussbaum

    # from kappa(0) = 5, N = 25 cos 5 > 0 pushes x away (b_p > 0): kappa must reach the next lobe with N < 0
    run = nussbaum.regulation(2.0, "nussbaum", x0=1.0, kappa0=5.0)
    return nussbaum.sign_changes_along(run)


register(Exercise(
    name="search_from_a_start",
    notebook=NOTEBOOK,
    level="analyse",
    prompt=("the regulation law u = N(kappa) x, kappa_dot = x^2, N = kappa^2 cos kappa, on x_dot = x + 2 u from "
            "x(0) = 1 and kappa(0) = 5: how many times does N(kappa(t)) change sign?"),
    checker=_check_search,
    wrong_answers=(0, 2, 4),
    hint="give one whole number: the sign changes of N(kappa(t)) along the run",
    solution=solve_search_from_a_start,
))


# -- 3. analyse: what breaks with a one-sided integral ----------------------------------------------------------
_SIGN_WORDS = {"+1": 1, "+": 1, "1": 1, "positive": 1, "-1": -1, "-": -1, "negative": -1}


def _sign_word(text: str):
    """+1 or -1 for a sign written as text ("+1", "positive", "b_p > 0", ">0"), else None."""
    word = re.sub(r"\s+", "", text.lower())
    word = re.sub(r"^(b_?p|sgnb_?p|sign|sgn)", "", word)
    return {">0": 1, "<0": -1, "=+1": 1, "=1": 1, "=-1": -1}.get(word, _SIGN_WORDS.get(word))


def _step_letter(text: str):
    """The letter of a step written as "c", "c)", "(c)" or "step c", else None."""
    word = re.sub(r"^step\s*", "", text.strip().lower()).strip("()").strip()
    return word if word in STEPS else None


def _sign_and_step(answer):
    if not isinstance(answer, (tuple, list)) or len(answer) != 2:
        raise ValueError("give two things, the sign of b_p and the step's letter, for instance (-1, \"a\")")
    sign, step = answer
    if isinstance(sign, str):
        sign = _sign_word(sign)
    elif isinstance(sign, (int, float, np.integer, np.floating)) and not isinstance(sign, (bool, np.bool_)) \
            and float(sign) in (1.0, -1.0):
        sign = int(sign)
    else:
        sign = None
    if sign is None:
        raise ValueError("the sign of b_p is +1 or -1")
    letter = _step_letter(step) if isinstance(step, str) else None
    if letter is None:
        raise ValueError(f"the step is one of the letters {', '.join(STEPS)} (steps 1 to 4 of section 3)")
    return sign, letter


@lru_cache(maxsize=None)
def breaking_sign() -> int:
    """The sign of b_p for which the regulation law with N = kappa^2 (integral bounded below) fails."""
    nb = _nussbaum()
    failed = [b_p for b_p in (2.0, -2.0) if not nb.regulation(b_p, "nussbaum", function_name="kappa^2",
                                                             t_final=5.0).success]
    return int(np.sign(failed[0]))


def _check_one_sided(answer):
    sign, step = _sign_and_step(answer)
    right = breaking_sign()
    if sign != right:
        return False, ("with b_p < 0, b_p times an average that climbs to +inf still heads to -inf: the "
                       "contradiction of step 3 still comes, and kappa stays bounded. Which sign makes "
                       "b_p int N >= -b_p c?")
    if step == "c":
        return True, ("b_p > 0, step c: b_p int N >= -b_p c, so the bracket of step 2 no longer reaches -inf and "
                      "nothing stops kappa growing (with N = kappa^2 and b_p > 0 the run escapes). For b_p < 0, "
                      "b_p times the average still reaches -inf and the argument holds: a one-sided N is a law "
                      "with a fixed sign")
    if step == "a":
        return False, "V = x^2/2 >= 0 whatever N is: step a cannot break"
    if step == "b":
        return False, ("step b is an identity, the integral of V_dot = (-a_1 + b_p N(kappa)) kappa_dot / gamma: it "
                       "holds for any N")
    return False, ("step d would follow from the one before it (kappa bounded gives x in L2, then Barbalat); it "
                   "is an earlier step that fails first")


def solve_one_sided_integral():
    from mrac_lesson.topics import nussbaum

    # N = kappa^2: int_0^kappa N = kappa^3 / 3 >= 0, bounded below. Run both signs; see which escapes.
    escaped = [b_p for b_p in (2.0, -2.0)
               if nussbaum.regulation(b_p, "nussbaum", function_name="kappa^2", t_final=5.0).diverged]
    sign = int(np.sign(escaped[0]))
    return (sign, "c")  # the bracket of step 2 stays >= -b_p c - a_1 (kappa - kappa0): kappa is not forced to stop


register(Exercise(
    name="one_sided_integral",
    notebook=NOTEBOOK,
    level="analyse",
    prompt=("if int_0^kappa N >= -c for every kappa (bounded below) while its average still climbs to +inf, as "
            "for N = kappa^2, for which sign of b_p can the argument of section 3 break, and at which step first "
            "(a: V >= 0, b: V(t) as a function of kappa, c: kappa bounded, d: x -> 0)? Give (sign, letter)"),
    checker=_check_one_sided,
    wrong_answers=((-1, "c"), (1, "a"), (1, "b"), (1, "d")),
    hint='give (sign of b_p, letter of the step), for instance (-1, "a")',
    solution=solve_one_sided_integral,
))
