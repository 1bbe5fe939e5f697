"""The rules every value of the package must satisfy, each written once.

Each function turns a user value into a clean ``float64`` array or float and
raises :class:`~mrac_lesson.errors.MRACInputError` naming the parameter when it
cannot. The checks are strict on purpose: text (also inside lists and
arrays), dates and durations (``datetime64``, ``timedelta64``), complex
numbers, masked entries, ragged lists, objects whose conversion to a number
fails, non-finite values and magnitudes a float64 simulation cannot carry
through ``V`` (see ``03_adaptive_law_and_proof``) are refused, never silently
converted. Messages quote long values only in part (:func:`short_repr`, which
quotes any value).
"""

from __future__ import annotations

import datetime
import math
import reprlib

import numpy as np

from .errors import MRACInputError

__all__ = [
    "MAX_MAGNITUDE",
    "MIN_GAIN",
    "short_repr",
    "as_real_array",
    "as_finite_vector",
    "as_finite_scalar",
    "as_positive_scalar",
    "as_nonnegative_scalar",
    "as_gain",
    "as_bound",
    "as_sign",
    "as_spd_matrix",
    "as_order",
    "is_whole_number",
]

#: Largest magnitude accepted for a coefficient, gain, state or command. Beyond it ``V`` (quadratic in
#: ``theta_tilde = theta_hat - theta*``, with ``theta* ~ 1/b_p``) would overflow float64.
MAX_MAGNITUDE = 1e50
#: Smallest magnitude accepted for a gain that must be nonzero (``b_p``) and for eigenvalues of ``Gamma``, ``Q``.
MIN_GAIN = 1e-50

#: Longest text :func:`short_repr` returns.
_REPR_CHARS = 120
#: Integers with more bits than this (about 39 digits) are quoted by their size, not digit by digit (Python limits
#: int-to-text conversion to 4300 digits, and the conversion is quadratic in the digits).
_INT_BITS = 128


class _ShortRepr(reprlib.Repr):
    """``reprlib`` with quotes of any value: huge integers by their size, failing ``repr`` by the type's name."""

    def repr_int(self, x, level):
        if x.bit_length() <= _INT_BITS:
            return super().repr_int(x, level)
        return _big_int(x)

    def repr_bytes(self, x, level):
        if len(x) <= self.maxstring:
            return repr(x)
        return repr(x[: self.maxstring // 2]) + "..."

    def repr_bytearray(self, x, level):
        return "bytearray(" + self.repr_bytes(bytes(x[: self.maxstring]), level) + ")"

    def repr_instance(self, x, level):
        try:
            return super().repr_instance(x, level)
        except Exception:
            return _nameless(x)


def _big_int(x: int) -> str:
    """An integer too long to print, as its leading digits, magnitude and digit count (``1.0e+5000``)."""
    digits = math.floor(math.log10(abs(x))) + 1
    mantissa = 10.0 ** (math.log10(abs(x)) - (digits - 1))
    return f"{'-' if x < 0 else ''}{mantissa:.1f}e+{digits - 1} (an integer of {digits:,} digits)"


def _nameless(value) -> str:
    return f"<{type(value).__name__} object>"


_REPR = _ShortRepr()
_REPR.maxlist = _REPR.maxtuple = _REPR.maxset = _REPR.maxfrozenset = _REPR.maxdeque = _REPR.maxarray = 6
_REPR.maxdict = 4
_REPR.maxstring = _REPR.maxother = 60


def short_repr(value) -> str:
    """``repr(value)`` cut to a readable length (an error message never prints 10,000 numbers).

    It quotes any value: an integer of thousands of digits by its size, an object whose ``repr`` fails by
    its type's name; the text is at most 120 characters.
    """
    try:
        if isinstance(value, np.ndarray):
            if value.dtype.kind == "O":
                text = _REPR.repr(value.ravel()[:8].tolist()) + (f" (shape {value.shape})" if value.size else "")
            else:
                text = np.array2string(value, threshold=8, edgeitems=3, precision=6)
        else:
            text = _REPR.repr(value)
    except Exception:  # a value must always be quotable in the message that refuses it
        text = _nameless(value)
    return text if len(text) <= _REPR_CHARS else text[: _REPR_CHARS - 3] + "..."


def _not_a_number(item) -> str | None:
    """What ``item`` is when it is something a reader might mistake for a number (text, a date, ...), else None."""
    if isinstance(item, (str, bytes, bytearray, np.str_, np.bytes_)):
        return "text"
    if isinstance(item, (np.datetime64, datetime.date, datetime.time)):  # datetime.datetime is a date
        return "a date or a time"
    if isinstance(item, (np.timedelta64, datetime.timedelta)):
        return "a duration"
    if isinstance(item, (complex, np.complexfloating)):
        return "complex"
    return None


_KIND_WORDS = {"U": "text", "S": "text", "M": "a date or a time", "m": "a duration", "V": "a structured record"}


def _refuse_kind(parameter: str, expected: str, what: str, value):
    if what == "text":
        raise MRACInputError(parameter, f"must be {expected}, got the text {short_repr(value)}")
    if what == "complex":
        raise MRACInputError(parameter, f"must be {expected} (real, not complex), got {short_repr(value)}")
    if what in ("a duration", "a date or a time"):
        raise MRACInputError(parameter, f"must be {expected}, got {what} ({short_repr(value)}): give it as a plain "
                                        "number (seconds for a time)")
    raise MRACInputError(parameter, f"must be {expected}, got {what} ({short_repr(value)})")


def as_real_array(value, parameter: str, expected: str = "numbers") -> np.ndarray:
    """``value`` as a float64 array, refusing what is not a real number: text (also inside a list), dates and
    durations, complex values, masked entries, ragged nesting, and objects whose conversion fails or overflows.

    Every refusal is an :class:`~mrac_lesson.errors.MRACInputError` naming ``parameter``; whatever an object's
    ``__float__``, ``__array__`` or ``__len__`` raises is turned into one.
    """
    what = _not_a_number(value)
    if what is not None:
        _refuse_kind(parameter, expected, what, value)
    if value is None:
        raise MRACInputError(parameter, f"must be {expected}, got None")
    try:
        if np.ma.isMaskedArray(value):
            if np.ma.is_masked(value):
                raise MRACInputError(parameter, "has masked entries: fill or drop them first")
            value = np.ma.getdata(value)
        arr = np.asarray(value)
    except MRACInputError:
        raise
    except Exception as exc:  # ragged lists, an __array__ or __len__ that raises, ...
        raise MRACInputError(parameter, f"must be {expected}, got {short_repr(value)}{_why(exc)}") from None
    kind = arr.dtype.kind
    if kind == "c":
        _refuse_kind(parameter, expected, "complex", value)
    if kind in _KIND_WORDS:
        _refuse_kind(parameter, expected, _KIND_WORDS[kind], value)
    if kind == "O":
        for item in arr.flat:
            what = _not_a_number(item)
            if what is not None:
                _refuse_kind(parameter, expected, what, value)
        try:
            arr = arr.astype(float)
        except OverflowError:
            raise MRACInputError(parameter, f"has an entry beyond {MAX_MAGNITUDE:g} in magnitude, got "
                                            f"{short_repr(value)}") from None
        except Exception as exc:
            raise MRACInputError(parameter, f"must be {expected}, got {short_repr(value)}{_why(exc)}") from None
    elif kind not in "biuf":  # pragma: no cover - every numpy kind is named above
        raise MRACInputError(parameter, f"must be {expected}, got {short_repr(value)}")
    return arr.astype(float, copy=True)


def _why(exc: BaseException) -> str:
    """The reason a conversion failed, when it is not numpy's own word for "not numbers"."""
    if isinstance(exc, (TypeError, ValueError)):
        return ""
    return f" (converting it to numbers raised {type(exc).__name__})"


def _check_finite(arr: np.ndarray, parameter: str, value) -> np.ndarray:
    if not np.all(np.isfinite(arr)):
        raise MRACInputError(parameter, f"must be finite, got {short_repr(value)}")
    if arr.size and np.max(np.abs(arr)) > MAX_MAGNITUDE:
        raise MRACInputError(parameter, f"has an entry beyond {MAX_MAGNITUDE:g} in magnitude, got {short_repr(value)}")
    return arr


def as_finite_vector(value, parameter: str, length: int | None = None) -> np.ndarray:
    """``value`` as a non-empty 1-D finite float vector (of ``length`` entries, if given)."""
    arr = as_real_array(value, parameter, "a list of numbers")
    if arr.ndim > 1:
        raise MRACInputError(parameter, f"must be one-dimensional, got shape {arr.shape}")
    arr = arr.reshape(-1)
    if arr.size == 0:
        raise MRACInputError(parameter, "must not be empty")
    if length is not None and arr.size != length:
        raise MRACInputError(parameter, f"must have {length} entries, got {arr.size}")
    return _check_finite(arr, parameter, value)


def as_finite_scalar(value, parameter: str) -> float:
    """``value`` as one finite float."""
    arr = as_real_array(value, parameter, "a number")
    if arr.ndim != 0:
        raise MRACInputError(parameter, f"must be a single number, got shape {arr.shape}")
    return float(_check_finite(arr, parameter, value))


def as_positive_scalar(value, parameter: str) -> float:
    """``value`` as a finite float greater than zero."""
    num = as_finite_scalar(value, parameter)
    if num <= 0.0:
        raise MRACInputError(parameter, f"must be positive, got {num:g}")
    return num


def as_nonnegative_scalar(value, parameter: str) -> float:
    """``value`` as a finite float of at least zero."""
    num = as_finite_scalar(value, parameter)
    if num < 0.0:
        raise MRACInputError(parameter, f"must be zero or positive, got {num:g}")
    return num + 0.0  # -0.0 is 0


def as_gain(value, parameter: str) -> float:
    """A nonzero gain such as ``b_p``: finite, with ``MIN_GAIN <= |value| <= MAX_MAGNITUDE``."""
    num = as_finite_scalar(value, parameter)
    if num == 0.0:
        raise MRACInputError(parameter, "must be nonzero (b_p = 0 leaves the plant uncontrollable)")
    if abs(num) < MIN_GAIN:
        raise MRACInputError(parameter, f"is too small in magnitude ({num:g} < {MIN_GAIN:g})")
    return num


def as_bound(value, parameter: str = "bound") -> float:
    """A divergence bound: a positive float, ``inf`` meaning "stop only on non-finite values"."""
    arr = as_real_array(value, parameter, "a positive number")
    if arr.ndim != 0 or not float(arr) > 0.0:
        raise MRACInputError(parameter, f"must be a positive number (or inf), got {short_repr(value)}")
    return float(arr)


def as_sign(value, parameter: str) -> float:
    """``value`` as the float +1.0 or -1.0 (a control direction); the text ``"+1"`` or ``"-1"`` (a command line's
    spelling) is read too, bytes are not."""
    if isinstance(value, (str, np.str_)):
        try:
            value = float(value)
        except ValueError:
            raise MRACInputError(parameter, f"must be +1 or -1, got {short_repr(value)}") from None
    arr = as_real_array(value, parameter, "+1 or -1")
    if arr.ndim != 0 or float(arr) not in (1.0, -1.0):
        raise MRACInputError(parameter, f"must be +1 or -1, got {short_repr(value)}")
    return float(arr)


def as_spd_matrix(value, parameter: str, size: int) -> np.ndarray:
    """A symmetric positive-definite ``size`` x ``size`` matrix.

    A positive number ``g`` means ``g I``; a vector of ``size`` positive
    entries means a diagonal matrix (the lesson writes ``Gamma = diag(8, 8, 5)``).
    Symmetry and definiteness are judged relative to the matrix's own scale,
    so scaling a matrix never changes the verdict.
    """
    arr = as_real_array(value, parameter, "a positive number, a vector or a matrix")
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.ndim == 1:
        if arr.size != size:
            raise MRACInputError(parameter, f"must have {size} diagonal entries, got {arr.size}")
        _check_finite(arr, parameter, value)
        if np.any(arr <= 0.0):
            raise MRACInputError(parameter, f"diagonal entries must be positive, got {short_repr(value)}")
        arr = np.diag(arr)
    if arr.shape != (size, size):
        raise MRACInputError(parameter, f"must be a {size}x{size} matrix, got shape {arr.shape}")
    _check_finite(arr, parameter, value)
    scale = float(np.max(np.abs(arr)))
    if scale == 0.0:
        raise MRACInputError(parameter, "must be positive definite, got the zero matrix")
    unit = arr / scale
    if np.max(np.abs(unit - unit.T)) > 1e-12:
        raise MRACInputError(parameter, "must be symmetric")
    unit = 0.5 * (unit + unit.T)
    eig = np.linalg.eigvalsh(unit)
    if eig[0] <= 1e-14 * eig[-1]:
        raise MRACInputError(parameter, f"must be positive definite (smallest eigenvalue {eig[0] * scale:.3g})")
    if eig[0] * scale < MIN_GAIN:
        raise MRACInputError(parameter, f"has an eigenvalue below {MIN_GAIN:g}, too small to invert")
    return unit * scale


def is_whole_number(value) -> bool:
    """True for a Python or numpy integer; False for a bool and for ``timedelta64`` (numpy counts both as integers:
    a duration is no count)."""
    return (isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_, np.timedelta64)))


def as_order(n, parameter: str = "n") -> int:
    """A plant order: a whole number of at least 1."""
    if not is_whole_number(n) or n < 1:
        raise MRACInputError(parameter, f"must be a positive whole number (the plant order), got {short_repr(n)}")
    return int(n)
