"""The exercises of 06_problems and 07_engineering_checks: right answers accepted, typical wrong ones rejected
with a message a student can act on, unreadable answers answered in words (never a traceback), hostile answers
answered within a second or two and quoted shortened; and the claims the worked solutions' explanations make."""

import json
import subprocess
import sys
import time

import numpy as np
import pytest
import sympy as sp

import mrac_lesson as ml
from mrac_lesson.exercises import check, exercises

a, a_m, b_p, b_m = sp.symbols("a a_m b_p b_m", real=True)

#: A right answer to every exercise of the two notebooks (worked out by hand, see the notebooks' solutions).
RIGHT = {
    "p3_mixed_coefficient": [0.0, 4.0, -6.0, 0.0],
    "p1_theta_star_numbers": [2.0, 0.5, -0.5],
    "p4_lyapunov_P": [[1.25, 0.25], [0.25, 0.25]],
    "p5_pinned_sum": 0.25,
    "p1_first_order_symbolic": ((a - a_m) / b_p, b_m / b_p),
    "bench_reversed_sensor": +1,
    "bench_leading_term": 2e-3,
    "trip_time_tight_monitor": 0.774,
    "weakest_actuator": 0.2,
    "frozen_loop_eigenvalues": [0.8 + 1.34907376j, 0.8 - 1.34907376j],
    "bench_third_order": -0.5 * 0.2 * 0.1 ** 3 / 6,
}

def names(notebook):
    return [e.name for e in exercises(notebook)]


def test_each_notebook_has_at_least_four_graded_exercises():
    for notebook in ("06_problems", "07_engineering_checks"):
        mine = exercises(notebook)
        assert len(mine) >= 4, notebook
        levels = {e.level for e in mine}
        assert {"recall", "apply", "analyse", "transfer"} <= levels, (notebook, levels)
    assert set(RIGHT) == set(names("06_problems")) | set(names("07_engineering_checks"))


@pytest.mark.parametrize("name", sorted(RIGHT))
def test_right_answer_is_accepted(name):
    verdict = check(name, RIGHT[name])
    assert verdict.correct is True, verdict.message
    assert verdict.message and "could not be checked" not in verdict.message


def test_the_sign_mistakes_are_named():
    assert "|b_p|" in check("p3_mixed_coefficient", [0.0, 4.0, 6.0, 0.0]).message
    assert "swapped right and wrong" in check("p3_mixed_coefficient", [4.0, 0.0, 0.0, -6.0]).message
    assert "b_p for |b_p|" in check("p3_mixed_coefficient", [0.0, 4.0, 0.0, -6.0]).message
    assert "case 4" in check("p3_mixed_coefficient", [0.0, 4.0, -6.0, 1.0]).message
    assert "sign of b_p" in check("p1_theta_star_numbers", [6.0, 7.5, 0.5]).message
    assert "wrong sign" in check("p1_theta_star_numbers", [6.0, 7.5, -0.5]).message
    assert "inverted" in check("p1_theta_star_numbers", [-4.0, -10.0, -2.0]).message
    assert "order" in check("p1_theta_star_numbers", [-0.5, 2.0, 0.5]).message
    assert "|b_p|" in check("p1_first_order_symbolic", ((a - a_m) / sp.Abs(b_p), b_m / sp.Abs(b_p))).message
    assert "wrong sign" in check("p1_first_order_symbolic", ((a_m - a) / b_p, b_m / b_p)).message
    assert "transposed" in check("p4_lyapunov_P", [[1.0, -0.5], [-0.5, 0.5]]).message
    assert "symmetric" in check("p4_lyapunov_P", [[1.25, 0.25], [0.0, 0.25]]).message
    assert "documented" in check("bench_reversed_sensor", -1).message
    assert "t^1" in check("bench_leading_term", 0.04).message
    assert "2!" in check("bench_leading_term", 4e-3).message
    assert "k_p is missing" in check("bench_leading_term", 1e-3).message
    assert "not by rho = 3" in check("bench_third_order", -0.5 * 0.2 * 0.1 ** 3 / 3).message
    assert "imaginary part" in check("frozen_loop_eigenvalues", [0.8, 1.35]).message
    assert "last row" in check("frozen_loop_eigenvalues", [-2.46, 1.6]).message
    assert "u_max itself" in check("weakest_actuator", 5.0).message
    assert "milliseconds" in check("bench_leading_term", 2000.0).message
    assert "simulation itself stops" in check("trip_time_tight_monitor", 1.436).message
    assert "before the rewiring" in check("frozen_loop_eigenvalues", [-4.11187121, 0.11187121]).message


def test_the_precision_stated_in_the_tasks():
    """frozen_loop_eigenvalues asks for 2 decimals, trip_time_tight_monitor for the millisecond."""
    assert check("frozen_loop_eigenvalues", [0.80 + 1.35j, 0.80 - 1.35j]).correct, "0.80 +- 1.35j is right to 2 decimals"
    assert "before the rewiring" in check("frozen_loop_eigenvalues", [-4.11, 0.11]).message
    from mrac_lesson.exercises.ex07_engineering_checks import _run_gains
    unrounded = ml.monitoring.fixed_gain_eigenvalues((1.0, 1.2), -2.0, _run_gains())
    verdict = check("frozen_loop_eigenvalues", unrounded)
    assert not verdict.correct and "unrounded" in verdict.message
    assert check("trip_time_tight_monitor", 0.774).correct
    assert "3 decimals" in check("trip_time_tight_monitor", 0.77).message


def test_symbolic_answer_is_read_whatever_the_readers_symbols():
    """Symbols declared with other assumptions, or text, are matched by name; foreign symbols are named."""
    a2, am2, bp2, bm2 = sp.symbols("a a_m b_p b_m")
    assert check("p1_first_order_symbolic", ((a2 - am2) / bp2, bm2 / bp2)).correct
    assert check("p1_first_order_symbolic", ("(a - a_m)/b_p", "b_m/b_p")).correct
    assert check("p1_first_order_symbolic", ((a - a_m) * b_p ** -1, b_m * (1 / b_p))).correct
    verdict = check("p1_first_order_symbolic", ((a - sp.Symbol("k")) / b_p, b_m / b_p))
    assert verdict.correct is False and "k" in verdict.message
    assert check("p1_first_order_symbolic", ((a - a_m) / b_p,)).correct is False


def test_checkers_use_the_package_values():
    """The references move with the package: theta*, P, the bench record, the monitor's trip."""
    a_1, a_2, gain = RIGHT["p1_theta_star_numbers"]
    assert np.allclose(ml.matching_parameters(ml.companion_matrix((a_1, a_2)), gain,
                                              ml.companion_matrix((4.0, 4.0)), 4.0), [4.0, 7.0, -8.0])
    assert np.allclose(RIGHT["p4_lyapunov_P"], ml.lyapunov_matrix(ml.companion_matrix((2.0, 3.0))))
    run = ml.simulate(sign_b=-1)
    assert ml.monitoring.Monitor(e_max=1.5).check(run).t_trip == pytest.approx(RIGHT["trip_time_tight_monitor"])
    loop = ml.ClosedLoop.from_spec(b_p=4.0)
    assert loop.theta_star[0] + loop.theta_star[2] == pytest.approx(RIGHT["p5_pinned_sum"])


def test_a_pair_given_swapped_or_as_a_set_is_named():
    swapped = check("p1_first_order_symbolic", (b_m / b_p, (a - a_m) / b_p))
    assert not swapped.correct and "swapped" in swapped.message
    for unordered in ({(a - a_m) / b_p, b_m / b_p}, {(a - a_m) / b_p: 1, b_m / b_p: 2}, "{(a - a_m)/b_p, b_m/b_p}",
                      sp.FiniteSet((a - a_m) / b_p, b_m / b_p)):
        verdict = check("p1_first_order_symbolic", unordered)
        assert verdict.correct is False and "order" in verdict.message, (unordered, verdict.message)
    verdict = check("p1_theta_star_numbers", {2.0, 0.5, -0.5})
    assert verdict.correct is False and "order" in verdict.message
    # eigenvalues have no order: a set of them is the same answer
    assert check("frozen_loop_eigenvalues", {0.80 + 1.35j, 0.80 - 1.35j}).correct


def test_text_and_bytes_are_not_a_sign_or_a_number():
    for text in (b"-1", np.bytes_(b"-1"), np.array(b"-1"), np.array("-1"), "-1", bytearray(b"\xff"), True, np.True_):
        verdict = check("bench_reversed_sensor", text)
        assert verdict.correct is False, f"{text!r} was accepted as a sign"
    assert check("bench_reversed_sensor", 1 + 0j).correct and check("bench_reversed_sensor", np.int8(1)).correct
    assert check("p3_mixed_coefficient", np.array(["0", "4", "-6", "0"])).correct is False
    assert check("p1_theta_star_numbers", ["2", "0.5", "-0.5"]).correct is False
    assert check("frozen_loop_eigenvalues", ["0.8+1.35j", "0.8-1.35j"]).correct is False


def test_a_time_in_milliseconds_is_named():
    for ms, said in ((774, "0.774 s"), (760, "0.76 s"), (1436, "1.436 s"), (1026, "1.026 s")):
        verdict = check("trip_time_tight_monitor", ms)
        assert verdict.correct is False and "milliseconds" in verdict.message and said in verdict.message, verdict
    assert "1000 times" in check("trip_time_tight_monitor", 77400).message


def test_huge_answers_are_quoted_shortened():
    for name, huge in (("p3_mixed_coefficient", 10 ** 5000), ("p3_mixed_coefficient", 10 ** 400),
                       ("p1_theta_star_numbers", list(range(100000))), ("p1_theta_star_numbers", [10 ** 400, 1, 2]),
                       ("p1_first_order_symbolic", "9" * 5000), ("p1_first_order_symbolic", ("a" * 5000, "b_m")),
                       ("trip_time_tight_monitor", "1" * 5000), ("frozen_loop_eigenvalues", [1j] * 5000),
                       ("p4_lyapunov_P", np.ones((300, 300)))):
        verdict = check(name, huge)
        assert verdict.correct is False and len(verdict.message) < 400, (name, verdict.message[:500])


#: Answers meant to make a checker work without end (towers of powers, huge exponents, long or deep text).
HOSTILE = [
    ("p1_first_order_symbolic", "9**9**9**9"), ("p1_first_order_symbolic", "(9**9**9**9, b_m/b_p)"),
    ("p1_first_order_symbolic", "((a - a_m)/b_p**(10**10), b_m/b_p)"), ("p1_first_order_symbolic", "(a^a^a^a, 1)"),
    ("p1_first_order_symbolic", "(" * 90 + "a" + ")" * 90), ("p1_first_order_symbolic", "+".join(["a"] * 140)),
    ("p1_first_order_symbolic", "(999999999999**64**64, 1)"),
    ("p1_first_order_symbolic", "__import__('os').system('echo hi')"),
    ("p1_first_order_symbolic", "((a - a_m)/b_p, b_m/b_p" + ")" * 200),
    ("p3_mixed_coefficient", "9**9**9**9"), ("trip_time_tight_monitor", "9**9**9**9"),
]


def test_hostile_answers_get_a_verdict_within_seconds():
    """Run in a child process with a timeout, so that a regression fails instead of hanging the suite; the time
    measured is the checker's work (processor time), which other jobs on the machine do not stretch."""
    code = (
        "import json, sys, time\n"
        "import sympy as sp\n"
        "from mrac_lesson.exercises import check\n"
        "check('p1_first_order_symbolic', '(a, b_m)')\n"  # imports and first use outside the timings
        "out = []\n"
        f"for name, answer in {HOSTILE!r}:\n"
        "    start = time.process_time(); verdict = check(name, answer)\n"
        "    out.append([name, time.process_time() - start, verdict.correct, verdict.message])\n"
        "sym = sp.Pow(9, sp.Pow(9, 9, evaluate=False), evaluate=False)\n"
        "for answer in [(sym, 1), (sp.Integer(10) ** 5000, 1), (sp.Add(*sp.symbols('x0:2000')), 1)]:\n"
        "    start = time.process_time(); verdict = check('p1_first_order_symbolic', answer)\n"
        "    out.append(['sympy object', time.process_time() - start, verdict.correct, verdict.message])\n"
        "print(json.dumps(out))\n")
    reply = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert reply.returncode == 0, reply.stderr[-2000:]
    results = json.loads(reply.stdout.strip().splitlines()[-1])
    assert len(results) == len(HOSTILE) + 3
    for name, seconds, correct, message in results:
        assert seconds < 2.0, f"{name}: {seconds:.2f} s of work for a verdict ({message})"
        assert correct is False and 10 < len(message) < 400, (name, message)
    assert "hi" not in reply.stdout.splitlines(), "a text answer is parsed, never executed"


def test_messages_start_with_a_word_not_a_capitalised_symbol():
    """The verdict capitalises the message's first letter: a message must not begin with theta_x or b_p."""
    answers = [*RIGHT.items()] + [(e.name, w) for n in ("06", "07") for e in exercises(n) for w in e.wrong_answers]
    for name, answer in answers:
        message = check(name, answer).message
        first = message.split()[0]
        assert not first.startswith(("Theta", "B_p", "Sigma", "U_", "E_", "K_", "P ")), f"{name}: {message}"


# -- the claims of the worked solutions' explanations ----------------------------------------------------------

def test_claims_of_the_06_solutions():
    from mrac_lesson.exercises import ex06_problems as ex06
    # p1_theta_star_numbers: the plant found by hand is matched by the design theta* = (4, 7, -8); theta_r* has the
    # sign of b_p (b_m > 0)
    a_1, a_2, gain = ex06.solve_p1_theta_star_numbers()
    theta = ml.matching_parameters(ml.companion_matrix((a_1, a_2)), gain, ml.companion_matrix((4, 4)), 4)
    assert np.allclose(theta, [4.0, 7.0, -8.0]) and np.sign(theta[2]) == np.sign(gain) == -1
    # p4_lyapunov_P: P symmetric positive definite (determinant 5/16 - 1/16 > 0)
    P = np.array(ex06.solve_p4_lyapunov_P(), dtype=float)
    assert np.allclose(P, P.T) and np.all(np.linalg.eigvalsh(P) > 0) and np.isclose(np.linalg.det(P), 0.25)
    # p5_pinned_sum: the run confirms 1 / b_p; theta* = (-0.75, -0.7, 1) is on the same plane; the estimates end
    # elsewhere
    run = ml.simulate(b_p=4.0)
    assert abs(run.final_theta[0] + run.final_theta[2] - 0.25) < 1e-5
    assert np.allclose(run.theta_star, [-0.75, -0.7, 1.0]) and run.theta_star[0] + run.theta_star[2] == 0.25
    assert np.linalg.norm(run.final_theta - run.theta_star) > 0.3
    # p3_mixed_coefficient: 0 when s_hat = sgn b_p, else 2 b_p
    cases = [(2.0, 1.0), (2.0, -1.0), (-3.0, 1.0), (-3.0, -1.0)]
    assert ex06.solve_p3_mixed_coefficient() == [0.0 if s == np.sign(g) else 2 * g for g, s in cases]


def test_claims_of_the_07_solutions():
    from mrac_lesson.topics.monitoring import Monitor, bench_polarity_test, simulate_supervised, wired_spec
    # bench_reversed_sensor: the bench measures the sign of the wired loop's gain, -b_p = +1.5, and refuses s_b = -1
    plant = dict(b_p=-1.5, sign_b=-1)
    bench = bench_polarity_test(sensor_sign=-1, **plant)
    assert bench.measured_sign == np.sign(wired_spec(sensor_sign=-1, **plant).b_p) == 1
    assert wired_spec(sensor_sign=-1, **plant).b_p == 1.5 and bench.refusal.parameter == "sign_b"
    # bench_leading_term: the exact response is about 4 % below the leading term
    bench = bench_polarity_test(u_test=0.2, duration=0.1)
    assert 0.955 < bench.y[-1] / RIGHT["bench_leading_term"] < 0.965
    # trip_time_tight_monitor: 0.774 s, a quarter of a second before e_max = 2's 1.026 s and 0.66 s before the
    # bound at 1.436 s; the nominal loop peaks at ||e|| = 1.17, so e_max = 1.5 does not trip it
    wrong, nominal = ml.simulate(sign_b=-1), ml.simulate()
    assert f"{Monitor().check(wrong).t_trip:.3f}" == "1.026" and f"{wrong.t_stop:.3f}" == "1.436"
    assert f"{wrong.t_stop - RIGHT['trip_time_tight_monitor']:.2f}" == "0.66"
    assert f"{np.linalg.norm(nominal.e, axis=1).max():.2f}" == "1.17" and not Monitor(e_max=1.5).check(nominal).tripped
    # weakest_actuator: b_p = 0.2 just stays inside (|u| peaks near 4.997), at the end of the run
    edge = simulate_supervised(monitor=Monitor(u_max=5.0, e_max=2.0), b_p=0.2)
    assert edge.status == "completed" and 4.99 < np.abs(edge.u).max() < 5.0
    assert np.argmax(np.abs(edge.u)) > 0.9 * edge.u.size
    # frozen_loop_eigenvalues: characteristic polynomial s^2 - 1.6 s + 2.46; before the flip 0.112 and -4.112
    assert np.allclose(np.poly(RIGHT["frozen_loop_eigenvalues"]).real, [1, -1.6, 2.46], atol=1e-6)
    before = ml.monitoring.fixed_gain_eigenvalues((1.0, 1.2), 2.0, [0.73, -1.40])
    assert np.allclose(before, [-4.112, 0.112], atol=1e-3)
    # bench_third_order: negative, about -1.67e-5, and the bench measures -1 and passes with s_b = -1
    third = bench_polarity_test(a_p=(1.0, 2.0, 2.0), a_m=(1.0, 3.0, 3.0), b_p=-0.5, sign_b=-1, u_test=0.2,
                                duration=0.1)
    assert third.passed and third.measured_sign == -1.0 and f"{RIGHT['bench_third_order']:.3g}" == "-1.67e-05"


def test_slips_of_form_are_named_in_words():
    """A name and '=' in a text answer, a bracket slip, a single estimate for the sum, a matrix given flat."""
    assert "without a name and '='" in check("p1_first_order_symbolic", "theta_x = (a - a_m)/b_p").message
    assert "brackets" in check("p1_first_order_symbolic", "(a - a_m/b_p, b_m/b_p)").message
    assert "theta_x1* alone" in check("p5_pinned_sum", -0.75).message
    assert "inverted" in check("p5_pinned_sum", 4.0).message
    flat = check("p4_lyapunov_P", [1.25, 0.25, 0.25, 0.25]).message
    assert "2x2 matrix" in flat and "as a 2x2 matrix (a nested" not in flat
    assert "you gave 1" in check("p3_mixed_coefficient", -6.0).message
