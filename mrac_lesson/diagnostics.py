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

from .dynamics import rhs_along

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

    Parameters
    ----------
    z : (N, 3n + 1) ndarray
        Trajectory of the augmented state.
    r : (N,) ndarray
        Reference at the sample times.
    loop : ClosedLoop
        The loop that produced ``z`` (gives ``P``, ``Q``, ``Gamma``, ``theta*``, ``b_p``).
    """
    n = loop.order
    z = np.ascontiguousarray(z, dtype=float)
    r = np.ascontiguousarray(r, dtype=float)
    N = z.shape[0]
    z_dot = np.empty_like(z)
    u = np.empty(N)
    sigma_e = np.empty(N)
    rhs_along(z, r, loop.params, z_dot, u, sigma_e)

    x, xm, theta = z[:, :n], z[:, n:2 * n], z[:, 2 * n:]
    e = x - xm
    theta_tilde = theta - loop.theta_star
    abs_bp = abs(loop.plant.b_p)
    Gamma_inv = np.linalg.inv(loop.Gamma)
    Pe = e @ loop.P
    Gi_tt = theta_tilde @ Gamma_inv
    V = 0.5 * np.einsum("ki,ki->k", Pe, e) + 0.5 * abs_bp * np.einsum("ki,ki->k", Gi_tt, theta_tilde)
    e_dot = z_dot[:, :n] - z_dot[:, n:2 * n]
    V_dot = np.einsum("ki,ki->k", Pe, e_dot) + abs_bp * np.einsum("ki,ki->k", Gi_tt, z_dot[:, 2 * n:])
    dissipation = -0.5 * np.einsum("ki,ij,kj->k", e, loop.Q, e)
    omega = np.column_stack([x, r])
    coeff = loop.plant.b_p - abs_bp * loop.sign_b
    mixed = coeff * sigma_e * np.einsum("ki,ki->k", theta_tilde, omega)
    return Diagnostics(u, sigma_e, theta_tilde, V, V_dot, dissipation, mixed, z_dot)
