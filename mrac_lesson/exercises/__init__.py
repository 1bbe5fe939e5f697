"""Exercises that check themselves: the "Your turn" cells of the notebooks.

A reader writes an answer in a notebook cell (a number, a matrix, a sympy
expression or a function) and calls :func:`check`::

    answer = ...                                   # your answer here
    ml.exercises.check("P_by_hand", answer)

The verdict says *right*, or what is wrong in words the reader can act on
("the diagonal is right; P must be symmetric"), never a traceback. An answer
left as ``...`` is "not attempted yet" and fails nothing. Each notebook's
exercises live in a module of this package named after the notebook
(``ex03_adaptive_law_and_proof`` for ``03_adaptive_law_and_proof``); each
exercise carries typical wrong answers, which the tests feed to its checker,
and a worked solution, a function of that module that computes the answer.
The solution is shown only when the reader asks for it::

    ml.exercises.solution("P_by_hand")             # the code, its answer, and the checker's verdict on it

so running every cell of a notebook gives no answer away; the tests run every
solution through its checker. :func:`reveal` does the same for a prediction
prompt: a run's figure is shown once the reader has written a prediction
(:mod:`mrac_lesson.exercises.predictions`).
"""

from __future__ import annotations

import html
import inspect
import re
import textwrap
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..core.validation import short_repr
from .predictions import reveal

__all__ = ["Exercise", "Verdict", "Solution", "check", "solution", "reveal", "register", "exercises", "read_numbers",
           "read_number", "EXERCISES", "NOT_ATTEMPTED"]

#: What a reader leaves in the answer cell before trying.
NOT_ATTEMPTED = Ellipsis


@dataclass(frozen=True)
class Verdict:
    """The outcome of :func:`check`: ``correct`` is True, False, or None (not attempted yet)."""

    name: str
    correct: bool | None
    message: str

    @property
    def attempted(self) -> bool:
        return self.correct is not None

    def __str__(self) -> str:
        mark = {True: "Right", False: "Not yet", None: "Not attempted yet"}[self.correct]
        return f"[{self.name}] {mark}: {self.message}"

    def __bool__(self) -> bool:
        return bool(self.correct)

    def _repr_html_(self) -> str:
        colour = {True: "#1a7f37", False: "#b35900", None: "#57606a"}[self.correct]
        mark = {True: "✔ Right", False: "✘ Not yet", None: "… Not attempted yet"}[self.correct]
        return (f"<div style='border-left:4px solid {colour};padding:2px 8px'><b style='color:{colour}'>{mark}</b> "
                f"<code>{html.escape(self.name)}</code>: {html.escape(self.message)}</div>")

    def _repr_pretty_(self, printer, cycle):
        printer.text(str(self))


@dataclass(frozen=True)
class Exercise:
    """One exercise of a notebook.

    Attributes
    ----------
    name : str
        The key given to :func:`check`.
    notebook : str
        The notebook it belongs to, e.g. ``"03_adaptive_law_and_proof"``.
    level : {'recall', 'apply', 'analyse', 'transfer'}
        Where it stands between remembering and using the idea somewhere new.
    prompt : str
        The task in one or two sentences.
    checker : callable
        ``checker(answer) -> (correct: bool, message: str)``; it may raise, which counts as a wrong answer
        whose message says what could not be read.
    wrong_answers : tuple
        Typical wrong answers (wrong sign, transposed matrix, ``|b_p|`` where the sign belongs, ...); the
        tests assert that the checker rejects every one, and there must be at least two.
    hint : str
        Said with a wrong answer that the checker could not read.
    solution : callable
        ``solution() -> answer``: the worked solution, a function of the exercise's module whose code is
        what :func:`solution` shows the reader (so it computes the answer in the steps a reader would take).
    """

    name: str
    notebook: str
    level: str
    prompt: str
    checker: Callable = field(repr=False)
    wrong_answers: tuple = field(repr=False)
    hint: str = ""
    solution: Callable | None = field(default=None, repr=False)


EXERCISES: dict[str, Exercise] = {}


def register(exercise: Exercise) -> Exercise:
    """Add ``exercise`` to the registry (each name once)."""
    if exercise.name in EXERCISES:
        raise ValueError(f"exercise {exercise.name!r} is registered twice")
    if exercise.level not in ("recall", "apply", "analyse", "transfer"):
        raise ValueError(f"exercise {exercise.name!r}: unknown level {exercise.level!r}")
    if len(exercise.wrong_answers) < 2:
        raise ValueError(f"exercise {exercise.name!r} needs at least two typical wrong answers")
    EXERCISES[exercise.name] = exercise
    return exercise


def exercises(notebook: str | None = None) -> list[Exercise]:
    """The registered exercises, of one notebook (by its name or number prefix) or of all."""
    return [e for e in EXERCISES.values() if notebook is None or e.notebook.startswith(notebook)]


#: A checker's message that begins with the verdict's own word ("not yet: ...") would say it twice.
_VERDICT_WORD = re.compile(r"^\s*(not yet|right|correct|wrong)\b[\s:,.;!-]*", re.IGNORECASE)


def _unknown(name) -> Verdict | None:
    """A verdict for a name that is no exercise (or not a name at all), else None."""
    if isinstance(name, str) and name in EXERCISES:
        return None
    known = ", ".join(sorted(EXERCISES))
    if not isinstance(name, str):
        return Verdict(short_repr(name), False, f"give the exercise's name as text in quotes, for instance "
                                                f"check(\"P_by_hand\", answer); the exercises are: {known}")
    return Verdict(name, False, f"there is no exercise called {short_repr(name)}; the exercises are: {known}")


def _in_words(message: str) -> str:
    """A checker's message without a leading verdict word (the verdict says it); its first letter as written
    (a message may begin with a symbol, ``e_dot``, whose case matters)."""
    return _VERDICT_WORD.sub("", str(message), count=1)


def check(name: str, answer) -> Verdict:
    """Check ``answer`` to the exercise ``name``; never raises for a wrong or unreadable answer."""
    unknown = _unknown(name)
    if unknown is not None:
        return unknown
    exercise = EXERCISES[name]
    if answer is NOT_ATTEMPTED:
        return Verdict(name, None, f"replace the ... with your answer. Task: {exercise.prompt}")
    try:
        correct, message = exercise.checker(answer)
    except Exception as exc:  # a reader's answer may be anything: say what could not be read, in words
        hint = f" Hint: {exercise.hint}" if exercise.hint else ""
        said = _in_words(str(exc)) or "it is not in the form the exercise asks for"
        return Verdict(name, False, f"your answer could not be read: {said.rstrip('.')}.{hint}")
    return Verdict(name, bool(correct), _in_words(message))


@dataclass(frozen=True)
class Solution:
    """A worked solution, shown on request by :func:`solution`: its code, its answer and the checker's verdict."""

    name: str
    code: str
    answer: object = field(repr=False)
    verdict: Verdict

    def __str__(self) -> str:
        return (f"Worked solution of {self.name}:\n\n{textwrap.indent(self.code, '    ')}\n\n"
                f"Its answer: {short_repr(self.answer)}\n{self.verdict}")

    def _repr_html_(self) -> str:
        return (f"<div><b>Worked solution of <code>{html.escape(self.name)}</code></b>"
                f"<pre style='margin:4px 0'>{html.escape(self.code)}</pre>"
                f"<div>Its answer: <code>{html.escape(short_repr(self.answer))}</code></div>"
                f"{self.verdict._repr_html_()}</div>")

    def _repr_pretty_(self, printer, cycle):
        printer.text(str(self))


def solution(name: str) -> Solution:
    """The worked solution of exercise ``name``: its code, the answer it computes and the checker's verdict.

    Call it only after trying: it gives the answer away. It runs the solution's code (a function of the
    exercise's module) and checks the answer with the same checker as the reader's own.
    """
    unknown = _unknown(name)
    if unknown is not None:
        return Solution(unknown.name, "", None, unknown)
    exercise = EXERCISES[name]
    if exercise.solution is None:
        return Solution(name, "", None, Verdict(name, False, "this exercise has no worked solution yet"))
    code = textwrap.dedent(inspect.getsource(exercise.solution)).strip()
    answer = exercise.solution()
    return Solution(name, code, answer, check(name, answer))


def _floats(answer) -> np.ndarray:
    """``answer`` as a float array; ValueError for text (also inside arrays or lists), bytes, or a number that
    does not fit a float (``10**400``)."""
    if isinstance(answer, (str, bytes, dict)) or answer is None:
        raise ValueError("not numbers")
    try:
        raw = np.asarray(answer)
        if raw.dtype.kind in "SUaVMm" or (raw.dtype.kind == "O" and any(
                isinstance(item, (str, bytes, dict)) for item in raw.ravel().tolist())):
            raise ValueError("text, not numbers")
        return raw.astype(float)
    except (TypeError, ValueError, OverflowError):
        raise ValueError("not numbers") from None


def read_numbers(answer, shape, what: str) -> np.ndarray:
    """A reader's ``answer`` as a finite float array of ``shape``; a ValueError saying what was expected otherwise.

    The checkers use it to read an answer; :func:`check` turns the ValueError into a verdict in words.
    """
    try:
        arr = _floats(answer)
    except ValueError:
        raise ValueError(f"expected {what}, got {short_repr(answer)}") from None
    if len(shape) == 1 and arr.shape in ((shape[0], 1), (1, shape[0])):
        arr = arr.ravel()  # a column (or a one-row matrix) where a vector is meant is the same answer
    if arr.shape != shape:
        raise ValueError(f"expected {what} (shape {shape}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"expected {what}, all finite")
    return arr


def read_number(answer) -> float | None:
    """A reader's ``answer`` as one finite float, or ``None`` when it is not one (text, a list, nan, ...)."""
    if isinstance(answer, (bool, np.bool_)):
        return None
    try:
        value = _floats(answer)
    except ValueError:
        return None
    if value.ndim != 0 or not np.isfinite(value):
        return None
    return float(value)


def answer_number(answer, what: str, *, parse_text: bool = False):
    """``(value, None)`` for an answer that is one finite real number, else ``(None, message)`` in words.

    ``parse_text=True`` also reads a number written as text (``"1.5"``).
    """
    if answer is None:
        return None, f"the answer is None: give {what} as a number (a function that forgot to return?)"
    if isinstance(answer, (bool, np.bool_)):
        return None, f"give {what} as a number, not True/False"
    if isinstance(answer, (str, bytes)):
        try:
            if not parse_text:
                raise ValueError
            answer = float(answer)
        except ValueError:
            return None, f"give {what} as a number (e.g. 1.5), not the text {answer!r}"
    try:
        value = _floats(answer)
    except ValueError:
        return None, f"give {what} as one number; could not read {short_repr(answer)}"
    if value.size != 1:
        return None, f"give {what} as ONE number; you gave {value.size} values"
    value = float(value.reshape(()))
    if not np.isfinite(value):
        return None, f"give {what} as a finite number, not {value}"
    return value, None


def answer_vector(answer, n: int, what: str, names: str = "theta_x1, theta_x2, theta_r"):
    """``(array, None)`` for an answer that is ``n`` finite real numbers, else ``(None, message)`` in words."""
    if answer is None:
        return None, f"the answer is None: give {what} as {n} numbers (a function that forgot to return?)"
    if isinstance(answer, (str, bytes, dict)):
        example = ", ".join(f"{(-1) ** i * 0.1 * (i + 1):.1f}" for i in range(n))
        kind = "a dict" if isinstance(answer, dict) else "text"
        return None, f"give {what} as {n} numbers, e.g. [{example}], not {kind}"
    try:
        value = _floats(answer).ravel()
    except ValueError:
        return None, f"give {what} as {n} numbers; could not read {short_repr(answer)}"
    if value.size != n:
        return None, f"give {what} as {n} numbers ({names}); you gave {value.size}"
    if not np.all(np.isfinite(value)):
        return None, f"{what} must be finite numbers"
    return value, None


def _load_all() -> None:
    """Import every ``ex*`` module of this package (each registers its notebook's exercises)."""
    import importlib
    import pkgutil

    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("ex"):
            importlib.import_module(f"{__name__}.{info.name}")


_load_all()
