"""Sweeps: many runs of the lesson's RK4 loop in one call, in parallel.

Each run may have its own adaptation gain ``Gamma``, plant gain ``b_p``,
implemented sign ``s_hat``, initial state ``x(0)`` and reference amplitude;
the plant coefficients, the reference model (hence ``P``) and the shape of the
command are shared. Only summaries are kept per run (final state, peaks,
status), so a sweep of thousands of runs stays small in memory; rerun one
case with :func:`mrac_lesson.simulate` to see its whole trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoop, default_gamma, default_x0
from .design import matching_parameters
from .dynamics import STOP_OK, rk4_batch
from .errors import MRACInputError
from .references import make_reference, sample_reference
from .simulation import DEFAULT_BOUND, time_grid
from .validation import as_bound, as_finite_scalar, as_finite_vector, as_sign, as_spd_matrix

__all__ = ["BatchResult", "simulate_batch"]


@dataclass(frozen=True)
class BatchResult:
    """Summaries of a sweep, one entry (or row) per run.

    Attributes
    ----------
    bp, sign, ref_amplitude : (N,) ndarray
        The swept scalars of each run.
    gamma : (N, n + 1, n + 1) ndarray
    x0 : (N, n) ndarray
    status : (N,) ndarray of int
        0 finished, 1 diverged.
    t_stop : (N,) ndarray
        Time at which a diverged run stopped (``nan`` for finished runs).
    z_final : (N, 3n + 1) ndarray
        Last valid augmented state ``[x, x_m, theta_hat]``.
    e_final_norm, peak_e, peak_u : (N,) ndarray
        ``||e||`` at the last valid sample, ``max |e_i|`` and ``max |u|`` over the run.
    theta_star : (N, n + 1) ndarray
        Matching parameters of each run.
    """

    bp: np.ndarray
    sign: np.ndarray
    ref_amplitude: np.ndarray
    gamma: np.ndarray
    x0: np.ndarray
    status: np.ndarray
    t_stop: np.ndarray
    z_final: np.ndarray
    e_final_norm: np.ndarray
    peak_e: np.ndarray
    peak_u: np.ndarray
    theta_star: np.ndarray

    @property
    def runs(self) -> int:
        return self.bp.size

    @property
    def n(self) -> int:
        return self.x0.shape[1]

    @property
    def theta_final(self) -> np.ndarray:
        return self.z_final[:, 2 * self.n:]

    @property
    def diverged(self) -> np.ndarray:
        return self.status != 0

    @property
    def sign_mismatch(self) -> np.ndarray:
        return self.sign != np.sign(self.bp)


def _sweep_length(**values) -> int:
    """Number of runs implied by the swept values: ``(name, value, item_ndim)`` triples."""
    sizes = {name: np.shape(v)[0] for name, (v, item_ndim) in values.items() if np.ndim(v) > item_ndim}
    if len(set(sizes.values())) > 1:
        raise MRACInputError(sorted(sizes)[-1], f"sweep lengths disagree: {sizes}")
    return next(iter(sizes.values()), 1)


def _per_run(value, runs: int, item_ndim: int, check) -> np.ndarray:
    """Broadcast ``value`` to ``runs`` items of ``item_ndim`` dimensions, each passed through ``check``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == item_ndim:
        arr = np.broadcast_to(arr, (runs,) + arr.shape)
    return np.ascontiguousarray([check(item) for item in arr], dtype=float)


def _checked_bp(value) -> float:
    b_p = float(value)
    if not np.isfinite(b_p) or b_p == 0.0:
        raise MRACInputError("bp", f"every b_p must be finite and nonzero, got {b_p:g}")
    return b_p


def simulate_batch(*, bp=2.0, sign=1.0, gamma=None, x0=None, ref_amplitude=1.0, plant_a=(1.0, 1.2),
                   model_a=(4.0, 4.0), bm=4.0, Q=None, t_final=20.0, dt=0.002, reference="step",
                   ref_frequency=0.2, bound=DEFAULT_BOUND) -> BatchResult:
    """Run the RK4 loop for many parameter sets (lesson section 8, one run per set).

    Parameters
    ----------
    bp, sign, ref_amplitude : float or (N,) array_like
        Plant gain, implemented sign and reference amplitude of each run.
    gamma : (n + 1,) or (N, n + 1) array_like, optional
        Diagonals of the adaptation gains (one row per run); default
        ``diag(8, ..., 8, 5)``. Sweeps take diagonal gains only.
    x0 : (n,) or (N, n) array_like, optional
        Plant initial states; default the lesson's ``(0.7, -0.4)``.
    plant_a, model_a, bm, Q, t_final, dt, reference, ref_frequency, bound
        Shared by every run, as in :func:`mrac_lesson.simulate`; ``reference``
        is evaluated at unit amplitude and scaled per run.

    Returns
    -------
    BatchResult

    Examples
    --------
    >>> sweep = simulate_batch(bp=np.linspace(0.5, 4.0, 8))
    >>> bool(sweep.diverged.any())
    False
    """
    # Plant coefficients, model, Q and so P are shared; b_p, s_hat and Gamma vary per run (the b_p and the
    # sign given here only let the shared loop pass its own checks).
    shared = ClosedLoop.from_coefficients(plant_a, 1.0, model_a, bm, 1.0, None, Q)
    n = shared.order
    gamma = default_gamma(n) if gamma is None else gamma
    x0 = default_x0(n) if x0 is None else x0
    runs = _sweep_length(bp=(bp, 0), sign=(sign, 0), ref_amplitude=(ref_amplitude, 0), gamma=(gamma, 1), x0=(x0, 1))
    bp_runs = _per_run(bp, runs, 0, _checked_bp)
    sign_runs = _per_run(sign, runs, 0, as_sign)
    amp_runs = _per_run(ref_amplitude, runs, 0, lambda v: as_finite_scalar(v, "ref_amplitude"))
    G = _per_run(gamma, runs, 1, lambda g: as_spd_matrix(as_finite_vector(g, "gamma", n + 1), "gamma", n + 1))
    X0 = _per_run(x0, runs, 1, lambda v: as_finite_vector(v, "x0", n))
    bound = as_bound(bound)

    t, h = time_grid(t_final, dt)
    steps = t.size - 1
    r_unit = sample_reference(make_reference(reference, 1.0, ref_frequency), np.linspace(0.0, t[-1], 2 * steps + 1))
    z0 = np.ascontiguousarray(np.column_stack([X0, np.zeros((runs, n)), np.zeros((runs, n + 1))]))
    A_p = np.ascontiguousarray(np.broadcast_to(shared.plant.A_p, (runs, n, n)))
    z_final = np.empty_like(z0)
    n_kept = np.empty(runs, dtype=np.int64)
    code = np.empty(runs, dtype=np.int64)
    peak_e = np.empty(runs)
    peak_u = np.empty(runs)
    rk4_batch(z0, r_unit, amp_runs, h, steps, A_p, bp_runs, shared.model.A_m, float(shared.model.b_m),
              shared.Pb0, G, sign_runs, bound, z_final, n_kept, code, peak_e, peak_u)

    diverged = code != STOP_OK
    t_stop = np.where(diverged, t[np.minimum(n_kept, steps)], np.nan)
    e_final = z_final[:, :n] - z_final[:, n:2 * n]
    theta_star = np.array([matching_parameters(shared.plant.A_p, b, shared.model.A_m, shared.model.b_m)
                           for b in bp_runs])
    return BatchResult(bp_runs, sign_runs, amp_runs, G, X0, diverged.astype(int), t_stop, z_final,
                       np.linalg.norm(e_final, axis=1), peak_e, peak_u, theta_star)
