"""Exercises of ``03_adaptive_law_and_proof``: Barbalat, ``V``, ``P`` by hand, ``sigma_e``, the gain, the hypotheses.

* ``barbalat_conditions`` (recall): the three facts about ``V`` that give ``V_dot -> 0``;
* ``V_value`` (apply): ``V`` for a given ``e`` and ``theta_tilde`` with a negative gain;
* ``P_by_hand`` (apply): ``P`` for ``Q = diag(2, 1)`` and the lesson's ``A_m``;
* ``sigma_e_coefficients`` (apply): the coefficients of ``sigma_e = e^T P b0`` for that ``P``;
* ``gamma_hundredfold`` (analyse): what a further tenfold ``Gamma`` does to the transient;
* ``failed_hypothesis`` (transfer): which hypothesis of the theorem each scenario breaks.

The expected values come from the package (:func:`~mrac_lesson.design.lyapunov_matrix`,
:func:`~mrac_lesson.diagnostics.compute_diagnostics`, :func:`~mrac_lesson.simulate`,
:class:`~mrac_lesson.systems.SignDefiniteSet`, :func:`~mrac_lesson.design.is_hurwitz`,
:func:`~mrac_lesson.design.matching_parameters`), never typed in.
"""

from __future__ import annotations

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
    "A": "V is bounded below",
    "B": "V_dot <= 0",
    "C": "V_ddot is bounded (V_dot is uniformly continuous)",
    "D": "theta_tilde -> 0",
    "E": "the command r is persistently exciting",
}
_BARBALAT_RIGHT = {"A", "B", "C"}
_BARBALAT_WHY = {
    "A": "without a lower bound, V could decrease for ever and V_dot need not vanish",
    "B": "V_dot <= 0 is what makes V converge (bounded below and non-increasing)",
    "C": ("without a bound on V_ddot, V_dot can keep returning in ever narrower spikes whose total area is finite; "
          "a bounded V_ddot rules this out"),
    "D": "theta_tilde -> 0 is not needed (and does not hold under a step command): the lemma is about V_dot",
    "E": "persistent excitation is what parameter convergence needs, not what V_dot -> 0 needs",
}


def _check_barbalat(answer):
    if isinstance(answer, (str, bytes)):
        letters = {word.upper() for word in re.findall(r"[A-Za-z]+", str(answer))}
    else:
        try:
            letters = {str(item).strip().upper() for item in answer}
        except TypeError:
            raise ValueError("give the letters as a set or a list, e.g. {'A', 'D'}") from None
    unknown = letters - set(BARBALAT_OPTIONS)
    if unknown or not letters:
        raise ValueError(f"choose among the letters {', '.join(BARBALAT_OPTIONS)}; got {sorted(unknown) or 'none'}")
    if letters == _BARBALAT_RIGHT:
        return True, ("V bounded below and non-increasing converges; a bounded V_ddot makes V_dot uniformly "
                      "continuous; together they give V_dot -> 0, hence e'Qe -> 0 and e -> 0")
    missing = sorted(_BARBALAT_RIGHT - letters)
    extra = sorted(letters - _BARBALAT_RIGHT)
    parts = [f"{k} is needed: {_BARBALAT_WHY[k]}" for k in missing] + [f"{k}: {_BARBALAT_WHY[k]}" for k in extra]
    return False, "; ".join(parts)


register(Exercise(
    name="barbalat_conditions", notebook=NOTEBOOK, level="recall",
    prompt=("Barbalat's lemma, as the proof uses it, concludes V_dot -> 0 from three facts about V. Which three? "
            + "; ".join(f"{k}) {v}" for k, v in BARBALAT_OPTIONS.items()) + ". Give the letters as a set."),
    checker=_check_barbalat,
    wrong_answers=({"A", "B"}, {"A", "B", "C", "E"}, {"B", "C", "D"}),
    hint="a set of letters such as {'A', 'D'}",
))


# ---------------------------------------------------------------------------------------------------------------
# 2. apply: V for a given e and theta_tilde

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
        (state + b_p * param, "you used b_p = -2 where |b_p| belongs: V must be positive, and |b_p| = 2"),
        (state + param, "the parameter part is weighted by |b_p| = 2: 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde"),
        (state + abs(b_p) * 0.5 * tt @ loop.Gamma @ tt, "use Gamma^-1, not Gamma, in the parameter part"),
        (2 * right, "you left out the factors 1/2"),
        (state, "you have only the tracking part 1/2 e'Pe; add 1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde"),
        (abs(b_p) * param, "you have only the parameter part; add 1/2 e'Pe with the lesson's P"),
    ]
    for candidate, message in candidates:
        if np.isclose(value, candidate, rtol=V_RTOL, atol=0):
            return False, message
    if np.isclose(value, right, rtol=0.02, atol=0):
        return False, (f"close, but rounded too coarsely: {value:g} is within 2 % of V. Give V to 4 significant "
                       "digits (or exactly); the arithmetic is right so far")
    return False, (f"not yet: the tracking part 1/2 e'Pe is {state:.4g}; check the parameter part "
                   "1/2 |b_p| theta_tilde' Gamma^-1 theta_tilde with Gamma = diag(8, 8, 5)")


register(Exercise(
    name="V_value", notebook=NOTEBOOK, level="apply",
    prompt=("For the lesson's loop but with b_p = -2 (and s_b = -1): P = [[9/8, 1/8], [1/8, 5/32]], "
            "Gamma = diag(8, 8, 5). Compute V for e = (0.4, -0.2) and theta_tilde = (1, -0.5, 0.5), to 4 "
            "significant digits (or exactly)."),
    checker=_check_V_value,
    wrong_answers=(-0.123125, 0.18625, 11.333125, 0.57875),
    hint="one number, e.g. 0.5",
))


# ---------------------------------------------------------------------------------------------------------------
# 3. apply: P by hand for Q = diag(2, 1)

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
    residual = A_m.T @ P + P @ A_m + P_Q
    return False, (f"A_m'P + PA_m + Q should be zero, but is {np.round(residual, 4).tolist()}: write the three "
                   "distinct entries of A_m'P + PA_m = -Q and solve for p12, p22, p11")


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
))


# ---------------------------------------------------------------------------------------------------------------
# 4. apply: sigma_e for that P

def _check_sigma_e(answer):
    c = _numbers(answer, (2,), "the two coefficients [c1, c2] of sigma_e = c1 e1 + c2 e2")
    P = p_case()
    right = P @ input_vector(2)
    if _close(c, right):
        return True, (f"sigma_e = e'P b0 = {right[0]:g} e1 + {right[1]:g} e2: b0 = [0, 1]' picks the last column "
                      "of P")
    if _close(c, P @ np.array([1.0, 0.0])):
        return False, "that is the first column of P; b0 = [0, 1]' picks the last column"
    if _close(c, lyapunov_matrix(ClosedLoop(LESSON_EXAMPLE).model.A_m, None) @ input_vector(2)):
        return False, "those are the lesson's coefficients 1/8, 5/32, for Q = I; use the P of Q = diag(2, 1)"
    if _close(c, _transposed_convention(P_Q) @ input_vector(2)):
        return False, "that is the last column of the P of A_m P + P A_m' = -Q, the other convention"
    return False, "sigma_e = e'P b0: multiply P by b0 = [0, 1]' (the P of the previous exercise)"


register(Exercise(
    name="sigma_e_coefficients", notebook=NOTEBOOK, level="apply",
    prompt=("With the P of Q = diag(2, 1) from the previous exercise, sigma_e = e'P b0 = c1 e1 + c2 e2. "
            "Give [c1, c2]."),
    checker=_check_sigma_e,
    wrong_answers=([1.75, 0.25], [0.125, 0.15625], [-1.0, 1.125]),
    hint="two numbers, e.g. [0.5, 0.25]",
))


# ---------------------------------------------------------------------------------------------------------------
# 5. analyse: a further tenfold Gamma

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
_SYNONYMS = {"faster": "shorter", "slower": "longer", "less": "smaller", "more": "larger", "bigger": "larger",
             "higher": "larger", "lower": "smaller", "unchanged": "same", "about the same": "same", "equal": "same"}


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
    facts = (f"time to ||e|| < {SETTLE_THRESHOLD}: {t10:.3f} s at 10x, {t100:.3f} s at 100x; peak |u|: "
             f"{u10:.2f} at 10x, {u100:.2f} at 100x")
    if not wrong:
        return True, f"{facts}. Beyond tenfold the gain buys control effort, not speed"
    hints = {"settling": "past a point a faster theta_hat no longer makes e settle sooner",
             "peak_u": "a faster theta_hat makes u = theta_hat' omega swing harder early on"}
    return False, "; ".join(f"{key}: {hints[key]}" for key in wrong) + f" (run it: {facts})"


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
))


# ---------------------------------------------------------------------------------------------------------------
# 6. transfer: which hypothesis fails?

HYPOTHESES = {
    1: "r is bounded and piecewise continuous",
    2: "the full state x is measured",
    3: "b_p is constant and nonzero, with a known sign s_b = sgn(b_p)",
    4: "A_m is Hurwitz",
    5: "the matching equations have a solution theta*",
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
    out = {"b": 1, "c": 2}
    try:
        SignDefiniteSet(-0.5, 3.0)
    except MRACInputError:
        out["a"] = 3
    if not is_hurwitz(companion_matrix((-3.0, 2.0))):
        out["d"] = 4
    try:
        matching_parameters([[-1.0, 1.0], [0.0, -2.0]], 2.0, companion_matrix(LESSON_EXAMPLE.a_m), LESSON_EXAMPLE.b_m)
    except MatchingError:
        out["e"] = 5
    return out


_FAILED_WHY = {
    "a": "an interval that contains 0 holds gains of both signs: no single s_b is known (hypothesis 3)",
    "b": "a ramp is not bounded, so x_m and the proof's bounds on omega and u are lost (hypothesis 1)",
    "c": "the law needs omega = [x; r] and e = x - x_m, i.e. the whole state (hypothesis 2)",
    "d": "a model pole at s = +1 means A_m is not Hurwitz: no P > 0 solves the Lyapunov equation (hypothesis 4)",
    "e": "the first row of A_p differs from A_m's, which b_p b0 theta_x' cannot change: no theta* (hypothesis 5)",
}


def _check_failed_hypothesis(answer):
    if not isinstance(answer, dict):
        raise ValueError("give a dict from scenario letter to hypothesis number, e.g. {'a': 1, 'b': 2, ...}")
    right = failed_hypotheses()
    missing = sorted(set(right) - set(answer))
    if missing:
        raise ValueError(f"give a hypothesis number for every scenario; missing {missing}")
    wrong = []
    for key in sorted(right):
        try:
            number = int(answer[key])
        except (TypeError, ValueError):
            raise ValueError(f"scenario {key}: give the hypothesis as a number 1-5, got {answer[key]!r}") from None
        if number != right[key]:
            wrong.append(f"({key}) is not hypothesis {number}: {_FAILED_WHY[key]}")
    if not wrong:
        return True, "all five: " + "; ".join(f"({k}) {_FAILED_WHY[k]}" for k in sorted(right))
    return False, f"{len(right) - len(wrong)} of {len(right)} right. " + "; ".join(wrong)


register(Exercise(
    name="failed_hypothesis", notebook=NOTEBOOK, level="transfer",
    prompt=("The theorem's hypotheses: " + "; ".join(f"({k}) {v}" for k, v in HYPOTHESES.items())
            + ". For each scenario give the number of the hypothesis it breaks: "
            + "; ".join(f"({k}) {v}" for k, v in SCENARIOS.items()) + "."),
    checker=_check_failed_hypothesis,
    wrong_answers=({"a": 3, "b": 2, "c": 1, "d": 4, "e": 5}, {"a": 5, "b": 1, "c": 2, "d": 4, "e": 3},
                   {"a": 3, "b": 1, "c": 2, "d": 5, "e": 5}),
    hint="a dict such as {'a': 1, 'b': 2, 'c': 3, 'd': 4, 'e': 5}",
))
