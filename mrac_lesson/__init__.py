"""mrac_lesson: model reference adaptive control with a known-sign, unknown-magnitude input gain.

The package behind the notebook suite. Start with :func:`simulate`, whose
defaults are the lesson's second-order example (:data:`LESSON_EXAMPLE`)::

    >>> import mrac_lesson
    >>> res = mrac_lesson.simulate()
    >>> print(res.summary())          # doctest: +SKIP
    Final tracking-error norm: 3.254382e-06
    Final parameter estimate: [0.11074689, -0.47507955, 0.38924899]

Where each idea lives (and the notebook that teaches it):

=================================================  ===============================  =========================
idea                                               module                           notebook
=================================================  ===============================  =========================
the loop's settings, the example                   :mod:`mrac_lesson.spec`          05_second_order_example
high-frequency gain, relative degree, B+ / B-      :mod:`mrac_lesson.systems`       01_high_frequency_gain
matching equations (Problem 1), Lyapunov ``P``     :mod:`mrac_lesson.design`        02, 03
closed-loop right-hand side, RK4, batch kernels    :mod:`mrac_lesson.dynamics`      02, 03
controller and closed loop objects                 :mod:`mrac_lesson.closed_loop`   02, 03
``V``, ``V_dot``, ``-1/2 e'Qe``, the mixed term    :mod:`mrac_lesson.diagnostics`   03, 04_wrong_sign
simulate, RK4 / RK45, the result                   :mod:`mrac_lesson.simulation`    05
sweeps of many runs                                :mod:`mrac_lesson.batch`         03, 04
commands r(t)                                      :mod:`mrac_lesson.references`    03
CSV schema, atomic writes                          :mod:`mrac_lesson.export`        05
monitors, polarity flip                            :mod:`mrac_lesson.monitoring`    07_engineering_checks
sliders                                            :mod:`mrac_lesson.explorer`      08_explorer
figures                                            :mod:`mrac_lesson.plotting`      all
=================================================  ===============================  =========================
"""

from . import numba_cache  # noqa: F401  (chooses numba's cache folder before numba is imported)
from .batch import BatchResult, simulate_batch
from .closed_loop import AdaptiveController, ClosedLoop
from .design import is_hurwitz, lyapunov_matrix, matching_parameters
from .errors import DivergenceError, MatchingError, MRACInputError, MRACWarning
from .export import atomic_output, csv_columns, write_csv
from .references import MultiSine, Sine, Square, Step, make_reference
from .simulation import SimulationResult, simulate, simulate_loop
from .spec import LESSON_EXAMPLE, LoopSpec
from .systems import (CanonicalPlant, ReferenceModel, SignDefiniteSet, canonical_realization, companion_matrix,
                      high_frequency_gain, input_vector, relative_degree)

__version__ = "0.1.0"

_SUBMODULES = {"explorer", "monitoring", "plotting", "exercises", "diagram", "plain_loop", "sweeps", "excitation",
               "violations", "cross_check", "notebook_copies"}


def __getattr__(name):
    """Import the heavier submodules (widgets, figures) on first use: ``ml.explorer``, ``ml.plotting``."""
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AdaptiveController", "BatchResult", "CanonicalPlant", "ClosedLoop", "DivergenceError", "LESSON_EXAMPLE",
    "LoopSpec", "MRACInputError", "MRACWarning", "MatchingError", "MultiSine", "ReferenceModel",
    "SignDefiniteSet", "SimulationResult", "Sine", "Square", "Step", "canonical_realization", "companion_matrix",
    "atomic_output", "csv_columns", "high_frequency_gain", "input_vector", "is_hurwitz", "lyapunov_matrix", "make_reference",
    "matching_parameters", "relative_degree", "simulate", "simulate_batch", "simulate_loop", "write_csv",
]
