"""Simulating the closed loop: the result object, the two integrators and the flat entry point.

:func:`simulate_loop` integrates a :class:`~mrac_lesson.closed_loop.ClosedLoop`
with the lesson's fixed-step RK4 (section 8, ``dt = 0.002 s``) or with an
adaptive RK45 (``scipy.integrate.solve_ivp``, ``rtol = 1e-8``,
``atol = 1e-10``, the lesson's ode45 settings). :func:`simulate` is the same
with flat keyword arguments whose defaults are the lesson's example of
section 7.

Like ``solve_ivp``, a run never raises because the trajectory diverged: the
result's ``status`` and ``message`` say what happened, and every sample
computed before the divergence is kept.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .closed_loop import ClosedLoop
from .diagnostics import Diagnostics, compute_diagnostics
from .dynamics import STOP_BOUND, STOP_NONFINITE, closed_loop_rhs, rk4_integrate
from .errors import DivergenceError, MRACInputError
from .references import make_reference, sample_reference
from .validation import as_bound, as_positive_scalar

__all__ = ["SimulationResult", "simulate_loop", "simulate", "time_grid", "SOLVERS", "DEFAULT_BOUND"]

SOLVERS = ("rk4", "rk45")
#: A run stops when a component of z exceeds this magnitude (or turns non-finite).
DEFAULT_BOUND = 1e10
RK45_RTOL = 1e-8
RK45_ATOL = 1e-10

STATUS_SUCCESS = 0
STATUS_DIVERGED = 1
STATUS_FAILED = -1


def time_grid(t_final, dt):
    """Sample times ``0, h, ..., t_final`` with ``h <= dt`` dividing ``t_final`` into whole steps.

    ``h = dt`` whenever ``t_final / dt`` is a whole number (as in the lesson);
    otherwise ``h`` is the largest step below ``dt`` that lands on ``t_final``.
    """
    t_final = as_positive_scalar(t_final, "t_final")
    dt = as_positive_scalar(dt, "dt")
    if dt > t_final:
        raise MRACInputError("dt", f"must not exceed t_final = {t_final:g}, got {dt:g}")
    steps = int(np.ceil(t_final / dt - 1e-9))
    if steps > 50_000_000:
        raise MRACInputError("dt", f"gives {steps} steps; use a larger dt or a shorter t_final")
    return np.linspace(0.0, t_final, steps + 1), t_final / steps


@dataclass
class SimulationResult:
    """Trajectory of one run and the signals of the proof along it.

    Every array has one row per kept sample. The columns of ``z`` are
    ``[x, x_m, theta_hat]``.

    Attributes
    ----------
    t : ndarray
        Sample times, s.
    x, xm, e, theta : ndarray
        Plant state, model state, tracking error ``e = x - x_m`` and estimate ``theta_hat``.
    u, r : ndarray
        Control ``u = theta_hat^T omega`` and reference ``r``.
    sigma_e, theta_tilde, V, V_dot, dissipation, mixed_term : ndarray
        Diagnostics of lesson sections 5-6 (see :mod:`mrac_lesson.diagnostics`).
    status : int
        0 finished, 1 diverged (non-finite or beyond ``bound``), -1 the
        adaptive integrator failed.
    message : str
        What happened, in words, with the time of a divergence and its cause.
    t_stop : float or None
        Time of the first sample that was not finite or beyond the bound.
    stop_reason : {'nonfinite', 'bound', 'solver', None}
    sign_mismatch : bool
        The implemented sign contradicts ``sgn(b_p)``.
    """

    t: np.ndarray
    z: np.ndarray
    r: np.ndarray
    loop: ClosedLoop
    solver: str
    dt: float
    t_final: float
    status: int
    message: str
    t_stop: float | None = None
    stop_reason: str | None = None
    diagnostics: Diagnostics = field(init=False, repr=False)

    def __post_init__(self):
        self.diagnostics = compute_diagnostics(self.z, self.r, self.loop)

    # state blocks -------------------------------------------------------
    @property
    def n(self) -> int:
        return self.loop.order

    @property
    def x(self):
        return self.z[:, : self.n]

    @property
    def xm(self):
        return self.z[:, self.n: 2 * self.n]

    @property
    def e(self):
        return self.x - self.xm

    @property
    def theta(self):
        return self.z[:, 2 * self.n:]

    # diagnostics ----------------------------------------------------------
    @property
    def u(self):
        return self.diagnostics.u

    @property
    def sigma_e(self):
        return self.diagnostics.sigma_e

    @property
    def theta_tilde(self):
        return self.diagnostics.theta_tilde

    @property
    def V(self):
        return self.diagnostics.V

    @property
    def V_dot(self):
        return self.diagnostics.V_dot

    @property
    def dissipation(self):
        return self.diagnostics.dissipation

    @property
    def mixed_term(self):
        return self.diagnostics.mixed_term

    # summaries -------------------------------------------------------------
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
        """``||e(t_end)||`` at the last kept sample (the lesson prints it as 3.254382e-06)."""
        return float(np.linalg.norm(self.e[-1]))

    @property
    def final_theta(self):
        return self.theta[-1].copy()

    def summary(self) -> str:
        """The two lines printed by the lesson's programs, plus the status when it is not success."""
        lines = [
            f"Final tracking-error norm: {self.final_error_norm:.6e}",
            f"Final parameter estimate: [{', '.join(f'{v:.8f}' for v in self.final_theta)}]",
        ]
        if not self.success:
            lines.append(self.message)
        return "\n".join(lines)

    def to_csv(self, path):
        """Write the lesson's common CSV schema (see :mod:`mrac_lesson.export`)."""
        from .export import write_csv

        return write_csv(self, path)


def _stop_message(loop, t_stop, reason, bound, solver_message=""):
    what = {
        "nonfinite": "the state became non-finite",
        "bound": f"a state left the bound |z| <= {bound:g}",
        "solver": f"the adaptive integrator failed ({solver_message})",
    }[reason]
    cause = "; implemented sign opposite to sgn b_p" if loop.sign_mismatch else ""
    verb = "stopped" if reason == "solver" else "diverged"
    return f"Simulation {verb} at t = {t_stop:.3f} s: {what}{cause}."


def _run_rk4(loop, z0, reference, t, h, bound):
    r_grid = sample_reference(reference, np.linspace(0.0, t[-1], 2 * (t.size - 1) + 1))
    out = np.empty((t.size, z0.size))
    kept, code = rk4_integrate(z0, r_grid, h, loop.params, bound, out)
    reason = {STOP_NONFINITE: "nonfinite", STOP_BOUND: "bound"}.get(code)
    t_stop = float(t[kept]) if reason else None
    return t[:kept], out[:kept], r_grid[: 2 * kept: 2], reason, t_stop, ""


def _run_rk45(loop, z0, reference, t, bound):
    sample_reference(reference, t)  # reject a command that is not finite on the grid, as RK4 does
    params = loop.params

    def fun(time, z):
        dz = np.empty_like(z)
        closed_loop_rhs(z, float(reference(time)), params, dz)
        return dz

    def leaves_bound(time, z):
        return bound - np.max(np.abs(z)) if np.all(np.isfinite(z)) else -1.0

    leaves_bound.terminal = True
    leaves_bound.direction = -1
    with np.errstate(all="ignore"):
        sol = solve_ivp(fun, (0.0, t[-1]), z0, method="RK45", t_eval=t, rtol=RK45_RTOL, atol=RK45_ATOL,
                        events=leaves_bound)
    finite = np.all(np.isfinite(sol.y.T), axis=1)
    kept = int(np.argmin(finite)) if not finite.all() else finite.size
    times, z = sol.t[:kept], np.ascontiguousarray(sol.y.T[:kept])
    r = sample_reference(reference, times)
    if sol.status == 1:
        return times, z, r, "bound", float(sol.t_events[0][0]), ""
    if kept < finite.size:
        return times, z, r, "nonfinite", float(sol.t[kept]), ""
    if sol.status == -1:
        return times, z, r, "solver", float(t[min(kept, t.size - 1)]), sol.message
    return times, z, r, None, None, ""


def simulate_loop(loop: ClosedLoop, reference="step", x0=None, xm0=None, theta0=None, t_final=20.0, dt=0.002,
                  solver="rk4", bound=DEFAULT_BOUND, raise_on_divergence=False, ref_amplitude=1.0,
                  ref_frequency=0.2) -> SimulationResult:
    """Simulate ``loop`` from ``z(0) = [x0, xm0, theta0]`` under the command ``reference``.

    Parameters
    ----------
    loop : ClosedLoop
        Plant, model and controller.
    reference : str or callable
        ``'step'``, ``'sine'``, ``'square'``, ``'multisine'`` (scaled by
        ``ref_amplitude``, at ``ref_frequency`` Hz) or a vectorised ``r(t)``.
    x0, xm0, theta0 : array_like, optional
        Initial plant state (lesson: ``(0.7, -0.4)``), model state and
        estimate (both zero by default).
    t_final, dt : float
        Horizon and step, s. RK45 chooses its own steps and reports the
        solution on the same grid.
    solver : {'rk4', 'rk45'}
    bound : float
        The run stops when a component of ``z`` exceeds it in magnitude.
    raise_on_divergence : bool
        Raise :class:`~mrac_lesson.errors.DivergenceError` (holding the result)
        instead of returning a result with ``status = 1``.

    Returns
    -------
    SimulationResult
    """
    if solver not in SOLVERS:
        raise MRACInputError("solver", f"must be one of {', '.join(SOLVERS)}, got {solver!r}")
    bound = as_bound(bound)
    t, h = time_grid(t_final, dt)
    reference = make_reference(reference, ref_amplitude, ref_frequency)
    z0 = loop.initial_state(x0, xm0, theta0)
    if solver == "rk4":
        times, z, r, reason, t_stop, solver_message = _run_rk4(loop, z0, reference, t, h, bound)
    else:
        times, z, r, reason, t_stop, solver_message = _run_rk45(loop, z0, reference, t, bound)
    if reason is None:
        status, message = STATUS_SUCCESS, f"The run reached t_final = {t[-1]:g} s."
    else:
        status = STATUS_FAILED if reason == "solver" and not loop.sign_mismatch else STATUS_DIVERGED
        message = _stop_message(loop, t_stop, reason, bound, solver_message)
    result = SimulationResult(times, z, r, loop, solver, h, float(t[-1]), status, message, t_stop, reason)
    if raise_on_divergence and not result.success:
        raise DivergenceError(result)
    return result


def simulate(plant_a=(1.0, 1.2), model_a=(4.0, 4.0), bm=4.0, bp=2.0, sign=1.0, gamma=None, Q=None, x0=None,
             t_final=20.0, dt=0.002, solver="rk4", reference="step", **options) -> SimulationResult:
    """Simulate the sign-corrected MRAC loop; the defaults are the lesson's example (section 7).

    Plant ``x_dot = A_p x + b_p b0 u`` with ``A_p`` the companion matrix of
    ``plant_a`` (last row ``[-a_1, ..., -a_n]``), model ``x_m_dot = A_m x_m +
    b_m b0 r`` from ``model_a``, law ``theta_hat_dot = -sign Gamma omega
    e^T P b0`` with ``A_m^T P + P A_m = -Q``.

    Parameters
    ----------
    plant_a, model_a : sequence of float
        Companion coefficients; lesson: ``(1, 1.2)`` and ``(4, 4)``.
    bm, bp : float
        Model gain (4) and plant gain (2, nonzero; only the plant uses it).
    sign : {+1, -1}
        Implemented sign ``s_hat``; ``-1`` on ``bp > 0`` is the wrong-sign experiment.
    gamma : sequence or matrix, optional
        Adaptation gain; default ``diag(8, ..., 8, 5)`` (lesson: ``diag(8, 8, 5)``).
    Q : matrix, optional
        Lyapunov weight, default identity.
    x0 : sequence, optional
        Plant initial state, default ``(0.7, -0.4)`` (zero-padded for other orders).
    t_final, dt : float
        20 s and 0.002 s.
    solver : {'rk4', 'rk45'}
    reference : {'step', 'sine', 'square', 'multisine'} or callable
        Default the unit step.
    **options
        ``xm0``, ``theta0``, ``bound``, ``raise_on_divergence``,
        ``ref_amplitude``, ``ref_frequency``: see :func:`simulate_loop`.

    Returns
    -------
    SimulationResult
        With ``t, x, xm, e, theta, u`` as arrays (one row per sample) and the diagnostics.

    Examples
    --------
    >>> res = simulate()
    >>> f"{res.final_error_norm:.6e}"
    '3.254382e-06'
    """
    allowed = {"xm0", "theta0", "bound", "raise_on_divergence", "ref_amplitude", "ref_frequency"}
    unknown = set(options) - allowed
    if unknown:
        raise MRACInputError(sorted(unknown)[0], "is not a keyword of simulate()")
    loop = ClosedLoop.from_coefficients(plant_a, bp, model_a, bm, sign, gamma, Q)
    return simulate_loop(loop, reference, x0=x0, t_final=t_final, dt=dt, solver=solver, **options)
