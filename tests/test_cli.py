"""The command line mirrors the lesson's programs."""

import numpy as np

from mrac_lesson.cli import main


def test_default_run_prints_lesson_numbers_and_writes_outputs(tmp_path, capsys):
    code = main(["--csv", str(tmp_path / "out.csv"), "--plots", str(tmp_path / "figs")])
    out = capsys.readouterr().out
    assert code == 0
    assert "Final tracking-error norm: 3.254382e-06" in out
    assert "Final parameter estimate: [0.11074689, -0.47507955, 0.38924899]" in out
    assert (tmp_path / "out.csv").read_text().startswith("t,x1,x2,xm1,xm2,e1,e2,theta_x1,theta_x2,theta_r,u\n")
    for name in ("tracking", "parameters"):
        png = tmp_path / "figs" / f"mrac_lesson_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_diverged_run_exits_1_and_keeps_csv(tmp_path, capsys):
    csv = tmp_path / "wrong.csv"
    code = main(["--sign", "-1", "--csv", str(csv), "--no-plots"])
    out = capsys.readouterr().out
    assert code == 1
    assert "diverged at t = 1.436 s" in out
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (718, 11) and np.all(np.isfinite(data))
    assert not list(tmp_path.glob("*.png"))


def test_options_reach_the_simulation(tmp_path, capsys):
    code = main(["--plant-a", "2", "--model-a", "3", "--bm", "3", "--bp", "-1.5", "--sign", "-1",
                 "--gamma", "4", "2", "--x0", "0.3", "--t-final", "5", "--dt", "0.001", "--solver", "rk45",
                 "--reference", "square", "--ref-amplitude", "2", "--ref-frequency", "0.5",
                 "--csv", str(tmp_path / "o.csv"), "--no-plots"])
    assert code == 0
    header, *rows = (tmp_path / "o.csv").read_text().splitlines()
    assert header == "t,x1,xm1,e1,theta_x1,theta_r,u"
    assert len(rows) == 5001
    assert float(rows[-1].split(",")[0]) == 5.0


def test_unwritable_csv_is_a_clear_error(tmp_path, capsys):
    code = main(["--csv", str(tmp_path / "missing" / "dir" / "o.csv"), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2
    assert "cannot write the CSV" in err and "Traceback" not in err
