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
    ({"sign": 0}, ["--sign", "0"], "sign"),
    ({"sign": 2}, ["--sign", "2"], "sign"),
    ({"sign": "plus"}, ["--sign", "plus"], "sign"),
    ({"bp": 0.0}, ["--bp", "0"], "bp"),
    ({"bp": np.nan}, ["--bp", "nan"], "bp"),
    ({"bp": np.inf}, ["--bp", "inf"], "bp"),
    ({"dt": 0.0}, ["--dt", "0"], "dt"),
    ({"dt": -0.01}, ["--dt", "-0.01"], "dt"),
    ({"dt": 30.0}, ["--dt", "30"], "dt"),
    ({"t_final": 0.0}, ["--t-final", "0"], "t_final"),
    ({"t_final": -5.0}, ["--t-final", "-5"], "t_final"),
    ({"gamma": [8, 8]}, ["--gamma", "8", "8"], "gamma"),
    ({"gamma": [8, 8, 5, 1]}, ["--gamma", "8", "8", "5", "1"], "gamma"),
    ({"gamma": [8, -8, 5]}, ["--gamma", "8", "-8", "5"], "gamma"),
    ({"gamma": [8, np.inf, 5]}, ["--gamma", "8", "inf", "5"], "gamma"),
    ({"model_a": [1, -1]}, ["--model-a", "1", "-1"], "model_a"),
    ({"model_a": [-4, 4]}, ["--model-a", "-4", "4"], "model_a"),
    ({"plant_a": [1, 2, 3]}, ["--plant-a", "1", "2", "3"], "model_a"),
    ({"x0": [1.0]}, ["--x0", "1"], "x0"),
    ({"x0": [np.nan, 0.0]}, ["--x0", "nan", "0"], "x0"),
    ({"solver": "euler"}, ["--solver", "euler"], "solver"),
    ({"reference": "ramp"}, ["--reference", "ramp"], "reference"),
    ({"reference": "sine", "ref_frequency": 0.0}, ["--reference", "sine", "--ref-frequency", "0"], "ref_frequency"),
    ({"bm": np.nan}, ["--bm", "nan"], "bm"),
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
    with pytest.raises(MRACInputError, match="'gama'"):
        mrac_lesson.simulate(gama=[1, 1, 1])


def test_q_and_gamma_matrices_are_checked():
    with pytest.raises(MRACInputError, match="'Q'.*symmetric"):
        mrac_lesson.simulate(Q=[[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(MRACInputError, match="'Q'.*positive definite"):
        mrac_lesson.simulate(Q=[[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(MRACInputError, match="'gamma'.*positive definite"):
        mrac_lesson.simulate(gamma=np.diag([1.0, 1.0, -1.0]) + 0.0)
    res = mrac_lesson.simulate(gamma=[[8, 1, 0], [1, 8, 0], [0, 0, 5]], Q=np.diag([2.0, 1.0]), t_final=2.0)
    assert res.success
    np.testing.assert_allclose(res.V_dot, res.dissipation, atol=1e-10)


@pytest.mark.parametrize("solver", ["rk4", "rk45"])
def test_non_finite_reference_is_rejected(solver):
    with pytest.raises(MRACInputError, match="'reference'.*not finite at t = 1.00"):
        mrac_lesson.simulate(reference=lambda t: np.where(t > 1.001, np.nan, 1.0), solver=solver)


def test_module_entry_point_has_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mrac_lesson", "--sign", "0"], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "mrac_lesson: error: parameter 'sign': must be +1 or -1, got '0'"
