"""Sweeps agree run by run with single simulations: each keyword of simulate_batch is one value per run."""

import io
import sys

import numpy as np
import pytest

import mrac_lesson
import mrac_lesson.core.batch
from mrac_lesson import LESSON_EXAMPLE, MRACInputError
from conftest import LESSON_FINAL_ERROR_NORM, LESSON_FINAL_THETA, LESSON_THETA_STAR, WRONG_SIGN_T_STOP

FULL_GAMMA = [[8.0, 1.0, 0.5], [1.0, 6.0, 0.0], [0.5, 0.0, 5.0]]


def assert_run_matches(sweep, j, single):
    """Run j of a sweep carries the numbers of the single simulation of the same settings."""
    assert sweep.status[j] == single.status, (j, single.message)
    np.testing.assert_allclose(sweep.z_final[j], single.z[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(sweep.final_error_norm[j], single.final_error_norm, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sweep.final_theta[j], single.final_theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sweep.peak_u[j], np.max(np.abs(single.u)), rtol=1e-12)
    np.testing.assert_allclose(sweep.peak_e[j], np.max(np.abs(single.e)), rtol=1e-12)
    np.testing.assert_allclose(sweep.theta_star[j], single.theta_star, rtol=1e-14)
    np.testing.assert_allclose(sweep.h_rho[j], single.h_rho, rtol=1e-12)
    assert sweep.sign_mismatch[j] == single.sign_mismatch
    if single.t_stop is None:
        assert np.isnan(sweep.t_stop[j])
    else:
        assert sweep.t_stop[j] == pytest.approx(single.t_stop, abs=1e-12)


def test_batch_matches_single_runs():
    b_p = [0.5, 2.0, -1.0, 3.0, 2.0]
    sign_b = [1.0, 1.0, -1.0, -1.0, 1.0]
    Gamma = [[8, 8, 5], [1, 2, 3], [20, 20, 20], [8, 8, 5], [4, 4, 4]]
    x0 = [[0.7, -0.4], [0.0, 1.0], [-1.0, 0.2], [0.7, -0.4], [0.3, 0.3]]
    amp = [1.0, -2.0, 0.5, 1.0, 1.5]
    spec = LESSON_EXAMPLE.replace(t_final=10.0)
    sweep = mrac_lesson.simulate_batch(spec, b_p=b_p, sign_b=sign_b, Gamma=Gamma, x0=x0, ref_amplitude=amp,
                                       progress=False)
    assert sweep.runs == 5 and sweep.n == 2 and sweep.spec == spec
    np.testing.assert_array_equal(sweep.sign_mismatch, [False, False, False, True, False])
    np.testing.assert_array_equal(sweep.diverged, sweep.status == 1)
    np.testing.assert_array_equal(sweep.success, sweep.status == 0)
    assert sweep.diverged[3] and sweep.success[[0, 1, 2, 4]].all()
    assert sweep.Gamma.shape == (5, 3, 3)
    np.testing.assert_array_equal(sweep.Gamma[1], np.diag([1.0, 2.0, 3.0]))
    for j in range(5):
        single = mrac_lesson.simulate(spec, b_p=b_p[j], sign_b=sign_b[j], Gamma=Gamma[j], x0=x0[j],
                                      ref_amplitude=amp[j])
        assert_run_matches(sweep, j, single)
        assert sweep.spec_of(j) == single.spec


def test_full_gamma_matrices_per_run():
    spec = LESSON_EXAMPLE.replace(t_final=5.0, Q=[[2.0, 0.5], [0.5, 1.0]], reference="multisine")
    Gamma = [FULL_GAMMA, np.diag([8.0, 8.0, 5.0]), 3.0 * np.array(FULL_GAMMA)]
    sweep = mrac_lesson.simulate_batch(spec, Gamma=Gamma, progress=False)
    np.testing.assert_array_equal(sweep.Gamma, Gamma)
    for j in range(3):
        assert_run_matches(sweep, j, mrac_lesson.simulate(spec, Gamma=Gamma[j]))


def test_a_gamma_column_may_mix_diagonals_and_matrices():
    """"Gamma items may be diagonals or full matrices" (simulate_batch's docstring), in one column too."""
    sweep = mrac_lesson.simulate_batch(LESSON_EXAMPLE.replace(t_final=2.0), Gamma=[[8, 8, 5], FULL_GAMMA],
                                       progress=False)
    np.testing.assert_array_equal(sweep.Gamma, [np.diag([8.0, 8.0, 5.0]), FULL_GAMMA])


def test_plant_initial_state_and_estimate_columns():
    a_p = [[1.0, 1.2], [2.0, -0.5], [-1.0, 3.0]]
    xm0 = [[0.0, 0.0], [0.5, 0.0], [0.0, -0.3]]
    theta0 = [[0.0, 0.0, 0.0], [-1.0, -1.0, 1.0], [0.1, 0.2, 0.3]]
    spec = LESSON_EXAMPLE.replace(t_final=5.0, reference="sine", ref_frequency=0.5)
    sweep = mrac_lesson.simulate_batch(spec, a_p=a_p, xm0=xm0, theta0=theta0, progress=False)
    np.testing.assert_array_equal(sweep.z0[:, 2:4], xm0)
    np.testing.assert_array_equal(sweep.z0[:, 4:], theta0)
    np.testing.assert_array_equal(sweep.A_p[1], [[0.0, 1.0], [-2.0, 0.5]])
    for j in range(3):
        single = mrac_lesson.simulate(sweep.spec_of(j))
        assert single.spec == spec.replace(a_p=a_p[j], xm0=xm0[j], theta0=theta0[j])
        assert_run_matches(sweep, j, single)


def test_spec_of_reruns_a_swept_amplitude_on_a_spec_with_its_own_amplitude():
    """A run's ref_amplitude is that run's amplitude: spec_of(j) reproduces run j."""
    spec = LESSON_EXAMPLE.replace(t_final=5.0, ref_amplitude=2.0)
    sweep = mrac_lesson.simulate_batch(spec, ref_amplitude=[1.0, 3.0], progress=False)
    np.testing.assert_array_equal(sweep.ref_amplitude, [1.0, 3.0])
    for j in range(2):
        assert sweep.spec_of(j).ref_amplitude == sweep.ref_amplitude[j]
        assert_run_matches(sweep, j, mrac_lesson.simulate(sweep.spec_of(j)))


def test_step_too_large_is_judged_as_in_simulate():
    """A finished run with h rho above the limit and a right-sign stop caused by the step: status 2 in both."""
    spec = LESSON_EXAMPLE.replace(t_final=4.0)
    Gamma = [[8, 8, 5], [3e3, 3e3, 3e3], [3e5, 3e5, 3e5]]
    sweep = mrac_lesson.simulate_batch(spec, Gamma=Gamma, progress=False)
    singles = [mrac_lesson.simulate(spec, Gamma=g) for g in Gamma]
    assert [s.status for s in singles] == list(sweep.status)
    assert singles[0].status == 0 and 2 in sweep.status
    for j, single in enumerate(singles):
        assert_run_matches(sweep, j, single)


def test_batch_of_the_lesson_example():
    sweep = mrac_lesson.simulate_batch(b_p=np.full(3, 2.0), progress=False)
    assert np.all(sweep.status == 0)
    assert all(f"{v:.6e}" == LESSON_FINAL_ERROR_NORM for v in sweep.final_error_norm)
    np.testing.assert_allclose(sweep.final_theta, np.tile(LESSON_FINAL_THETA, (3, 1)), rtol=0, atol=5e-9)
    np.testing.assert_allclose(sweep.theta_star, np.tile(LESSON_THETA_STAR, (3, 1)), rtol=0, atol=1e-15)


def test_wrong_sign_in_a_sweep_stops_where_simulate_stops():
    sweep = mrac_lesson.simulate_batch(sign_b=[1.0, -1.0], progress=False)
    np.testing.assert_array_equal(sweep.status, [0, 1])
    assert np.isnan(sweep.t_stop[0])
    assert sweep.t_stop[1] == pytest.approx(WRONG_SIGN_T_STOP, abs=1e-12)


def test_progress_callable_is_told_every_chunk_and_the_end(capsys):
    calls = []
    mrac_lesson.simulate_batch(LESSON_EXAMPLE.replace(t_final=0.5), b_p=np.linspace(0.5, 4.0, 2500),
                               progress=lambda done, total: calls.append((done, total)))
    assert calls[-1] == (2500, 2500)
    assert [done for done, _ in calls] == sorted(done for done, _ in calls) and len(calls) >= 2
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("columns, parameter, words", [
    (dict(b_p=[1.0, 0.0]), "b_p", "nonzero"),
    (dict(sign_b=[1.0, 0.5]), "sign_b", "+1 or -1"),
    (dict(b_p=[1.0, 2.0], sign_b=[1.0, 1.0, 1.0]), "sign_b", "one value per run"),
    (dict(Gamma=[[1.0, 1.0, -1.0]]), "Gamma", "positive"),
    (dict(Gamma=[[[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]]), "Gamma", "symmetric"),
    (dict(b_p=2.0), "b_p", "one value per run"),
    (dict(b_p=[]), "b_p", "empty"),
    (dict(t_final=[1.0, 2.0]), "t_final", "shared by every run"),
    (dict(x0=[[2e10, 0.0]]), "x0", "outside the bound"),
    (dict(a_p=[[1.0, 2.0, 3.0]]), "a_p", "2 entries"),
    (dict(), "columns", "at least one swept setting"),
])
def test_batch_rejects_bad_sweeps(columns, parameter, words):
    with pytest.raises(MRACInputError) as info:
        mrac_lesson.simulate_batch(progress=False, **columns)
    assert info.value.parameter == parameter
    assert words in str(info.value)


def test_batch_needs_rk4():
    with pytest.raises(MRACInputError, match="'solver'"):
        mrac_lesson.simulate_batch(LESSON_EXAMPLE.replace(solver="rk45"), b_p=[1.0])


# --- progress: a bar in a terminal, two lines in a Jupyter kernel ------------------------------------------------

class _KernelStream(io.StringIO):
    """Stands for ipykernel's OutStream: the package tells a kernel by the module of stderr's type."""


_KernelStream.__module__ = "ipykernel.iostream"
SWEEP_50 = dict(b_p=np.linspace(0.5, 4.0, 50))


@pytest.fixture
def chatty(monkeypatch):
    """Progress from the first chunk on, in chunks of 10 runs (5 reports for 50 runs); the kernel warm."""
    mrac_lesson.simulate_batch(LESSON_EXAMPLE.replace(t_final=0.2), b_p=[1.0], progress=False)
    monkeypatch.setattr(mrac_lesson.core.batch, "PROGRESS_AFTER", 0.0)
    monkeypatch.setattr(mrac_lesson.core.batch, "CHUNK", 10)


def test_progress_in_a_terminal_is_a_bar_on_stderr(chatty, capsys):
    mrac_lesson.simulate_batch(LESSON_EXAMPLE.replace(t_final=0.2), **SWEEP_50)
    out, err = capsys.readouterr()
    assert out == "", "progress never goes to stdout in a terminal"
    assert err.count("\r") == 5 and err.count("\n") == 1, f"one bar redrawn in place, one line: {err!r}"
    assert err.rstrip("\n").rsplit("\r", 1)[-1].startswith("sweep [" + "#" * 30 + "] 50/50 runs")


def test_progress_in_a_jupyter_kernel_is_two_lines_on_stdout(chatty, monkeypatch):
    out, err = _KernelStream(), _KernelStream()
    monkeypatch.setattr(sys, "stdout", out)
    monkeypatch.setattr(sys, "stderr", err)
    mrac_lesson.simulate_batch(LESSON_EXAMPLE.replace(t_final=0.2), **SWEEP_50)
    assert err.getvalue() == "", "a kernel shows stderr as an error: nothing may go there"
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in out.getvalue(), f"one start line and one end line: {lines}"
    assert "sweep of 50 runs under way" in lines[0] and "sweep of 50 runs done in" in lines[1]


def test_a_sweep_done_in_one_chunk_says_only_that_it_is_done_in_a_kernel(chatty, monkeypatch):
    monkeypatch.setattr(mrac_lesson.core.batch, "CHUNK", 500)
    out, err = _KernelStream(), _KernelStream()
    monkeypatch.setattr(sys, "stdout", out)
    monkeypatch.setattr(sys, "stderr", err)
    mrac_lesson.simulate_batch(LESSON_EXAMPLE.replace(t_final=0.2), **SWEEP_50)
    assert err.getvalue() == "" and len(out.getvalue().splitlines()) == 1 and "done" in out.getvalue()


def test_progress_in_a_real_kernel_is_two_lines_and_no_stderr(tmp_path):
    """The same in an ipykernel run by nbclient, as under nbval (where any stderr fails a notebook)."""
    nbformat = pytest.importorskip("nbformat")
    pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import KernelManager
    from nbclient import NotebookClient

    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("import numpy as np\nimport mrac_lesson as ml\nimport mrac_lesson.core.batch as b\n"
                                  "_ = ml.simulate_batch(ml.LESSON_EXAMPLE.replace(t_final=0.2), b_p=[1.0], "
                                  "progress=False)\nb.PROGRESS_AFTER, b.CHUNK = 0.0, 10"),
        nbformat.v4.new_code_cell("sweep = ml.simulate_batch(ml.LESSON_EXAMPLE.replace(t_final=0.2), "
                                  "b_p=np.linspace(0.5, 4.0, 50))"),
    ])
    km = KernelManager(kernel_name="python3", kernel_spec_manager=KernelSpecManager(kernel_dirs=[]))
    NotebookClient(nb, km=km, timeout=300, startup_timeout=120, resources={"metadata": {"path": str(tmp_path)}},
                   extra_arguments=["--log-level=ERROR"]).execute()
    outputs = nb.cells[1].outputs
    assert all(o.output_type == "stream" and o.name == "stdout" for o in outputs), outputs
    lines = "".join(o.text for o in outputs).splitlines()
    assert len(lines) == 2 and "under way" in lines[0] and "done in" in lines[1], lines
