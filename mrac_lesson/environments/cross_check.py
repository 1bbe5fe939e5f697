"""One loop, five environments: the lesson's cross-implementation check, in Python (``09_five_environments``).

The lesson writes its closed loop in several environments and accepts them
when their outputs agree. Here each of those roles has a Python counterpart,
all fed the same :class:`~mrac_lesson.spec.LoopSpec`:

=================  ==========================================  ================================================
environment        the lesson's counterpart                     what runs
=================  ==========================================  ================================================
plain script       its Python program                          :func:`mrac_lesson.plain_loop.plain_mrac_rk4`,
                                                               numpy RK4 (the reference implementation)
compiled           its C++ and Java programs                   ``ml.simulate`` (numba RK4): the *core*
adaptive solver    its MATLAB script (``ode45``)               ``ml.simulate(solver="rk45")``: scipy's RK45,
                                                               ``rtol = 1e-8``, ``atol = 1e-10``
block diagram      its Simulink model                          :mod:`mrac_lesson.block_diagram` (python-control,
                                                               DOP853, ``rtol = 1e-10``, ``atol = 1e-12``)
symbolic           its Mathematica notebook                    :func:`mrac_lesson.symbolic.rhs_function`
                   (``NDSolveValue``)                          (sympy, lambdified) under ``solve_ivp`` LSODA,
                                                               ``rtol = 1e-10``, ``atol = 1e-12``
=================  ==========================================  ================================================

Every environment reports the state ``z = [x, x_m, theta_hat]`` on the
spec's grid; :func:`cross_check` compares each with the compiled core, sample
by sample: the largest deviation along the run and the deviation of the final
state, against a tolerance scaled by the size of the state,
``max |z - z_core| <= tol * max(1, max |z_core|)``:

* ``1e-12`` for the plain script: the same RK4 steps on the same grid, so only
  rounding can differ;
* ``1e-6`` for the three adaptive integrators: they solve the same equations
  by other methods, so they differ mainly by their own tolerances (RK4's own
  error at ``dt = 0.002 s``, measured by halving the step in
  ``09_five_environments``, is about ``6e-12`` for the example and ``3e-9`` on
  the wrong-sign run up to 1.3 s).

:func:`rhs_check` adds a sixth, step-free evaluation: sympy's right-hand side
against the compiled one at random states (to ``1e-12``).
:func:`compiled_rhs` is the *one* place here that calls the package's
right-hand side. :func:`write_plain_script_csv` writes the plain script's run in
the lesson's common CSV schema, for a file-against-file comparison with the
command line's CSV (:func:`csv_column_differences`), as the lesson's
cross-language regression does.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core.closed_loop import ClosedLoop
from ..core.diagnostics import compute_diagnostics
from ..core.errors import MRACInputError
from .plain_loop import plain_mrac_rk4
from ..core.simulation import RK45_ATOL, RK45_RTOL, simulate
from ..core.spec import LESSON_EXAMPLE, OPTIONS, LoopSpec, require_lesson_loop, spec_from
from ..widgets.plotting import PROJECTOR_STYLE

__all__ = ["ENVIRONMENTS", "ROLES", "METHODS", "IMPLEMENTS", "TOLERANCES", "RHS_TOLERANCE", "SYMBOLIC_METHOD",
           "SYMBOLIC_RTOL", "SYMBOLIC_ATOL", "standard_cases", "EnvironmentRun", "CheckRow", "CrossCheck",
           "run_environment", "compiled_rhs", "deviation", "cross_check", "rhs_check", "table_text",
           "plot_error_overlay", "plot_deviations", "common_table", "write_table", "plain_script_table",
           "write_plain_script_csv", "csv_column_differences"]

#: The environments, the compiled core (the reference) second.
ENVIRONMENTS = ("plain script", "compiled", "adaptive solver", "block diagram", "symbolic")
#: The lesson's implementation each one stands for.
ROLES = {
    "plain script": "Python program",
    "compiled": "C++ / Java programs",
    "adaptive solver": "MATLAB ode45",
    "block diagram": "Simulink model",
    "symbolic": "Mathematica NDSolveValue",
}
SYMBOLIC_METHOD = "LSODA"
SYMBOLIC_RTOL = 1e-10
SYMBOLIC_ATOL = 1e-12
#: How each environment integrates (the block diagram's settings are those of :mod:`mrac_lesson.block_diagram`).
METHODS = {
    "plain script": "numpy RK4, fixed step",
    "compiled": "numba RK4, fixed step",
    "adaptive solver": f"scipy RK45, rtol {RK45_RTOL:g}, atol {RK45_ATOL:g}",
    "block diagram": "python-control, DOP853, rtol 1e-10, atol 1e-12",
    "symbolic": f"sympy + {SYMBOLIC_METHOD}, rtol {SYMBOLIC_RTOL:g}, atol {SYMBOLIC_ATOL:g}",
}
#: The options of LoopSpec (``spec.OPTIONS``) each environment implements; the others refuse a spec that sets one.
IMPLEMENTS = {name: OPTIONS if name in ("compiled", "adaptive solver") else () for name in ENVIRONMENTS}
#: Tolerance of each environment against the compiled core, relative to max(1, max |z_core|).
TOLERANCES = {"plain script": 1e-12, "compiled": 0.0, "adaptive solver": 1e-6, "block diagram": 1e-6,
              "symbolic": 1e-6}
#: Tolerance of sympy's right-hand side against the compiled one at one state, relative to max(1, |z_dot|).
RHS_TOLERANCE = 1e-12


def standard_cases() -> dict:
    """The three loops of the cross-check table, by name.

    * ``"lesson example"``: :data:`~mrac_lesson.spec.LESSON_EXAMPLE` (20 s);
    * ``"wrong sign, 1.3 s"``: the example with ``s_b = -1``, stopped at 1.3 s,
      before its blow-up near 1.44 s (``04_wrong_sign``);
    * ``"order 3"``: an unstable third-order plant ``a_p = (-1, 2, 1)``
      (``x''' + x'' + 2 x' - x = b_p u``, a pole at +0.39) with a *negative*
      gain ``b_p = -1.5`` and ``s_b = -1``, model ``a_m = (6, 11, 6)``
      (poles -1, -2, -3) with ``b_m = 6`` (unit DC gain), 10 s.
    """
    return {
        "lesson example": LESSON_EXAMPLE,
        "wrong sign, 1.3 s": LESSON_EXAMPLE.replace(sign_b=-1.0, t_final=1.3),
        "order 3": LESSON_EXAMPLE.replace(a_p=(-1.0, 2.0, 1.0), b_p=-1.5, sign_b=-1.0, a_m=(6.0, 11.0, 6.0),
                                          b_m=6.0, t_final=10.0),
    }


@dataclass(frozen=True)
class EnvironmentRun:
    """The trajectory one environment computed, on the spec's grid, and how long it took (s, wall clock)."""

    name: str
    t: np.ndarray
    z: np.ndarray
    seconds: float
    n: int
    method: str = ""

    @property
    def role(self) -> str:
        return ROLES.get(self.name, "")

    @property
    def e(self) -> np.ndarray:
        """Tracking error ``e = x - x_m``, one row per sample."""
        return self.z[:, :self.n] - self.z[:, self.n:2 * self.n]

    @property
    def final_error_norm(self) -> float:
        return float(np.linalg.norm(self.e[-1]))


@dataclass(frozen=True)
class CheckRow:
    """One line of the cross-check table."""

    case: str
    environment: str
    max_deviation: float      #: largest |z - z_core| along the run (all components, all samples)
    final_deviation: float    #: largest |z - z_core| at the final sample (nan for the right-hand-side check)
    scale: float              #: max(1, max |z_core|): the tolerance is tolerance * scale
    tolerance: float
    passed: bool
    seconds: float
    final_error_norm: float = float("nan")
    samples: int = 0

    @property
    def role(self) -> str:
        return ROLES.get(self.environment, "")

    @property
    def method(self) -> str:
        return METHODS.get(self.environment, "")


@dataclass(frozen=True)
class CrossCheck:
    """Every environment's run of one loop and the table comparing them with the compiled core."""

    case: str
    spec: LoopSpec
    runs: dict = field(repr=False)
    rows: tuple = ()

    @property
    def passed(self) -> bool:
        return all(row.passed for row in self.rows)

    def row(self, environment: str) -> CheckRow:
        for row in self.rows:
            if row.environment == environment:
                return row
        raise KeyError(environment)

    @property
    def reference(self) -> EnvironmentRun:
        return self.runs["compiled"]

    def to_csv(self, environment: str, path):
        """Write ``environment``'s run in the lesson's common CSV schema to ``path``, atomically (:func:`write_table`)."""
        if environment not in self.runs:
            raise MRACInputError("environment", f"must be one of {', '.join(self.runs)}, got {environment!r}")
        run = self.runs[environment]
        return write_table(path, *common_table(self.spec, run.t, run.z))


# --- the environments ---------------------------------------------------------------------------------------

def _plain(spec: LoopSpec, loop: ClosedLoop):
    require_lesson_loop(spec, "the plain script (mrac_lesson.plain_loop)")  # it takes numbers, not a spec
    n = spec.order
    z0 = spec.initial_state()
    if np.any(z0[n:] != 0.0):
        which = "xm0" if np.any(z0[n:2 * n] != 0.0) else "theta0"
        raise MRACInputError(which, "the plain script (mrac_lesson.plain_loop) starts the model state and the "
                                    "estimate at zero; leave xm0 and theta0 at their defaults for the cross-check")
    command = spec.command()
    with np.errstate(all="ignore"):
        return plain_mrac_rk4(spec.a_p, spec.b_p, spec.a_m, spec.b_m, spec.sign_b, loop.Gamma, loop.P, z0[:n],
                              command.at, t_final=spec.t_final, dt=spec.h)


def _symbolic(spec: LoopSpec):
    from scipy.integrate import solve_ivp

    from .symbolic import rhs_function

    f = rhs_function(spec)
    t = spec.time_grid()
    with np.errstate(all="ignore"):
        sol = solve_ivp(f.ode(spec.command()), (0.0, spec.t_final), spec.initial_state(), method=SYMBOLIC_METHOD,
                        t_eval=t, rtol=SYMBOLIC_RTOL, atol=SYMBOLIC_ATOL)
    return sol.t, sol.y.T


def run_environment(name: str, spec: LoopSpec | None = None, **changes) -> EnvironmentRun:
    """Run the loop of ``spec`` in one environment of :data:`ENVIRONMENTS` and time it.

    The time is the wall-clock time of building and running the environment's
    loop. The compiled kernel is run once before it is timed, so that numba's
    first-use compile (or cache load) is not counted.

    Raises
    ------
    MRACInputError
        For an unknown environment, or settings an environment cannot take
        (an option it does not implement, :data:`IMPLEMENTS`; the plain script
        starts ``x_m`` and ``theta_hat`` at zero).
    """
    spec = spec_from(spec, changes)
    if name not in ENVIRONMENTS:
        raise MRACInputError("environment", f"must be one of {', '.join(ENVIRONMENTS)}, got {name!r}")
    require_lesson_loop(spec, f"the {name} environment", IMPLEMENTS[name])
    loop = ClosedLoop(spec)
    if name == "compiled":
        simulate(spec.replace(t_final=min(spec.t_final, 10 * spec.h)))   # first use: compile or load the kernel
    start = time.perf_counter()
    if name == "plain script":
        t, z = _plain(spec, loop)
    elif name == "compiled":
        res = simulate(spec.replace(solver="rk4"))
        t, z = res.t, res.z
    elif name == "adaptive solver":
        res = simulate(spec.replace(solver="rk45"))
        t, z = res.t, res.z
    elif name == "block diagram":
        from .block_diagram import simulate_block_diagram

        run = simulate_block_diagram(spec)
        t, z = run.t, run.z
    else:
        t, z = _symbolic(spec)
    seconds = time.perf_counter() - start
    return EnvironmentRun(name, np.asarray(t, dtype=float), np.asarray(z, dtype=float), seconds, spec.order,
                          METHODS[name])


def compiled_rhs(loop: ClosedLoop, z, r) -> np.ndarray:
    """``z_dot`` of the package's compiled right-hand side at states ``z`` (rows) and commands ``r``.

    The one call of :func:`mrac_lesson.dynamics.closed_loop_rhs` in this module,
    through the derivative the package exposes with its diagnostics
    (:func:`mrac_lesson.diagnostics.compute_diagnostics`, ``.z_dot``), so that a
    change of the kernel's signature needs no change here.
    """
    z = np.atleast_2d(np.asarray(z, dtype=float))
    r = np.broadcast_to(np.asarray(r, dtype=float), (z.shape[0],))
    return np.array(compute_diagnostics(z, r, loop).z_dot)


# --- the comparison -----------------------------------------------------------------------------------------

def deviation(z, z_core):
    """``(largest |z - z_core|, largest |z - z_core| at the last sample, max(1, max |z_core|))``.

    Compared over the samples both have; a non-finite entry counts as an infinite deviation.
    """
    z, z_core = np.asarray(z, dtype=float), np.asarray(z_core, dtype=float)
    k = min(z.shape[0], z_core.shape[0])
    if k == 0 or z.shape[1:] != z_core.shape[1:]:
        return float("inf"), float("inf"), 1.0
    with np.errstate(invalid="ignore"):
        diff = np.abs(z[:k] - z_core[:k])
    diff[~np.isfinite(diff)] = np.inf
    scale = max(1.0, float(np.max(np.abs(z_core[:k]))))
    return float(diff.max()), float(diff[-1].max()), scale


def _row(case, run: EnvironmentRun, core: EnvironmentRun) -> CheckRow:
    worst, final, scale = deviation(run.z, core.z)
    tolerance = TOLERANCES[run.name]
    same_grid = run.z.shape == core.z.shape and np.allclose(run.t, core.t, rtol=0.0, atol=1e-9)
    passed = bool(same_grid and worst <= tolerance * scale)
    return CheckRow(case, run.name, worst, final, scale, tolerance, passed, run.seconds, run.final_error_norm,
                    run.z.shape[0])


def cross_check(spec: LoopSpec | None = None, case: str | None = None, environments=ENVIRONMENTS,
                **changes) -> CrossCheck:
    """Run ``spec`` in every environment and compare each with the compiled core (``09_five_environments``).

    Parameters
    ----------
    spec : LoopSpec, optional
        Default: the lesson's example; ``**changes`` are LoopSpec settings.
    case : str, optional
        The name written in the table (default: the settings that differ from the example).
    environments : sequence of str
        A subset of :data:`ENVIRONMENTS`; the compiled core always runs.

    Returns
    -------
    CrossCheck
        ``rows`` holds one :class:`CheckRow` per environment (the core's own row has deviation 0).
    """
    spec = spec_from(spec, changes)
    unknown = [name for name in environments if name not in ENVIRONMENTS]
    if unknown:
        raise MRACInputError("environments", f"unknown {unknown}; the environments are {', '.join(ENVIRONMENTS)}")
    for name in environments:  # before any run: an option one of them does not implement
        require_lesson_loop(spec, f"the {name} environment of the cross-check", IMPLEMENTS[name])
    if case is None:
        case = ", ".join(f"{k} = {v}" for k, v in spec.changes().items()) or "lesson example"
    names = [name for name in ENVIRONMENTS if name in environments or name == "compiled"]
    runs = {name: run_environment(name, spec) for name in names}
    core = runs["compiled"]
    rows = tuple(_row(case, runs[name], core) for name in names)
    return CrossCheck(case, spec, runs, rows)


def rhs_check(spec: LoopSpec | None = None, samples: int = 200, seed: int = 0, case: str | None = None,
              **changes) -> CheckRow:
    """sympy's lambdified right-hand side against the compiled one at ``samples`` random states.

    States are drawn from a normal distribution (standard deviation 2), commands
    uniformly from ``[-2, 2]``; ``rhs_check(...).max_deviation`` is the largest
    ``|z_dot_sympy - z_dot_core|``, and the row passes when it is at most
    :data:`RHS_TOLERANCE` times ``max(1, max |z_dot_core|)``.
    """
    from .symbolic import rhs_function

    spec = spec_from(spec, changes)
    samples = int(samples)
    if samples < 1:
        raise MRACInputError("samples", f"must be at least 1, got {samples}")
    loop = ClosedLoop(spec)
    rng = np.random.default_rng(seed)
    z = 2.0 * rng.standard_normal((samples, 3 * spec.order + 1))
    r = rng.uniform(-2.0, 2.0, samples)
    core = compiled_rhs(loop, z, r)
    start = time.perf_counter()
    f = rhs_function(spec)
    mine = np.array([f(zk, rk) for zk, rk in zip(z, r)])
    seconds = time.perf_counter() - start
    worst = float(np.max(np.abs(mine - core))) if np.all(np.isfinite(mine)) else float("inf")
    scale = max(1.0, float(np.max(np.abs(core))))
    name = case if case is not None else (", ".join(f"{k} = {v}" for k, v in spec.changes().items())
                                          or "lesson example")
    passed = bool(worst <= RHS_TOLERANCE * scale)
    return CheckRow(name, "symbolic RHS", worst, float("nan"), scale, RHS_TOLERANCE, passed, seconds, float("nan"),
                    samples)


# --- the common CSV schema, as the lesson's cross-language regression ------------------------------------------

def common_table(spec: LoopSpec, t, z):
    """A trajectory ``z`` of ``spec`` in the lesson's common CSV schema (``05_second_order_example``).

    Returns
    -------
    header : list of str
        :func:`mrac_lesson.export.csv_columns` of the order.
    table : ndarray
        One row per sample: ``t, x, x_m, e = x - x_m, theta_hat, u = theta_hat^T [x; r]``.
    """
    from ..core.export import csv_columns

    n = spec.order
    t, z = np.asarray(t, dtype=float), np.asarray(z, dtype=float)
    command = spec.command()
    x, x_m, theta_hat = z[:, :n], z[:, n:2 * n], z[:, 2 * n:]
    r = np.array([command.at(float(tk)) for tk in t])
    u = np.einsum("ki,ki->k", theta_hat, np.column_stack([x, r]))
    return csv_columns(n), np.column_stack([t, x, x_m, x - x_m, theta_hat, u])


def write_table(path, header, table):
    """Write a common-schema table as the command line does (17 significant digits), atomically; returns the path."""
    from pathlib import Path

    from ..core.export import atomic_output

    with atomic_output(path, "w") as fh:
        np.savetxt(fh, table, fmt="%.17g", delimiter=",", header=",".join(header), comments="")
    return Path(path)


def plain_script_table(spec: LoopSpec | None = None, **changes):
    """The plain script's run of ``spec`` as :func:`common_table`."""
    spec = spec_from(spec, changes)
    return common_table(spec, *_plain(spec, ClosedLoop(spec)))


def write_plain_script_csv(path, spec: LoopSpec | None = None, **changes):
    """Run the plain script on ``spec`` and write its CSV to ``path`` atomically (:func:`write_table`).

    ``tools/make_reference_csv.py`` makes the suite's committed reference with it.
    """
    return write_table(path, *plain_script_table(spec, **changes))


def csv_column_differences(path, reference) -> dict:
    """Largest absolute difference of each column of the CSV at ``path`` from the one at ``reference``.

    Raises
    ------
    MRACInputError
        When the two files do not have the same header or the same number of rows.
    """
    def read(name):
        with open(name, encoding="utf-8") as fh:
            header = fh.readline().strip().split(",")
        return header, np.loadtxt(name, delimiter=",", skiprows=1, ndmin=2)

    header, table = read(path)
    ref_header, ref_table = read(reference)
    if header != ref_header:
        raise MRACInputError("path", f"the header {header} is not the reference's {ref_header}")
    if table.shape != ref_table.shape:
        raise MRACInputError("path", f"{table.shape[0]} rows of {table.shape[1]} columns, the reference has "
                                     f"{ref_table.shape[0]} of {ref_table.shape[1]}")
    return {name: float(np.max(np.abs(table[:, j] - ref_table[:, j]))) for j, name in enumerate(header)}


# --- presenting it ------------------------------------------------------------------------------------------

#: The role column of :func:`rhs_check`'s row (no environment of the lesson: sympy's right-hand side against numba's).
_RHS_ROLE = "lambdify vs numba"


def table_text(rows) -> str:
    """The rows (of one or several :class:`CrossCheck`, or :class:`CheckRow`\\ s) as a plain-text table."""
    flat = []
    for item in rows:
        flat.extend(item.rows if isinstance(item, CrossCheck) else [item])
    width = max(len(role) for role in (*ROLES.values(), _RHS_ROLE, "lesson role"))
    header = (f"{'case':<18} {'environment':<16} {'lesson role':<{width}} {'max |dz|':>9} {'final |dz|':>10} "
              f"{'tol x scale':>11} {'ok':>3} {'||e(T)||':>12} {'time (s)':>9}")
    lines = [header, "-" * len(header)]
    for row in flat:
        final = "-" if np.isnan(row.final_deviation) else f"{row.final_deviation:.1e}"
        reference = row.tolerance == 0.0 and row.environment == "compiled"
        tol = "reference" if reference else f"{row.tolerance * row.scale:.1e}"
        e_norm = "-" if np.isnan(row.final_error_norm) else f"{row.final_error_norm:.6e}"
        lines.append(f"{row.case:<18} {row.environment:<16} {ROLES.get(row.environment, _RHS_ROLE):<{width}} "
                     f"{row.max_deviation:>9.1e} {final:>10} {tol:>11} {'yes' if row.passed else 'NO':>3} "
                     f"{e_norm:>12} {row.seconds:>9.3f}")
    return "\n".join(lines)


_STYLES = {
    "compiled": dict(color="0.55", lw=5.0, alpha=0.5),
    "plain script": dict(color="#1f77b4", lw=1.4, ls="-"),
    "adaptive solver": dict(color="#d62728", lw=1.4, ls="--"),
    "block diagram": dict(color="#2ca02c", lw=1.6, ls=":"),
    "symbolic": dict(color="#9467bd", lw=1.4, ls="-."),
}


def plot_error_overlay(ax, check: CrossCheck, component: int = 0, legend: bool = True):
    """Overlay ``e_i(t)`` (``i = component``) from every environment of ``check`` on ``ax``; returns the lines.

    The compiled core is the wide grey band; each other environment is a thin
    line on top of it, so agreement shows as every line inside the band.
    """
    n = check.spec.order
    if not 0 <= int(component) < n:
        raise MRACInputError("component", f"must be 0 .. {n - 1} for a plant of order {n}, got {component!r}")
    lines = []
    for name, run in check.runs.items():
        label = f"{name} ({ROLES[name]})"
        lines += ax.plot(run.t, run.e[:, component], label=label, **_STYLES.get(name, {}))
    ax.axhline(0.0, color="0.8", lw=0.8, zorder=0)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(rf"tracking error $e_{component + 1}$ (state units)")
    ax.set_title(f"{check.case}: $e_{component + 1}(t)$ from every environment")
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)  # the style's size
    return lines


def _label_spot(ax, curves, level: float, text: str, fontsize: float, tight: bool):
    """Where the label ``text`` of the tolerance line at ``level`` sits clear of every curve: ``(x, y, va)``,
    the label's right end at ``x``.

    Its size on the axes is estimated from the font size and the axes' size (generously: the layout may
    shrink the axes a little). It is tried just below its line (the tightest mark: only the plain script's
    rounding lies below it) or just above (the others), from the right end leftwards, then a little farther
    from the line, then on the other side; the first place whose box holds no sample of any curve is taken.
    """
    fig = ax.figure
    box = ax.get_position()
    width_px = box.width * fig.get_figwidth() * fig.dpi
    height_px = box.height * fig.get_figheight() * fig.dpi
    lo, hi = ax.get_ylim()
    decades = np.log10(hi) - np.log10(lo)
    x_lo, x_hi = ax.get_xlim()
    size_px = fontsize * fig.dpi / 72.0
    height = 1.2 * size_px / height_px * decades * 1.15             # decades of the axis the label covers
    width = 0.56 * len(text) * size_px / width_px * (x_hi - x_lo) * 1.1   # 0.52 em a character, measured
    t_lo, t_hi = min(float(np.min(t)) for t, _ in curves), max(float(np.max(t)) for t, _ in curves)
    sides = ("top", "bottom") if tight else ("bottom", "top")
    for va in sides:
        for gap in (0.05, 0.2, 0.4, 0.6):                            # decades between the line and the label
            for k in range(9):
                right = t_hi - k * max(t_hi - t_lo - width, 0.0) / 8
                if va == "top":
                    band = (level / 10 ** (gap + height), level / 10 ** gap)
                else:
                    band = (level * 10 ** gap, level * 10 ** (gap + height))
                if not any(np.any((t >= right - width) & (t <= right) & (g >= band[0]) & (g <= band[1]))
                           for t, g in curves):
                    return right, (band[1] if va == "top" else band[0]), va
    return t_hi, (level / 10 ** 0.05 if tight else level * 10 ** 0.05), sides[0]


def plot_deviations(ax, check: CrossCheck, legend: bool = True):
    """``max_i |z_i - z_core,i|`` against time for each environment of ``check`` (log scale), with tolerances."""
    core = check.reference
    scale = max(1.0, float(np.max(np.abs(core.z))))
    lines = []
    for name, run in check.runs.items():
        if name == "compiled":
            continue
        k = min(run.z.shape[0], core.z.shape[0])
        gap = np.max(np.abs(run.z[:k] - core.z[:k]), axis=1)
        gap = np.maximum(gap, 1e-18)  # exact agreement at a sample would vanish from a log axis
        style = {key: value for key, value in _STYLES.get(name, {}).items() if key != "alpha"}
        lines += ax.semilogy(run.t[:k], gap, label=name, **style)
    marks = sorted({TOLERANCES[name] for name in check.runs if name != "compiled"})
    curves = [(np.asarray(line.get_xdata()), np.asarray(line.get_ydata())) for line in lines]
    levels = [tolerance * scale for tolerance in marks]
    if levels:
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, max(hi, max(levels) * 100))                  # room above the top mark for its label
    fontsize = PROJECTOR_STYLE["legend.fontsize"]
    for tolerance, level in zip(marks, levels):
        ax.axhline(level, color="k", lw=0.8, ls=(0, (6, 3)))
        text = f"tolerance {tolerance:g} x {scale:.3g}"
        if curves:
            x, y, va = _label_spot(ax, curves, level, text, fontsize, tight=tolerance == marks[0] and len(marks) > 1)
            ax.text(x, y, text, ha="right", va=va, fontsize=fontsize)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(r"$\max_i |z_i - z_{\mathrm{core},i}|$ (state units)")
    ax.set_title(f"{check.case}: distance from the compiled core")
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)  # the style's size
    return lines
