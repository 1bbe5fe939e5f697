"""Controller design quantities: matching parameters and the Lyapunov matrix.

* :func:`matching_parameters` solves the matching equations of lesson
  section 3, ``A_p + b_p b0 theta_x*^T = A_m`` and ``b_p theta_r* = b_m``
  (Problem 1 in closed form).
* :func:`lyapunov_matrix` solves ``A_m^T P + P A_m = -Q`` (section 4).
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from .errors import MatchingError, MRACInputError
from .validation import as_finite_scalar, as_spd_matrix

__all__ = ["is_hurwitz", "matching_parameters", "lyapunov_matrix"]


def is_hurwitz(A) -> bool:
    """True when every eigenvalue of ``A`` has a strictly negative real part."""
    return bool(np.all(np.linalg.eigvals(np.asarray(A, dtype=float)).real < 0.0))


def matching_parameters(A_p, b_p, A_m, b_m) -> np.ndarray:
    """Ideal parameters ``theta* = [theta_x*; theta_r*]`` (lesson section 3, Problem 1).

    Parameters
    ----------
    A_p, A_m : (n, n) array_like
        Plant and reference-model matrices. The input enters both through
        ``b0 = [0 ... 0 1]^T``, so only their last rows may differ.
    b_p, b_m : float
        Plant and reference-model input gains, ``b_p != 0``.

    Returns
    -------
    theta_star : (n + 1,) ndarray
        ``theta_x* = (A_m[-1] - A_p[-1]) / b_p`` and ``theta_r* = b_m / b_p``;
        for companion matrices ``theta_xi* = (a_i - a_mi) / b_p``.

    Raises
    ------
    MatchingError
        When ``b_p = 0``, the orders differ, or the first ``n - 1`` rows of
        ``A_p`` and ``A_m`` differ (no ``theta_x*`` can match them).
    """
    A_p = np.asarray(A_p, dtype=float)
    A_m = np.asarray(A_m, dtype=float)
    b_p = as_finite_scalar(b_p, "bp")
    b_m = as_finite_scalar(b_m, "bm")
    if A_p.shape != A_m.shape or A_p.ndim != 2 or A_p.shape[0] != A_p.shape[1]:
        raise MatchingError(
            "model_a", f"plant and model must be square of the same order, got {A_p.shape} and {A_m.shape}"
        )
    if b_p == 0.0:
        raise MatchingError("bp", "b_p = 0: the matching equation b_p theta_r* = b_m has no solution")
    if not np.allclose(A_p[:-1], A_m[:-1], rtol=0.0, atol=1e-12):
        raise MatchingError(
            "A_p", "the first n-1 rows of A_p and A_m differ: b_p b0 theta_x*^T can only change the last row"
        )
    theta_x = (A_m[-1] - A_p[-1]) / b_p
    return np.append(theta_x, b_m / b_p)


def lyapunov_matrix(A_m, Q=None) -> np.ndarray:
    """Solve ``A_m^T P + P A_m = -Q`` for ``P = P^T > 0`` (lesson section 4).

    scipy's ``solve_continuous_lyapunov(a, q)`` solves ``a X + X a^H = q``,
    so it is called with ``a = A_m^T`` and ``q = -Q``. (python-control's
    ``lyap(A, Q)`` solves ``A X + X A^T + Q = 0`` instead: the conventions
    differ, which a test pins for the lesson's ``P``.)

    Parameters
    ----------
    A_m : (n, n) array_like
        Hurwitz reference-model matrix.
    Q : (n, n) array_like or None
        Symmetric positive-definite weight; ``None`` means the identity.
    """
    A_m = np.asarray(A_m, dtype=float)
    n = A_m.shape[0]
    if not is_hurwitz(A_m):
        raise MRACInputError("model_a", "A_m is not Hurwitz, so A_m^T P + P A_m = -Q has no P > 0")
    Q = np.eye(n) if Q is None else as_spd_matrix(Q, "Q", n)
    P = linalg.solve_continuous_lyapunov(A_m.T, -Q)
    return 0.5 * (P + P.T)
