"""Helpers shared by the install tests (``test_readonly_install.py``, ``test_shared_install.py``).

A wheel is built from a copy of the source tree as a clean clone has it (no
caches, no ``build/``, no ``*.egg-info``), so that the build never writes into
the working copy and a file the build forgets to take is missed here too; the
two tests share one build per test session (:func:`source_and_wheel`). The
children run as the unprivileged user ``nobody`` (root ignores file
permissions); when ``nobody`` cannot read the interpreter itself (a pyenv
Python under ``/root``), the child keeps ``CAP_DAC_READ_SEARCH``: it can read
every file but still write only where ``nobody`` may. The steps that take a
while say so on the terminal as they start (:func:`say`), so that the test run
is never silent for long.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

from mrac_lesson.flags import in_ci

ROOT = Path(__file__).resolve().parents[1]
IN_CI = in_ci()

#: What a clean clone holds that the build reads: the package, the notebooks, the build files.
SOURCE_DIRS = ("mrac_lesson", "notebooks")
SOURCE_FILES = ("pyproject.toml", "setup.py", "README.md")
_NOT_SOURCE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc", ".ipynb_checkpoints", ".*.tmp",
                                     "_notebooks")


def say(config, what: str, message: str):
    """One line on the terminal now, while the test runs (pytest shows a test's own output only after it)."""
    reporter = config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None:
        return
    capture = config.pluginmanager.get_plugin("capturemanager")
    with capture.global_and_fixture_disabled() if capture is not None else contextlib.nullcontext():
        reporter.write_line(f"    {what}: {message}")


def fail_or_skip(reason: str, what: str = "install test"):
    """Skip locally; under ``CI`` the test must run, so fail instead."""
    if IN_CI:
        pytest.fail(f"{what} cannot run under CI: {reason}")
    pytest.skip(reason)


def unprivileged_ids():
    """``(uid, gid)`` of the user ``nobody``."""
    try:
        import pwd

        entry = pwd.getpwnam("nobody")
        return entry.pw_uid, entry.pw_gid
    except (ImportError, KeyError):
        return 65534, 65534


def rmtree(path: Path):
    """Remove a tree that may hold read-only folders."""
    def onerror(func, p, _exc):  # a read-only folder (only matters without root)
        os.chmod(os.path.dirname(p), 0o755)
        func(p)

    shutil.rmtree(path, onerror=onerror)


def copy_source_tree(dest: Path) -> Path:
    """Copy what a clean clone has and the build reads into ``dest``; returns ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in SOURCE_DIRS:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, dest / name, ignore=_NOT_SOURCE)
    for name in SOURCE_FILES:
        if (ROOT / name).is_file():
            shutil.copy2(ROOT / name, dest / name)
    return dest


def build_wheel(src: Path, dist: Path, what: str = "install test") -> Path:
    """A wheel of the package; pip's isolated build first, the current setuptools when offline."""
    attempts = []
    for extra in ([], ["--no-build-isolation"]):
        proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", *extra, "-w", str(dist),
                               str(src)], capture_output=True, text=True, timeout=300)
        wheels = sorted(dist.glob("mrac_lesson-*.whl"))
        if proc.returncode == 0 and wheels:
            return wheels[0]
        attempts.append(f"pip wheel {' '.join(extra)}: exit {proc.returncode}: {proc.stderr.strip()[-400:]}")
    fail_or_skip("cannot build a wheel of the package: " + " | ".join(attempts), what)


_BUILT: dict = {}


def source_and_wheel(config, what: str = "install test") -> tuple[Path, Path]:
    """``(source copy, wheel)``: the tree a clean clone has, and the wheel built from it, once per test session.

    Both install tests install this one wheel; the folder holding the two goes when the session ends.
    """
    if not _BUILT:
        base = Path(tempfile.mkdtemp(prefix="mrac-wheel-", dir="/tmp" if os.path.isdir("/tmp") else None))
        atexit.register(shutil.rmtree, base, True)
        os.chmod(base, 0o755)
        say(config, what, "building a wheel of the package from a copy of the source tree (pip wheel) ...")
        start = time.perf_counter()
        src = copy_source_tree(base / "src")
        wheel = build_wheel(src, base / "dist", what)
        say(config, what, f"wheel built in {time.perf_counter() - start:.0f} s: {wheel.name}")
        _BUILT.update(src=src, wheel=wheel)
    return _BUILT["src"], _BUILT["wheel"]


def run_reading_lines(argv, on_line, timeout: float, **popen):
    """Run ``argv`` with stderr joined to stdout, handing each line of its output to ``on_line`` as it comes.

    Returns a :class:`subprocess.CompletedProcess` whose ``stdout`` is the whole output; the child is killed,
    and :class:`subprocess.TimeoutExpired` raised, after ``timeout`` seconds.
    """
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **popen)
    killed = threading.Event()

    def kill():
        killed.set()
        proc.kill()

    timer = threading.Timer(timeout, kill)
    timer.start()
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            on_line(line.rstrip("\n"))
        proc.wait()
    finally:
        timer.cancel()
        proc.stdout.close()
    if killed.is_set():
        raise subprocess.TimeoutExpired(argv, timeout, output="".join(lines))
    return subprocess.CompletedProcess(argv, proc.returncode, "".join(lines), "")


def make_read_only(folder: Path):
    """Files 0444, folders 0555, the whole tree."""
    for dirpath, _dirs, filenames in os.walk(folder):
        for name in filenames:
            os.chmod(os.path.join(dirpath, name), 0o444)
        os.chmod(dirpath, 0o555)


def require_root_and_setpriv(what: str = "install test"):
    """The ``setpriv`` path, after checking that the test can switch to ``nobody`` at all."""
    if os.name != "posix" or not hasattr(os, "geteuid"):
        pytest.skip("POSIX only (file permissions and user switching)")
    if os.geteuid() != 0:
        fail_or_skip("needs root to run the child as the unprivileged user 'nobody' (runs under CI)", what)
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        fail_or_skip("setpriv (util-linux) not found; it switches the child to 'nobody'", what)
    return setpriv


def as_nobody_prefix(setpriv: str, python: str, env: dict, cwd: Path, extra_args=(), what: str = "install test"):
    """The command prefix that runs a child as ``nobody``: plain, or keeping only ``CAP_DAC_READ_SEARCH``.

    The first that can run ``python`` (with ``extra_args``) and import numpy, scipy and numba wins.
    """
    uid, gid = unprivileged_ids()
    plain = [setpriv, f"--reuid={uid}", f"--regid={gid}", "--clear-groups", "--"]
    read_all = [setpriv, f"--reuid={uid}", f"--regid={gid}", "--clear-groups",
                "--inh-caps=+dac_read_search", "--ambient-caps=+dac_read_search", "--"]
    probe = "import sys, numba, numpy, scipy; print(sys.version)"
    problems = []
    for prefix in (plain, read_all):
        proc = subprocess.run(prefix + [python, *extra_args, "-c", probe], env=env, cwd=cwd,
                              capture_output=True, text=True, timeout=120)
        if proc.returncode == 0 and proc.stdout.strip() == sys.version:
            return prefix
        problems.append(f"{' '.join(prefix[1:-1])}: exit {proc.returncode}, "
                        f"{(proc.stdout + proc.stderr).strip()[-300:]}")
    fail_or_skip("user 'nobody' cannot run this interpreter with its dependencies: " + " | ".join(problems), what)
