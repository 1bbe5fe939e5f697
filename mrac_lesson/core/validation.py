"""The rules every value of the package must satisfy, each written once.

Each function turns a user value into a clean ``float64`` array or float and
raises :class:`~mrac_lesson.errors.MRACInputError` naming the parameter when it
cannot. The checks are strict on purpose: text, complex numbers, masked
entries, ragged lists, non-finite values and magnitudes a float64 simulation
cannot carry through ``V`` (see ``03_adaptive_law_and_proof``) are refused,
never silently converted. Messages quote long values only in part.
"""

from __future__ import annotations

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
]

#: Largest magnitude accepted for a coefficient, gain, state or command. Beyond it ``V`` (quadratic in
#: ``theta_tilde = theta_hat - theta*``, with ``theta* ~ 1/b_p``) would overflow float64.
MAX_MAGNITUDE = 1e50
#: Smallest magnitude accepted for a gain that must be nonzero (``b_p``) and for eigenvalues of ``Gamma``, ``Q``.
MIN_GAIN = 1e-50

_REPR = reprlib.Repr()
_REPR.maxlist = _REPR.maxtuple = 6
_REPR.maxstring = _REPR.maxother = 60


def short_repr(value) -> str:
    """``repr(value)`` cut to a readable length (an error message never prints 10,000 numbers)."""
    if isinstance(value, np.ndarray):
        text = np.array2string(value, threshold=8, edgeitems=3, precision=6)
        return text if len(text) <= 120 else text[:117] + "..."
    return _REPR.repr(value)


def as_real_array(value, parameter: str, expected: str = "numbers") -> np.ndarray:
    """``value`` as a float64 array, refusing text, complex values, masked entries and ragged nesting."""
    if isinstance(value, (str, bytes)):
        raise MRACInputError(parameter, f"must be {expected}, got the text {short_repr(value)}")
    if value is None:
        raise MRACInputError(parameter, f"must be {expected}, got None")
    if np.ma.isMaskedArray(value):
        if np.ma.is_masked(value):
            raise MRACInputError(parameter, "has masked entries: fill or drop them first")
        value = np.ma.getdata(value)
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise MRACInputError(parameter, f"must be {expected}, got {short_repr(value)}") from None
    if np.iscomplexobj(arr):
        raise MRACInputError(parameter, f"must be {expected} (real, not complex), got {short_repr(value)}")
    if arr.dtype.kind not in "biuf":
        try:
            arr = arr.astype(float)
        except (TypeError, ValueError):
            raise MRACInputError(parameter, f"must be {expected}, got {short_repr(value)}") from None
        if np.iscomplexobj(arr):  # pragma: no cover - object arrays of complex numbers
            raise MRACInputError(parameter, f"must be {expected} (real, not complex), got {short_repr(value)}")
    return arr.astype(float, copy=True)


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
    """``value`` as the float +1.0 or -1.0 (a control direction)."""
    if isinstance(value, (str, bytes)):
        try:
            value = float(value)
        except ValueError:
            raise MRACInputError(parameter, f"must be +1 or -1, got {value!r}") from None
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


def as_order(n, parameter: str = "n") -> int:
    """A plant order: a whole number of at least 1."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise MRACInputError(parameter, f"must be a positive whole number (the plant order), got {short_repr(n)}")
    return int(n)
