"""Speed figures of mrac_lesson, measured in one process (ratios) plus fresh subprocesses (compile cost).

Run from the repository root:

    python benchmarks/bench.py

The baseline is :func:`mrac_lesson.environments.plain_loop.plain_mrac_rk4` on the lesson's example: the whole algorithm
in plain numpy, one right-hand-side call per RK4 stage, a Python loop over the 10,000 steps (the tests
check that it computes the core's trajectory to 1e-12). Against it, in the same process: the compiled RK4
loop alone (``dynamics.rk4_run``), a whole ``mrac_lesson.simulate()`` call (settings, design, loop,
diagnostics), sweeps of 1,000 and 10,000 runs, the explorer's update (the run and the scene it sends to the
page) during a slider drag, for the sign toggle and for the reset, and the size of what it sends. Then the
cost of the first use in a new process, for ``simulate()`` and for ``simulate_batch`` separately, with an
empty numba cache (``NUMBA_CACHE_DIR`` set to a new temporary folder: compile) and with that cache filled.

It prints a markdown table to paste into the README. Timings are medians; on a shared machine they are
inflated while other work runs, the ratios (measured side by side) much less.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import mrac_lesson
from mrac_lesson import LESSON_EXAMPLE
from mrac_lesson.core.dynamics import rk4_run
from mrac_lesson.environments.plain_loop import plain_mrac_rk4
from mrac_lesson.core.references import sample_reference

LESSON_CPP_MS = 0.6  # the lesson's C++ RK4 loop on this kind of machine (its README)

#: What a fresh process does for each first-use figure.
FIRST_USE = {
    "simulate": "mrac_lesson.simulate()",
    "simulate_batch": "mrac_lesson.simulate_batch(b_p=[1.0, 2.0], progress=False)",
}


def median_time(fn, repeat):
    fn()  # warm
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def first_use_seconds(call, cache_dir):
    """Seconds from ``import mrac_lesson`` to the end of ``call`` in a new process using ``cache_dir``."""
    code = ("import time; t0 = time.perf_counter(); import mrac_lesson; "
            f"{call}; print(time.perf_counter() - t0)")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def time_text(seconds):
    if seconds >= 1.0:
        return f"{seconds:.2f} s"
    if seconds >= 0.01:
        return f"{seconds * 1e3:.0f} ms"
    return f"{seconds * 1e3:.2f} ms"


def explorer_rows(say: bool = False):
    """The explorer's update (simulate, then the scene sent to the page): a slider drag one step at a time
    (Gamma scale from 0.1 to 10, then b_p from 0.5 to 4), sign toggles (a diverged view and back), and resets
    from a moved Gamma scale (one run, its picture sent before the controls' moves); and the size of a scene.
    Alone (``say=True`` prints the load average and the rows):
    ``python -c "import sys; sys.path.insert(0, 'benchmarks'); import bench; bench.explorer_rows(say=True)"``."""
    from mrac_lesson.widgets.explorer import Explorer

    explorer = Explorer()
    drag = [("gamma_scale", float(v)) for v in 10.0 ** np.arange(-1.0, 1.0001, 0.05)]
    drag += [("b_p", float(v)) for v in np.round(np.arange(0.5, 4.0001, 0.1), 1)]
    toggles = [("sign_b", -1.0), ("sign_b", 1.0)] * 10
    updates, sizes = {"drag": [], "toggle": [], "reset": []}, []
    for kind, moves in (("drag", drag), ("toggle", toggles)):
        for name, value in moves:
            before = explorer.updates
            t0 = time.perf_counter()
            explorer.controls[name].value = value
            updates[kind].append(time.perf_counter() - t0)
            assert explorer.updates == before + 1 and explorer.last_error is None
            sizes.append(len(explorer.figure.scene["data"]))
    for scale in (0.5, 2.0) * 10:
        explorer.controls["gamma_scale"].value = scale
        before = explorer.updates
        t0 = time.perf_counter()
        explorer.reset()
        updates["reset"].append(time.perf_counter() - t0)
        assert explorer.updates == before + 1 and explorer.last_error is None
    rows = [(f"explorer update (simulate + the scene sent to the page), median of a {len(drag)}-step slider drag",
             time_text(statistics.median(updates["drag"])), ""),
            ("explorer update, slowest of the drag", time_text(max(updates["drag"])), ""),
            ("explorer, sign toggle (a diverged view and back), median", time_text(statistics.median(
                updates["toggle"])), ""),
            ("explorer, reset from a moved Gamma scale (one run, then the controls' moves), median",
             time_text(statistics.median(updates["reset"])), ""),
            ("explorer, samples sent per update (float32), largest", f"{max(sizes) / 1024:.0f} KiB", "")]
    if say:
        load = f", load average {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
        print(f"mrac_lesson explorer benchmark: {os.cpu_count()} cores{load}")
        for row in rows:
            print(f"| {row[0]} | {row[1]} | {row[2]} |")
    return rows


def main():
    spec = LESSON_EXAMPLE
    loop = mrac_lesson.ClosedLoop(spec)
    z0 = spec.initial_state()
    steps, h = spec.steps, spec.h
    r_grid = sample_reference(spec.command(), np.linspace(0.0, spec.t_final, 2 * steps + 1))
    d_grid = np.zeros_like(r_grid)  # no disturbance
    out = np.empty((steps + 1, z0.size))
    step = spec.command()

    def baseline():
        return plain_mrac_rk4(spec.a_p, spec.b_p, spec.a_m, spec.b_m, spec.sign_b, spec.Gamma_matrix, loop.P,
                              z0[:spec.order], step.at, t_final=spec.t_final, dt=spec.dt)

    # the baseline and the compiled loop compute the same trajectory (tests/test_oracle.py checks it to 1e-12)
    rk4_run(z0, r_grid, 1.0, d_grid, h, steps, loop.params, spec.bound, np.inf, out)
    assert np.max(np.abs(baseline()[1] - out)) < 1e-12

    t_numpy = median_time(baseline, 5)
    t_loop = median_time(lambda: rk4_run(z0, r_grid, 1.0, d_grid, h, steps, loop.params, spec.bound, np.inf, out), 200)
    t_sim = median_time(mrac_lesson.simulate, 50)
    sweeps = {}
    for runs, repeat in ((1000, 5), (10_000, 3)):
        b_p = np.linspace(0.5, 4.0, runs)
        sweeps[runs] = median_time(lambda: mrac_lesson.simulate_batch(b_p=b_p, progress=False), repeat)

    rows = [
        ("per-step numpy RK4 of the example (`mrac_lesson.environments.plain_loop.plain_mrac_rk4`)", time_text(t_numpy), "1x"),
        (f"compiled RK4 loop alone (`dynamics.rk4_run`, {steps:,} steps)", time_text(t_loop),
         f"{t_numpy / t_loop:.0f}x"),
        ("`mrac_lesson.simulate()`, whole call (settings, design, loop, diagnostics)", time_text(t_sim),
         f"{t_numpy / t_sim:.0f}x"),
    ]
    for runs, seconds in sweeps.items():
        rows.append((f"`simulate_batch`, {runs:,} runs of the example ({runs / seconds:,.0f} runs/s)",
                     time_text(seconds), f"{runs * t_numpy / seconds:.0f}x per run"))
    rows.append((f"compiled loop against the lesson's C++ loop ({LESSON_CPP_MS} ms)",
                 f"{t_loop * 1e3 / LESSON_CPP_MS:.1f}x the C++ time", ""))

    rows += explorer_rows()

    for what, call in FIRST_USE.items():
        with tempfile.TemporaryDirectory() as cache:
            cold = first_use_seconds(call, cache)
            warm = first_use_seconds(call, cache)
        rows.append((f"first use of `{what}` in a new process, empty numba cache (compile)", time_text(cold), ""))
        rows.append((f"first use of `{what}` in a new process, cache filled", time_text(warm), ""))

    load = f", load average {os.getloadavg()[0]:.1f} at the end" if hasattr(os, "getloadavg") else ""
    print(f"mrac_lesson benchmark: {os.cpu_count()} cores, Python {sys.version.split()[0]}, "
          f"numpy {np.__version__}{load}")
    print()
    print("| what | time | ratio |")
    print("|---|---|---|")
    for name, value, ratio in rows:
        print(f"| {name} | {value} | {ratio} |")


if __name__ == "__main__":
    main()
