"""CSV export in the lesson's common schema (``05_second_order_example``), written atomically.

For ``n = 2`` the header is exactly
``t,x1,x2,xm1,xm2,e1,e2,theta_x1,theta_x2,theta_r,u``; for order ``n`` it is
``t, x1..xn, xm1..xmn, e1..en, theta_x1..theta_xn, theta_r, u``. Numbers are
written with 17 significant digits, enough to reproduce every float64.

Every file is written through :func:`atomic_output`: into a temporary file
in the target's folder, renamed over the target only once it is complete. A
failed or interrupted write (full disk, file-size limit, Ctrl-C) leaves the
previous file at that path untouched, and two runs writing the same path at
once leave one complete file, the one renamed last.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from pathlib import Path

import numpy as np

from .validation import as_order

__all__ = ["atomic_output", "csv_columns", "result_table", "write_csv"]


def _new_file_mode(target: Path) -> int:
    """The permission bits ``open(target, 'w')`` would leave: the old file's, or 0666 less the umask."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        pass
    umask = None
    try:  # Linux: read the umask without changing it (os.umask is process-wide, racy with threads)
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    umask = int(line.split()[1], 8)
                    break
    except (OSError, ValueError):
        pass
    if umask is None:
        umask = os.umask(0o022)
        os.umask(umask)
    return 0o666 & ~umask


def _fsync_dir(folder: Path) -> None:
    """Make the rename durable (POSIX); best effort."""
    if os.name != "posix":
        return
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_output(path, mode: str = "w", encoding: str | None = "utf-8"):
    """Open a file that replaces ``path`` only when the ``with`` block completes.

    ``mode`` is ``"w"`` (text, ``encoding``) or ``"wb"`` (binary). The data go
    to a hidden temporary file ``.NAME.XXXX.tmp`` in the folder of ``path``;
    on success it is flushed, synced to disk, given the permissions an
    ordinary ``open(path, "w")`` would leave (those of the file it replaces,
    else ``0666`` less the umask) and renamed over ``path`` in one step. On
    any exception, ``KeyboardInterrupt`` included, the temporary file is
    removed, ``path`` is left as it was and the exception propagates;
    ``OSError`` carries ``path`` as its ``filename``. As with ``open``, a
    write-protected file at ``path`` is refused and a symlink is followed (its
    target is replaced). Usable for any output::

        with atomic_output(png_path, "wb") as fh:
            fig.savefig(fh, format="png")
    """
    if mode not in ("w", "wt", "wb"):
        raise ValueError(f"atomic_output: mode must be 'w' or 'wb', not {mode!r}")
    path = Path(path)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    if os.path.lexists(target) and not os.access(target, os.W_OK):
        # open(path, "w") would refuse a write-protected file; so does the rename
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
    folder = target.parent
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
        if "b" in mode:
            fh = os.fdopen(fd, "wb")
        else:
            fh = os.fdopen(fd, "w", encoding=encoding)
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _new_file_mode(target))
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        if tmp is None or exc.filename in (None, tmp):  # not the caller's own file: name the target
            exc.filename = str(path)
        raise
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    _fsync_dir(folder)


def csv_columns(n: int) -> list[str]:
    """Column names of the common schema for a plant of order ``n``."""
    n = as_order(n)
    idx = range(1, n + 1)
    return (["t"] + [f"x{i}" for i in idx] + [f"xm{i}" for i in idx] + [f"e{i}" for i in idx]
            + [f"theta_x{i}" for i in idx] + ["theta_r", "u"])


def result_table(result) -> np.ndarray:
    """The samples of ``result`` as one array whose columns follow :func:`csv_columns`."""
    return np.column_stack([result.t, result.x, result.xm, result.e, result.theta, result.u])


def write_csv(result, path) -> Path:
    """Write ``result`` to ``path`` and return the path.

    Raises ``OSError`` (with the path in its message) when the file cannot be written;
    the file is replaced only once it is complete (see :func:`atomic_output`),
    so on any failure a previous file at ``path`` is left untouched.
    """
    path = Path(path)
    table = result_table(result)
    header = ",".join(csv_columns(result.n))
    with atomic_output(path, "w") as fh:
        np.savetxt(fh, table, fmt="%.17g", delimiter=",", header=header, comments="")
    return path
