"""Plants, reference models and the high-frequency gain (taught in ``01_high_frequency_gain`` and ``02``).

Coefficients follow the lesson's Problem 1: the last row of the companion
matrix is ``[-a_1, ..., -a_n]``, so ``a = (1, 1.2)`` is the example plant
``A_p = [[0, 1], [-1, -1.2]]`` and ``a_m = (4, 4)`` its reference model.
The input enters through ``b * b0`` with ``b0 = [0 ... 0 1]^T``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import MRACInputError
from .validation import as_finite_scalar, as_finite_vector, as_gain, as_order
from .values import read_only

__all__ = [
    "companion_matrix",
    "input_vector",
    "relative_degree",
    "high_frequency_gain",
    "canonical_realization",
    "SignDefiniteSet",
    "CanonicalPlant",
    "ReferenceModel",
]


def companion_matrix(a, parameter: str = "a") -> np.ndarray:
    """Controllable canonical matrix whose last row is ``[-a_1, ..., -a_n]``.

    This is the ``A_p`` (or ``A_m``) of ``02_canonical_mrac_model`` and Problem 1.
    """
    coeffs = as_finite_vector(a, parameter)
    n = coeffs.size
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -coeffs
    return A


def input_vector(n: int) -> np.ndarray:
    """The input direction ``b0 = [0 ... 0 1]^T`` (``02_canonical_mrac_model``)."""
    n = as_order(n)
    b0 = np.zeros(n)
    b0[-1] = 1.0
    return b0


def _trimmed(coeffs, parameter: str) -> np.ndarray:
    poly = as_finite_vector(coeffs, parameter)
    nonzero = np.flatnonzero(poly)
    if nonzero.size == 0:
        raise MRACInputError(parameter, "is the zero polynomial")
    return poly[nonzero[0]:]


def relative_degree(num, den) -> int:
    """Relative degree ``rho = deg D_p - deg N_p`` of ``G_p(s) = N_p(s)/D_p(s)``.

    Coefficients are given highest power first (numpy's convention). Leading
    zeros are ignored. An improper ``G_p`` is rejected.
    """
    n_poly = _trimmed(num, "num")
    d_poly = _trimmed(den, "den")
    rho = (d_poly.size - 1) - (n_poly.size - 1)
    if rho < 0:
        raise MRACInputError("num", f"G(s) is improper: deg N = {n_poly.size - 1} > deg D = {d_poly.size - 1}")
    return int(rho)


def high_frequency_gain(num, den) -> float:
    """High-frequency gain ``k_p = lim_{s->inf} s^rho G_p(s)`` (``01_high_frequency_gain``).

    For ``G_p = N_p/D_p`` with relative degree ``rho`` this is the ratio of the
    leading coefficients of ``N_p`` and ``D_p``; its sign is the control
    direction.

    Examples
    --------
    >>> high_frequency_gain([3.0, 1.0], [2.0, 5.0, 1.0])
    1.5
    """
    relative_degree(num, den)  # rejects improper or zero polynomials
    lead_n, lead_d = _trimmed(num, "num")[0], _trimmed(den, "den")[0]
    with np.errstate(all="ignore"):
        k_p = float(lead_n / lead_d)
    if k_p == 0.0 or not np.isfinite(k_p):
        raise MRACInputError("num", f"k_p = {lead_n:g} / {lead_d:g} is outside the float range (sign "
                                    f"{np.sign(lead_n) * np.sign(lead_d):+.0f}): rescale the polynomials")
    return k_p


def canonical_realization(num, den):
    """Controllable canonical form of an all-pole ``G_p(s) = k / D_p(s)``.

    Returns ``(a, b)`` such that ``x_dot = A x + b b0 u`` with
    ``A = companion_matrix(a)`` and output ``x_1`` realises ``G_p``.
    ``b`` equals the high-frequency gain ``k_p``: for an all-pole plant with
    output ``x_1`` the canonical-form ``b_p`` is ``k_p`` (``01_high_frequency_gain``).
    """
    n_poly = _trimmed(num, "num")
    d_poly = _trimmed(den, "den")
    if n_poly.size != 1:
        raise MRACInputError("num", "canonical_realization needs an all-pole G(s) (a constant numerator)")
    if d_poly.size < 2:
        raise MRACInputError("den", "the denominator must have degree at least 1")
    monic = d_poly / d_poly[0]
    a = monic[1:][::-1].copy()  # s^n + a_n s^(n-1) + ... + a_1
    return a, float(n_poly[0] / d_poly[0])


@dataclass(frozen=True)
class SignDefiniteSet:
    """Admissible gain set ``[b_lo, b_hi]`` of one strict sign (``00_index``, ``01_high_frequency_gain``).

    ``B+ = [b_lo, b_hi]`` with ``0 < b_lo <= b_hi`` or ``B- = [b_lo, b_hi]``
    with ``b_lo <= b_hi < 0``. A set that contains zero leaves the control
    direction unknown and is outside the lesson: it is rejected.
    """

    b_lo: float
    b_hi: float

    def __post_init__(self):
        lo = as_finite_scalar(self.b_lo, "b_lo")
        hi = as_finite_scalar(self.b_hi, "b_hi")
        if lo > hi:
            raise MRACInputError("b_lo", f"must not exceed b_hi, got [{lo:g}, {hi:g}]")
        if lo <= 0.0 <= hi:
            why = ("b_p = 0, a gain with no direction, is admissible" if lo == 0.0 or hi == 0.0 else
                   "gains of both signs are admissible, so the sign of b_p is unknown")
            raise MRACInputError(
                "b_hi" if hi == 0.0 < -lo else "b_lo",
                f"the admissible set [{lo:g}, {hi:g}] contains 0: {why}, which is not the sign-definite case",
            )
        object.__setattr__(self, "b_lo", lo)
        object.__setattr__(self, "b_hi", hi)

    @property
    def sign_b(self) -> float:
        """The known sign ``s_b`` shared by every admissible gain."""
        return 1.0 if self.b_lo > 0 else -1.0

    def __contains__(self, b) -> bool:
        """``b in B``: False for anything that is not one real number."""
        try:
            value = as_finite_scalar(b, "b")
        except MRACInputError:
            return False
        return self.b_lo <= value <= self.b_hi


@dataclass(frozen=True)
class CanonicalPlant:
    """Plant ``x_dot = A_p x + b_p b0 u`` in controllable canonical form (``02_canonical_mrac_model``).

    Parameters
    ----------
    a_p : sequence of float
        ``(a_1, ..., a_n)``; the last row of ``A_p`` is ``[-a_1, ..., -a_n]``.
    b_p : float
        Input gain, nonzero. The controller never reads its magnitude.
    """

    a_p: tuple
    b_p: float
    A_p: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "a_p", tuple(as_finite_vector(self.a_p, "a_p").tolist()))
        object.__setattr__(self, "b_p", as_gain(self.b_p, "b_p"))
        object.__setattr__(self, "A_p", read_only(companion_matrix(self.a_p, "a_p")))

    @property
    def order(self) -> int:
        return len(self.a_p)

    @property
    def sgn_b_p(self) -> float:
        """The plant's true control direction ``sgn(b_p)`` (what the law's ``sign_b`` must equal)."""
        return 1.0 if self.b_p > 0 else -1.0


@dataclass(frozen=True)
class ReferenceModel:
    """Reference model ``x_m_dot = A_m x_m + b_m b0 r`` (``02_canonical_mrac_model``); ``A_m`` must be Hurwitz."""

    a_m: tuple
    b_m: float
    A_m: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from .design import require_hurwitz

        object.__setattr__(self, "a_m", tuple(as_finite_vector(self.a_m, "a_m").tolist()))
        object.__setattr__(self, "b_m", as_finite_scalar(self.b_m, "b_m"))
        object.__setattr__(self, "A_m", read_only(require_hurwitz(companion_matrix(self.a_m, "a_m"), "a_m")))

    @property
    def order(self) -> int:
        return len(self.a_m)
