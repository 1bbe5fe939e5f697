"""Where numba keeps the package's compiled kernels, decided before numba is imported.

The kernels of :mod:`mrac_lesson.dynamics` are compiled with ``cache=True``.
numba chooses the cache folder when a function is *decorated* (at import of
``dynamics``) and raises ``RuntimeError: cannot cache function ...: no locator
available`` when none of its candidates is writable: ``NUMBA_CACHE_DIR``, the
package's own ``__pycache__`` and ``~/.cache/numba``. That is the normal state
of a read-only install (a shared classroom JupyterHub: site-packages owned by
root, no writable home), so this module, imported once before numba, decides:

1. ``NUMBA_CACHE_DIR`` set and writable: kept.
2. the package's ``__pycache__`` writable (numba's default): nothing changes.
3. otherwise the first writable one of ``$XDG_CACHE_HOME/mrac_lesson/numba``
   (or ``~/.cache/mrac_lesson/numba``) and ``<tempdir>/mrac_lesson-numba-<uid>``
   (created with mode 0700 and used only if it is a real folder owned by the
   user, never another user's) becomes ``NUMBA_CACHE_DIR``;
4. none writable: :data:`CACHE` is ``False``, the kernels are compiled
   uncached, and one ``RuntimeWarning`` says so.

A ``NUMBA_CACHE_DIR`` that is set but not writable is reported in a warning
that names it. When numba was imported before this module, the folder is set
in ``numba.core.config.CACHE_DIR`` (which numba reads when it decorates)
instead of in the environment (which numba read at its import).

The compiled kernels use it as ``@njit(cache=numba_cache.CACHE)``.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
import warnings
from typing import NamedTuple, Optional

__all__ = ["CACHE", "CACHE_DIR", "Choice", "choose", "is_writable_dir"]

PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
_NUMBA_CONFIG = "numba.core.config"


class Choice(NamedTuple):
    """The outcome of :func:`choose`."""

    #: the ``cache=`` argument of the package's ``njit`` decorators
    cache: bool
    #: the folder to put in ``NUMBA_CACHE_DIR``, or ``None`` to leave numba's setting alone
    set_dir: Optional[str]
    #: where the kernels will be cached (for messages), ``None`` when uncached
    location: Optional[str]
    #: the one warning to emit, or ``None``
    warning: Optional[str]


def is_writable_dir(path: str, mode: int = 0o777) -> bool:
    """True when ``path`` is, or can be created (with ``mode``) as, a folder this process can create files in.

    The same test as numba's ``_CacheLocator.ensure_cache_path``.
    """
    try:
        os.makedirs(path, mode=mode, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except (OSError, ValueError):
        return False
    return True


def _user_cache_dir(environ) -> Optional[str]:
    xdg = environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):
        return os.path.join(xdg, "mrac_lesson", "numba")
    home = os.path.expanduser("~")
    if home == "~" or not os.path.isabs(home):
        return None
    return os.path.join(home, ".cache", "mrac_lesson", "numba")


def _user_tag() -> str:
    if hasattr(os, "getuid"):
        return str(os.getuid())
    try:
        import getpass

        name = getpass.getuser()
    except Exception:  # noqa: BLE001 - no user name at all: a shared name is still private to the temp dir
        name = "user"
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def _temp_cache_dir(tempdir: Optional[str]) -> tuple[str, Optional[str]]:
    """``(candidate, folder)``: ``<tempdir>/mrac_lesson-numba-<uid>``, and the same path once it is
    created (mode 0700) and verified, or ``None`` when it is absent, not ours or unusable.

    The folder is shared by all of the user's processes, so it must not be one
    another user planted there: numba's cache files are pickles, loading them
    runs code.
    """
    name = f"mrac_lesson-numba-{_user_tag()}"
    try:
        base = tempdir if tempdir is not None else tempfile.gettempdir()
    except OSError:  # no usable temporary folder at all
        return os.path.join("<tempdir>", name), None
    path = os.path.join(base, name)
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    except OSError:
        return path, None
    try:
        st = os.lstat(path)
    except OSError:
        return path, None
    if not stat.S_ISDIR(st.st_mode):  # a file or a symlink (possibly to someone else's folder)
        return path, None
    if hasattr(os, "getuid"):
        if st.st_uid != os.getuid():
            return path, None
        if st.st_mode & 0o077:
            try:
                os.chmod(path, 0o700)
            except OSError:
                return path, None
    return path, path


def choose(environ=None, configured: Optional[str] = None, package_dir: str = PACKAGE_DIR,
           tempdir: Optional[str] = None) -> Choice:
    """Decide where numba caches the kernels (see the module docstring); changes nothing but folders.

    ``configured`` is numba's current cache folder (``NUMBA_CACHE_DIR`` from
    ``environ`` when not given); ``tempdir`` defaults to
    :func:`tempfile.gettempdir`.
    """
    environ = os.environ if environ is None else environ
    if configured is None:
        configured = environ.get("NUMBA_CACHE_DIR", "")
    if configured and is_writable_dir(configured):
        return Choice(True, None, configured, None)
    in_tree = os.path.join(package_dir, "__pycache__")
    tried = [in_tree]
    if is_writable_dir(in_tree):
        # numba's own next candidate after an unusable NUMBA_CACHE_DIR: no change needed
        found, set_dir = in_tree, None
    else:
        found = set_dir = None
        user = _user_cache_dir(environ)
        if user is not None:
            tried.append(user)
            if is_writable_dir(user, 0o700):
                found = set_dir = user
        if found is None:
            candidate, temp = _temp_cache_dir(tempdir)
            tried.append(candidate)
            if temp is not None and is_writable_dir(temp, 0o700):
                found = set_dir = temp
    if found is not None:
        warning = None
        if configured:
            warning = (f"mrac_lesson: NUMBA_CACHE_DIR={configured!r} is not writable; "
                       f"the compiled kernels are cached in {found!r} instead")
        return Choice(True, set_dir, found, warning)
    if configured:
        tried.insert(0, configured)
        head = f"mrac_lesson: NUMBA_CACHE_DIR={configured!r} is not writable and neither is any fallback"
    else:
        head = "mrac_lesson: no writable folder for numba's cache"
    warning = (f"{head} (tried {', '.join(map(repr, tried))}); the compiled kernels will not be cached, "
               "so every new Python process compiles them again (about 10 s). "
               "Set NUMBA_CACHE_DIR to a writable folder to avoid this.")
    return Choice(False, None, None, warning)


def _configure() -> Choice:
    config = sys.modules.get(_NUMBA_CONFIG)
    if config is None:
        choice = choose()
        if choice.set_dir is not None:
            os.environ["NUMBA_CACHE_DIR"] = choice.set_dir  # numba reads it when it is imported
    else:
        # numba is already imported: it read NUMBA_CACHE_DIR then, and reads config.CACHE_DIR when
        # it decorates. The environment is left alone: changing a NUMBA_ variable would make numba's
        # next compile re-read the whole environment and undo settings made in numba.config.
        choice = choose(configured=getattr(config, "CACHE_DIR", "") or "")
        if choice.set_dir is not None:
            config.CACHE_DIR = choice.set_dir
    if choice.warning is not None:
        warnings.warn(choice.warning, RuntimeWarning, stacklevel=2)
    return choice


_CHOICE = _configure()

#: ``cache=`` argument for the package's ``@njit`` kernels: False when no folder is writable
CACHE: bool = _CHOICE.cache
#: the folder the kernels are cached in (``None`` when :data:`CACHE` is False)
CACHE_DIR: Optional[str] = _CHOICE.location
