"""A read-only install imports and simulates (numba's cache folder, :mod:`mrac_lesson.core.numba_cache`).

The end-to-end test builds a wheel of the package (the one build it shares with the
shared-install test, :func:`install_support.source_and_wheel`), installs it non-editable
(``pip install --target``) into a scratch site-packages, makes the package
folder read-only and runs ``import mrac_lesson; mrac_lesson.simulate()`` as
the unprivileged user ``nobody`` with an unwritable ``HOME`` (root ignores
file permissions, so the test needs root to switch users; it is skipped
otherwise, except under ``CI`` where it must run). The dependencies come from
this test's own environment, given on ``PYTHONPATH`` with ``python -S``, so
the editable install of the checkout stays out of the child's sight.

When ``nobody`` cannot read the interpreter itself (a pyenv Python under
``/root``), the child keeps ``CAP_DAC_READ_SEARCH``: it can read every file
but still write only where ``nobody`` may.

Three child runs: a cold one (kernels compiled and saved in the per-user
folder under the temporary directory), a warm one that imports numba first
(kernels loaded from there), and one
where nothing is writable: an admin's read-only ``NUMBA_CACHE_DIR``, read-only
home and temporary directory (``tempfile.tempdir`` points the child at a
read-only folder, since ``tempfile`` would otherwise fall back to ``/tmp``),
which must run uncached with exactly one warning.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import sysconfig
import tempfile
import warnings
from pathlib import Path

import pytest

from conftest import LESSON_FINAL_ERROR_NORM
from install_support import (as_nobody_prefix, make_read_only, require_root_and_setpriv, rmtree, say,
                             source_and_wheel, unprivileged_ids)
from mrac_lesson import numba_cache

WHAT = "read-only install test"

CHILD = r"""
import os, sys, tempfile, time
if os.environ.get("MRAC_TEST_TEMPDIR"):
    tempfile.tempdir = os.environ["MRAC_TEST_TEMPDIR"]
t0 = time.perf_counter()
if os.environ.get("MRAC_TEST_NUMBA_FIRST"):
    import numba
import mrac_lesson
from mrac_lesson import numba_cache
r = mrac_lesson.simulate()
pkg = os.path.dirname(mrac_lesson.__file__)
try:
    open(os.path.join(pkg, "probe"), "w").close()
    pkg_writable = True
except OSError:
    pkg_writable = False
print("NORM", f"{r.final_error_norm:.6e}")
print("FILE", mrac_lesson.__file__)
print("UID", os.getuid())
print("PKG_WRITABLE", pkg_writable)
print("CACHE", numba_cache.CACHE)
print("CACHE_DIR", numba_cache.CACHE_DIR)
print("SECONDS", f"{time.perf_counter() - t0:.2f}")
"""


@pytest.fixture(scope="module")
def ro_install(request):
    """A non-editable, read-only install plus a way to run Python in it as ``nobody``."""
    setpriv = require_root_and_setpriv(WHAT)
    uid, _gid = unprivileged_ids()
    _src, wheel = source_and_wheel(request.config, WHAT)

    base = Path(tempfile.mkdtemp(prefix="mrac-ro-install-", dir="/tmp" if os.path.isdir("/tmp") else None))
    try:
        os.chmod(base, 0o755)
        site = base / "site-packages"
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target",
                        str(site), str(wheel)], check=True, capture_output=True, text=True, timeout=300)
        pkg = site / "mrac_lesson"
        assert (pkg / "core" / "dynamics.py").is_file(), f"the install lacks its modules: {sorted(pkg.iterdir())}"
        make_read_only(pkg)

        dirs = {}
        for name, mode in (("home", 0o555), ("ro-cache", 0o555), ("tmp", 0o1777), ("tmp-ro", 0o555),
                           ("work", 0o555)):
            dirs[name] = base / name
            dirs[name].mkdir()
            os.chmod(dirs[name], mode)

        deps = [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
        pythonpath = os.pathsep.join([str(site)] + list(dict.fromkeys(deps)))
        base_env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(dirs["home"]),
                    "PYTHONPATH": pythonpath, "TMPDIR": str(dirs["tmp"]), "LC_ALL": "C.UTF-8"}

        as_nobody = as_nobody_prefix(setpriv, sys.executable, base_env, dirs["work"], ["-S"], WHAT)

        def run(env_extra=None, timeout=600, doing="importing and simulating"):
            env = dict(base_env, **(env_extra or {}))
            say(request.config, WHAT, f"{doing} as 'nobody' in the read-only install ...")
            proc = subprocess.run(as_nobody + [sys.executable, "-S", "-c", CHILD], env=env, cwd=dirs["work"],
                                  capture_output=True, text=True, timeout=timeout)
            fields = dict(line.split(" ", 1) for line in proc.stdout.splitlines() if " " in line)
            return proc, fields

        yield {"run": run, "site": site, "pkg": pkg, "dirs": dirs, "uid": uid}
    finally:
        rmtree(base)


def _check_child(proc, fields, ro_install):
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "Traceback" not in out, out
    assert fields["NORM"] == LESSON_FINAL_ERROR_NORM, out
    assert fields["FILE"].startswith(str(ro_install["pkg"])), out  # the installed copy, not the checkout
    assert fields["UID"] == str(ro_install["uid"]), out
    assert fields["PKG_WRITABLE"] == "False", out


def test_readonly_install_caches_in_per_user_temp_folder(ro_install):
    fallback = ro_install["dirs"]["tmp"] / f"mrac_lesson-numba-{ro_install['uid']}"

    proc, fields = ro_install["run"]({"NUMBA_DEBUG_CACHE": "1"}, doing="compiling the kernels cold")
    _check_child(proc, fields, ro_install)
    assert "Warning" not in proc.stderr, proc.stderr
    assert fields["CACHE"] == "True"
    keyed = Path(fields["CACHE_DIR"])  # the kernels' own folder, named by their key, in the per-user fallback
    assert keyed.parent == fallback and keyed.name.startswith("mrac_lesson-"), fields["CACHE_DIR"]
    assert stat.S_IMODE(fallback.stat().st_mode) == 0o700
    assert fallback.stat().st_uid == ro_install["uid"]
    assert "[cache] data saved to" in proc.stdout and str(fallback) in proc.stdout, proc.stdout
    assert list(fallback.rglob("*.nbi")) and list(fallback.rglob("*.nbc"))
    assert not list(ro_install["pkg"].rglob("*.nbi"))

    # A second process finds the kernels compiled by the first one, also when it imported numba
    # first (the folder then goes to numba.core.config.CACHE_DIR rather than to the environment).
    proc, fields = ro_install["run"]({"NUMBA_DEBUG_CACHE": "1", "MRAC_TEST_NUMBA_FIRST": "1"},
                                     doing="loading the kernels the first run compiled")
    _check_child(proc, fields, ro_install)
    assert "Warning" not in proc.stderr, proc.stderr
    assert fields["CACHE_DIR"] == str(keyed)
    assert "[cache] data loaded from" in proc.stdout, proc.stdout
    assert "[cache] data saved to" not in proc.stdout, proc.stdout


def test_nothing_writable_runs_uncached_with_one_warning(ro_install):
    ro_cache = ro_install["dirs"]["ro-cache"]
    proc, fields = ro_install["run"]({"NUMBA_CACHE_DIR": str(ro_cache), "TMPDIR": str(ro_install["dirs"]["tmp-ro"]),
                                      "MRAC_TEST_TEMPDIR": str(ro_install["dirs"]["tmp-ro"])},
                                     doing="compiling the kernels with nowhere to cache them")
    _check_child(proc, fields, ro_install)
    assert fields["CACHE"] == "False"
    assert fields["CACHE_DIR"] == "None"
    assert proc.stderr.count("Warning") == 1, proc.stderr
    assert "RuntimeWarning" in proc.stderr and "will not be cached" in proc.stderr, proc.stderr
    assert f"NUMBA_CACHE_DIR='{ro_cache}'" in proc.stderr, proc.stderr
    ro_tmp = ro_install["dirs"]["tmp-ro"]
    assert f"'{ro_tmp / ('mrac_lesson-numba-' + str(ro_install['uid']))}'" in proc.stderr, proc.stderr
    assert not os.listdir(ro_cache)


# In-process checks of the decision itself: fast, and they run without root.

KEY = "0123456789abcdef"
LEAF = numba_cache.leaf_name(KEY)


def test_writable_numba_cache_dir_is_kept(tmp_path):
    choice = numba_cache.choose(environ={"NUMBA_CACHE_DIR": str(tmp_path / "c")}, package_dir=str(tmp_path),
                                key=KEY, shared=None)
    assert choice == numba_cache.Choice(True, str(tmp_path / "c" / LEAF), str(tmp_path / "c" / LEAF), None)


def test_writable_package_folder_is_the_root(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    choice = numba_cache.choose(environ={}, package_dir=str(pkg), key=KEY, shared=None)
    where = str(pkg / "__pycache__" / LEAF)
    assert choice == numba_cache.Choice(True, where, where, None)


def _unwritable(*paths):
    """A stand-in for :func:`numba_cache.is_writable_dir` that refuses ``paths`` (root ignores chmod)."""
    refused = {str(p) for p in paths}
    real = numba_cache.is_writable_dir
    return lambda path, mode=0o777: str(path) not in refused and real(path, mode)


def test_fallback_order_user_cache_then_temp(tmp_path, monkeypatch):
    pkg, xdg, tmp = tmp_path / "pkg", tmp_path / "xdg", tmp_path / "tmp"
    for d in (pkg, xdg, tmp):
        d.mkdir()
    in_tree = pkg / "__pycache__"
    user = xdg / "mrac_lesson" / "numba"
    in_tree_leaf, user_leaf = in_tree / LEAF, user / LEAF
    keyed = dict(key=KEY, shared=None)
    monkeypatch.setattr(numba_cache, "is_writable_dir", _unwritable(in_tree_leaf))
    choice = numba_cache.choose(environ={"XDG_CACHE_HOME": str(xdg)}, package_dir=str(pkg), tempdir=str(tmp), **keyed)
    assert choice == numba_cache.Choice(True, str(user_leaf), str(user_leaf), None)

    monkeypatch.setattr(numba_cache, "is_writable_dir", _unwritable(in_tree_leaf, user_leaf, f"/ro/{LEAF}"))
    choice = numba_cache.choose(environ={"XDG_CACHE_HOME": str(xdg), "NUMBA_CACHE_DIR": "/ro"},
                                package_dir=str(pkg), tempdir=str(tmp), **keyed)
    temps = [p for p in tmp.iterdir() if p.name.startswith("mrac_lesson-numba-")]
    assert len(temps) == 1, f"one per-user folder in the temporary folder: {temps}"
    temp = temps[0]
    assert choice.cache and choice.set_dir == choice.location == str(temp / LEAF)
    assert "NUMBA_CACHE_DIR='/ro' is not writable" in choice.warning and str(temp) in choice.warning
    if hasattr(os, "getuid"):
        assert stat.S_IMODE(temp.stat().st_mode) == 0o700

    shutil.rmtree(temp)
    monkeypatch.setattr(numba_cache, "is_writable_dir", _unwritable(in_tree_leaf, user_leaf, temp / LEAF))
    choice = numba_cache.choose(environ={"XDG_CACHE_HOME": str(xdg)}, package_dir=str(pkg), tempdir=str(tmp), **keyed)
    assert not choice.cache and choice.set_dir is None and choice.location is None
    assert "will not be cached" in choice.warning
    assert all(repr(str(p)) in choice.warning for p in (in_tree, user, temp))


@pytest.mark.skipif(not hasattr(os, "getuid"), reason="POSIX ownership")
def test_temp_folder_planted_by_someone_else_is_refused(tmp_path):
    planted = tmp_path / f"mrac_lesson-numba-{os.getuid()}"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    planted.symlink_to(elsewhere, target_is_directory=True)
    assert numba_cache._temp_cache_dir(str(tmp_path)) == (str(planted), None)  # a symlink, whoever made it
    planted.unlink()
    if os.geteuid() == 0:
        planted.mkdir()
        os.chown(planted, 65534, 65534)
        assert numba_cache._temp_cache_dir(str(tmp_path)) == (str(planted), None)  # another user's folder
        planted.rmdir()
    planted.mkdir(mode=0o777)
    os.chmod(planted, 0o777)
    assert numba_cache._temp_cache_dir(str(tmp_path)) == (str(planted), str(planted))  # ours: made 0700
    assert stat.S_IMODE(planted.stat().st_mode) == 0o700


def test_numba_already_imported_sets_config_not_environment(monkeypatch, tmp_path):
    """When numba came first, the folder goes to ``numba.core.config.CACHE_DIR`` (read at decoration)."""
    import numba.core.config as config

    target = tmp_path / "c"
    monkeypatch.setattr(config, "CACHE_DIR", "")
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(numba_cache, "choose",
                        lambda configured=None, **_: numba_cache.Choice(True, str(target), str(target), None))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        choice = numba_cache._configure(KEY)
    assert choice.set_dir == str(target)
    assert config.CACHE_DIR == str(target)
    assert "NUMBA_CACHE_DIR" not in os.environ


def test_numba_reads_config_cache_dir_when_decorating(monkeypatch, tmp_path):
    """The premise of the already-imported case: a cache folder set after ``import numba`` is used."""
    import importlib.util

    import numba.core.config as config

    target = tmp_path / "cache"
    module_file = tmp_path / "kernel_mod.py"
    module_file.write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
    monkeypatch.setattr(config, "CACHE_DIR", str(target))
    spec = importlib.util.spec_from_file_location("kernel_mod", module_file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.f._cache.cache_path.startswith(str(target))
