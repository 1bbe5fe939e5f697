"""A student's own copy of the notebook suite: ``mrac-lesson notebooks DEST``.

On a shared install (a classroom JupyterHub) the package sits, non-editable, in
an environment the students cannot write, and each student works in a copy of
the notebooks of their own (the index, ``00_index``, is where the suite starts).
The wheel carries the suite as ``mrac_lesson/_notebooks`` (``setup.py`` maps the
repository's ``notebooks/`` folder there); in a checkout with an editable install
the repository's ``notebooks/`` is the source. What ships is
:data:`SHIPPED_PATTERNS`: the notebooks with their committed outputs, their
images, the instructor's guide and the app view's ``voila.json``.

A copy is recorded in a manifest, ``DEST/.mrac-lesson-copy.json``: the SHA-256
of every file as it was copied. Copying again

* writes the files that are missing and the files the student never changed
  (their content is still the manifest's) when the suite has a newer version;
* leaves alone the files that are already up to date (no write at all);
* refuses, naming each one, the files the student changed (content differs from
  the manifest) and the files at those paths that the suite did not put there
  (no manifest entry): nothing is written unless ``force=True``.

Every file is written whole or not at all (a temporary file in its folder,
renamed into place), the manifest last; a symlink at a target is replaced by a
file, never followed out of ``DEST``. A ``DEST`` the copy makes is made with mode
0700 (the student's own work: on a shared hub no other account can read or change
it); an existing one keeps its mode. Files are written with the permissions a
new file gets (``0666`` less the umask), also when the installed source is
read-only.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..files import fsync_dir, new_file_mode, write_atomically

__all__ = ["SHIPPED_PATTERNS", "MANIFEST_NAME", "CopyPlan", "CopyRefused", "notebook_source", "shipped_files",
           "plan_copy", "copy_notebooks"]

#: What the suite ships (globs relative to the notebooks folder). ``setup.py`` reads this list for the
#: wheel's package data, so the wheel and the copy command agree. Names starting with "." never ship.
SHIPPED_PATTERNS = ("*.ipynb", "images/*.png", "images/*.tsv", "INSTRUCTOR.md", "voila.json")
#: The manifest written beside the copies (hidden, so JupyterLab's file browser does not show it).
MANIFEST_NAME = ".mrac-lesson-copy.json"
_MANIFEST_FORMAT = 1
_PACKAGE_DIR = Path(__file__).resolve().parents[1]


class CopyRefused(Exception):
    """The copy cannot be made: ``problems`` holds one line per reason (a path and what is wrong).

    ``students_changes`` is True when the only reason is files the student changed (``force`` would copy).
    """

    def __init__(self, problems, students_changes: bool = False):
        self.problems = list(problems)
        self.students_changes = students_changes
        super().__init__("; ".join(self.problems))

    def __reduce__(self):
        return type(self), (self.problems, self.students_changes)


def notebook_source() -> Path:
    """The folder the suite is copied from.

    ``mrac_lesson/_notebooks`` in an installed wheel; in a checkout (editable
    install) the repository's ``notebooks/`` folder next to the package.
    """
    shipped = _PACKAGE_DIR / "_notebooks"
    if shipped.is_dir():
        return shipped
    checkout = _PACKAGE_DIR.parent / "notebooks"
    if checkout.is_dir() and any(checkout.glob("*.ipynb")):
        return checkout
    raise CopyRefused([f"{shipped}: the notebooks are not installed with this copy of mrac_lesson "
                       "(reinstall the package from its wheel)"])


def shipped_files(source: Path | None = None) -> list[str]:
    """The relative paths (POSIX spelling) of the files that ship, sorted."""
    source = notebook_source() if source is None else Path(source)
    found = set()
    for pattern in SHIPPED_PATTERNS:
        for path in source.glob(pattern):
            rel = path.relative_to(source)
            if path.is_file() and not any(part.startswith(".") for part in rel.parts):
                found.add(rel.as_posix())
    return sorted(found)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _read_manifest(dest: Path) -> dict[str, str]:
    """The manifest's ``{relative path: sha256}``; empty when there is none or it cannot be read."""
    try:
        data = json.loads((dest / MANIFEST_NAME).read_text(encoding="utf-8"))
        files = data["files"]
        if isinstance(files, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
            return files
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return {}


@dataclass
class CopyPlan:
    """What copying the suite into ``dest`` would do, file by file (relative paths)."""

    source: Path
    dest: Path
    new: list[str] = field(default_factory=list)        # not in DEST yet
    update: list[str] = field(default_factory=list)     # in DEST as copied before, the suite has changed
    current: list[str] = field(default_factory=list)    # already identical to the suite's
    changed: list[str] = field(default_factory=list)    # the student's: edited since copied, or not ours
    replaced: list[str] = field(default_factory=list)   # of ``changed``, those a forced copy replaced
    hashes: dict[str, str] = field(default_factory=dict)  # the suite's content, by relative path

    @property
    def to_write(self) -> list[str]:
        return self.new + self.update

    def state(self, rel: str) -> str:
        for name in ("new", "update", "current", "changed"):  # "changed" also when replaced
            if rel in getattr(self, name):
                return name
        raise KeyError(rel)


def _check_dest(dest: Path) -> None:
    """Refuse a DEST that is empty, a file, sits under a file, or cannot be written."""
    if not str(dest).strip():
        raise CopyRefused(["DEST is empty: name the folder to copy into, for instance ~/mrac-lesson"])
    if dest.exists() and not dest.is_dir():
        raise CopyRefused([f"{dest}: is a file, not a folder (name a folder to copy the notebooks into)"])
    probe = dest
    while not probe.exists():
        if probe.is_symlink():  # a dangling link
            raise CopyRefused([f"{probe}: is a broken symbolic link"])
        probe = probe.parent
    if not probe.is_dir():
        raise CopyRefused([f"{dest}: cannot be made: {probe} is a file"])
    if not os.access(probe, os.W_OK | os.X_OK):
        raise CopyRefused([f"{dest}: cannot be written ({probe} is not writable for you); "
                           "choose a folder of your own, for instance ~/mrac-lesson"])


def _linked_folder(dest: Path, rel: str) -> Path | None:
    """The first folder between ``dest`` and ``dest / rel`` that is a symbolic link (writing through it would
    put the file outside ``dest``), or None."""
    here = dest
    for part in Path(rel).parts[:-1]:
        here = here / part
        if here.is_symlink():
            return here
    return None


def plan_copy(dest, source=None) -> CopyPlan:
    """Look at ``dest`` and decide, without writing anything, what a copy would do.

    A file whose folder inside ``dest`` is a symbolic link counts as the student's (``changed``): the copy
    never writes through a link out of ``dest``; a forced copy replaces the link (not what it points to)
    by a folder of its own.
    """
    if not str(dest).strip():
        raise CopyRefused(["DEST is empty: name the folder to copy into, for instance ~/mrac-lesson"])
    dest = Path(dest).expanduser()
    source = notebook_source() if source is None else Path(source)
    _check_dest(dest)
    plan = CopyPlan(source=source, dest=dest)
    manifest = _read_manifest(dest) if dest.is_dir() else {}
    for rel in shipped_files(source):
        plan.hashes[rel] = theirs = _sha256(source / rel)
        target = dest / rel
        if _linked_folder(dest, rel) is not None:
            plan.changed.append(rel)
        elif not os.path.lexists(target):
            plan.new.append(rel)
        elif target.is_symlink() or not target.is_file():
            plan.changed.append(rel)
        else:
            ours = _sha256(target)
            if ours == theirs:
                plan.current.append(rel)
            elif manifest.get(rel) == ours:
                plan.update.append(rel)
            else:
                plan.changed.append(rel)
    return plan


def _refusal(dest: Path, rel: str) -> str:
    link = _linked_folder(dest, rel)
    if link is not None:
        return (f"{dest / rel}: its folder {link} is a symbolic link (to {os.readlink(link)}), which the copy does "
                "not follow out of the destination; kept; rerun with --force to replace the link by a folder")
    return (f"{dest / rel}: changed since it was copied (or not copied by mrac-lesson); kept; rerun with --force "
            "to replace it with the suite's")


def _make_private_dest(dest: Path) -> None:
    """Make ``dest`` if it is missing, with mode 0700: a student's own work, which no other account of a shared
    machine may read or change (the folders above it are made as usual). An existing ``dest`` keeps its mode."""
    if dest.is_dir():
        return
    dest.parent.mkdir(parents=True, exist_ok=True)
    try:
        dest.mkdir(mode=0o700)
    except FileExistsError:  # made meanwhile (another copy): its maker chose the mode
        return
    os.chmod(dest, 0o700)  # whatever the umask


def copy_notebooks(dest, *, force: bool = False, source=None) -> CopyPlan:
    """Copy the suite into ``dest`` (made if missing) and record the copy in its manifest.

    Parameters
    ----------
    dest : str or Path
        The student's folder.
    force : bool
        Replace the files the student changed (or that the suite did not put
        there) as well. Without it, such files make the whole copy refused.
    source : Path, optional
        The folder to copy from (default :func:`notebook_source`).

    Returns
    -------
    CopyPlan
        What was done: ``new`` and ``update`` were written (and ``changed`` too
        when ``force``), ``current`` were already up to date.

    Raises
    ------
    CopyRefused
        ``dest`` is a file or cannot be written, or the student changed files
        (one line each, nothing written).
    """
    plan = plan_copy(dest, source)
    if plan.changed and not force:
        raise CopyRefused([_refusal(plan.dest, rel) for rel in plan.changed], students_changes=True)
    dest = plan.dest
    writes = plan.to_write + (plan.changed if force else [])
    mode = new_file_mode()
    try:
        _make_private_dest(dest)
        for rel in sorted(writes):
            target = dest / rel
            link = _linked_folder(dest, rel)
            if link is not None:  # only with force: the link goes, a folder of the copy's own takes its place
                link.unlink()
            target.parent.mkdir(parents=True, exist_ok=True)
            data = (plan.source / rel).read_bytes()
            write_atomically(target, data, follow_symlinks=False, permissions=mode)
        manifest = {"format": _MANIFEST_FORMAT, "package": "mrac-lesson", "version": _version(),
                    "files": {rel: plan.hashes[rel] for rel in sorted(plan.hashes)}}
        # files of an earlier copy that no longer ship stay recorded, so they are still recognised as ours
        for rel, digest in _read_manifest(dest).items():
            manifest["files"].setdefault(rel, digest)
        text = json.dumps(manifest, indent=1, sort_keys=True) + "\n"
        write_atomically(dest / MANIFEST_NAME, text.encode("utf-8"), follow_symlinks=False, permissions=mode)
        fsync_dir(dest)
    except OSError as exc:
        where = exc.filename or dest
        raise CopyRefused([f"{where}: cannot be written ({exc.strerror or exc})"]) from None
    if force:
        plan.replaced = list(plan.changed)
    return plan


def _version() -> str:
    from .. import __version__

    return __version__

