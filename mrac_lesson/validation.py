"""Argument checks shared by the whole package.

Each check turns a user value into a clean ``float64`` array or float and
raises :class:`~mrac_lesson.errors.MRACInputError` naming the parameter when
it cannot.
"""

from __future__ import annotations

import numpy as np

from .errors import MRACInputError

__all__ = [
    "as_finite_vector",
    "as_finite_scalar",
    "as_positive_scalar",
    "as_bound",
    "as_sign",
    "as_spd_matrix",
]


def as_finite_vector(value, parameter: str, length: int | None = None) -> np.ndarray:
    """Return ``value`` as a 1-D finite float vector (of ``length``, if given)."""
    try:
        vec = np.array(value, dtype=float).reshape(-1) if np.ndim(value) <= 1 else None
    except (TypeError, ValueError):
        raise MRACInputError(parameter, f"must be a list of numbers, got {value!r}") from None
    if vec is None:
        raise MRACInputError(parameter, f"must be one-dimensional, got shape {np.shape(value)}")
    if vec.size == 0:
        raise MRACInputError(parameter, "must not be empty")
    if length is not None and vec.size != length:
        raise MRACInputError(parameter, f"must have {length} entries, got {vec.size}")
    if not np.all(np.isfinite(vec)):
        raise MRACInputError(parameter, f"must be finite, got {vec.tolist()}")
    return vec


def _as_float(value, parameter: str, expected: str) -> float:
    """``float(value)``, or an error saying the parameter ``must be {expected}``."""
    try:
        return float(value)
    except (TypeError, ValueError):
        raise MRACInputError(parameter, f"must be {expected}, got {value!r}") from None


def as_finite_scalar(value, parameter: str) -> float:
    """Return ``value`` as a finite float."""
    num = _as_float(value, parameter, "a number")
    if not np.isfinite(num):
        raise MRACInputError(parameter, f"must be finite, got {num}")
    return num


def as_positive_scalar(value, parameter: str) -> float:
    """Return ``value`` as a finite float greater than zero."""
    num = as_finite_scalar(value, parameter)
    if num <= 0.0:
        raise MRACInputError(parameter, f"must be positive, got {num:g}")
    return num


def as_bound(value, parameter: str = "bound") -> float:
    """Return a divergence bound: a positive float, ``inf`` meaning "stop only on non-finite values"."""
    num = _as_float(value, parameter, "a positive number")
    if not num > 0.0:
        raise MRACInputError(parameter, f"must be positive (or inf), got {value!r}")
    return num


def as_sign(value, parameter: str = "sign") -> float:
    """Return ``value`` as the float +1.0 or -1.0 (a control direction)."""
    num = _as_float(value, parameter, "+1 or -1")
    if num not in (1.0, -1.0):
        raise MRACInputError(parameter, f"must be +1 or -1, got {value!r}")
    return num


def as_spd_matrix(value, parameter: str, size: int, allow_diagonal: bool = True) -> np.ndarray:
    """Return a symmetric positive-definite ``size`` x ``size`` matrix.

    A vector of ``size`` positive entries is read as a diagonal matrix when
    ``allow_diagonal`` is true (the lesson writes Gamma = diag(8, 8, 5)).
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise MRACInputError(parameter, f"must be numeric, got {value!r}") from None
    if arr.ndim == 0 and allow_diagonal:
        arr = np.full(size, float(arr))
    if arr.ndim == 1 and allow_diagonal:
        if arr.size != size:
            raise MRACInputError(parameter, f"must have {size} diagonal entries, got {arr.size}")
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
            raise MRACInputError(parameter, f"entries must be positive and finite, got {arr.tolist()}")
        return np.diag(arr)
    if arr.shape != (size, size):
        raise MRACInputError(parameter, f"must be a {size}x{size} matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise MRACInputError(parameter, "must be finite")
    if not np.allclose(arr, arr.T, rtol=1e-12, atol=1e-12):
        raise MRACInputError(parameter, "must be symmetric")
    try:
        np.linalg.cholesky(arr)
    except np.linalg.LinAlgError:
        raise MRACInputError(parameter, "must be positive definite") from None
    return 0.5 * (arr + arr.T)
