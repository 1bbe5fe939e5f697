"""Shared fixtures and the lesson's numbers (the oracle). The tests never read the lesson folder.

Also the hypothesis profiles: ``ci`` (derandomized: the same examples on every run, so a red CI is
reproducible and a green one is not luck; no deadline, since a shared machine's timings vary; the
failing example's blob printed) is loaded when ``CI`` is on (``mrac_lesson.flags.in_ci``: any value but empty, 0, false, no or off); ``dev`` (hypothesis'
defaults, random examples) otherwise. Select one by hand with ``--hypothesis-profile=ci``.
"""


import numpy as np
import pytest
from hypothesis import settings

import mrac_lesson
from mrac_lesson.flags import in_ci

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", settings.get_profile("default"))  # not settings(): hypothesis picks its own CI default when CI is set
settings.load_profile("ci" if in_ci() else "dev")

#: Figures printed by the lesson's own programs for its section-7 example.
LESSON_FINAL_ERROR_NORM = "3.254382e-06"  # format .6e
LESSON_FINAL_THETA = np.array([0.11074689, -0.47507955, 0.38924899])
LESSON_FINAL_THETA_TEXT = "[0.11074689, -0.47507955, 0.38924899]"
LESSON_THETA_STAR = np.array([-1.5, -1.4, 2.0])
LESSON_P = np.array([[9 / 8, 1 / 8], [1 / 8, 5 / 32]])
#: The example's grid: 20 s in steps of 0.002 s.
LESSON_T_FINAL = 20.0
LESSON_DT = 0.002
LESSON_SAMPLES = 10001

#: The wrong-sign run (sign_b = -1): it leaves the bound |z| <= 1e10 at t = 1.436 s, keeping 718 samples;
#: without a bound (bound = inf) its state turns non-finite at t = 1.438 s.
WRONG_SIGN_BOUND = 1e10
WRONG_SIGN_T_STOP = 1.436
WRONG_SIGN_SAMPLES = 718
WRONG_SIGN_T_NONFINITE = 1.438
WRONG_SIGN_MESSAGE = ("Simulation diverged at t = 1.436 s: a state left the bound |z| <= 1e+10; "
                      "implemented sign opposite to sgn b_p.")


@pytest.fixture(scope="session")
def lesson_run():
    return mrac_lesson.simulate()


@pytest.fixture(scope="session")
def wrong_sign_run():
    return mrac_lesson.simulate(sign_b=-1)


# Independent checks of the Lyapunov diagnostics ------------------------------------------------------------

def cumulative_simpson(f, t):
    """``int_0^t_k f dt`` at the even samples ``k = 0, 2, 4, ...`` (composite Simpson, error O(h^4))."""
    h = t[1] - t[0]
    m = (t.size - 1) // 2
    pairs = h / 3.0 * (f[0:2 * m:2] + 4.0 * f[1:2 * m:2] + f[2:2 * m + 1:2])
    return np.concatenate([[0.0], np.cumsum(pairs)])


def finite_difference_V_dot(t, V, V_dot, safety=4.0):
    """Compare the package's chain-rule ``V_dot`` with ``np.gradient(V, t)``, computed from ``V`` alone.

    At an interior sample the central difference errs by ``h^2 / 6 |V'''|`` (plus rounding, about
    ``eps |V| / h``); ``V'''`` is estimated from ``V`` itself by the five-point third difference, so the
    tolerance owes nothing to ``V_dot``. Returns ``(error, tolerance)`` at the samples ``2 .. N - 3``.
    """
    h = t[1] - t[0]
    fd = np.gradient(V, t)[2:-2]
    third = (V[4:] - 2.0 * V[3:-1] + 2.0 * V[1:-3] - V[:-4]) / (2.0 * h ** 3)
    local = np.maximum.reduce([np.abs(np.roll(third, s)) for s in (-1, 0, 1)])  # the neighbourhood's largest
    local[[0, -1]] = np.abs(third[[0, -1]])
    magnitude = np.maximum.reduce([np.abs(V[k:V.size - 4 + k]) for k in range(5)])
    tolerance = safety * (h ** 2 / 6.0 * local + 16.0 * np.finfo(float).eps * magnitude / h)
    return np.abs(fd - V_dot[2:-2]), tolerance


def assert_wrong_answers_named(name, messages):
    """Each wrong answer listed by exercise ``name`` is refused with a message holding its words in ``messages``."""
    from mrac_lesson.exercises import EXERCISES, check

    wrong = EXERCISES[name].wrong_answers
    assert len(wrong) == len(messages)
    for answer, words in zip(wrong, messages):
        verdict = check(name, answer)
        assert verdict.correct is False, f"{name} accepted {answer!r}"
        assert words.lower() in verdict.message.lower(), f"{name}: {answer!r} -> {verdict.message!r}, expected {words!r}"


@pytest.fixture(scope="module")
def latency_report(request):
    """The browser tests' latencies: (control, ms from the press, ms from the test's call), printed after the
    module's test (``browser_support.report_latencies``); the module names the table's title and its TSV file
    (``LATENCY_TITLE``, ``LATENCY_TSV``). Speed is reported, never asserted."""
    from browser_support import report_latencies

    latencies = []
    yield latencies
    report_latencies(request, latencies, request.module.LATENCY_TITLE, request.module.LATENCY_TSV)
