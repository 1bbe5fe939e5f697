"""Property tests of the proof (lesson sections 5-6) over random sign-definite systems of order 1-4."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson

import mrac_lesson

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
    model_a = model_poly[1:][::-1]
    assert mrac_lesson.is_hurwitz(mrac_lesson.companion_matrix(model_a))
    plant_a = draw(st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n))
    magnitude = draw(st.floats(0.2, 5.0))
    bp = magnitude * draw(st.sampled_from([1.0, -1.0]))
    gamma = draw(st.lists(st.floats(0.1, 10.0), min_size=n + 1, max_size=n + 1))
    x0 = draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n))
    bm = draw(st.floats(0.5, 5.0))
    reference = draw(st.sampled_from(["step", "sine", "multisine"]))
    return dict(plant_a=plant_a, model_a=model_a, bp=bp, bm=bm, gamma=gamma, x0=x0, reference=reference)


SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(systems())
def test_V_never_rises_and_V_dot_equals_dissipation(params):
    res = mrac_lesson.simulate(**params, sign=np.sign(params["bp"]), t_final=T_FINAL, dt=DT)
    assert res.success
    scale = max(res.V[0], 1e-12)
    assert np.max(np.diff(res.V)) <= 1e-9 * scale
    assert np.all(res.V <= res.V[0] * (1 + 1e-9))
    np.testing.assert_allclose(res.V_dot, res.dissipation, rtol=1e-9, atol=1e-9 * scale)
    assert np.max(np.abs(res.mixed_term)) == 0.0
    assert np.all(res.dissipation <= 0.0)


@SETTINGS
@given(systems())
def test_V_drop_equals_half_integral_of_eQe(params):
    res = mrac_lesson.simulate(**params, sign=np.sign(params["bp"]), t_final=T_FINAL, dt=DT)
    integral = simpson(-2.0 * res.dissipation, x=res.t)  # int e^T Q e dt
    drop = res.V[0] - res.V[-1]
    assert abs(drop - 0.5 * integral) <= 1e-6 * max(res.V[0], 1e-9)
    assert integral <= 2.0 * res.V[0] * (1 + 1e-9)


@SETTINGS
@given(systems())
def test_reversed_sign_leaves_the_mixed_term_2_bp(params):
    res = mrac_lesson.simulate(**params, sign=-np.sign(params["bp"]), t_final=1.0, dt=DT)
    assert res.sign_mismatch
    omega = np.column_stack([res.x, res.r])
    expected = 2.0 * params["bp"] * res.sigma_e * np.einsum("ki,ki->k", res.theta_tilde, omega)
    np.testing.assert_allclose(res.mixed_term, expected, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(expected).max()))
    scale = np.abs(res.V_dot).max() + 1e-12
    np.testing.assert_allclose(res.V_dot, res.dissipation + res.mixed_term, rtol=1e-9, atol=1e-9 * scale)
