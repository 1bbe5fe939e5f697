"""The whole algorithm in plain numpy: the loop of the lesson, short enough to read in a minute.

This is the transparent reference implementation (the "plain script" of the
lesson's cross-implementation check), written from the equations with no
compiled code and no shared helpers, so that it is an *independent* check of
:func:`mrac_lesson.dynamics.closed_loop_rhs`. ``05_second_order_example``
shows it; the tests compare it with the compiled core to 1e-12; the
benchmark times it as the per-step numpy baseline.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plain_mrac_rk4"]


def plain_mrac_rk4(a_p, b_p, a_m, b_m, sign_b, Gamma, P, x0, r, t_final=20.0, dt=0.002):
    """RK4 of plant, reference model and the sign-corrected law; returns ``t`` and rows ``[x, x_m, theta_hat]``."""
    n = len(a_p)
    A_p = np.eye(n, k=1)
    A_p[-1] = -np.asarray(a_p, dtype=float)          # companion form, last row [-a_1 ... -a_n]
    A_m = np.eye(n, k=1)
    A_m[-1] = -np.asarray(a_m, dtype=float)
    b0 = np.eye(n)[-1]                                  # b0 = [0 ... 0 1]
    Pb0 = np.asarray(P, dtype=float) @ b0

    def f(t, z):
        x, x_m, theta = z[:n], z[n:2 * n], z[2 * n:]
        omega = np.append(x, r(t))                      # regressor [x; r]
        u = theta @ omega                               # control law u = theta_hat' omega
        sigma_e = (x - x_m) @ Pb0                       # sigma_e = e' P b0
        return np.concatenate([A_p @ x + b_p * b0 * u,  # plant
                               A_m @ x_m + b_m * b0 * r(t),  # reference model
                               -sign_b * (np.asarray(Gamma) @ omega) * sigma_e])  # adaptive law

    steps = int(round(t_final / dt))
    t = np.linspace(0.0, steps * dt, steps + 1)
    z = np.zeros((steps + 1, 3 * n + 1))
    z[0, :n] = x0
    for k in range(steps):
        h, tk = t[k + 1] - t[k], t[k]
        k1 = f(tk, z[k])
        k2 = f(tk + h / 2, z[k] + h / 2 * k1)
        k3 = f(tk + h / 2, z[k] + h / 2 * k2)
        k4 = f(tk + h, z[k] + h * k3)
        z[k + 1] = z[k] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return t, z
