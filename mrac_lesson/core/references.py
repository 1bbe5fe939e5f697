"""Reference commands ``r(t)`` (the theorem asks for ``r`` bounded and piecewise continuous).

A reference is either one of the named kinds (:data:`REFERENCE_KINDS`) or any
callable ``r(t)`` written by the reader: vectorised (``np.sin``), scalar only
(``math.sin``), constant (``lambda t: 0.5``) or returning a list. Every one
goes through :func:`as_reference`, the single validation path, which turns it
into a :class:`Reference` that evaluates on arrays of times and rejects
values that are not finite real numbers or exceed ``1e50`` in magnitude (the
limit of every value, :data:`~mrac_lesson.validation.MAX_MAGNITUDE`), with
whatever the callable raises or returns turned into an ``MRACInputError``. ``amplitude`` scales every kind,
callables included, so ``ref_amplitude`` means the same thing everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import MRACInputError
from .validation import MAX_MAGNITUDE, as_finite_scalar, as_positive_scalar, as_real_array, short_repr

__all__ = ["Step", "Sine", "Square", "MultiSine", "Reference", "as_reference", "as_disturbance", "make_reference",
           "sample_reference", "REFERENCE_KINDS"]


@dataclass(frozen=True)
class Step:
    """``r(t) = amplitude`` for ``t >= 0`` and 0 before (the lesson's command is the unit step)."""

    amplitude: float

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t >= 0.0, self.amplitude, 0.0)

    def at(self, t: float) -> float:
        return self.amplitude if t >= 0.0 else 0.0

    highest_frequency = 0.0


@dataclass(frozen=True)
class Sine:
    """``r(t) = amplitude * sin(2 pi frequency t)``, frequency in Hz."""

    amplitude: float
    frequency: float

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return self.amplitude * np.sin(2.0 * np.pi * self.frequency * t)

    def at(self, t: float) -> float:
        return self.amplitude * math.sin(2.0 * math.pi * self.frequency * t)

    @property
    def highest_frequency(self) -> float:
        return self.frequency


@dataclass(frozen=True)
class Square(Sine):
    """Square wave of period ``1/frequency``: ``+amplitude`` for the first half period, then ``-amplitude``."""

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        phase = np.mod(self.frequency * t, 1.0)
        return np.where(phase < 0.5, self.amplitude, -self.amplitude)

    def at(self, t: float) -> float:
        return self.amplitude if (self.frequency * t) % 1.0 < 0.5 else -self.amplitude


@dataclass(frozen=True)
class MultiSine:
    """Sum of sines ``sum_k amplitudes[k] sin(2 pi frequencies[k] t)``.

    The one built by :func:`make_reference` uses the harmonics 1, 3 and 7 of
    the base frequency, each with a third of the amplitude: rich enough to
    excite every parameter of a low-order loop (see ``03_adaptive_law_and_proof``).
    """

    amplitudes: tuple
    frequencies: tuple

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for amp, freq in zip(self.amplitudes, self.frequencies):
            out = out + amp * np.sin(2.0 * np.pi * freq * t)
        return out

    def at(self, t: float) -> float:
        return sum(amp * math.sin(2.0 * math.pi * freq * t) for amp, freq in zip(self.amplitudes, self.frequencies))

    @property
    def highest_frequency(self) -> float:
        return max(self.frequencies)


REFERENCE_KINDS = ("step", "sine", "square", "multisine")


def make_reference(kind, amplitude, frequency):
    """One of the named commands, at ``amplitude`` and ``frequency`` (Hz; the base frequency of ``'multisine'``).

    The values the suite uses by default are those of :data:`~mrac_lesson.spec.LESSON_EXAMPLE`.
    """
    if not isinstance(kind, str) or kind not in REFERENCE_KINDS:
        raise MRACInputError("reference", f"must be one of {', '.join(REFERENCE_KINDS)} or a callable r(t), "
                                          f"got {short_repr(kind)}")
    amplitude = as_finite_scalar(amplitude, "ref_amplitude")
    if kind == "step":
        return Step(amplitude)
    frequency = as_positive_scalar(frequency, "ref_frequency")
    if kind == "sine":
        return Sine(amplitude, frequency)
    if kind == "square":
        return Square(amplitude, frequency)
    if kind == "multisine":
        return MultiSine((amplitude / 3.0,) * 3, (frequency, 3.0 * frequency, 7.0 * frequency))
    raise MRACInputError("reference", f"must be one of {', '.join(REFERENCE_KINDS)} or a callable r(t), "
                                      f"got {short_repr(kind)}")


@dataclass(frozen=True)
class Reference:
    """A validated command: ``r(t) = scale * function(t)`` evaluated on arrays of times.

    Built by :func:`as_reference`; ``highest_frequency`` (Hz) is known for the
    named kinds and ``None`` for a reader's callable.
    """

    function: object
    scale: float = 1.0
    vectorised: bool = True
    highest_frequency: float | None = None
    #: The setting this signal is (``'reference'``, or ``'disturbance'`` for ``d(t)``): errors name it.
    parameter: str = "reference"

    @property
    def symbol(self) -> str:
        return {"disturbance": "d", "noise": "nu"}.get(self.parameter, "r")

    def __call__(self, t):
        t = as_real_array(t, "t", "times in s")
        return sample_reference(self, t.reshape(-1)).reshape(t.shape)

    def at(self, t: float) -> float:
        """``r`` at one time (the adaptive integrator's calls): a fast path for the named kinds."""
        if isinstance(self.function, (Step, Sine, MultiSine)):  # Square is a Sine
            return self.scale * self.function.at(t)
        return float(sample_reference(self, np.array([t]))[0])


def _said(exc: BaseException) -> str:
    """``": <what the exception says>"``, cut to one short line (an exception's text may be long, or fail)."""
    try:
        text = " ".join(str(exc).split())
    except Exception:
        return ""
    if not text:
        return ""
    return ": " + (text if len(text) <= 200 else text[:197] + "...")


def _evaluate(function, t, vectorised: bool):
    if vectorised:
        return function(t)
    return [function(float(ti)) for ti in t]


def sample_reference(reference, t) -> np.ndarray:
    """``r`` at the times ``t`` (1-D), as finite floats; every failure is an ``MRACInputError`` on 'reference'."""
    if not isinstance(reference, Reference):
        if isinstance(reference, str):
            raise MRACInputError("reference", "sample a named command through as_reference(name, amplitude, "
                                              "frequency)")
        reference = as_reference(reference, 1.0, None)
    t = as_real_array(t, "t", "times in s").reshape(-1)
    name, sym = reference.parameter, reference.symbol
    try:
        raw = _evaluate(reference.function, t, reference.vectorised)
    except MRACInputError:
        raise
    except Exception as exc:  # a reader's r(t) may raise anything: say so in one line
        raise MRACInputError(name, f"{sym}(t) raised {type(exc).__name__}{_said(exc)}") from None
    values = as_real_array(raw, name, f"numbers (one value of {sym} per time)")
    if values.ndim == 0:
        values = np.full(t.shape, float(values))  # a constant command such as lambda t: 0.5
    elif values.size == t.size:
        values = values.reshape(t.shape)
    else:
        raise MRACInputError(name, f"{sym}(t) must give one number per time: {t.size} times gave "
                                   f"{values.size} values of shape {values.shape}")
    _check_samples(values, t, name, sym, "")
    values = values * reference.scale               # both at most MAX_MAGNITUDE: no overflow
    if reference.scale != 1.0:
        _check_samples(values, t, name, sym, f" (times the amplitude {reference.scale:g})")
    return np.ascontiguousarray(values)


def _check_samples(values, t, name, sym, scaled):
    """Refuse a sample that is not finite or beyond :data:`~mrac_lesson.validation.MAX_MAGNITUDE` (as every value)."""
    if not np.all(np.isfinite(values)):
        bad = t[~np.isfinite(values)][0]
        raise MRACInputError(name, f"{sym}(t){scaled} is not finite at t = {bad:g} s")
    over = np.abs(values) > MAX_MAGNITUDE
    if over.any():
        k = int(np.argmax(over))
        raise MRACInputError(name, f"{sym}(t){scaled} = {values[k]:.3g} at t = {t[k]:g} s is beyond "
                                   f"{MAX_MAGNITUDE:g} in magnitude, the limit of every value of the loop")


def as_disturbance(disturbance) -> Reference | None:
    """The input disturbance ``d(t)`` of ``12_beyond_the_theorem``: ``None`` (none), a number or a callable.

    A callable goes through the same checks as a callable command (:func:`as_reference`), with errors
    naming ``'disturbance'``.
    """
    if disturbance is None or isinstance(disturbance, Reference):
        return disturbance
    if callable(disturbance):
        return as_reference(disturbance, 1.0, None, parameter="disturbance")
    value = as_finite_scalar(disturbance, "disturbance")
    return Reference(Step(value), 1.0, True, None, "disturbance")


def as_reference(reference, amplitude, frequency, parameter: str = "reference") -> Reference:
    """The single validation path of a command: a name or a callable, scaled by ``amplitude``.

    A callable is first tried on an array of times; one that fails there
    (``math.sin``) is evaluated time by time instead. ``parameter`` names
    the setting in errors (the disturbance ``d(t)`` uses the same path).
    """
    if isinstance(reference, Reference):
        return reference
    if isinstance(reference, str):
        named = make_reference(reference, amplitude, frequency)
        return Reference(named, 1.0, True, named.highest_frequency)
    if not callable(reference):
        raise MRACInputError("reference", f"must be one of {', '.join(REFERENCE_KINDS)} or a callable r(t), "
                                          f"got {short_repr(reference)}")
    scale = as_finite_scalar(amplitude, "ref_amplitude")
    probe_t = np.array([0.0, 0.5])
    vectorised = True
    try:
        probe = np.asarray(reference(probe_t))
        if probe.ndim != 0 and probe.size != probe_t.size:
            vectorised = False
    except Exception:
        vectorised = False
    checked = Reference(reference, scale, vectorised, None, parameter)
    sample_reference(checked, probe_t)  # one clear error now rather than in the middle of a run
    return checked
