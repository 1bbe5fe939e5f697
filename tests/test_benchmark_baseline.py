"""The benchmark's per-step numpy baseline computes the same trajectory as the compiled core."""

import sys
from pathlib import Path

import numpy as np

import mrac_lesson

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from numpy_baseline import baseline_simulate  # noqa: E402


def test_baseline_equals_package(lesson_run):
    loop = lesson_run.loop
    A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b = loop.params
    hist = baseline_simulate(A_p, b_p, A_m, b_m, Pb0, np.diag(Gamma), sign_b, loop.initial_state(), t_final=20.0)
    assert hist.shape == lesson_run.z.shape
    assert np.max(np.abs(hist - lesson_run.z)) < 1e-13
