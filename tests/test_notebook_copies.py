"""``mrac-lesson notebooks DEST``: a student's own copy of the suite (:mod:`mrac_lesson.classroom.notebook_copies`).

In-process tests of the command and the module, against a small stand-in
suite (three files) and against the repository's notebooks (the editable
install's source). The wheel and the shared install are tested end to end in
``test_shared_install.py``.
"""

from __future__ import annotations

import ast
import json
import os
import stat
from pathlib import Path

import pytest

from mrac_lesson import notebook_copies
from mrac_lesson.cli import EXIT_BAD_INPUT, EXIT_OK, EXIT_REFUSED, build_parser, main
from mrac_lesson.classroom.notebook_copies import MANIFEST_NAME, CopyRefused, copy_notebooks, plan_copy, shipped_files

ROOT = Path(__file__).resolve().parents[1]


def run(argv, capsys):
    """(exit status, stdout, stderr) of ``main(argv)``, whether it returns or raises SystemExit."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def suite(tmp_path, monkeypatch):
    """A stand-in suite: two notebooks, an image, a file that must not ship; the command copies from it."""
    src = tmp_path / "suite"
    (src / "images").mkdir(parents=True)
    (src / "00_index.ipynb").write_text('{"cells": [], "note": "index"}\n')
    (src / "08_explorer.ipynb").write_text('{"cells": [], "note": "explorer"}\n')
    (src / "images" / "explorer_app.png").write_bytes(b"\x89PNG fake")
    (src / "notes.txt").write_text("not shipped")
    (src / ".hidden.ipynb").write_text("{}")
    os.chmod(src / "00_index.ipynb", 0o444)  # an installed, read-only source
    monkeypatch.setattr(notebook_copies, "notebook_source", lambda: src)
    return src


SUITE_FILES = ["00_index.ipynb", "08_explorer.ipynb", "images/explorer_app.png"]


def test_help_of_the_command_and_of_the_main_command(capsys):
    code, out, _ = run(["notebooks", "--help"], capsys)
    assert code == EXIT_OK
    text = " ".join(out.split())
    assert "DEST" in text and "--force" in text and "--list" in text and "Exit status" in text
    code, out, _ = run(["--help"], capsys)
    assert code == EXIT_OK
    assert "notebooks DEST" in " ".join(out.split()), "the main --help should point to the notebooks command"
    # the simulation's own flags are untouched by the new command
    assert vars(build_parser().parse_args([])).keys() == {"csv", "plots", "no_plots"}


def test_copy_writes_every_shipped_file_and_a_manifest(suite, tmp_path, capsys):
    dest = tmp_path / "student" / "mrac-lesson"  # made, parents too
    code, out, err = run(["notebooks", str(dest)], capsys)
    assert code == EXIT_OK, err
    assert "3 new, 0 updated, 0 already up to date" in out
    assert f"jupyter lab {dest.resolve() / '00_index.ipynb'}" in out and "voila 08_explorer.ipynb" in out
    copied = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file())
    assert copied == sorted(SUITE_FILES + [MANIFEST_NAME])
    for rel in SUITE_FILES:
        assert (dest / rel).read_bytes() == (suite / rel).read_bytes()
    # the student can edit the copy of a read-only source file
    assert stat.S_IMODE((dest / "00_index.ipynb").stat().st_mode) & stat.S_IWUSR
    manifest = json.loads((dest / MANIFEST_NAME).read_text())
    assert sorted(manifest["files"]) == SUITE_FILES
    assert not list(dest.rglob("*.tmp"))


def test_recopy_is_idempotent(suite, tmp_path, capsys):
    dest = tmp_path / "s"
    assert run(["notebooks", str(dest)], capsys)[0] == EXIT_OK
    before = {p: p.stat().st_mtime_ns for p in dest.rglob("*") if p.name != MANIFEST_NAME}
    code, out, _ = run(["notebooks", str(dest)], capsys)
    assert code == EXIT_OK
    assert "0 new, 0 updated, 3 already up to date" in out
    assert {p: p.stat().st_mtime_ns for p in dest.rglob("*") if p.name != MANIFEST_NAME} == before, \
        "an up-to-date copy should not be rewritten"


def test_changed_file_is_refused_by_name_and_kept_then_replaced_with_force(suite, tmp_path, capsys):
    dest = tmp_path / "s"
    assert run(["notebooks", str(dest)], capsys)[0] == EXIT_OK
    mine = dest / "08_explorer.ipynb"
    mine.write_text('{"cells": [], "note": "my answers"}\n')
    (suite / "00_index.ipynb").chmod(0o644)
    (suite / "00_index.ipynb").write_text('{"cells": [], "note": "index, new version"}\n')
    code, out, err = run(["notebooks", str(dest)], capsys)
    assert code == EXIT_REFUSED
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(mine) in lines[0] and "--force" in lines[0] and "Traceback" not in err
    assert mine.read_text() == '{"cells": [], "note": "my answers"}\n', "the student's file must be kept"
    assert "index, new version" not in (dest / "00_index.ipynb").read_text(), "a refused copy writes nothing"

    code, out, err = run(["notebooks", "--force", str(dest)], capsys)
    assert code == EXIT_OK, err
    assert "0 new, 1 updated, 1 changed by you replaced (--force), 1 already up to date" in out
    assert mine.read_bytes() == (suite / "08_explorer.ipynb").read_bytes()
    assert "index, new version" in (dest / "00_index.ipynb").read_text()


def test_unchanged_file_is_updated_when_the_suite_changes(suite, tmp_path, capsys):
    dest = tmp_path / "s"
    assert run(["notebooks", str(dest)], capsys)[0] == EXIT_OK
    (suite / "08_explorer.ipynb").write_text('{"cells": [], "note": "explorer v2"}\n')
    code, out, _ = run(["notebooks", str(dest)], capsys)
    assert code == EXIT_OK
    assert "0 new, 1 updated, 2 already up to date" in out
    assert "explorer v2" in (dest / "08_explorer.ipynb").read_text()


def test_file_without_manifest_is_the_students(suite, tmp_path, capsys):
    dest = tmp_path / "s"
    dest.mkdir()
    (dest / "00_index.ipynb").write_text("my own notebook")
    code, _, err = run(["notebooks", str(dest)], capsys)
    assert code == EXIT_REFUSED and "00_index.ipynb" in err
    assert not (dest / "08_explorer.ipynb").exists(), "nothing is copied when a file is refused"
    # a corrupt manifest protects nothing it cannot read: the same refusal
    (dest / MANIFEST_NAME).write_text("{not json")
    assert run(["notebooks", str(dest)], capsys)[0] == EXIT_REFUSED


def test_symlink_at_a_target_is_replaced_not_followed(suite, tmp_path, capsys):
    dest = tmp_path / "s"
    dest.mkdir()
    outside = tmp_path / "outside.txt"
    outside.write_text("keep me")
    (dest / "08_explorer.ipynb").symlink_to(outside)
    assert run(["notebooks", str(dest)], capsys)[0] == EXIT_REFUSED
    assert run(["notebooks", "--force", str(dest)], capsys)[0] == EXIT_OK
    assert not (dest / "08_explorer.ipynb").is_symlink()
    assert outside.read_text() == "keep me"


def test_list_writes_nothing(suite, tmp_path, capsys):
    code, out, _ = run(["notebooks", "--list"], capsys)
    assert code == EXIT_OK
    assert all(rel in out for rel in SUITE_FILES) and "notes.txt" not in out and ".hidden" not in out
    dest = tmp_path / "s"
    code, out, _ = run(["notebooks", "--list", str(dest)], capsys)
    assert code == EXIT_OK and "00_index.ipynb: new" in out
    assert not dest.exists()


def test_dest_that_is_a_file_or_under_a_file_is_a_clear_error(suite, tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for dest, words in ((a_file, "is a file, not a folder"), (a_file / "sub", "is a file")):
        code, _, err = run(["notebooks", str(dest)], capsys)
        assert code == EXIT_BAD_INPUT, err
        assert len(err.strip().splitlines()) == 1 and words in err and str(dest) in err and "Traceback" not in err
    assert a_file.read_text() == "x"


def test_unwritable_dest_is_a_clear_error(suite, tmp_path, capsys, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    real = os.access
    # root ignores permission bits, so os.access is told what an ordinary user would hear
    monkeypatch.setattr(notebook_copies.os, "access", lambda p, mode: False if Path(p) == ro else real(p, mode))
    code, _, err = run(["notebooks", str(ro / "mrac-lesson")], capsys)
    assert code == EXIT_BAD_INPUT
    assert "cannot be written" in err and str(ro) in err and "~/mrac-lesson" in err
    assert not (ro / "mrac-lesson").exists()


def test_bad_arguments_are_one_line_errors(suite, capsys):
    for argv, words in ((["notebooks"], "name the folder"), (["notebooks", "--bogus", "x"], "unrecognized"),
                        (["notebooks", "a", "b"], "unrecognized")):
        code, _, err = run(argv, capsys)
        assert code == EXIT_BAD_INPUT, argv
        assert len(err.strip().splitlines()) == 1 and words in err and "Traceback" not in err, err


def test_write_failure_mid_copy_is_reported_not_raised(suite, tmp_path, capsys, monkeypatch):
    def disk_error(fd):  # the disk fails while the copy is being written
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "fsync", disk_error)
    code, _, err = run(["notebooks", str(tmp_path / "s")], capsys)
    assert code == EXIT_BAD_INPUT and "cannot be written" in err and "Traceback" not in err


def test_module_api_reports_what_it_did(suite, tmp_path):
    plan = copy_notebooks(tmp_path / "s")
    assert plan.new == SUITE_FILES and not plan.update and not plan.changed
    assert plan_copy(tmp_path / "s").current == SUITE_FILES
    (tmp_path / "s" / "00_index.ipynb").write_text("mine")
    with pytest.raises(CopyRefused) as info:
        copy_notebooks(tmp_path / "s")
    assert len(info.value.problems) == 1 and "00_index.ipynb" in info.value.problems[0]


# The real suite, from the checkout (the editable install's source) -------------------------------------------

def test_editable_install_copies_from_the_repository():
    if (ROOT / "mrac_lesson" / "_notebooks").exists():
        pytest.skip("a built copy of the notebooks sits in the package folder")
    assert notebook_copies.notebook_source() == ROOT / "notebooks"
    files = shipped_files()
    assert "00_index.ipynb" in files and "08_explorer.ipynb" in files and "voila.json" in files
    assert "INSTRUCTOR.md" in files
    assert sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb")) == sorted(
        f for f in files if f.endswith(".ipynb"))


def test_setup_py_ships_the_same_patterns():
    """The wheel's package data is read from SHIPPED_PATTERNS by setup.py (one list)."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    names = {node.id for node in ast.walk(tree) if isinstance(node, ast.Name)}
    assert "shipped_patterns" in names
    namespace = {"__file__": str(ROOT / "setup.py")}
    # setup.py without its setuptools import and its setup() call (a venv of Python 3.12+ has no setuptools)
    body = [node for node in tree.body
            if not (isinstance(node, ast.ImportFrom) and node.module == "setuptools")
            and not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Call))]
    exec(compile(ast.Module(body=body, type_ignores=[]), "setup.py", "exec"), namespace)
    assert tuple(namespace["shipped_patterns"]()) == notebook_copies.SHIPPED_PATTERNS


def test_copying_the_notebooks_imports_no_numeric_code(tmp_path):
    import subprocess
    import sys

    probe = ("import sys\n"
             "from mrac_lesson.cli import main\n"
             f"code = main(['notebooks', {str(tmp_path / 'copy')!r}])\n"
             "heavy = sorted(m for m in ('numpy', 'numba', 'scipy', 'matplotlib') if m in sys.modules)\n"
             "assert code == 0 and not heavy, (code, heavy)\n")
    reply = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert reply.returncode == 0, reply.stderr


def test_a_linked_folder_inside_dest_is_not_followed_out_of_it(suite, tmp_path, capsys):
    dest, elsewhere = tmp_path / "s", tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert run(["notebooks", str(dest)], capsys)[0] == EXIT_OK
    for image in (dest / "images").iterdir():
        image.unlink()
    (dest / "images").rmdir()
    (dest / "images").symlink_to(elsewhere, target_is_directory=True)
    code, _, err = run(["notebooks", str(dest)], capsys)
    assert code == EXIT_REFUSED and "symbolic link" in err and "--force" in err, err
    assert not any(elsewhere.iterdir()), "nothing may be written through the link"
    code, _, _ = run(["notebooks", str(dest), "--force"], capsys)
    assert code == EXIT_OK and not (dest / "images").is_symlink() and (dest / "images" / "explorer_app.png").is_file()
    assert not any(elsewhere.iterdir()), "the forced copy replaces the link, never writes where it pointed"


def test_an_empty_dest_is_bad_input_not_the_current_folder(suite, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for argv in (["notebooks", ""], ["notebooks", "  "], ["notebooks", "", "--list"]):
        code, _, err = run(argv, capsys)
        assert code == EXIT_BAD_INPUT and "empty" in err, (argv, err)
    assert not (tmp_path / "00_index.ipynb").exists()


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_a_new_dest_is_private_and_an_existing_one_keeps_its_mode(suite, tmp_path, capsys):
    old_umask = os.umask(0)  # the most permissive umask: the copy itself must make DEST private
    try:
        dest = tmp_path / "home" / "mrac-lesson"
        code, _, err = run(["notebooks", str(dest)], capsys)
        assert code == EXIT_OK, err
        assert stat.S_IMODE(dest.stat().st_mode) == 0o700, "a DEST the copy makes should be the student's alone (0700)"
        assert stat.S_IMODE(dest.parent.stat().st_mode) == 0o777, "the folders above DEST are made as usual"
        shared = tmp_path / "shared-on-purpose"
        shared.mkdir()
        shared.chmod(0o755)
        code, _, err = run(["notebooks", str(shared)], capsys)
        assert code == EXIT_OK, err
        assert stat.S_IMODE(shared.stat().st_mode) == 0o755, "an existing DEST should keep the mode its owner gave it"
    finally:
        os.umask(old_umask)
