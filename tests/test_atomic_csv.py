"""CSV (and any other output) is replaced in one step: :func:`mrac_lesson.core.export.atomic_output`.

A failed, interrupted, size-limited or concurrent write never leaves a
truncated or mixed file, never destroys the previous file, and leaves no
temporary file behind. The results are small stand-ins (``write_csv`` needs
only ``n`` and the sample arrays), except one end-to-end run.
"""

from __future__ import annotations

import errno
import os
import stat
import subprocess
import sys
import textwrap
import time
import types
from pathlib import Path

import numpy as np
import pytest

from conftest import LESSON_FINAL_ERROR_NORM
from mrac_lesson.core.export import atomic_output, csv_columns, result_table, write_csv

ROOT = Path(__file__).resolve().parents[1]
HEADER = "t,x1,x2,xm1,xm2,e1,e2,theta_x1,theta_x2,theta_r,u"


def fake_result(rows: int = 50, seed: int = 0, n: int = 2):
    rng = np.random.default_rng(seed)
    return types.SimpleNamespace(n=n, t=np.linspace(0.0, 1.0, rows), x=rng.normal(size=(rows, n)),
                                 xm=rng.normal(size=(rows, n)), e=rng.normal(size=(rows, n)),
                                 theta=rng.normal(size=(rows, n + 1)), u=rng.normal(size=rows))


def leftovers(folder: Path) -> list[str]:
    """Temporary files left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_format_is_unchanged(tmp_path):
    res = fake_result(rows=7, n=3)
    path = write_csv(res, tmp_path / "new.csv")
    assert path == tmp_path / "new.csv"
    np.savetxt(tmp_path / "old.csv", result_table(res), fmt="%.17g", delimiter=",",
               header=",".join(csv_columns(3)), comments="")  # the writer before atomic output
    assert path.read_bytes() == (tmp_path / "old.csv").read_bytes()
    assert np.array_equal(np.loadtxt(path, delimiter=",", skiprows=1), result_table(res))
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("exc", [OSError(errno.ENOSPC, "No space left on device"), KeyboardInterrupt()],
                         ids=["disk-full", "ctrl-c"])
def test_failure_mid_write_keeps_previous_file(tmp_path, monkeypatch, exc):
    path = tmp_path / "run.csv"
    write_csv(fake_result(seed=1), path)
    good = path.read_bytes()
    real_savetxt = np.savetxt

    def savetxt_then_fail(fh, X, **kwargs):
        real_savetxt(fh, X[: len(X) // 2], **kwargs)  # part of the rows reach the file ...
        fh.flush()
        raise exc  # ... then the disk fills up / the user presses Ctrl-C

    monkeypatch.setattr(np, "savetxt", savetxt_then_fail)
    with pytest.raises(type(exc)) as info:
        write_csv(fake_result(rows=400, seed=2), path)
    if isinstance(exc, OSError):
        assert info.value.filename == str(path)  # the message names the CSV, not the temporary
        assert str(path) in str(info.value)
    assert path.read_bytes() == good
    assert leftovers(tmp_path) == []


def test_unwritable_folder_raises_oserror_naming_the_path(tmp_path):
    path = tmp_path / "missing" / "dir" / "o.csv"
    with pytest.raises(FileNotFoundError) as info:
        write_csv(fake_result(), path)
    assert info.value.filename == str(path)
    assert not (tmp_path / "missing").exists()


def test_directory_at_path_is_refused(tmp_path):
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(IsADirectoryError):
        write_csv(fake_result(), tmp_path / "d.csv")
    assert leftovers(tmp_path) == []


def test_new_file_has_normal_permissions(tmp_path):
    old = os.umask(0o027)
    try:
        write_csv(fake_result(), tmp_path / "a.csv")
    finally:
        os.umask(old)
    write_csv(fake_result(), tmp_path / "b.csv")
    if os.name == "posix":
        assert stat.S_IMODE((tmp_path / "a.csv").stat().st_mode) == 0o640
        assert stat.S_IMODE((tmp_path / "b.csv").stat().st_mode) == 0o666 & ~current_umask()


@pytest.mark.skipif(os.name != "posix", reason="POSIX permission bits")
def test_replaced_file_keeps_its_permissions(tmp_path):
    path = tmp_path / "run.csv"
    write_csv(fake_result(seed=1), path)
    os.chmod(path, 0o604)
    write_csv(fake_result(seed=2), path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o604


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write a write-protected file")
def test_write_protected_file_is_refused_like_open(tmp_path):
    path = tmp_path / "keep.csv"
    write_csv(fake_result(seed=1), path)
    good = path.read_bytes()
    os.chmod(path, 0o444)
    with pytest.raises(PermissionError):
        write_csv(fake_result(seed=2), path)
    assert path.read_bytes() == good


@pytest.mark.skipif(os.name != "posix", reason="symlinks")
def test_symlink_is_followed(tmp_path):
    real = tmp_path / "data" / "real.csv"
    real.parent.mkdir()
    write_csv(fake_result(seed=1), real)
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    write_csv(fake_result(seed=2), link)
    assert link.is_symlink()
    assert real.read_bytes() == link.read_bytes()
    assert np.array_equal(np.loadtxt(real, delimiter=",", skiprows=1), result_table(fake_result(seed=2)))


def test_binary_output_for_figures(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = tmp_path / "fig.png"
    fig = plt.figure(figsize=(1, 1))
    try:
        with atomic_output(path, "wb") as fh:
            fig.savefig(fh, format="png")
        good = path.read_bytes()
        assert good.startswith(b"\x89PNG\r\n\x1a\n")
        with pytest.raises(RuntimeError), atomic_output(path, "wb") as fh:
            fh.write(b"half a figure")
            raise RuntimeError("renderer failed")
    finally:
        plt.close(fig)
    assert path.read_bytes() == good
    assert leftovers(tmp_path) == []


def _start_child(code: str, *args) -> subprocess.Popen:
    """Start ``code`` in a fresh interpreter that finds this checkout's package first."""
    path = [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


STAND_IN = """
import sys, types
import numpy as np
from mrac_lesson.core.export import write_csv

def fake_result(rows, seed, n=2):
    rng = np.random.default_rng(seed)
    return types.SimpleNamespace(n=n, t=np.linspace(0.0, 1.0, rows), x=rng.normal(size=(rows, n)),
                                 xm=rng.normal(size=(rows, n)), e=rng.normal(size=(rows, n)),
                                 theta=rng.normal(size=(rows, n + 1)), u=rng.normal(size=rows))
"""


@pytest.mark.skipif(sys.platform == "win32", reason="RLIMIT_FSIZE is POSIX")
def test_file_size_limit_keeps_previous_file(tmp_path):
    """``ulimit -f``: the write fails with EFBIG (Python ignores SIGXFSZ), the old CSV survives."""
    path = tmp_path / "run.csv"
    write_csv(fake_result(seed=1), path)
    good = path.read_bytes()
    child = _start_child(STAND_IN + """
import errno, resource, signal
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # CPython's default; a signal would kill before any cleanup
res = fake_result(rows=20000, seed=2)  # about 4.5 MB of CSV
resource.setrlimit(resource.RLIMIT_FSIZE, (256 * 1024, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
try:
    write_csv(res, sys.argv[1])
except OSError as exc:
    print(errno.errorcode.get(exc.errno), exc.filename)
    sys.exit(2)
print("written")
""", path)
    out, err = child.communicate(timeout=120)
    assert child.returncode == 2, out + err
    assert out.split() == ["EFBIG", str(path)], out + err
    assert path.read_bytes() == good
    assert leftovers(tmp_path) == []


def test_concurrent_writers_leave_one_complete_file(tmp_path):
    """Two processes write the same path over and over; every state seen is one whole output."""
    path = tmp_path / "shared.csv"
    go = tmp_path / "go"
    writer = STAND_IN + """
import os, time
res = fake_result(rows=5000, seed=int(sys.argv[2]))  # about 1.1 MB
while not os.path.exists(sys.argv[3]):
    time.sleep(0.005)
for _ in range(int(sys.argv[4])):
    write_csv(res, sys.argv[1])
print("done")
"""
    expected = {}
    for seed in (1, 2):
        write_csv(fake_result(rows=5000, seed=seed), tmp_path / f"expected{seed}.csv")
        expected[seed] = (tmp_path / f"expected{seed}.csv").read_bytes()
    assert expected[1] != expected[2]
    children = [_start_child(writer, path, seed, go, 8) for seed in (1, 2)]
    time.sleep(0.2)
    go.touch()
    seen = set()
    while any(c.poll() is None for c in children):
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            continue
        matches = [seed for seed, blob in expected.items() if data == blob]
        has_nul = b"\0" in data
        assert matches, f"a reader saw a partial or mixed file ({len(data)} bytes, NUL bytes: {has_nul})"
        seen.add(matches[0])
        time.sleep(0.01)
    for c in children:
        out, err = c.communicate(timeout=60)
        assert c.returncode == 0 and out.strip() == "done", out + err
    assert path.read_bytes() in (expected[1], expected[2])
    assert seen  # the reader did observe the file while the writers ran
    assert leftovers(tmp_path) == []


def test_end_to_end_simulation_csv_replaces_previous(tmp_path, lesson_run):
    res = lesson_run  # mrac_lesson.simulate(), shared with the other test files
    assert f"{res.final_error_norm:.6e}" == LESSON_FINAL_ERROR_NORM
    path = tmp_path / "mrac_lesson.csv"
    path.write_text("stale\n")
    assert write_csv(res, path) == path
    assert path.read_text().split("\n", 1)[0] == HEADER
    assert np.array_equal(np.loadtxt(path, delimiter=",", skiprows=1), result_table(res))
    assert leftovers(tmp_path) == []
