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

from numba import njit

from .dynamics import closed_loop_rhs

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


@njit(cache=True)
def _along(z, r, params, P, Q, Gamma_inv, theta_star, z_dot, u, sigma_e, theta_tilde, V, V_dot, dissipation,
           mixed):
    """Fill the diagnostic arrays sample by sample (compiled; see :func:`compute_diagnostics`)."""
    b_p = params[1]
    sign_b = params[6]
    abs_bp = abs(b_p)
    coeff = b_p - abs_bp * sign_b
    n = P.shape[0]
    m = n + 1
    e = np.empty(n)
    for k in range(z.shape[0]):
        u[k], sigma_e[k] = closed_loop_rhs(z[k], r[k], params, z_dot[k])
        for i in range(n):
            e[i] = z[k, i] - z[k, n + i]
        for i in range(m):
            theta_tilde[k, i] = z[k, 2 * n + i] - theta_star[i]
        ePe = 0.0
        eQe = 0.0
        Pe_edot = 0.0
        for i in range(n):
            Pe_i = 0.0
            Qe_i = 0.0
            for j in range(n):
                Pe_i += P[i, j] * e[j]
                Qe_i += Q[i, j] * e[j]
            ePe += e[i] * Pe_i
            eQe += e[i] * Qe_i
            Pe_edot += Pe_i * (z_dot[k, i] - z_dot[k, n + i])
        tGt = 0.0
        tG_thdot = 0.0
        t_omega = theta_tilde[k, n] * r[k]
        for i in range(m):
            Gt_i = 0.0
            for j in range(m):
                Gt_i += Gamma_inv[i, j] * theta_tilde[k, j]
            tGt += theta_tilde[k, i] * Gt_i
            tG_thdot += Gt_i * z_dot[k, 2 * n + i]
        for i in range(n):
            t_omega += theta_tilde[k, i] * z[k, i]
        V[k] = 0.5 * ePe + 0.5 * abs_bp * tGt
        V_dot[k] = Pe_edot + abs_bp * tG_thdot
        dissipation[k] = -0.5 * eQe
        mixed[k] = coeff * sigma_e[k] * t_omega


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
    _along(z, r, loop.params, loop.P, loop.Q, np.linalg.inv(loop.Gamma), loop.theta_star, out["z_dot"], out["u"],
           out["sigma_e"], out["theta_tilde"], out["V"], out["V_dot"], out["dissipation"], out["mixed_term"])
    return Diagnostics(**out)
