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
and a worked solution sits in a hidden cell of the notebook that asserts the
checker accepts it.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..core.validation import short_repr

__all__ = ["Exercise", "Verdict", "check", "register", "exercises", "read_numbers", "read_number", "EXERCISES",
           "NOT_ATTEMPTED"]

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
    """

    name: str
    notebook: str
    level: str
    prompt: str
    checker: Callable = field(repr=False)
    wrong_answers: tuple = field(repr=False)
    hint: str = ""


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


def check(name: str, answer) -> Verdict:
    """Check ``answer`` to the exercise ``name``; never raises for a wrong or unreadable answer."""
    if name not in EXERCISES:
        known = ", ".join(sorted(EXERCISES))
        return Verdict(str(name), False, f"there is no exercise called {name!r}; the exercises are: {known}")
    exercise = EXERCISES[name]
    if answer is NOT_ATTEMPTED:
        return Verdict(name, None, f"replace the ... with your answer. Task: {exercise.prompt}")
    try:
        correct, message = exercise.checker(answer)
    except Exception as exc:  # a reader's answer may be anything: say what could not be read
        hint = f" Hint: {exercise.hint}" if exercise.hint else ""
        return Verdict(name, False, f"your answer could not be checked ({type(exc).__name__}: {exc}).{hint}")
    return Verdict(name, bool(correct), message)


def read_numbers(answer, shape, what: str) -> np.ndarray:
    """A reader's ``answer`` as a finite float array of ``shape``; a ValueError saying what was expected otherwise.

    The checkers use it to read an answer; :func:`check` turns the ValueError into a verdict in words.
    """
    if isinstance(answer, (str, bytes, dict)) or answer is None:
        raise ValueError(f"expected {what}, got {short_repr(answer)}")
    try:
        arr = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"expected {what}, got {short_repr(answer)}") from None
    if arr.shape != shape:
        raise ValueError(f"expected {what} (shape {shape}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"expected {what}, all finite")
    return arr


def read_number(answer) -> float | None:
    """A reader's ``answer`` as one finite float, or ``None`` when it is not one (text, a list, nan, ...)."""
    if isinstance(answer, (str, bytes, bool)) or answer is None:
        return None
    try:
        value = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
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
        value = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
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
        return None, f"give {what} as {n} numbers, e.g. [0.1, -0.2, 0.3], not {type(answer).__name__}"
    try:
        value = np.asarray(answer, dtype=float).ravel()
    except (TypeError, ValueError):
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
