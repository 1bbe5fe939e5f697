"""Shared fixtures. The tests never read the lesson folder: the lesson's numbers are written here."""

import numpy as np
import pytest

import mrac_lesson

#: Figures printed by the lesson's own programs for its section-7 example.
LESSON_FINAL_ERROR_NORM = "3.254382e-06"
LESSON_FINAL_THETA = np.array([0.11074689, -0.47507955, 0.38924899])
LESSON_THETA_STAR = np.array([-1.5, -1.4, 2.0])
LESSON_P = np.array([[9 / 8, 1 / 8], [1 / 8, 5 / 32]])


@pytest.fixture(scope="session")
def lesson_run():
    return mrac_lesson.simulate()


@pytest.fixture(scope="session")
def wrong_sign_run():
    return mrac_lesson.simulate(sign=-1)
