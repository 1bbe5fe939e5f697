"""mrac_lesson: model reference adaptive control with a known-sign, unknown-magnitude input gain.

The package behind the notebook suite. Start with :func:`simulate`, whose
defaults are the lesson's second-order example::

    >>> import mrac_lesson
    >>> res = mrac_lesson.simulate()
    >>> print(res.summary())          # doctest: +SKIP
    Final tracking-error norm: 3.254382e-06
    Final parameter estimate: [0.11074689, -0.47507955, 0.38924899]

Where each equation of the lesson lives:

========================================  ===============================
lesson                                    module
========================================  ===============================
sec. 2  high-frequency gain, B+ / B-      :mod:`mrac_lesson.systems`
sec. 3  matching equations (Problem 1)    :mod:`mrac_lesson.design`
sec. 4  Lyapunov equation for P           :mod:`mrac_lesson.design`
sec. 3-4, 6  closed loop and update law   :mod:`mrac_lesson.dynamics`
sec. 5-6  V, V_dot, mixed term            :mod:`mrac_lesson.diagnostics`
sec. 7-8  example, RK4 / RK45             :mod:`mrac_lesson.simulation`
sec. 8  CSV schema                        :mod:`mrac_lesson.export`
sec. 15  monitors, polarity flip          :mod:`mrac_lesson.monitoring`
sliders for Gamma, b_p, s_b               :mod:`mrac_lesson.explorer`
sweeps over many parameter sets           :mod:`mrac_lesson.batch`
figures                                   :mod:`mrac_lesson.plotting`
========================================  ===============================
"""

from .batch import BatchResult, simulate_batch
from .closed_loop import AdaptiveController, ClosedLoop
from .design import is_hurwitz, lyapunov_matrix, matching_parameters
from .errors import DivergenceError, MatchingError, MRACInputError
from .export import csv_columns, write_csv
from .references import MultiSine, Sine, Square, Step, make_reference
from .simulation import SimulationResult, simulate, simulate_loop
from .systems import (CanonicalPlant, ReferenceModel, SignDefiniteSet, canonical_realization, companion_matrix,
                      high_frequency_gain, input_vector, relative_degree)

__version__ = "0.1.0"

_SUBMODULES = {"explorer", "monitoring", "plotting", "notebook_runner"}


def __getattr__(name):
    """Import the heavier submodules (widgets, figures) on first use: ``ml.explorer``, ``ml.plotting``."""
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "AdaptiveController", "BatchResult", "CanonicalPlant", "ClosedLoop", "DivergenceError", "MRACInputError",
    "MatchingError", "MultiSine", "ReferenceModel", "SignDefiniteSet", "SimulationResult", "Sine", "Square", "Step",
    "canonical_realization", "companion_matrix", "csv_columns", "high_frequency_gain", "input_vector",
    "is_hurwitz", "lyapunov_matrix", "make_reference", "matching_parameters", "relative_degree", "simulate",
    "simulate_batch", "simulate_loop", "write_csv",
]
