"""The loop's algebra done by sympy, for any order ``n`` (the symbolic environment of ``09_five_environments``).

The lesson derives its equations by hand for a canonical plant of order ``n``
(``02_canonical_mrac_model``: the matching equations and the error model;
``03_adaptive_law_and_proof``: ``V`` and ``V_dot``; ``04_wrong_sign``: the
uncancelled term; ``06_problems``: Problems 1 and 4). This module lets sympy
redo every step with *symbolic* coefficients, so that the derivation is
checked by a computer algebra system instead of by eye:

* :func:`matching_parameters` solves ``A_p + b_p b0 theta_x*^T = A_m``,
  ``b_p theta_r* = b_m`` for ``theta*`` (Problem 1, any ``n``);
* :func:`error_model` derives ``e_dot`` from the plant and the model and shows
  that it is ``A_m e + b_p b0 theta_tilde^T omega``;
* :func:`lyapunov_rate` differentiates
  ``V = 1/2 e^T P e + |b_p|/2 theta_tilde^T Gamma^-1 theta_tilde`` along the
  loop by the chain rule and splits ``V_dot`` into the dissipation
  ``-1/2 e^T Q e`` (with ``Q = -(A_m^T P + P A_m)``) and a mixed term
  ``c sigma_e theta_tilde^T omega``, returning the factor ``c``: zero for
  ``s_hat = sgn b_p``, ``2 b_p`` for ``s_hat = -sgn b_p``;
* :func:`lyapunov_matrix` solves ``A_m^T P + P A_m = -Q`` in exact rationals
  (Problem 4);
* :func:`rhs_function` writes the closed-loop right-hand side for the numbers
  of a :class:`~mrac_lesson.spec.LoopSpec`, with its own exact ``P``, and turns
  it into a numpy function with ``lambdify``: an evaluation of the loop that
  shares no code with :func:`mrac_lesson.dynamics.closed_loop_rhs`.

sympy is imported by this module only: ``import mrac_lesson`` does not import it
(use ``from mrac_lesson import symbolic``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from ..core.errors import MRACInputError
from ..core.spec import require_lesson_loop
from ..core.validation import as_order

__all__ = ["companion", "input_vector", "symbols_of_order", "matching_parameters", "error_model", "ErrorModel",
           "lyapunov_rate", "LyapunovRate", "lyapunov_matrix", "exact", "closed_loop_rhs", "rhs_function",
           "SymbolicRHS", "GAIN_SIGNS", "mixed_term_along"]

#: How the plant's gain may be declared: its sign known to sympy (``+1``, ``-1``) or not (``None``).
GAIN_SIGNS = (1, -1, None)


def companion(coefficients) -> sp.Matrix:
    """The companion matrix of ``coefficients = (c_1, ..., c_n)``: ones above the diagonal, last row ``-c``."""
    c = list(coefficients)
    n = len(c)
    A = sp.zeros(n, n)
    for i in range(n - 1):
        A[i, i + 1] = 1
    for j in range(n):
        A[n - 1, j] = -c[j]
    return A


def input_vector(n: int) -> sp.Matrix:
    """``b0 = [0, ..., 0, 1]^T``."""
    b0 = sp.zeros(n, 1)
    b0[n - 1] = 1
    return b0


def _vector(name: str, n: int, **assumptions) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix([sp.Symbol(f"{name}{i}", **assumptions) for i in range(1, n + 1)])


def _gain_symbol(gain_sign):
    if gain_sign not in GAIN_SIGNS:
        raise MRACInputError("gain_sign", f"must be +1, -1 or None (sign not declared), got {gain_sign!r}")
    if gain_sign == 1:
        return sp.Symbol("b_p", positive=True)
    if gain_sign == -1:
        return sp.Symbol("b_p", negative=True)
    return sp.Symbol("b_p", real=True, nonzero=True)


@dataclass(frozen=True)
class OrderSymbols:
    """The symbols of a general canonical loop of order ``n`` (:func:`symbols_of_order`)."""

    n: int
    a_p: sp.Matrix       #: plant coefficients a1 .. an (column)
    a_m: sp.Matrix       #: model coefficients am1 .. amn
    b_p: sp.Symbol
    b_m: sp.Symbol
    x: sp.Matrix
    x_m: sp.Matrix
    e: sp.Matrix
    theta_hat: sp.Matrix
    theta_tilde: sp.Matrix
    r: sp.Symbol

    @property
    def A_p(self) -> sp.Matrix:
        return companion(self.a_p)

    @property
    def A_m(self) -> sp.Matrix:
        return companion(self.a_m)

    @property
    def b0(self) -> sp.Matrix:
        return input_vector(self.n)


def symbols_of_order(n: int, gain_sign=None) -> OrderSymbols:
    """Symbols for a plant and model of order ``n`` with symbolic coefficients.

    Parameters
    ----------
    n : int
        Plant order, 1 or more.
    gain_sign : {None, +1, -1}
        ``+1`` declares ``b_p`` positive, ``-1`` negative (sympy then evaluates
        ``|b_p|`` and ``sgn b_p`` itself); ``None`` only real and nonzero.
    """
    n = as_order(n)
    return OrderSymbols(
        n=n, a_p=_vector("a", n, real=True), a_m=_vector("a_m", n, real=True), b_p=_gain_symbol(gain_sign),
        b_m=sp.Symbol("b_m", real=True, nonzero=True), x=_vector("x", n, real=True),
        x_m=_vector("x_m", n, real=True), e=_vector("e", n, real=True),
        theta_hat=_vector("thetahat", n + 1, real=True), theta_tilde=_vector("thetatilde", n + 1, real=True),
        r=sp.Symbol("r", real=True))


@lru_cache(maxsize=32)
def _matching(n: int, gain_sign):
    s = symbols_of_order(n, gain_sign)
    unknowns = list(_vector("theta_star_", s.n + 1))
    theta_x = sp.Matrix(unknowns[:s.n])
    equations = [q for q in (s.A_p + s.b_p * s.b0 * theta_x.T - s.A_m) if q != 0]
    equations.append(s.b_p * unknowns[s.n] - s.b_m)
    solutions = sp.solve(equations, unknowns, dict=True)
    if len(solutions) != 1:
        raise ArithmeticError(f"the matching equations of order {n} gave {len(solutions)} solutions")
    return sp.ImmutableMatrix([solutions[0][u] for u in unknowns]), s


def matching_parameters(n: int, gain_sign=None):
    """``theta* = [theta_x*; theta_r*]`` solved by sympy from the matching equations (Problem 1, any ``n``).

    Solves every entry of ``A_p + b_p b0 theta_x*^T = A_m`` together with
    ``b_p theta_r* = b_m`` (``02_canonical_mrac_model``).

    Returns
    -------
    theta_star : sympy.Matrix
        ``(n + 1) x 1``: ``theta_xi* = (a_i - a_mi) / b_p``, ``theta_r* = b_m / b_p``.
    symbols : OrderSymbols
        The symbols it is written in.

    Raises
    ------
    ArithmeticError
        If sympy does not find exactly one solution (it always does for ``b_p != 0``).
    """
    n = as_order(n)
    _gain_symbol(gain_sign)
    theta_star, s = _matching(n, gain_sign)
    return sp.Matrix(theta_star), s


@dataclass(frozen=True)
class ErrorModel:
    """``e_dot`` derived from the loop next to the error model the lesson states (``02_canonical_mrac_model``)."""

    symbols: OrderSymbols
    theta_star: sp.Matrix
    derived: sp.Matrix     #: x_dot - x_m_dot with theta_hat = theta* + theta_tilde, x = e + x_m
    stated: sp.Matrix      #: A_m e + b_p b0 theta_tilde^T omega
    omega: sp.Matrix       #: [x; r] written as [e + x_m; r]

    @property
    def residual(self) -> sp.Matrix:
        """``derived - stated``, simplified: the zero vector when the error model holds identically."""
        return (self.derived - self.stated).applyfunc(lambda v: sp.simplify(sp.expand(v)))


def error_model(n: int, gain_sign=None) -> ErrorModel:
    """Derive ``e_dot`` for a canonical plant of order ``n`` with symbolic coefficients.

    The plant ``x_dot = A_p x + b_p b0 u`` under ``u = theta_hat^T omega``, minus
    the model ``x_m_dot = A_m x_m + b_m b0 r``, with ``theta_hat = theta* +
    theta_tilde`` and ``theta*`` from :func:`matching_parameters`. (Computed
    once per ``(n, gain_sign)``; the matrices are immutable.)
    """
    n = as_order(n)
    _gain_symbol(gain_sign)
    return _error_model(n, gain_sign)


@lru_cache(maxsize=32)
def _error_model(n: int, gain_sign) -> ErrorModel:
    theta_star, s = _matching(n, gain_sign)
    x = s.e + s.x_m
    omega = x.col_join(sp.Matrix([s.r]))
    theta_hat = theta_star + s.theta_tilde
    u = (theta_hat.T * omega)[0]
    x_dot = s.A_p * x + s.b_p * s.b0 * u
    x_m_dot = s.A_m * s.x_m + s.b_m * s.b0 * s.r
    derived = (x_dot - x_m_dot).applyfunc(sp.expand)
    stated = s.A_m * s.e + s.b_p * s.b0 * (s.theta_tilde.T * omega)[0]
    return ErrorModel(s, sp.ImmutableMatrix(theta_star), sp.ImmutableMatrix(derived),
                      sp.ImmutableMatrix(stated.applyfunc(sp.expand)), sp.ImmutableMatrix(omega))


@dataclass(frozen=True)
class LyapunovRate:
    """``V_dot`` along the loop, split as ``dissipation + coefficient * sigma_e * theta_tilde^T omega``.

    Attributes
    ----------
    V, V_dot : sympy.Expr
        The candidate and its chain-rule derivative.
    dissipation : sympy.Expr
        ``-1/2 e^T Q e`` with ``Q = -(A_m^T P + P A_m)``.
    sigma_e, regressor_term : sympy.Expr
        ``e^T P b0`` and ``theta_tilde^T omega``.
    mixed : sympy.Expr
        ``V_dot - dissipation``, expanded.
    coefficient : sympy.Expr
        ``mixed / (sigma_e theta_tilde^T omega)``: the package's ``b_p - |b_p| s_b``.
    remainder : sympy.Expr
        ``mixed - coefficient sigma_e theta_tilde^T omega``, expanded: zero when the split is exact.
    s_hat : sympy.Expr
        The implemented sign used.
    """

    symbols: OrderSymbols
    P: sp.Matrix
    Gamma: sp.Matrix
    s_hat: sp.Expr
    V: sp.Expr
    V_dot: sp.Expr
    dissipation: sp.Expr
    sigma_e: sp.Expr
    regressor_term: sp.Expr
    mixed: sp.Expr
    coefficient: sp.Expr
    remainder: sp.Expr


def _symmetric(name: str, n: int) -> sp.Matrix:
    return sp.Matrix(n, n, lambda i, j: sp.Symbol(f"{name}{min(i, j) + 1}{max(i, j) + 1}", real=True))


def lyapunov_rate(n: int, gain_sign=1, s_hat="right", full_gamma: bool = False) -> LyapunovRate:
    """Differentiate the lesson's ``V`` along the loop of order ``n`` and isolate the mixed term.

    ``P`` is a general symmetric matrix of symbols and ``Q`` is *defined* by the
    Lyapunov equation, ``Q = -(A_m^T P + P A_m)``, so the result holds for every
    ``P`` that solves it (``03_adaptive_law_and_proof``, ``04_wrong_sign``).
    ``e_dot`` comes from :func:`error_model` (derived, not assumed) and
    ``theta_hat_dot = -s_hat Gamma omega sigma_e``.

    Parameters
    ----------
    n : int
    gain_sign : {+1, -1, None}
        The sign sympy knows for ``b_p`` (``None``: only nonzero; then ``|b_p|``
        and ``sgn b_p`` stay unevaluated).
    s_hat : {'right', 'wrong'} or sympy.Expr
        ``'right'`` is ``sgn b_p``, ``'wrong'`` is ``-sgn b_p``; an expression
        (e.g. the symbol ``s_hat``) keeps the sign general.
    full_gamma : bool
        A general symmetric ``Gamma`` (its inverse is symbolic; slow beyond
        ``n = 2``) instead of ``diag(gamma_1, ..., gamma_{n+1})``.
    """
    model = error_model(n, gain_sign)
    s = model.symbols
    m = s.n + 1
    if isinstance(s_hat, str):
        if s_hat not in ("right", "wrong"):
            raise MRACInputError("s_hat", f"must be 'right', 'wrong' or a sympy expression, got {s_hat!r}")
        s_hat = sp.sign(s.b_p) if s_hat == "right" else -sp.sign(s.b_p)
    else:
        s_hat = sp.sympify(s_hat)
    P = _symmetric("p", s.n)
    if full_gamma:
        Gamma = _symmetric("gamma", m)
    else:
        Gamma = sp.diag(*[sp.Symbol(f"gamma{i}", positive=True) for i in range(1, m + 1)])
    Gamma_inv = Gamma.inv()
    sigma_e = (s.e.T * P * s.b0)[0]
    theta_hat_dot = -s_hat * Gamma * model.omega * sigma_e
    V = sp.Rational(1, 2) * (s.e.T * P * s.e)[0] + sp.Abs(s.b_p) / 2 * (s.theta_tilde.T * Gamma_inv * s.theta_tilde)[0]
    # chain rule: dV/dt = grad_e V . e_dot + grad_theta_tilde V . theta_tilde_dot, theta_tilde_dot = theta_hat_dot
    V_dot = (sum(sp.diff(V, s.e[i]) * model.derived[i] for i in range(s.n))
             + sum(sp.diff(V, s.theta_tilde[j]) * theta_hat_dot[j] for j in range(m)))
    V_dot = sp.expand(sp.simplify(V_dot) if full_gamma else V_dot)
    Q = -(s.A_m.T * P + P * s.A_m)
    dissipation = sp.expand(-sp.Rational(1, 2) * (s.e.T * Q * s.e)[0])
    regressor_term = (s.theta_tilde.T * model.omega)[0]
    mixed = sp.expand(V_dot - dissipation)
    # the factor c of mixed = c sigma_e theta_tilde^T omega, read off one monomial: d^2/(de_n dthetatilde_r) of
    # c (e^T P b0)(theta_tilde^T omega) is c P_nn r (omega's last entry r does not contain e); the remainder
    # below then shows that this c accounts for the whole mixed term
    coefficient = (sp.factor(sp.diff(mixed, s.e[s.n - 1], s.theta_tilde[s.n]) / (P[s.n - 1, s.n - 1] * s.r))
                   if mixed != 0 else sp.Integer(0))
    remainder = sp.expand(mixed - coefficient * sigma_e * regressor_term)
    return LyapunovRate(s, P, Gamma, s_hat, V, V_dot, dissipation, sigma_e, regressor_term, mixed, coefficient,
                        remainder)


def exact(value) -> sp.Expr:
    """A number as an exact sympy rational (``1.2 -> 6/5``, ``0.002 -> 1/500``)."""
    value = float(value)
    if not np.isfinite(value):
        raise MRACInputError("value", f"must be a finite number, got {value!r}")
    return sp.nsimplify(value, rational=True)


def _exact_matrix(values) -> sp.Matrix:
    arr = np.atleast_2d(np.asarray(values, dtype=float))
    return sp.Matrix(arr.shape[0], arr.shape[1], lambda i, j: exact(arr[i, j]))


def lyapunov_matrix(a_m, Q=None) -> sp.Matrix:
    """Solve ``A_m^T P + P A_m = -Q`` exactly for the companion ``A_m`` of ``a_m`` (Problem 4).

    The numbers are read as exact rationals and the ``n (n + 1) / 2`` unknowns
    of the symmetric ``P`` come from one linear solve, so ``a_m = (4, 4)``,
    ``Q = I`` gives ``P = [[9/8, 1/8], [1/8, 5/32]]`` exactly.

    Parameters
    ----------
    a_m : sequence of numbers or sympy expressions
    Q : (n, n) array_like, optional
        Identity by default.

    Raises
    ------
    MRACInputError
        When the solution is not unique or not positive definite (``A_m`` not Hurwitz), naming ``a_m``.
    """
    coefficients = [sp.sympify(c) if isinstance(c, sp.Basic) else exact(c) for c in a_m]
    n = len(coefficients)
    if n < 1:
        raise MRACInputError("a_m", "needs at least one coefficient")
    A_m = companion(coefficients)
    Qm = sp.eye(n) if Q is None else _exact_matrix(Q)
    if Qm.shape != (n, n):
        raise MRACInputError("Q", f"must be {n} x {n}, got {Qm.shape}")
    P = _symmetric("p", n)
    unknowns = sorted(P.free_symbols, key=str)
    solution = sp.solve(list(A_m.T * P + P * A_m + Qm), unknowns, dict=True)
    if len(solution) != 1:
        raise MRACInputError("a_m", "A_m^T P + P A_m = -Q has no unique solution (A_m must be Hurwitz)")
    P = P.subs(solution[0])
    if not P.is_positive_definite:
        raise MRACInputError("a_m", f"the solution P = {P.tolist()} is not positive definite: A_m must be Hurwitz "
                                    "(and Q positive definite)")
    return P


def closed_loop_rhs(n: int) -> tuple:
    """The closed loop's ``z_dot`` with every coefficient a symbol (``02``): the symbolic twin of the compiled RHS.

    Returns
    -------
    z_dot : sympy.Matrix
        ``[A_p x + b_p b0 u; A_m x_m + b_m b0 r; -s_b Gamma omega sigma_e]`` with
        ``u = theta_hat^T omega``, ``omega = [x; r]``, ``sigma_e = (x - x_m)^T P b0``.
    z : sympy.Matrix
        The state symbols ``[x, x_m, theta_hat]``.
    parameters : dict
        ``a_p, b_p, a_m, b_m, s_b`` symbols, ``P`` (symmetric) and ``Gamma`` (general) matrices of symbols, ``r``.
    """
    s = symbols_of_order(n)
    m = s.n + 1
    s_b = sp.Symbol("s_b", real=True)
    P = _symmetric("p", s.n)
    Gamma = sp.Matrix(m, m, lambda i, j: sp.Symbol(f"Gamma{i + 1}{j + 1}", real=True))
    omega = s.x.col_join(sp.Matrix([s.r]))
    u = (s.theta_hat.T * omega)[0]
    sigma_e = ((s.x - s.x_m).T * P * s.b0)[0]
    z_dot = (s.A_p * s.x + s.b_p * s.b0 * u).col_join(s.A_m * s.x_m + s.b_m * s.b0 * s.r).col_join(
        -s_b * Gamma * omega * sigma_e)
    z = s.x.col_join(s.x_m).col_join(s.theta_hat)
    parameters = dict(a_p=s.a_p, b_p=s.b_p, a_m=s.a_m, b_m=s.b_m, s_b=s_b, P=P, Gamma=Gamma, r=s.r)
    return z_dot, z, parameters


@dataclass(frozen=True)
class SymbolicRHS:
    """``z_dot = f(z, r)`` of one loop, from sympy's expressions (:func:`rhs_function`); call it like a function."""

    z_dot: sp.Matrix     #: the expressions with the loop's exact numbers, in z and r
    z: sp.Matrix
    r: sp.Symbol
    P: sp.Matrix         #: the exact Lyapunov matrix it uses
    function: object

    def __call__(self, z, r) -> np.ndarray:
        z = np.asarray(z, dtype=float).reshape(-1)
        return np.asarray(self.function(*z, float(r)), dtype=float).reshape(-1)

    def ode(self, command):
        """``fun(t, z)`` for ``scipy.integrate.solve_ivp``, with ``r = command.at(t)``."""
        return lambda t, z: self(z, command.at(t))


def rhs_function(spec) -> SymbolicRHS:
    """The closed-loop right-hand side of ``spec`` written by sympy and lambdified (``09_five_environments``).

    The coefficients of :func:`closed_loop_rhs` are replaced by the spec's
    numbers as exact rationals, ``P`` by the exact solution of
    :func:`lyapunov_matrix` (not the package's numerical ``P``), and the result
    is turned into numpy code with ``sympy.lambdify``.

    Parameters
    ----------
    spec : LoopSpec
        The lesson's loop: a spec that switches on an option (``spec.OPTIONS``) is refused, naming it.
    """
    require_lesson_loop(spec, "the symbolic environment (sympy)")
    z_dot, z, par = closed_loop_rhs(spec.order)
    n = spec.order
    P = lyapunov_matrix(spec.a_m, spec.Q_matrix)
    Gamma = _exact_matrix(spec.Gamma_matrix)
    values = {par["b_p"]: exact(spec.b_p), par["b_m"]: exact(spec.b_m), par["s_b"]: exact(spec.sign_b)}
    for i in range(n):
        values[par["a_p"][i]] = exact(spec.a_p[i])
        values[par["a_m"][i]] = exact(spec.a_m[i])
        for j in range(n):
            values[par["P"][i, j]] = P[i, j]
    for i in range(n + 1):
        for j in range(n + 1):
            values[par["Gamma"][i, j]] = Gamma[i, j]
    numeric = z_dot.xreplace(values)
    function = sp.lambdify(list(z) + [par["r"]], list(numeric), modules="numpy")
    return SymbolicRHS(numeric, z, par["r"], P, function)


def mixed_term_along(result) -> np.ndarray:
    """The mixed term sympy derives (:func:`lyapunov_rate`), evaluated along a simulated run.

    The run's own numbers (``b_p``, its sign, ``s_b``, ``P``, ``Gamma``) replace
    the symbols, so the result can be set beside the package's
    ``result.mixed_term``, ``(b_p - |b_p| s_b) sigma_e theta_tilde^T omega``
    (``04_wrong_sign``): the two agree when the factor the package uses is the one
    sympy derives.

    Parameters
    ----------
    result : SimulationResult
        A run with a diagonal ``Gamma``.
    """
    loop = result.loop
    Gamma = np.asarray(loop.Gamma, dtype=float)
    if np.count_nonzero(Gamma - np.diag(np.diag(Gamma))):
        raise MRACInputError("Gamma", "mixed_term_along evaluates the diagonal-Gamma derivation; use a diagonal Gamma")
    gain_sign = 1 if loop.plant.b_p > 0 else -1
    s_hat = "right" if loop.sign_b == gain_sign else "wrong"
    rate = lyapunov_rate(loop.order, gain_sign, s_hat)
    s = rate.symbols
    values = {rate.P[i, j]: float(loop.P[i, j]) for i in range(s.n) for j in range(s.n)}
    values.update({rate.Gamma[i, i]: float(Gamma[i, i]) for i in range(s.n + 1)})
    values[s.b_p] = float(loop.plant.b_p)
    term = sp.lambdify(list(s.e) + list(s.x_m) + list(s.theta_tilde) + [s.r], rate.mixed.xreplace(values), "numpy")
    value = term(*np.asarray(result.e).T, *np.asarray(result.xm).T, *np.asarray(result.theta_tilde).T,
                 np.asarray(result.r))
    return np.broadcast_to(np.asarray(value, dtype=float), np.shape(result.t)).copy()
