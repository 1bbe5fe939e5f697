"""The cross-language regression of the lesson, for the suite: a committed CSV of the example in the common schema,
made by the plain numpy loop (tools/make_reference_csv.py), against a fresh run of the command line, column by
column to 1e-12."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mrac_lesson as ml
from conftest import LESSON_FINAL_ERROR_NORM, LESSON_SAMPLES

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = Path(__file__).resolve().parent / "data" / "lesson_example_reference.csv"
GENERATOR = ROOT / "tools" / "make_reference_csv.py"
TOL = 1e-12


def read_csv(path):
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def column_differences(path, reference=REFERENCE):
    """Largest absolute difference of each column of ``path`` from the reference's (same header required)."""
    header, table = read_csv(path)
    ref_header, ref_table = read_csv(reference)
    assert header == ref_header, f"the header {header} is not the common schema {ref_header}"
    assert table.shape == ref_table.shape, f"{table.shape[0]} rows instead of {ref_table.shape[0]}"
    return {name: float(np.max(np.abs(table[:, j] - ref_table[:, j]))) for j, name in enumerate(header)}


def test_the_committed_reference_is_the_lessons_example():
    header, table = read_csv(REFERENCE)
    assert header == ml.csv_columns(2) == ["t", "x1", "x2", "xm1", "xm2", "e1", "e2", "theta_x1", "theta_x2",
                                           "theta_r", "u"]
    assert table.shape == (LESSON_SAMPLES, 11)
    np.testing.assert_allclose(table[:, 0], np.linspace(0.0, 20.0, LESSON_SAMPLES), atol=1e-12)
    assert f"{np.linalg.norm(table[-1, 5:7]):.6e}" == LESSON_FINAL_ERROR_NORM
    np.testing.assert_allclose(table[:, 5:7], table[:, 1:3] - table[:, 3:5], atol=1e-15)


@pytest.fixture(scope="module")
def cli_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "example.csv"
    out = subprocess.run([sys.executable, "-m", "mrac_lesson", "--csv", str(path), "--no-plots"],
                         capture_output=True, text=True, timeout=300, cwd=path.parent)
    assert out.returncode == 0, out.stderr
    assert LESSON_FINAL_ERROR_NORM in out.stdout
    assert sorted(p.name for p in path.parent.iterdir()) == ["example.csv"], "--no-plots should write no figure"
    return path


def test_a_fresh_cli_run_matches_the_reference_column_by_column(cli_csv):
    differences = column_differences(cli_csv)
    assert list(differences) == ml.csv_columns(2)
    off = {name: d for name, d in differences.items() if not d <= TOL}
    assert not off, f"columns beyond {TOL:g}: {off}"


def test_the_comparison_sees_a_different_run(tmp_path):
    path = ml.simulate(b_p=2.0 + 1e-6).to_csv(tmp_path / "other.csv")
    differences = column_differences(path)
    assert differences["t"] <= TOL and differences["xm1"] <= TOL, "the model and the grid do not depend on b_p"
    assert differences["x1"] > TOL and differences["theta_r"] > TOL and differences["u"] > TOL


def test_the_generator_reproduces_the_committed_file(tmp_path):
    out = subprocess.run([sys.executable, str(GENERATOR), "--output", str(tmp_path / "fresh.csv")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert all(d <= 1e-13 for d in column_differences(tmp_path / "fresh.csv").values())
    assert [p.name for p in tmp_path.iterdir()] == ["fresh.csv"], "no temporary file is left behind"


def test_the_generator_fails_in_one_line(tmp_path):
    for bad in (tmp_path / "no" / "such" / "x.csv", tmp_path):      # a missing folder; a folder as the file
        out = subprocess.run([sys.executable, str(GENERATOR), "--output", str(bad)],
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 2, out
        assert "Traceback" not in out.stderr and "cannot write" in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == [], "a failed write leaves no temporary file"


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root ignores write protection")
def test_a_refused_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "kept.csv"
    target.write_text("old contents\n")
    target.chmod(0o444)
    try:
        out = subprocess.run([sys.executable, str(GENERATOR), "--output", str(target)],
                             capture_output=True, text=True, timeout=300)
    finally:
        target.chmod(0o644)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert target.read_text() == "old contents\n"
