"""Prediction prompts: a run's result is shown only after the reader has written down a prediction.

A prompt in a notebook is three cells: the question (markdown), a cell of the reader's own, ::

    prediction = ...   # your prediction, in words or numbers

and the run, which computes everything (its checks run either way) and hands what it would show to
:func:`reveal`::

    fig, ax = plt.subplots()
    ...
    ml.exercises.reveal(prediction, fig)

While ``prediction`` is still ``...`` (as after *Run All*), :func:`reveal` shows one line asking for the
prediction first, and nothing of the run; once the reader has written one, it repeats the prediction and
shows the figures and texts it was given. While the reading copy is built (``mrac-lesson reading-copy``,
:func:`mrac_lesson.flags.reading_copy`) everything is shown.
"""

from __future__ import annotations

import html
import sys

from .. import flags

__all__ = ["reveal", "made", "Revealed"]

_ASK = ("Prediction first: write yours in the cell above (replace the ...), run that cell, "
        "then run this cell again to see the run.")


def made(prediction) -> bool:
    """True when ``prediction`` is something the reader wrote (not ``...``, ``None`` or blank text)."""
    if prediction is Ellipsis or prediction is None:
        return False
    return not (isinstance(prediction, str) and not prediction.strip())


class Revealed:
    """What :func:`reveal` returns: the note shown above the run (or in place of it)."""

    def __init__(self, shown: bool, prediction):
        self.shown = shown
        self.prediction = prediction

    def text(self) -> str:
        if not self.shown:
            return _ASK
        if not made(self.prediction):
            return "Reading copy: the run below is shown without a prediction."
        return f"Your prediction: {self.prediction!s}. Now compare it with the run:"

    def __repr__(self) -> str:
        return self.text()

    def _repr_html_(self) -> str:
        colour = "#57606a" if self.shown else "#b35900"
        return f"<div style='border-left:4px solid {colour};padding:2px 8px'>{html.escape(self.text())}</div>"


def _is_figure(obj) -> bool:
    return type(obj).__name__ == "Figure" and hasattr(obj, "savefig")


def _forget(fig) -> None:
    """Keep the inline backend from showing ``fig`` by itself at the end of the cell."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)


def reveal(prediction, *shown) -> Revealed | None:
    """Show ``shown`` (figures, texts, anything IPython displays) once ``prediction`` was made.

    Parameters
    ----------
    prediction : object
        The reader's prediction; ``...`` (the cell as committed) means not made yet.
    *shown
        What the run would show: matplotlib figures (drawn by the notebook), strings, other displayable
        objects, in order.

    Returns
    -------
    Revealed or None
        The request to make a prediction first (the cell's value), or None once the prediction, repeated,
        and the run were displayed.
    """
    show = made(prediction) or flags.reading_copy()
    note = Revealed(show, prediction)
    for obj in shown:
        if _is_figure(obj):
            _forget(obj)
    if not show:
        return note
    try:
        from IPython.display import Pretty, display
    except ImportError:  # a plain script: print what can be printed
        for obj in (note, *shown):
            print(obj)
        return None
    display(note)
    for obj in shown:
        display(Pretty(obj) if isinstance(obj, str) else obj)  # text as written, not as a quoted repr
    return None
