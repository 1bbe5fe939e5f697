"""The plain numpy loop (mrac_lesson.environments.plain_loop) is an independent implementation: the compiled core must equal it.

``plain_mrac_rk4`` is written from the equations with no compiled code and no shared helper; here it is fed
matrices computed independently as well (``P`` from scipy's Lyapunov solver, the command as a plain
function), so that an error in the package's right-hand side, its design step or its sampling of ``r(t)``
shows up as a difference.
"""

import numpy as np
import pytest
from scipy import linalg

import mrac_lesson
from mrac_lesson import LESSON_EXAMPLE
from mrac_lesson.environments.plain_loop import plain_mrac_rk4
from conftest import LESSON_DT, LESSON_FINAL_ERROR_NORM, LESSON_P, LESSON_T_FINAL

TOL = 1e-12


def companion(a):
    n = len(a)
    A = np.eye(n, k=1)
    A[-1] = -np.asarray(a, dtype=float)
    return A


def independent_P(a_m, Q):
    """``A_m^T P + P A_m = -Q`` by scipy (which solves ``A X + X A^H = Q``), not by the package."""
    P = linalg.solve_continuous_lyapunov(companion(a_m).T, -np.asarray(Q, dtype=float))
    return 0.5 * (P + P.T)


def plain_run(spec, r, Gamma, Q):
    return plain_mrac_rk4(spec.a_p, spec.b_p, spec.a_m, spec.b_m, spec.sign_b, Gamma, independent_P(spec.a_m, Q),
                          spec.initial_state()[:spec.order], r, t_final=spec.t_final, dt=spec.dt)


def assert_same_trajectory(res, t, z):
    assert res.success, res.message
    assert z.shape == res.z.shape
    np.testing.assert_allclose(res.t, t, rtol=0, atol=1e-12)
    scale = max(1.0, float(np.max(np.abs(z))))
    assert np.max(np.abs(res.z - z)) <= TOL * scale


def test_plain_loop_equals_the_core_on_the_lesson_example(lesson_run):
    assert lesson_run.spec == LESSON_EXAMPLE
    t, z = plain_mrac_rk4((1.0, 1.2), 2.0, (4.0, 4.0), 4.0, 1.0, np.diag([8.0, 8.0, 5.0]), LESSON_P, (0.7, -0.4),
                          lambda t: 1.0, t_final=LESSON_T_FINAL, dt=LESSON_DT)
    assert_same_trajectory(lesson_run, t, z)
    # the oracle prints the lesson's number by itself
    assert f"{np.linalg.norm(z[-1, :2] - z[-1, 2:4]):.6e}" == LESSON_FINAL_ERROR_NORM


def test_plain_loop_equals_the_core_with_full_gamma_non_identity_q_and_a_sine():
    Gamma = np.array([[8.0, 1.5, -0.5], [1.5, 6.0, 0.7], [-0.5, 0.7, 5.0]])
    Q = np.array([[2.0, 0.3], [0.3, 0.5]])
    amplitude, frequency = 1.3, 0.4
    spec = LESSON_EXAMPLE.replace(Gamma=Gamma, Q=Q, reference="sine", ref_amplitude=amplitude,
                                  ref_frequency=frequency, x0=(-0.2, 0.9), t_final=10.0)
    assert np.count_nonzero(spec.Gamma_matrix - np.diag(np.diag(spec.Gamma_matrix))) > 0
    res = mrac_lesson.simulate(spec)
    t, z = plain_run(spec, lambda t: amplitude * np.sin(2.0 * np.pi * frequency * t), Gamma, Q)
    assert_same_trajectory(res, t, z)
    # and the package's P is the independent one
    np.testing.assert_allclose(res.P, independent_P(spec.a_m, Q), rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("changes, r", [
    (dict(a_p=(2.0, -1.0, 0.5), a_m=(6.0, 11.0, 6.0), b_m=6.0, b_p=-1.5, sign_b=-1.0, Gamma=[5, 4, 3, 2],
          Q=[1.0, 2.0, 3.0], t_final=8.0), lambda t: 1.0),
    (dict(a_p=(0.5,), a_m=(3.0,), b_m=3.0, b_p=0.7, reference=lambda t: np.cos(t) + 0.5, ref_amplitude=2.0,
          dt=0.005, t_final=15.0), lambda t: 2.0 * (np.cos(t) + 0.5)),
])
def test_plain_loop_equals_the_core_for_other_orders(changes, r):
    spec = LESSON_EXAMPLE.replace(**changes)
    res = mrac_lesson.simulate(spec)
    t, z = plain_run(spec, r, spec.Gamma_matrix, spec.Q_matrix)
    assert_same_trajectory(res, t, z)
