"""The kernels' cache: keyed on the kernels' source and versions, and the admin's shared cache (warm-cache).

:func:`mrac_lesson.core.numba_cache.choose` decides where numba caches the kernels; these tests call it with
folders of their own (``package_dir`` a read-only stand-in for an installed package, ``environ`` without
``NUMBA_CACHE_DIR``), so that nothing here compiles. The command itself (``mrac-lesson warm-cache``) is run
end to end by tests/test_hub.py; here its refusals and its listing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mrac_lesson.classroom import warm_cache
from mrac_lesson.core.numba_cache import MANIFEST_NAME, cache_key, choose, kernel_key, leaf_name

KEY_A, KEY_B = "a" * 16, "b" * 16


@pytest.fixture
def package_dir(tmp_path):
    """A stand-in for an installed package whose ``__pycache__`` cannot be written (a shared install)."""
    pkg = tmp_path / "site-packages" / "mrac_lesson"
    (pkg / "__pycache__").mkdir(parents=True)
    (pkg / "__pycache__" / leaf_name(KEY_A)).write_text("not a folder")  # blocks the in-tree choice for KEY_A
    (pkg / "__pycache__" / leaf_name(KEY_B)).write_text("not a folder")
    return pkg


def _choose(tmp_path, package_dir, key, shared=None):
    environ = {"XDG_CACHE_HOME": str(tmp_path / "home-cache")}
    return choose(environ=environ, configured="", package_dir=str(package_dir), tempdir=str(tmp_path / "tmp"),
                  key=key, shared=shared)


# --- the key (issue 21, item 11) ---------------------------------------------------------------------------------

def test_the_key_changes_with_the_source_and_with_each_version():
    base = cache_key(b"source", "0.60.0", "2.0.0", "CPython 3.11.7")
    others = [cache_key(b"source!", "0.60.0", "2.0.0", "CPython 3.11.7"),
              cache_key(b"source", "0.61.0", "2.0.0", "CPython 3.11.7"),
              cache_key(b"source", "0.60.0", "2.1.0", "CPython 3.11.7"),
              cache_key(b"source", "0.60.0", "2.0.0", "CPython 3.12.1"),
              cache_key(b"sourc", "e0.60.0", "2.0.0", "CPython 3.11.7")]  # the parts are delimited, not joined
    assert len({base, *others}) == len(others) + 1, "each change of source or version should give a new key"
    assert base == cache_key(b"source", "0.60.0", "2.0.0", "CPython 3.11.7"), "the key is a function of its parts"
    assert len(base) == 16 and int(base, 16) >= 0, "16 hex digits"


def test_the_key_follows_the_kernels_source_file(tmp_path):
    source = tmp_path / "dynamics.py"
    source.write_bytes(b"@njit\ndef rhs(z): ...\n")
    before = kernel_key(str(source))
    source.write_bytes(b"@njit\ndef rhs(z, p): ...\n")  # a record renamed, an argument added
    assert kernel_key(str(source)) != before, "an edited kernel source should give another key"


def test_an_index_of_another_version_of_the_kernels_is_never_read(tmp_path, package_dir):
    """The regression of a stale index (``AttributeError: Can't get attribute 'BatchOutputs'``): the kernels of
    two versions of the source are cached in two folders, so the new version never opens the old one's index."""
    old = _choose(tmp_path, package_dir, KEY_A)
    Path(old.location).mkdir(parents=True, exist_ok=True)
    stale = Path(old.location) / "dynamics.closed_loop_rhs-42.py311.nbi"
    stale.write_bytes(b"an index naming a record that no longer exists")
    new = _choose(tmp_path, package_dir, KEY_B)
    assert new.cache and old.cache and new.location != old.location, \
        f"two versions of the kernels should be cached apart: {old.location} and {new.location}"
    assert Path(new.location).name == leaf_name(KEY_B) and not (Path(new.location) / stale.name).exists(), \
        "the new version's folder is named by its key and holds none of the old one's files"


def test_the_processes_kernels_are_cached_under_this_sources_key():
    """In a fresh process: numba's cache folder, as dynamics decorated the kernels, is named by kernel_key()."""
    code = ("import numba.core.config as c; from mrac_lesson.core import dynamics, numba_cache as n; "
            "print(n.KEY, n.kernel_key(), c.CACHE_DIR, n.CACHE_DIR, sep='\\n')")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr
    key, fresh, numba_dir, ours = out.stdout.split("\n")[:4]
    assert key == fresh and numba_dir == ours and Path(ours).name.startswith(leaf_name(key)), \
        f"the kernels should be cached in a folder of key {key}: numba uses {numba_dir}"


# --- the shared cache (issue 22) --------------------------------------------------------------------------------

def _shared_cache(root: Path, key: str, files=None) -> Path:
    """An admin's shared cache of ``key`` as warm-cache leaves it: its files and the manifest, last."""
    folder = root / leaf_name(key)
    folder.mkdir(parents=True)
    for name, data in (files or {"dynamics.rhs-1.py311.nbi": b"index", "dynamics.rhs-1.py311.1.nbc": b"code"}).items():
        (folder / name).write_bytes(data)
    warm_cache.write_manifest(folder, key, ["lesson"])
    os.chmod(root, 0o755)
    return folder


def test_a_students_process_copies_the_shared_kernels_once_checked(tmp_path, package_dir):
    shared = tmp_path / "share" / "numba-cache"
    src = _shared_cache(shared, KEY_A)
    choice = _choose(tmp_path, package_dir, KEY_A, shared=str(shared))
    assert choice.cache and choice.shared == str(src), f"the shared kernels should be used: {choice}"
    copy = Path(choice.location)
    assert copy.name.startswith(leaf_name(KEY_A) + "-") and copy.parent == tmp_path / "home-cache" / "mrac_lesson" \
        / "numba", f"a copy in the student's own cache, named by key and generation: {copy}"
    assert (copy / "dynamics.rhs-1.py311.nbi").read_bytes() == b"index", "the files are the admin's"
    again = _choose(tmp_path, package_dir, KEY_A, shared=str(shared))
    assert again.location == choice.location, "a second process uses the same copy"
    assert _choose(tmp_path, package_dir, KEY_B, shared=str(shared)).shared is None, \
        "a shared cache of another key is not used"


@pytest.mark.parametrize("spoil", ["changed file", "writable by others", "no manifest", "another key"])
def test_a_shared_cache_that_cannot_be_trusted_is_skipped(tmp_path, package_dir, spoil):
    shared = tmp_path / "share" / "numba-cache"
    src = _shared_cache(shared, KEY_A)
    index = src / "dynamics.rhs-1.py311.nbi"
    if spoil == "changed file":
        os.chmod(index, 0o644)
        index.write_bytes(b"another index")
    elif spoil == "writable by others":
        os.chmod(index, 0o666)
    elif spoil == "no manifest":
        (src / MANIFEST_NAME).unlink()
    else:
        manifest = json.loads((src / MANIFEST_NAME).read_text())
        (src / MANIFEST_NAME).write_text(json.dumps(dict(manifest, key=KEY_B)))
    choice = _choose(tmp_path, package_dir, KEY_A, shared=str(shared))
    assert choice.cache and choice.shared is None and Path(choice.location).name == leaf_name(KEY_A), \
        f"{spoil}: the kernels should be compiled into the student's own keyed folder instead: {choice}"


def test_the_manifest_names_every_cache_file_and_the_folder_is_read_only_for_others(tmp_path):
    folder = _shared_cache(tmp_path / "cache", KEY_A)
    manifest = json.loads((folder / MANIFEST_NAME).read_text())
    assert manifest["key"] == KEY_A and sorted(manifest["files"]) == ["dynamics.rhs-1.py311.1.nbc",
                                                                      "dynamics.rhs-1.py311.nbi"]
    for path in (folder, *folder.iterdir()):
        assert not path.stat().st_mode & 0o022, f"{path} should be writable by its owner only"


# --- the command ------------------------------------------------------------------------------------------------

def test_warm_cache_lists_its_runs_and_refuses_an_unknown_one(capsys):
    assert warm_cache.main(["--list"]) == 0
    listed = capsys.readouterr().out
    names = [run[0] for run in warm_cache.RUNS]
    assert all(name in listed for name in names) and "nussbaum-tracking" in names, listed
    assert warm_cache.main(["--only", "no-such-run"]) == 2
    err = capsys.readouterr().err
    assert "no-such-run" in err and names[0] in err, f"the refusal should name the run and the known ones: {err}"


def test_the_classroom_commands_import_no_numeric_code():
    code = ("import sys; from mrac_lesson.classroom import warm_cache, hub_config; from mrac_lesson.core import "
            "numba_cache; print(sorted(m for m in ('numpy', 'numba', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "[]", f"{out.stdout} {out.stderr}"
