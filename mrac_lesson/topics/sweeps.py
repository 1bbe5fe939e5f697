"""The admissible set, swept: maps over ``(b_p, Gamma scale)`` and a Monte Carlo over random plants (``10_admissible_set``).

The theorem of ``03_adaptive_law_and_proof`` holds for *every* ``b_p`` of the
known sign; this module makes that visible over whole sets at once, each
sweep being ONE call of :func:`~mrac_lesson.simulate_batch`:

* :func:`gain_grid` runs the loop at every point of a grid of plant gains
  ``b_p`` and Gamma scales ``g`` (``Gamma = g * Gamma_0``, ``Gamma_0`` the
  spec's gain, the lesson's ``diag(8, 8, 5)`` by default), with the right or
  the wrong implemented sign, and returns the summaries as 2-D maps
  (:class:`GainGrid`); :func:`plot_map` draws one map as a heat map.
* :func:`sample_runs` draws random plants ``a_p``, gains ``b_p`` from a
  sign-definite set, and initial states, with a seed; :func:`monte_carlo`
  runs them and returns, with the sweep, the Lyapunov function of every run
  at its start and its end (:func:`lyapunov_values`) and the bound on the
  error that ``V(t) <= V(0)`` implies; :func:`worst_case` picks the run to
  re-simulate in full, and :func:`lyapunov_ratios` re-simulates a subset to
  get ``V(t)/V(0)`` along the trajectories.
* :func:`grid_viewer` browses the runs of a grid with sliders
  (:class:`~mrac_lesson.widgets.sliders.FigureSliders`, a figure rendered to
  PNG, so a notebook read without a kernel still shows it).

Every size a caller can pass is bounded and refused up front, naming the
parameter (:data:`MAX_AXIS_POINTS` values per grid axis, :data:`MAX_GRID_RUNS`
runs per grid, :data:`MAX_MONTE_CARLO_RUNS` random runs,
:data:`MAX_FULL_RERUNS` full re-simulations of at most
:data:`~mrac_lesson.spec.MAX_STEPS` steps in all); every sweep is also
bounded by :func:`~mrac_lesson.simulate_batch` itself.

Why the maps have stripes (derived in ``10_admissible_set``): with
``phi = b_p theta_tilde`` the error model reads ``e_dot = A_m e + b0 phi^T omega``,
``phi_dot = -s_b b_p Gamma omega sigma_e``, and ``phi(0) = -b_p theta*`` does
not depend on ``b_p`` when ``theta_hat(0) = 0``; so ``e(t)`` and ``b_p u(t)``
depend on ``b_p`` and ``g`` only through ``|b_p| g`` (:attr:`GainGrid.gain_product`).
(``g`` is the Gamma scale, ``gamma_scale``; ``k_p`` is kept for the high-frequency gain.)
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core.batch import BatchResult, simulate_batch
from ..core.closed_loop import ClosedLoop
from ..core.errors import MRACInputError
from ..core.spec import MAX_STEPS, LoopSpec, spec_from
from ..core.systems import SignDefiniteSet
from ..core.validation import (as_finite_scalar, as_finite_vector, as_positive_scalar, as_real_array,
                               is_whole_number, short_repr)

__all__ = ["GainGrid", "gain_grid", "log_grid", "along_diagonals", "plot_map", "MAPS", "sample_runs", "MonteCarlo", "monte_carlo",
           "lyapunov_values", "worst_case", "lyapunov_ratios", "grid_viewer", "MAX_AXIS_POINTS", "MAX_GRID_RUNS",
           "MAX_MONTE_CARLO_RUNS", "MAX_SAMPLE_VALUES", "MAX_FULL_RERUNS"]

#: The maps a :class:`GainGrid` offers, with the colour-bar label of each (units included).
MAPS = {
    "final_error_norm": r"final tracking error $\|e(T)\|$ (state units)",
    "peak_e": r"peak error $\max_{t,i}|e_i(t)|$ (state units)",
    "peak_u": r"peak control $|u|$ (input units)",
    "t_settle": "settling time (s)",
    "blow_up_time": "blow-up time (s)",
}
#: Most values of one grid axis (:func:`log_grid`, each axis of :func:`gain_grid`).
MAX_AXIS_POINTS = 1000
#: Most runs of one :func:`gain_grid` (rows times columns): the notebook's grid has 930; 20,000 runs of the
#: lesson's example take tens of seconds.
MAX_GRID_RUNS = 20_000
#: Most random runs of one :func:`monte_carlo` (the notebook draws 10,000).
MAX_MONTE_CARLO_RUNS = 100_000
#: Most random numbers :func:`sample_runs` draws in one call (runs times the per-run settings of order ``n``).
MAX_SAMPLE_VALUES = 20_000_000
#: Most runs :func:`lyapunov_ratios` re-simulates in full (each a separate simulation); together they take at most
#: :data:`~mrac_lesson.spec.MAX_STEPS` steps, as one long run would (2000 runs of the lesson's example).
MAX_FULL_RERUNS = 2000

#: Further maps of a :class:`GainGrid` (no colour-bar label of their own).
_OTHER_MAPS = ("status", "diverged", "success", "gain_product")


def _count(value) -> str:
    """A count for a message: ``1,234``, or its size when it is too long to print (``10**5000``)."""
    return f"{int(value):,}" if abs(int(value)) < 10 ** 30 else short_repr(int(value))


def _as_array(value, parameter: str, expected: str) -> np.ndarray:
    """``np.asarray(value)``, with whatever the conversion raises turned into an error naming ``parameter``."""
    try:
        return np.asarray(value)
    except Exception:
        raise MRACInputError(parameter, f"must be {expected}, got {short_repr(value)}") from None


def _boolean_map(value, parameter: str, shape: tuple, expected: str) -> np.ndarray:
    """A boolean array of ``shape`` (True/False values, not numbers read as truth values)."""
    arr = _as_array(value, parameter, expected)
    if arr.shape != shape or arr.dtype != bool:
        raise MRACInputError(parameter, f"must be {expected} (True/False of shape {shape}), got {short_repr(value)}")
    return arr


def _sweep(sweep, parameter: str = "sweep") -> BatchResult:
    if not isinstance(sweep, BatchResult):
        raise MRACInputError(parameter, f"must be the result of ml.simulate_batch(...) (a monte_carlo's .sweep), "
                                        f"got {short_repr(sweep)}")
    return sweep


def _grid(grid, parameter: str = "grid") -> "GainGrid":
    if not isinstance(grid, GainGrid):
        raise MRACInputError(parameter, f"must be the result of gain_grid(...), got {short_repr(grid)}")
    return grid


# -- grids over (b_p, Gamma scale) ------------------------------------------------------------------------------
def log_grid(lo: float, hi: float, ratio: float | None = None, points: int | None = None, *,
             parameter: str = "grid") -> np.ndarray:
    """Geometric grid from ``lo`` to (about) ``hi``: either ``points`` values, or steps of ``ratio``.

    With one ``ratio`` for both axes of a :func:`gain_grid`, the products ``b_p g`` repeat exactly along the
    anti-diagonals of the maps (``10_admissible_set``).

    Parameters
    ----------
    lo, hi : float
        Positive ends (``hi`` is reached exactly with ``points``; with ``ratio`` the last value is the largest
        ``lo * ratio**k`` not beyond ``hi`` times ``1 + 1e-9``).
    ratio : float, optional
        Step factor, > 1.
    points : int, optional
        Number of values, 2 to :data:`MAX_AXIS_POINTS`.

    A ``ratio`` so close to 1 that the grid would hold more than :data:`MAX_AXIS_POINTS` values is refused,
    with the smallest ratio that fits.
    """
    lo = as_positive_scalar(lo, f"{parameter} lo")
    hi = as_positive_scalar(hi, f"{parameter} hi")
    if hi <= lo:
        raise MRACInputError(parameter, f"needs lo < hi, got [{lo:g}, {hi:g}]")
    if (ratio is None) == (points is None):
        raise MRACInputError(parameter, "give either ratio= or points=")
    if points is not None:
        if not is_whole_number(points) or points < 2:
            raise MRACInputError("points", f"must be an integer >= 2, got {short_repr(points)}")
        if points > MAX_AXIS_POINTS:
            raise MRACInputError("points", f"asks for {_count(points)} values; a grid axis holds at most "
                                           f"{MAX_AXIS_POINTS:,}")
        return np.geomspace(lo, hi, int(points))
    ratio = as_positive_scalar(ratio, "ratio")
    if ratio <= 1.0:
        raise MRACInputError("ratio", f"must be > 1, got {ratio:g}")
    span = np.log(hi) - np.log(lo)                    # in logs: hi / lo may overflow float64
    steps = span / np.log(ratio)
    if not np.isfinite(steps) or steps + 1 > MAX_AXIS_POINTS:
        needed = np.exp(span / (MAX_AXIS_POINTS - 1))
        shown = f"{steps + 1:,.0f}" if np.isfinite(steps) else "too many"
        raise MRACInputError("ratio", f"steps of {ratio:.12g} from {lo:g} to {hi:g} make {shown} values; a grid "
                                      f"axis holds at most {MAX_AXIS_POINTS:,}, which needs a ratio of at least "
                                      f"{needed:.6g}")
    count = int(np.floor(steps + 1e-9)) + 1
    return lo * ratio ** np.arange(count)


def _axis(values, parameter, positive):
    arr = as_finite_vector(values, parameter)
    if arr.size == 0:
        raise MRACInputError(parameter, "is empty: a grid needs at least one value")
    if arr.size > MAX_AXIS_POINTS:
        raise MRACInputError(parameter, f"has {arr.size:,} values; a grid axis holds at most {MAX_AXIS_POINTS:,}")
    if positive and np.any(arr <= 0):
        raise MRACInputError(parameter, f"must be positive, got {short_repr(arr)}")
    if not positive and np.any(arr == 0):
        raise MRACInputError(parameter, "contains 0: b_p = 0 leaves the plant without input (not in any "
                                        "sign-definite set)")
    return arr


def _signs(sign_b, b_p):
    """Implemented sign per grid value: 'right' = sgn b_p, 'wrong' = -sgn b_p, or one fixed +1/-1."""
    if isinstance(sign_b, str):
        if sign_b == "right":
            return np.sign(b_p)
        if sign_b == "wrong":
            return -np.sign(b_p)
        raise MRACInputError("sign_b", f"must be 'right', 'wrong', +1 or -1, got {sign_b!r}")
    value = as_finite_scalar(sign_b, "sign_b")
    if value not in (-1.0, 1.0):
        raise MRACInputError("sign_b", f"must be 'right', 'wrong', +1 or -1, got {value:g}")
    return np.full(b_p.shape, value)


@dataclass(frozen=True, eq=False)
class GainGrid:
    """One sweep over a grid of plant gains and Gamma scales, read as maps (rows ``b_p``, columns ``g``).

    Built by :func:`gain_grid`; taught in ``10_admissible_set``.

    Attributes
    ----------
    b_p : (n_b,) ndarray
        Plant gains (rows of every map).
    gamma_scale : (n_g,) ndarray
        Gamma scales ``g`` (columns): run ``(i, j)`` uses ``Gamma = gamma_scale[j] * Gamma_0``.
    Gamma_0 : (n+1, n+1) ndarray
        The spec's adaptation gain that ``g`` multiplies.
    sign_b : (n_b,) ndarray
        Implemented sign of each row.
    sweep : BatchResult
        The runs, row-major (run ``i * n_g + j``).
    """

    b_p: np.ndarray
    gamma_scale: np.ndarray
    Gamma_0: np.ndarray
    sign_b: np.ndarray
    sweep: BatchResult

    @property
    def shape(self) -> tuple:
        return (self.b_p.size, self.gamma_scale.size)

    def map(self, values) -> np.ndarray:
        """Per-run ``values`` (one per run, or the name of a map of :data:`MAPS`) as an ``(n_b, n_g)`` array."""
        if isinstance(values, str):
            if values not in MAPS and values not in _OTHER_MAPS:
                raise MRACInputError("values", f"unknown map {values!r}; the maps are "
                                               f"{', '.join(tuple(MAPS) + _OTHER_MAPS)}")
            return getattr(self, values)
        values = _as_array(values, "values", "one value per run, or the name of a map")
        if values.shape[:1] != (self.sweep.runs,):
            raise MRACInputError("values", f"needs one value per run ({self.sweep.runs}), got shape {values.shape}")
        return values.reshape(self.shape + values.shape[1:])

    def index(self, i: int, j: int) -> int:
        """The run of row ``i`` (``b_p[i]``) and column ``j`` (``gamma_scale[j]``) in :attr:`sweep`."""
        for name, k, size, what in (("i", i, self.shape[0], "row"), ("j", j, self.shape[1], "column")):
            if not is_whole_number(k) or not 0 <= k < size:
                raise MRACInputError(name, f"must be a whole number in 0..{size - 1} (a {what} of the grid), got "
                                           f"{short_repr(k)}")
        return int(np.ravel_multi_index((int(i), int(j)), self.shape))

    def spec_at(self, i: int, j: int) -> LoopSpec:
        """Full settings of the run at ``(b_p[i], gamma_scale[j])``, to rerun it with :func:`~mrac_lesson.simulate`."""
        return self.sweep.spec_of(self.index(i, j))

    def rerun(self, where, *, progress=None, **changes) -> BatchResult:
        """Run again the grid points where ``where`` (an ``(n_b, n_g)`` boolean map) is True, with shared ``changes``.

        For example ``grid.rerun(~grid.diverged, t_final=60)``: the same ``b_p``, ``g`` and sign, a longer horizon.
        The runs come in row-major order of the selected points.
        """
        where = _boolean_map(where, "where", self.shape, "a boolean map")
        if not where.any():
            raise MRACInputError("where", "selects no grid point")
        rows, cols = np.nonzero(where)
        return simulate_batch(self.sweep.spec.replace(**changes), progress=progress,
                              settle_tol=self.sweep.settle_tol, b_p=self.b_p[rows], sign_b=self.sign_b[rows],
                              Gamma=self.gamma_scale[cols][:, None, None] * self.Gamma_0)

    @property
    def gain_product(self) -> np.ndarray:
        """``|b_p| g`` at every grid point: the one combination the error depends on (``10_admissible_set``)."""
        return np.outer(np.abs(self.b_p), self.gamma_scale)

    @property
    def status(self) -> np.ndarray:
        return self.map(self.sweep.status)

    @property
    def diverged(self) -> np.ndarray:
        return self.map(self.sweep.diverged)

    @property
    def success(self) -> np.ndarray:
        return self.map(self.sweep.success)

    @property
    def final_error_norm(self) -> np.ndarray:
        """``||e(T)||``; ``nan`` where the run did not finish."""
        return np.where(self.success, self.map(self.sweep.final_error_norm), np.nan)

    @property
    def peak_e(self) -> np.ndarray:
        """``max_t max_i |e_i(t)|``; ``nan`` where the run did not finish."""
        return np.where(self.success, self.map(self.sweep.peak_e), np.nan)

    @property
    def peak_u(self) -> np.ndarray:
        """``max_t |u(t)|``; ``nan`` where the run did not finish."""
        return np.where(self.success, self.map(self.sweep.peak_u), np.nan)

    @property
    def t_settle(self) -> np.ndarray:
        """Settling time of ``max_i |e_i|`` to the sweep's ``settle_tol``; ``nan`` where not settled by the end."""
        return self.map(self.sweep.t_settle)

    @property
    def blow_up_time(self) -> np.ndarray:
        """Time at which a diverged run left the bound or became non-finite; ``nan`` where it did not diverge."""
        return np.where(self.diverged, self.map(self.sweep.t_stop), np.nan)


def gain_grid(b_p, gamma_scale, *, sign_b="right", spec: LoopSpec | None = None, settle_tol: float = 0.02,
              progress=None) -> GainGrid:
    """Run the loop at every ``(b_p, g)`` of a grid, in one :func:`~mrac_lesson.simulate_batch` call.

    Implements the heat maps of ``10_admissible_set``: run ``(i, j)`` is ``spec`` with ``b_p = b_p[i]``,
    ``Gamma = gamma_scale[j] * spec.Gamma_matrix`` and the implemented sign chosen by ``sign_b``.

    Parameters
    ----------
    b_p : sequence of float
        Plant gains (nonzero; both signs allowed, e.g. a set and its negative twin).
    gamma_scale : sequence of float
        Positive scales ``g`` of the spec's adaptation gain. The grid (``len(b_p) * len(gamma_scale)`` runs)
        holds at most :data:`MAX_GRID_RUNS` runs; a larger one is refused before anything runs, with its size.
    sign_b : {'right', 'wrong'} or {+1, -1}
        ``'right'``: ``s_b = sgn b_p`` (the theorem's case); ``'wrong'``: ``s_b = -sgn b_p``; a number: that sign
        for every run.
    spec : LoopSpec, optional
        Shared settings (default the lesson's example).
    settle_tol : float
        Tolerance of the settling time, on ``max_i |e_i|`` (state units).
    progress : None, bool or callable
        As in :func:`~mrac_lesson.simulate_batch` (``None``: a bar when the sweep takes over a second).

    Returns
    -------
    GainGrid
    """
    spec = spec_from(spec)
    b_p = _axis(b_p, "b_p", positive=False)
    gamma_scale = _axis(gamma_scale, "gamma_scale", positive=True)
    runs = b_p.size * gamma_scale.size
    if runs > MAX_GRID_RUNS:
        raise MRACInputError("gamma_scale", f"the grid of {b_p.size:,} gains b_p x {gamma_scale.size:,} Gamma "
                                            f"scales would need {runs:,} runs; at most {MAX_GRID_RUNS:,} are run "
                                            "in one grid (use a coarser grid, or fewer gains)")
    signs = _signs(sign_b, b_p)
    Gamma_0 = np.array(spec.Gamma_matrix, dtype=float)
    B, G = np.meshgrid(b_p, gamma_scale, indexing="ij")
    S = np.broadcast_to(signs[:, None], B.shape)
    sweep = simulate_batch(spec, progress=progress, settle_tol=settle_tol, b_p=B.ravel(), sign_b=S.ravel(),
                           Gamma=G.ravel()[:, None, None] * Gamma_0)
    for a in (b_p, gamma_scale, signs, Gamma_0):
        a.setflags(write=False)
    return GainGrid(b_p, gamma_scale, Gamma_0, signs, sweep)


def _rows(grid: "GainGrid", rows) -> np.ndarray:
    """The rows of ``grid`` to draw: all (``None``) or a boolean array selecting some."""
    if rows is None:
        return np.ones(grid.shape[0], bool)
    rows = _boolean_map(rows, "rows", (grid.shape[0],), f"a boolean array selecting some of the {grid.shape[0]} rows")
    if not rows.any():
        raise MRACInputError("rows", f"must select some of the {grid.shape[0]} rows, got none")
    return rows


def along_diagonals(values):
    """The cells of a map paired along its anti-diagonals: ``(m[i+1, j], m[i, j+1])`` for every ``i, j``.

    On a :func:`gain_grid` whose two axes share one geometric ratio (:func:`log_grid`) the paired cells have the same
    product ``|b_p| g``; ``10_admissible_set`` checks that they hold the same value.

    Returns
    -------
    (ndarray, ndarray)
        Both of shape ``(n_b - 1, n_g - 1)``.
    """
    m = _as_array(values, "values", "a map (a 2-D array)")
    if m.ndim != 2 or min(m.shape) < 2:
        raise MRACInputError("values", f"must be a map with at least 2 rows and 2 columns, got shape {m.shape}")
    return m[1:, :-1], m[:-1, 1:]


#: Tick values of the heat maps' log axes (those inside the drawn range are used).
_NICE_TICKS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)


def _edges(values):
    """Cell edges of a geometric grid for ``pcolormesh`` (geometric midpoints; one value gets a factor-2 cell)."""
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        return np.array([v[0] / np.sqrt(2), v[0] * np.sqrt(2)])
    mid = np.sqrt(v[1:] * v[:-1])
    return np.concatenate([[v[0] ** 2 / mid[0]], mid, [v[-1] ** 2 / mid[-1]]])


def plot_map(ax, grid: GainGrid, values, *, label: str | None = None, log: bool = True, cmap: str = "viridis",
             rows=None, missing: str = "not reached", vmin=None, vmax=None):
    """Draw one map of ``grid`` as a heat map on ``ax``: ``|b_p|`` across, the Gamma scale ``g`` up, log axes.

    Cells without a value (``nan``: a run that did not finish, a run that never settled, a run that did not
    blow up) are drawn hatched grey and named by ``missing`` on a second line of the colour bar's label (a key
    on the axes would cover cells).

    Parameters
    ----------
    ax : matplotlib Axes
    grid : GainGrid
    values : str or (n_b, n_g) array
        The name of a map (:data:`MAPS`) or the values themselves.
    label : str, optional
        Colour-bar label with units (default: the map's from :data:`MAPS`).
    log : bool
        Logarithmic colour scale (values must be positive).
    rows : boolean (n_b,) array, optional
        The rows to draw (default all); e.g. ``grid.b_p > 0`` for B+ alone.
    missing : str
        What a grey cell means.

    Returns
    -------
    (QuadMesh, Colorbar)
    """
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.patches import Rectangle
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    grid = _grid(grid)
    name = values if isinstance(values, str) else None
    data = as_real_array(grid.map(values), "values", "a map of numbers")
    if data.shape != grid.shape:
        raise MRACInputError("values", f"a map of shape {grid.shape} is needed, got {data.shape}")
    rows = _rows(grid, rows)
    b_abs = np.abs(grid.b_p[rows])
    order = np.argsort(b_abs)
    b_abs, data = b_abs[order], data[rows][order]
    finite = data[np.isfinite(data)]
    if log:
        positive = finite[finite > 0]
        lo = vmin if vmin is not None else (positive.min() if positive.size else 1e-3)
        hi = vmax if vmax is not None else (positive.max() if positive.size else 1.0)
        norm = LogNorm(vmin=lo, vmax=max(hi, lo * 1.0001))
        data = np.where(data > 0, data, np.nan)
    else:
        lo = vmin if vmin is not None else (finite.min() if finite.size else 0.0)
        hi = vmax if vmax is not None else (finite.max() if finite.size else 1.0)
        norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    x_edges, y_edges = _edges(b_abs), _edges(grid.gamma_scale)
    holes = ~np.isfinite(data)
    if holes.any():  # the cells without a value let a hatched grey background show through
        ax.add_patch(Rectangle((0, 0), 1, 1, transform=ax.transAxes, facecolor="0.88", edgecolor="0.55",
                               hatch="//", linewidth=0, zorder=0))
    mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(data).T, cmap=cmap, norm=norm, shading="flat",
                         zorder=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis, lo_edge, hi_edge in ((ax.xaxis, x_edges[0], x_edges[-1]), (ax.yaxis, y_edges[0], y_edges[-1])):
        ticks = [v for v in _NICE_TICKS if lo_edge <= v <= hi_edge]
        if len(ticks) >= 2:
            axis.set_major_locator(FixedLocator(ticks))
            axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
            axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(r"plant gain $|b_p|$ ($\dot x_n$ per unit of $u$, log scale)")
    ax.set_ylabel(r"$\Gamma$ scale $g$ ($\Gamma=g\,\Gamma_0$, log scale)")
    ax.grid(False)                                   # grid lines would cross the cells
    bar = ax.figure.colorbar(mesh, ax=ax)
    text = label if label is not None else MAPS.get(name, name or "value")
    if holes.any():                                  # named in the colour bar's label: a key would cover cells
        text += f"\nhatched grey: {missing}"
    bar.set_label(text)
    return mesh, bar


# -- Monte Carlo over random plants ------------------------------------------------------------------------------
def sample_runs(runs: int, *, seed: int, b_set=(0.2, 5.0), both_signs: bool = True, a_range=(-1.0, 3.0),
                x0_range: float = 1.0, xm0_range: float = 1.0, theta0_range: float = 1.0, n: int = 2) -> dict:
    """Random settings for :func:`~mrac_lesson.simulate_batch`: plants, gains of a known-sign set, initial states.

    Implements the Monte Carlo of ``10_admissible_set``. Every plant is canonical of order ``n`` (the
    companion matrix of ``a_p``, input through ``b0``), so it matches any canonical reference model of the same
    order: the matching condition holds for every draw, stable plant or not.

    Parameters
    ----------
    runs : int
        Number of runs, 1 to :data:`MAX_MONTE_CARLO_RUNS`.
    seed : int
        Seed of :func:`numpy.random.default_rng`; the same seed gives the same runs.
    b_set : (float, float) or SignDefiniteSet
        ``|b_p|`` is drawn log-uniformly from it (a set of either sign; only its magnitudes are used).
    both_signs : bool
        True: the sign of ``b_p`` is +1 or -1 at random (the set and its negative twin); False: the set's sign.
        ``sign_b`` is always the right one, ``sgn b_p``.
    a_range : (float, float)
        Each coefficient ``a_i`` of ``a_p`` uniform on it (negative coefficients: an unstable plant).
    x0_range, xm0_range, theta0_range : float
        Each component of ``x0``, ``xm0``, ``theta0`` uniform on ``[-range, range]``.
    n : int
        Plant order (that of the spec the runs are given to); ``runs * (4 n + 2)`` numbers are drawn, at most
        :data:`MAX_SAMPLE_VALUES`.

    Returns
    -------
    dict
        Columns ``a_p, b_p, sign_b, x0, xm0, theta0`` of ``runs`` rows each.
    """
    if not is_whole_number(runs) or runs < 1:
        raise MRACInputError("runs", f"must be a positive integer, got {short_repr(runs)}")
    if runs > MAX_MONTE_CARLO_RUNS:
        raise MRACInputError("runs", f"asks for {_count(runs)} runs; a Monte Carlo runs at most "
                                     f"{MAX_MONTE_CARLO_RUNS:,} (split it into several seeds)")
    if not is_whole_number(seed) or seed < 0:
        raise MRACInputError("seed", f"must be a whole number >= 0 (the same seed gives the same runs), got "
                                     f"{short_repr(seed)}")
    if not is_whole_number(n) or n < 1:
        raise MRACInputError("n", f"must be a positive integer, got {short_repr(n)}")
    if n > MAX_SAMPLE_VALUES:
        raise MRACInputError("n", f"asks for plants of order {_count(n)}; at most {MAX_SAMPLE_VALUES:,} numbers are "
                                  "drawn in one call")
    if not isinstance(both_signs, (bool, np.bool_)):
        raise MRACInputError("both_signs", f"must be True or False, got {short_repr(both_signs)}")
    values = int(runs) * (4 * int(n) + 2)                # a_p, x0, xm0 (n each), theta0 (n + 1), b_p, sign_b
    if values > MAX_SAMPLE_VALUES:
        raise MRACInputError("n", f"{int(runs):,} runs of order {int(n):,} would draw {values:,} numbers; at most "
                                  f"{MAX_SAMPLE_VALUES:,} are drawn in one call")
    b_set = b_set if isinstance(b_set, SignDefiniteSet) else SignDefiniteSet(*_pair(b_set, "b_set"))
    b_lo, b_hi = sorted((abs(b_set.b_lo), abs(b_set.b_hi)))
    a_lo, a_hi = _pair(a_range, "a_range")
    if a_lo > a_hi:
        raise MRACInputError("a_range", f"needs lo <= hi, got [{a_lo:g}, {a_hi:g}]")
    ranges = {name: as_positive_scalar(value, name) for name, value in
              (("x0_range", x0_range), ("xm0_range", xm0_range), ("theta0_range", theta0_range))}
    rng = np.random.default_rng(int(seed))
    size = int(runs)
    magnitude = np.exp(rng.uniform(np.log(b_lo), np.log(b_hi), size))
    sign = rng.choice([-1.0, 1.0], size) if both_signs else np.full(size, b_set.sign_b)
    return {
        "a_p": rng.uniform(a_lo, a_hi, (size, n)),
        "b_p": sign * magnitude,
        "sign_b": sign.copy(),
        "x0": rng.uniform(-1, 1, (size, n)) * ranges["x0_range"],
        "xm0": rng.uniform(-1, 1, (size, n)) * ranges["xm0_range"],
        "theta0": rng.uniform(-1, 1, (size, n + 1)) * ranges["theta0_range"],
    }


def _pair(value, parameter):
    arr = as_finite_vector(value, parameter)
    if arr.size != 2:
        raise MRACInputError(parameter, f"must be two numbers (lo, hi), got {short_repr(value)}")
    return float(arr[0]), float(arr[1])


def lyapunov_values(sweep: BatchResult, z) -> np.ndarray:
    """``V = 1/2 e^T P e + 1/2 |b_p| theta_tilde^T Gamma^-1 theta_tilde`` of every run of ``sweep`` at states ``z``.

    The Lyapunov function of ``03_adaptive_law_and_proof``, per run (each run its own ``b_p``, ``Gamma`` and
    ``theta*``; ``P`` is shared because it depends only on ``A_m`` and ``Q``). Used in ``10_admissible_set``
    with ``z = sweep.z0`` and ``z = sweep.z_final``.

    Parameters
    ----------
    sweep : BatchResult
    z : (N, 3n + 1) ndarray
        One augmented state ``[x, x_m, theta_hat]`` per run (extra trailing components are ignored).
    """
    sweep = _sweep(sweep)
    n, runs = sweep.n, sweep.runs
    z = as_real_array(z, "z", "augmented states, one row per run")
    if z.ndim != 2 or z.shape[0] != runs or z.shape[1] < 3 * n + 1:
        raise MRACInputError("z", f"needs one augmented state (>= {3 * n + 1} values) per run ({runs}), "
                                  f"got shape {z.shape}")
    P = ClosedLoop(sweep.spec).P
    e = z[:, :n] - z[:, n:2 * n]
    theta_tilde = z[:, 2 * n:3 * n + 1] - sweep.theta_star
    weighted = np.linalg.solve(sweep.Gamma, theta_tilde[..., None])[..., 0]
    return 0.5 * np.einsum("ki,ij,kj->k", e, P, e) + 0.5 * np.abs(sweep.b_p) * np.einsum("ki,ki->k", theta_tilde,
                                                                                          weighted)


@dataclass(frozen=True, eq=False)
class MonteCarlo:
    """A Monte Carlo sweep with the Lyapunov bookkeeping of every run (:func:`monte_carlo`, ``10_admissible_set``).

    Attributes
    ----------
    sweep : BatchResult
    seed : int
    elapsed : float
        Wall time of the sweep (s).
    V0, V_final : (N,) ndarray
        ``V`` at the start and at the last sample of every run.
    error_bound : (N,) ndarray
        ``sqrt(2 V(0) / lambda_min(P))``: since ``V(t) <= V(0)`` and ``1/2 e^T P e <= V``, no run's ``||e(t)||``
        (hence no ``max_i |e_i|``) may exceed it.
    """

    sweep: BatchResult
    seed: int
    elapsed: float
    V0: np.ndarray
    V_final: np.ndarray
    error_bound: np.ndarray

    @property
    def runs(self) -> int:
        return self.sweep.runs

    @property
    def runs_per_second(self) -> float:
        return self.runs / self.elapsed if self.elapsed > 0 else float("inf")


def monte_carlo(runs: int, *, seed: int, spec: LoopSpec | None = None, progress=None, settle_tol: float = 0.02,
                **ranges) -> MonteCarlo:
    """Run ``runs`` random plants (:func:`sample_runs`) with the reference model and ``Gamma`` of ``spec``, in one sweep.

    Parameters
    ----------
    runs : int
    seed : int
    spec : LoopSpec, optional
        Shared settings: reference model, ``Q``, ``Gamma``, command, horizon (default the lesson's example).
    progress : None, bool or callable
        As in :func:`~mrac_lesson.simulate_batch`.
    settle_tol : float
    **ranges
        Passed to :func:`sample_runs` (``b_set``, ``both_signs``, ``a_range``, ``x0_range``, ...).

    Returns
    -------
    MonteCarlo
    """
    spec = spec_from(spec)
    columns = sample_runs(runs, seed=seed, n=spec.order, **ranges)
    start = time.perf_counter()
    sweep = simulate_batch(spec, progress=progress, settle_tol=settle_tol, **columns)
    elapsed = time.perf_counter() - start
    V0 = lyapunov_values(sweep, sweep.z0)
    V_final = lyapunov_values(sweep, sweep.z_final)
    P_min = np.linalg.eigvalsh(ClosedLoop(spec).P)[0]
    return MonteCarlo(sweep, int(seed), elapsed, V0, V_final, np.sqrt(2.0 * V0 / P_min))


def worst_case(sweep: BatchResult, by: str = "final_error_norm") -> int:
    """Index of the worst run of ``sweep``: the largest ``by`` among the runs that finished.

    Parameters
    ----------
    sweep : BatchResult
    by : {'final_error_norm', 'peak_e', 'peak_u', 't_settle'}
        What "worst" means (``t_settle``: the latest settling; a run that never settled counts as worst).
    """
    sweep = _sweep(sweep)
    allowed = ("final_error_norm", "peak_e", "peak_u", "t_settle")
    if not isinstance(by, str) or by not in allowed:
        raise MRACInputError("by", f"must be one of {', '.join(allowed)}, got {short_repr(by)}")
    values = np.asarray(getattr(sweep, by), dtype=float)
    if by == "t_settle":
        values = np.where(np.isnan(values), np.inf, values)
    values = np.where(sweep.success, values, -np.inf)
    if not sweep.success.any():
        raise MRACInputError("sweep", "no run finished: there is no worst finished run to pick")
    return int(np.argmax(values))


def lyapunov_ratios(sweep: BatchResult, indices, *, every: int = 10):
    """Re-simulate the runs ``indices`` of ``sweep`` in full and return ``V(t)/V(0)`` of each.

    Parameters
    ----------
    sweep : BatchResult
    indices : sequence of int
        At most :data:`MAX_FULL_RERUNS` run numbers (each is simulated in full; together at most
        :data:`~mrac_lesson.spec.MAX_STEPS` steps). A run that starts with ``V(0) = 0`` (at a tuned
        equilibrium: ``e(0) = 0`` and ``theta_hat(0) = theta*``) has no ratio: it is refused, by its number,
        before anything runs (with the right sign its ``V`` stays 0; plot ``V(t)`` itself).
    every : int
        Keep every ``every``-th sample (the curves are for a figure).

    Returns
    -------
    t : (M,) ndarray
    ratios : (len(indices), M) ndarray
        ``nan`` after a run stopped (none should, in the admissible set with the right sign).
    """
    from ..core.simulation import simulate

    sweep = _sweep(sweep)
    chosen = as_real_array(indices, "indices", "run numbers")
    chosen = chosen.reshape(-1) if chosen.ndim == 0 else chosen
    if chosen.ndim != 1:
        raise MRACInputError("indices", f"must be a flat list of run numbers, got shape {chosen.shape}")
    if chosen.size > MAX_FULL_RERUNS:
        raise MRACInputError("indices", f"names {chosen.size:,} runs; at most {MAX_FULL_RERUNS:,} are "
                                        "re-simulated in full in one call")
    if not chosen.size or not np.all(np.isfinite(chosen)) or np.any(chosen != np.round(chosen)):
        raise MRACInputError("indices", f"must be run numbers (whole numbers in 0..{sweep.runs - 1}), got "
                                        f"{short_repr(indices)}")
    if chosen.min() < 0 or chosen.max() >= sweep.runs:
        raise MRACInputError("indices", f"must be run numbers in 0..{sweep.runs - 1}, got {short_repr(indices)}")
    indices = [int(j) for j in chosen]
    if not is_whole_number(every) or every < 1:
        raise MRACInputError("every", f"must be a positive integer, got {short_repr(every)}")
    total = len(indices) * sweep.spec.steps
    if total > MAX_STEPS:
        raise MRACInputError("indices", f"{len(indices):,} full runs of {sweep.spec.steps:,} steps would take "
                                        f"{total:,} steps, more than {MAX_STEPS:,}: re-simulate fewer runs")
    V0 = lyapunov_values(sweep, sweep.z0)
    for j in indices:
        if not V0[j] > 0.0:
            raise MRACInputError("indices", f"run {j} starts with V(0) = 0 (e(0) = 0 and theta_hat(0) = theta*, a "
                                            "tuned equilibrium), so V(t)/V(0) is undefined: leave it out, or plot "
                                            f"its V(t) itself (ml.simulate(sweep.spec_of({j})).V)")
    t = sweep.spec.time_grid()[::every]
    ratios = np.full((len(indices), t.size), np.nan)
    for row, j in enumerate(indices):
        res = simulate(sweep.spec_of(j))
        if not res.V[0] > 0.0:  # the sweep's V(0) was positive; the run's own is the same number
            raise MRACInputError("indices", f"run {j} starts with V(0) = {res.V[0]:g}: V(t)/V(0) is undefined")
        kept = res.V[::every] / res.V[0]
        ratios[row, :kept.size] = kept
    return t, ratios


# -- browsing a grid ---------------------------------------------------------------------------------------------
def grid_viewer(grid: GainGrid, values: str = "final_error_norm", *, rows=None, dpi: int = 100):
    """Sliders over the ``b_p`` and ``g`` of ``grid``: the map with the chosen cell marked, and that run's ``||e(t)||``.

    Used in ``10_admissible_set``; each move re-simulates one run with :func:`~mrac_lesson.simulate`.
    Returns a :class:`~mrac_lesson.widgets.sliders.FigureSliders`.
    """
    import ipywidgets as widgets

    from ..core.simulation import simulate
    from ..widgets import plotting
    from ..widgets.sliders import FigureSliders

    grid = _grid(grid)
    rows = _rows(grid, rows)
    row_index = np.flatnonzero(rows)
    b_options = [(f"{grid.b_p[i]:.3g}", int(i)) for i in row_index[np.argsort(np.abs(grid.b_p[row_index]))]]
    g_options = [(f"{g:.3g}", int(j)) for j, g in enumerate(grid.gamma_scale)]
    wide = {"description_width": "initial"}              # the labels in full, not cut to the default width
    controls = {
        "i": widgets.SelectionSlider(options=b_options, value=b_options[len(b_options) // 2][1], description="b_p",
                                     style=wide),
        "j": widgets.SelectionSlider(options=g_options, value=g_options[len(g_options) // 2][1],
                                     description="Γ scale g", style=wide),
    }

    def draw(fig, i, j):
        ax_map, ax_e = fig.subplots(1, 2, width_ratios=[1.1, 1])
        plot_map(ax_map, grid, values, rows=rows)
        ax_map.plot(abs(grid.b_p[i]), grid.gamma_scale[j], "o", ms=11, mfc="none", mec="red", mew=2)
        res = simulate(grid.spec_at(i, j))
        plotting.plot_error_norm(ax_e, res)
        ax_e.set_title(rf"$b_p={grid.b_p[i]:.3g}$, $g={grid.gamma_scale[j]:.3g}$, $|b_p|g={abs(grid.b_p[i]) * grid.gamma_scale[j]:.3g}$")
        return (f"b_p = {grid.b_p[i]:.3g}, g = {grid.gamma_scale[j]:.3g} (|b_p| g = "
                f"{abs(grid.b_p[i]) * grid.gamma_scale[j]:.3g}): {res.message}")

    return FigureSliders(draw, controls, figsize=(9.5, 4.0), dpi=dpi)
