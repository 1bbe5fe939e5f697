"""Persistent excitation, previewed: what a command pins of the estimates (``11_persistent_excitation``).

The theorem of ``03_adaptive_law_and_proof`` gives ``e -> 0``, not
``theta_hat -> theta*``. Once the error is gone the loop runs on the
reference model's steady state, and the law
``theta_hat_dot = -s_b Gamma omega sigma_e`` has stopped; what the estimate
must satisfy there is ``theta_tilde^T omega_ss(t) = 0`` for the steady-state
regressor ``omega_ss = [x_m,ss; r]`` (the plant then receives the same input
as under ``theta*``). So the command decides how many directions of
``theta_tilde`` are pinned:

* a constant ``r`` gives one real vector ``omega_ss``: ONE linear relation,
  the plane of :func:`step_fit` (for the lesson's example
  ``theta_x1 + theta_r = theta*_x1 + theta*_r = 0.5``, with ``theta_x2``
  free because ``x2 = 0`` at rest);
* each sinusoid of a distinct frequency ``f`` gives ``omega_ss(t) = Re(v e^{j 2 pi f t})``
  with a complex ``v`` (:func:`steady_regressor`): TWO relations
  (``Re v`` and ``Im v``); :func:`excitation` stacks them and counts the rank.

With ``n + 1`` parameters a sum of ``q`` sines pins ``min(2q, n + 1)`` of them
(:func:`pinned_count`), so ``ceil((n + 1) / 2)`` frequencies suffice
(:func:`frequencies_needed`); :func:`sum_of_sines` builds such commands.
The lesson leaves the signal condition for parameter convergence to Chapter 10
of its course; the condition previewed here, the suite's own addition, is the
standard one, *persistent excitation*. A command holds at most
:data:`MAX_FREQUENCIES` distinct frequencies (more is refused, naming the
parameter). (``q`` counts frequencies; ``k_p`` is kept for the high-frequency gain.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.closed_loop import ClosedLoop
from ..core.errors import MRACInputError
from ..core.references import MultiSine
from ..core.spec import LoopSpec, spec_from
from ..core.systems import input_vector
from ..core.validation import as_finite_scalar, as_finite_vector, as_positive_scalar, is_whole_number, short_repr

__all__ = ["StepFit", "step_fit", "steady_regressor", "Excitation", "excitation", "pinned_count", "excitation_gramian",
           "frequencies_needed", "sum_of_sines", "parameter_error_norm", "excitation_sliders", "MAX_FREQUENCIES"]

#: Singular values below this fraction of the largest count as zero in :func:`excitation`'s rank.
RANK_TOL = 1e-9
#: Most distinct frequencies in one command (:func:`excitation`, :func:`sum_of_sines`): ``n + 1`` parameters
#: need ``ceil((n + 1) / 2)``, so 50 covers a loop of order 99.
MAX_FREQUENCIES = 50


def steady_regressor(spec: LoopSpec | None = None, frequency: float = 0.0) -> np.ndarray:
    """The steady-state regressor ``omega_ss = [x_m,ss; r]`` per unit command at ``frequency`` (Hz).

    For ``r(t) = Re(e^{j 2 pi f t})`` the reference model settles to
    ``x_m,ss(t) = Re((j 2 pi f I - A_m)^{-1} b0 b_m e^{j 2 pi f t})``; the returned complex vector
    ``v = [(j 2 pi f I - A_m)^{-1} b0 b_m; 1]`` gives ``omega_ss(t) = Re(v e^{j 2 pi f t})``. At ``f = 0`` it
    is real: the model's DC state and ``r = 1`` (``(1, 0, 1)`` for the lesson's model). Used in
    ``11_persistent_excitation``.

    Parameters
    ----------
    spec : LoopSpec, optional
        Gives the reference model ``a_m, b_m`` (default the lesson's).
    frequency : float
        Hz, >= 0.

    Returns
    -------
    (n + 1,) ndarray, complex (real at ``frequency = 0``)
    """
    spec = spec_from(spec)
    f = as_finite_scalar(frequency, "frequency")
    if f < 0:
        raise MRACInputError("frequency", f"must be >= 0 Hz, got {f:g}")
    model = ClosedLoop(spec).model
    n = spec.order
    s = 2j * np.pi * f
    x = np.linalg.solve(s * np.eye(n) - model.A_m, input_vector(n) * model.b_m)
    v = np.concatenate([x, [1.0]])
    return v.real.copy() if f == 0 else v


@dataclass(frozen=True)
class StepFit:
    """The estimates that fit a constant command as well as ``theta*``: the plane ``normal . theta = offset``.

    Built by :func:`step_fit` (``11_persistent_excitation``). ``normal`` is the steady-state regressor
    ``omega_ss = [x_m,ss; r]`` of a unit step; an estimate on the plane gives the plant at rest the input
    ``theta^T omega_ss = theta*^T omega_ss`` that holds it at ``x = x_m,ss``, i.e. the closed loop's DC gain is the
    model's. Components of ``normal`` that are 0 (the states that are 0 at rest) leave their parameters free.

    Attributes
    ----------
    normal : (n + 1,) ndarray
    offset : float
        ``normal . theta*``, equal to the input that holds the plant at rest, ``a_1 x_m1,ss / b_p``.
    theta_star : (n + 1,) ndarray

    The plane does not depend on the step's height: a step of height ``A`` has ``A omega_ss`` as its regressor.
    """

    normal: np.ndarray
    offset: float
    theta_star: np.ndarray

    def residual(self, theta) -> np.ndarray:
        """``normal . theta - offset`` for one estimate (n + 1,) or many (..., n + 1): 0 on the plane."""
        theta = np.asarray(theta, dtype=float)
        if theta.shape[-1:] != self.normal.shape:
            raise MRACInputError("theta", f"needs {self.normal.size} components (theta_x..., theta_r), "
                                          f"got shape {theta.shape}")
        return theta @ self.normal - self.offset

    @property
    def free(self) -> np.ndarray:
        """Indices of the parameters the step does not constrain at all (``normal`` is 0 there)."""
        return np.flatnonzero(self.normal == 0)

    def theta_r_on_plane(self, theta_x) -> np.ndarray:
        """The ``theta_r`` that puts ``(theta_x, theta_r)`` on the plane, for given ``theta_x`` (..., n)."""
        theta_x = np.asarray(theta_x, dtype=float)
        if theta_x.shape[-1:] != (self.normal.size - 1,):
            raise MRACInputError("theta_x", f"needs {self.normal.size - 1} components, got shape {theta_x.shape}")
        return (self.offset - theta_x @ self.normal[:-1]) / self.normal[-1]


def step_fit(spec: LoopSpec | None = None) -> StepFit:
    """The plane of estimates that fit a unit step as well as ``theta*`` (``11_persistent_excitation``).

    At rest ``x = x_m = x_m,ss = -A_m^{-1} b0 b_m`` and ``theta_hat_dot = 0``; the plant stays there when its
    input equals ``theta*^T omega_ss``, so every estimate with ``theta^T omega_ss = theta*^T omega_ss`` tracks the
    step. For the lesson's example ``omega_ss = (1, 0, 1)`` and the relation is
    ``theta_x1 + theta_r = 0.5``, with ``theta_x2`` free.

    Parameters
    ----------
    spec : LoopSpec, optional
        The plant and the model (default the lesson's example).
    """
    spec = spec_from(spec)
    loop = ClosedLoop(spec)
    normal = steady_regressor(spec, 0.0)
    normal.setflags(write=False)
    theta_star = np.array(loop.theta_star, dtype=float)
    theta_star.setflags(write=False)
    return StepFit(normal, float(normal @ theta_star), theta_star)


@dataclass(frozen=True)
class Excitation:
    """What a command of constant part and sinusoids pins of the ``n + 1`` parameters (:func:`excitation`).

    Attributes
    ----------
    frequencies : tuple of float
        The distinct positive frequencies (Hz).
    constant : bool
        Whether the command has a nonzero constant part.
    directions : (m, n + 1) ndarray
        The real vectors the steady-state regressor spans (``Re v``, ``Im v`` per frequency; ``omega_ss`` of the
        constant part): ``theta_tilde`` is pinned along these.
    rank : int
        How many independent directions they span: the number of pinned combinations.
    unpinned : (n + 1 - rank, n + 1) ndarray
        Orthonormal basis of the directions the command leaves free (``theta_tilde`` may stop anywhere along them).
    """

    frequencies: tuple
    constant: bool
    directions: np.ndarray
    rank: int
    unpinned: np.ndarray

    @property
    def n_params(self) -> int:
        return self.directions.shape[1]

    @property
    def pins_all(self) -> bool:
        """True when every parameter is pinned: ``theta_hat -> theta*`` once the error is gone."""
        return self.rank == self.n_params


def excitation(spec: LoopSpec | None = None, frequencies=(), *, constant: bool = False) -> Excitation:
    """The directions of ``theta_tilde`` pinned by a command with these sinusoids (and a constant part).

    Implements the count of ``11_persistent_excitation`` from the reference model itself: the rank of the real
    vectors spanned by the steady-state regressor (:func:`steady_regressor`), not the formula of
    :func:`pinned_count`.

    Parameters
    ----------
    spec : LoopSpec, optional
    frequencies : sequence of float
        Positive, distinct frequencies in Hz (may be empty; at most :data:`MAX_FREQUENCIES`).
    constant : bool
        Whether ``r`` has a nonzero constant part.
    """
    spec = spec_from(spec)
    freqs = as_finite_vector(frequencies, "frequencies") if np.size(frequencies) else np.zeros(0)
    if freqs.size > MAX_FREQUENCIES:
        raise MRACInputError("frequencies", f"holds {freqs.size:,} frequencies; a command has at most "
                                            f"{MAX_FREQUENCIES} (n + 1 parameters need ceil((n + 1) / 2))")
    if np.any(freqs <= 0):
        raise MRACInputError("frequencies", f"must be positive (Hz); a constant part is constant=True, got "
                                            f"{short_repr(freqs)}")
    if np.unique(freqs).size != freqs.size:
        raise MRACInputError("frequencies", f"must be distinct: a repeated frequency adds nothing, got "
                                            f"{short_repr(freqs)}")
    rows = [steady_regressor(spec, 0.0)] if constant else []
    for f in freqs:
        v = steady_regressor(spec, f)
        rows += [v.real, v.imag]
    n_params = spec.order + 1
    directions = np.array(rows, dtype=float).reshape(-1, n_params)
    if directions.shape[0]:
        _, sv, vt = np.linalg.svd(directions)
        rank = int(np.sum(sv > RANK_TOL * sv[0]))
        unpinned = vt[rank:]
    else:
        rank, unpinned = 0, np.eye(n_params)
    return Excitation(tuple(float(f) for f in freqs), bool(constant), directions, rank, unpinned)


def pinned_count(q: int, n_params: int, *, constant: bool = False) -> int:
    """How many of ``n_params`` parameters ``q`` distinct sinusoids (and a constant part) pin: ``min(2q + c, n_params)``.

    One frequency pins two (the sine and the cosine part of the steady-state regressor); a constant pins one.
    The counting rule of ``11_persistent_excitation`` (true for generic frequencies; :func:`excitation`
    computes the rank for actual ones).
    """
    for name, value in (("q", q), ("n_params", n_params)):
        if not is_whole_number(value) or value < 0:
            raise MRACInputError(name, f"must be a non-negative integer, got {short_repr(value)}")
    return int(min(2 * q + (1 if constant else 0), n_params))


def frequencies_needed(n_params: int, *, constant: bool = False) -> int:
    """Fewest distinct frequencies that pin all ``n_params`` parameters: ``ceil((n_params - c) / 2)``."""
    if not is_whole_number(n_params) or n_params < 1:
        raise MRACInputError("n_params", f"must be a positive integer, got {short_repr(n_params)}")
    return int(math.ceil(max(n_params - (1 if constant else 0), 0) / 2))


def sum_of_sines(q: int, base_frequency: float = 0.3, amplitude: float = 4.0, *, harmonics=None) -> MultiSine:
    """A command of ``q`` sinusoids: ``sum_i (amplitude / q) sin(2 pi h_i f_0 t)``, odd harmonics by default.

    Used in ``11_persistent_excitation`` as ``ml.simulate(reference=sum_of_sines(2))``.

    Parameters
    ----------
    q : int
        Number of distinct frequencies, 1 to :data:`MAX_FREQUENCIES`.
    base_frequency : float
        ``f_0`` in Hz.
    amplitude : float
        Sum of the sines' amplitudes (the command never exceeds it in size).
    harmonics : sequence of int, optional
        The multiples ``h_i`` of ``f_0`` (default ``1, 3, 5, ...``: odd harmonics, all distinct).

    Returns
    -------
    MultiSine
        A callable ``r(t)`` (vectorised) with ``frequencies`` and ``amplitudes``.
    """
    if not is_whole_number(q) or q < 1:
        raise MRACInputError("q", f"must be a positive integer (number of frequencies), got {short_repr(q)}")
    if q > MAX_FREQUENCIES:
        raise MRACInputError("q", f"asks for {short_repr(q)} frequencies; a command has at most {MAX_FREQUENCIES}")
    f0 = as_positive_scalar(base_frequency, "base_frequency")
    amp = as_finite_scalar(amplitude, "amplitude")
    if amp == 0:
        raise MRACInputError("amplitude", "must be nonzero: a zero command excites nothing")
    if harmonics is None:
        h = 2 * np.arange(int(q)) + 1.0
    else:
        h = as_finite_vector(harmonics, "harmonics", int(q))
        if np.any(h <= 0) or np.unique(h).size != h.size:
            raise MRACInputError("harmonics", f"must be {q} distinct positive multiples, got {short_repr(h)}")
    return MultiSine(tuple([amp / q] * int(q)), tuple(float(f0 * hi) for hi in h))


def parameter_error_norm(result) -> np.ndarray:
    """``||theta_hat(t) - theta*||`` along a simulated run (``11_persistent_excitation``, log-scale figure)."""
    theta_tilde = getattr(result, "theta_tilde", None)
    if theta_tilde is None:
        raise MRACInputError("result", f"must be a SimulationResult (from ml.simulate), got {short_repr(result)}")
    return np.linalg.norm(np.asarray(theta_tilde), axis=1)


def excitation_gramian(result, window: float) -> np.ndarray:
    """``int omega omega^T dt`` over the last ``window`` seconds of a run (trapezoidal rule on its samples).

    Persistent excitation asks this matrix to be at least ``alpha I`` (``alpha > 0``) over every window of some
    length; its smallest eigenvalue, near 0 for a command that leaves a direction unpinned, is what
    ``11_persistent_excitation`` reads.

    Parameters
    ----------
    result : SimulationResult
    window : float
        Seconds, at most the run's length.

    Returns
    -------
    (n + 1, n + 1) ndarray
    """
    t = getattr(result, "t", None)
    if t is None or getattr(result, "x", None) is None:
        raise MRACInputError("result", f"must be a SimulationResult (from ml.simulate), got {short_repr(result)}")
    window = as_positive_scalar(window, "window")
    if window > t[-1] - t[0] + 1e-12:
        raise MRACInputError("window", f"must not exceed the run's {t[-1] - t[0]:g} s, got {window:g} s")
    keep = t >= t[-1] - window - 1e-12
    omega = np.column_stack([np.asarray(result.x)[keep], np.asarray(result.r)[keep]])
    products = omega[:, :, None] * omega[:, None, :]
    return np.trapezoid(products, t[keep], axis=0) if hasattr(np, "trapezoid") else np.trapz(products, t[keep], axis=0)


def excitation_sliders(spec: LoopSpec | None = None, *, t_final: float = 60.0, dpi: int = 100):
    """Sliders for the number of frequencies ``q`` and the base frequency: ``||theta_tilde(t)||`` on a log scale.

    Each move runs one :func:`~mrac_lesson.simulate` of ``t_final`` seconds with :func:`sum_of_sines`
    (``11_persistent_excitation``). Returns a :class:`~mrac_lesson.widgets.sliders.FigureSliders`.
    """
    import ipywidgets as widgets

    from ..core.simulation import simulate
    from ..widgets.sliders import FigureSliders

    spec = spec_from(spec).replace(t_final=as_positive_scalar(t_final, "t_final"))
    n_params = spec.order + 1
    wide = {"description_width": "initial"}              # the labels in full, not cut to the default width
    controls = {
        "q": widgets.IntSlider(value=1, min=1, max=4, description="frequencies q", style=wide),
        "base_frequency": widgets.FloatSlider(value=0.3, min=0.05, max=1.0, step=0.05, description="f0 (Hz)",
                                              style=wide),
    }

    def draw(fig, q, base_frequency):
        ax = fig.subplots()
        command = sum_of_sines(q, base_frequency)
        res = simulate(spec, reference=command)
        ax.semilogy(res.t, np.maximum(parameter_error_norm(res), 1e-16))
        listed = ", ".join(f"{f:.3g}" for f in command.frequencies)
        ax.set(xlabel="time t (s)", ylabel=r"$\|\hat\theta-\theta^*\|$ (parameter units)", ylim=(1e-10, 10),
               title=f"{q} frequenc{'y' if q == 1 else 'ies'} ({listed} Hz) pin{'s' if q == 1 else ''} "
                     f"{excitation(spec, command.frequencies).rank} of {n_params} directions")
        ax.grid(True, alpha=0.4)
        return f"q = {q}, f0 = {base_frequency:g} Hz: final ||theta_hat - theta*|| = {parameter_error_norm(res)[-1]:.2e}"

    return FigureSliders(draw, controls, figsize=(9.5, 3.6), dpi=dpi)
