"""The loop wired from blocks with python-control (mrac_lesson/environments/block_diagram.py) and its figure
(mrac_lesson.widgets.diagram.draw_block_wiring): the Lyapunov sign convention, the wiring by signal name, b_p in the plant
only, the diagram's right-hand side and its runs against the compiled core."""

import warnings

import control as ct
import numpy as np
import pytest
from matplotlib.figure import Figure
from scipy import linalg

import mrac_lesson as ml
from mrac_lesson import block_diagram as bd
from mrac_lesson.environments.cross_check import compiled_rhs
from mrac_lesson.widgets.diagram import WIRING_BLOCKS, WIRING_SIGNALS, draw_block_wiring
from conftest import LESSON_FINAL_ERROR_NORM, LESSON_P

A_M = np.array([[0.0, 1.0], [-4.0, -4.0]])


def test_ct_lyap_and_scipy_use_different_conventions_and_both_give_the_lessons_P():
    # python-control: A X + X A^T + Q = 0;  scipy: a X + X a^T = q
    P_ct = ct.lyap(A_M.T, np.eye(2))
    P_scipy = linalg.solve_continuous_lyapunov(A_M.T, -np.eye(2))
    np.testing.assert_allclose(P_ct, LESSON_P, atol=1e-14)
    np.testing.assert_allclose(P_scipy, LESSON_P, atol=1e-14)
    np.testing.assert_allclose(bd.lyapunov_P(A_M, np.eye(2)), LESSON_P, atol=1e-14)
    # the tempting calls give other matrices
    tempting = ct.lyap(A_M, np.eye(2))
    assert not np.allclose(tempting, LESSON_P, atol=1e-3), "ct.lyap(A_m, Q) solves the transposed equation"
    np.testing.assert_allclose(ct.lyap(A_M.T, -np.eye(2)), -LESSON_P, atol=1e-14)
    np.testing.assert_allclose(linalg.solve_continuous_lyapunov(A_M.T, np.eye(2)), -LESSON_P, atol=1e-14)
    X = ct.lyap(A_M, np.eye(2))
    np.testing.assert_allclose(A_M @ X + X @ A_M.T + np.eye(2), 0, atol=1e-13)


def test_the_blocks_are_joined_by_the_lessons_signal_names():
    blocks = bd.loop_blocks()
    assert tuple(b.name for b in blocks.as_list()) == bd.BLOCKS
    base = lambda label: label.split("[")[0]
    outputs = {base(s) for b in blocks.as_list() for s in b.output_labels}
    inputs = {base(s) for b in blocks.as_list() for s in b.input_labels}
    assert outputs == set(bd.SIGNALS) - {"r"} and inputs == set(bd.SIGNALS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an input left unconnected, or an unused output, warns
        # (python-control itself sets array shapes, which numpy 2.5 deprecates: not a wiring fault)
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        system = bd.loop_system()
    assert system.input_labels == ["r"]
    assert system.state_labels == (["plant_x[0]", "plant_x[1]", "reference_model_x_m[0]", "reference_model_x_m[1]"]
                                   + [f"adaptive_law_theta_hat[{i}]" for i in range(3)])
    assert system.output_labels == ["x[0]", "x[1]", "x_m[0]", "x_m[1]", "e[0]", "e[1]", "u",
                                    "theta_hat[0]", "theta_hat[1]", "theta_hat[2]"]
    assert blocks.adaptive_law.nstates == 3 and blocks.controller.nstates == 0
    assert isinstance(blocks.plant, ct.StateSpace) and isinstance(blocks.adaptive_law, ct.NonlinearIOSystem)


def test_b_p_lives_in_the_plant_block_only():
    same_sign, other = bd.loop_blocks(ml.LESSON_EXAMPLE), bd.loop_blocks(ml.LESSON_EXAMPLE.replace(b_p=3.0))
    rng = np.random.default_rng(0)
    theta, law_inputs, control_inputs = rng.standard_normal(3), rng.standard_normal(5), rng.standard_normal(6)
    law = lambda b: b.adaptive_law.dynamics(0.0, theta, law_inputs)       # inputs r, x, e
    control = lambda b: b.controller.output(0.0, [], control_inputs)      # inputs r, x, theta_hat
    np.testing.assert_array_equal(law(same_sign), law(other))
    np.testing.assert_array_equal(control(same_sign), control(other))
    assert not np.allclose(same_sign.plant.B, other.plant.B)


@pytest.mark.parametrize("changes", [{}, dict(sign_b=-1.0), dict(a_p=(-1.0, 2.0, 1.0), b_p=-1.5, sign_b=-1.0,
                                                                  a_m=(6.0, 11.0, 6.0), b_m=6.0, Gamma=[3, 4, 5, 6])])
def test_the_wired_loop_has_the_compiled_right_hand_side(changes):
    spec = ml.LESSON_EXAMPLE.replace(**changes)
    system = bd.loop_system(spec)
    loop = ml.ClosedLoop(spec)
    rng = np.random.default_rng(3)
    z = 2 * rng.standard_normal((40, 3 * spec.order + 1))
    r = rng.uniform(-2, 2, 40)
    core = compiled_rhs(loop, z, r)   # the one wrapper around the compiled right-hand side
    wired = np.array([system.dynamics(0.0, zk, [rk]) for zk, rk in zip(z, r)])
    assert np.max(np.abs(wired - core)) <= 1e-12 * max(1.0, np.abs(core).max())


@pytest.fixture(scope="module")
def example_runs():
    spec = ml.LESSON_EXAMPLE.replace(t_final=8.0)
    return bd.simulate_block_diagram(spec), ml.simulate(spec)


def test_the_wired_loop_runs_like_the_compiled_core(example_runs):
    run, res = example_runs
    assert run.success, run.message
    assert run.method == "DOP853" and run.rtol == 1e-10 and run.atol == 1e-12
    np.testing.assert_allclose(run.t, res.t, atol=1e-12)
    assert np.max(np.abs(run.z - res.z)) <= 1e-6
    # the diagram's own output signals are the loop's
    np.testing.assert_allclose(run.e, run.signals["x"] - run.signals["x_m"], atol=1e-14)
    np.testing.assert_allclose(run.signals["theta_hat"], run.z[:, 4:], atol=0)
    np.testing.assert_allclose(run.signals["u"], res.u, atol=1e-6)


def test_the_full_example_prints_the_lessons_number():
    run = bd.simulate_block_diagram()
    assert f"{np.linalg.norm(run.e[-1]):.6e}" == LESSON_FINAL_ERROR_NORM


def test_a_miswired_junction_is_the_wrong_sign_loop_and_flipping_s_b_repairs_it():
    spec = ml.LESSON_EXAMPLE.replace(t_final=1.3)
    wrong = bd.simulate_block_diagram(spec, error_inputs=("x_m", "-x"))
    wrong_sign = ml.simulate(spec.replace(sign_b=-1.0))
    assert np.max(np.abs(wrong.z - wrong_sign.z)) <= 1e-6 * np.abs(wrong_sign.z).max()
    repaired = bd.simulate_block_diagram(spec.replace(sign_b=-1.0), error_inputs=("x_m", "-x"))
    right = ml.simulate(spec)
    assert np.max(np.abs(repaired.z - right.z)) <= 1e-6
    np.testing.assert_allclose(repaired.e, -right.e, atol=1e-6)


def test_bad_input_names_the_parameter():
    with pytest.raises(ml.MRACInputError) as info:
        bd.loop_blocks(error_inputs="x-x_m")
    assert info.value.parameter == "error_inputs"
    with pytest.raises(ml.MRACInputError) as info:
        bd.loop_system("the example")
    assert info.value.parameter == "spec"
    with pytest.raises(ml.MRACInputError) as info:
        bd.simulate_block_diagram(b_q=2.0)
    assert info.value.parameter == "b_q"


# --- the figure -------------------------------------------------------------------------------------------------

def test_the_figure_draws_the_blocks_and_signals_of_the_wiring():
    ax = Figure(figsize=(10, 6)).add_subplot()
    wiring = draw_block_wiring(ax)
    assert WIRING_BLOCKS == bd.BLOCKS and WIRING_SIGNALS == bd.SIGNALS
    assert set(wiring.blocks) == set(bd.BLOCKS) == set(wiring.block_text)
    assert set(wiring.signals) == set(bd.SIGNALS) == set(wiring.signal_labels)
    for name, patch in wiring.blocks.items():
        assert patch in ax.patches and wiring.block_text[name] in ax.texts, name
    texts = {name: t.get_text().replace("_\n", "_") for name, t in wiring.block_text.items()}  # a name wrapped
    assert [name for name, text in texts.items() if "b_p" in text] == ["plant"]
    assert "ct.ss" in texts["plant"] and "ct.nlsys" in texts["adaptive_law"] and "summing_junction" in texts["error"]


def test_every_arrow_of_the_figure_is_a_connection_of_the_wiring():
    wiring = draw_block_wiring(Figure().add_subplot())
    blocks = bd.loop_blocks()
    base = lambda label: label.split("[")[0]
    for block in blocks.as_list():
        drawn_in = {s for s, into in wiring.destinations.items() if block.name in into}
        assert drawn_in == {base(s) for s in block.input_labels}, block.name
        drawn_out = {s for s, source in wiring.sources.items() if source == block.name}
        assert drawn_out == {base(s) for s in block.output_labels}, block.name
    assert wiring.sources["r"] == "input"
