"""Beyond the theorem: what a disturbance, a saturating or a lagging actuator does to the loop (``12_beyond_the_theorem``).

The lesson's theorem assumes that the plant receives exactly ``u = theta_hat^T omega``. The loop's options
``disturbance``, ``u_max`` and ``tau_a`` (all off by default, simulated in the one right-hand side
:func:`~mrac_lesson.dynamics.closed_loop_rhs`) let the plant receive ``u_p`` instead; the diagnostics then
carry the one extra term of the energy bookkeeping, ``extra_term = b_p sigma_e (u_p - u)``, so that
``V_dot = dissipation + mixed_term + extra_term`` along every trajectory. This module holds the helpers the
notebook ``12_beyond_the_theorem`` calls:

* :func:`tuned_start` -- the loop started at rest at the set point of a step command, with the matching
  parameters (the tuned equilibrium), so that only the violation can move it;
* :func:`jacobian` and :func:`linear_growth_rate` -- the linearisation of the one right-hand side at that
  equilibrium, the fastest growth rate of a small deviation;
* :func:`lag_stability_map` -- a sweep over (actuator lag ``tau_a``, scale of ``Gamma``) of how far the
  estimates are thrown from the tuned values, with the linearisation's verdict at each point
  (:class:`LagStabilityMap`). Past the boundary the tuned equilibrium loses local stability: the kick grows
  into an oscillation that throws the estimates far from ``theta*``, where the run may settle again (the
  lesson's plant does) or diverge; a run is classed by where its estimates end (``held`` near ``theta*`` or
  ``thrown``), not called "unstable";
* :func:`saturated` -- where the actuator limit binds;
* :func:`plot_stability_map`, :func:`plot_energy_budget`, :func:`plot_saturation` -- figures on axes the
  caller owns (no pyplot).

None of this is part of the lesson's theorem. The lesson leaves projection, normalisation, leakage, dead zones
and saturation compensation to later chapters; the particular forms the notebook names (sigma- and
e-modification, anti-windup, hedging) are the suite's examples of them.

Every size a caller can pass is bounded and refused up front, naming the parameter: at most
:data:`MAX_MAP_LAGS` lags and :data:`MAX_MAP_POINTS` points per map, :data:`MAX_FREQUENCY_POINTS`
frequencies per response, and a bisection whose ``rel_tol``, ``lo`` and ``hi`` keep it to at most
:data:`MAX_BISECTION_STEPS` steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.batch import BatchResult, simulate_batch
from ..core.closed_loop import ClosedLoop
from ..core.dynamics import closed_loop_rhs
from ..core.errors import MRACInputError
from ..widgets.plotting import TIME_LABEL
from ..core.simulation import STATUS_DIVERGED, STATUS_SUCCESS, SimulationResult
from ..core.spec import LoopSpec, spec_from
from ..core.validation import as_finite_scalar, as_finite_vector, as_positive_scalar, is_whole_number, short_repr

__all__ = ["tuned_start", "set_point", "jacobian", "linear_modes", "linear_growth_rate", "input_to_sigma", "LagStabilityMap", "lag_stability_map",
           "gain_boundary", "saturated", "plot_stability_map", "plot_energy_budget", "plot_saturation", "DEPARTURE_TOLERANCE",
           "GROWTH_TOLERANCE", "MAX_MAP_LAGS", "MAX_MAP_POINTS", "MAX_FREQUENCY_POINTS", "MAX_BISECTION_STEPS"]

#: A run counts as thrown when its estimates end farther from ``theta*`` than this fraction of ``||theta*||``.
DEPARTURE_TOLERANCE = 0.1
#: The linearisation counts as unstable when its fastest growth rate exceeds this (1/s); the equilibria form a
#: family (zero eigenvalues), so the rate of a stable point is zero up to rounding.
GROWTH_TOLERANCE = 1e-6
#: Most actuator lags in one :func:`lag_stability_map` (each is one batch and one bisection).
MAX_MAP_LAGS = 50
#: Most points (lags times Gamma scales) in one :func:`lag_stability_map` (each is a run and a linearisation).
MAX_MAP_POINTS = 2000
#: Most frequencies at which :func:`input_to_sigma` evaluates the response.
MAX_FREQUENCY_POINTS = 100_000
#: Most bisection steps of :func:`gain_boundary` (``rel_tol = 1e-9`` over ``[1e-2, 1e4]`` needs 34; the widest
#: float64 bracket at the smallest ``rel_tol`` needs 51).
MAX_BISECTION_STEPS = 100
#: Smallest relative tolerance of :func:`gain_boundary`: closer, the bisection's midpoints repeat in float64.
MIN_REL_TOL = 1e-12


def _spec(spec, changes) -> LoopSpec:
    return spec_from(spec, changes)


def set_point(spec: LoopSpec | None = None) -> np.ndarray:
    """The reference model's rest state under the step command ``r = ref_amplitude``: ``x_m = -A_m^-1 b0 b_m r``.

    Raises :class:`~mrac_lesson.MRACInputError` (``'reference'``) unless the command is the step.
    """
    spec = _spec(spec, None)
    if spec.reference != "step":
        raise MRACInputError("reference", f"the set point needs the step command, got {short_repr(spec.reference)}")
    loop = ClosedLoop(spec)
    b0 = np.zeros(spec.order)
    b0[-1] = 1.0
    return -np.linalg.solve(loop.model.A_m, b0 * loop.model.b_m * spec.ref_amplitude)


def tuned_start(spec: LoopSpec | None = None, **changes) -> LoopSpec:
    """``spec`` started at the tuned equilibrium: ``x(0) = x_m(0) =`` :func:`set_point`, ``theta_hat(0) = theta*``.

    With every violation off nothing moves from there (``e = 0`` so ``theta_hat_dot = 0``). With an actuator
    lag the lag state starts at ``u_a(0) = 0`` (the loop's convention), not at the ``u`` the set point needs:
    the start is then a kick of the actuator, the deviation whose fate ``12_beyond_the_theorem`` watches.
    """
    spec = _spec(spec, changes)
    x_eq = set_point(spec)
    theta_star = ClosedLoop(spec).theta_star
    return spec.replace(x0=tuple(x_eq), xm0=tuple(x_eq), theta0=tuple(theta_star))


def _equilibrium(spec: LoopSpec):
    """The tuned equilibrium ``z`` (with ``u_a = u`` there when the loop has a lag) and the command ``r``."""
    loop = ClosedLoop(spec)
    x_eq = set_point(spec)
    r = spec.ref_amplitude
    theta = loop.theta_star
    z = np.concatenate([x_eq, x_eq, theta])
    if spec.tau_a is not None:
        u_eq = float(theta[:-1] @ x_eq + theta[-1] * r)
        z = np.append(z, min(max(u_eq, -np.inf if spec.u_max is None else -spec.u_max),
                             np.inf if spec.u_max is None else spec.u_max))
    return loop, z, r


def jacobian(loop: ClosedLoop, z, r: float, d: float = 0.0, step: float = 1e-6) -> np.ndarray:
    """``d z_dot / d z`` of :func:`~mrac_lesson.dynamics.closed_loop_rhs` at ``z`` by central differences.

    The right-hand side is polynomial of degree two in ``z`` (away from a binding saturation), so central
    differences are exact up to rounding.

    Parameters
    ----------
    loop : ClosedLoop
    z : array
        Augmented state (``3n + 1`` entries, ``3n + 2`` with an actuator lag).
    r, d : float
        Command and input disturbance, held fixed.
    step : float
        Difference step.
    """
    if not isinstance(loop, ClosedLoop):
        raise MRACInputError("loop", f"must be a ClosedLoop (ml.ClosedLoop(spec)), got {short_repr(loop)}")
    z = as_finite_vector(z, "z")
    m = z.size
    expected = 3 * loop.order + (2 if loop.spec.tau_a is not None else 1)
    if m != expected:
        raise MRACInputError("z", f"must have {expected} entries for this loop, got {m}")
    r, d = as_finite_scalar(r, "r"), as_finite_scalar(d, "d")
    step = as_positive_scalar(step, "step")
    J = np.empty((m, m))
    plus, minus = np.empty(m), np.empty(m)
    for j in range(m):
        zp, zm = z.copy(), z.copy()
        zp[j] += step
        zm[j] -= step
        closed_loop_rhs(zp, float(r), loop.params, plus, float(d))
        closed_loop_rhs(zm, float(r), loop.params, minus, float(d))
        J[:, j] = (plus - minus) / (2.0 * step)
    return J


def linear_modes(spec: LoopSpec | None = None, **changes) -> np.ndarray:
    """Eigenvalues of :func:`jacobian` at the tuned equilibrium, the fastest-growing first (``12_beyond_the_theorem``).

    A small deviation ``delta z`` from the tuned point evolves like ``exp(lambda t)`` along each mode; the
    equilibria form a family, so some eigenvalues are zero.
    """
    spec = _spec(spec, changes)
    loop, z, r = _equilibrium(spec)
    eig = np.linalg.eigvals(jacobian(loop, z, r))
    return eig[np.lexsort((-np.abs(eig.imag), -eig.real))]


def linear_growth_rate(spec: LoopSpec | None = None, **changes) -> float:
    """Fastest growth rate (1/s) of a small deviation from the tuned equilibrium: ``max Re`` of :func:`linear_modes`.

    At most zero (up to rounding, :data:`GROWTH_TOLERANCE`) means the tuned loop is locally stable; the
    equilibria form a family, so there are zero eigenvalues. ``12_beyond_the_theorem`` uses it to check
    the boundary that :func:`lag_stability_map` finds by simulation.
    """
    return float(linear_modes(spec, **changes)[0].real)


def input_to_sigma(spec: LoopSpec | None = None, w=None, **changes) -> np.ndarray:
    """Frequency response, at ``w`` (rad/s), from an input added to ``u`` to ``sigma_e``, in the tuned loop.

    With ``theta_hat`` frozen at ``theta*`` the plant, fed back by ``theta_x*`` through the actuator
    ``L(s) = 1 / (tau_a s + 1)`` (``L = 1`` without a lag), gives
    ``G(s) = b_p P b0' (s I - A_p - b_p b0 theta_x*' L(s))^-1 b0 L(s)``; without a lag this is
    ``b_p b0' P (s I - A_m)^-1 b0``, whose real part ``|b_p|``-signed is positive at every frequency
    (the proof's cancellation in the frequency domain). ``12_beyond_the_theorem`` finds where the lag
    pushes its phase past -90 degrees.
    """
    spec = _spec(spec, changes)
    loop = ClosedLoop(spec)
    w = as_finite_vector(w if w is not None else np.logspace(-2, 3, 500), "w")
    if w.size > MAX_FREQUENCY_POINTS:
        raise MRACInputError("w", f"holds {w.size:,} frequencies; at most {MAX_FREQUENCY_POINTS:,} are evaluated "
                                  "in one call")
    n = spec.order
    b0 = np.zeros(n)
    b0[-1] = 1.0
    A_p, b_p, theta_x = loop.plant.A_p, loop.plant.b_p, loop.theta_star[:n]
    out = np.empty(w.size, dtype=complex)
    for k, wk in enumerate(w):
        s = 1j * wk
        L = 1.0 if spec.tau_a is None else 1.0 / (spec.tau_a * s + 1.0)
        M = s * np.eye(n) - A_p - b_p * L * np.outer(b0, theta_x)
        out[k] = b_p * L * (loop.Pb0 @ np.linalg.solve(M, b0))
    return out


@dataclass(frozen=True)
class LagStabilityMap:
    """Result of :func:`lag_stability_map`: rows are ``tau_a`` values, columns ``Gamma`` scales.

    Attributes
    ----------
    spec : LoopSpec
        The tuned start that every run shares (its ``tau_a`` is the first row's).
    tau_a : (T,) ndarray
        Actuator time constants (s).
    gamma_scale : (G,) ndarray
        Factors multiplying ``spec.Gamma_matrix``.
    departure : (T, G) ndarray
        ``||theta_hat(t_final) - theta*||``: how far the run threw the estimates from the tuned values (a run
        thrown past the boundary may settle at its new estimate: the lesson's plant does).
    peak_e : (T, G) ndarray
        Largest ``|e_i|`` of each run.
    final_error_norm : (T, G) ndarray
        ``||e(t_final)||`` of each run (small for a run that settled, at ``theta*`` or at a new estimate).
    status : (T, G) ndarray of int
        The runs' status (0 finished, 1 diverged, 2 step too large for RK4: numbers not trusted).
    growth_rate : (T, G) ndarray
        :func:`linear_growth_rate` at each point: positive where the tuned equilibrium is locally unstable.
    gain_boundary : (T,) ndarray
        Per ``tau_a``: the ``Gamma`` scale where the linearisation starts to grow (:func:`gain_boundary`,
        between grid points).
    tolerance : float
        Departure beyond which a run counts as thrown (:data:`DEPARTURE_TOLERANCE` times ``||theta*||``
        unless given).
    """

    spec: LoopSpec
    tau_a: np.ndarray
    gamma_scale: np.ndarray
    departure: np.ndarray
    peak_e: np.ndarray
    final_error_norm: np.ndarray
    status: np.ndarray
    growth_rate: np.ndarray
    gain_boundary: np.ndarray
    tolerance: float

    @property
    def trusted(self) -> np.ndarray:
        """Runs whose numbers RK4 vouches for (finished or diverged, not 'step too large')."""
        return (self.status == STATUS_SUCCESS) | (self.status == STATUS_DIVERGED)

    @property
    def held(self) -> np.ndarray:
        """Trusted runs that finished with the estimates still near the tuned values (within ``tolerance``)."""
        return (self.status == STATUS_SUCCESS) & (self.departure < self.tolerance)

    @property
    def thrown(self) -> np.ndarray:
        """Trusted runs that diverged or threw the estimates beyond ``tolerance`` (where they may settle)."""
        return self.trusted & ~self.held

    @property
    def linear_unstable(self) -> np.ndarray:
        """Points where the linearisation has a growing mode: the tuned equilibrium is locally unstable."""
        return self.growth_rate > GROWTH_TOLERANCE

    def boundary(self) -> np.ndarray:
        """Per ``tau_a``: the smallest ``Gamma`` scale whose run is thrown (``nan`` if none)."""
        return self._first(self.thrown)

    def linear_boundary(self) -> np.ndarray:
        """Per ``tau_a``: the smallest ``Gamma`` scale where the linearisation grows (``nan`` if none)."""
        return self._first(self.linear_unstable)

    def _first(self, mask) -> np.ndarray:
        out = np.full(self.tau_a.size, np.nan)
        for i, row in enumerate(mask):
            if row.any():
                out[i] = self.gamma_scale[np.argmax(row)]
        return out


def lag_stability_map(tau_a, gamma_scale, spec: LoopSpec | None = None, *, tolerance: float | None = None,
                      progress=False, **changes) -> LagStabilityMap:
    """Sweep an actuator lag against the adaptation gain, from the tuned start (``12_beyond_the_theorem``).

    For every ``tau_a`` (one :func:`~mrac_lesson.simulate_batch` each, since the lag is a shared setting) and
    every factor ``g`` of ``gamma_scale``, the loop :func:`tuned_start` (the step command, the set point,
    ``theta_hat(0) = theta*``, the actuator at rest) runs with ``Gamma = g * spec.Gamma_matrix``. A stable
    loop absorbs the actuator's kick and its estimates barely move; past the boundary the tuned equilibrium
    is locally unstable, and the kick grows into an oscillation that throws the estimates away from
    ``theta*`` (the run may settle there, or diverge). The departure of the
    estimates is measured, and :func:`linear_growth_rate` gives the linearisation's verdict at each point.

    Parameters
    ----------
    tau_a : sequence of float
        Actuator time constants (s), each positive; at most :data:`MAX_MAP_LAGS`.
    gamma_scale : sequence of float
        Positive factors of the base adaptation gain ``spec.Gamma_matrix``; the map holds at most
        :data:`MAX_MAP_POINTS` points (lags times scales).
    spec : LoopSpec, optional
        Base settings (default the lesson's example); its command must be the step. ``changes`` are applied
        to it first (e.g. ``t_final=20``).
    tolerance : float, optional
        Departure ``||theta_hat(t_final) - theta*||`` beyond which a run counts as thrown; default
        :data:`DEPARTURE_TOLERANCE` times ``||theta*||`` (a tenth of the tuned values' size).
    progress : bool or callable
        Passed to :func:`~mrac_lesson.simulate_batch`.

    Returns
    -------
    LagStabilityMap
    """
    taus = as_finite_vector(tau_a, "tau_a")
    scales = as_finite_vector(gamma_scale, "gamma_scale")
    for name, values in (("tau_a", taus), ("gamma_scale", scales)):
        if np.any(values <= 0):
            raise MRACInputError(name, f"must be positive, got {short_repr(values)}")
    if taus.size > MAX_MAP_LAGS:
        raise MRACInputError("tau_a", f"holds {taus.size:,} lags; a map has at most {MAX_MAP_LAGS}")
    if taus.size * scales.size > MAX_MAP_POINTS:
        raise MRACInputError("gamma_scale", f"the map of {taus.size} lags x {scales.size:,} Gamma scales would "
                                            f"need {taus.size * scales.size:,} runs and linearisations; at most "
                                            f"{MAX_MAP_POINTS:,} (use fewer scales)")
    base = tuned_start(_spec(spec, changes))
    if tolerance is None:
        tolerance = DEPARTURE_TOLERANCE * float(np.linalg.norm(ClosedLoop(base).theta_star))
    tolerance = as_positive_scalar(tolerance, "tolerance")
    Gamma0 = base.Gamma_matrix
    gammas = [g * Gamma0 for g in scales]
    shape = (taus.size, scales.size)
    departure, peak_e, final_e, growth = np.empty(shape), np.empty(shape), np.empty(shape), np.empty(shape)
    status = np.empty(shape, dtype=int)
    specs = []
    for i, tau in enumerate(taus):
        spec_i = base.replace(tau_a=float(tau))
        specs.append(spec_i)
        sweep = simulate_batch(spec_i, Gamma=gammas, progress=progress)
        theta_star = sweep.theta_star
        departure[i] = np.linalg.norm(sweep.final_theta - theta_star, axis=1)
        peak_e[i] = sweep.peak_e
        final_e[i] = sweep.final_error_norm
        status[i] = sweep.status
        for j, g in enumerate(scales):
            growth[i, j] = linear_growth_rate(spec_i.replace(Gamma=gammas[j]))
    boundary = np.array([gain_boundary(tau, base) for tau in taus])
    return LagStabilityMap(spec=specs[0], tau_a=taus, gamma_scale=scales, departure=departure, peak_e=peak_e,
                           final_error_norm=final_e, status=status, growth_rate=growth, gain_boundary=boundary, tolerance=tolerance)


def gain_boundary(tau_a: float, spec: LoopSpec | None = None, *, lo: float = 1e-2, hi: float = 1e4,
                  rel_tol: float = 1e-3, **changes) -> float:
    """The ``Gamma`` scale at which the tuned equilibrium with actuator lag ``tau_a`` loses local stability, by
    bisection of :func:`linear_growth_rate` (``12_beyond_the_theorem``).

    Parameters
    ----------
    tau_a : float
        Actuator time constant (s), positive.
    spec : LoopSpec, optional
        Base settings (default the lesson's example; its command must be the step).
    lo, hi : float
        The bracket of Gamma scales searched, ``0 < lo < hi``.
    rel_tol : float
        Relative width of the final bracket, in ``[1e-12, 1)``; the bisection takes at most
        :data:`MAX_BISECTION_STEPS` steps (a bracket and tolerance that would need more are refused).

    Returns ``nan`` if the equilibrium is already unstable at ``lo`` or still stable at ``hi``.
    """
    tau = as_positive_scalar(tau_a, "tau_a")
    lo, hi = as_positive_scalar(lo, "lo"), as_positive_scalar(hi, "hi")
    if not hi > lo:
        raise MRACInputError("hi", f"must be larger than lo = {lo:g}, got {hi:g}")
    rel_tol = as_positive_scalar(rel_tol, "rel_tol")
    if not MIN_REL_TOL <= rel_tol < 1.0:
        raise MRACInputError("rel_tol", f"must be between {MIN_REL_TOL:g} and 1 (a relative width), got {rel_tol:g}")
    span = np.log(hi) - np.log(lo)                    # in logs: hi / lo may overflow float64
    steps = int(np.ceil(np.log2(span / np.log1p(rel_tol)))) if span > np.log1p(rel_tol) else 0
    if steps > MAX_BISECTION_STEPS:
        raise MRACInputError("rel_tol", f"from [{lo:g}, {hi:g}] to a relative width of {rel_tol:g} would take "
                                        f"{steps} bisection steps; at most {MAX_BISECTION_STEPS}")
    base = _spec(spec, changes).replace(tau_a=tau)
    Gamma0 = base.Gamma_matrix

    def grows(g):
        return linear_growth_rate(base.replace(Gamma=g * Gamma0)) > GROWTH_TOLERANCE

    if grows(lo) or not grows(hi):
        return float("nan")
    for _ in range(steps + 2):                        # + 2: rounding of the bracket's ratio
        if hi / lo <= 1.0 + rel_tol:
            break
        mid = np.sqrt(lo * hi)
        if not lo < mid < hi:                         # float64 cannot split the bracket any further
            break
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
    return float(np.sqrt(lo * hi))


def _run(result, parameter: str = "result") -> SimulationResult:
    """``result`` if it is one run's trajectory (a :class:`~mrac_lesson.SimulationResult`), else a named error."""
    if isinstance(result, SimulationResult):
        return result
    if isinstance(result, BatchResult):
        raise MRACInputError(parameter, "needs one run's trajectory (ml.simulate(...)); a sweep keeps only "
                                        "summaries: rerun one of its runs with ml.simulate(sweep.spec_of(j))")
    raise MRACInputError(parameter, f"must be the result of ml.simulate(...), got {short_repr(result)}")


def saturated(result) -> np.ndarray:
    """Samples where the actuator limit binds, ``|u| > u_max`` (all False without a limit).

    ``result`` is one run (:func:`~mrac_lesson.simulate`); anything else, a sweep included, is an
    :class:`~mrac_lesson.MRACInputError` naming ``'result'``.
    """
    result = _run(result)
    u_max = result.spec.u_max
    if u_max is None:
        return np.zeros(result.t.size, dtype=bool)
    return np.abs(result.u) > u_max


def plot_stability_map(ax, smap: LagStabilityMap, legend="below"):
    """The map of :func:`lag_stability_map`: departure of the estimates (colour, log scale), the runs' verdict
    (markers) and the linearisation's boundary (line), limited to the grid's cells.

    ``legend`` is a matplotlib location, ``"below"`` (under the axes, clear of the map) or ``None``.
    Returns ``(mesh, markers, boundary_line)``.
    """
    from matplotlib import patheffects
    from matplotlib.colors import LogNorm

    if not isinstance(smap, LagStabilityMap):
        raise MRACInputError("smap", f"must be the result of lag_stability_map(...), got {short_repr(smap)}")
    g, tau = smap.gamma_scale, smap.tau_a
    shown = np.clip(smap.departure, 1e-4, None)
    mesh = ax.pcolormesh(g, tau, shown, norm=LogNorm(vmin=1e-4, vmax=max(10.0, shown.max())), shading="nearest",
                         cmap="viridis")
    G, T = np.meshgrid(g, tau)
    markers = []
    for mask, style, label in ((smap.held, dict(marker="o", facecolors="w", edgecolors="k", linewidths=0.8),
                                r"run stays near $\theta^*$"),
                               (smap.thrown, dict(marker="x", color="C3", linewidths=1.6),
                                r"run thrown far from $\theta^*$"),
                               (~smap.trusted, dict(marker="s", color="0.6"), "step too large (not trusted)")):
        if mask.any():
            markers.append(ax.scatter(G[mask], T[mask], s=40, label=label, **style))
    (line,) = ax.plot(smap.gain_boundary, tau, "w--", lw=2, label="tuned point loses local stability",
                      path_effects=[patheffects.withStroke(linewidth=3.5, foreground="k")])
    ax.set_xscale("log")
    ax.set_yscale("log")
    for setter, values in ((ax.set_xlim, g), (ax.set_ylim, tau)):   # the grid's cells, nothing beyond
        if values.size > 1:
            half = np.sqrt(values[1] / values[0]), np.sqrt(values[-1] / values[-2])
            setter(values[0] / half[0], values[-1] * half[1])
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter, NullLocator

    for axis, values in ((ax.xaxis, g), (ax.yaxis, tau)):            # plain numbers at the grid's own values
        ticks = [v for v in values if np.isclose(np.log2(v), np.round(np.log2(v)))] if axis is ax.xaxis else values
        axis.set_major_locator(FixedLocator(list(ticks) if len(ticks) >= 2 else list(values)))
        axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        axis.set_minor_locator(NullLocator())
        axis.set_minor_formatter(NullFormatter())
    ax.grid(False)                                                  # grid lines would cross the cells
    ax.set_xlabel(r"$\Gamma$ scale (factor of diag(8, 8, 5), log scale)")
    ax.set_ylabel(r"actuator lag $\tau_a$ (s, log scale)")
    ax.set_title(r"Tuned loop kicked by the actuator: $\|\hat\theta(t_f)-\theta^*\|$")
    if legend == "below":
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    elif legend:
        ax.legend(loc=legend, framealpha=0.85)
    return mesh, markers, line


def plot_energy_budget(ax, result, every: int = 1, legend="best"):
    """``V_dot`` with its parts: the dissipation ``-1/2 e^T Q e`` and the violation's extra term
    ``b_p sigma_e (u_p - u)`` (and the wrong-sign mixed term if it is not zero). Returns the lines.
    """
    result = _run(result)
    if not is_whole_number(every) or every < 1:
        raise MRACInputError("every", f"must be a positive whole number (keep every every-th sample), got "
                                      f"{short_repr(every)}")
    s = slice(None, None, int(every))
    t = result.t[s]
    lines = ax.plot(t, result.extra_term[s], color="C3", lw=1.4, label=r"extra term $b_p\sigma_e(u_p-u)$")
    lines += ax.plot(t, result.dissipation[s], color="C0", lw=1.2, label=r"$-\frac{1}{2}e^TQe$")
    if np.any(result.mixed_term != 0):
        lines += ax.plot(t, result.mixed_term[s], color="C4", lw=1.0, label="mixed term (wrong sign)")
    lines += ax.plot(t, result.V_dot[s], "k:", lw=1.2, label=r"$\dot V$ (chain rule)")
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(r"terms of $\dot V$ (energy units / s)")
    ax.set_title(r"Energy bookkeeping: $\dot V$ = dissipation + extra term")
    ax.grid(True, alpha=0.4)
    if legend:
        ax.legend(loc=legend)                        # the style's size: legible when projected
    return lines


def plot_saturation(ax, result, legend="best"):
    """The controller's command ``u`` against what the plant receives ``u_p``, the saturated stretches shaded.
    Returns ``(u_line, u_p_line)``.
    """
    result = _run(result)
    (u_line,) = ax.plot(result.t, result.u, color="C2", lw=1.2, label=r"command $u=\hat\theta^T\omega$")
    (up_line,) = ax.plot(result.t, result.u_p, color="k", lw=1.6, label=r"received $u_p$")
    mask = saturated(result)
    if mask.any():
        ax.fill_between(result.t, 0, 1, where=mask, color="C3", alpha=0.12, transform=ax.get_xaxis_transform(),
                        label="limit binds")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("input (input units)")
    ax.set_title("Actuator: command and received input")
    ax.grid(True, alpha=0.4)
    if legend:
        ax.legend(loc=legend)                        # the style's size: legible when projected
    return u_line, up_line
