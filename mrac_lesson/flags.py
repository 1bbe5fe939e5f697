"""The environment variables the suite reads, each read here and in one way.

A variable is *on* when it is set to anything but an empty string, ``0``, ``false``, ``no`` or ``off``
(in any case): ``CI=true``, ``CI=1`` and ``CI=yes`` all mean a CI run, ``CI=`` and ``CI=0`` do not.
Standard library only.
"""

from __future__ import annotations

import os

__all__ = ["is_on", "in_ci", "reading_copy", "READING_COPY"]

#: Set by ``mrac-lesson reading-copy`` while it executes the notebooks: prediction prompts show their runs.
READING_COPY = "MRAC_LESSON_READING_COPY"

_OFF = ("", "0", "false", "no", "off")


def is_on(name: str, environ=None) -> bool:
    """True when the environment variable ``name`` is set to a value that does not mean off."""
    value = (os.environ if environ is None else environ).get(name)
    return value is not None and value.strip().lower() not in _OFF


def in_ci(environ=None) -> bool:
    """True in a CI run (``CI`` on): the tests then skip nothing for a missing browser or a reader's edit."""
    return is_on("CI", environ)


def reading_copy(environ=None) -> bool:
    """True while the reading copy is being built: every prediction prompt shows its run."""
    return is_on(READING_COPY, environ)
