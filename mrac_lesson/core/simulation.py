"""Simulating the closed loop: the result object, the two integrators and the entry point :func:`simulate`.

:func:`simulate_loop` integrates a :class:`~mrac_lesson.closed_loop.ClosedLoop`
with the lesson's fixed-step RK4 (``dt = 0.002 s``) or an adaptive RK45
(scipy's Dormand-Prince pair, ``rtol = 1e-8``, ``atol = 1e-10``, the lesson's
ode45 settings). :func:`simulate` is the same with the settings of a
:class:`~mrac_lesson.spec.LoopSpec` as keywords; its defaults are the lesson's
example (``05_second_order_example``).

Like ``scipy.integrate.solve_ivp``, a run never raises because the
trajectory went wrong: the result's ``status`` and ``message`` say what
happened, and every sample computed before a stop is kept. Both integrators
stop the same way:

* at the first sample of the output grid whose state is not finite, or has a
  component beyond ``bound`` (``t_stop`` is that sample's time; the samples
  before it are kept);
* RK4 also watches its own accuracy (``h rho``, the step against the loop's
  fastest rate along the run) and RK45 its work (at most ``RK45_MAX_STEPS``
  steps): both report a result they cannot vouch for as such, not as a
  divergence of the loop.
"""

from __future__ import annotations

import inspect
import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.integrate import RK45

from .closed_loop import ClosedLoop
from .diagnostics import SIGNALS, Diagnostics, compute_diagnostics
from .dynamics import STOP_BOUND, STOP_NONFINITE, announce_compile, closed_loop_rhs, rk4_run
from .errors import DivergenceError, MRACInputError, MRACWarning
from .references import sample_reference
from .spec import DEFAULT_BOUND, NUSSBAUM_FUNCTIONS, SOLVERS, LoopSpec, spec_from, with_spec_signature
from .values import ArrayValue, read_only

__all__ = ["SimulationResult", "simulate_loop", "simulate", "SOLVERS", "DEFAULT_BOUND", "STATUS_SUCCESS",
           "STATUS_DIVERGED", "STATUS_STEP_TOO_LARGE", "STATUS_FAILED", "H_RHO_LIMIT", "RK45_MAX_STEPS",
           "stop_reason", "energy_rose", "status_of", "disturbance_samples", "signal_samples", "nussbaum_values"]

RK45_RTOL = 1e-8
RK45_ATOL = 1e-10
#: Most steps an adaptive run may take before it stops with ``status = -1``.
RK45_MAX_STEPS = 20_000
#: Largest ``h rho`` (step times the loop's fastest rate along the run) for which RK4's numbers are trusted.
H_RHO_LIMIT = 0.5

STATUS_SUCCESS = 0
STATUS_DIVERGED = 1
STATUS_STEP_TOO_LARGE = 2
STATUS_FAILED = -1


@dataclass(frozen=True, eq=False)
class SimulationResult(ArrayValue):
    """Trajectory of one run and the signals of the proof along it.

    Every array has one row per kept sample and is read-only. The columns of
    ``z`` are ``[x, x_m, theta_hat]`` (then ``u_a`` with an actuator
    lag, and ``kappa`` last with the Nussbaum law). The signals of the proof (``u``, ``sigma_e``, ``V``, ...) are
    computed on first access.

    Attributes
    ----------
    t : ndarray
        Sample times, s.
    z, r : ndarray
        Augmented state and command at the samples.
    loop : ClosedLoop
        The loop that was simulated (``loop.spec`` holds every setting).
    status : int
        0 finished; 1 diverged (non-finite or beyond ``bound``); 2 the fixed
        step is too large for this loop (the numbers are not trustworthy,
        finished or not); -1 the adaptive integrator failed or used its step
        budget.
    message : str
        What happened, in words, with the time of a stop and its cause.
    t_stop : float or None
        Time of the first grid sample that was not kept.
    stop_reason : {'nonfinite', 'bound', 'step', 'solver', 'budget', None}
    h_rho : float
        Largest ``h rho`` met along an RK4 run (``nan`` for RK45), see :data:`H_RHO_LIMIT`.
    x, xm, e, theta : ndarray
        Plant state, model state, tracking error ``e = x - x_m`` and estimate ``theta_hat``.
    u, sigma_e, theta_tilde, V, V_dot, dissipation, mixed_term : ndarray
        The signals of ``03_adaptive_law_and_proof`` (see :mod:`mrac_lesson.diagnostics`).
    u_p, d, extra_term : ndarray
        What the plant receives, the disturbance and ``b_p sigma_e (u_p - u)``, the term the violations of
        ``12_beyond_the_theorem`` add to ``V_dot`` (``u_p = u``, ``d = 0``, ``extra_term = 0`` when they are off).
    leakage_term : ndarray
        ``-sigma_mod |b_p| theta_tilde^T theta_hat``, the term sigma-modification adds to ``V_dot`` (0 when off).
    nu, noise_term : ndarray
        The measurement noise at the samples and what it adds to ``V_dot`` (0 when off).
    kappa, N, nussbaum_term : ndarray or None
        With the Nussbaum law (``13_unknown_sign``): its gain's state ``kappa``, ``N(kappa)`` and the term
        ``(b_p N(kappa) - 1) kappa_dot / gamma`` of ``V_dot`` (``kappa`` and ``N`` are ``None`` without it).
    applied_theta, sign_term : ndarray
        The gains ``u = applied_theta^T omega`` applies (``theta_hat``; with the Nussbaum law ``N(kappa)
        theta_hat`` in tracking, ``[N(kappa), 0]`` in regulation; ``omega = [x + nu; r]``, the state as read)
        and the term of ``V_dot`` the sign decides (``mixed_term``, or ``nussbaum_term``).
    V_dot_terms : dict
        The terms above whose sum is ``V_dot`` along the run, by name.
    z_dot : ndarray
        The right-hand side at the samples.
    u_a : ndarray or None
        The actuator lag's state (``None`` without a lag).
    """

    t: np.ndarray
    z: np.ndarray
    r: np.ndarray
    loop: ClosedLoop
    status: int
    message: str
    t_stop: float | None = None
    stop_reason: str | None = None
    h_rho: float = float("nan")

    def __post_init__(self):
        for name in ("t", "z", "r"):
            object.__setattr__(self, name, read_only(getattr(self, name)))

    # settings ----------------------------------------------------------------------------------------------
    @property
    def spec(self) -> LoopSpec:
        return self.loop.spec

    @property
    def n(self) -> int:
        return self.loop.order

    @property
    def solver(self) -> str:
        return self.spec.solver

    @property
    def dt(self) -> float:
        """The step of the output grid (the RK4 step)."""
        return self.spec.h

    @property
    def t_final(self) -> float:
        return self.spec.t_final

    # state blocks --------------------------------------------------------------------------------------------
    @property
    def x(self):
        return self.z[:, : self.n]

    @property
    def xm(self):
        return self.z[:, self.n: 2 * self.n]

    @cached_property
    def e(self):
        return read_only(self.x - self.xm)

    @property
    def theta(self):
        return self.z[:, 2 * self.n: 3 * self.n + 1]

    @property
    def u_a(self):
        return self.z[:, 3 * self.n + 1] if self.spec.tau_a is not None else None

    @cached_property
    def d(self):
        """The input disturbance at the samples (zeros without one)."""
        return read_only(signal_samples(self.spec.disturbance_signal(), self.t))

    @cached_property
    def nu(self):
        """The measurement noise at the samples (zeros without it)."""
        return read_only(signal_samples(self.spec.noise_signal(), self.t))

    @property
    def kappa(self):
        """The Nussbaum gain's state ``kappa`` at the samples (``None`` without the Nussbaum law)."""
        return self.z[:, -1] if self.spec.nussbaum is not None else None

    @cached_property
    def N(self):
        """``N(kappa)`` at the samples (``None`` without the Nussbaum law)."""
        if self.spec.nussbaum is None:
            return None
        return read_only(nussbaum_values(self.kappa, self.spec.nussbaum.function))

    @cached_property
    def applied_theta(self):
        """The gains the controller applies to ``omega``, ``u = applied_theta^T omega``: ``theta_hat`` for the
        lesson's law (``03_adaptive_law_and_proof``); with the Nussbaum law (``13_unknown_sign``)
        ``N(kappa) theta_hat`` (tracking) or ``[N(kappa), 0]`` (regulation, ``u = N(kappa) x``). With measurement
        noise ``omega`` is the regressor as the controller reads it, ``[x + nu; r]``."""
        if self.spec.nussbaum is None:
            return self.theta
        if self.spec.nussbaum.law == "regulation":
            gains = np.zeros_like(self.theta)
            gains[:, 0] = self.N
            return read_only(gains)
        with np.errstate(all="ignore"):   # a diverged run's last, rejected sample may hold inf
            return read_only(self.N[:, None] * self.theta)

    @property
    def sign_term(self):
        """The term of ``V_dot`` that the sign decides: ``mixed_term`` for the lesson's law (0 with the right
        sign, ``04_wrong_sign``), ``nussbaum_term`` with the Nussbaum law (``13_unknown_sign``)."""
        return self.nussbaum_term if self.spec.nussbaum is not None else self.mixed_term

    # diagnostics, on first access -----------------------------------------------------------------------------
    @cached_property
    def diagnostics(self) -> Diagnostics:
        return compute_diagnostics(self.z, self.r, self.loop, disturbance_samples(self.spec, self.t))

    # u, sigma_e, theta_tilde, V, V_dot, the terms of V_dot, ...: one property per signal of the diagnostics,
    # added below the class from their names

    @property
    def V_dot_terms(self) -> dict:
        """The terms whose sum is ``V_dot`` (``dissipation``, ``mixed_term``, ``extra_term``, ``leakage_term``,
        ``noise_term``, ``nussbaum_term``)."""
        return self.diagnostics.V_dot_terms

    # summaries ------------------------------------------------------------------------------------------------
    @property
    def success(self) -> bool:
        return self.status == STATUS_SUCCESS

    @property
    def diverged(self) -> bool:
        return self.status == STATUS_DIVERGED

    @property
    def sign_mismatch(self) -> bool:
        return self.loop.sign_mismatch

    @property
    def theta_star(self):
        return self.loop.theta_star

    @property
    def P(self):
        return self.loop.P

    @property
    def final_error_norm(self) -> float:
        """``||e(t_end)||`` at the last kept sample (3.254382e-06 for the lesson's example)."""
        return float(np.linalg.norm(self.e[-1]))

    @property
    def final_theta(self):
        return self.theta[-1].copy()

    def summary(self) -> str:
        """The two lines printed by the lesson's programs, plus the message when the run did not succeed."""
        lines = [
            f"Final tracking-error norm: {self.final_error_norm:.6e}",
            f"Final parameter estimate: [{', '.join(f'{v:.8f}' for v in self.final_theta)}]",
        ]
        if not self.success:
            lines.append(self.message)
        return "\n".join(lines)

    def to_csv(self, path):
        """Write the lesson's common CSV schema (see :mod:`mrac_lesson.export`), atomically."""
        from .export import write_csv

        return write_csv(self, path)


def nussbaum_values(kappa, function: str) -> np.ndarray:
    """``N(kappa)`` on an array, for one of :data:`~mrac_lesson.spec.NUSSBAUM_FUNCTIONS` (the kernels'
    :func:`~mrac_lesson.dynamics.nussbaum_value`, in numpy)."""
    kappa = np.asarray(kappa, dtype=float)
    code = NUSSBAUM_FUNCTIONS.index(function)
    return kappa * kappa * np.cos(kappa) if code == 0 else kappa * np.cos(kappa) if code == 1 else kappa * kappa


def _signal(name):
    return property(lambda self: getattr(self.diagnostics, name),
                    doc=f"``{name}`` at the samples (:mod:`mrac_lesson.diagnostics`, computed on first access).")


for _name in SIGNALS:
    setattr(SimulationResult, _name, _signal(_name))
del _name


# ----------------------------------------------------------------------------------------------------------------
# The two integrators. Each returns (times, z, reason, t_stop, detail, h_rho).

def signal_samples(signal, t) -> np.ndarray:
    """A validated signal (a :class:`~mrac_lesson.references.Reference`) at the times ``t``; zeros for ``None``."""
    return np.zeros(np.size(t)) if signal is None else sample_reference(signal, t)


def disturbance_samples(spec, t) -> np.ndarray:
    """The kernels' ``d`` at the times ``t``: the disturbance, or the measurement noise when ``noise`` is on
    (:meth:`~mrac_lesson.spec.LoopSpec.channel_signal`); zeros when neither is."""
    return signal_samples(spec.channel_signal(), t)


def _run_rk4(loop, spec, command, t):
    steps = t.size - 1
    half_grid = np.linspace(0.0, t[-1], 2 * steps + 1)
    r_grid = sample_reference(command, half_grid)
    d_grid = disturbance_samples(spec, half_grid)
    out = np.empty((t.size, spec.state_size))
    done = announce_compile(rk4_run, "the simulation kernel")
    kept, code, _, _, _, h_rho, _ = rk4_run(spec.initial_state(), r_grid, 1.0, d_grid, spec.h, steps, loop.params,
                                            finite_bound(spec.bound), np.inf, out)
    done()
    reason = None if kept == t.size else stop_reason(
        code, not spec.V_bounded, h_rho, out[kept],
        lambda: energy_rose(loop, out[0], out[kept], r_grid[0], r_grid[2 * kept]))
    t_stop = float(t[kept]) if reason else None
    return _trimmed(t, kept), _trimmed(out, kept), reason, t_stop, "", float(h_rho)


def _trimmed(out, kept):
    """The first ``kept`` rows, copied when they are fewer than the buffer (a stopped run frees the rest)."""
    return out if kept == out.shape[0] else out[:kept].copy()


def finite_bound(bound: float) -> float:
    """``bound`` capped at the largest float, so that a bound of ``inf`` still stops on ``inf`` and ``nan``."""
    return min(bound, float(np.finfo(float).max))


def stop_reason(code, sign_mismatch, h_rho, z_rejected, energy_rose):
    """Why an RK4 run stopped: ``'nonfinite'`` or ``'bound'`` (the loop diverged), or ``'step'`` (the step's fault).

    With the right sign the exact solution keeps ``V(t) <= V(0)`` (``03_adaptive_law_and_proof``), so a
    rejected sample whose ``V`` is above ``V(0)``, or not finite, reached with ``h rho`` beyond
    :data:`H_RHO_LIMIT`, was produced by a step too large for the loop, not by the loop. With the wrong
    sign (``sign_mismatch``; :func:`simulate` passes it for the Nussbaum law too, whose ``V`` may rise: any
    loop without the bound ``V(t) <= V(0)``) no such bound holds and a stop is a divergence; with a fine step
    it is what it says (a state left the bound, or overflowed). ``energy_rose()`` (see :func:`energy_rose`) is called only in the
    case that needs ``V``, so a sweep builds a run's loop only then.
    """
    reason = {STOP_NONFINITE: "nonfinite", STOP_BOUND: "bound"}.get(int(code))
    if reason is None or sign_mismatch or not h_rho > H_RHO_LIMIT:
        return reason
    if not np.all(np.isfinite(z_rejected)):
        return "step"
    return "step" if energy_rose() else reason


def energy_rose(loop, z0, z_rejected, r0, r_rejected) -> bool:
    """Whether ``V`` at the rejected sample is above ``V(0)`` (beyond rounding)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MRACWarning)  # only V of two samples is wanted here
        V = compute_diagnostics(np.vstack([z0, z_rejected]), np.array([r0, r_rejected]), loop).V  # V needs no d
    return not V[1] <= V[0] * (1.0 + 1e-6) + 1e-300


def _run_rk45(loop, spec, command, t):
    sample_reference(command, t)  # a command that is not finite on the grid is refused, as for RK4
    params = loop.params
    bound = finite_bound(spec.bound)
    disturbance = spec.channel_signal()  # the disturbance, or the measurement noise
    if disturbance is not None:
        sample_reference(disturbance, t)  # as for the command: refused now if not finite on the grid

    def fun(time, z):
        dz = np.empty_like(z)
        closed_loop_rhs(z, command.at(time), params, dz, 0.0 if disturbance is None else disturbance.at(time))
        return dz

    z0 = spec.initial_state()
    out = np.empty((t.size, z0.size))
    out[0] = z0
    filled = 1
    reason, detail = None, ""
    with np.errstate(all="ignore"):
        solver = RK45(fun, 0.0, z0, float(t[-1]), rtol=RK45_RTOL, atol=RK45_ATOL)
        steps = 0
        while solver.status == "running" and reason is None:
            if steps >= RK45_MAX_STEPS:
                reason = "budget"
                break
            message = solver.step()
            steps += 1
            if solver.status == "failed":
                reason, detail = "solver", message or "step size too small"
                break
            upto = int(np.searchsorted(t, solver.t, side="right"))
            if upto > filled:
                block = solver.dense_output()(t[filled:upto]).T
                bad = ~np.all(np.abs(block) <= bound, axis=1)
                if bad.any():
                    first = int(np.argmax(bad))
                    out[filled:filled + first] = block[:first]
                    filled += first
                    reason = "bound" if np.all(np.isfinite(block[first])) else "nonfinite"
                    break
                out[filled:upto] = block
                filled = upto
            if not np.all(np.abs(solver.y) <= bound):
                reason = "bound" if np.all(np.isfinite(solver.y)) else "nonfinite"
    if reason is not None and filled == t.size:  # the last step went wrong after the last grid sample
        reason = None
    t_stop = float(t[filled]) if reason else None
    return _trimmed(t, filled), _trimmed(out, filled), reason, t_stop, detail, float("nan")


def status_of(reason) -> int:
    """The ``status`` code of a stop reason (``None`` is success)."""
    return {None: STATUS_SUCCESS, "nonfinite": STATUS_DIVERGED, "bound": STATUS_DIVERGED,
            "step": STATUS_STEP_TOO_LARGE}.get(reason, STATUS_FAILED)


def _stop_message(spec, reason, t_stop, detail, h_rho):
    where = f"at t = {t_stop:.3f} s" if t_stop is not None else ""
    mismatch = "; implemented sign opposite to sgn b_p" if spec.sign_mismatch else ""
    suggestion = _dt_suggestion(spec, h_rho)
    if reason == "nonfinite":
        return f"Simulation diverged {where}: the state became non-finite{mismatch}."
    if reason == "bound":
        return f"Simulation diverged {where}: a state left the bound |z| <= {spec.bound:g}{mismatch}."
    if reason == "step":
        return (f"Simulation stopped {where}: step too large for these gains (h rho = {h_rho:.3g}); the loop itself "
                f"is stable with this sign (V(t) <= V(0)), the RK4 step is not: {suggestion}.")
    if reason == "solver":
        return f"Simulation stopped {where}: the adaptive integrator failed ({detail}){mismatch}."
    if reason == "budget":
        return (f"Simulation stopped {where}: RK45 used its budget of {RK45_MAX_STEPS:,} steps (the loop is too fast "
                f"or too stiff for this horizon){mismatch}.")
    return f"The run reached t_final = {spec.t_final:g} s."


def _dt_suggestion(spec, h_rho) -> str:
    if np.isfinite(h_rho) and h_rho > 0:
        return f"try dt <= {spec.h * H_RHO_LIMIT / h_rho:.2g} or solver='rk45'"
    return "try a smaller dt or solver='rk45'"


def simulate_loop(loop: ClosedLoop, raise_on_divergence: bool = False) -> SimulationResult:
    """Simulate ``loop`` with the settings of ``loop.spec`` (initial state, horizon, solver, command, bound).

    Parameters
    ----------
    loop : ClosedLoop
    raise_on_divergence : bool
        Raise :class:`~mrac_lesson.errors.DivergenceError` (holding the
        result) instead of returning a result whose ``status`` is not 0.

    Returns
    -------
    SimulationResult
    """
    if not isinstance(loop, ClosedLoop):
        raise MRACInputError("loop", "must be a ClosedLoop (ClosedLoop.from_spec(...))")
    spec = loop.spec
    command = spec.command()
    t = spec.time_grid()
    run = _run_rk4 if spec.solver == "rk4" else _run_rk45
    times, z, reason, t_stop, detail, h_rho = run(loop, spec, command, t)
    r = sample_reference(command, times)
    if reason is None and h_rho > H_RHO_LIMIT:
        message = (f"The run reached t_final = {spec.t_final:g} s, but with a step too large for these gains "
                   f"(h rho = {h_rho:.3g} > {H_RHO_LIMIT}): the numbers are not trustworthy; "
                   f"{_dt_suggestion(spec, h_rho)}.")
        reason = "step"
    else:
        message = _stop_message(spec, reason, t_stop, detail, h_rho)
    status = status_of(reason)
    result = SimulationResult(times, z, r, loop, status, message, t_stop, reason, h_rho)
    if raise_on_divergence and not result.success:
        raise DivergenceError(result)
    return result


_RAISE = inspect.Parameter("raise_on_divergence", inspect.Parameter.KEYWORD_ONLY, default=False)


@with_spec_signature(extra=[_RAISE])
def simulate(spec: LoopSpec | None = None, *, raise_on_divergence: bool = False, **changes) -> SimulationResult:
    """Simulate the sign-corrected MRAC loop; the defaults are the lesson's example (``05_second_order_example``).

    Plant ``x_dot = A_p x + b_p b0 u`` with ``A_p`` the companion matrix of
    ``a_p`` (last row ``[-a_1, ..., -a_n]``), model ``x_m_dot = A_m x_m +
    b_m b0 r`` from ``a_m``, law ``u = theta_hat^T omega``,
    ``theta_hat_dot = -s_b Gamma omega e^T P b0`` with ``A_m^T P + P A_m = -Q`` (``- sigma_mod Gamma theta_hat``
    with sigma-modification; with ``nussbaum``, the Nussbaum law of ``13_unknown_sign`` in place of ``s_b``).

    Parameters
    ----------
    spec : LoopSpec, optional
        The settings to start from (default :data:`~mrac_lesson.spec.LESSON_EXAMPLE`).
    raise_on_divergence : bool
        Raise :class:`~mrac_lesson.errors.DivergenceError` instead of returning a result that did not succeed.
    **changes
        Any setting of :class:`~mrac_lesson.spec.LoopSpec`: ``a_p, b_p, a_m, b_m, sign_b, Gamma, Q, x0,
        xm0, theta0, t_final, dt, solver, reference, ref_amplitude, ref_frequency, bound``, and the
        options, off by default (``spec.OPTIONS``: the violations of the theorem's hypotheses and the
        modifications of the law of ``12_beyond_the_theorem``, the Nussbaum law of ``13_unknown_sign``). An
        unknown keyword is an
        :class:`~mrac_lesson.errors.MRACInputError` naming it.

    Returns
    -------
    SimulationResult
        With ``t, x, xm, e, theta, u`` as arrays (one row per sample), the diagnostics, ``status`` and ``message``.

    Examples
    --------
    >>> res = simulate()
    >>> f"{res.final_error_norm:.6e}"
    '3.254382e-06'
    >>> simulate(sign_b=-1).message
    'Simulation diverged at t = 1.436 s: a state left the bound |z| <= 1e+10; implemented sign opposite to sgn b_p.'
    """
    return simulate_loop(ClosedLoop(spec_from(spec, changes)), raise_on_divergence=raise_on_divergence)
