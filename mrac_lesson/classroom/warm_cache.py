"""The kernels compiled once, by the admin: ``mrac-lesson warm-cache [--dest DIR] [--list] [--only NAME ...]``.

On a shared install every student's first simulation would compile the kernels (a few seconds each, far
more with a room of students compiling at once on the hub's cores). Run once by the admin after installing
(and again after every upgrade of mrac-lesson, numba, numpy or Python), this command compiles every kernel
variant the notebooks and the explorer use (:data:`RUNS`: each plant order and each option the kernels are
compiled for, through the same calls the notebooks make) into a shared cache beside the install,
``<sys.prefix>/share/mrac_lesson/numba-cache`` (:func:`~mrac_lesson.core.numba_cache.default_shared_root`), or
into ``--dest DIR`` (then the students' kernels need ``MRAC_LESSON_SHARED_CACHE=DIR``).

The compiling runs in a child process whose numba cache is that folder (a process that had already imported
the kernels could not move its cache). The cache is keyed (``<dest>/mrac_lesson-<key>``, see
:mod:`mrac_lesson.core.numba_cache`); once every run is done, this command makes every folder 0755 and every
file 0644 (students read them, only the admin writes) and writes the manifest last (the SHA-256 of each
file), which is what a student's process looks for: it copies the kernels into its own cache folder once,
checked against the manifest, and numba loads them from there. A run again removes the manifest first, so
that no student copies a cache that is being changed.

Exit status: 0 every run compiled (or was already cached); 1 a run failed (the others are cached, the
failure is named); 2 bad input (an unknown run name, a DEST that cannot be written); 130 interrupted.
This module imports no numeric code until the child compiles.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import subprocess
import sys
import tempfile
import time
from contextlib import redirect_stderr
from pathlib import Path

__all__ = ["RUNS", "main", "write_manifest"]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


# The runs: each one calls the package the way a notebook does, so that numba compiles exactly the types the
# notebooks pass (the kernels are compiled per plant order, per option switched on and per array layout).
# A kernel variant that a notebook uses and no run here compiles is compiled by the student's first use of
# it (a few seconds, cached afterwards): nothing breaks, it is only slower.

def _lesson(ml):
    ml.simulate().V                       # the explorer's first figure, every notebook
    ml.simulate(sign_b=-1.0).V            # a run that stopped: the explorer's sign flip, 04


def _lesson_rhs(ml):
    import numpy as np

    from mrac_lesson.core.dynamics import closed_loop_rhs
    from mrac_lesson.environments import cross_check

    loop = ml.ClosedLoop.from_spec()
    z = loop.initial_state()
    closed_loop_rhs(z, 1.0, loop.params, np.empty_like(z))  # the exercises of 02 call it this way
    res = ml.simulate(solver="rk45", t_final=1.0)           # 05, 09: the adaptive solver calls it per step
    cross_check.compiled_rhs(res.loop, np.array(res.z[:2]), res.r[:2])  # 09: the derivative along a run


def _lesson_sweep(ml):
    ml.simulate_batch(b_p=[1.0, 2.0], progress=False)     # 04, 10: sweeps and the Monte Carlo


def _order_3(ml):
    import numpy as np

    from mrac_lesson.environments import cross_check

    spec = cross_check.standard_cases()["order 3"]         # 02, 09, 11
    res = ml.simulate(spec)
    ml.simulate(spec, solver="rk45", t_final=1.0)
    cross_check.compiled_rhs(res.loop, np.array(res.z[:2]), res.r[:2])


def _order_1(ml):
    from mrac_lesson.topics import nussbaum

    nussbaum.regulation(2.0, "right").V                    # 13: the scalar plant, the lesson's law
    nussbaum.regulation(2.0, "nussbaum").V                 # 13: the Nussbaum law (regulation)
    noise = nussbaum.measurement_noise(0.2, seed=1)
    nussbaum.regulation(2.0, "right", noise=noise, t_final=1.0)
    nussbaum.regulation(2.0, "nussbaum", noise=noise, t_final=1.0).V


def _nussbaum_tracking(ml):
    ml.simulate(nussbaum=1.0, t_final=2.0).V               # 13: the Nussbaum law on the lesson's plant


def _sigma_mod(ml):
    ml.simulate(sigma_mod=0.01, t_final=2.0).V             # 12: leakage


def _actuator_lag(ml):
    from mrac_lesson.topics import violations

    lagged = ml.LESSON_EXAMPLE.replace(tau_a=0.05)
    ml.simulate(lagged, t_final=2.0).V                     # 12: the actuator lag
    loop = ml.ClosedLoop(lagged)
    violations.jacobian(loop, loop.initial_state(), 1.0)
    ml.simulate_batch(lagged.replace(t_final=2.0), b_p=[1.0, 2.0], progress=False)  # 12: the lag's stability map


#: ``(name, what it covers, function)``: the calls that compile every kernel variant the notebooks use.
RUNS = (
    ("lesson", "the lesson's example, order 2: simulation and V (the explorer; every notebook)", _lesson),
    ("lesson-rhs", "the right-hand side called from Python: exercises, RK45, the cross-check (02, 05, 09)",
     _lesson_rhs),
    ("lesson-sweep", "the sweep kernel (04, 10)", _lesson_sweep),
    ("order-3", "a third-order plant (02, 09, 11)", _order_3),
    ("order-1", "the scalar plant: the lesson's law, the Nussbaum law, measurement noise (13)", _order_1),
    ("nussbaum-tracking", "the Nussbaum law on the lesson's plant (13)", _nussbaum_tracking),
    ("sigma-mod", "sigma-modification (12)", _sigma_mod),
    ("actuator-lag", "the actuator lag: simulation, Jacobian, sweep (12)", _actuator_lag),
)
_NAMES = tuple(name for name, _what, _run in RUNS)


# The child: compiles, in a process whose cache is the shared folder -------------------------------------------

def _kernels():
    from numba.core.registry import CPUDispatcher

    from mrac_lesson.core import dynamics

    return {name: obj for name, obj in vars(dynamics).items() if isinstance(obj, CPUDispatcher)}


def _counts(kernels) -> tuple[int, int]:
    """``(compiled, loaded)``: numba's cache misses and hits over ``kernels`` so far."""
    misses = hits = 0
    for kernel in kernels.values():
        stats = getattr(kernel, "stats", None)
        if stats is not None:
            misses += sum(stats.cache_misses.values())
            hits += sum(stats.cache_hits.values())
    return misses, hits


def _child(result_path: str, names) -> int:
    import warnings

    from mrac_lesson.core import numba_cache

    manifest = Path(numba_cache.CACHE_DIR or "") / numba_cache.MANIFEST_NAME
    result = {"key": numba_cache.KEY, "cache_dir": numba_cache.CACHE_DIR, "cache": numba_cache.CACHE, "runs": []}
    if numba_cache.CACHE and manifest.exists():
        manifest.unlink()  # no student copies a cache while it changes
    with open(result_path, "w", encoding="utf-8") as fh:
        json.dump(result, fh)
    if not numba_cache.CACHE or Path(numba_cache.CACHE_DIR).parent != Path(os.environ["NUMBA_CACHE_DIR"]):
        return EXIT_BAD_INPUT
    import mrac_lesson as ml

    kernels = _kernels()
    chosen = [run for run in RUNS if run[0] in names]
    width = len(str(len(chosen)))
    for i, (name, what, run) in enumerate(chosen, 1):
        print(f"  [{i:>{width}}/{len(chosen)}] {name}: {what} ...", end="", flush=True)
        before, start = _counts(kernels), time.perf_counter()
        caught = io.StringIO()
        entry = {"name": name}
        try:
            with redirect_stderr(caught), warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the runs' own warnings (a stopped run) say nothing here
                run(ml)
        except Exception as exc:  # noqa: BLE001 - reported by name, the other runs go on
            entry["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
        after = _counts(kernels)
        entry.update(seconds=time.perf_counter() - start, compiled=after[0] - before[0], loaded=after[1] - before[1])
        result["runs"].append(entry)
        if "error" in entry:
            print(f" failed after {entry['seconds']:.1f} s: {entry['error']}", flush=True)
        else:
            print(f" {entry['seconds']:.1f} s, {entry['compiled']} compiled, {entry['loaded']} already cached",
                  flush=True)
    result["variants"] = sum(len(kernel.signatures) for kernel in kernels.values())
    with open(result_path, "w", encoding="utf-8") as fh:
        json.dump(result, fh)
    return EXIT_FAILED if any("error" in entry for entry in result["runs"]) else EXIT_OK


# The admin's command -------------------------------------------------------------------------------------------

def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_manifest(folder: Path, key: str, runs) -> Path:
    """Make ``folder`` (``<dest>/mrac_lesson-<key>``) readable by all and writable by its owner only, and write
    its manifest, last: the SHA-256 of every cache file, which a student's process checks as it copies them."""
    from .. import __version__
    from ..core.numba_cache import MANIFEST_FORMAT, MANIFEST_NAME
    from ..files import write_atomically

    files = {}
    for path in sorted(folder.rglob("*")):
        if path.is_dir():
            path.chmod(0o755)
        elif path.suffix in (".nbi", ".nbc") and path.is_file():
            path.chmod(0o644)
            files[path.relative_to(folder).as_posix()] = _sha256(path)
    folder.chmod(0o755)
    manifest = {"format": MANIFEST_FORMAT, "key": key, "package": "mrac-lesson", "version": __version__,
                "python": sys.version.split()[0], "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "runs": list(runs), "files": files}
    text = json.dumps(manifest, indent=1, sort_keys=True) + "\n"
    return write_atomically(folder / MANIFEST_NAME, text, follow_symlinks=False, permissions=0o644)


def _size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def _prepare_dest(dest: Path) -> str | None:
    """Make ``dest`` (and the folders above it that are missing) with mode 0755; a reason it cannot be, or None."""
    missing = []
    probe = dest
    while not probe.exists():
        missing.append(probe)
        probe = probe.parent
    if not probe.is_dir():
        return f"{dest}: cannot be made: {probe} is not a folder"
    try:
        for folder in reversed(missing):
            folder.mkdir(mode=0o755)
            folder.chmod(0o755)  # whatever the umask
        tempfile.TemporaryFile(dir=dest).close()
    except OSError as exc:
        return f"{dest}: cannot be written ({exc.strerror or exc})"
    return None


def build_parser(prog: str) -> argparse.ArgumentParser:
    from ..core.numba_cache import SHARED_ENV

    parser = argparse.ArgumentParser(
        prog=prog, allow_abbrev=False,
        description="Compile every kernel the notebooks and the explorer use, once, into a shared cache that the "
                    "students' kernels copy on their first use (run it as the install's admin, after every "
                    "install or upgrade).",
        epilog=f"A DEST other than the default must reach the students' kernels as {SHARED_ENV}=DEST (mrac-lesson "
               "hub-config --shared-cache DEST). Exit status: 0 compiled; 1 a run failed (the others are cached); "
               "2 bad input.")
    parser.add_argument("--dest", metavar="DIR", help="the shared cache folder (default: "
                                                      "<sys.prefix>/share/mrac_lesson/numba-cache)")
    parser.add_argument("--only", metavar="NAME", nargs="+", choices=_NAMES,
                        help="compile only these runs (see --list)")
    parser.add_argument("--list", action="store_true", help="list the runs and compile nothing")
    return parser


def main(argv=None, prog: str = "mrac-lesson warm-cache") -> int:
    """``mrac-lesson warm-cache``; returns the exit status."""
    if argv and argv[0] == "--child":  # (the compiling child, started below)
        return _child(argv[1], argv[2:])
    parser = build_parser(prog)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return EXIT_OK if exc.code in (0, None) else EXIT_BAD_INPUT
    names = list(dict.fromkeys(args.only)) if args.only else list(_NAMES)
    if args.list:
        for name, what, _run in RUNS:
            print(f"{name:<18} {what}")
        return EXIT_OK
    from ..core.numba_cache import SHARED_ENV, default_shared_root

    dest = Path(args.dest).expanduser().absolute() if args.dest else Path(default_shared_root())
    problem = _prepare_dest(dest)
    if problem is not None:
        print(f"{prog}: error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{prog}: compiling the kernels of {len(names)} run{'s' if len(names) != 1 else ''} into {dest} (one process; about half a "
          "minute per ten kernels on an idle core) ...", flush=True)
    start = time.perf_counter()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(dest), MPLBACKEND="Agg", **{SHARED_ENV: ""})
    handle, result_path = tempfile.mkstemp(prefix="mrac-warm-cache-", suffix=".json")
    os.close(handle)
    try:
        try:
            code = subprocess.call([sys.executable, "-m", "mrac_lesson.classroom.warm_cache", "--child", result_path,
                                    *names], env=env)
        except KeyboardInterrupt:
            print(f"{prog}: interrupted; the students' kernels will not use this cache until it is run again",
                  file=sys.stderr)
            return EXIT_INTERRUPTED
        try:
            with open(result_path, encoding="utf-8") as fh:
                result = json.load(fh)
        except (OSError, ValueError):
            result = None
    finally:
        os.unlink(result_path)
    if result is None or not result.get("cache") or code == EXIT_BAD_INPUT:
        where = result.get("cache_dir") if result else None
        print(f"{prog}: error: the compiling process could not cache its kernels in {dest}"
              + (f" (it chose {where})" if where else f" (exit status {code})"), file=sys.stderr)
        return EXIT_BAD_INPUT
    folder = Path(result["cache_dir"])
    if code not in (EXIT_OK, EXIT_FAILED):
        print(f"{prog}: error: the compiling process ended with exit status {code}; no manifest written",
              file=sys.stderr)
        return EXIT_FAILED
    done = [entry for entry in result["runs"] if "error" not in entry]
    write_manifest(folder, result["key"], [entry["name"] for entry in done])
    compiled = sum(entry["compiled"] for entry in result["runs"])
    loaded = sum(entry["loaded"] for entry in result["runs"])
    print(f"{prog}: {result.get('variants', '?')} kernel variants from {len(done)} run{'s' if len(done) != 1 else ''} ({compiled} compiled, "
          f"{loaded} already cached) in {time.perf_counter() - start:.0f} s, {_size(folder) / 1e6:.1f} MB, in "
          f"{folder}.")
    print(f"{prog}: the students' kernels copy them on their first use"
          + ("" if args.dest is None else f" when their environment has {SHARED_ENV}={dest}")
          + "; run this again after upgrading mrac-lesson, numba, numpy or Python.")
    failed = [entry for entry in result["runs"] if "error" in entry]
    for entry in failed:
        print(f"{prog}: run {entry['name']} failed: {entry['error']}", file=sys.stderr)
    return EXIT_FAILED if failed else EXIT_OK


if __name__ == "__main__":  # the compiling child
    sys.exit(main(sys.argv[1:]))
