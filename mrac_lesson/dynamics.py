"""The closed-loop right-hand side, the one place where the loop's equations live.

Augmented state (lesson section 8)::

    z = [x (n), x_m (n), theta_hat (n + 1)]

Equations implemented by :func:`closed_loop_rhs`:

* regressor and control law, section 3:  ``omega = [x; r]``,  ``u = theta_hat^T omega``
* plant, section 2/3:                    ``x_dot  = A_p x + b_p b0 u``
* reference model, section 3:            ``x_m_dot = A_m x_m + b_m b0 r``
* filtered error, section 4:             ``sigma_e = e^T P b0``,  ``e = x - x_m``
* adaptive law, sections 4 and 6:        ``theta_hat_dot = -s_hat Gamma omega sigma_e``

``s_hat`` is the *implemented* sign (``sign_b`` of the controller); the true
``b_p`` only enters the plant row. Every integrator, the diagnostics, the
batch runner and the widgets call this function; it is compiled with numba
and also callable from plain Python.

Every compiled kernel of the package lives in this file: numba's on-disk cache
is invalidated per source file, so a kernel that calls :func:`closed_loop_rhs`
from another file could keep running an old copy of it after an edit.

The loop parameters travel together as the tuple ``params``::

    params = (A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b)

with float64 C-contiguous arrays and float scalars.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = [
    "closed_loop_rhs",
    "rk4_step",
    "rk4_integrate",
    "rk4_final",
    "rk4_batch",
    "lyapunov_terms_along",
    "STOP_OK",
    "STOP_NONFINITE",
    "STOP_BOUND",
]

STOP_OK = 0
STOP_NONFINITE = 1
STOP_BOUND = 2


@njit(cache=True, inline="always")
def closed_loop_rhs(z, r, params, dz):
    """Write ``z_dot`` of the closed loop into ``dz`` and return ``(u, sigma_e)``.

    Implements lesson sections 3, 4 and 6 (see the module docstring).

    Parameters
    ----------
    z : (3n + 1,) float64 array
        Augmented state ``[x, x_m, theta_hat]``.
    r : float
        Reference command ``r(t)`` at this instant.
    params : tuple
        ``(A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b)``.
    dz : (3n + 1,) float64 array
        Output buffer for ``z_dot``.
    """
    A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b = params
    n = A_p.shape[0]
    x = z[:n]
    x_m = z[n:2 * n]
    theta_hat = z[2 * n:]
    # omega = [x; r],  u = theta_hat^T omega,  sigma_e = e^T P b0
    u = theta_hat[n] * r
    sigma_e = 0.0
    for i in range(n):
        u += theta_hat[i] * x[i]
        sigma_e += (x[i] - x_m[i]) * Pb0[i]
    # x_dot = A_p x + b_p b0 u,  x_m_dot = A_m x_m + b_m b0 r
    for i in range(n):
        acc_p = 0.0
        acc_m = 0.0
        for j in range(n):
            acc_p += A_p[i, j] * x[j]
            acc_m += A_m[i, j] * x_m[j]
        dz[i] = acc_p
        dz[n + i] = acc_m
    dz[n - 1] += b_p * u
    dz[2 * n - 1] += b_m * r
    # theta_hat_dot = -s_hat Gamma omega sigma_e
    gain = -sign_b * sigma_e
    for i in range(n + 1):
        acc = Gamma[i, n] * r
        for j in range(n):
            acc += Gamma[i, j] * x[j]
        dz[2 * n + i] = gain * acc
    return u, sigma_e


@njit(cache=True, inline="always")
def rk4_step(z, r0, r_half, r1, h, params, k1, k2, k3, k4, tmp, z_next):
    """One classical fourth-order Runge-Kutta step of the closed loop (lesson section 8).

    ``r0, r_half, r1`` are the reference at ``t``, ``t + h/2`` and ``t + h``.
    ``k1 ... tmp`` are work buffers; the new state is written into ``z_next``.
    """
    m = z.shape[0]
    closed_loop_rhs(z, r0, params, k1)
    for i in range(m):
        tmp[i] = z[i] + (0.5 * h) * k1[i]
    closed_loop_rhs(tmp, r_half, params, k2)
    for i in range(m):
        tmp[i] = z[i] + (0.5 * h) * k2[i]
    closed_loop_rhs(tmp, r_half, params, k3)
    for i in range(m):
        tmp[i] = z[i] + h * k3[i]
    closed_loop_rhs(tmp, r1, params, k4)
    for i in range(m):
        z_next[i] = z[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, inline="always")
def _check(z, bound):
    """STOP_NONFINITE, STOP_BOUND or STOP_OK for the sample ``z``."""
    for i in range(z.shape[0]):
        if not np.isfinite(z[i]):
            return STOP_NONFINITE
    for i in range(z.shape[0]):
        if abs(z[i]) > bound:
            return STOP_BOUND
    return STOP_OK


@njit(cache=True)
def rk4_integrate(z0, r_grid, h, params, bound, out):
    """Fixed-step RK4 from ``z0``, writing every sample into ``out``.

    ``r_grid`` holds ``r`` on the half-step grid (``2 * steps + 1`` values).
    Stops at the first sample that is not finite or has a component beyond
    ``bound`` in magnitude.

    Returns
    -------
    n_kept : int
        Number of valid samples at the top of ``out`` (all of them on success).
    code : int
        ``STOP_OK``, ``STOP_NONFINITE`` or ``STOP_BOUND``.
    """
    steps = out.shape[0] - 1
    m = z0.shape[0]
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    tmp = np.empty(m)
    out[0, :] = z0
    for k in range(steps):
        rk4_step(out[k], r_grid[2 * k], r_grid[2 * k + 1], r_grid[2 * k + 2], h, params,
                 k1, k2, k3, k4, tmp, out[k + 1])
        code = _check(out[k + 1], bound)
        if code != STOP_OK:
            return k + 1, code
    return steps + 1, STOP_OK


@njit(cache=True)
def rk4_final(z0, r_grid, h, steps, params, bound, z_out):
    """Like :func:`rk4_integrate` but keeps only the last valid state (for sweeps).

    Returns ``(n_kept, code, peak_e, peak_u)``: the peaks are the largest
    ``|e_i|`` and ``|u|`` over the valid samples.
    """
    m = z0.shape[0]
    n = (m - 1) // 3
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    tmp = np.empty(m)
    z = z0.copy()
    z_new = np.empty(m)
    z_out[:] = z0
    u, _ = closed_loop_rhs(z, r_grid[0], params, k1)
    peak_u = abs(u)
    peak_e = 0.0
    for i in range(n):
        peak_e = max(peak_e, abs(z[i] - z[n + i]))
    for k in range(steps):
        rk4_step(z, r_grid[2 * k], r_grid[2 * k + 1], r_grid[2 * k + 2], h, params,
                 k1, k2, k3, k4, tmp, z_new)
        code = _check(z_new, bound)
        if code != STOP_OK:
            return k + 1, code, peak_e, peak_u
        z[:] = z_new
        z_out[:] = z
        u, _ = closed_loop_rhs(z, r_grid[2 * k + 2], params, k1)
        peak_u = max(peak_u, abs(u))
        for i in range(n):
            peak_e = max(peak_e, abs(z[i] - z[n + i]))
    return steps + 1, STOP_OK, peak_e, peak_u


@njit(cache=True, parallel=True)
def rk4_batch(z0, r_grid, amplitude, h, steps, A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b, bound,
              z_final, n_kept, code, peak_e, peak_u):
    """Run :func:`rk4_final` for many parameter sets in parallel.

    Run ``j`` uses ``A_p[j], b_p[j], Gamma[j], sign_b[j], z0[j]`` and the shared
    reference grid scaled by ``amplitude[j]``; results go into the output arrays.
    """
    runs = z0.shape[0]
    for j in prange(runs):
        params = (A_p[j], b_p[j], A_m, b_m, Pb0, Gamma[j], sign_b[j])
        r_j = r_grid * amplitude[j]
        kept, c, pe, pu = rk4_final(z0[j], r_j, h, steps, params, bound, z_final[j])
        n_kept[j] = kept
        code[j] = c
        peak_e[j] = pe
        peak_u[j] = pu


@njit(cache=True)
def lyapunov_terms_along(z, r, params, P, Q, Gamma_inv, theta_star, z_dot, u, sigma_e, theta_tilde, V, V_dot,
                         dissipation, mixed):
    """The Lyapunov signals of lesson sections 5-6 at every sample of a trajectory.

    For each row ``z[k]`` it evaluates :func:`closed_loop_rhs` (giving ``z_dot``,
    ``u`` and ``sigma_e``), then ``theta_tilde = theta_hat - theta*``,
    ``V = 1/2 e^T P e + 1/2 |b_p| theta_tilde^T Gamma^-1 theta_tilde``, the
    chain-rule ``V_dot = (P e) . e_dot + |b_p| (Gamma^-1 theta_tilde) . theta_hat_dot``,
    ``dissipation = -1/2 e^T Q e`` and ``mixed = (b_p - |b_p| s_hat) sigma_e theta_tilde^T omega``.
    :func:`mrac_lesson.diagnostics.compute_diagnostics` is the Python front end.
    """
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
