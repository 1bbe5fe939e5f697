"""A per-step numpy RK4 of the lesson's example: the speed baseline of ``bench.py``.

This is the straightforward way to write the loop in Python: numpy arrays,
one right-hand-side call per RK4 stage, a Python ``for`` loop over the
10,000 steps. It exists only to be timed against the compiled core; its
result is checked against the package's in ``tests/test_benchmark_baseline.py``
so that both compute the same trajectory.
"""

from __future__ import annotations

import numpy as np


def baseline_simulate(A_p, b_p, A_m, b_m, Pb0, gamma_diag, sign_b, z0, t_final=20.0, dt=0.002):
    """RK4 of the closed loop with a unit step, returning the (steps + 1, 3n + 1) history."""
    n = A_p.shape[0]
    b0 = np.zeros(n)
    b0[-1] = 1.0

    def f(t, z):
        x, xm, theta = z[:n], z[n:2 * n], z[2 * n:]
        r = 1.0 if t >= 0.0 else 0.0
        omega = np.append(x, r)
        u = theta @ omega
        sigma_e = (x - xm) @ Pb0
        return np.concatenate((A_p @ x + b_p * b0 * u, A_m @ xm + b_m * b0 * r,
                               -sign_b * gamma_diag * omega * sigma_e))

    steps = int(round(t_final / dt))
    t = np.linspace(0.0, steps * dt, steps + 1)
    hist = np.zeros((steps + 1, z0.size))
    hist[0] = z0
    for k in range(steps):
        z = hist[k]
        k1 = f(t[k], z)
        k2 = f(t[k] + 0.5 * dt, z + 0.5 * dt * k1)
        k3 = f(t[k] + 0.5 * dt, z + 0.5 * dt * k2)
        k4 = f(t[k] + dt, z + dt * k3)
        hist[k + 1] = z + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return hist
