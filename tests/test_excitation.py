"""mrac_lesson.topics.excitation: the step's plane, the count of pinned directions, sums of sines, the window integral."""

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson import excitation


@pytest.fixture(scope="module")
def runs():
    return {"step": ml.simulate(t_final=30),
            "1 sine": ml.simulate(reference=excitation.sum_of_sines(1), t_final=30),
            "2 sines": ml.simulate(reference=excitation.sum_of_sines(2), t_final=30)}


# -- steady_regressor and step_fit -----------------------------------------------------------------------------
def test_steady_regressor_at_dc_is_the_model_rest_state():
    assert np.allclose(excitation.steady_regressor(None, 0.0), [1.0, 0.0, 1.0])
    assert np.allclose(excitation.steady_regressor(ml.LESSON_EXAMPLE.replace(b_m=8.0)), [2.0, 0.0, 1.0])


def test_steady_regressor_at_a_frequency_solves_the_model_equation():
    f = 0.3
    v = excitation.steady_regressor(None, f)
    A_m = ml.companion_matrix([4.0, 4.0])
    assert np.allclose((2j * np.pi * f * np.eye(2) - A_m) @ v[:2], [0.0, 4.0]) and v[2] == 1.0
    assert abs(v[1] - 2j * np.pi * f * v[0]) < 1e-12          # x2 = d x1 / dt in steady state
    with pytest.raises(ml.MRACInputError):
        excitation.steady_regressor(None, -1.0)


def test_step_fit_of_the_lesson_is_theta_x1_plus_theta_r():
    fit = excitation.step_fit()
    assert np.array_equal(fit.normal, [1.0, 0.0, 1.0]) and list(fit.free) == [1]
    assert fit.offset == pytest.approx(-1.5 + 2.0)
    assert fit.residual(fit.theta_star) == pytest.approx(0.0, abs=1e-15)
    on = np.array([0.3, 7.0, fit.theta_r_on_plane([0.3, 7.0])])
    assert fit.residual(on) == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(ml.MRACInputError):
        fit.residual([1.0, 2.0])


def test_step_fit_offset_is_the_input_that_holds_the_plant_at_rest():
    spec = ml.LESSON_EXAMPLE.replace(a_p=(3.0, 0.5), b_p=-1.5, sign_b=-1.0, b_m=6.0)
    fit = excitation.step_fit(spec)
    x1_rest = 6.0 / 4.0
    assert fit.offset == pytest.approx(3.0 * x1_rest / -1.5)
    res = ml.simulate(spec, t_final=60)
    assert res.success and abs(fit.residual(res.final_theta)) < 1e-6
    assert np.linalg.norm(res.final_theta - res.theta_star) > 0.1   # on the plane, not at theta*


# -- excitation, pinned_count, frequencies_needed --------------------------------------------------------------
@pytest.mark.parametrize("k, constant, rank", [(0, False, 0), (0, True, 1), (1, False, 2), (1, True, 3),
                                               (2, False, 3), (3, True, 3)])
def test_rank_from_the_model_matches_the_counting_rule(k, constant, rank):
    freqs = excitation.sum_of_sines(3).frequencies[:k]
    found = excitation.excitation(None, freqs, constant=constant)
    assert found.rank == rank == excitation.pinned_count(k, 3, constant=constant)
    assert found.unpinned.shape == (3 - rank, 3)
    if found.unpinned.size and found.directions.size:
        assert np.max(np.abs(found.directions @ found.unpinned.T)) < 1e-9
    assert found.pins_all == (rank == 3)


def test_a_third_order_loop_needs_two_frequencies():
    spec = ml.LoopSpec(a_p=(1.0, 2.0, 1.5), b_p=1.0, a_m=(8.0, 12.0, 6.0), b_m=8.0)
    assert excitation.excitation(spec, [0.3]).rank == 2
    assert excitation.excitation(spec, [0.3, 0.9]).rank == 4 == excitation.pinned_count(2, 4)
    assert excitation.frequencies_needed(4) == 2 and excitation.frequencies_needed(5) == 3
    assert excitation.frequencies_needed(3, constant=True) == 1


@pytest.mark.parametrize("frequencies", [[0.3, 0.3], [0.0], [-0.2], ["x"]])
def test_excitation_rejects_bad_frequencies(frequencies):
    with pytest.raises(ml.MRACInputError) as info:
        excitation.excitation(None, frequencies)
    assert info.value.parameter == "frequencies"


@pytest.mark.parametrize("call", [lambda: excitation.pinned_count(-1, 3), lambda: excitation.pinned_count(1.5, 3),
                                  lambda: excitation.frequencies_needed(0), lambda: excitation.frequencies_needed(True)])
def test_counts_reject_non_integers(call):
    with pytest.raises(ml.MRACInputError):
        call()


# -- sum_of_sines ----------------------------------------------------------------------------------------------
def test_sum_of_sines_uses_odd_harmonics_and_shares_the_amplitude():
    r = excitation.sum_of_sines(3, base_frequency=0.2, amplitude=6.0)
    assert np.allclose(r.frequencies, [0.2, 0.6, 1.0]) and np.allclose(r.amplitudes, [2.0, 2.0, 2.0])
    t = np.linspace(0, 10, 2001)
    values = r(t)
    assert values.shape == t.shape and np.max(np.abs(values)) <= 6.0
    assert np.allclose(values, sum(2.0 * np.sin(2 * np.pi * f * t) for f in (0.2, 0.6, 1.0)))
    assert excitation.sum_of_sines(2, harmonics=[1, 2]).frequencies == (0.3, 0.6)


@pytest.mark.parametrize("kwargs, parameter", [(dict(q=0), "q"), (dict(q=1.5), "q"), (dict(q=2, amplitude=0.0), "amplitude"),
                                               (dict(q=2, base_frequency=-1.0), "base_frequency"),
                                               (dict(q=2, harmonics=[1, 1]), "harmonics")])
def test_sum_of_sines_rejects_bad_input(kwargs, parameter):
    with pytest.raises(ml.MRACInputError) as info:
        excitation.sum_of_sines(**kwargs)
    assert info.value.parameter == parameter


# -- along a run -----------------------------------------------------------------------------------------------
def test_parameter_error_norm_is_the_distance_to_theta_star(runs):
    res = runs["step"]
    norm = excitation.parameter_error_norm(res)
    assert norm.shape == res.t.shape
    assert np.allclose(norm, np.linalg.norm(res.theta - res.theta_star, axis=1))
    with pytest.raises(ml.MRACInputError):
        excitation.parameter_error_norm([1, 2, 3])


def test_two_sines_drive_the_estimate_to_theta_star_and_one_does_not(runs):
    final = {name: excitation.parameter_error_norm(res)[-1] for name, res in runs.items()}
    assert final["2 sines"] < 1e-2 < 0.5 < final["1 sine"] < final["step"]
    free = excitation.excitation(None, excitation.sum_of_sines(1).frequencies).unpinned[0]
    theta_tilde = runs["1 sine"].theta_tilde[-1]
    assert abs(free @ theta_tilde) / np.linalg.norm(theta_tilde) > 0.9999


def test_window_integral_has_a_zero_eigenvalue_per_free_direction(runs):
    zeros = {}
    for name, res in runs.items():
        ev = np.linalg.eigvalsh(excitation.excitation_gramian(res, 1 / 0.3))
        zeros[name] = int(np.sum(np.abs(ev) < 1e-12 * ev[-1]))
    assert zeros == {"step": 2, "1 sine": 1, "2 sines": 0}
    with pytest.raises(ml.MRACInputError):
        excitation.excitation_gramian(runs["step"], 100.0)
    with pytest.raises(ml.MRACInputError):
        excitation.excitation_gramian("run", 1.0)


def test_excitation_sliders_rerun_with_the_number_of_frequencies():
    sliders = excitation.excitation_sliders(t_final=20.0)
    assert sliders.status_line.startswith("q = 1") and sliders.image.value
    sliders.controls["q"].value = 2
    assert sliders.status_line.startswith("q = 2")
    first = float(sliders.status_line.rsplit("= ", 1)[1])
    sliders.controls["q"].value = 1
    assert float(sliders.status_line.rsplit("= ", 1)[1]) > 10 * first
    assert all(c.style.description_width == "initial" for c in sliders.controls.values()), (
        "the sliders' labels are shown in full, not cut to the default width")


# -- bounded counts ----------------------------------------------------------------------------------------------
def test_too_many_frequencies_are_refused_up_front_naming_the_parameter():
    """A command of a million frequencies is refused before any regressor is computed."""
    many = np.arange(1, excitation.MAX_FREQUENCIES + 2) * 0.1
    with pytest.raises(ml.MRACInputError) as info:
        excitation.excitation(None, many)
    assert info.value.parameter == "frequencies" and "at most" in str(info.value)
    with pytest.raises(ml.MRACInputError) as info:
        excitation.excitation(None, np.linspace(0.1, 10.0, 10**6))
    assert info.value.parameter == "frequencies"
    assert excitation.excitation(None, many[:-1]).pins_all          # the largest count allowed still works
    for q in (excitation.MAX_FREQUENCIES + 1, 10**9, np.int64(10**12)):
        with pytest.raises(ml.MRACInputError) as info:
            excitation.sum_of_sines(q)
        assert info.value.parameter == "q" and "at most" in str(info.value)
    assert len(excitation.sum_of_sines(excitation.MAX_FREQUENCIES).frequencies) == excitation.MAX_FREQUENCIES
