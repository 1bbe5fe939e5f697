"""Bad input: a clear error naming the parameter, through the API and the command line."""

import subprocess
import sys

import numpy as np
import pytest

import mrac_lesson
from mrac_lesson import MRACInputError
from mrac_lesson.cli import main

# (keyword arguments of simulate, equivalent command line, parameter the message must name)
BAD_INPUTS = [
    ({"sign_b": 0}, ["--sign-b", "0"], "sign_b"),
    ({"sign_b": 2}, ["--sign-b", "2"], "sign_b"),
    ({"sign_b": "plus"}, ["--sign-b", "plus"], "sign_b"),
    ({"b_p": 0.0}, ["--b-p", "0"], "b_p"),
    ({"b_p": np.nan}, ["--b-p", "nan"], "b_p"),
    ({"b_p": np.inf}, ["--b-p", "inf"], "b_p"),
    ({"dt": 0.0}, ["--dt", "0"], "dt"),
    ({"dt": -0.01}, ["--dt", "-0.01"], "dt"),
    ({"dt": 30.0}, ["--dt", "30"], "dt"),
    ({"t_final": 0.0}, ["--t-final", "0"], "t_final"),
    ({"t_final": -5.0}, ["--t-final", "-5"], "t_final"),
    ({"Gamma": [8, 8]}, ["--Gamma", "8", "8"], "Gamma"),
    ({"Gamma": [8, 8, 5, 1]}, ["--Gamma", "8", "8", "5", "1"], "Gamma"),
    ({"Gamma": [8, -8, 5]}, ["--Gamma", "8", "-8", "5"], "Gamma"),
    ({"Gamma": [8, np.inf, 5]}, ["--Gamma", "8", "inf", "5"], "Gamma"),
    ({"Gamma": [[8, 1, 0], [1, 8, 0], [0, 0, -5]]}, ["--Gamma", "8", "1", "0", "1", "8", "0", "0", "0", "-5"],
     "Gamma"),
    ({"Q": [1, -1]}, ["--Q", "1", "-1"], "Q"),
    ({"a_m": [1, -1]}, ["--a-m", "1", "-1"], "a_m"),
    ({"a_m": [-4, 4]}, ["--a-m", "-4", "4"], "a_m"),
    ({"a_p": [1, 2, 3]}, ["--a-p", "1", "2", "3"], "a_p"),
    ({"a_m": [6, 11, 6]}, ["--a-m", "6", "11", "6"], "a_m"),
    ({"a_p": [1, np.nan]}, ["--a-p", "1", "nan"], "a_p"),
    ({"x0": [1.0]}, ["--x0", "1"], "x0"),
    ({"x0": [np.nan, 0.0]}, ["--x0", "nan", "0"], "x0"),
    ({"x0": [2e10, 0.0]}, ["--x0", "2e10", "0"], "x0"),
    ({"xm0": [np.inf, 0.0]}, ["--xm0", "inf", "0"], "xm0"),
    ({"theta0": [1.0, 2.0]}, ["--theta0", "1", "2"], "theta0"),
    ({"solver": "euler"}, ["--solver", "euler"], "solver"),
    ({"reference": "ramp"}, ["--reference", "ramp"], "reference"),
    ({"reference": "sine", "ref_frequency": 0.0}, ["--reference", "sine", "--ref-frequency", "0"], "ref_frequency"),
    ({"ref_amplitude": np.nan}, ["--ref-amplitude", "nan"], "ref_amplitude"),
    ({"b_m": np.nan}, ["--b-m", "nan"], "b_m"),
    ({"bound": 0.0}, ["--bound", "0"], "bound"),
    ({"bound": -1.0}, ["--bound", "-1"], "bound"),
]


@pytest.mark.parametrize("kwargs, argv, parameter", BAD_INPUTS)
def test_api_names_the_parameter(kwargs, argv, parameter):
    with pytest.raises(MRACInputError) as info:
        mrac_lesson.simulate(**kwargs)
    assert info.value.parameter == parameter
    assert f"'{parameter}'" in str(info.value)


@pytest.mark.parametrize("kwargs, argv, parameter", BAD_INPUTS)
def test_cli_exit_2_one_line_naming_the_parameter(kwargs, argv, parameter, tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        code = main(argv + ["--csv", str(tmp_path / "r.csv"), "--no-plots"])
        raise SystemExit(code)
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "Traceback" not in err
    flag = parameter.replace("_", "-")
    assert f"'{parameter}'" in err or f"--{flag}" in err


def test_unknown_keyword_is_named():
    with pytest.raises(MRACInputError, match="'gama'.*did you mean 'Gamma'") as info:
        mrac_lesson.simulate(gama=[1, 1, 1])
    assert info.value.parameter == "gama"


@pytest.mark.parametrize("old, new", [("bp", "b_p"), ("bm", "b_m"), ("plant_a", "a_p"), ("model_a", "a_m"),
                                      ("sign", "sign_b"), ("gamma", "Gamma")])
def test_old_names_are_gone_and_point_to_the_new_ones(old, new):
    with pytest.raises(MRACInputError) as info:
        mrac_lesson.simulate(**{old: 1.0})
    assert info.value.parameter == old
    if old in ("bp", "bm", "gamma"):  # the same letters: always suggested
        assert f"did you mean '{new}'" in str(info.value)


def test_q_and_gamma_matrices_are_checked():
    with pytest.raises(MRACInputError, match="'Q'.*symmetric"):
        mrac_lesson.simulate(Q=[[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(MRACInputError, match="'Q'.*positive definite"):
        mrac_lesson.simulate(Q=[[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(MRACInputError, match="'Gamma'.*positive definite"):
        mrac_lesson.simulate(Gamma=np.diag([1.0, 1.0, -1.0]) + 0.0)
    with pytest.raises(MRACInputError, match="'Gamma'.*symmetric"):
        mrac_lesson.simulate(Gamma=[[8, 1, 0], [0, 8, 0], [0, 0, 5]])
    res = mrac_lesson.simulate(Gamma=[[8, 1, 0], [1, 8, 0], [0, 0, 5]], Q=np.diag([2.0, 1.0]), t_final=2.0)
    assert res.success
    np.testing.assert_array_equal(res.loop.Gamma, [[8, 1, 0], [1, 8, 0], [0, 0, 5]])
    np.testing.assert_array_equal(res.loop.Q, np.diag([2.0, 1.0]))
    np.testing.assert_allclose(res.V_dot, res.dissipation, atol=1e-10)


@pytest.mark.parametrize("name, value, matrix", [
    ("Gamma", 4.0, 4.0 * np.eye(3)), ("Gamma", [1.0, 2.0, 3.0], np.diag([1.0, 2.0, 3.0])),
    ("Q", 2.0, 2.0 * np.eye(2)), ("Q", [1.0, 3.0], np.diag([1.0, 3.0])),
])
def test_gain_matrices_accept_a_scalar_a_diagonal_or_a_matrix(name, value, matrix):
    spec = mrac_lesson.LESSON_EXAMPLE.replace(**{name: value})
    np.testing.assert_array_equal(getattr(spec, f"{name}_matrix"), matrix)
    assert spec == mrac_lesson.LESSON_EXAMPLE.replace(**{name: matrix})


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
def test_non_finite_reference_is_rejected(solver):
    with pytest.raises(MRACInputError, match="'reference'.*not finite at t = 1.00"):
        mrac_lesson.simulate(reference=lambda t: np.where(t > 1.001, np.nan, 1.0), solver=solver)


def test_module_entry_point_has_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mrac_lesson", "--sign-b", "0"], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 2
    err = proc.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("mrac_lesson: error: parameter 'sign_b': must be +1 or -1, got ")
    assert not list(tmp_path.iterdir())  # nothing written
