"""Lyapunov diagnostics along a simulated trajectory (lesson sections 5 and 6).

For a trajectory ``z(t)`` of the closed loop these functions return

* ``V = 1/2 e^T P e + 1/2 |b_p| theta_tilde^T Gamma^-1 theta_tilde``  (section 5),
* ``V_dot`` by the chain rule, ``grad V(z) . z_dot`` with ``z_dot`` from
  :func:`~mrac_lesson.dynamics.closed_loop_rhs`, i.e. from the equations
  actually integrated and not from the cancelled formula,
* the dissipation term ``-1/2 e^T Q e`` and the mixed term
  ``(b_p - |b_p| s_hat) sigma_e theta_tilde^T omega`` of section 6, so that
  ``V_dot = dissipation + mixed`` can be checked, and ``mixed = 0`` for the
  correct sign, ``mixed = 2 b_p sigma_e theta_tilde^T omega`` for the wrong one.

The simulator knows ``b_p``; the controller never reads ``|b_p|``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics import lyapunov_terms_along

__all__ = ["Diagnostics", "compute_diagnostics"]


@dataclass(frozen=True)
class Diagnostics:
    """Signals of the proof along a trajectory, one entry per sample."""

    u: np.ndarray
    sigma_e: np.ndarray
    theta_tilde: np.ndarray
    V: np.ndarray
    V_dot: np.ndarray
    dissipation: np.ndarray
    mixed_term: np.ndarray
    z_dot: np.ndarray


def compute_diagnostics(z, r, loop) -> Diagnostics:
    """Evaluate the proof's signals along ``z`` (samples by rows) with commands ``r``.

    ``V_dot`` is ``grad V . z_dot`` with ``dV/dx = P e``, ``dV/dx_m = -P e`` and
    ``dV/dtheta_hat = |b_p| Gamma^-1 theta_tilde``, where ``z_dot`` comes from
    :func:`~mrac_lesson.dynamics.closed_loop_rhs`.

    Parameters
    ----------
    z : (N, 3n + 1) ndarray
        Trajectory of the augmented state.
    r : (N,) ndarray
        Reference at the sample times.
    loop : ClosedLoop
        The loop that produced ``z`` (gives ``P``, ``Q``, ``Gamma``, ``theta*``, ``b_p``).
    """
    z = np.ascontiguousarray(z, dtype=float)
    r = np.ascontiguousarray(r, dtype=float)
    N, n = z.shape[0], loop.order
    out = dict(z_dot=np.empty_like(z), u=np.empty(N), sigma_e=np.empty(N), theta_tilde=np.empty((N, n + 1)),
               V=np.empty(N), V_dot=np.empty(N), dissipation=np.empty(N), mixed_term=np.empty(N))
    lyapunov_terms_along(z, r, loop.params, loop.P, loop.Q, np.linalg.inv(loop.Gamma), loop.theta_star,
                         out["z_dot"], out["u"], out["sigma_e"], out["theta_tilde"], out["V"], out["V_dot"],
                         out["dissipation"], out["mixed_term"])
    return Diagnostics(**out)
