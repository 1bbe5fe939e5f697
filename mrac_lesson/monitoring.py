"""Engineering checks of lesson section 15: run-time monitors and a polarity flip.

The lesson asks for numerical monitoring of non-finite states and excessive
control, and warns that a rewiring that reverses the actuator's polarity
without updating the controller's ``s_b`` breaks the loop. :class:`Monitor`
scans a run for the first violation of its limits; :func:`simulate_polarity_flip`
runs the loop, reverses ``b_p`` at ``t_flip`` while the controller keeps its
sign, and reports when the monitor trips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoop
from .references import make_reference
from .simulation import DEFAULT_BOUND, SimulationResult, simulate_loop
from .errors import MRACInputError
from .validation import as_positive_scalar

__all__ = ["Monitor", "MonitorReport", "PolarityFlipResult", "simulate_polarity_flip"]


@dataclass(frozen=True)
class MonitorReport:
    """Outcome of a :class:`Monitor` check: ``tripped``, the first time ``t_trip`` and the ``reason``."""

    tripped: bool
    t_trip: float | None = None
    reason: str | None = None


@dataclass(frozen=True)
class Monitor:
    """Limits a running loop must respect (lesson section 15).

    Parameters
    ----------
    u_max : float
        Largest admissible ``|u|`` (excessive control).
    e_max : float
        Largest admissible ``||e||`` (loss of tracking).
    """

    u_max: float = 5.0
    e_max: float = 2.0

    def __post_init__(self):
        object.__setattr__(self, "u_max", as_positive_scalar(self.u_max, "u_max"))
        object.__setattr__(self, "e_max", as_positive_scalar(self.e_max, "e_max"))

    def check(self, result: SimulationResult) -> MonitorReport:
        """First sample of ``result`` that is non-finite, has ``|u| > u_max`` or ``||e|| > e_max``."""
        finite = np.all(np.isfinite(result.z), axis=1) & np.isfinite(result.u)
        with np.errstate(invalid="ignore"):
            checks = [
                (~finite, "non-finite state or control"),
                (np.abs(result.u) > self.u_max, f"|u| exceeded u_max = {self.u_max:g}"),
                (np.linalg.norm(result.e, axis=1) > self.e_max, f"||e|| exceeded e_max = {self.e_max:g}"),
            ]
        first = [(int(np.argmax(flags)), reason) for flags, reason in checks if flags.any()]
        if not result.success:
            first.append((result.t.size, result.message))
        if not first:
            return MonitorReport(False)
        index, reason = min(first, key=lambda item: item[0])
        t_trip = float(result.t[index]) if index < result.t.size else float(result.t_stop)
        return MonitorReport(True, t_trip, reason)


@dataclass(frozen=True)
class PolarityFlipResult:
    """The run before the flip, the run after it, and what the monitor saw."""

    before: SimulationResult
    after: SimulationResult
    t_flip: float
    report: MonitorReport

    @property
    def t_diverged(self) -> float | None:
        """Time (from the start of the whole run) at which the flipped loop diverged, if it did."""
        return None if self.after.t_stop is None else self.t_flip + self.after.t_stop

    @property
    def t(self):
        return np.concatenate([self.before.t, self.after.t[1:] + self.t_flip])

    @property
    def e(self):
        return np.concatenate([self.before.e, self.after.e[1:]])

    @property
    def u(self):
        return np.concatenate([self.before.u, self.after.u[1:]])

    @property
    def theta(self):
        return np.concatenate([self.before.theta, self.after.theta[1:]])


def simulate_polarity_flip(t_flip=5.0, t_final=20.0, monitor: Monitor | None = None, reference="step",
                           dt=0.002, bound=DEFAULT_BOUND, **loop_kwargs) -> PolarityFlipResult:
    """Reverse the actuator polarity (``b_p -> -b_p``) at ``t_flip`` while the controller keeps ``s_b``.

    The first segment is the ordinary loop; the second starts from its last
    state with the plant gain reversed. ``loop_kwargs`` are those of
    :meth:`ClosedLoop.from_coefficients` (``plant_a, bp, model_a, bm, sign,
    gamma, Q``); times of the second segment are shifted by ``t_flip``.
    """
    t_flip = as_positive_scalar(t_flip, "t_flip")
    t_final = as_positive_scalar(t_final, "t_final")
    if t_flip >= t_final:
        raise MRACInputError("t_flip", f"must be before t_final = {t_final:g}, got {t_flip:g}")
    monitor = monitor or Monitor()
    loop = ClosedLoop.from_coefficients(**loop_kwargs)
    ref = make_reference(reference)
    before = simulate_loop(loop, ref, t_final=t_flip, dt=dt, bound=bound)
    flipped = dict(loop_kwargs, bp=-loop.plant.b_p)
    loop_after = ClosedLoop.from_coefficients(**flipped)
    z_end = before.z[-1]
    n = loop.order
    after = simulate_loop(loop_after, lambda t: ref(np.asarray(t) + t_flip), x0=z_end[:n], xm0=z_end[n:2 * n],
                          theta0=z_end[2 * n:], t_final=t_final - t_flip, dt=dt, bound=bound)
    report = monitor.check(before)
    if not report.tripped:
        late = monitor.check(after)
        report = MonitorReport(late.tripped, None if late.t_trip is None else late.t_trip + t_flip, late.reason)
    return PolarityFlipResult(before, after, t_flip, report)
