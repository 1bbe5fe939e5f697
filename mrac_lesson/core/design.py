"""Controller design quantities: matching parameters and the Lyapunov matrix.

* :func:`matching_parameters` solves the matching equations
  ``A_p + b_p b0 theta_x*^T = A_m`` and ``b_p theta_r* = b_m`` (Problem 1 in
  closed form; taught in ``02_canonical_mrac_model``).
* :func:`lyapunov_matrix` solves ``A_m^T P + P A_m = -Q`` and checks the
  answer (``03_adaptive_law_and_proof``).
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from .errors import MatchingError, MRACInputError
from .validation import as_finite_scalar, as_gain, as_real_array, as_spd_matrix

__all__ = ["is_hurwitz", "require_hurwitz", "matching_parameters", "lyapunov_matrix", "LYAPUNOV_RTOL"]

#: Largest relative residual ``||A_m^T P + P A_m + Q|| / ||Q||`` accepted from the Lyapunov solve.
LYAPUNOV_RTOL = 1e-6


def _square(A, parameter: str) -> np.ndarray:
    arr = as_real_array(A, parameter, "a square matrix")
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or arr.size == 0:
        raise MRACInputError(parameter, f"must be a non-empty square matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise MRACInputError(parameter, "must be finite")
    return arr


def is_hurwitz(A) -> bool:
    """True when every eigenvalue of ``A`` has a strictly negative real part."""
    return bool(np.all(np.linalg.eigvals(_square(A, "A")).real < 0.0))


def require_hurwitz(A_m, parameter: str = "A_m") -> np.ndarray:
    """``A_m`` itself when it is Hurwitz; otherwise an error naming ``parameter`` and the worst eigenvalue."""
    A_m = _square(A_m, parameter)
    worst = float(np.max(np.linalg.eigvals(A_m).real))
    if not worst < 0.0:
        raise MRACInputError(parameter, f"A_m is not Hurwitz (largest real part of its eigenvalues is {worst:.3g})")
    return A_m


def matching_parameters(A_p, b_p, A_m, b_m) -> np.ndarray:
    """Ideal parameters ``theta* = [theta_x*; theta_r*]`` (``02_canonical_mrac_model``, Problem 1).

    Parameters
    ----------
    A_p, A_m : (n, n) array_like
        Plant and reference-model matrices. The input enters both through
        ``b0 = [0 ... 0 1]^T``, so only their last rows may differ. ``A_p``
        may be a stack ``(N, n, n)`` of plants, with ``b_p`` of shape ``(N,)``
        (a sweep), giving ``theta*`` of shape ``(N, n + 1)``.
    b_p, b_m : float
        Plant and reference-model input gains, ``b_p != 0``.

    Returns
    -------
    theta_star : (n + 1,) ndarray
        ``theta_x* = (A_m[-1] - A_p[-1]) / b_p`` and ``theta_r* = b_m / b_p``;
        for companion matrices ``theta_xi* = (a_i - a_mi) / b_p``.

    Raises
    ------
    MRACInputError
        When ``b_p = 0`` (then ``b_p theta_r* = b_m`` has no solution).
    MatchingError
        When the orders differ, or the first ``n - 1`` rows of ``A_p`` and
        ``A_m`` differ (no ``theta_x*`` can match them).
    """
    A_m = _square(A_m, "A_m")
    A_p = as_real_array(A_p, "A_p", "a square matrix (or a stack of them)")
    stacked = A_p.ndim == 3
    if not stacked:
        A_p = _square(A_p, "A_p")
    b_m = as_finite_scalar(b_m, "b_m")
    if A_p.shape[-2:] != A_m.shape:
        raise MatchingError("A_m", f"plant and model must have the same order, got {A_p.shape[-2:]} and {A_m.shape}")
    # b_p = 0: b_p theta_r* = b_m has no solution
    b_p = (np.array([as_gain(b, "b_p") for b in np.asarray(b_p).reshape(-1)]) if stacked else as_gain(b_p, "b_p"))
    if not np.all(np.isfinite(A_p)) or not np.allclose(A_p[..., :-1, :], A_m[:-1], rtol=0.0, atol=1e-12):
        raise MatchingError(
            "A_p", "the first n-1 rows of A_p and A_m differ: b_p b0 theta_x*^T can only change the last row"
        )
    b = np.asarray(b_p)[..., None]
    theta_x = (A_m[-1] - A_p[..., -1, :]) / b
    return np.concatenate([theta_x, b_m / b], axis=-1)


def lyapunov_matrix(A_m, Q=None) -> np.ndarray:
    """Solve ``A_m^T P + P A_m = -Q`` for ``P = P^T > 0`` (``03_adaptive_law_and_proof``).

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

    Raises
    ------
    MRACInputError
        When ``A_m`` is not Hurwitz, or the solve is not accurate: ``P`` not
        positive definite, or a relative residual above :data:`LYAPUNOV_RTOL`
        (this happens for high orders, where the equation is ill-conditioned).
    """
    A_m = require_hurwitz(A_m, "A_m")
    n = A_m.shape[0]
    Q = np.eye(n) if Q is None else as_spd_matrix(Q, "Q", n)
    P = linalg.solve_continuous_lyapunov(A_m.T, -Q)
    P = 0.5 * (P + P.T)
    # the proof uses A_m^T P + P A_m = -Q itself (V_dot = -1/2 e^T Q e): the residual is judged against Q
    residual = np.linalg.norm(A_m.T @ P + P @ A_m + Q) / np.linalg.norm(Q) if np.all(np.isfinite(P)) else np.inf
    eig = np.linalg.eigvalsh(P) if np.all(np.isfinite(P)) else np.array([np.nan])
    if not (residual <= LYAPUNOV_RTOL and eig[0] > 0.0):
        raise MRACInputError("a_m", f"the Lyapunov equation A_m^T P + P A_m = -Q could not be solved accurately "
                                    f"(relative residual {residual:.1e}, smallest eigenvalue of P {eig[0]:.3g}): "
                                    "choose reference-model poles that are less spread out or a lower order")
    return P
