"""mrac_lesson: model reference adaptive control with a known-sign, unknown-magnitude input gain.

The package behind the notebook suite. Start with :func:`simulate`, whose
defaults are the lesson's second-order example (:data:`LESSON_EXAMPLE`)::

    >>> import mrac_lesson
    >>> res = mrac_lesson.simulate()
    >>> print(res.summary())          # doctest: +SKIP
    Final tracking-error norm: 3.254382e-06
    Final parameter estimate: [0.11074689, -0.47507955, 0.38924899]

The package is grouped by what the code is for (each module names, in its
docstring, the equations of the lesson it implements and the notebook that
teaches them):

``mrac_lesson.core``
    the loop itself: its settings (:mod:`~mrac_lesson.core.spec`), the rules every value must satisfy
    (``validation``), plants and the high-frequency gain (``systems``), matching equations and ``P``
    (``design``), the one closed-loop right-hand side and its compiled kernels (``dynamics``), the
    controller and loop objects (``closed_loop``), ``V`` and ``V_dot`` (``diagnostics``), ``simulate`` and
    its result (``simulation``), commands ``r(t)`` (``references``), sweeps of many runs (``batch``), the
    CSV schema (``export``), where numba caches its kernels (``numba_cache``), errors and warnings;
``mrac_lesson.environments``
    the same loop in the lesson's other environments: plain numpy (``plain_loop``), a python-control
    block diagram (``block_diagram``), sympy (``symbolic``) and their cross-check (``cross_check``);
``mrac_lesson.topics``
    the lesson's further topics: engineering checks (``monitoring``), the admissible set swept
    (``sweeps``), persistent excitation (``excitation``), the theorem's violations (``violations``), the
    unknown sign and the Nussbaum gain (``nussbaum``);
``mrac_lesson.widgets``
    what the notebooks show: figures on caller-owned axes (``plotting``), the block diagram (``diagram``),
    the slider explorer (``explorer``);
``mrac_lesson.classroom``
    serving a class, with no numeric import: a student's copy of the notebooks (``notebook_copies``);
``mrac_lesson.exercises``
    the exercises' checkers, one module per notebook;
``mrac_lesson.files``
    files written whole or not at all.

The names below are importable from the package itself (``ml.simulate``); they, and the submodules by
their short names (``ml.plotting``, ``ml.explorer``, ``from mrac_lesson.sweeps import ...``), are loaded
on first use, so ``import mrac_lesson`` alone costs nothing.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

__version__ = "0.1.0"

#: public name -> the module that defines it
_NAMES = {
    **dict.fromkeys(["BatchResult", "simulate_batch"], "core.batch"),
    **dict.fromkeys(["AdaptiveController", "ClosedLoop"], "core.closed_loop"),
    **dict.fromkeys(["is_hurwitz", "lyapunov_matrix", "matching_parameters"], "core.design"),
    **dict.fromkeys(["DivergenceError", "MatchingError", "MRACInputError", "MRACWarning"], "core.errors"),
    **dict.fromkeys(["csv_columns", "write_csv"], "core.export"),
    **dict.fromkeys(["atomic_output"], "files"),
    **dict.fromkeys(["MultiSine", "Sine", "Square", "Step", "make_reference"], "core.references"),
    **dict.fromkeys(["SimulationResult", "simulate", "simulate_loop"], "core.simulation"),
    **dict.fromkeys(["LESSON_EXAMPLE", "LoopSpec", "Nussbaum"], "core.spec"),
    **dict.fromkeys(["CanonicalPlant", "ReferenceModel", "SignDefiniteSet", "canonical_realization",
                     "companion_matrix", "high_frequency_gain", "input_vector", "relative_degree"], "core.systems"),
}

#: short module name -> where the module lives (``ml.sweeps`` is ``mrac_lesson.topics.sweeps``)
_MODULES = {
    **{m: f"core.{m}" for m in ["errors", "values", "validation", "spec", "systems", "design", "dynamics",
                                  "numba_cache", "closed_loop", "diagnostics", "simulation", "references", "batch",
                                  "export"]},
    **{m: f"environments.{m}" for m in ["plain_loop", "block_diagram", "symbolic", "cross_check"]},
    **{m: f"topics.{m}" for m in ["monitoring", "sweeps", "excitation", "violations", "nussbaum"]},
    **{m: f"widgets.{m}" for m in ["explorer", "canvas", "plotting", "diagram", "level_sets", "sliders"]},
    **{m: f"classroom.{m}" for m in ["notebook_copies"]},
}

__all__ = sorted(_NAMES)


def __getattr__(name):
    """Load a public name, or a submodule by its short name, on first use."""
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    elif name in _MODULES:
        value = importlib.import_module(f".{_MODULES[name]}", __name__)
    elif name in ("core", "environments", "topics", "widgets", "classroom", "exercises", "files", "cli"):
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_NAMES) | set(_MODULES))


class _ShortNames(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """``import mrac_lesson.sweeps`` gives the module ``mrac_lesson.topics.sweeps`` itself (one object)."""

    def find_spec(self, fullname, path=None, target=None):
        package, _, short = fullname.rpartition(".")
        if package == __name__ and short in _MODULES:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return importlib.import_module(f"{__name__}.{_MODULES[spec.name.rpartition('.')[2]]}")

    def exec_module(self, module):
        pass  # the real module ran when it was imported under its own name


if not any(isinstance(finder, _ShortNames) for finder in sys.meta_path):
    sys.meta_path.append(_ShortNames())
