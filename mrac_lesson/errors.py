"""Exceptions raised by :mod:`mrac_lesson`.

Every error caused by a bad argument names the argument, so that a student who
moves a slider or types a command line sees *which* value is wrong.
"""

from __future__ import annotations

__all__ = ["MRACInputError", "MatchingError", "DivergenceError"]


class MRACInputError(ValueError):
    """A parameter of the problem is invalid.

    Parameters
    ----------
    parameter : str
        Name of the offending parameter, as the caller spelled it.
    problem : str
        What is wrong with it, in a few words.
    """

    def __init__(self, parameter: str, problem: str):
        self.parameter = parameter
        self.problem = problem
        super().__init__(f"parameter '{parameter}': {problem}")


class MatchingError(MRACInputError):
    """The matching equations of lesson section 3 have no solution."""


class DivergenceError(RuntimeError):
    """Raised only when the caller asks for it (``raise_on_divergence=True``).

    The result that diverged is kept in :attr:`result`, with every sample
    computed before the divergence.
    """

    def __init__(self, result):
        self.result = result
        super().__init__(result.message)
