"""The command line mirrors the lesson's programs; one flag per LoopSpec setting; exit codes 0/1/2/3."""

import dataclasses
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mrac_lesson
import mrac_lesson.core.simulation
from mrac_lesson import LESSON_EXAMPLE
from mrac_lesson.cli import EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_OK, EXIT_UNTRUSTED, build_parser, main
from mrac_lesson.core.spec import FIELDS
from conftest import (LESSON_FINAL_ERROR_NORM, LESSON_FINAL_THETA_TEXT, LESSON_SAMPLES, WRONG_SIGN_SAMPLES,
                      WRONG_SIGN_T_STOP)


def exit_code(argv):
    """main()'s exit status, whether it returns it or argparse raises SystemExit with it."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def test_exit_codes_are_the_documented_ones():
    assert (EXIT_OK, EXIT_DIVERGED, EXIT_BAD_INPUT, EXIT_UNTRUSTED) == (0, 1, 2, 3)


def test_default_run_prints_lesson_numbers_and_writes_outputs(tmp_path, capsys):
    code = main(["--csv", str(tmp_path / "out.csv"), "--plots", str(tmp_path / "figs")])
    out = capsys.readouterr().out
    assert code == 0
    assert f"Final tracking-error norm: {LESSON_FINAL_ERROR_NORM}" in out
    assert f"Final parameter estimate: {LESSON_FINAL_THETA_TEXT}" in out
    text = (tmp_path / "out.csv").read_text()
    assert text.startswith("t,x1,x2,xm1,xm2,e1,e2,theta_x1,theta_x2,theta_r,u\n")
    assert len(text.splitlines()) == LESSON_SAMPLES + 1
    for name in ("tracking", "parameters"):
        png = tmp_path / "figs" / f"mrac_lesson_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_csv_on_stdout_is_the_csv_alone_and_the_other_lines_go_to_stderr(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(["--csv", "-", "--plots", str(tmp_path / "figs")])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    lines = captured.out.splitlines()
    assert lines[0] == "t,x1,x2,xm1,xm2,e1,e2,theta_x1,theta_x2,theta_r,u" and len(lines) == LESSON_SAMPLES + 1, \
        "stdout should hold the CSV alone: its header and one row per sample"
    assert f"Final tracking-error norm: {LESSON_FINAL_ERROR_NORM}" in captured.err
    assert "CSV: standard output" in captured.err and "Figure: " in captured.err, captured.err
    assert not (tmp_path / "-").exists(), "no file named '-'"


def test_diverged_run_exits_1_and_keeps_csv(tmp_path, capsys):
    csv = tmp_path / "wrong.csv"
    code = main(["--sign-b", "-1", "--csv", str(csv), "--no-plots"])
    out = capsys.readouterr().out
    assert code == 1
    assert f"diverged at t = {WRONG_SIGN_T_STOP:.3f} s" in out
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (WRONG_SIGN_SAMPLES, 11) and np.all(np.isfinite(data))
    assert data[-1, 0] < WRONG_SIGN_T_STOP
    assert not list(tmp_path.glob("*.png"))


def test_step_too_large_exits_3(tmp_path, capsys):
    code = main(["--Gamma", "3e5", "3e5", "3e5", "--t-final", "4", "--csv", str(tmp_path / "o.csv"), "--no-plots"])
    out = capsys.readouterr().out
    assert code == 3
    assert "step too large" in out and "not trustworthy" in out
    assert (tmp_path / "o.csv").exists()


def test_rk45_out_of_budget_exits_3(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(mrac_lesson.core.simulation, "RK45_MAX_STEPS", 5)
    code = main(["--solver", "rk45", "--csv", str(tmp_path / "o.csv"), "--no-plots"])
    assert code == 3
    assert "budget of 5 steps" in capsys.readouterr().out


def test_options_reach_the_simulation(tmp_path, capsys):
    code = main(["--a-p", "2", "--a-m", "3", "--b-m", "3", "--b-p", "-1.5", "--sign-b", "-1",
                 "--Gamma", "4", "2", "--x0", "0.3", "--t-final", "5", "--dt", "0.001", "--solver", "rk45",
                 "--reference", "square", "--ref-amplitude", "2", "--ref-frequency", "0.5",
                 "--csv", str(tmp_path / "o.csv"), "--no-plots"])
    assert code == 0
    header, *rows = (tmp_path / "o.csv").read_text().splitlines()
    assert header == "t,x1,xm1,e1,theta_x1,theta_r,u"
    assert len(rows) == 5001
    assert float(rows[-1].split(",")[0]) == 5.0
    expected = mrac_lesson.simulate(a_p=[2], a_m=[3], b_m=3, b_p=-1.5, sign_b=-1, Gamma=[4, 2], x0=[0.3],
                                    t_final=5, dt=0.001, solver="rk45", reference="square", ref_amplitude=2,
                                    ref_frequency=0.5)
    assert f"Final tracking-error norm: {expected.final_error_norm:.6e}" in capsys.readouterr().out
    np.testing.assert_array_equal(np.loadtxt(tmp_path / "o.csv", delimiter=",", skiprows=1)[:, 4:6],
                                  expected.theta)


def test_matrix_flags_xm0_theta0_and_bound(tmp_path, capsys):
    """--Gamma and --Q take a matrix row by row; --xm0, --theta0 and --bound reach the run."""
    argv = ["--Gamma", "8", "1", "0", "1", "8", "0", "0", "0", "5", "--Q", "2", "0.5", "0.5", "1",
            "--xm0", "0.1", "-0.1", "--theta0", "-1", "-1", "1", "--bound", "1e6", "--t-final", "3",
            "--csv", str(tmp_path / "o.csv"), "--no-plots"]
    assert main(argv) == 0
    expected = mrac_lesson.simulate(Gamma=[[8, 1, 0], [1, 8, 0], [0, 0, 5]], Q=[[2, 0.5], [0.5, 1]],
                                    xm0=[0.1, -0.1], theta0=[-1, -1, 1], bound=1e6, t_final=3)
    data = np.loadtxt(tmp_path / "o.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 7:10], expected.theta)
    assert data[0, 3] == 0.1 and data[0, 7] == -1.0


def test_every_loopspec_setting_has_its_flag_with_the_examples_default(capsys):
    parser = build_parser()
    flags = {option for action in parser._actions for option in action.option_strings}
    for name in FIELDS:
        assert "--" + name.replace("_", "-") in flags, name
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 2)" in text and "(default: diagonal 8 8 5)" in text and "(default: 0.7 -0.4)" in text
    # nothing given: every setting is the example's
    assert {f.name for f in dataclasses.fields(LESSON_EXAMPLE) if f.init} == set(FIELDS)
    assert vars(parser.parse_args([])).keys() == {"csv", "plots", "no_plots"}


def test_old_flags_are_gone(tmp_path, capsys):
    for old in (["--bp", "2"], ["--gamma", "8", "8", "5"], ["--plant-a", "1", "1.2"], ["--model-a", "4", "4"]):
        assert exit_code(old + ["--csv", str(tmp_path / "o.csv"), "--no-plots"]) == 2, old
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "o.csv").exists()


def test_unwritable_csv_is_a_clear_error(tmp_path, capsys):
    code = main(["--csv", str(tmp_path / "missing" / "dir" / "o.csv"), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2
    assert "cannot write the CSV" in err and "Traceback" not in err


# --- a reader that closes the pipe (| head -1) -------------------------------------------------------------------

REPO = Path(__file__).resolve().parents[1]


def _closed_pipe_run(args, cwd):
    """Run the command with its stdout a pipe whose reader has gone before the first line: (status, stderr)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "mrac_lesson", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=cwd, env=env)
    proc.stdout.close()  # the reader is gone: every write to stdout fails with EPIPE
    try:
        err = proc.stderr.read().decode()
        return proc.wait(timeout=300), err
    finally:
        proc.kill()


@pytest.mark.parametrize("args, status", [([], EXIT_OK), (["--sign-b", "-1"], EXIT_DIVERGED)],
                         ids=["finished", "diverged"])
def test_a_closed_stdout_ends_the_output_not_the_run(tmp_path, args, status):
    code, err = _closed_pipe_run(["--no-plots", *args], tmp_path)
    assert code == status, f"the run's own exit status, not a broken pipe's: {code}\n{err}"
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err, err
    header = (tmp_path / "mrac_lesson.csv").read_text().splitlines()[0]
    assert header.startswith("t,x1,x2"), "the CSV is still written"


def test_the_notebook_copy_to_a_closed_stdout_copies_and_exits_0(tmp_path):
    code, err = _closed_pipe_run(["notebooks", str(tmp_path / "copy")], tmp_path)
    assert code == EXIT_OK and "Traceback" not in err and "BrokenPipe" not in err, err
    assert (tmp_path / "copy" / "00_index.ipynb").is_file()


@pytest.mark.skipif(not shutil.which("bash") or not shutil.which("head"), reason="needs bash and head")
@pytest.mark.parametrize("command, status", [("--no-plots", EXIT_OK), ("--no-plots --sign-b -1", EXIT_DIVERGED),
                                             ("notebooks copy", EXIT_OK), ("--help", EXIT_OK)],
                         ids=["finished", "diverged", "notebooks", "help"])
def test_piped_into_head_the_first_line_and_the_commands_status(tmp_path, command, status):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    script = f'"{sys.executable}" -m mrac_lesson {command} | head -1; echo "status=${{PIPESTATUS[0]}}"'
    done = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    lines = done.stdout.splitlines()
    assert len(lines) == 2 and lines[1] == f"status={status}", done.stdout + done.stderr
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr, done.stderr
