"""Exceptions and warnings raised by :mod:`mrac_lesson`.

Every error caused by a bad argument names the argument, so that a student who
moves a slider or types a command line sees *which* value is wrong. The
exceptions pickle (a process pool hands them back intact).
"""

from __future__ import annotations

__all__ = ["MRACInputError", "MatchingError", "DivergenceError", "MRACWarning"]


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

    def __reduce__(self):
        return type(self), (self.parameter, self.problem)


class MatchingError(MRACInputError):
    """The matching equations (taught in ``02_canonical_mrac_model``) have no solution."""


class DivergenceError(RuntimeError):
    """Raised only when the caller asks for it (``raise_on_divergence=True``).

    The result that stopped is kept in :attr:`result`, with every sample
    computed before the stop.
    """

    def __init__(self, result):
        self.result = result
        super().__init__(result.message)

    def __reduce__(self):
        return type(self), (self.result,)


class MRACWarning(UserWarning):
    """A run whose numbers deserve doubt: an unresolved command, a step too large, unavailable diagnostics."""
