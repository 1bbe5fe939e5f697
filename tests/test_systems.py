"""Lesson section 2: high-frequency gain, relative degree, canonical form, sign-definite sets."""

import numpy as np
import pytest

from mrac_lesson import (CanonicalPlant, MatchingError, MRACInputError, ReferenceModel, SignDefiniteSet,
                         canonical_realization, high_frequency_gain, input_vector, is_hurwitz, lyapunov_matrix,
                         matching_parameters, relative_degree)
from mrac_lesson.core.design import require_hurwitz
from mrac_lesson.core.systems import companion_matrix


@pytest.mark.parametrize("num, den, rho, k_p", [
    ([2.0], [1.0, 1.2, 1.0], 2, 2.0),
    ([3.0, 1.0], [2.0, 5.0, 1.0], 1, 1.5),
    ([-1.0, 0.5, 2.0], [4.0, 1.0, 1.0, 1.0], 1, -0.25),
    ([5.0, 1.0], [1.0, 2.0], 0, 5.0),
    ([0.0, 0.0, -6.0], [2.0, 0.0, 0.0, 1.0], 3, -3.0),
])
def test_gain_and_relative_degree(num, den, rho, k_p):
    assert relative_degree(num, den) == rho
    assert high_frequency_gain(num, den) == pytest.approx(k_p)
    s = 1e6  # the definition: s^rho G(s) as s grows
    G = np.polyval(num, s) / np.polyval(den, s)
    assert s ** rho * G == pytest.approx(k_p, rel=1e-5)


def test_improper_and_zero_are_rejected():
    with pytest.raises(MRACInputError, match="improper"):
        relative_degree([1.0, 0.0, 0.0], [1.0, 1.0])
    with pytest.raises(MRACInputError, match="'num'"):
        high_frequency_gain([0.0], [1.0, 1.0])


def test_canonical_realization_gain_is_k_p():
    a, b = canonical_realization([6.0], [3.0, 3.6, 3.0])
    np.testing.assert_allclose(a, [1.0, 1.2])
    assert b == pytest.approx(2.0) == high_frequency_gain([6.0], [3.0, 3.6, 3.0])
    A = companion_matrix(a)
    # transfer function of (A, b b0, e1^T) at s = 1j
    s = 1j
    G = np.linalg.solve(s * np.eye(2) - A, np.array([0.0, b]))[0]
    assert G == pytest.approx(6.0 / (3.0 * s ** 2 + 3.6 * s + 3.0))


def test_sign_definite_sets():
    B_plus = SignDefiniteSet(0.5, 4.0)
    B_minus = SignDefiniteSet(-4.0, -0.5)
    assert B_plus.sign_b == 1.0 and B_minus.sign_b == -1.0
    assert 2.0 in B_plus and -2.0 not in B_plus and -2.0 in B_minus
    with pytest.raises(MRACInputError, match="contains 0"):
        SignDefiniteSet(-1.0, 2.0)
    with pytest.raises(MRACInputError, match="contains 0"):
        SignDefiniteSet(0.0, 2.0)
    with pytest.raises(MRACInputError, match="b_lo"):
        SignDefiniteSet(3.0, 2.0)


def test_matching_fails_clearly_when_it_cannot_hold():
    A_m = companion_matrix([4, 4])
    with pytest.raises(MatchingError, match="first n-1 rows"):
        matching_parameters([[0.0, 2.0], [-1.0, -1.2]], 2.0, A_m, 4.0)
    with pytest.raises(MRACInputError, match="'b_p'.*nonzero") as info:
        matching_parameters(companion_matrix([1, 1.2]), 0.0, A_m, 4.0)
    assert info.value.parameter == "b_p"
    with pytest.raises(MatchingError, match="same order"):
        matching_parameters(companion_matrix([1, 1.2, 1]), 1.0, A_m, 4.0)


@pytest.mark.parametrize("a, am, bp, bm", [([1, 1.2], [4, 4], 2, 4), ([2.0], [3.0], -0.5, 1.0),
                                           ([1, 2, 3], [6, 11, 6], 3.0, 6.0)])
def test_problem_1_closed_form(a, am, bp, bm):
    theta = matching_parameters(companion_matrix(a), bp, companion_matrix(am), bm)
    np.testing.assert_allclose(theta[:-1], (np.array(a) - np.array(am)) / bp)
    assert theta[-1] == pytest.approx(bm / bp)


def test_matching_parameters_of_a_stack_of_plants():
    a = np.array([[1.0, 1.2], [2.0, -0.5], [0.0, 3.0]])
    b_p = np.array([2.0, -1.0, 0.5])
    A_p = np.stack([companion_matrix(row) for row in a])
    theta = matching_parameters(A_p, b_p, companion_matrix([4, 4]), 4.0)
    assert theta.shape == (3, 3)
    for j in range(3):
        np.testing.assert_allclose(theta[j], matching_parameters(A_p[j], b_p[j], companion_matrix([4, 4]), 4.0))


def test_hurwitz_checks_and_the_lyapunov_matrix():
    assert is_hurwitz(companion_matrix([4, 4])) and not is_hurwitz(companion_matrix([1, -1]))
    with pytest.raises(MRACInputError, match="'A_m'.*not Hurwitz"):
        require_hurwitz(companion_matrix([-4, 4]), "A_m")
    with pytest.raises(MRACInputError, match="not Hurwitz"):
        lyapunov_matrix(companion_matrix([1, -1]))
    A_m = companion_matrix([6, 11, 6])
    Q = np.diag([1.0, 2.0, 3.0])
    P = lyapunov_matrix(A_m, Q)
    np.testing.assert_allclose(A_m.T @ P + P @ A_m, -Q, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(P) > 0) and np.array_equal(P, P.T)


def test_plant_and_model_objects():
    plant = CanonicalPlant((1.0, 1.2), -2.0)
    np.testing.assert_array_equal(plant.A_p, [[0.0, 1.0], [-1.0, -1.2]])
    assert plant.order == 2 and plant.sgn_b_p == -1.0 and CanonicalPlant((1.0, 1.2), 2.0).sgn_b_p == 1.0
    with pytest.raises(MRACInputError, match="'b_p'"):
        CanonicalPlant((1.0, 1.2), 0.0)
    model = ReferenceModel((4.0, 4.0), 4.0)
    np.testing.assert_array_equal(model.A_m, [[0.0, 1.0], [-4.0, -4.0]])
    with pytest.raises(MRACInputError, match="'a_m'.*not Hurwitz"):
        ReferenceModel((-4.0, 4.0), 4.0)
    np.testing.assert_array_equal(input_vector(3), [0.0, 0.0, 1.0])
    with pytest.raises(MRACInputError, match="'n'"):
        input_vector(0)
