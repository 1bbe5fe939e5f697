"""When the sign is unknown: Nussbaum functions and the Nussbaum law, run (``13_unknown_sign``).

The lesson assumes ``sgn b_p`` known and leaves the unknown direction to a later chapter of its course; its
last reference, Nussbaum (1983), is on that question. The package runs the answer through the same loop as
the lesson's law, as the setting ``nussbaum`` of :class:`~mrac_lesson.spec.LoopSpec` (a
:class:`~mrac_lesson.spec.Nussbaum`): the sign ``s_b`` replaced by a gain ``N(kappa)`` that searches.

This module holds what ``13_unknown_sign`` calls:

* the functions ``N(kappa)`` (:func:`function`), their running integral and average
  (:func:`running_integral`, :func:`running_average`) and the defining property, checked on a window
  (:func:`check_nussbaum`): the *average* ``(1/kappa) int_0^kappa N`` swings to both ``+inf`` and
  ``-inf`` as ``kappa`` grows;
* sign changes of ``N(kappa)``: of a sampled sequence (:func:`sign_changes`), between two values of a
  ``kappa`` that moves one way (:func:`sign_changes_between`) and along a run (:func:`sign_changes_along`);
* the scalar plant ``x_dot = -a_1 x + b_p u`` regulated to 0 by three laws that differ only in the gain
  (:func:`regulation`): the lesson's law with the right or the wrong sign (for ``n = 1``, ``r = 0`` and
  ``P = 1`` it is ``u = theta_hat x``, ``theta_hat_dot = -s_b gamma x^2``) and the Nussbaum law
  ``u = N(kappa) x``, ``kappa_dot = gamma x^2``; and the three on the lesson's example (:func:`three_laws`);
* the peaks over starts ``x(0)`` and ``kappa_0`` (:func:`start_sweep`), band-limited measurement noise
  (:func:`measurement_noise`), the figures of the notebook and a small explorer of the three laws
  (:func:`law_explorer`).

``kappa`` is the Nussbaum gain's state (often written ``k`` elsewhere; here ``k`` is kept for ``k_p``) and
``gamma`` its rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import MRACInputError
from ..core.simulation import simulate
from ..core.spec import LESSON_EXAMPLE, NUSSBAUM_FUNCTIONS, SIGN_CHOICES, Nussbaum, LoopSpec, sign_settings
from ..core.validation import as_finite_scalar, as_positive_scalar, short_repr

__all__ = ["FUNCTIONS", "LAWS", "function", "running_integral", "running_average", "NussbaumCheck",
           "check_nussbaum", "sign_changes", "sign_changes_between", "sign_changes_along", "regulation_spec",
           "regulation", "applied_gain", "three_laws", "window_peaks", "measurement_noise", "StartSweep",
           "start_sweep", "zeros_of_N", "plot_function", "plot_runs", "plot_start_sweep", "plot_noisy_runs",
           "plot_error_norms", "law_explorer", "Nussbaum", "NUSSBAUM_FUNCTIONS"]

#: The functions the law can use, by name (:data:`~mrac_lesson.spec.NUSSBAUM_FUNCTIONS`), as numpy functions.
FUNCTIONS = {
    "kappa^2 cos kappa": lambda kappa: np.square(kappa) * np.cos(kappa),
    "kappa cos kappa": lambda kappa: np.asarray(kappa) * np.cos(kappa),
    "kappa^2": lambda kappa: np.square(kappa),
}
#: The three laws of :func:`regulation` and :func:`three_laws`, by name.
LAWS = ("right", "wrong", "nussbaum")
#: Labels of the laws in the figures.
LAW_LABELS = {"right": "right sign", "wrong": "wrong sign", "nussbaum": "Nussbaum, no sign"}
_COLOURS = {"right": "C0", "wrong": "C3", "nussbaum": "C2"}


def function(name: str = "kappa^2 cos kappa"):
    """``N(kappa)`` of :data:`FUNCTIONS` by name, as a function of an array."""
    if not isinstance(name, str) or name not in FUNCTIONS:
        raise MRACInputError("function", f"must be one of {', '.join(map(repr, FUNCTIONS))}, got {short_repr(name)}")
    return FUNCTIONS[name]


def _values(N, kappa, parameter="N") -> np.ndarray:
    """``N`` evaluated on the array ``kappa`` (a scalar-only function is evaluated point by point)."""
    if not callable(N):
        raise MRACInputError(parameter, f"must be a function N(kappa), got {short_repr(N)}")
    try:
        values = np.asarray(N(kappa), dtype=float)
        if values.shape != kappa.shape:
            raise ValueError
    except Exception:  # a function written for one number at a time
        try:
            values = np.array([float(N(float(k))) for k in kappa])
        except Exception as exc:
            raise MRACInputError(parameter, f"N(kappa) could not be evaluated: {type(exc).__name__}") from None
    if not np.all(np.isfinite(values)):
        raise MRACInputError(parameter, "N(kappa) is not finite on the window")
    return values


def _grid(kappa_max, points) -> np.ndarray:
    kappa_max = as_positive_scalar(kappa_max, "kappa_max")
    return np.linspace(0.0, kappa_max, int(points))


def running_integral(N, kappa_max: float = 30.0, points: int = 30_001):
    """``(kappa, int_0^kappa N(s) ds)`` on ``[0, kappa_max]`` (trapezoids on ``points`` samples)."""
    kappa = _grid(kappa_max, points)
    values = _values(N, kappa)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(kappa))])
    return kappa, integral


def running_average(N, kappa_max: float = 30.0, points: int = 30_001):
    """``(kappa, (1/kappa) int_0^kappa N(s) ds)`` on ``(0, kappa_max]``: the quantity a Nussbaum function swings."""
    kappa, integral = running_integral(N, kappa_max, points)
    return kappa[1:], integral[1:] / kappa[1:]


@dataclass(frozen=True)
class NussbaumCheck:
    """The defining property looked for on a window ``(0, kappa_max]``: :func:`check_nussbaum`'s answer.

    The window is cut into ``windows`` equal parts; ``highs`` and ``lows`` are the largest and smallest
    running average in each. The average *swings* when its highs keep rising and its lows keep falling, from
    part to part, to at least ``growth`` times their first values, above 0 and below 0: no finite window
    proves ``sup = +inf`` and ``inf = -inf``, but a function that has them shows it this way.
    """

    kappa_max: float
    highs: tuple
    lows: tuple
    integral_highs: tuple
    integral_lows: tuple
    growth: float

    @staticmethod
    def _swings(highs, lows, growth) -> bool:
        highs, lows = np.asarray(highs), np.asarray(lows)
        return bool(highs[0] > 0 > lows[0] and np.all(np.diff(highs) > 0) and np.all(np.diff(lows) < 0)
                    and highs[-1] >= growth * highs[0] and lows[-1] <= growth * lows[0])

    @property
    def average_swings(self) -> bool:
        """Whether ``(1/kappa) int_0^kappa N`` swings both ways on the window: the defining property."""
        return self._swings(self.highs, self.lows, self.growth)

    @property
    def integral_swings(self) -> bool:
        """Whether ``int_0^kappa N`` alone swings both ways (necessary, not enough)."""
        return self._swings(self.integral_highs, self.integral_lows, self.growth)

    @property
    def is_nussbaum(self) -> bool:
        return self.average_swings

    def __str__(self) -> str:
        fmt = lambda values: ", ".join(f"{v:.3g}" for v in values)  # noqa: E731
        verdict = ("swings both ways: a Nussbaum function" if self.average_swings else
                   "its integral swings, its average does not: not a Nussbaum function" if self.integral_swings
                   else "does not swing both ways: not a Nussbaum function")
        return (f"On (0, {self.kappa_max:g}] the average (1/kappa) int_0^kappa N {verdict}.\n"
                f"  highs by part: {fmt(self.highs)}\n  lows by part:  {fmt(self.lows)}")


def check_nussbaum(N, kappa_max: float = 200.0, windows: int = 4, growth: float = 1.5,
                   points: int = 200_001) -> NussbaumCheck:
    """Look for the defining property of a Nussbaum function on ``(0, kappa_max]`` (see :class:`NussbaumCheck`).

    ``N`` is a function of ``kappa`` (vectorised or not): one of :data:`FUNCTIONS` or the reader's own.
    """
    kappa, integral = running_integral(N, kappa_max, points)
    windows = int(windows)
    if windows < 2:
        raise MRACInputError("windows", f"must be 2 or more, got {windows}")
    growth = as_positive_scalar(growth, "growth")
    average = integral[1:] / kappa[1:]
    parts = np.array_split(np.arange(average.size), windows)
    return NussbaumCheck(float(kappa[-1]), tuple(float(average[i].max()) for i in parts),
                         tuple(float(average[i].min()) for i in parts),
                         tuple(float(integral[1:][i].max()) for i in parts),
                         tuple(float(integral[1:][i].min()) for i in parts), growth)


def sign_changes(values) -> int:
    """How many times a sampled sequence changes sign, between strictly positive and strictly negative values
    (exact zeros are skipped: ``kappa^2`` touching 0 at ``kappa = 0`` is no change)."""
    values = np.asarray(values, dtype=float).ravel()
    signs = np.sign(values[np.isfinite(values) & (values != 0.0)])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def sign_changes_between(kappa_start, kappa_end, name: str = "kappa^2 cos kappa", points: int = 100_001) -> int:
    """The sign changes ``N(kappa)`` makes as ``kappa`` moves one way from ``kappa_start`` to ``kappa_end``."""
    a, b = as_finite_scalar(kappa_start, "kappa_start"), as_finite_scalar(kappa_end, "kappa_end")
    return sign_changes(function(name)(np.linspace(a, b, int(points))))


def sign_changes_along(result) -> int:
    """The sign changes of ``N(kappa(t))`` along a run of the Nussbaum law (its samples)."""
    if result.spec.nussbaum is None:
        raise MRACInputError("result", "is a run of the lesson's law: it has no Nussbaum gain N(kappa)")
    return sign_changes(result.N)


# --- the scalar plant, regulated -----------------------------------------------------------------------------

def regulation_spec(b_p: float = 2.0, law: str = "nussbaum", *, a_1: float = -1.0, x0: float = 1.0,
                    gamma: float = 1.0, kappa0: float = 0.0, function_name: str = "kappa^2 cos kappa",
                    noise=None, t_final: float = 10.0, dt: float = 2.5e-4) -> LoopSpec:
    """The scalar plant ``x_dot = -a_1 x + b_p u`` driven to 0 (``r = 0``) by one of :data:`LAWS`.

    ``"right"`` / ``"wrong"``: the lesson's law with ``s_b = +-sgn b_p``; with ``a_m = 1``, ``Q = 2`` (so
    ``P = 1``, ``sigma_e = x``) and ``Gamma = gamma I`` it is ``u = theta_hat x``, ``theta_hat_dot = -s_b
    gamma x^2``. ``"nussbaum"``: ``u = N(kappa) x``, ``kappa_dot = gamma x^2``, ``kappa(0) = kappa0``. The
    default ``a_1 = -1`` is unstable without control (``x_dot = x + b_p u``); ``dt = 0.25 ms`` keeps RK4
    accurate through the Nussbaum law's fast transients.
    """
    if law not in LAWS:
        raise MRACInputError("law", f"must be one of {', '.join(LAWS)}, got {short_repr(law)}")
    b_p = as_finite_scalar(b_p, "b_p")
    gamma = as_positive_scalar(gamma, "gamma")
    base = dict(a_p=(a_1,), b_p=b_p, a_m=(1.0,), b_m=1.0, Q=2.0, Gamma=(gamma, gamma), x0=(x0,),
                ref_amplitude=0.0, t_final=t_final, dt=dt, noise=noise)
    if law == "nussbaum":
        return LoopSpec(**base, nussbaum=Nussbaum(gamma=gamma, kappa0=kappa0, law="regulation",
                                                  function=function_name))
    sign = float(np.sign(b_p)) if law == "right" else -float(np.sign(b_p))
    return LoopSpec(**base, sign_b=sign)


def regulation(b_p: float = 2.0, law: str = "nussbaum", **settings):
    """Run :func:`regulation_spec` (the same keywords); a :class:`~mrac_lesson.SimulationResult`."""
    return simulate(regulation_spec(b_p, law, **settings))


def applied_gain(result) -> np.ndarray:
    """The gain the controller applies to ``x`` of a scalar run, ``u = gain x + ... r``: ``N(kappa)`` for the
    Nussbaum regulation law, ``theta_hat_x`` for the lesson's law (the first column of ``result.applied_theta``)."""
    if result.n != 1:
        raise MRACInputError("result", f"applied_gain is for the scalar plant, got order {result.n}")
    return result.applied_theta[:, 0]


def three_laws(b_p: float = 2.0, spec: LoopSpec | None = None, gamma: float = 1.0, **changes) -> dict:
    """The right sign, the wrong sign and the Nussbaum law (tracking, rate ``gamma``) on one plant, by name.

    The plant is ``spec`` (default the lesson's example) with ``b_p`` and ``changes``.
    """
    base = (LESSON_EXAMPLE if spec is None else spec).replace(b_p=b_p, nussbaum=None, **changes)
    sign = float(np.sign(base.b_p))
    return {"right": simulate(base, sign_b=sign), "wrong": simulate(base, sign_b=-sign),
            "nussbaum": simulate(base, nussbaum=Nussbaum(gamma=gamma))}


def window_peaks(result, seconds: float = 1.0):
    """``(t, peak)``: the largest ``|x_1|`` of a run in each stretch of ``seconds`` (``t`` the stretch's end), an
    envelope that keeps a burst visible under noise."""
    seconds = as_positive_scalar(seconds, "seconds")
    per = max(1, int(round(seconds / result.dt)))
    count = (result.t.size - 1) // per
    x = np.abs(result.x[1:1 + count * per, 0]).reshape(count, per)
    return result.t[per:count * per + 1:per], x.max(axis=1)


def measurement_noise(rms: float, seed: int = 0, f_low: float = 0.5, f_high: float = 5.0, components: int = 16):
    """A smooth, repeatable noise ``nu(t)``: ``components`` sines of random frequencies in ``[f_low, f_high]`` Hz
    and random phases, scaled to the root mean square ``rms``. A function of time, vectorised, as the
    setting ``noise`` takes it (the adaptive RK45 evaluates it between samples, so it is smooth)."""
    rms = as_finite_scalar(rms, "rms")
    rng = np.random.default_rng(int(seed))
    freqs = rng.uniform(as_positive_scalar(f_low, "f_low"), as_positive_scalar(f_high, "f_high"), int(components))
    phases = rng.uniform(0.0, 2.0 * np.pi, int(components))
    scale = rms * np.sqrt(2.0 / int(components))

    def nu(t):
        t = np.asarray(t, dtype=float)
        total = np.zeros(t.shape)
        for f, phase in zip(freqs, phases):  # one sine at a time: a long grid stays small in memory
            total += np.sin(2.0 * np.pi * f * t + phase)
        return scale * total
    return nu


@dataclass(frozen=True)
class StartSweep:
    """Peak ``|x|`` of the scalar regulation runs over starts (:func:`start_sweep`'s answer).

    ``starts``: the values of ``x(0)`` (with ``kappa_0 = 0``); ``runs[law]`` the runs of the laws ``"right"`` and
    ``"nussbaum"`` from them and ``peaks[law]`` their peak ``|x|``. ``kappa_starts``: the values of ``kappa_0``
    (with ``x(0) = 1``), ``kappa_runs`` the Nussbaum runs from them and ``kappa_peaks`` their peaks.
    """

    b_p: float
    starts: np.ndarray
    runs: dict
    kappa_starts: np.ndarray
    kappa_runs: tuple

    @property
    def peaks(self) -> dict:
        return {law: np.array([np.abs(res.x).max() for res in runs]) for law, runs in self.runs.items()}

    @property
    def kappa_peaks(self) -> np.ndarray:
        return np.array([np.abs(res.x).max() for res in self.kappa_runs])


def start_sweep(b_p: float = 2.0, starts=None, kappa_starts=None) -> StartSweep:
    """Run the right-sign and the Nussbaum regulation laws from each start ``x(0)`` (default 16 values from 0.01
    to 20, log-spaced; ``kappa_0 = 0``) and the Nussbaum law from each ``kappa_0`` (default 0 ... 8 in steps of
    0.25; ``x(0) = 1``), on ``x_dot = x + b_p u``."""
    starts = np.logspace(-2, np.log10(20.0), 16) if starts is None else np.asarray(starts, dtype=float)
    kappa_starts = np.linspace(0.0, 8.0, 33) if kappa_starts is None else np.asarray(kappa_starts, dtype=float)
    runs = {law: tuple(regulation(b_p, law, x0=float(x0)) for x0 in starts) for law in ("right", "nussbaum")}
    kappa_runs = tuple(regulation(b_p, "nussbaum", kappa0=float(k0)) for k0 in kappa_starts)
    return StartSweep(float(b_p), starts, runs, kappa_starts, kappa_runs)


def zeros_of_N(kappa_low: float, kappa_high: float) -> np.ndarray:
    """The zeros of ``N(kappa) = kappa^2 cos kappa`` other than 0 (the odd multiples of ``pi/2``) in
    ``[kappa_low, kappa_high]``."""
    low, high = as_finite_scalar(kappa_low, "kappa_low"), as_finite_scalar(kappa_high, "kappa_high")
    j = np.arange(np.ceil(low / np.pi - 0.5), np.floor(high / np.pi - 0.5) + 1)
    return (2 * j + 1) * np.pi / 2


# --- figures -------------------------------------------------------------------------------------------------

def plot_function(ax_N, ax_average, name="kappa^2 cos kappa", kappa_max: float = 30.0):
    """``N(kappa)`` on ``ax_N``, and on ``ax_average`` its running integral divided by ``kappa`` (the average)."""
    N = function(name) if isinstance(name, str) else name
    kappa = np.linspace(0.0, kappa_max, 3001)
    ax_N.plot(kappa, _values(N, kappa), color="C2")
    ax_N.axhline(0.0, color="k", lw=1)
    ax_N.set(xlabel=r"$\kappa$ (dimensionless)", ylabel=r"$N(\kappa)$ (input per state unit)", title=r"$N(\kappa)$")
    k_avg, average = running_average(N, kappa_max)
    ax_average.plot(k_avg, average, color="C4")
    ax_average.axhline(0.0, color="k", lw=1)
    ax_average.set(xlabel=r"$\kappa$ (dimensionless)",
                   ylabel=r"$\frac{1}{\kappa}\int_0^\kappa N\,ds$ (input per state unit)", title="its running average")


def _clipped(values, floor=1e-12):
    return np.maximum(np.abs(values), floor)


def _above(values, floor):
    """``|values|``, with the samples below ``floor`` left out (NaN): a curve that falls below the floor ends
    there, instead of running along the axis where it would hide another."""
    magnitude = np.abs(np.asarray(values, dtype=float))
    return np.where(magnitude >= floor, magnitude, np.nan)


def plot_runs(ax_x, ax_right, runs: dict, right: str = "gain", every: int = 1, floor: float = 1e-10):
    """Scalar regulation runs by label: ``|x(t)|`` (log scale, down to ``floor``, where a curve that falls
    below it ends) on ``ax_x``; on ``ax_right`` the applied gain ``u/x`` (``right="gain"``) or ``|u(t)|`` on a log
    scale (``right="u"``). A run that stopped is drawn up to its stop, marked with an x. The legend goes
    outside, on the right."""
    for i, (label, res) in enumerate(runs.items()):
        colour = f"C{i}"
        t, x = res.t[::every], res.x[::every, 0]
        ax_x.semilogy(t, _above(x, floor), color=colour, label=label)
        if right == "u":
            ax_right.semilogy(t, _above(res.u[::every], floor), color=colour, label=label)
        else:
            ax_right.plot(t, applied_gain(res)[::every], color=colour, label=label)
        if not res.success and res.t_stop is not None:
            ax_x.plot(res.t[-1], abs(res.x[-1, 0]), "x", color=colour, ms=12, mew=3)
    ax_x.set(xlabel="time t (s)", ylabel=r"$|x|$ (state units)", title="State, log scale", ylim=(floor, None))
    if right == "u":
        ax_right.set(xlabel="time t (s)", ylabel=r"$|u|$ (input units)", title="Control, log scale",
                     ylim=(floor, None))
    else:
        ax_right.axhline(0.0, color="k", lw=1)
        ax_right.set(xlabel="time t (s)", ylabel=r"gain $u/x$ (input per state unit)", title="The gain applied")
    ax_right.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))


def plot_start_sweep(ax_x0, ax_kappa0, sweep: StartSweep):
    """:func:`start_sweep`'s peaks: over ``x(0)`` for both laws on ``ax_x0`` (log-log, with the line
    peak = start), over ``kappa_0`` for the Nussbaum law on ``ax_kappa0`` (with the zeros of ``N`` dotted)."""
    peaks = sweep.peaks
    ax_x0.loglog(sweep.starts, peaks["right"], "o-", color="C0", label="right sign")
    ax_x0.loglog(sweep.starts, peaks["nussbaum"], "s-", color="C2", label="Nussbaum")
    ax_x0.loglog(sweep.starts, sweep.starts, "k:", lw=1.5, label="peak = start")
    ax_x0.set(xlabel=r"start $x(0)$ (state units)", ylabel=r"peak $|x|$ (state units)", title=r"$\kappa_0=0$")
    ax_x0.legend(loc="upper left")
    ax_kappa0.semilogy(sweep.kappa_starts, sweep.kappa_peaks, "s-", color="C2")
    for zero in zeros_of_N(sweep.kappa_starts.min(), sweep.kappa_starts.max()):
        ax_kappa0.axvline(zero, color="k", ls=":", lw=1.5)
    ax_kappa0.set(xlabel=r"start $\kappa_0$ (dimensionless)", ylabel=r"peak $|x|$ (state units)",
                  title=r"$x(0)=1$; dotted: zeros of $N$")


def plot_noisy_runs(ax_x, ax_kappa, runs: dict, seconds: float = 1.0, every: int = 40):
    """Runs under measurement noise, by label: on ``ax_x`` the largest ``|x|`` of each stretch of ``seconds``
    (:func:`window_peaks`, log scale), on ``ax_kappa`` ``kappa(t)`` of the Nussbaum run among them (every
    ``every``-th sample) with the zeros of ``N`` it passes dotted."""
    for i, (label, res) in enumerate(runs.items()):
        ax_x.semilogy(*window_peaks(res, seconds), color=f"C{i}", label=label)
        if res.spec.nussbaum is not None:
            ax_kappa.plot(res.t[::every], res.kappa[::every], color=f"C{i}")
            for zero in zeros_of_N(res.kappa.min(), res.kappa.max()):
                ax_kappa.axhline(zero, color="k", ls=":", lw=1.5)
    ax_x.set(xlabel="time t (s)", ylabel=rf"largest $|x|$ per {seconds:g} s (state units)")
    ax_x.legend(loc="upper right")
    ax_kappa.set(xlabel="time t (s)", ylabel=r"$\kappa$ (dimensionless)",
                 title=r"Nussbaum $\kappa(t)$; dotted: zeros of $N$")


def plot_error_norms(ax, runs: dict, title: str = ""):
    """``||e(t)||`` (log scale) of runs of :func:`three_laws` (by law name, or any label)."""
    for label, res in runs.items():
        ax.semilogy(res.t, _clipped(np.linalg.norm(res.e, axis=1)), color=_COLOURS.get(label),
                    label=LAW_LABELS.get(label, label))
        if not res.success and res.t_stop is not None:
            ax.plot(res.t[-1], np.linalg.norm(res.e[-1]), "x", color=_COLOURS.get(label), ms=12, mew=3)
    ax.set(xlabel="time t (s)", ylabel=r"$\|e\|$ (state units)", title=title)


# --- the explorer --------------------------------------------------------------------------------------------

#: The b_p slider of :func:`law_explorer`: -4 ... 4 in steps of 0.5, zero left out.
EXPLORER_BP = tuple(float(v) for v in np.concatenate([np.arange(-8, 0), np.arange(1, 9)]) * 0.5)


def _outcome(res) -> str:
    if res.success:
        return f"||e(T)|| = {np.linalg.norm(res.e[-1]):.1e}"
    return f"stopped at t = {res.t_stop:.2f} s" if res.t_stop is not None else "not trusted"


def law_explorer(spec: LoopSpec | None = None, gamma: float = 1.0):
    """A small explorer: the sign control with its third choice, "unknown (Nussbaum)", and ``b_p``, on one plant.

    The plant is ``spec`` (default the lesson's example); each redraw runs the chosen law (the settings of
    :func:`~mrac_lesson.spec.sign_settings`, the Nussbaum law with rate ``gamma``) and draws ``||e(t)||``
    and ``u(t)``, with the other two laws' ``||e||`` faint behind, so the three can be compared.
    Returns a :class:`~mrac_lesson.widgets.sliders.FigureSliders`.
    """
    import ipywidgets as widgets

    from ..widgets.sliders import FigureSliders

    base = (LESSON_EXAMPLE if spec is None else spec).replace(nussbaum=None)
    style = {"description_width": "5em"}
    start = min(EXPLORER_BP, key=lambda v: abs(v - base.b_p))
    controls = {
        "choice": widgets.ToggleButtons(options=SIGN_CHOICES, value=1.0, description="ŝ_b (law)",
                                        style=dict(style, button_width="auto")),
        "b_p": widgets.SelectionSlider(options=EXPLORER_BP, value=start, description="b_p (plant)", style=style,
                                       continuous_update=False, layout=widgets.Layout(width="28em")),
    }

    def law(option, b_p):
        if isinstance(option, str):
            return "nussbaum"
        return "right" if option == np.sign(b_p) else "wrong"

    def draw(fig, choice, b_p):
        runs = {option: simulate(base, b_p=b_p, **sign_settings(option, Nussbaum(gamma=gamma)))
                for _, option in SIGN_CHOICES}
        chosen, name = runs[choice], law(choice, b_p)
        ax_e, ax_u = fig.subplots(1, 2)
        for option, res in runs.items():
            if option != choice:
                ax_e.semilogy(res.t, _clipped(np.linalg.norm(res.e, axis=1)), color="0.75", lw=1.5)
        ax_e.semilogy(chosen.t, _clipped(np.linalg.norm(chosen.e, axis=1)), color=_COLOURS[name], lw=2.5)
        ax_e.set(xlabel="time t (s)", ylabel=r"$\|e\|$ (state units)",
                 title=f"{LAW_LABELS[name]} (grey: the other two)")
        ax_u.plot(chosen.t, chosen.u, color=_COLOURS[name])
        ax_u.set(xlabel="time t (s)", ylabel="control u (input units)", title="Control")
        return " | ".join(f"{LAW_LABELS[law(option, b_p)]}: {_outcome(runs[option])}" for _, option in SIGN_CHOICES)

    return FigureSliders(draw, controls, figsize=(9.5, 3.8))
