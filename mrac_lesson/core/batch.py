"""Sweeps: many runs of the lesson's RK4 loop in one call, in parallel.

``simulate_batch(spec, b_p=[...], Gamma=[...])`` runs one loop per row: each
keyword is a *column* of per-run values of a :class:`~mrac_lesson.spec.LoopSpec`
setting, and every run uses ``spec`` (default the lesson's example) for the
rest. The per-run settings are those the compiled kernel can vary without a
new ``P``: the plant (``a_p``, ``b_p``), the implemented sign ``sign_b``, the
adaptation gain ``Gamma`` (a diagonal or a full matrix per run), the initial
state (``x0``, ``xm0``, ``theta0``) and ``ref_amplitude``. The reference
model and ``Q`` (hence ``P``), the horizon, the step, the shape of the command,
the bound and the options (``disturbance``, ``u_max``, ``tau_a``,
``sigma_mod``, ...) are shared. Each value is checked by the same rule as in
:func:`~mrac_lesson.simulate`, with the same message.

Only summaries are kept per run (final state, peaks, status), so a sweep of
thousands of runs stays small in memory; rerun one case with
:func:`~mrac_lesson.simulate` (``sweep.spec_of(j)``) to see its trajectory.

A sweep's work and memory are bounded as one run's are (:data:`~mrac_lesson.spec.MAX_STEPS`,
:data:`~mrac_lesson.spec.MAX_TRAJECTORY_BYTES`): at most :data:`MAX_SWEEP_STEPS` steps over all its runs
and :data:`MAX_SWEEP_BYTES` for its per-run values, refused before any run starts with the size it would
need (:func:`sweep_size`).
"""

from __future__ import annotations

import inspect
import time
from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoop
from .design import matching_parameters
from .dynamics import (BATCH_PER_RUN, BATCH_STATS, STOP_OK, BatchParams, announce_compile, in_jupyter_kernel, notice,
                       rk4_batch)
from .errors import MRACInputError
from .references import as_reference, sample_reference
from .simulation import (H_RHO_LIMIT, STATUS_DIVERGED, STATUS_STEP_TOO_LARGE, STATUS_SUCCESS, disturbance_samples,
                         energy_rose, finite_bound, status_of, stop_reason)
from .spec import FIELDS, MAX_TRAJECTORY_BYTES, LoopSpec, check_keywords, spec_from
from .systems import companion_matrix
from .validation import (as_finite_scalar, as_finite_vector, as_gain, as_positive_scalar, as_sign, as_spd_matrix,
                         is_whole_number, short_repr)
from .values import ArrayValue, read_only

__all__ = ["BatchResult", "simulate_batch", "sweep_size", "SWEEPABLE", "MAX_SWEEP_STEPS", "MAX_SWEEP_BYTES"]

#: Settings that may differ from run to run, with the rule that checks one run's value.
SWEEPABLE = ("a_p", "b_p", "sign_b", "Gamma", "x0", "xm0", "theta0", "ref_amplitude")
#: Most RK4 steps of one sweep, over all its runs: 100,000 runs of the lesson's example (10,000 steps each, the
#: largest Monte Carlo of ``topics.sweeps``), a minute or two on a laptop; a larger sweep is refused before it starts.
MAX_SWEEP_STEPS = 1_000_000_000
#: Most memory a sweep's per-run values (the checked columns, the states, the summaries) may take.
MAX_SWEEP_BYTES = MAX_TRAJECTORY_BYTES
#: Bytes a Python object and its place in a list cost beside its numbers (a checked item of a column).
_ITEM_OVERHEAD = 120
#: Runs per chunk between progress reports.
CHUNK = 500
#: Seconds a sweep runs before its progress is shown.
PROGRESS_AFTER = 1.0


@dataclass(frozen=True, eq=False)
class BatchResult(ArrayValue):
    """Summaries of a sweep, one entry (or row) per run; field names follow :class:`~mrac_lesson.SimulationResult`.

    Attributes
    ----------
    spec : LoopSpec
        The shared settings.
    columns : dict
        The swept settings, one checked value per run (read-only arrays; ``Gamma`` as full matrices).
    b_p, sign_b, ref_amplitude : (N,) ndarray
        Plant gain, implemented sign and command amplitude of every run.
    Gamma : (N, n + 1, n + 1) ndarray
    z0 : (N, 3n + 1) ndarray
        Initial augmented state of every run.
    status : (N,) ndarray of int
        0 finished, 1 diverged, 2 step too large (see :class:`~mrac_lesson.SimulationResult`).
    t_stop : (N,) ndarray
        Time of the first sample not kept (``nan`` for finished runs).
    z_final : (N, 3n + 1) ndarray
        Last kept augmented state ``[x, x_m, theta_hat]``.
    final_error_norm, peak_e, peak_u, h_rho : (N,) ndarray
        ``||e||`` at the last kept sample, ``max |e_i|``, ``max |u|`` and the largest ``h rho`` of each run.
    theta_star : (N, n + 1) ndarray
        Matching parameters of each run.
    t_settle : (N,) ndarray
        Settling time: from it on ``max_i |e_i| <= settle_tol`` for the rest of the run (0 if always;
        ``nan`` if the run did not finish, or its last sample is still outside).
    settle_tol : float
        The tolerance of ``t_settle``.
    """

    spec: LoopSpec
    columns: dict
    b_p: np.ndarray
    sign_b: np.ndarray
    ref_amplitude: np.ndarray
    Gamma: np.ndarray
    A_p: np.ndarray
    z0: np.ndarray
    status: np.ndarray
    t_stop: np.ndarray
    z_final: np.ndarray
    final_error_norm: np.ndarray
    peak_e: np.ndarray
    peak_u: np.ndarray
    h_rho: np.ndarray
    theta_star: np.ndarray
    t_settle: np.ndarray
    settle_tol: float

    @property
    def runs(self) -> int:
        return self.b_p.size

    @property
    def n(self) -> int:
        return self.spec.order

    @property
    def final_theta(self) -> np.ndarray:
        return self.z_final[:, 2 * self.n: 3 * self.n + 1]

    @property
    def success(self) -> np.ndarray:
        return self.status == STATUS_SUCCESS

    @property
    def diverged(self) -> np.ndarray:
        return self.status == STATUS_DIVERGED

    @property
    def sign_mismatch(self) -> np.ndarray:
        """Runs whose implemented sign is not sgn b_p (none under the Nussbaum law, which reads no sign)."""
        return (self.sign_b != np.sign(self.b_p)) & (self.spec.nussbaum is None)

    def spec_of(self, j: int) -> LoopSpec:
        """The full settings of run ``j``, to rerun it with :func:`~mrac_lesson.simulate`."""
        if not is_whole_number(j) or not -self.runs <= j < self.runs:
            raise MRACInputError("j", f"must be a run number in 0..{self.runs - 1}, got {short_repr(j)}")
        j = int(j)
        return self.spec.replace(**{name: _plain(values[j]) for name, values in self.columns.items()})


def _plain(value):
    value = np.asarray(value)
    return float(value) if value.ndim == 0 else value.tolist()


def sweep_size(spec: LoopSpec, runs: int, swept=()) -> tuple:
    """``(steps, bytes)`` a sweep of ``runs`` runs of ``spec`` needs: its RK4 steps over all runs, and the memory
    of its per-run values (the settings ``swept`` checked one by one, the initial, final and rejected states,
    the plant and gain matrices, the matching parameters and the summaries), in bytes.

    :func:`simulate_batch` refuses a sweep beyond :data:`MAX_SWEEP_STEPS` or :data:`MAX_SWEEP_BYTES`.
    """
    n, state = spec.order, spec.state_size
    item = {"a_p": n, "Gamma": (n + 1) ** 2, "x0": n, "xm0": n, "theta0": n + 1}
    # each column kept as one array; while it is checked, also as a list of one Python object per run
    per_column = sum(8 * item.get(name, 1) for name in swept)
    per_column += max((8 * item.get(name, 1) + _ITEM_OVERHEAD for name in swept), default=0)
    numbers = (3 * state                              # z0, z_final, z_rejected
               + len(BATCH_STATS) + 4                 # the kernel's statistics and their integer copies
               + n * n + (n + 1) ** 2 + 3             # A_p, Gamma, b_p, sign_b, r_scale as the kernel reads them
               + (n + 1) + n + 8)                     # theta*, e(T), status, t_stop, ||e||, peaks, h rho, t_settle
    return int(runs) * int(spec.steps), int(runs) * (8 * numbers + per_column)


def _check_size(spec: LoopSpec, runs: int, columns) -> None:
    """Refuse, naming the first swept setting (it sets the number of runs), a sweep beyond the bounds."""
    steps, size = sweep_size(spec, runs, tuple(columns))
    name = next(iter(columns))
    if steps > MAX_SWEEP_STEPS:
        raise MRACInputError(name, f"{runs:,} runs of {spec.steps:,} steps each would take {steps:,} steps, more "
                                   f"than {MAX_SWEEP_STEPS:,} in one sweep: split it into smaller sweeps, or use a "
                                   "larger dt or a shorter t_final in spec=")
    if size > MAX_SWEEP_BYTES:
        raise MRACInputError(name, f"{runs:,} runs would need {size / 1024 ** 3:.1f} GiB for the sweep's per-run "
                                   f"values (limit {MAX_SWEEP_BYTES / 1024 ** 3:.0f} GiB): split it into smaller "
                                   "sweeps")


def _column(name, values, runs, check):
    """The per-run values of one swept setting, each passed through ``check`` (ragged items are fine here)."""
    if not isinstance(values, (list, tuple, np.ndarray)) or isinstance(values, np.ndarray) and values.ndim == 0:
        raise MRACInputError(name, f"a sweep takes one value per run (a list or an array), got "
                                   f"{short_repr(values)}; set a value shared by every run in spec= instead")
    try:
        items = list(values)
    except Exception:  # an iteration that raises
        raise MRACInputError(name, f"a sweep takes one value per run (a list or an array), got "
                                   f"{short_repr(values)}") from None
    if len(items) != runs:
        raise MRACInputError(name, f"has {len(items)} values but the sweep has {runs} runs")
    return [check(item) for item in items]


def _rules(n):
    """The check of one run's value of each sweepable setting (the same rules as :class:`LoopSpec`)."""
    return {
        "a_p": lambda v: as_finite_vector(v, "a_p", n),
        "b_p": lambda v: as_gain(v, "b_p"),
        "sign_b": lambda v: as_sign(v, "sign_b"),
        "Gamma": lambda v: as_spd_matrix(v, "Gamma", n + 1),
        "x0": lambda v: as_finite_vector(v, "x0", n),
        "xm0": lambda v: as_finite_vector(v, "xm0", n),
        "theta0": lambda v: as_finite_vector(v, "theta0", n + 1),
        "ref_amplitude": lambda v: as_finite_scalar(v, "ref_amplitude"),
    }


def _progress_printer(total):
    """Progress of a sweep that has run for :data:`PROGRESS_AFTER` seconds, ending with the run rate.

    In a terminal: a text bar on stderr, redrawn in place. In a Jupyter kernel, where stderr reads as an
    error and every redraw would be a line of its own: one line on stdout when the bar would appear and one
    at the end (:func:`~mrac_lesson.dynamics.notice`).
    """
    start = time.perf_counter()
    shown = []
    kernel = in_jupyter_kernel()

    def report(done):
        elapsed = time.perf_counter() - start
        if elapsed < PROGRESS_AFTER and not shown:
            return
        first = not shown
        shown.append(done)
        rate = done / elapsed if elapsed > 0 else float("inf")
        if kernel:
            if first and done < total:
                notice(f"mrac_lesson: sweep of {total:,} runs under way ({done:,} done after {elapsed:.1f} s)")
            if done == total:
                notice(f"mrac_lesson: sweep of {total:,} runs done in {elapsed:.1f} s ({rate:,.0f} runs/s)")
            return
        width = 30
        filled = int(width * done / total)
        notice(f"\rsweep [{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs, {rate:,.0f} runs/s",
               end="\n" if done == total else "")  # on stderr: a terminal is not a kernel
    return report


def simulate_batch(spec: LoopSpec | None = None, *, progress=None, settle_tol: float = 0.02,
                   **columns) -> BatchResult:
    """Run the RK4 loop once per row of ``columns``, in parallel (the lesson's integrator, one run per setting).

    Parameters
    ----------
    spec : LoopSpec, optional
        Shared settings (default :data:`~mrac_lesson.spec.LESSON_EXAMPLE`); its solver must be ``'rk4'``.
    progress : None, bool or callable
        ``None`` (default): when the sweep takes longer than a second, a progress bar on stderr (in a
        Jupyter kernel: one line on stdout as it starts and one as it ends). ``False``: none. A callable
        is called as ``progress(done, total)`` after each chunk of runs.
    settle_tol : float
        Tolerance of the settling time ``t_settle`` (on ``max_i |e_i|``, state units; default 0.02).
    **columns
        One sequence per swept setting, all of the same length N: any of ``a_p, b_p, sign_b, Gamma, x0,
        xm0, theta0, ref_amplitude``. ``Gamma`` items may be diagonals or full matrices.

    Returns
    -------
    BatchResult

    Raises
    ------
    MRACInputError
        For a bad value (naming its setting, as :class:`~mrac_lesson.LoopSpec` does), and, before any run
        starts, for a sweep beyond :data:`MAX_SWEEP_STEPS` steps over all its runs or :data:`MAX_SWEEP_BYTES`
        of per-run values (:func:`sweep_size`), naming the first swept setting and saying the size it would
        need.

    Examples
    --------
    >>> sweep = simulate_batch(b_p=np.linspace(0.5, 4.0, 8))
    >>> bool(sweep.diverged.any())
    False
    """
    check_keywords(columns, FIELDS)
    spec = spec_from(spec)
    for name in columns:
        if name not in SWEEPABLE:
            raise MRACInputError(name, f"is shared by every run of a sweep: set it in spec= "
                                       f"(LESSON_EXAMPLE.replace({name}=...)); the settings a sweep can vary are "
                                       f"{', '.join(SWEEPABLE)}")
    if spec.solver != "rk4":
        raise MRACInputError("solver", "sweeps use the fixed-step RK4; simulate one case with solver='rk45'")
    if not columns:
        raise MRACInputError("columns", "a sweep needs at least one swept setting, e.g. b_p=[0.5, 1, 2]")
    settle_tol = as_positive_scalar(settle_tol, "settle_tol")
    lengths = {}
    for name, values in columns.items():
        try:
            if isinstance(values, (str, bytes)) or isinstance(values, np.ndarray) and values.ndim == 0:
                raise TypeError
            lengths[name] = int(len(values))
        except Exception:  # no len(), or one that raises
            raise MRACInputError(name, f"a sweep takes one value per run (a list or an array), got "
                                       f"{short_repr(values)}; set a value shared by every run in spec= "
                                       "instead") from None
    runs = next(iter(lengths.values()))
    if runs == 0:
        raise MRACInputError(next(iter(lengths)), "is empty: a sweep needs at least one run")
    for name, size in lengths.items():
        if size != runs:
            raise MRACInputError(name, f"has {size} values but {next(iter(lengths))} has {runs}: every swept "
                                       "setting needs one value per run")

    _check_size(spec, runs, columns)  # before any value is read: a million runs are refused at once
    loop = ClosedLoop(spec)  # the shared part: model, Q, P
    n = spec.order
    rules = _rules(n)
    checked = {name: np.ascontiguousarray(_column(name, values, runs, rules[name]), dtype=float)
               for name, values in columns.items()}
    for name, shape in (("Gamma", (n + 1, n + 1)),):
        if name in checked:
            checked[name] = checked[name].reshape((runs,) + shape)
    bound = finite_bound(spec.bound)
    z0_one = spec.initial_state()
    z0 = np.tile(z0_one, (runs, 1))  # a writable copy (broadcast_to of one run would be a read-only view)
    for name, cols in (("x0", slice(0, n)), ("xm0", slice(n, 2 * n)), ("theta0", slice(2 * n, 3 * n + 1))):
        if name in checked:
            if np.max(np.abs(checked[name])) > bound:
                raise MRACInputError(name, f"starts outside the bound |z| <= {bound:g} at which a run stops")
            z0[:, cols] = checked[name]
    A_p = (np.stack([companion_matrix(a, "a_p") for a in checked["a_p"]]) if "a_p" in checked
           else np.broadcast_to(loop.plant.A_p, (runs, n, n)))
    b_p = checked.get("b_p", np.full(runs, spec.b_p))
    sign_b = checked.get("sign_b", np.full(runs, spec.sign_b))
    Gamma = checked.get("Gamma", np.broadcast_to(loop.Gamma, (runs, n + 1, n + 1)))
    amplitude = checked.get("ref_amplitude", np.full(runs, spec.ref_amplitude))
    theta_star = matching_parameters(A_p, b_p, loop.model.A_m, spec.b_m)

    steps = spec.steps
    t = spec.time_grid()
    # the command at unit amplitude, scaled by each run's ref_amplitude (the spec's, unless it is swept)
    half_grid = np.linspace(0.0, t[-1], 2 * steps + 1)
    r_unit = sample_reference(as_reference(spec.reference, 1.0, spec.ref_frequency), half_grid)
    d_grid = disturbance_samples(spec, half_grid)
    # by keyword: the fields BATCH_PER_RUN one value per run, every other field of the loop's params shared
    per_run = dict(A_p=A_p, b_p=b_p, Gamma=Gamma, sign_b=sign_b, r_scale=amplitude)
    batch = BatchParams(**{name: np.ascontiguousarray(per_run[name], dtype=float) if name in BATCH_PER_RUN
                           else getattr(loop.params, name) for name in BatchParams._fields})
    tag = loop.params.order_tag
    z_final, z_rejected = np.empty_like(z0), np.empty_like(z0)
    stats = np.empty((runs, len(BATCH_STATS)))
    # one step of one run first: compiles (or loads) the kernel for these types, so that the progress bar
    # measures the sweep, not the compiler
    done = announce_compile(rk4_batch, "the sweep kernel")
    warm = batch._replace(**{name: getattr(batch, name)[:1] for name in BATCH_PER_RUN})
    rk4_batch(z0[:1], r_unit[:3], d_grid[:3], spec.h, 1, warm, tag, bound, settle_tol, np.empty_like(z0[:1]),
              np.empty_like(z0[:1]), np.empty_like(stats[:1]))
    done()
    report = progress if callable(progress) else (
        _progress_printer(runs) if progress is None or progress is True else None)
    for lo in range(0, runs, CHUNK):
        hi = min(runs, lo + CHUNK)
        part = batch._replace(**{name: getattr(batch, name)[lo:hi] for name in BATCH_PER_RUN})
        rk4_batch(z0[lo:hi], r_unit, d_grid, spec.h, steps, part, tag, bound, settle_tol, z_final[lo:hi],
                  z_rejected[lo:hi], stats[lo:hi])
        if report is not None:
            if callable(progress):
                progress(hi, runs)
            else:
                report(hi)

    outputs = dict(zip(BATCH_STATS, stats.T))
    n_kept, code, h_rho = outputs["n_kept"].astype(np.int64), outputs["code"].astype(np.int64), outputs["h_rho"]
    stopped = code != STOP_OK
    # the same verdicts as simulate(): a finished run with a large h rho is not trusted, and a stop is judged by
    # stop_reason() on the sample the kernel rejected
    status = np.where(h_rho > H_RHO_LIMIT, STATUS_STEP_TOO_LARGE, STATUS_SUCCESS)
    frozen = {name: read_only(checked[name]) for name in columns}  # each run's value, as checked
    mismatch = (sign_b != np.sign(b_p)) & (spec.nussbaum is None)  # the Nussbaum law reads no sign

    def rose(j):  # the run's V at its rejected sample against V(0); builds the run's loop, so only on demand
        run = ClosedLoop(spec.replace(**{name: _plain(values[j]) for name, values in frozen.items()}))
        return energy_rose(run, z0[j], z_rejected[j], r_unit[0] * amplitude[j],
                           r_unit[min(2 * n_kept[j], 2 * steps)] * amplitude[j])

    for j in np.flatnonzero(stopped):
        status[j] = status_of(stop_reason(code[j], mismatch[j], h_rho[j], z_rejected[j], lambda: rose(j)))
    t_stop = np.where(stopped, t[np.minimum(n_kept, steps)], np.nan)
    e_final = z_final[:, :n] - z_final[:, n:2 * n]
    last_over = outputs["last_over"].astype(np.int64)
    settled = ~stopped & (last_over < steps)
    t_settle = np.where(settled, t[np.clip(last_over + 1, 0, steps)], np.nan)
    t_settle[settled & (last_over < 0)] = 0.0
    return BatchResult(spec, frozen, *(read_only(a) for a in (
        b_p, sign_b, amplitude, Gamma, A_p, z0, status, t_stop, z_final, np.linalg.norm(e_final, axis=1),
        outputs["peak_e"], outputs["peak_u"], h_rho, theta_star, t_settle)), settle_tol)


simulate_batch.__signature__ = inspect.Signature(
    [inspect.Parameter("spec", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None),
     inspect.Parameter("progress", inspect.Parameter.KEYWORD_ONLY, default=None),
     inspect.Parameter("settle_tol", inspect.Parameter.KEYWORD_ONLY, default=0.02)]
    + [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=None) for name in SWEEPABLE])
