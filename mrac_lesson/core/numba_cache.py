"""Where numba keeps the package's compiled kernels, decided before the kernels are decorated.

The kernels of :mod:`mrac_lesson.dynamics` are compiled with ``cache=True``.
numba chooses the cache folder when a function is *decorated* (at import of
``dynamics``), from ``numba.core.config.CACHE_DIR``, and raises ``RuntimeError:
cannot cache function ...: no locator available`` when no folder is writable.
That is the normal state of a read-only install (a shared classroom JupyterHub:
site-packages owned by root), so this module decides, once, when ``dynamics``
first reads :data:`CACHE` (before it decorates; importing this module alone
imports nothing and touches no folder).

**The root.** The first usable one of:

1. ``NUMBA_CACHE_DIR``, when set and writable;
2. the package's ``__pycache__`` (numba's own default), when writable;
3. ``$XDG_CACHE_HOME/mrac_lesson/numba`` (or ``~/.cache/mrac_lesson/numba``);
4. ``<tempdir>/mrac_lesson-numba-<uid>`` (created with mode 0700 and used only if it is
   a real folder owned by the user, never another user's: numba's cache files are
   pickles, and loading one runs code).

None usable: :data:`CACHE` is ``False``, the kernels are compiled uncached, and one
``RuntimeWarning`` says so. A ``NUMBA_CACHE_DIR`` that is set but not writable is
named in a warning.

**The key.** The kernels are cached in ``<root>/mrac_lesson-<key>``, where the key
is a digest of ``dynamics.py`` (the kernels' source, the records they take
included) and of the versions of numba, numpy and Python (:func:`kernel_key`).
numba's own index holds pickled argument types; an index written by another
version of the source can name a record that no longer exists, and numba
unpickles it before it checks the source's stamp (``AttributeError: Can't get
attribute 'BatchOutputs'``). Under the key, an upgraded install, or an edited
checkout, never reads an index another version wrote.

**The shared cache.** An admin compiles the kernels once, ``mrac-lesson warm-cache``
(:mod:`mrac_lesson.classroom.warm_cache`), into ``<shared>/mrac_lesson-<key>``,
where ``<shared>`` is ``$MRAC_LESSON_SHARED_CACHE`` or, by default,
:func:`default_shared_root` (``<sys.prefix>/share/mrac_lesson/numba-cache``, beside
the install). numba cannot cache into a folder it cannot write, so a student's
process copies the shared kernels, once, into a folder of its own root,
``<root>/mrac_lesson-<key>-<generation>`` (the generation is a digest of the
admin's manifest, so a new warm-cache run gives a new folder and nothing is ever
overwritten in place), and numba loads them from there: the first simulation
compiles nothing. The copy is made in a hidden temporary folder and renamed into
place whole; it is used only when the shared folder, its manifest and every file
are owned by root, by the user or by the owner of the package and writable by no
one else, and each file's SHA-256 is the manifest's. Anything else (no shared
cache, another key, a file that does not match) is skipped silently and the
kernels are compiled into ``<root>/mrac_lesson-<key>`` as without a shared cache.
``MRAC_LESSON_SHARED_CACHE=`` (empty) turns the shared cache off.

The folder goes to ``numba.core.config.CACHE_DIR`` (which numba reads when it
decorates), never into the environment: child processes make their own choice.
It applies to every function numba caches in the process.

The compiled kernels use it as ``@njit(cache=numba_cache.CACHE)``.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import shutil
import stat
import sys
import tempfile
import time
import warnings
from typing import NamedTuple, Optional

__all__ = ["CACHE", "CACHE_DIR", "KEY", "SHARED_FROM", "Choice", "choose", "decide", "is_writable_dir", "kernel_key",
           "cache_key", "default_shared_root", "shared_root", "leaf_name", "MANIFEST_NAME", "SHARED_ENV"]

PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
#: The kernels' source: the key is a digest of it.
KERNEL_SOURCE = os.path.join(PACKAGE_DIR, "dynamics.py")
#: The environment variable naming the admin's shared cache (empty: none).
SHARED_ENV = "MRAC_LESSON_SHARED_CACHE"
#: The manifest ``mrac-lesson warm-cache`` writes last in ``<shared>/mrac_lesson-<key>``.
MANIFEST_NAME = ".mrac-lesson-warm.json"
MANIFEST_FORMAT = 1
_PREFIX = "mrac_lesson-"
#: A folder of cached kernels: ``mrac_lesson-<key>``, or ``mrac_lesson-<key>-<generation>`` when copied.
_KEYED = re.compile(r"^mrac_lesson-[0-9a-f]{16}(?:-[0-9a-f]{8})?$")
#: What a shared cache may hold: numba's index and data files.
_CACHE_FILE = re.compile(r"^[\w.\-]+\.(?:nbi|nbc)$")
#: A copy left half-made (a killed process) is removed after this many seconds.
_STALE_COPY_SECONDS = 3600


class Choice(NamedTuple):
    """The outcome of :func:`choose`."""

    #: the ``cache=`` argument of the package's ``njit`` decorators
    cache: bool
    #: the folder to put in ``numba.core.config.CACHE_DIR``, or ``None`` to leave numba's setting alone
    set_dir: Optional[str]
    #: where the kernels will be cached (for messages), ``None`` when uncached
    location: Optional[str]
    #: the one warning to emit, or ``None``
    warning: Optional[str]
    #: the shared cache the kernels were copied from (``mrac-lesson warm-cache``), or ``None``
    shared: Optional[str] = None


def cache_key(source: bytes, numba_version: str, numpy_version: str, python_version: str) -> str:
    """16 hex digits naming one version of the kernels: their source and the versions that compile them."""
    digest = hashlib.sha256(b"mrac_lesson kernels\0")
    for part in (source, numba_version.encode(), numpy_version.encode(), python_version.encode()):
        digest.update(len(part).to_bytes(8, "little") + part)
    return digest.hexdigest()[:16]


def _version_of(module_name: str) -> str:
    module = sys.modules.get(module_name)
    if module is None:
        try:
            module = __import__(module_name)
        except ImportError:
            return "none"
    return str(getattr(module, "__version__", "unknown"))


def python_version() -> str:
    """The interpreter as the key sees it: implementation, version and ABI flags."""
    return (f"{platform.python_implementation()} {'.'.join(map(str, sys.version_info[:3]))}"
            f"{getattr(sys, 'abiflags', '')}")


def kernel_key(source_path: str = KERNEL_SOURCE) -> str:
    """The key of the kernels this process compiles: :func:`cache_key` of ``dynamics.py``, numba, numpy, Python."""
    try:
        with open(source_path, "rb") as fh:
            source = fh.read()
    except OSError:  # no source file (a zipped install): the versions alone
        source = b""
    return cache_key(source, _version_of("numba"), _version_of("numpy"), python_version())


def leaf_name(key: str, generation: Optional[str] = None) -> str:
    """``mrac_lesson-<key>``, or ``mrac_lesson-<key>-<generation>`` for a copy of a shared cache."""
    return _PREFIX + key + ("" if generation is None else "-" + generation)


def default_shared_root(prefix: Optional[str] = None) -> str:
    """Where ``mrac-lesson warm-cache`` puts the shared kernels by default: ``<prefix>/share/mrac_lesson/numba-cache``."""
    return os.path.join(sys.prefix if prefix is None else prefix, "share", "mrac_lesson", "numba-cache")


def shared_root(environ=None) -> Optional[str]:
    """The admin's shared cache: ``$MRAC_LESSON_SHARED_CACHE`` (empty: none), else :func:`default_shared_root`."""
    environ = os.environ if environ is None else environ
    value = environ.get(SHARED_ENV)
    if value is None:
        return default_shared_root()
    value = value.strip()
    return os.path.abspath(os.path.expanduser(value)) if value else None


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


# The shared cache -------------------------------------------------------------------------------------------------

def _trusted_owners(package_dir: str) -> set:
    owners = {0}
    if hasattr(os, "getuid"):
        owners.add(os.getuid())
    try:
        owners.add(os.stat(package_dir).st_uid)
    except OSError:
        pass
    return owners


def _trusted(st, owners, kind) -> bool:
    """A folder or regular file (``kind``: ``stat.S_ISDIR``/``S_ISREG``), not a link, owned by a trusted user and
    writable by no one else."""
    if not kind(st.st_mode):
        return False
    if not hasattr(os, "getuid"):
        return True
    return st.st_uid in owners and not st.st_mode & 0o022


def _shared_manifest(src: str, key: str, owners) -> Optional[tuple[str, dict]]:
    """``(generation, {relative path: sha256})`` of the shared folder ``src``, or None when it cannot be trusted."""
    try:
        for folder in (os.path.dirname(src), src):
            if not _trusted(os.lstat(folder), owners, stat.S_ISDIR):
                return None
        path = os.path.join(src, MANIFEST_NAME)
        if not _trusted(os.lstat(path), owners, stat.S_ISREG):
            return None
        with open(path, "rb") as fh:
            raw = fh.read(1 << 20)
        manifest = json.loads(raw.decode("utf-8"))
    except (OSError, ValueError):
        return None
    files = manifest.get("files") if isinstance(manifest, dict) else None
    if manifest.get("format") != MANIFEST_FORMAT or manifest.get("key") != key or not isinstance(files, dict) \
            or not files or not all(isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
        return None
    return hashlib.sha256(raw).hexdigest()[:8], files


def _safe_parts(rel: str) -> Optional[list]:
    parts = rel.split("/")
    if len(parts) > 2 or any(p in ("", ".", "..") for p in parts) or not _CACHE_FILE.match(parts[-1]):
        return None
    return parts


def _copy_shared(src: str, files: dict, owners, tmp: str) -> bool:
    """Copy the manifest's files from ``src`` into ``tmp``, each checked; False at the first that does not match."""
    for rel, digest in sorted(files.items()):
        parts = _safe_parts(rel)
        if parts is None:
            return False
        source = os.path.join(src, *parts)
        if len(parts) == 2 and not _trusted(os.lstat(os.path.join(src, parts[0])), owners, stat.S_ISDIR):
            return False
        if not _trusted(os.lstat(source), owners, stat.S_ISREG):
            return False
        with open(source, "rb") as fh:
            data = fh.read()
        if hashlib.sha256(data).hexdigest() != digest:
            return False
        target = os.path.join(tmp, *parts)
        os.makedirs(os.path.dirname(target), mode=0o700, exist_ok=True)
        with open(target, "xb") as out:
            out.write(data)
    return True


def _prune(root: str, key: str, keep: str) -> None:
    """Remove this key's other folders in ``root`` (an older copy, the kernels compiled before the shared cache
    was there) and copies left half-made; best effort (a process still using one recreates what it writes)."""
    now = time.time()
    try:
        names = os.listdir(root)
    except OSError:
        return
    for name in names:
        path = os.path.join(root, name)
        same_key = name == leaf_name(key) or (_KEYED.match(name) and name.startswith(leaf_name(key) + "-"))
        half_made = name.startswith("." + _PREFIX)
        if name == keep or not (same_key or half_made):
            continue
        try:
            st = os.lstat(path)
            if not stat.S_ISDIR(st.st_mode) or (half_made and now - st.st_mtime < _STALE_COPY_SECONDS):
                continue
        except OSError:
            continue
        shutil.rmtree(path, ignore_errors=True)


def _from_shared(root: str, key: str, shared: Optional[str], package_dir: str) -> Optional[tuple[str, str]]:
    """``(folder, shared folder)``: the copy of the admin's kernels in ``root`` (made now if missing), or None."""
    if shared is None:
        return None
    src = os.path.join(shared, leaf_name(key))
    own = os.path.join(root, leaf_name(key))
    try:
        if os.path.exists(own) and os.path.samefile(src, own):  # the admin's own run (warm-cache)
            return None
    except OSError:
        return None
    owners = _trusted_owners(package_dir)
    found = _shared_manifest(src, key, owners)
    if found is None:
        return None
    generation, files = found
    target = os.path.join(root, leaf_name(key, generation))
    try:
        st = os.lstat(target)
        if stat.S_ISDIR(st.st_mode) and (not hasattr(os, "getuid") or st.st_uid == os.getuid()):
            return target, src
        return None  # something else at that name: not ours to use
    except FileNotFoundError:
        pass
    except OSError:
        return None
    tmp = None
    try:
        tmp = tempfile.mkdtemp(prefix="." + leaf_name(key, generation) + ".", dir=root)
        if not _copy_shared(src, files, owners, tmp):
            return None
        try:
            os.rename(tmp, target)
            tmp = None
        except OSError:  # another process of this user renamed its copy first
            if not os.path.isdir(target):
                return None
    except OSError:
        return None
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    _prune(root, key, os.path.basename(target))
    return target, src


# The decision -----------------------------------------------------------------------------------------------------

_DEFAULT = object()


def choose(environ=None, configured: Optional[str] = None, package_dir: str = PACKAGE_DIR,
           tempdir: Optional[str] = None, key: Optional[str] = None, shared=_DEFAULT) -> Choice:
    """Decide where numba caches the kernels (see the module docstring); changes nothing but folders.

    ``configured`` is numba's current cache folder (``NUMBA_CACHE_DIR`` from ``environ`` when not given);
    ``tempdir`` defaults to :func:`tempfile.gettempdir`, ``key`` to :func:`kernel_key`, ``shared`` (the
    admin's shared cache, ``None`` for none) to :func:`shared_root` of ``environ``.
    """
    environ = os.environ if environ is None else environ
    if configured is None:
        configured = environ.get("NUMBA_CACHE_DIR", "")
    key = kernel_key() if key is None else key
    shared = shared_root(environ) if shared is _DEFAULT else shared
    leaf = leaf_name(key)
    root = base = None
    tried = []
    if configured:
        # a folder of ours given by a parent process (its kernels' folder): the root is the folder it is in
        base = os.path.dirname(os.path.normpath(configured)) if _KEYED.match(
            os.path.basename(os.path.normpath(configured))) else configured
        if is_writable_dir(os.path.join(base, leaf)):
            root = base
    if root is None:
        in_tree = os.path.join(package_dir, "__pycache__")
        tried.append(in_tree)
        if is_writable_dir(os.path.join(in_tree, leaf)):
            root = in_tree
    if root is None:
        user = _user_cache_dir(environ)
        if user is not None:
            tried.append(user)
            if is_writable_dir(os.path.join(user, leaf), 0o700):
                root = user
    if root is None:
        candidate, temp = _temp_cache_dir(tempdir)
        tried.append(candidate)
        if temp is not None and is_writable_dir(os.path.join(temp, leaf), 0o700):
            root = temp
    if root is not None:
        warning = None
        if configured and root != base:
            warning = (f"mrac_lesson: NUMBA_CACHE_DIR={configured!r} is not writable; "
                       f"the compiled kernels are cached in {root!r} instead")
        copied = _from_shared(root, key, shared, package_dir)
        location, source = copied if copied is not None else (os.path.join(root, leaf), None)
        return Choice(True, location, location, warning, source)
    if configured:
        tried.insert(0, configured)
        head = f"mrac_lesson: NUMBA_CACHE_DIR={configured!r} is not writable and neither is any fallback"
    else:
        head = "mrac_lesson: no writable folder for numba's cache"
    warning = (f"{head} (tried {', '.join(map(repr, tried))}); the compiled kernels will not be cached, "
               "so every new Python process compiles them again (about 5 s). "
               "Set NUMBA_CACHE_DIR to a writable folder to avoid this.")
    return Choice(False, None, None, warning)


def _configure(key: str) -> Choice:
    # numba reads CACHE_DIR when it decorates a function (``dynamics``, right after this); importing its config
    # here costs nothing, since ``dynamics`` imports numba anyway. The environment is left alone: a child
    # process decides for itself, and changing a NUMBA_ variable would make numba's next compile re-read the whole
    # environment and undo settings made in numba.config.
    import numba.core.config as config

    choice = choose(configured=getattr(config, "CACHE_DIR", "") or "", key=key)
    if choice.set_dir is not None:
        config.CACHE_DIR = choice.set_dir
    if choice.warning is not None:
        warnings.warn(choice.warning, RuntimeWarning, stacklevel=2)
    return choice


_DECIDED: dict = {}


def decide() -> Choice:
    """The choice of this process, made once (on the first read of :data:`CACHE`, by ``dynamics`` before it
    decorates its kernels) and applied to numba's config."""
    if not _DECIDED:
        key = kernel_key()
        _DECIDED.update(key=key, choice=_configure(key))
    return _DECIDED["choice"]


def __getattr__(name):
    # CACHE, CACHE_DIR, KEY and SHARED_FROM are decided on first use, so that the constants and functions of this
    # module can be used (mrac-lesson warm-cache, hub-config) without importing numba or touching a folder.
    if name in _DECIDED_NAMES:
        choice = decide()
        return {"CACHE": choice.cache, "CACHE_DIR": choice.location, "SHARED_FROM": choice.shared,
                "KEY": _DECIDED["key"]}[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Decided on first use (:func:`decide`): ``CACHE``, the ``cache=`` argument of the package's ``@njit`` kernels
#: (False when no folder is writable); ``CACHE_DIR``, the folder they are cached in (``None`` when uncached);
#: ``KEY``, the key of this process's kernels (:func:`kernel_key`); ``SHARED_FROM``, the admin's shared cache
#: they were copied from (``mrac-lesson warm-cache``), or ``None``.
_DECIDED_NAMES = ("CACHE", "CACHE_DIR", "KEY", "SHARED_FROM")
