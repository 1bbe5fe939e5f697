"""The closed loop written again from the lesson's equations with numpy and scipy only (no package kernel): the
tests' independent reference for the right-hand side with every option (the violations, sigma-modification,
measurement noise and the Nussbaum law)."""

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

import mrac_lesson


def companion(a):
    A = np.eye(len(a), k=1)
    A[-1] = -np.asarray(a, dtype=float)
    return A


def numpy_design(spec):
    P = solve_continuous_lyapunov(companion(spec.a_m).T, -spec.Q_matrix)
    theta_star = np.append((np.asarray(spec.a_p) - np.asarray(spec.a_m)) / spec.b_p, spec.b_m / spec.b_p)
    return P, theta_star


def numpy_N(kappa, name):
    return {"kappa^2 cos kappa": kappa ** 2 * np.cos(kappa), "kappa cos kappa": kappa * np.cos(kappa),
            "kappa^2": kappa ** 2}[name]


def numpy_rhs(z, r, d, spec, P):
    """The loop from the equations: the lesson's law or the Nussbaum law, the violations, noise on the reading."""
    return numpy_rhs_and_u(z, r, d, spec, P)[0]


def numpy_rhs_and_u(z, r, d, spec, P):
    """``(z_dot, u)``: :func:`numpy_rhs` and the controller's command ``u`` (before any saturation)."""
    n = spec.order
    b0 = np.eye(n)[:, -1]
    Gamma = spec.Gamma_matrix
    lag = spec.tau_a is not None
    x, x_m, theta = z[:n], z[n:2 * n], z[2 * n:3 * n + 1]
    nu = d if spec.noise is not None else 0.0
    dist = 0.0 if spec.noise is not None else d
    x_read = x + nu
    omega = np.append(x_read, r)
    sigma = (x_read - x_m) @ P @ b0
    v = theta @ omega
    law = spec.nussbaum
    if law is None:
        u, theta_dot = v, -spec.sign_b * Gamma @ omega * sigma
    else:
        gain = numpy_N(z[-1], law.function)
        if law.law == "regulation":
            u, theta_dot, kappa_dot = gain * x_read[0], np.zeros(n + 1), law.gamma * x_read[0] ** 2
        else:
            u, theta_dot, kappa_dot = gain * v, -Gamma @ omega * sigma, law.gamma * sigma * v
    theta_dot = theta_dot - (spec.sigma_mod or 0.0) * Gamma @ theta
    sat = u if spec.u_max is None else np.clip(u, -spec.u_max, spec.u_max)
    u_p = (z[3 * n + 1] if lag else sat) + dist
    parts = [companion(spec.a_p) @ x + spec.b_p * b0 * u_p, companion(spec.a_m) @ x_m + spec.b_m * b0 * r, theta_dot]
    if lag:
        parts.append([(sat - z[3 * n + 1]) / spec.tau_a])
    if law is not None:
        parts.append([kappa_dot])
    return np.concatenate(parts), u


def assert_rhs_matches_numpy(spec, *, draws: int, seed: int):
    """The package's right-hand side of ``spec`` and the ``u`` it returns equal :func:`numpy_rhs_and_u`'s at
    ``draws`` random states, commands and disturbances (to 1e-12 and 1e-13)."""
    from mrac_lesson.core.dynamics import closed_loop_rhs

    P, _ = numpy_design(spec)
    loop = mrac_lesson.ClosedLoop(spec)
    rng = np.random.default_rng(seed)
    for _ in range(draws):
        z = rng.normal(scale=2.0, size=spec.state_size)
        r, d = rng.normal(), rng.normal()
        dz = np.empty_like(z)
        u, _ = closed_loop_rhs(z, r, loop.params, dz, d)
        expected, u_ref = numpy_rhs_and_u(z, r, d, spec, P)
        assert u == pytest.approx(u_ref, rel=1e-13, abs=1e-13)
        np.testing.assert_allclose(dz, expected, rtol=1e-12, atol=1e-12)
