"""The exercises of notebooks 02 and 03 (mrac_lesson/exercises/ex02_canonical_mrac_model.py and
ex03_adaptive_law_and_proof.py): right answers pass, typical wrong answers fail with a message a student can act
on, unreadable answers give a message, not a traceback; the symbolic V_dot checker gives any answer its verdict
at once."""

import numpy as np
import pytest

import mrac_lesson as ml
from mrac_lesson.core.dynamics import closed_loop_rhs
from mrac_lesson.exercises import ex02_canonical_mrac_model as ex02
from mrac_lesson.exercises import ex03_adaptive_law_and_proof as ex03

NAMES_02 = ["matching_rows", "matching_new_plant", "error_model_rate", "closed_loop_rhs", "unmatchable_entries"]
NAMES_03 = ["barbalat_conditions", "V_dot_derivation", "V_value", "P_by_hand", "sigma_e_coefficients", "gamma_hundredfold",
            "failed_hypothesis"]
NAMES = NAMES_02 + NAMES_03


def package_rhs(z, r, p):
    dz = np.empty_like(np.asarray(z, dtype=float))
    closed_loop_rhs(np.asarray(z, dtype=float), float(r), p, dz)
    return dz


def loop_by_loop_rhs(z, r, p):
    """The same right-hand side written with explicit loops and lists (another student's style)."""
    n = len(p.A_p)
    x, x_m, th = list(z[:n]), list(z[n:2 * n]), list(z[2 * n:])
    omega = x + [r]
    u = sum(t * w for t, w in zip(th, omega))
    sigma = sum((x[i] - x_m[i]) * p.Pb0[i] for i in range(n))
    x_dot = [sum(p.A_p[i][j] * x[j] for j in range(n)) for i in range(n)]
    x_m_dot = [sum(p.A_m[i][j] * x_m[j] for j in range(n)) for i in range(n)]
    x_dot[-1] += p.b_p * u
    x_m_dot[-1] += p.b_m * r
    th_dot = [-p.sign_b * sigma * sum(p.Gamma[i][j] * omega[j] for j in range(n + 1)) for i in range(n + 1)]
    return x_dot + x_m_dot + th_dot


RIGHT = {
    "matching_rows": [[4], 4, (4,), np.array([4]), [[4]]],
    "matching_new_plant": [[12.0, 10.0, -18.0], (12, 10, -18), ex02.new_plant_theta_star()],
    "error_model_rate": [[-0.2, -0.32], np.array([-0.2, -0.32]) + 1e-9],
    "closed_loop_rhs": [package_rhs, loop_by_loop_rhs],
    "unmatchable_entries": [[(1, 1)], (1, 1), [[1, 1]], np.array([[1, 1]])],
    "barbalat_conditions": [{"A", "B", "C"}, ["a", "b", "c"], "A, B, C", ("C", "B", "A"), "ABC"],
    "V_dot_derivation": ["-eQe/2 + b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",
                         "-eQe/2 + sigma_e*theta_tilde_omega*(b_p - Abs(b_p)*sign(b_p))",
                         "-1/2*e'Qe + b_p*sigma_e*theta_tilde'omega - |b_p|*s_b*sigma_e*theta_tilde'omega",
                         # as a student types it: spaces for products, the notebook's symbols, a copied minus sign
                         "-1/2 e'Qe + b_p sigma_e theta_tilde'omega - |b_p| s_b sigma_e theta_tilde'omega",
                         "V_dot = -0.5 e^T Q e + (b_p - abs(b_p) sign(b_p)) sigma_e theta_tilde^T omega;",
                         "\u2212eQe/2 + b_p*sigma_e*theta_tilde_omega \u2212 abs_b_p*s_b*sigma_e*theta_tilde_omega",
                         "sigma_e*theta_tilde_omega*b_p - eQe/2 - s_b*abs_b_p*theta_tilde_omega*sigma_e"],
    "V_value": [0.289375, np.float64(0.289375), np.array(0.289375), 0.2894, [0.289375], "0.2894"],
    "P_by_hand": [[[7 / 4, 1 / 4], [1 / 4, 3 / 16]], np.array([[1.75, 0.25], [0.25, 0.1875]]),
                  [[1.75, 0.25], [0.25, 0.18749]], [1.75, 0.25, 0.25, 0.1875]],
    "sigma_e_coefficients": [[0.25, 0.1875], (1 / 4, 3 / 16)],
    "gamma_hundredfold": [{"settling": "same", "peak_u": "larger"}, {"settling": "About the same", "peak_u": "more"},
                          {"settling": "stays the same", "peak_u": "increases"}],
    "failed_hypothesis": [{"a": 3, "b": 4, "c": 5, "d": 1, "e": 2}, {"a": 3.0, "b": "4", "c": 5, "d": 1, "e": 2},
                          {"A": "(3)", "B": "hypothesis 4", "C": "H5", "D": 1, "E": 2}],
}


def _law(mistake):
    return ex02._wrong_rhs(law=mistake)


#: (exercise, wrong answer, words the message must contain)
WRONG = [
    ("matching_rows", [1, 2, 3, 4], "only one row can change"),
    ("matching_rows", [3], "count from 1"),
    ("matching_rows", [1], "chain row"),
    ("matching_new_plant", [-12.0, -10.0, 18.0], "|b_p|"),
    ("matching_new_plant", [-6.0, -5.0, 9.0], "divide by b_p"),
    ("matching_new_plant", [-12.0, -10.0, -18.0], "theta_x* has the wrong sign"),
    ("matching_new_plant", [10.0, 12.0, -18.0], "wrong order"),
    ("matching_new_plant", [12.0, 10.0, 18.0], "theta_x* is right"),
    ("error_model_rate", [-0.2, 2.5], "theta_tilde"),
    ("error_model_rate", [-0.92, -0.32], "only the second row"),
    ("error_model_rate", [-0.2, 0.04], "multiplied by b_p"),
    ("error_model_rate", [0.2, -1.12], "x - x_m"),
    ("closed_loop_rhs", _law("no sign"), "ignores s_b"),
    ("closed_loop_rhs", _law("|b_p|"), "does not know"),
    ("closed_loop_rhs", _law("b_p"), "does not know"),
    ("closed_loop_rhs", _law("sgn b_p"), "p.sign_b"),
    ("closed_loop_rhs", _law("no Gamma"), "leaves out Gamma"),
    ("closed_loop_rhs", _law("diagonal Gamma"), "diagonal of Gamma"),
    ("closed_loop_rhs", ex02._wrong_rhs(error_sign=-1.0), "e = x - x_m"),
    ("closed_loop_rhs", ex02._wrong_rhs(plant_gain=False), "leaves out b_p"),
    ("closed_loop_rhs", ex02._wrong_rhs(sigma="e1"), "your sigma_e is e_1, the first component"),
    ("closed_loop_rhs", ex02._wrong_rhs(sigma="e_b0"), "P is missing"),
    ("closed_loop_rhs", lambda z, r, p: np.zeros(7), "differ from the package's"),
    ("unmatchable_entries", [], "refuses this plant"),
    ("unmatchable_entries", [(2, 1), (2, 2)], "last row"),
    ("unmatchable_entries", [(1, 1), (1, 2)], "already agree"),
    ("unmatchable_entries", [(0, 0)], "count rows and columns from 1"),
    ("barbalat_conditions", {"A", "B"}, "C is needed"),
    ("barbalat_conditions", {"A", "B", "C", "E"}, "persistent excitation"),
    ("barbalat_conditions", {"B", "C", "D"}, "A is needed"),
    ("V_value", -0.123125, "|b_p| = 2 belongs"),
    ("V_value", -0.123125, "V cannot be negative"),
    ("V_value", -0.289375, "V cannot be negative"),
    ("V_value", -5.0, "V cannot be negative"),
    ("V_value", 0.0, "neither is zero"),
    ("V_value", 2.89375, "decimal point has slipped"),
    ("V_dot_derivation", "-eQe + b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",
     "factor 1/2 is missing"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega + abs_b_p*s_b*sigma_e*theta_tilde_omega",
     "law has a minus sign"),
    ("V_dot_derivation", "-eQe/2 + 2*b_p*sigma_e*theta_tilde_omega", "instead of cancelling"),
    ("V_dot_derivation", "-eQe/2 - b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",
     "sign of the error model's term"),
    ("V_dot_derivation", "-eQe/2 + abs_b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",
     "carries b_p itself"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega - b_p*s_b*sigma_e*theta_tilde_omega",
     "weights the parameter part by |b_p|, not b_p"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega - abs_b_p*sigma_e*theta_tilde_omega",
     "s_b is missing"),
    # right after s_b = sgn b_p, wrong as a derivation: two slips that cancel, or the line after the cancellation
    ("V_dot_derivation", "-eQe/2 - b_p*sigma_e*theta_tilde_omega + abs_b_p*s_b*sigma_e*theta_tilde_omega",
     "two slips cancel each other"),
    ("V_dot_derivation", "-eQe/2", "where the derivation ends"),
    ("V_dot_derivation", "-0.5*eQe", "line before it"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega - b_p*sigma_e*theta_tilde_omega",
     "where the derivation ends"),
    ("V_dot_derivation", "-eQe/2 + abs_b_p*s_b*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",
     "where the derivation ends"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega/2",
     "not 1/2 times it"),
    ("V_dot_derivation", "-eQe/2 + 2*b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega",
     "not 2 times it"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega - s_b*sigma_e*theta_tilde_omega",
     "carries no gain"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e",
     "-abs_b_p*s_b*sigma_e: terms V_dot does not have"),
    ("V_dot_derivation", "eQe/2", "wrong sign"),
    ("V_dot_derivation", "-eQe/2 - abs_b_p*s_b*sigma_e*theta_tilde_omega", "term b_p sigma_e theta_tilde'omega is missing"),
    ("V_dot_derivation", "-eQe/2 + b_p*sigma_e*theta_tilde_omega", "parameter part is missing"),
    ("V_dot_derivation", "-eQe/2 + sigma_e", "terms V_dot does not have"),
    ("V_dot_derivation", "-abs_b_p*eQe/2", "no b_p, |b_p| or s_b in it"),
    ("V_dot_derivation", "-eQe/2 + e1", "not one of the named scalars"),
    ("V_dot_derivation", "9**9**9", "small whole ones"),
    ("V_dot_derivation", "eQe/sigma_e", "divide by numbers only"),
    ("V_value", 0.18625, "weighted by |b_p|"),
    ("V_value", 11.333125, "Gamma^-1"),
    ("V_value", 0.57875, "1/2"),
    ("V_value", 0.083125, "only the tracking part"),
    ("P_by_hand", [[1.28125, -1.0], [-1.0, 1.125]], "other convention"),
    ("P_by_hand", [[1.125, 0.125], [0.125, 0.15625]], "Q = I"),
    ("P_by_hand", [[1.75, 0.5], [0.0, 0.1875]], "the diagonal is right; P must be symmetric"),
    ("P_by_hand", [[1.0, 0.3], [0.3, 1.0]], "should be zero"),
    ("P_by_hand", [[1.75, 0.25], [0.25, 0.188]], "rounded too coarsely"),
    ("P_by_hand", [[-1.75, -0.25], [-0.25, -0.1875]], "every sign is flipped"),
    ("P_by_hand", [[0.1875, 0.25], [0.25, 1.75]], "p11 and p22 are swapped"),
    ("P_by_hand", [[0.875, 0.125], [0.125, 0.09375]], "0.5 times the solution"),
    ("P_by_hand", [[0.0, 0.0], [0.0, 0.0]], "should be zero"),
    ("V_value", 0.29, "4 significant"),
    ("sigma_e_coefficients", [1.75, 0.25], "first column"),
    ("sigma_e_coefficients", [0.125, 0.15625], "Q = I"),
    ("sigma_e_coefficients", [-1.0, 1.125], "other convention"),
    ("sigma_e_coefficients", [0.1875, 0.25], "wrong order"),
    ("sigma_e_coefficients", [0.25, 0.19], "rounded too coarsely"),
    ("matching_new_plant", [3.0, 2.5, -4.5], "multiplied by b_p"),
    ("error_model_rate", [-0.32, -0.2], "wrong order"),
    ("matching_rows", [], "the list is empty"),
    ("gamma_hundredfold", {"settling": "shorter", "peak_u": "larger"}, "does not fall steadily"),
    ("gamma_hundredfold", {"settling": "same", "peak_u": "smaller"}, "peak |u| grows"),
    ("failed_hypothesis", {"a": 3, "b": 5, "c": 4, "d": 1, "e": 2}, "3 of 5 right"),
    ("failed_hypothesis", {"a": 5, "b": 4, "c": 5, "d": 1, "e": 2}, "no single s_b"),
    ("failed_hypothesis", {"a": 3, "b": 4, "c": 5, "d": 4, "e": 2}, "A_m is not Hurwitz"),
]


def test_each_notebook_registers_its_exercises_from_recall_to_transfer():
    for prefix, names, notebook in (("02", NAMES_02, "02_canonical_mrac_model"),
                                    ("03", NAMES_03, "03_adaptive_law_and_proof")):
        registered = ml.exercises.exercises(prefix)
        assert [e.name for e in registered] == names
        assert {e.level for e in registered} == {"recall", "apply", "analyse", "transfer"}
        assert all(e.notebook == notebook and e.prompt and e.hint for e in registered)
        order = ["recall", "apply", "analyse", "transfer"]
        assert [order.index(e.level) for e in registered] == sorted(order.index(e.level) for e in registered)


@pytest.mark.parametrize("name", NAMES)
def test_right_answers_are_accepted(name):
    for answer in RIGHT[name]:
        verdict = ml.exercises.check(name, answer)
        assert verdict.correct is True, f"{name}: {answer!r} was rejected: {verdict.message}"
        assert verdict.message




@pytest.mark.parametrize("name, answer, words", WRONG, ids=[f"{w[0]}-{i}" for i, w in enumerate(WRONG)])
def test_wrong_answers_say_what_is_wrong(name, answer, words):
    verdict = ml.exercises.check(name, answer)
    assert verdict.correct is False
    assert words.lower() in verdict.message.lower(), verdict.message  # the verdict capitalises its first word


def test_the_closed_loop_checker_meets_a_student_halfway():
    def three_parts(z, r, p):            # returns [x_dot, x_m_dot, theta_hat_dot] without concatenating
        dz, n = package_rhs(z, r, p), p.A_p.shape[0]
        return [dz[:n], dz[n:2 * n], dz[2 * n:]]

    assert ml.exercises.check("closed_loop_rhs", three_parts).correct

    def second_order_only(z, r, p):      # slices z as if n were 2
        x, x_m, th = z[:2], z[2:4], z[4:]
        return package_rhs(np.concatenate([x, x_m, th]), r, p) if len(z) == 7 else np.concatenate(
            [p.A_p @ x, x_m, th])

    verdict = ml.exercises.check("closed_loop_rhs", second_order_only)
    assert verdict.correct is False and "assume n = 2" in verdict.message, verdict.message
    verdict = ml.exercises.check("closed_loop_rhs", lambda z, r, p: None)
    assert verdict.correct is False and "returned nothing" in verdict.message, verdict.message


def test_a_right_hand_side_that_breaks_is_reported_in_words():
    def broken(z, r, p):
        raise NameError("name 'omega' is not defined")

    verdict = ml.exercises.check("closed_loop_rhs", broken)
    assert verdict.correct is False and "omega" in verdict.message and "stopped when called" in verdict.message
    assert "NameError" not in verdict.message, "feedback names no Python exception"
    verdict = ml.exercises.check("closed_loop_rhs", lambda z, r, p: [1.0, 2.0])
    assert verdict.correct is False and "7 numbers" in verdict.message
    verdict = ml.exercises.check("closed_loop_rhs", lambda z, r, p: None)
    assert verdict.correct is False and verdict.message


def test_the_rhs_checker_does_not_let_the_reader_change_the_state():
    seen = []

    def mutating(z, r, p):
        out = package_rhs(z, r, p)
        z[:] = 0.0
        seen.append(True)
        return out

    assert ml.exercises.check("closed_loop_rhs", mutating).correct
    assert seen


def test_the_rhs_loops_cover_the_cases_the_wrong_answers_need():
    loops = [ml.ClosedLoop(ml.LESSON_EXAMPLE.replace(**changes)) for _, changes in ex02.RHS_LOOPS]
    assert any(loop.plant.b_p < 0 and loop.sign_b < 0 for loop in loops)        # sign omitted shows
    assert any(loop.sign_mismatch for loop in loops)                            # plant's sign vs s_b shows
    assert any(abs(loop.plant.b_p) != 1 and not loop.sign_mismatch for loop in loops)   # |b_p| in the law shows
    assert any(np.count_nonzero(loop.Gamma - np.diag(np.diag(loop.Gamma))) for loop in loops)  # a full Gamma
    assert any(loop.order == 3 for loop in loops)


def test_the_checkers_follow_the_package():
    theta = ml.matching_parameters(ml.companion_matrix(ex02.NEW_PLANT["a_p"]), ex02.NEW_PLANT["b_p"],
                                   ml.companion_matrix(ex02.NEW_PLANT["a_m"]), ex02.NEW_PLANT["b_m"])
    assert ml.exercises.check("matching_new_plant", theta).correct
    P = ml.lyapunov_matrix(ml.companion_matrix(ml.LESSON_EXAMPLE.a_m), ex03.P_Q)
    assert ml.exercises.check("P_by_hand", P).correct
    assert ml.exercises.check("sigma_e_coefficients", P @ ml.input_vector(2)).correct
    loop = ex03.v_case_loop()
    e, tt = np.array(ex03.V_CASE["e"]), np.array(ex03.V_CASE["theta_tilde"])
    V = 0.5 * e @ loop.P @ e + 0.5 * abs(loop.plant.b_p) * tt @ np.linalg.inv(loop.Gamma) @ tt
    assert np.isclose(ex03.v_case_value(), V) and ml.exercises.check("V_value", V).correct
    assert ex02.unmatchable() == [(1, 1)]
    assert ex03.failed_hypotheses() == {"a": 3, "b": 4, "c": 5, "d": 1, "e": 2}
    assert ex03.HYPOTHESES[1] == "A_m is Hurwitz" and "matching" in ex03.HYPOTHESES[2], "the lesson's order"


def test_the_02_numeric_checkers_accept_four_significant_digits_as_their_prompts_say():
    # the prompts say "exact or at least 4 significant digits": 4 digits pass, a 1 % slip does not
    for name, right in (("matching_new_plant", ex02.new_plant_theta_star()), ("error_model_rate",
                                                                             ex02.error_rate_at_point())):
        assert "4 significant digits" in ml.exercises.exercises("02")[[e.name for e in ml.exercises.exercises("02")]
                                                                      .index(name)].prompt
        four = np.array([float(f"{v:.4g}") for v in right]) * (1 + 4e-4)
        assert ml.exercises.check(name, four).correct, f"{name}: {four} (4 significant digits) was rejected"
        assert not ml.exercises.check(name, right * 1.01).correct, f"{name}: a 1 % error was accepted"


def test_the_gamma_exercise_measures_what_its_prompt_says():
    runs = ex03.gamma_runs()
    (t10, u10), (t100, u100) = runs[10.0], runs[100.0]
    assert abs(t100 - t10) <= ex03.SAME_WITHIN * t10 and u100 > u10
    res = ml.simulate(Gamma=[80.0, 80.0, 50.0])
    assert ex03.settling_time(res) == pytest.approx(t10)
    assert ex03.settling_time(res, threshold=10.0) == 0.0
    assert ex03.settling_time(res, threshold=1e-12) == float("inf")


def test_the_V_dot_checker_reads_the_answer_for_both_signs_of_the_gain_and_of_the_law():
    # a slip that is invisible for b_p > 0 (|b_p| where b_p belongs) is caught: the checker tries b_p < 0 too
    slip = "-eQe/2 + abs_b_p*sigma_e*theta_tilde_omega - abs_b_p*s_b*sigma_e*theta_tilde_omega"
    assert ex03._v_dot_analysis(slip)["mix"] == (1, 0, -1, 0)
    assert not ml.exercises.check("V_dot_derivation", slip).correct
    # two slips that cancel once s_b = sgn b_p are caught by trying the law's other sign (the lesson's section 6)
    both = "-eQe/2 - b_p*sigma_e*theta_tilde_omega + abs_b_p*s_b*sigma_e*theta_tilde_omega"
    assert ex03._v_dot_analysis(both)["mix"] == (0, -1, 1, 0)
    right = ex03.V_dot_derivation_solution()
    assert ex03._v_dot_analysis(right)["mix"] == ex03._RIGHT_MIX == (0, 1, -1, 0)


def test_the_V_dot_checker_takes_a_sympy_expression():
    import sympy as sp

    eQe, sigma_e, tw, b_p, s_b = sp.symbols("eQe sigma_e theta_tilde_omega b_p s_b")
    right = -eQe / 2 + b_p * sigma_e * tw - sp.Abs(b_p) * s_b * sigma_e * tw
    assert ml.exercises.check("V_dot_derivation", right).correct
    assert not ml.exercises.check("V_dot_derivation", -eQe + b_p * sigma_e * tw - sp.Abs(b_p) * s_b * sigma_e * tw)


@pytest.mark.parametrize("answer, words", [
    ("x" * 500, "characters long"),
    ("(" * 300 + "eQe" + ")" * 300, "characters long"),
    ("9**9**9", "small whole ones"),
    ("(eQe + sigma_e)**4**4", "small whole ones"),
    ("(eQe + sigma_e + b_p)**4 * (eQe + s_b)**4", "far more factors"),
    ("1/(eQe - eQe)", "divide by numbers only"),
    ("1e400", "far too large"),
    ("__import__('os').system('true')", "functions"),
    ("eQe.real", "named scalars"),
    ("lambda: eQe", "named scalars"),
    ("e'Pe", "write the formula as Python would"),
])
def test_the_V_dot_checker_bounds_its_work_before_computing(answer, words):
    # what could take long (a huge power, a long product, a long text) is refused from the syntax tree, in words
    verdict = ml.exercises.check("V_dot_derivation", answer)
    assert verdict.correct is False and words in verdict.message, verdict.message
