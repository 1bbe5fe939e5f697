"""Reference commands ``r(t)`` (the lesson assumes ``r`` bounded and piecewise continuous).

Each reference is a vectorised callable: ``r(t)`` accepts a float or an array
of times and returns values of the same shape. The fixed-step integrator
samples ``r`` once on the half-step grid before its compiled loop runs, so any
callable works there, including one written by a student.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MRACInputError
from .validation import as_finite_scalar, as_positive_scalar

__all__ = ["Step", "Sine", "Square", "MultiSine", "make_reference", "sample_reference", "REFERENCE_KINDS"]


@dataclass(frozen=True)
class Step:
    """``r(t) = amplitude`` for ``t >= 0`` and 0 before (the lesson's unit step)."""

    amplitude: float = 1.0

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t >= 0.0, self.amplitude, 0.0)


@dataclass(frozen=True)
class Sine:
    """``r(t) = amplitude * sin(2 pi frequency t)``, frequency in Hz."""

    amplitude: float = 1.0
    frequency: float = 0.2

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return self.amplitude * np.sin(2.0 * np.pi * self.frequency * t)


@dataclass(frozen=True)
class Square:
    """Square wave of period ``1/frequency``: ``+amplitude`` for the first half period, then ``-amplitude``."""

    amplitude: float = 1.0
    frequency: float = 0.2

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        phase = np.mod(self.frequency * t, 1.0)
        return np.where(phase < 0.5, self.amplitude, -self.amplitude)


@dataclass(frozen=True)
class MultiSine:
    """Sum of sines ``sum_k amplitudes[k] sin(2 pi frequencies[k] t)``.

    The default built by :func:`make_reference` uses the harmonics 1, 3 and 7
    of the base frequency, each with a third of the amplitude: rich enough to
    excite all parameters of a low-order loop.
    """

    amplitudes: tuple = (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0)
    frequencies: tuple = (0.2, 0.6, 1.4)

    def __post_init__(self):
        if len(self.amplitudes) != len(self.frequencies) or len(self.amplitudes) == 0:
            raise MRACInputError("frequencies", "needs one frequency per amplitude (and at least one)")

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for amp, freq in zip(self.amplitudes, self.frequencies):
            out = out + amp * np.sin(2.0 * np.pi * freq * t)
        return out


REFERENCE_KINDS = ("step", "sine", "square", "multisine")


def make_reference(reference="step", amplitude: float = 1.0, frequency: float = 0.2):
    """Build a reference from a name, or check a callable given by the caller.

    Parameters
    ----------
    reference : {'step', 'sine', 'square', 'multisine'} or callable
        A name, or any vectorised callable ``r(t)``.
    amplitude : float
        Amplitude of the named references.
    frequency : float
        Frequency in Hz of the periodic references (the base frequency of
        ``'multisine'``).
    """
    if callable(reference):
        probe = np.asarray(reference(np.array([0.0, 0.5])), dtype=float)
        if probe.shape != (2,):
            raise MRACInputError("reference",
                                 "a callable reference must map an array of times to an array of the same shape")
        return reference
    amplitude = as_finite_scalar(amplitude, "ref_amplitude")
    if reference == "step":
        return Step(amplitude)
    frequency = as_positive_scalar(frequency, "ref_frequency")
    if reference == "sine":
        return Sine(amplitude, frequency)
    if reference == "square":
        return Square(amplitude, frequency)
    if reference == "multisine":
        return MultiSine((amplitude / 3.0,) * 3, (frequency, 3.0 * frequency, 7.0 * frequency))
    raise MRACInputError("reference", f"must be one of {', '.join(REFERENCE_KINDS)} or a callable, got {reference!r}")


def sample_reference(reference, t) -> np.ndarray:
    """Evaluate ``reference`` on the times ``t``; reject values that are not finite."""
    t = np.asarray(t, dtype=float)
    values = np.asarray(reference(t), dtype=float)
    if values.shape != t.shape:
        values = np.broadcast_to(values, t.shape).astype(float)
    if not np.all(np.isfinite(values)):
        bad = t[~np.isfinite(values)][0]
        raise MRACInputError("reference", f"r(t) is not finite at t = {bad:g} s")
    return np.ascontiguousarray(values)
