"""Equality and hashing for the package's objects that hold arrays.

A dataclass compares its fields as a tuple, which fails for numpy arrays
(``The truth value of an array ... is ambiguous``). :class:`ArrayValue` gives
a frozen dataclass value semantics instead: two objects are equal when their
compared fields are (arrays by shape and content), and the hash is taken from
the same fields (arrays by their bytes). The arrays of such objects are made
read-only, so the hash cannot go stale.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

__all__ = ["ArrayValue", "read_only"]


def read_only(arr) -> np.ndarray:
    """``arr`` as an array that cannot be written (a view when possible)."""
    out = np.asarray(arr)
    if out.flags.writeable:
        out = out.view()
        out.setflags(write=False)
    return out


def _same(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True  # nan (an RK45 run's h_rho) equals nan here, as arrays compare with equal_nan
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))
    return bool(a == b)


def _hashable(value):
    if isinstance(value, float) and value != value:
        return "nan"  # hash(nan) depends on the object since Python 3.10
    if isinstance(value, dict):
        return tuple((k, _hashable(v)) for k, v in sorted(value.items()))
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        return ("ndarray", data.shape, data.dtype.str, hashlib.blake2b(data.tobytes(), digest_size=16).digest())
    return value


class ArrayValue:
    """Mixin for ``@dataclass(frozen=True, eq=False)`` classes whose fields include arrays."""

    def _compared(self):
        return [(f.name, getattr(self, f.name)) for f in dataclasses.fields(self) if f.compare]

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(a, b) for (_, a), (_, b) in zip(self._compared(), other._compared()))

    def __hash__(self):
        return hash((type(self).__name__,) + tuple(_hashable(v) for _, v in self._compared()))

    def __setstate__(self, state):
        """Unpickling restores the fields and makes their arrays read-only again (so the hash cannot go stale)."""
        for name, value in state.items():
            if isinstance(value, np.ndarray):
                value = read_only(value)
            object.__setattr__(self, name, value)
