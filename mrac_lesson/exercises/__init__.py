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

Whatever the answer, :func:`check` gives a verdict in words, and soon:

* a checker gets :data:`CHECK_SECONDS` of work and :data:`CHECK_WALL_SECONDS` of wall time (less the time
  it waited for a processor on a busy machine, and :data:`CHECK_HARD_SECONDS` in any case; a first import or
  a compilation of the kernels does not count). Past that it is stopped and the verdict
  says so. The bound needs a POSIX system and the main thread (``signal.setitimer``), as in a notebook;
  elsewhere, or under a timer the caller already set, the checker runs unbounded. Python-level work is
  stopped at once, a single long C-level operation (a huge integer power) only when it returns, so the
  checkers refuse such input by its size first;
* a message quotes at most :data:`MAX_MESSAGE_CHARS` characters, cut in the middle (where a checker
  quotes the answer);
* a set (curly braces) has no order: it is accepted only where the checker gives the same verdict for its
  items in every order it is tried in (a set of letters, of eigenvalues), and otherwise refused with words
  saying why.
"""

from __future__ import annotations

import collections.abc
import html
import inspect
import itertools
import re
import signal
import sys
import textwrap
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..core.validation import short_repr
from .predictions import reveal

__all__ = ["Exercise", "Verdict", "Solution", "check", "solution", "reveal", "register", "exercises", "read_numbers",
           "read_number", "EXERCISES", "NOT_ATTEMPTED", "CHECK_SECONDS", "CHECK_WALL_SECONDS", "CHECK_HARD_SECONDS",
           "MAX_MESSAGE_CHARS"]

#: What a reader leaves in the answer cell before trying.
NOT_ATTEMPTED = Ellipsis
#: Seconds of work (processor time) a checker may spend on one answer before it is stopped with a verdict
#: saying so. The slowest checkers take about 0.4 s on their worked solutions; a first import (sympy) or a
#: compilation of the kernels while the checker runs starts the count again.
CHECK_SECONDS = 2.0
#: Seconds of wall time after which a checker is stopped even if it did little work (it waits), not counting
#: the time it waited for a processor while the machine was busy with other work (Linux tells it).
CHECK_WALL_SECONDS = 5.0
#: Seconds of wall time after which a checker is stopped whatever the machine is doing (imports included).
CHECK_HARD_SECONDS = 60.0
#: Longest message a verdict gives; a longer one (a checker quoting a huge answer) is cut in the middle.
MAX_MESSAGE_CHARS = 800
#: How often (s) a checker that is importing or compiling is looked at again.
_RECHECK_SECONDS = 0.25
#: Most items of a set whose every order is tried (3! = 6 checks); a larger set is tried in three orders.
_ALL_ORDERS_UP_TO = 3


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
    ordered : bool or None
        Whether the answer's items have an order. ``True``: a set (curly braces) is refused before the checker
        sees it; ``False``: a set is as good as a list; ``None`` (default): a set is accepted only where the
        checker gives the same verdict for its items in every order tried.
    """

    name: str
    notebook: str
    level: str
    prompt: str
    checker: Callable = field(repr=False)
    wrong_answers: tuple = field(repr=False)
    hint: str = ""
    solution: Callable | None = field(default=None, repr=False)
    ordered: bool | None = None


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


class _CheckTimeout(BaseException):
    """Raised inside a checker when its time is up (a BaseException: a checker's ``except Exception`` lets it by)."""


def _one_time_work(frame) -> bool:
    """True while the interrupted code imports a module or numba compiles (or loads) a kernel: work done once
    per process, not the checker's own."""
    numba_lock = sys.modules.get("numba.core.compiler_lock")
    lock = getattr(numba_lock, "global_compiler_lock", None)
    try:
        if lock is not None and lock.is_locked():
            return True
    except Exception:  # pragma: no cover - another numba's lock
        pass
    while frame is not None:  # a module being loaded; not a ``from package import name`` of one already loaded
        if frame.f_code.co_filename.startswith("<frozen importlib") and frame.f_code.co_name == "_find_and_load":
            return True
        frame = frame.f_back
    return False


def _can_bound() -> bool:
    """The time bound works here: POSIX timers, the main thread, and no timer the caller has set already."""
    if not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        return False
    try:
        return signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    except (OSError, ValueError):  # pragma: no cover
        return False


def _waited() -> float:
    """Seconds this process's main thread has waited for a processor (``/proc/self/schedstat``), 0 elsewhere."""
    try:
        with open("/proc/self/schedstat", encoding="ascii") as fh:
            return int(fh.read().split()[1]) / 1e9
    except (OSError, ValueError, IndexError):
        return 0.0


def _bounded(work):
    """``work()``, stopped with :class:`_CheckTimeout` past :data:`CHECK_SECONDS` of processor time,
    :data:`CHECK_WALL_SECONDS` of wall time less the time it waited for a processor, or :data:`CHECK_HARD_SECONDS`
    (see the module's docstring); run as is where that cannot be done."""
    if not _can_bound():
        return work()
    start = {}
    first = time.monotonic()                               # the hard bound counts from here, imports included

    def restart():
        start.update(cpu=time.process_time(), wall=time.monotonic(), waited=_waited())

    def ring(signum, frame):
        if time.monotonic() - first >= CHECK_HARD_SECONDS:
            raise _CheckTimeout
        if _one_time_work(frame):                          # an import or a compilation: not the checker's time
            restart()
            signal.setitimer(signal.ITIMER_REAL, _RECHECK_SECONDS)
            return
        cpu = time.process_time() - start["cpu"]
        elapsed = time.monotonic() - start["wall"]
        wall = elapsed - (_waited() - start["waited"])     # its own time, not the time it waited for a processor
        if cpu >= CHECK_SECONDS or wall >= CHECK_WALL_SECONDS:
            raise _CheckTimeout
        # the machine is busy (little work done in the time): look again when the budget could be spent
        signal.setitimer(signal.ITIMER_REAL, max(min(CHECK_SECONDS - cpu, CHECK_WALL_SECONDS - wall), 0.05))

    restart()
    previous = signal.signal(signal.SIGALRM, ring)
    try:
        signal.setitimer(signal.ITIMER_REAL, CHECK_SECONDS)
        try:
            return work()
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
    finally:
        signal.signal(signal.SIGALRM, previous)


def _capped(message: str) -> str:
    """``message`` cut in the middle to :data:`MAX_MESSAGE_CHARS` characters (the checker's words around a long
    quote are kept)."""
    if len(message) <= MAX_MESSAGE_CHARS:
        return message
    room = MAX_MESSAGE_CHARS - 50                       # 50: the note, " [... 1,234,567 characters left out ...] "
    head, tail = room * 2 // 3, room - room * 2 // 3
    note = f" [... {len(message) - head - tail:,} characters left out ...] "
    return message[:head].rstrip() + note + message[-tail:].lstrip()


#: Said of a set given where the order of the items matters.
_NO_ORDER = ("curly braces make a set, and a set has no order, so it cannot say which item is which: write the "
             "items in round or square brackets, in the order the task gives them, e.g. (a, b)")


def _unordered(answer) -> bool:
    """True for a set (``{a, b}``, ``frozenset``, a dict's keys): a collection without an order."""
    return isinstance(answer, collections.abc.Set)


def _orders(items: list):
    """The orders a set's items are tried in: every one for a small set, else three."""
    if len(items) <= _ALL_ORDERS_UP_TO:
        return [list(p) for p in itertools.permutations(items)]
    return [items, items[::-1], items[1:] + items[:1]]


def _judge(exercise: Exercise, answer):
    """``(correct, message, read)`` of the checker on ``answer``: ``read`` is False when the checker could not
    read it (it raised)."""
    try:
        result = exercise.checker(answer)
    except _CheckTimeout:
        raise
    except Exception as exc:  # a reader's answer may be anything: say what could not be read, in words
        hint = f" Hint: {exercise.hint}" if exercise.hint else ""
        try:
            said = _in_words(str(exc))
        except Exception:
            said = ""
        said = said or "it is not in the form the exercise asks for"
        return False, f"your answer could not be read: {said.rstrip('.')}.{hint}", False
    if (not isinstance(result, tuple) or len(result) != 2 or not isinstance(result[0], (bool, np.bool_))
            or not isinstance(result[1], str)):  # a checker's slip: no verdict to trust
        return False, ("this answer could not be checked (the checker gave no verdict): please report it, with "
                       f"the answer you gave, to your instructor"), False
    return bool(result[0]), result[1], True


def _verdict_of(exercise: Exercise, answer):
    """``(correct, message)`` for ``answer``: the checker's verdict, with a set judged in every order tried."""
    hint = f" Hint: {exercise.hint}" if exercise.hint else ""
    if _unordered(answer) and exercise.ordered:
        return False, f"{_NO_ORDER}.{hint}"
    correct, message, read = _judge(exercise, answer)
    if not _unordered(answer) or exercise.ordered is False:
        return correct, message
    items = list(answer)
    if len(items) < 2:
        return correct, message
    verdicts = [_judge(exercise, order)[0] for order in _orders(items)]
    if correct and all(verdicts):                  # the order does not matter here (letters, eigenvalues)
        return correct, message
    if correct or not read or any(verdicts):       # right in one order only, or unreadable as a set
        return False, f"{_NO_ORDER}.{hint}"
    return correct, message


def check(name: str, answer) -> Verdict:
    """Check ``answer`` to the exercise ``name``; never raises for a wrong or unreadable answer.

    The checker's time is bounded (:data:`CHECK_SECONDS`), its message capped (:data:`MAX_MESSAGE_CHARS`),
    and a set is refused where the order of its items matters (see the module's docstring).
    """
    unknown = _unknown(name)
    if unknown is not None:
        return unknown
    exercise = EXERCISES[name]
    if answer is NOT_ATTEMPTED:
        return Verdict(name, None, f"replace the ... with your answer. Task: {exercise.prompt}")
    try:
        correct, message = _bounded(lambda: _verdict_of(exercise, answer))
    except _CheckTimeout:
        hint = f" Hint: {exercise.hint}" if exercise.hint else ""
        return Verdict(name, False, f"checking this answer took longer than {CHECK_SECONDS:g} s, so it was "
                                    "stopped: an answer in the form the task asks for is checked at once. "
                                    f"Is it much longer or larger than the task needs?{hint}")
    return Verdict(name, correct, _capped(_in_words(message)))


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


class _NotNumbers(ValueError):
    """What :func:`_floats` could not read, and why: ``reason`` is ``'text'``, ``'set'``, ``'complex'`` or
    ``'numbers'``."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(reason)


def _floats(answer) -> np.ndarray:
    """``answer`` as a float array; :class:`_NotNumbers` (a ValueError) for text (also inside arrays or lists),
    bytes, a set (it has no order, also inside a list), complex numbers, or a number that does not fit a float
    (``10**400``), and for anything whose conversion raises."""
    if isinstance(answer, (str, bytes, bytearray, memoryview, dict)) or answer is None:
        raise _NotNumbers("numbers" if isinstance(answer, dict) or answer is None else "text")
    if _unordered(answer):
        raise _NotNumbers("set")
    try:
        raw = np.asarray(answer)
    except Exception:  # ragged nesting, a set inside a list, an __array__ that raises
        raise _NotNumbers("set" if _holds_a_set(answer) else "numbers") from None
    if raw.dtype.kind in "SUaVMm":
        raise _NotNumbers("text" if raw.dtype.kind in "SUa" else "numbers")
    if raw.dtype.kind == "c":
        raise _NotNumbers("complex")
    if raw.dtype.kind == "O":
        items = raw.ravel().tolist()
        if any(isinstance(item, (str, bytes)) for item in items):
            raise _NotNumbers("text")
        if any(_unordered(item) for item in items):
            raise _NotNumbers("set")
        if any(isinstance(item, (complex, np.complexfloating)) for item in items):
            raise _NotNumbers("complex")
    try:
        return raw.astype(float)
    except Exception:
        raise _NotNumbers("numbers") from None


def _holds_a_set(answer) -> bool:
    """True when ``answer`` is a list or tuple with a set among its items (at any depth)."""
    if _unordered(answer):
        return True
    if isinstance(answer, (list, tuple)):
        return any(_holds_a_set(item) for item in answer)
    return False


def _unreadable(exc: _NotNumbers, answer) -> str:
    """Why ``answer`` could not be read as numbers, in words."""
    if exc.reason == "set":
        return _NO_ORDER
    if exc.reason == "complex":
        return f"the answer holds complex numbers, where real ones are meant: {short_repr(answer)}"
    return f"could not read {short_repr(answer)}"


def read_numbers(answer, shape, what: str) -> np.ndarray:
    """A reader's ``answer`` as a finite float array of ``shape``; a ValueError saying what was expected otherwise.

    The checkers use it to read an answer; :func:`check` turns the ValueError into a verdict in words. A set
    (no order) is refused with words saying so.
    """
    try:
        arr = _floats(answer)
    except _NotNumbers as exc:
        if exc.reason in ("set", "complex"):
            raise ValueError(f"expected {what}: {_unreadable(exc, answer)}") from None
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
    if isinstance(answer, (str, bytes, bytearray)):
        try:
            if not parse_text or not isinstance(answer, str):   # bytes are no number, nor a sign
                raise ValueError
            answer = float(answer)
        except (ValueError, OverflowError):
            return None, f"give {what} as a number (e.g. 1.5), not the text {short_repr(answer)}"
    try:
        value = _floats(answer)
    except _NotNumbers as exc:
        return None, f"give {what} as one number; {_unreadable(exc, answer)}"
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
    if isinstance(answer, (str, bytes, bytearray, dict)):
        example = ", ".join(f"{(-1) ** i * 0.1 * (i + 1):.1f}" for i in range(n))
        kind = "a dict" if isinstance(answer, dict) else "text"
        return None, f"give {what} as {n} numbers, e.g. [{example}], not {kind}"
    try:
        value = _floats(answer).ravel()
    except _NotNumbers as exc:
        return None, f"give {what} as {n} numbers; {_unreadable(exc, answer)}"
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
