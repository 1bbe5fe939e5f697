"""A shared install, as on a classroom JupyterHub: the wheel carries the notebooks, each student copies them.

The whole path, end to end: build the wheel from a copy of the source tree as a
clean clone has it, check that it carries every shipped notebook file, install it
non-editable into a fresh virtual environment, make the installed package folder
read-only, and then, as the unprivileged user ``nobody`` with a home of its own:

* ``mrac-lesson notebooks DEST`` (the installed command) copies the suite;
* a file the student changed is refused by name, and ``--force`` replaces it;
* copying again changes nothing; the package folder itself is refused as a DEST;
* copied notebooks run under nbval from outside the repository
  (``python -m pytest --nbval-lax DEST/... -p no:cacheprovider``), against the
  installed package, compiling its kernels into the student's own cache and
  leaving the package folder untouched.

The path is proven on two notebooks (``RUN_FROM_THE_COPY``: the index a student
opens first, and the lesson's example, which compiles the kernels, writes a CSV
and checks the lesson's numbers), not all of them, since the full run already
executes every notebook under nbval: a copied notebook is byte for byte the
repository's (checked here), the wheel carries every module of the package
(checked here), and no notebook reads a file outside its own folder (checked
here), so what a notebook finds in a student's copy is what it finds in the
repository. Running every notebook again here would add minutes to the test run.

For speed the venv has no dependencies of its own: a ``.pth`` file in its
site-packages appends this test environment's site-packages (numpy, numba,
JupyterLab's kernel, nbval ...), whose own ``.pth`` files, the checkout's
editable install among them, are not processed, so the venv's ``mrac_lesson`` is
the wheel's. Needs root (to switch to ``nobody``); skipped otherwise, except under
``CI`` where it must run.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import sysconfig
import tempfile
import time
import zipfile
from pathlib import Path

import pytest

from install_support import (ROOT, as_nobody_prefix, make_read_only, require_root_and_setpriv, rmtree,
                             run_reading_lines, say, source_and_wheel, unprivileged_ids)
from mrac_lesson.classroom.notebook_copies import MANIFEST_NAME, shipped_files

WHAT = "shared-install test"
#: The notebooks run under nbval from the student's copy (the module's docstring says why these).
RUN_FROM_THE_COPY = ("00_index.ipynb", "05_second_order_example.ipynb")
#: A string in a notebook's code that names a file outside the notebook's own folder.
_OUTSIDE = re.compile(r"""["'](?:\.\./|~/|/[A-Za-z_][\w.-]*/|(?:tests|notebooks|mrac_lesson|tools)/)|__file__""")


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree_state(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): (p.stat().st_mode, p.stat().st_mtime_ns) for p in folder.rglob("*")}


@pytest.fixture(scope="module")
def hub(request):
    """The wheel installed read-only in a fresh venv, and a way to run its commands as ``nobody``."""
    setpriv = require_root_and_setpriv(WHAT)
    uid, gid = unprivileged_ids()
    src, wheel = source_and_wheel(request.config, WHAT)
    base = Path(tempfile.mkdtemp(prefix="mrac-hub-", dir="/tmp" if os.path.isdir("/tmp") else None))
    try:
        os.chmod(base, 0o755)
        venv = base / "venv"
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, capture_output=True,
                       text=True, timeout=120)
        python = venv / "bin" / "python"
        proc = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps",
                               "--no-index", str(wheel)], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                   check=True, capture_output=True, text=True).stdout.strip())
        deps = dict.fromkeys([sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]])
        (site / "zz_mrac_test_dependencies.pth").write_text("\n".join(deps) + "\n")
        pkg = site / "mrac_lesson"
        assert (pkg / "core" / "dynamics.py").is_file() and (pkg / "_notebooks" / "00_index.ipynb").is_file(), \
            f"the installed package lacks its modules or notebooks: {sorted(p.name for p in pkg.iterdir())}"
        make_read_only(pkg)

        home = base / "home"
        home.mkdir()
        os.chown(home, uid, gid)
        tmp = base / "tmp"
        tmp.mkdir()
        os.chmod(tmp, 0o1777)
        ro = base / "ro"  # a folder nobody may not write
        ro.mkdir()
        os.chmod(ro, 0o555)
        env = {"PATH": f"{venv / 'bin'}:{os.environ.get('PATH', '/usr/bin:/bin')}", "HOME": str(home),
               "TMPDIR": str(tmp), "LC_ALL": "C.UTF-8", "MPLBACKEND": "Agg"}
        prefix = as_nobody_prefix(setpriv, str(python), env, home, (), WHAT)

        def run(*argv, timeout=300, on_line=None):
            if on_line is not None:  # the output, stdout and stderr together, line by line as it comes
                return run_reading_lines(prefix + list(argv), on_line, timeout, env=env, cwd=home)
            return subprocess.run(prefix + list(argv), env=env, cwd=home, capture_output=True, text=True,
                                  timeout=timeout)

        yield dict(run=run, wheel=wheel, src=src, venv=venv, python=python, pkg=pkg, home=home, ro=ro, uid=uid,
                   tmp=tmp)
    finally:
        rmtree(base)


def test_wheel_carries_every_shipped_notebook_file(hub):
    expected = shipped_files(hub["src"] / "notebooks")
    assert "00_index.ipynb" in expected and "INSTRUCTOR.md" in expected and "voila.json" in expected
    with zipfile.ZipFile(hub["wheel"]) as whl:
        inside = sorted(n[len("mrac_lesson/_notebooks/"):] for n in whl.namelist()
                        if n.startswith("mrac_lesson/_notebooks/"))
        entry_points = whl.read(next(n for n in whl.namelist() if n.endswith(".dist-info/entry_points.txt")))
        modules = sorted(n for n in whl.namelist() if n.startswith("mrac_lesson/") and n.endswith(".py")
                         and not n.startswith("mrac_lesson/_notebooks/"))
    assert inside == expected
    assert b"mrac-lesson = mrac_lesson.cli:main" in entry_points
    # every module of the package, its subpackages' included: what the notebooks import from the install
    source = sorted(p.relative_to(hub["src"]).as_posix() for p in (hub["src"] / "mrac_lesson").rglob("*.py"))
    assert modules == source, f"in the source, not in the wheel: {sorted(set(source) - set(modules))}"


def test_no_notebook_reads_a_file_outside_its_folder():
    """What lets the notebooks not run here run in a student's copy as in the repository (module docstring)."""
    for name in shipped_files(ROOT / "notebooks"):
        if not name.endswith(".ipynb"):
            continue
        cells = json.loads((ROOT / "notebooks" / name).read_text(encoding="utf-8"))["cells"]
        for number, cell in enumerate(cells):
            source = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
            found = _OUTSIDE.search(source) if cell["cell_type"] == "code" else None
            assert found is None, (f"{name}, cell {number}: {found.group(0)!r} names a file outside the notebook's "
                                   "folder, which a student's copy does not have")


class _NotebookProgress:
    """An ``on_line`` for nbval's verbose output: a terminal line as each notebook's cells are done."""

    def __init__(self, config):
        self.config, self.current, self.cells = config, None, 0

    def __call__(self, line):
        found = re.search(r"([^/\s]+?)(?:\.|::)ipynb::\S.* (PASSED|FAILED|ERROR|SKIPPED)\b", line)  # nbval's ids
        if found is None:
            return
        if f"{found.group(1)}.ipynb" != self.current:
            self.done()
            self.current, self.cells = f"{found.group(1)}.ipynb", 0
        self.cells += 1

    def done(self):
        if self.current is not None:
            say(self.config, WHAT, f"  {self.current}: {self.cells} cells run")
        self.current = None


def test_students_copy_refusal_force_and_notebooks_under_nbval(hub, request):
    run, home = hub["run"], hub["home"]
    dest = home / "mrac-lesson"
    command = str(hub["venv"] / "bin" / "mrac-lesson")
    pkg_before = _tree_state(hub["pkg"])

    proc = run(command, "notebooks", "--help")
    assert proc.returncode == 0 and "--force" in proc.stdout and "mrac-lesson notebooks" in proc.stdout, proc.stderr

    # the installed command copies the installed suite, read-only as it is, into a folder of the student's
    proc = run(command, "notebooks", str(dest))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    expected = shipped_files(hub["pkg"] / "_notebooks")
    assert f"{len(expected)} new, 0 updated, 0 already up to date" in proc.stdout
    copied = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file())
    assert copied == sorted(expected + [MANIFEST_NAME])
    for rel in expected:
        assert _digest(dest / rel) == _digest(hub["src"] / "notebooks" / rel), f"{rel} differs from the repository's"
        assert (dest / rel).stat().st_uid == hub["uid"] and (dest / rel).stat().st_mode & 0o200, \
            f"{rel} should belong to the student and be writable"
    where = run(str(hub["python"]), "-c", "import mrac_lesson.classroom.notebook_copies as n, mrac_lesson; "
                                          "print(mrac_lesson.__file__); print(n.notebook_source())")
    assert where.returncode == 0, where.stderr
    assert where.stdout.split() == [str(hub["pkg"] / "__init__.py"), str(hub["pkg"] / "_notebooks")]

    # the student's change is refused by name and kept; --force replaces it
    mine = dest / "04_wrong_sign.ipynb"
    original = mine.read_bytes()
    mine.write_bytes(original.replace(b'"cells"', b'"cells" ', 1))
    changed = mine.read_bytes()
    proc = run(command, "notebooks", str(dest))
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert proc.stderr.strip().splitlines() == [line for line in proc.stderr.strip().splitlines() if str(mine) in line]
    assert len(proc.stderr.strip().splitlines()) == 1 and "--force" in proc.stderr
    assert mine.read_bytes() == changed
    proc = run(command, "notebooks", "--force", str(dest))
    assert proc.returncode == 0, proc.stderr
    assert mine.read_bytes() == original

    # again: nothing to do, nothing rewritten
    state = _tree_state(dest)
    proc = run(command, "notebooks", str(dest))
    assert proc.returncode == 0 and f"0 new, 0 updated, {len(expected)} already up to date" in proc.stdout
    assert {k: v for k, v in _tree_state(dest).items() if k != MANIFEST_NAME} == \
        {k: v for k, v in state.items() if k != MANIFEST_NAME}

    # folders the student cannot write: the install itself and a read-only folder
    for bad in (hub["pkg"] / "_notebooks", hub["ro"] / "mrac-lesson"):
        proc = run(command, "notebooks", str(bad))
        assert proc.returncode == 2 and "cannot be written" in proc.stderr and "Traceback" not in proc.stderr, \
            proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1

    # notebooks of the copy, run where the student has them, outside the repository, against the install
    notebooks = [rel for rel in expected if rel in RUN_FROM_THE_COPY]
    assert notebooks == sorted(RUN_FROM_THE_COPY), f"not shipped: {sorted(set(RUN_FROM_THE_COPY) - set(notebooks))}"
    say(request.config, WHAT, f"running {', '.join(notebooks)} under nbval from the student's copy, as 'nobody' ...")
    start, progress = time.perf_counter(), _NotebookProgress(request.config)
    proc = hub["run"](str(hub["python"]), "-m", "pytest", "--nbval-lax", *(str(dest / rel) for rel in notebooks),
                      "-p", "no:cacheprovider", "-v", "-o", "addopts=", "--rootdir", str(dest), timeout=1500,
                      on_line=progress)
    progress.done()
    out = proc.stdout
    say(request.config, WHAT, f"nbval done in {time.perf_counter() - start:.0f} s: "
                              f"{(out.strip().splitlines() or ['no output'])[-1].strip('= ')}")
    assert proc.returncode == 0, out[-6000:]
    passed = [line for line in proc.stdout.splitlines() if " PASSED" in line]
    not_run = [rel for rel in notebooks if not any(Path(rel).stem in line for line in passed)]
    assert not not_run, f"notebooks with no cell run under nbval: {not_run}\n{out[-3000:]}"
    assert " skipped" not in out.splitlines()[-1], out[-2000:]
    # the kernels ran the installed package: its compiled kernels went to the student's cache, never into
    # the read-only package folder, which did not change at all
    caches = [p for folder in (hub["home"], hub["tmp"]) for p in folder.rglob("*.nbi")]
    assert caches and all(p.stat().st_uid == hub["uid"] for p in caches), caches
    assert _tree_state(hub["pkg"]) == pkg_before, "the installed package folder must not change"
