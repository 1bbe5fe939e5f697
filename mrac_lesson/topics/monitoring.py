"""Engineering checks (``07_engineering_checks``): a bench test before operation, a monitor that acts during it.

The lesson treats the sign ``s_b`` as an interface contract between the
controller's software and the physical loop, and asks for three kinds of check
(its section 15). This module provides one tool for each:

* **before operation** -- :func:`bench_polarity_test` applies a small test
  input to the plant, open loop and from rest, and reads the sign of the
  first response through the sensor. Right after a step the output moves like
  ``k_p u t^rho / rho!`` (``01_high_frequency_gain``), so that sign is the
  control direction of the loop *as wired*. A static check of the sensor
  against a known displacement separates a reversed sensor from a reversed
  actuator. :meth:`BenchTest.require` refuses to start (an
  :class:`~mrac_lesson.errors.MRACInputError` naming ``sign_b``) when the
  configured ``s_b`` contradicts the measurement. :func:`wired_spec` gives the
  loop the controller really faces when a wire or a sensor is reversed.
* **during operation** -- :class:`Monitor` finds the first sample at which the
  state or the control is not finite, ``|u| > u_max`` or ``||e|| > e_max``;
  :func:`simulate_supervised` lets it act: the run stops at the trip (the
  samples up to the trip are kept, the message says when and why) or switches
  to a frozen-adaptation mode.
* **after maintenance** -- :func:`simulate_polarity_flip` reverses ``b_p`` in
  the middle of a run while the controller keeps its ``s_b``: the rewiring the
  lesson says must never go unnoticed.

:func:`plot_bench` and :func:`plot_supervised` draw the notebook's figures on axes the caller owns.

Every time in this module (``t``, ``t_trip``, ``t_diverged``, messages) is
measured from the start of the whole run.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ..core.errors import MRACInputError
from ..core.simulation import SimulationResult, simulate
from ..core.spec import LoopSpec, spec_from
from ..core.systems import companion_matrix, input_vector
from ..core.validation import MIN_GAIN, as_finite_vector, as_gain, as_positive_scalar, as_sign, is_whole_number, short_repr
from ..core.values import ArrayValue

__all__ = ["Monitor", "MonitorReport", "PolarityFlipResult", "simulate_polarity_flip", "SupervisedRun",
           "simulate_supervised", "ACTIONS", "FREEZE_GAIN", "BenchTest", "bench_polarity_test", "wired_spec",
           "fixed_gain_eigenvalues", "plot_bench", "plot_supervised"]

#: What :func:`simulate_supervised` does when the monitor trips.
ACTIONS = ("stop", "freeze")
#: Adaptation gain of the frozen mode: ``theta_hat`` moves by ``FREEZE_GAIN * |omega sigma_e|`` per second,
#: which leaves an estimate of size 1e-30 or more exactly unchanged in float64.
FREEZE_GAIN = MIN_GAIN
#: The bench test's response must stay within this factor of its initial-direction term ``k_p u t^rho / rho!``.
BENCH_TOLERANCE = 2.0


def _sign(value: float) -> float:
    return 1.0 if value > 0 else -1.0


# ------------------------------------------------------------------------------------------------------------
# Monitor


@dataclass(frozen=True)
class MonitorReport:
    """Outcome of a :class:`Monitor` check.

    Attributes
    ----------
    tripped : bool
        True when a limit was exceeded or the run stopped by itself.
    t_trip : float or None
        Time of the first violation, s from the start of the run.
    reason : str or None
        Which limit, in words (``"|u| exceeded u_max = 5"``), or the run's own stop message.
    index : int or None
        Index of the first violating sample in the checked run's arrays; equal to the number of
        samples when the trip is the run's own stop (no kept sample violates a limit).
    """

    tripped: bool
    t_trip: float | None = None
    reason: str | None = None
    index: int | None = None

    def __str__(self) -> str:
        if not self.tripped:
            return "monitor: no limit exceeded"
        return f"monitor tripped at t = {self.t_trip:.3f} s: {self.reason}"


@dataclass(frozen=True)
class Monitor:
    """Limits a running loop must respect (``07_engineering_checks``).

    Parameters
    ----------
    u_max : float
        Largest admissible ``|u|`` (excessive control: an actuator saturates or breaks beyond it).
    e_max : float
        Largest admissible ``||e||`` (loss of tracking).

    Examples
    --------
    >>> import mrac_lesson as ml
    >>> Monitor(u_max=5, e_max=2).check(ml.simulate()).tripped
    False
    """

    u_max: float = 5.0
    e_max: float = 2.0

    def __post_init__(self):
        object.__setattr__(self, "u_max", as_positive_scalar(self.u_max, "u_max"))
        object.__setattr__(self, "e_max", as_positive_scalar(self.e_max, "e_max"))

    def check(self, result) -> MonitorReport:
        """The first sample of ``result`` that is non-finite, has ``|u| > u_max`` or ``||e|| > e_max``.

        Parameters
        ----------
        result : SimulationResult or PolarityFlipResult
            The run to scan. A run that stopped by itself (diverged, step too large) trips at its
            ``t_stop`` if no kept sample tripped earlier.

        Returns
        -------
        MonitorReport
        """
        if not isinstance(result, (SimulationResult, PolarityFlipResult)):
            raise MRACInputError("result", f"must be a SimulationResult or a PolarityFlipResult, got "
                                           f"{short_repr(result)}")
        u, e = result.u, result.e
        finite = np.all(np.isfinite(result.z), axis=1) & np.isfinite(u)
        with np.errstate(invalid="ignore"):
            checks = [
                (~finite, "non-finite state or control"),
                (np.abs(u) > self.u_max, f"|u| exceeded u_max = {self.u_max:g}"),
                (np.linalg.norm(e, axis=1) > self.e_max, f"||e|| exceeded e_max = {self.e_max:g}"),
            ]
        first = [(int(np.argmax(flags)), reason) for flags, reason in checks if flags.any()]
        size = result.t.size
        if not result.success:
            first.append((size, result.message))
        if not first:
            return MonitorReport(False)
        index, reason = min(first, key=lambda item: item[0])
        if index < size:
            t_trip = float(result.t[index])
        else:
            t_trip = float(result.t_stop if result.t_stop is not None else result.t[-1])
        return MonitorReport(True, t_trip, reason, index)


def _as_monitor(monitor) -> Monitor:
    if monitor is None:
        return Monitor()
    if not isinstance(monitor, Monitor):
        raise MRACInputError("monitor", f"must be a Monitor (Monitor(u_max=..., e_max=...)), got {short_repr(monitor)}")
    return monitor


# ------------------------------------------------------------------------------------------------------------
# Messages in one time base

_CAUSES = {
    "nonfinite": "the state became non-finite",
    "bound": "a state left the bound |z| <= {bound:g}",
    "step": "the RK4 step is too large for these gains (h rho = {h_rho:.3g}): the numbers are not trustworthy",
    "solver": "the adaptive integrator failed",
    "budget": "RK45 used its step budget",
}


def _stop_text(result: SimulationResult, offset: float) -> str:
    """What stopped ``result`` (a clause: "diverged at t = ... s: cause"), its time counted from the start of the
    whole run (``offset`` plus the segment's own time)."""
    cause = _CAUSES.get(result.stop_reason, "the run stopped").format(bound=result.spec.bound, h_rho=result.h_rho)
    mismatch = "; implemented sign opposite to sgn b_p" if result.sign_mismatch else ""
    if result.t_stop is None:  # finished, but the step was too large for the gains
        return f"reached t = {offset + result.t_final:g} s, but {cause}{mismatch}"
    verb = "diverged" if result.diverged else "stopped"
    return f"{verb} at t = {offset + result.t_stop:.3f} s: {cause}{mismatch}"


# ------------------------------------------------------------------------------------------------------------
# Polarity flip


class _JoinedSignals:
    """``t, z, x, e, u, theta`` of a run made of segments, joined by the class's ``_joined(name, shift)``."""

    t = property(lambda self: self._joined("t", shift=True), doc="Sample times from the start of the run, s.")
    z = property(lambda self: self._joined("z"))
    x = property(lambda self: self._joined("x"))
    e = property(lambda self: self._joined("e"))
    u = property(lambda self: self._joined("u"))
    theta = property(lambda self: self._joined("theta"))


@dataclass(frozen=True, eq=False)
class PolarityFlipResult(_JoinedSignals, ArrayValue):
    """A run whose actuator polarity is reversed at ``t_flip`` while the controller keeps ``s_b``.

    Attributes
    ----------
    before : SimulationResult
        The loop of the spec from 0 to ``t_flip``.
    after : SimulationResult or None
        The loop from ``t_flip`` on with ``b_p`` reversed (its own clock starts at 0); ``None`` when
        ``before`` did not finish.
    t_flip : float
        Time of the rewiring, s.
    report : MonitorReport
        The monitor's verdict on the whole run.
    spec : LoopSpec or None
        The settings of the whole run (``b_p`` is the gain before the flip).

    Notes
    -----
    Every time the object gives -- ``t``, ``t_stop``, ``t_diverged``, ``report.t_trip`` and
    :attr:`message` -- is measured from the start of the whole run. (``after.message`` is the
    second segment's own, counted from the flip: print :attr:`message` instead.)
    """

    before: SimulationResult
    after: SimulationResult | None
    t_flip: float
    report: MonitorReport
    spec: LoopSpec | None = None

    @property
    def segments(self):
        return [self.before] if self.after is None else [self.before, self.after]

    @property
    def success(self) -> bool:
        """True when both segments ran to their end."""
        return self.before.success and self.after is not None and self.after.success

    @property
    def t_stop(self) -> float | None:
        """Time (from the start) of the first sample that was not kept, if the run stopped."""
        if self.before.t_stop is not None:
            return self.before.t_stop
        if self.after is not None and self.after.t_stop is not None:
            return self.t_flip + self.after.t_stop
        return None

    @property
    def t_diverged(self) -> float | None:
        """Time (from the start) at which the run stopped (before or after the flip), if it did."""
        return self.t_stop

    @property
    def message(self) -> str:
        """What happened, with every time counted from the start of the run."""
        if self.after is None:
            return f"{self.before.message} The polarity flip planned at t = {self.t_flip:g} s was not reached."
        flip = f"the polarity was reversed at t = {self.t_flip:g} s"
        if self.after.success:
            return f"The run reached t_final = {self.t_flip + self.after.t_final:g} s; {flip}."
        return f"Simulation {_stop_text(self.after, self.t_flip)} ({flip})."

    def _joined(self, name, shift=False):
        parts = [getattr(self.before, name)]
        if self.after is not None:
            parts.append(getattr(self.after, name)[1:] + (self.t_flip if shift else 0.0))
        return np.concatenate(parts)


def _continued(spec: LoopSpec, z0, t0: float, **changes) -> LoopSpec:
    """The settings of a segment that starts at time ``t0`` of ``spec``'s run from state ``z0``."""
    if spec.violations:  # their state and signals would have to be carried over the seam too
        raise MRACInputError(spec.violations[0], "a run in segments (polarity flip, supervised restart) is made of "
                                                 "the theorem's loop only: leave "
                                                 f"{' and '.join(spec.violations)} unset here")
    if spec.nussbaum is not None:  # kappa, the Nussbaum gain's state, would restart at the seam
        raise MRACInputError("nussbaum", "a run in segments (polarity flip, supervised restart) implements a sign "
                                         "s_b; the Nussbaum law reads none: leave nussbaum unset here")
    n = spec.order
    command = spec.command()
    return spec.replace(x0=z0[:n], xm0=z0[n:2 * n], theta0=z0[2 * n:3 * n + 1], t_final=spec.t_final - t0,
                        reference=lambda t: command(np.asarray(t, dtype=float) + t0), ref_amplitude=1.0, **changes)


def simulate_polarity_flip(spec: LoopSpec | None = None, *, t_flip: float = 5.0, monitor: Monitor | None = None,
                           **changes) -> PolarityFlipResult:
    """Reverse the actuator polarity (``b_p -> -b_p``) at ``t_flip`` while the controller keeps ``sign_b``.

    Parameters
    ----------
    spec : LoopSpec, optional
        The loop before the rewiring (default the lesson's example); ``changes`` are applied to it.
    t_flip : float
        Time of the rewiring, s: at least one step ``dt`` after the start and one before ``t_final``, so that
        each segment holds a step. A refusal names ``t_flip`` and the segment that would be too short.
    monitor : Monitor, optional
        The limits to check (default ``Monitor()``); its report counts time from the start.
    **changes
        Settings of :class:`~mrac_lesson.spec.LoopSpec`.

    Returns
    -------
    PolarityFlipResult
        The first segment runs to ``t_flip``; the second starts from its last state with the plant
        gain reversed and the command continued. When the first segment does not finish there is no
        second one, and the result says so.

    Examples
    --------
    >>> flip = simulate_polarity_flip(t_flip=5.0)
    >>> flip.message
    'Simulation diverged at t = 6.030 s: a state left the bound |z| <= 1e+10; implemented sign opposite to sgn b_p (the polarity was reversed at t = 5 s).'
    """
    spec = spec_from(spec, changes)
    t_flip = _as_flip_time(t_flip, spec)
    monitor = _as_monitor(monitor)
    before = simulate(_segment(spec.replace, t_flip, t_final=t_flip))
    after = None
    if before.success:
        rest = spec.t_final - t_flip  # at least one step, up to rounding (19.998 s of a 20 s run at 2 ms)
        after = simulate(_segment(_continued, t_flip, spec, before.z[-1], t_flip, b_p=-spec.b_p,
                                  dt=min(spec.dt, rest)))
    flip = PolarityFlipResult(before, after, t_flip, MonitorReport(False), spec)
    return dataclasses.replace(flip, report=monitor.check(flip))


def _as_flip_time(t_flip, spec: LoopSpec) -> float:
    """``t_flip`` checked against the run it splits: each of the two segments must hold at least one step.

    Every refusal names ``t_flip``, the parameter the caller gave, and says which segment is too short (the
    segments' own settings, ``t_final`` and ``dt`` of a piece of the run, are not the caller's).
    """
    t_flip = as_positive_scalar(t_flip, "t_flip")
    t_final, dt = spec.t_final, spec.dt
    if t_flip >= t_final:
        raise MRACInputError("t_flip", f"must be before t_final = {t_final:g} s, got {t_flip:g}")
    if t_flip < dt * (1 - 1e-9):
        raise MRACInputError("t_flip", f"{t_flip:g} s leaves the run before the flip (0 ... {t_flip:g} s) shorter "
                                       f"than one step dt = {dt:g} s: flip at t_flip >= {dt:g} s")
    rest = t_final - t_flip
    if rest < dt * (1 - 1e-9):
        raise MRACInputError("t_flip", f"{t_flip:g} s leaves the run after the flip ({t_flip:g} ... {t_final:g} s, "
                                       f"{rest:.3g} s long) shorter than one step dt = {dt:g} s: flip at t_flip <= "
                                       f"{t_final - dt:g} s, or lengthen t_final")
    return t_flip


def _segment(build, t_flip: float, *args, **kwargs) -> LoopSpec:
    """The settings of one segment of a flipped run, a refusal of its length or step said of ``t_flip``."""
    try:
        return build(*args, **kwargs)
    except MRACInputError as err:
        if err.parameter not in ("t_final", "dt"):
            raise
        raise MRACInputError("t_flip", f"{t_flip:g} s splits the run into a segment that cannot be run: "
                                       f"{err.problem}") from None


# ------------------------------------------------------------------------------------------------------------
# Supervised runs: the monitor acts


def fixed_gain_eigenvalues(a_p, b_p, theta_x) -> np.ndarray:
    """Eigenvalues of ``A_p + b_p b0 theta_x^T``: the plant under the fixed feedback ``u = theta_x^T x + ...``.

    With adaptation frozen the loop is linear; it is stable when every eigenvalue has a negative real part.

    Parameters
    ----------
    a_p : sequence of float
        Plant coefficients ``(a_1, ..., a_n)``.
    b_p : float
        Plant gain (the one in force, after any rewiring).
    theta_x : sequence of float
        The ``n`` state gains of the estimate (``theta_hat[:n]``).

    Returns
    -------
    ndarray of complex
        Sorted by real part, then imaginary part.
    """
    A_p = companion_matrix(a_p, "a_p")
    n = A_p.shape[0]
    gain = as_gain(b_p, "b_p")
    theta_x = as_finite_vector(theta_x, "theta_x", n)
    eig = np.linalg.eigvals(A_p + gain * np.outer(input_vector(n), theta_x))
    return np.sort_complex(eig.astype(complex))


@dataclass(frozen=True, eq=False)
class SupervisedRun(_JoinedSignals, ArrayValue):
    """A run watched by a :class:`Monitor` that acts when it trips.

    Attributes
    ----------
    watched : SimulationResult or PolarityFlipResult
        What the loop did without intervention, up to its own stop: the run the monitor watched.
    monitor : Monitor
    action : {'stop', 'freeze'}
    report : MonitorReport
        The monitor's verdict on ``watched``.
    frozen : SimulationResult or None
        With ``action='freeze'`` after a trip: the loop from the trip on with ``theta_hat`` held
        (its own clock starts at the trip).

    Notes
    -----
    ``t``, ``x``, ``e``, ``u``, ``theta`` are what the supervised loop produced: the samples of
    ``watched`` up to and including the trip sample, then (``'freeze'``) those of ``frozen``. All
    times are counted from the start of the run.
    """

    watched: object
    monitor: Monitor
    action: str
    report: MonitorReport
    frozen: SimulationResult | None = None

    @property
    def tripped(self) -> bool:
        return self.report.tripped

    @property
    def t_trip(self) -> float | None:
        return self.report.t_trip

    @property
    def status(self) -> str:
        """``'completed'`` (no trip), ``'stopped'`` (stopped at the trip) or ``'frozen'`` (adaptation frozen)."""
        if not self.tripped:
            return "completed"
        return "frozen" if self.frozen is not None else "stopped"

    @property
    def kept(self) -> int:
        """Number of samples of ``watched`` that the supervised run keeps (up to and including the trip)."""
        size = self.watched.t.size
        if not self.tripped:
            return size
        return min(self.report.index + 1, size)

    @property
    def t_unsupervised_stop(self) -> float | None:
        """When the loop stopped by itself without supervision (``None``: it ran to its end)."""
        return self.watched.t_stop

    def _joined(self, name, shift=False):
        part = getattr(self.watched, name)[: self.kept]
        if self.frozen is None:
            return part
        tail = getattr(self.frozen, name)[1:]
        return np.concatenate([part, tail + (self.t_trip if shift else 0.0)])

    @property
    def theta_trip(self):
        """The estimate at the trip sample (held from then on in the frozen mode); ``None`` without a trip."""
        if not self.tripped:
            return None
        return np.array(self.watched.theta[self.kept - 1])

    @property
    def frozen_eigenvalues(self):
        """Eigenvalues of the frozen loop ``A_p + b_p b0 theta_x^T`` (``None`` unless adaptation was frozen)."""
        if self.frozen is None:
            return None
        spec = self.frozen.spec
        return fixed_gain_eigenvalues(spec.a_p, spec.b_p, self.theta_trip[: spec.order])

    @property
    def message(self) -> str:
        """Why and when the supervisor acted (or that it did not), every time from the start of the run."""
        peak_u = float(np.max(np.abs(self.u)))
        peak_e = float(np.max(np.linalg.norm(self.e, axis=1)))
        if not self.tripped:
            return (f"Run completed to t = {self.t[-1]:g} s within the limits: peak |u| = {peak_u:.3g} "
                    f"(u_max = {self.monitor.u_max:g}), peak ||e|| = {peak_e:.3g} (e_max = {self.monitor.e_max:g}).")
        trip = f"at t = {self.t_trip:.3f} s: {self.report.reason}"
        stop = self.t_unsupervised_stop
        unsupervised = (f" Left alone, the loop would have stopped at t = {stop:.3f} s."
                        if stop is not None and stop > self.t_trip else "")
        if self.frozen is None:
            return (f"Monitor tripped {trip}. Run stopped: the {self.kept} samples up to the trip are kept "
                    f"(t = 0 ... {self.t[-1]:.3f} s).{unsupervised}")
        held = ", ".join(f"{v:.4g}" for v in self.theta_trip)
        frozen = self.frozen
        if frozen.success:
            outcome = (f"the frozen loop then ran to t = {self.t[-1]:g} s, peak ||e|| after the trip "
                       f"{float(np.max(np.linalg.norm(frozen.e, axis=1))):.3g}")
        else:
            outcome = f"the frozen loop {_stop_text(frozen, self.t_trip)}"
        return f"Monitor tripped {trip}. Adaptation frozen, theta_hat held at [{held}]; {outcome}."


def simulate_supervised(spec: LoopSpec | None = None, *, monitor: Monitor | None = None, action: str = "stop",
                        t_flip: float | None = None, **changes) -> SupervisedRun:
    """Run the loop under a monitor that acts when a limit is exceeded.

    The monitor checks every sample in time order, as a supervisor in the loop would; what a
    sample is cannot depend on later ones, so scanning the finished run and cutting it at the
    first violation gives the same samples as stopping the integration there.

    Parameters
    ----------
    spec : LoopSpec, optional
        The loop (default the lesson's example); ``changes`` are applied to it.
    monitor : Monitor, optional
        The limits (default ``Monitor()``: ``u_max = 5``, ``e_max = 2``).
    action : {'stop', 'freeze'}
        ``'stop'``: the run ends at the trip; the samples up to and including the trip sample are
        kept. ``'freeze'``: from the trip on ``theta_hat`` is held at its value (the adaptive law is
        switched off; the fixed controller keeps acting) and the loop runs on to ``t_final`` without
        further supervision, to show what freezing alone does. Freezing stops the estimates from
        drifting; it does not make the loop stable: the frozen loop is stable only if
        :func:`fixed_gain_eigenvalues` of the frozen gains are.
    t_flip : float, optional
        Reverse the actuator polarity at this time (see :func:`simulate_polarity_flip`).
    **changes
        Settings of :class:`~mrac_lesson.spec.LoopSpec`.

    Returns
    -------
    SupervisedRun
        ``status`` is ``'completed'``, ``'stopped'`` or ``'frozen'``; ``message`` says why and when.

    Examples
    --------
    >>> run = simulate_supervised(t_flip=5.0)
    >>> run.status, run.t_trip
    ('stopped', 5.702)
    """
    spec = spec_from(spec, changes)
    monitor = _as_monitor(monitor)
    if action not in ACTIONS:
        raise MRACInputError("action", f"must be one of {', '.join(repr(a) for a in ACTIONS)}, got {short_repr(action)}")
    if t_flip is None:
        watched = simulate(spec)
    else:
        watched = simulate_polarity_flip(spec, t_flip=t_flip, monitor=monitor)
    report = monitor.check(watched)
    frozen = None
    if action == "freeze" and report.tripped and report.index < watched.t.size:
        t_trip = report.t_trip
        if spec.t_final - t_trip >= spec.h:
            b_p = -spec.b_p if t_flip is not None and t_trip >= t_flip else spec.b_p
            frozen = simulate(_continued(spec, watched.z[report.index], t_trip, b_p=b_p, Gamma=FREEZE_GAIN))
    return SupervisedRun(watched, monitor, action, report, frozen)


# ------------------------------------------------------------------------------------------------------------
# Before operation: the bench polarity test


def wired_spec(spec: LoopSpec | None = None, *, actuator_sign: float = 1.0, sensor_sign: float = 1.0,
               **changes) -> LoopSpec:
    """The loop the controller really closes when the actuator or the sensor convention is reversed.

    With the actuator reversed the plant receives ``-u``; with the sensor reversed the controller
    reads ``x_meas = -x``. In the coordinates the controller sees,
    ``x_meas_dot = A_p x_meas + (sensor_sign * actuator_sign * b_p) b0 u``: either reversal flips the
    apparent gain, both together cancel. The controller's settings (``sign_b``, ``Gamma``, ...) stay.

    Parameters
    ----------
    spec : LoopSpec, optional
        The loop as documented (default the lesson's example); ``changes`` are applied to it.
    actuator_sign : {+1, -1}
        -1 when the actuator is wired reversed.
    sensor_sign : {+1, -1}
        -1 when the sensor's sign convention is reversed (the whole measured state, ``x_2 = x_1_dot``
        being derived from the same measurement).

    Returns
    -------
    LoopSpec
        ``b_p`` is the apparent gain and ``x0`` the measured initial state. The true plant state of a
        run of this spec is ``sensor_sign * x``.
    """
    spec = spec_from(spec, changes)
    actuator = as_sign(actuator_sign, "actuator_sign")
    sensor = as_sign(sensor_sign, "sensor_sign")
    if actuator == sensor == 1.0:
        return spec
    x0 = spec.initial_state()[: spec.order]
    return spec.replace(b_p=actuator * sensor * spec.b_p, x0=sensor * x0)


@dataclass(frozen=True, eq=False)
class BenchTest(ArrayValue):
    """Verdict of :func:`bench_polarity_test`: the measured control direction against the configured ``s_b``.

    Attributes
    ----------
    t : ndarray
        Times of the test, s (from the start of the test input).
    y : ndarray
        Measured output ``x_1`` (through the sensor), from rest, under the constant input ``u_test``.
    expected : ndarray
        The initial-direction term ``b_p u_test t^n / n!`` of the documented plant.
    u_test, b_p, sign_b : float
        Test input, documented plant gain and configured sign ``s_b``.
    displacement, sensor_reading : float
        Static sensor check: the sensor's reading with ``x_1`` held at a known ``displacement``.
    """

    t: np.ndarray
    y: np.ndarray
    expected: np.ndarray
    u_test: float
    b_p: float
    sign_b: float
    displacement: float
    sensor_reading: float

    @property
    def measured_sign(self) -> float:
        """Control direction of the loop as wired: ``sgn(y(T)) * sgn(u_test)``; ``s_b`` must equal it."""
        return _sign(self.y[-1]) * _sign(self.u_test)

    @property
    def sensor_sign(self) -> float:
        """The sensor's convention from the static check: +1 when it reads a displacement with its own sign."""
        return _sign(self.sensor_reading) * _sign(self.displacement)

    @property
    def actuator_sign(self) -> float:
        """Direction in which the actuator drives the plant, relative to the documented ``sgn(b_p)``."""
        return self.measured_sign * self.sensor_sign * _sign(self.b_p)

    @property
    def sign_ok(self) -> bool:
        """The configured ``s_b`` agrees with the measured direction (the proof's contract holds)."""
        return self.measured_sign == self.sign_b

    @property
    def passed(self) -> bool:
        """The contract holds *and* the sensor and actuator follow their documented conventions."""
        return self.sign_ok and self.sensor_sign == 1.0 and self.actuator_sign == 1.0

    @property
    def message(self) -> str:
        """The verdict in words: what was measured, what is configured, what to fix."""
        measured = (f"a test input u = {self.u_test:g} moved the measured x1 to {self.y[-1]:.3g} after "
                    f"{self.t[-1]:g} s: measured direction {self.measured_sign:+.0f}, configured s_b = "
                    f"{self.sign_b:+.0f}")
        faults = []
        if self.sensor_sign < 0:
            faults.append(f"the x1 sensor reads {self.sensor_reading:g} for a displacement of {self.displacement:g}: "
                          "its sign convention is reversed (fix the sensor or its scaling, not s_b)")
        if self.actuator_sign < 0:
            faults.append(f"the actuator drives the plant opposite to the documented sgn b_p = {_sign(self.b_p):+.0f}: "
                          "it is wired reversed (or the documentation is wrong)")
        if self.passed:
            return f"Bench test passed: {measured}; sensor and actuator follow their documented conventions."
        verdict = "Refuse to start" if not self.sign_ok else "Bench test failed"
        detail = "; ".join(faults) if faults else "the configured s_b is wrong: set s_b to the measured direction"
        return f"{verdict}: {measured}; {detail}."

    @property
    def refusal(self) -> MRACInputError | None:
        """The refusal :meth:`require` raises, or ``None`` when the test passed (to show it without a try block).

        It names ``'sign_b'`` when the configured sign contradicts the measured direction, else
        ``'sensor_sign'`` or ``'actuator_sign'`` when a convention is reversed (the loop would run, but move
        the plant the wrong way).
        """
        if not self.sign_ok:
            return MRACInputError("sign_b", self.message)
        if self.sensor_sign < 0:
            return MRACInputError("sensor_sign", self.message)
        if self.actuator_sign < 0:
            return MRACInputError("actuator_sign", self.message)
        return None

    def require(self) -> "BenchTest":
        """Refuse to start unless the bench test passed; return the test when it did.

        Raises
        ------
        MRACInputError
            :attr:`refusal`, when there is one.
        """
        refusal = self.refusal
        if refusal is not None:
            raise refusal
        return self


def bench_polarity_test(spec: LoopSpec | None = None, *, u_test: float = 0.1, duration: float = 0.05,
                        displacement: float = 0.1, actuator_sign: float = 1.0, sensor_sign: float = 1.0,
                        samples: int = 51, **changes) -> BenchTest:
    """Measure the control direction on the bench before the loop is closed.

    Two steps, as on a real test bench:

    1. *sensor*: hold ``x_1`` at a known ``displacement`` (a fixture and an independent gauge) and
       read the sensor;
    2. *input*: from rest, apply the constant ``u_test`` for ``duration`` seconds, open loop, and
       read ``x_1`` through the sensor. For the canonical plant (relative degree ``n``) the response
       starts as ``k_p u t^n / n!`` with ``k_p`` the apparent gain, so its sign gives the direction.

    The plant response is computed exactly (matrix exponential of the plant with its input).

    Parameters
    ----------
    spec : LoopSpec, optional
        The documented plant (``a_p``, ``b_p``) and the configured ``sign_b`` (default the lesson's
        example); ``changes`` are applied to it.
    u_test : float
        Test input, nonzero; small in practice (the plant is linear here, so only its sign matters).
    duration : float
        Length of the test, s. It must be short enough for the response to still follow its
        initial-direction term (within a factor 2), or the sign could mislead: a longer one is refused.
    displacement : float
        Known displacement of the static sensor check, nonzero.
    actuator_sign, sensor_sign : {+1, -1}
        The installation under test (-1: reversed); hidden from the test, which only measures.
    samples : int
        Number of sample times of the record, at least 2.

    Returns
    -------
    BenchTest
        ``passed``, ``sign_ok``, ``measured_sign``, ``message``; :meth:`BenchTest.require` refuses to start.

    Examples
    --------
    >>> bench_polarity_test().passed
    True
    >>> bench_polarity_test(sensor_sign=-1).measured_sign
    -1.0
    """
    spec = spec_from(spec, changes)
    u = as_gain(u_test, "u_test")
    T = as_positive_scalar(duration, "duration")
    d = as_gain(displacement, "displacement")
    actuator = as_sign(actuator_sign, "actuator_sign")
    sensor = as_sign(sensor_sign, "sensor_sign")
    if not is_whole_number(samples) or samples < 2:
        raise MRACInputError("samples", f"must be a whole number of at least 2, got {short_repr(samples)}")
    n = spec.order
    A_p = companion_matrix(spec.a_p, "a_p")
    gain = actuator * spec.b_p  # what the plant really receives
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A_p
    M[:n, n] = gain * u * input_vector(n)
    t = np.linspace(0.0, T, int(samples))
    x1 = np.array([expm(M * tk)[0, n] for tk in t])
    y = sensor * x1
    expected = spec.b_p * u * t ** n / math.factorial(n)
    ratio = x1[-1] / (gain * u * T ** n / math.factorial(n))
    if not (1.0 / BENCH_TOLERANCE <= ratio <= BENCH_TOLERANCE):
        raise MRACInputError("duration", f"{T:g} s is too long for this plant: at its end the response is {ratio:.3g} "
                                         f"times its initial-direction term k_p u t^{n}/{n}!, so its sign may not show "
                                         "the control direction; use a shorter duration")
    return BenchTest(t, y, expected, u, spec.b_p, spec.sign_b, d, sensor * d)


# ------------------------------------------------------------------------------------------------------------
# Figures, drawn on axes the caller owns (``07_engineering_checks``)


def plot_bench(ax, tests, *, expected: bool = True):
    """Bench records against time in ms: ``tests`` maps a label to a :class:`BenchTest`.

    With ``expected`` the documented plant's initial-direction term ``k_p u t^rho / rho!`` of the first test is
    drawn dashed. Returns the lines drawn.
    """
    tests = dict(tests)
    if not tests or not all(isinstance(test, BenchTest) for test in tests.values()):
        raise MRACInputError("tests", "must map labels to BenchTest results (bench_polarity_test(...))")
    lines = [ax.plot(test.t * 1e3, test.y, label=label)[0] for label, test in tests.items()]
    if expected:
        first = next(iter(tests.values()))
        lines += ax.plot(first.t * 1e3, first.expected, "k--", lw=1.2, label=r"$k_p u\,t^\rho/\rho!$ (documented)")
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3), useMathText=True)  # 2.5e-4 as 2.5 x 10^-4
    ax.set_xlabel("time since the test input t (ms)")
    ax.set_ylabel("measured $x_1$ (state units)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return lines


def plot_supervised(axes, run: SupervisedRun, *, log_error: bool = True, t_end: float | None = None):
    """A supervised run on two axes: ``||e||`` on ``axes[0]``, ``u`` on ``axes[1]``.

    Solid: what the supervised loop did; faint: what the loop did left alone (``run.watched``); dotted: the
    monitor's limits; vertical lines: the rewiring (a polarity-flip run) and the trip. The time axis ends
    half a second after the unsupervised loop stopped (or at ``t_end``); the legend sits outside, on the
    right of ``axes[0]``. Returns nothing.
    """
    if not isinstance(run, SupervisedRun):
        raise MRACInputError("run", f"must be a SupervisedRun (simulate_supervised(...)), got {short_repr(run)}")
    ax_e, ax_u = axes
    monitor = run.monitor
    for shown, alpha, label in ((run.watched, 0.3, "left alone"), (run, 1.0, "supervised")):
        norm = np.maximum(np.linalg.norm(shown.e, axis=1), 1e-300)
        (ax_e.semilogy if log_error else ax_e.plot)(shown.t, norm, color="C0", alpha=alpha, label=label)
        ax_u.plot(shown.t, shown.u, color="C2", alpha=alpha)
    if t_end is None:
        stop = run.t_unsupervised_stop
        t_end = stop + 0.5 if stop is not None else float(run.watched.t[-1])
    t_flip = getattr(run.watched, "t_flip", None)
    for ax, limits in ((ax_e, [monitor.e_max]), (ax_u, [-monitor.u_max, monitor.u_max])):
        ax.hlines(limits, 0.0, t_end, color="k", ls=":", label="limit")
        if t_flip is not None:
            ax.axvline(t_flip, color="C1", lw=1.2, label="polarity reversed")
        if run.tripped:
            ax.axvline(run.t_trip, color="C3", lw=1.2, label="monitor trips")
        ax.set_xlim(0.0, t_end)
    ax_e.set_ylabel(r"$\|e\|$ (state units)")
    ax_u.set_ylabel("$u$ (input units)")
    ax_u.set_xlabel("time t (s)")
    peak = float(np.max(np.abs(run.watched.u[np.isfinite(run.watched.u)]), initial=0.0))
    if peak > 4 * monitor.u_max:
        ax_u.set_ylim(-4 * monitor.u_max, 4 * monitor.u_max)
    ax_e.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))

