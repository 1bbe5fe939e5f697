"""Speed figures of mrac_lesson, measured in one process (ratios) plus two subprocesses (compile cost).

Run from the repository root:

    python benchmarks/bench.py

It prints the per-run time of a per-step numpy RK4 (``numpy_baseline.py``),
of the compiled RK4 loop alone and of a whole ``mrac_lesson.simulate()``
call (validation, design, loop and diagnostics), their ratios, the time of a
1,000-run sweep, the explorer's update time, and the first-call cost with an
empty and with a filled numba cache.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import mrac_lesson
from mrac_lesson.dynamics import rk4_integrate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from numpy_baseline import baseline_simulate  # noqa: E402

LESSON_CPP_MS = 0.6  # the lesson's C++ RK4 loop on this kind of machine (its README)


def median_time(fn, repeat):
    fn()  # warm
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def first_call_seconds(cache_dir):
    code = ("import time; t0 = time.perf_counter(); import mrac_lesson; mrac_lesson.simulate(); "
            "mrac_lesson.simulate(solver='rk45'); mrac_lesson.simulate_batch(bp=[1.0, 2.0]); "
            "print(time.perf_counter() - t0)")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def main():
    loop = mrac_lesson.ClosedLoop.from_coefficients()
    params = loop.params
    z0 = loop.initial_state()
    r_grid = np.ones(20001)
    out = np.empty((10001, z0.size))
    A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b = params

    t_numpy = median_time(lambda: baseline_simulate(A_p, b_p, A_m, b_m, Pb0, np.diag(Gamma), sign_b, z0), 5)
    t_loop = median_time(lambda: rk4_integrate(z0, r_grid, 0.002, params, 1e10, out), 200)
    t_sim = median_time(mrac_lesson.simulate, 50)
    t_batch = median_time(lambda: mrac_lesson.simulate_batch(bp=np.linspace(0.5, 4.0, 1000)), 5)

    rows = [
        ("per-step numpy RK4 (baseline), one run", f"{t_numpy * 1e3:9.1f} ms", "1x"),
        ("compiled RK4 loop, one run", f"{t_loop * 1e3:9.3f} ms", f"{t_numpy / t_loop:.0f}x"),
        ("mrac_lesson.simulate(), whole call", f"{t_sim * 1e3:9.3f} ms", f"{t_numpy / t_sim:.0f}x"),
        ("simulate_batch, 1,000 runs", f"{t_batch:9.3f} s", f"{1000 * t_numpy / t_batch:.0f}x"),
        ("compiled loop vs the lesson's C++ (0.6 ms)", f"{t_loop * 1e3 / LESSON_CPP_MS:9.2f} x C++", ""),
    ]
    from mrac_lesson.explorer import Explorer

    # A slider drag, one slider step at a time: Gamma scale from 0.1 to 10, then b_p from 0.5 to 4.
    explorer = Explorer()
    drag = [("gamma_scale", float(v)) for v in 10.0 ** np.arange(-1.0, 1.0001, 0.05)]
    drag += [("bp", float(v)) for v in np.round(np.arange(0.5, 4.0001, 0.1), 1)]
    updates = []
    for name, value in drag:
        t0 = time.perf_counter()
        explorer.controls[name].value = value
        updates.append(time.perf_counter() - t0)
    rows.append((f"explorer update, median of a {len(drag)}-step slider drag",
                 f"{statistics.median(updates) * 1e3:9.1f} ms", ""))
    rows.append(("explorer update, slowest (full redraw of axes and ticks)", f"{max(updates) * 1e3:9.1f} ms", ""))

    with tempfile.TemporaryDirectory() as cache:
        cold = first_call_seconds(cache)
        warm = first_call_seconds(cache)
    rows.append(("first use in a new process, empty numba cache", f"{cold:9.2f} s", ""))
    rows.append(("first use in a new process, cache filled", f"{warm:9.2f} s", ""))

    width = max(len(r[0]) for r in rows)
    print(f"mrac_lesson benchmark ({os.cpu_count()} cores, Python {sys.version.split()[0]}, numpy {np.__version__})")
    for name, value, ratio in rows:
        print(f"  {name:<{width}}  {value:>16}  {ratio}")


if __name__ == "__main__":
    main()
