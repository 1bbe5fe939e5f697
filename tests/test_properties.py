"""Property tests of the proof (lesson sections 5-6) over random sign-definite systems of order 1-4.

The examples come from the hypothesis profile loaded in conftest.py (derandomized under CI).
"""


import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mrac_lesson
from mrac_lesson import flags
from conftest import cumulative_simpson, finite_difference_V_dot

T_FINAL = 3.0
DT = 0.001


@st.composite
def systems(draw):
    """A random loop: Hurwitz A_m from random poles (real, or complex pairs), any plant, b_p of either sign."""
    n = draw(st.integers(1, 4))
    pairs = draw(st.integers(0, n // 2))
    poles = [complex(-draw(st.floats(0.5, 4.0)), draw(st.floats(0.1, 3.0))) for _ in range(pairs)]
    poles = poles + [p.conjugate() for p in poles]
    poles += [-draw(st.floats(0.5, 4.0)) for _ in range(n - 2 * pairs)]
    model_poly = np.real(np.poly(poles))  # s^n + c_1 s^(n-1) + ... + c_n
    a_m = model_poly[1:][::-1]
    assert mrac_lesson.is_hurwitz(mrac_lesson.companion_matrix(a_m))
    a_p = draw(st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n))
    magnitude = draw(st.floats(0.2, 5.0))
    b_p = magnitude * draw(st.sampled_from([1.0, -1.0]))
    Gamma = draw(st.lists(st.floats(0.1, 10.0), min_size=n + 1, max_size=n + 1))
    x0 = draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n))
    b_m = draw(st.floats(0.5, 5.0))
    reference = draw(st.sampled_from(["step", "sine", "multisine"]))
    return dict(a_p=a_p, a_m=a_m, b_p=b_p, b_m=b_m, Gamma=Gamma, x0=x0, reference=reference)


# max_examples per test; everything else (derandomize under CI, ...) from the profile of conftest.py
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(systems())
def test_V_never_rises_and_V_dot_equals_dissipation(params):
    res = mrac_lesson.simulate(**params, sign_b=np.sign(params["b_p"]), t_final=T_FINAL, dt=DT)
    assert res.success, res.message
    assert not res.sign_mismatch
    scale = max(res.V[0], 1e-12)
    assert np.max(np.diff(res.V)) <= 1e-9 * scale
    assert np.all(res.V <= res.V[0] * (1 + 1e-9))
    np.testing.assert_allclose(res.V_dot, res.dissipation, rtol=1e-9, atol=1e-9 * scale)
    assert np.all(res.dissipation <= 0.0)


@SETTINGS
@given(systems())
def test_V_drop_equals_half_integral_of_eQe(params):
    """The energy identity V(0) - V(t) = 1/2 int_0^t e'Qe dt, at every other sample (not only the end)."""
    res = mrac_lesson.simulate(**params, sign_b=np.sign(params["b_p"]), t_final=T_FINAL, dt=DT)
    assert res.success, res.message
    dissipated = -cumulative_simpson(res.dissipation, res.t)  # 1/2 int e'Qe dt
    drop = res.V[0] - res.V[::2]
    np.testing.assert_allclose(drop, dissipated, rtol=0, atol=1e-6 * max(res.V[0], 1e-9))
    assert dissipated[-1] <= res.V[0] * (1 + 1e-9)


@SETTINGS
@given(systems())
def test_V_dot_is_the_derivative_of_V(params):
    """The chain-rule V_dot equals an independent finite difference of V within its O(h^2) error."""
    res = mrac_lesson.simulate(**params, sign_b=np.sign(params["b_p"]), t_final=T_FINAL, dt=DT)
    error, tolerance = finite_difference_V_dot(res.t, res.V, res.V_dot)
    assert np.all(error <= tolerance), np.max(error / tolerance)


@SETTINGS
@given(systems())
def test_reversed_sign_leaves_the_mixed_term_2_bp(params):
    res = mrac_lesson.simulate(**params, sign_b=-np.sign(params["b_p"]), t_final=1.0, dt=DT)
    assert res.sign_mismatch
    omega = np.column_stack([res.x, res.r])
    expected = 2.0 * params["b_p"] * res.sigma_e * np.einsum("ki,ki->k", res.theta_tilde, omega)
    np.testing.assert_allclose(res.mixed_term, expected, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(expected).max()))
    scale = np.abs(res.V_dot).max() + 1e-12
    np.testing.assert_allclose(res.V_dot, res.dissipation + res.mixed_term, rtol=1e-9, atol=1e-9 * scale)
    if res.t.size > 8:
        error, tolerance = finite_difference_V_dot(res.t, res.V, res.V_dot)
        assert np.all(error <= tolerance), np.max(error / tolerance)


def test_the_ci_profile_is_derandomized():
    """Under CI (CI set to anything but empty, 0, false, no or off) the examples are the same on every run; elsewhere they vary."""
    in_ci = flags.in_ci()
    assert settings.default.derandomize is in_ci
    assert SETTINGS.derandomize is in_ci and SETTINGS.max_examples == 40
    if in_ci:
        assert settings.default.deadline is None and settings.default.print_blob
