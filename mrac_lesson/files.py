"""Files written whole or not at all: the one place the package writes an output file.

Every output of the package (the CSV, the figures, a student's copy of the
notebooks, the reading copy, the browser tests' latency tables) goes through
:func:`atomic_output`. Where whole-or-nothing makes sense, a regular file or a
path that does not exist yet, the data go to a hidden temporary file in the
target's folder and are renamed over the target only once they are complete: a
failed or interrupted write (full disk, file-size limit, Ctrl-C) leaves the
previous file at that path untouched, and two writers of the same path leave one
complete file, the one renamed last. Anything else at the path (a named pipe, a
terminal, a device such as ``/dev/null`` or ``/dev/full``, ``/dev/stdout``) is
written directly, as ``open`` would, never replaced by a file, and a write that
fails there (``/dev/full``: no space) raises. ``-`` is standard output.

This module needs only the standard library, so that copying the notebooks
(:mod:`mrac_lesson.classroom`) imports no numeric code.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["atomic_output", "write_atomically", "new_file_mode", "fsync_dir", "STDOUT"]

#: The path that means standard output, as in most command-line tools.
STDOUT = "-"


def new_file_mode(target: Path | None = None) -> int:
    """The permission bits ``open(target, 'w')`` would leave: the old file's, or ``0666`` less the umask."""
    if target is not None:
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


def fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (POSIX); best effort."""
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
def atomic_output(path, mode: str = "w", encoding: str | None = "utf-8", *, follow_symlinks: bool = True,
                  permissions: int | None = None):
    """Open a file that replaces ``path`` only when the ``with`` block completes.

    Parameters
    ----------
    path : str or Path
        The target.
    mode : {'w', 'wb'}
        Text (in ``encoding``) or binary.
    follow_symlinks : bool
        True (as ``open`` does): a symlink at ``path`` is followed and its target replaced. False: the
        link itself is replaced by a file (a student's copy never writes outside its folder).
    permissions : int, optional
        The new file's permission bits; by default those ``open(path, "w")`` would leave (the replaced
        file's, else ``0666`` less the umask).

    Notes
    -----
    On success the data are flushed, synced to disk and renamed over the target in one step. On any
    exception, ``KeyboardInterrupt`` included, the temporary file is removed, the target is left as it
    was and the exception propagates; an ``OSError`` carries ``path`` as its ``filename``. A
    write-protected file at ``path`` is refused, as ``open`` would refuse it. Usable for any output::

        with atomic_output(png_path, "wb") as fh:
            fig.savefig(fh, format="png")
    """
    if mode not in ("w", "wt", "wb"):
        raise ValueError(f"atomic_output: mode must be 'w' or 'wb', not {mode!r}")
    if str(path) in (STDOUT, "/dev/stdout"):  # the stream itself: reopening it may be refused to another user
        yield from _to_stdout(mode)
        return
    path = Path(path)
    if follow_symlinks and _is_special(path):
        yield from _directly(path, mode, encoding)
        return
    target = Path(os.path.realpath(path)) if follow_symlinks and path.is_symlink() else path
    if target.is_dir() and not target.is_symlink():
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    if follow_symlinks and os.path.lexists(target) and not os.access(target, os.W_OK):
        # open(path, "w") would refuse a write-protected file; so does the rename
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
    folder = target.parent
    bits = new_file_mode(target if follow_symlinks else None) if permissions is None else permissions
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
        fh = os.fdopen(fd, "wb") if "b" in mode else os.fdopen(fd, "w", encoding=encoding, newline="")
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, bits)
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
    fsync_dir(folder)


def _is_special(path: Path) -> bool:
    """True when something other than a regular file or a folder sits at ``path`` (links followed)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _to_stdout(mode: str):
    import sys

    stream = sys.stdout.buffer if "b" in mode else sys.stdout
    yield stream
    stream.flush()


def _directly(path: Path, mode: str, encoding):
    """Write to a pipe, a terminal or a device as it is; a failed write or flush raises, naming ``path``."""
    try:
        fh = open(path, "wb") if "b" in mode else open(path, "w", encoding=encoding, newline="")
        with fh:
            yield fh
            fh.flush()
    except OSError as exc:
        exc.filename = str(path)
        raise


def write_atomically(path, data, **options) -> Path:
    """Write ``data`` (``bytes`` or ``str``, UTF-8) to ``path`` through :func:`atomic_output`; return the path."""
    binary = isinstance(data, (bytes, bytearray))
    with atomic_output(path, "wb" if binary else "w", **options) as fh:
        fh.write(data)
    return Path(path)
