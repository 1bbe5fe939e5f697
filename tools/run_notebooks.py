"""Re-execute the notebook suite, and tell a fresh notebook from a stale or a changed one.

Run from a source checkout, with the interpreter that has the checkout installed editable::

    python tools/run_notebooks.py                    # every notebook in notebooks/, in reading order
    python tools/run_notebooks.py notebooks/05_second_order_example.ipynb

Each notebook is executed top to bottom in its own folder (no timing metadata, no stored widget state)
and saved in place with a stamp, ``metadata["mrac_lesson"]``, of three SHA-256 digests:

``cells_sha256``
    the notebook's own cells (types and sources);
``package_sha256``
    the package's code, ``mrac_lesson/**/*.py`` as tokens: comments, docstrings, blank lines, line
    wrapping, quote style and a redundant trailing comma do not count (see :func:`normalized_code`);
``notebook_sha256``
    the whole notebook as the runner wrote it (stamp excluded), which tells a notebook that a reader
    edited or re-ran afterwards from one that was committed stale (see :func:`reader_change_note`).

A committed notebook is *fresh* when the first two match the current cells and package, every code cell
ran once in order, no output is an error and it holds no timing metadata or widget state
(:func:`freshness_problems`); ``tests/test_notebooks_fresh.py`` fails on a stale one, and skips, with
one line saying how to restore it, a notebook the reader changed.

A cell that fails is reported in one line (notebook, cell, error) and the notebook is left as it was.
Exit status: 0 all executed, 1 a notebook failed, 2 the runner could not start (no checkout layout,
``mrac_lesson`` not installed from this checkout, nbclient missing, no such notebook).

This script does not import :mod:`mrac_lesson`: it reads the package's source, and only the notebooks'
kernel imports it, so a broken package shows as a failing cell, not as a traceback of the runner.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import importlib.util
import io
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import tokenize
import warnings
from pathlib import Path

__all__ = ["ROOT", "PACKAGE_DIR", "NOTEBOOK_DIR", "COMMAND", "SetupError", "NotebookFailure", "notebook_paths",
           "normalized_code", "package_digest", "cells_digest", "notebook_digest", "freshness_problems",
           "git_state", "reader_change_note", "execute", "main"]

#: The checkout this script belongs to (it lives in ``tools/``).
ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "mrac_lesson"
NOTEBOOK_DIR = ROOT / "notebooks"
#: How the README and the messages call the runner (from the checkout's root).
COMMAND = "python tools/run_notebooks.py"
STAMP_KEY = "mrac_lesson"
DEFAULT_TIMEOUT = 600
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


class SetupError(Exception):
    """The runner cannot start: the checkout layout, the installation or an argument is not as it needs."""


class NotebookFailure(Exception):
    """A notebook did not execute; ``str()`` is the one-line report."""


def notebook_paths(folder: Path = NOTEBOOK_DIR) -> list[Path]:
    """The suite's notebooks (``NN_*.ipynb``) in reading order.

    Parameters
    ----------
    folder : Path
        Where to look.

    Returns
    -------
    list of Path
        Sorted by name; empty when the folder does not exist.
    """
    return sorted(Path(folder).glob("[0-9][0-9]_*.ipynb"))


# --- the package digest ---------------------------------------------------------------------------------

_DROPPED = {tokenize.COMMENT, tokenize.NL, tokenize.ENCODING, tokenize.ENDMARKER}
_MARKERS = {tokenize.NEWLINE: "<newline>", tokenize.INDENT: "<indent>", tokenize.DEDENT: "<dedent>"}
# Python 3.12+ splits an f-string into several tokens (PEP 701); earlier versions give one STRING.
_FSTRING_START = getattr(tokenize, "FSTRING_START", None)
_FSTRING_END = getattr(tokenize, "FSTRING_END", None)


def _tokens(source: str, lines: list[str]):
    """Yield ``(type, string, start)`` of the significant tokens, each f-string as one STRING token."""
    depth, start = 0, None
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if _FSTRING_START is not None and tok.type == _FSTRING_START:
            depth += 1
            if depth == 1:
                start = tok.start
        elif _FSTRING_END is not None and tok.type == _FSTRING_END:
            depth -= 1
            if depth == 0:  # the f-string's exact source, as one token on every Python version
                (r0, c0), (r1, c1) = start, tok.end
                text = lines[r0 - 1][c0:c1] if r0 == r1 else (
                    lines[r0 - 1][c0:] + "".join(lines[r0:r1 - 1]) + lines[r1 - 1][:c1])
                yield tokenize.STRING, text, start
        elif depth == 0 and tok.type not in _DROPPED:
            yield tok.type, tok.string, tok.start


def _docstring_starts(source: str, lines: list[str]) -> set[tuple[int, int]]:
    """(row, character column) where each module, class and function docstring begins."""
    starts = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                    and isinstance(first.value.value, str)):
                row, col = first.value.lineno, first.value.col_offset  # col counts UTF-8 bytes
                starts.add((row, len(lines[row - 1].encode("utf-8")[:col].decode("utf-8"))))
    return starts


def _is_fstring(text: str) -> bool:
    return "f" in re.match(r"[A-Za-z]*", text).group().lower()


def _string_run(pieces: list[str]) -> list[str]:
    """Adjacent string literals as one value (``"ab" "c"`` is ``'abc'``); f-strings stay as written."""
    with warnings.catch_warnings():  # an invalid escape such as "\d" warns, but has one value
        warnings.simplefilter("ignore")
        if any(_is_fstring(p) for p in pieces):
            return [p if _is_fstring(p) else repr(ast.literal_eval(p)) for p in pieces]
        values = [ast.literal_eval(p) for p in pieces]
    return [repr(values[0][:0].join(values))]


def normalized_code(source: str) -> str:
    """Python source reduced to what it does: its tokens, joined by single spaces.

    Dropped: comments, blank lines, line wrapping inside brackets and after a backslash, docstrings
    (of the module, classes and functions), the quote style and the splitting of string literals
    (``'a' "b"`` counts as ``'ab'``), and a trailing comma after two or more items (``f(a, b,)``).
    Kept: every other token, and the block structure as ``<newline>``, ``<indent>``, ``<dedent>``
    markers (a statement moved into or out of a block changes the result). The result is the same on
    every Python from 3.10 (f-strings count as written: 3.12 tokenizes them differently, so they are
    taken from the source as one token).

    Parameters
    ----------
    source : str
        The contents of one module.

    Returns
    -------
    str

    Raises
    ------
    SyntaxError, tokenize.TokenError
        When ``source`` is not valid Python.
    """
    lines = io.StringIO(source).readlines()
    with warnings.catch_warnings():  # an invalid escape such as "\d" warns on 3.12+, but parses
        warnings.simplefilter("ignore")
        docstrings = _docstring_starts(source, lines)
    out: list[str] = []
    run: list[str] = []  # adjacent string literals
    commas: list[int] = []  # commas seen inside each open bracket
    in_docstring = False
    for kind, text, start in _tokens(source, lines):
        if kind == tokenize.STRING and (in_docstring or start in docstrings):
            in_docstring = True
            continue
        if in_docstring:
            in_docstring = False
            if kind == tokenize.NEWLINE:  # the end of the docstring's statement
                continue
        if kind == tokenize.STRING:
            run.append(text)
            continue
        if run:
            out.extend(_string_run(run))
            run.clear()
        if kind in _MARKERS:
            out.append(_MARKERS[kind])
            continue
        if text in ("(", "[", "{"):
            commas.append(0)
        elif text == "," and commas:
            commas[-1] += 1
        elif text in (")", "]", "}") and commas:
            if commas.pop() >= 2 and out[-1] == ",":  # f(a, b,) is f(a, b); but (a,) is not (a)
                out.pop()
        out.append(text)
    if run:
        out.extend(_string_run(run))
    return " ".join(out)


def package_digest(package_dir: Path = PACKAGE_DIR) -> str:
    """SHA-256 of the package's code: every ``**/*.py`` under ``package_dir`` through :func:`normalized_code`.

    Parameters
    ----------
    package_dir : Path
        The package folder (``mrac_lesson/`` of the checkout).

    Returns
    -------
    str
        Hex digest; each file counts with its path relative to ``package_dir``, in sorted order.

    Raises
    ------
    SetupError
        When a module cannot be tokenized (it names the file).
    """
    package_dir = Path(package_dir)
    digest = hashlib.sha256()
    for path in sorted(package_dir.rglob("*.py"), key=lambda p: p.relative_to(package_dir).as_posix()):
        name = path.relative_to(package_dir).as_posix()
        try:
            with tokenize.open(path) as f:  # the declared encoding; universal newlines
                code = normalized_code(f.read())
        except (SyntaxError, tokenize.TokenError, UnicodeDecodeError) as exc:
            raise SetupError(f"cannot read the package code {path}: {exc}") from None
        digest.update(name.encode() + b"\0" + code.encode("utf-8") + b"\0")
    return digest.hexdigest()


# --- the notebook's digests and its freshness -------------------------------------------------------------

def _read(path: Path):
    import nbformat

    return nbformat.read(os.fspath(path), as_version=4)


def cells_digest(nb) -> str:
    """SHA-256 of the notebook's cell types and sources, code and markdown.

    Parameters
    ----------
    nb : nbformat.NotebookNode

    Returns
    -------
    str
    """
    digest = hashlib.sha256()
    for cell in nb.cells:
        digest.update(cell.cell_type.encode() + b"\0" + cell.source.encode("utf-8") + b"\0")
    return digest.hexdigest()


def notebook_digest(nb) -> str:
    """SHA-256 of the whole notebook (cells, outputs, execution counts, metadata) but its stamp.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        As read by :mod:`nbformat` (multi-line strings joined), so how the JSON was laid out on disk
        does not count.

    Returns
    -------
    str
    """
    content = dict(nb)
    content["metadata"] = {k: v for k, v in nb.metadata.items() if k != STAMP_KEY}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


def _executed_code_cells(nb):
    """The code cells nbclient executes (it skips blank ones and those tagged ``skip-execution``)."""
    return [c for c in nb.cells if c.cell_type == "code" and c.source.strip()
            and "skip-execution" not in c.metadata.get("tags", [])]


def freshness_problems(path: Path, package_dir: Path = PACKAGE_DIR) -> list[str]:
    """Why the notebook at ``path`` is not as a run of the runner on the current code leaves it.

    Parameters
    ----------
    path : Path
        A notebook.
    package_dir : Path
        The package its outputs must come from.

    Returns
    -------
    list of str
        Short phrases ("the package code changed since it was executed", "cell 7 holds an error output
        (AssertionError)", ...); empty when the notebook is fresh.
    """
    try:
        nb = _read(path)
    except Exception as exc:  # not JSON, not a notebook: say so, whatever the reader did
        return [f"it cannot be read as a notebook ({type(exc).__name__}: {exc})"]
    problems = []
    stamp = nb.metadata.get(STAMP_KEY, {})
    if not {"cells_sha256", "package_sha256"} <= set(stamp):
        problems.append("it carries no stamp of this runner (it was executed otherwise)")
    else:
        if stamp["cells_sha256"] != cells_digest(nb):
            problems.append("its cells changed since it was executed")
        if stamp["package_sha256"] != package_digest(package_dir):
            problems.append("the package code changed since it was executed")
    counts = [c.execution_count for c in _executed_code_cells(nb)]
    if counts != list(range(1, len(counts) + 1)):
        problems.append(f"its code cells did not run once each in order (execution counts {counts})")
    for i, cell in enumerate(nb.cells):
        if "raises-exception" in cell.metadata.get("tags", []):
            continue
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                problems.append(f"cell {i} holds an error output ({out.get('ename')})")
    timed = [i for i, cell in enumerate(nb.cells) if "execution" in cell.metadata]
    if timed:
        problems.append(f"cells {timed} hold timing metadata (metadata.execution)")
    if "widgets" in nb.metadata:
        problems.append("it stores widget state (metadata.widgets)")
    return problems


def git_state(path: Path) -> str | None:
    """How ``path`` stands against the checkout's last commit, by ``git status``.

    Parameters
    ----------
    path : Path

    Returns
    -------
    {"committed", "changed", "untracked"} or None
        ``"committed"`` when the file is the one in ``HEAD``; ``None`` when git or the repository is
        not available.
    """
    path = Path(path).resolve()
    try:
        reply = subprocess.run(["git", "--no-optional-locks", "status", "--porcelain", "--ignored", "--",
                                path.name], cwd=path.parent, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    if reply.returncode != 0:
        return None
    status = reply.stdout.strip()
    if not status:
        return "committed"
    return "untracked" if status.startswith(("??", "!!")) else "changed"


def _shown(path: Path) -> str:
    """``path`` as a reader types it: relative to the current folder when inside it."""
    path = Path(path).resolve()
    try:
        return path.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(path)


def reader_change_note(path: Path) -> str | None:
    """One line saying that a reader changed the notebook at ``path``, and how to restore it.

    A notebook is *changed by the reader* when it is no longer as the runner wrote it (its stamp's
    ``notebook_sha256``) and it is not the committed file either (``git status``; without git the stamp
    alone decides). A committed notebook that does not match its stamp was committed so: that is not the
    reader's doing, and the freshness test fails on it.

    Parameters
    ----------
    path : Path

    Returns
    -------
    str or None
        None when the reader did not change it.
    """
    try:
        nb = _read(path)
        if nb.metadata.get(STAMP_KEY, {}).get("notebook_sha256") == notebook_digest(nb):
            return None
    except Exception:  # unreadable: certainly not as the runner wrote it
        pass
    state = git_state(path)
    shown = _shown(path)
    if state == "committed":
        return None
    if state == "untracked":
        return (f"{shown} is not a committed notebook and is not as the runner left it, so it is not "
                f"checked; `{COMMAND} {shown}` executes and stamps it")
    restore = (f"`git checkout -- {shown}` restores the committed one" if state == "changed" else
               f"restore the committed one from the repository (in a git clone: `git checkout -- {shown}`)")
    return f"{shown} was changed in this working copy (edited or re-run), so it is not checked; {restore}"


# --- execution ---------------------------------------------------------------------------------------------

def _one_line(text: str, limit: int = 300) -> str:
    text = " ".join(_ANSI.sub("", text).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _failure_report(path: Path, nb, index: int | None, ename: str, evalue: str) -> str:
    """One line: the notebook, the cell (index and first line of code), the error, the line that raised."""
    where = path.name
    if index is None:
        return f"{where}: {ename}: {_one_line(evalue) or '(no message)'}"
    cell = nb.cells[index]
    lines = cell.source.splitlines()
    code = [ln.strip() for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]
    first = code[0] if code else (lines[0].strip() if lines else "")
    report = f"{where}, cell {index} (`{_one_line(first, 80)}`): {ename}: {_one_line(evalue) or '(no message)'}"
    for out in cell.get("outputs", []):  # the line of the cell that raised, from IPython's traceback
        if out.get("output_type") == "error":
            found = re.search(r"Cell In\[\d+\], line (\d+)", _ANSI.sub("", "\n".join(out.get("traceback", []))))
            line = int(found.group(1)) if found else 0
            if 0 < line <= len(lines) and lines[line - 1].strip() != first:
                report += f", at cell line {line}: `{_one_line(lines[line - 1], 120)}`"
            break
    if git_state(path) == "changed":
        report += f" ({_shown(path)} differs from the committed notebook; `git checkout -- {_shown(path)}` restores it)"
    return report


def _write_atomically(path: Path, text: str) -> None:
    """Replace ``path`` by ``text`` in one step: a temporary file in the same folder, then ``os.replace``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        os.chmod(tmp, path.stat().st_mode & 0o777)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def _keep_static_views(nb) -> None:
    """Drop the widget view from outputs that also carry a PNG (the explorer's), and the outputs of solutions.

    Without stored widget state a saved widget view can never render (JupyterLab says "model not found" and
    GitHub shows nothing); its PNG shows the figure before the kernel runs, and running the cell brings the
    live widget back. It also keeps the random model id out of the committed file.
    """
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            if WIDGET_VIEW in data and "image/png" in data:
                del data[WIDGET_VIEW]
        if "solution" in cell.get("metadata", {}).get("tags", []):
            # a worked solution shows nothing until the reader opens it (its asserts ran all the same)
            cell.outputs = []
            cell.metadata.setdefault("jupyter", {}).update(source_hidden=True, outputs_hidden=True)


def execute(path: Path, timeout: int = DEFAULT_TIMEOUT, package_dir: Path = PACKAGE_DIR) -> None:
    """Run the notebook at ``path`` top to bottom in its own folder, and save it stamped.

    The kernel is this interpreter's ipykernel. Timing metadata and stored widget state are removed
    and not recorded; outputs are kept. The file is replaced only once the whole notebook ran.

    Parameters
    ----------
    path : Path
    timeout : int
        Seconds a cell may run.
    package_dir : Path
        The package the notebook imports; its code digest goes into the stamp.

    Raises
    ------
    NotebookFailure
        A cell raised, timed out or the kernel died or did not start; the message is one line naming
        the notebook, the cell and the error. The notebook is left as it was.
    """
    import nbformat
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import KernelManager
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    path = Path(path)
    try:
        nb = _read(path)
    except Exception as exc:
        raise NotebookFailure(f"{path.name}: cannot be read as a notebook ({type(exc).__name__}: "
                              f"{_one_line(str(exc))})") from None
    package = package_digest(package_dir)
    nb.metadata.pop("widgets", None)
    nb.metadata.pop(STAMP_KEY, None)
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
    current = {"index": None}
    # The kernel is this interpreter (whose mrac_lesson _check_setup saw), whatever kernelspecs are installed:
    # without kernel folders, "python3" is ipykernel's own spec for sys.executable.
    kernel = KernelManager(kernel_name="python3", kernel_spec_manager=KernelSpecManager(kernel_dirs=[]))
    client = NotebookClient(nb, km=kernel, timeout=timeout, kernel_name="python3", record_timing=False,
                            store_widget_state=False, resources={"metadata": {"path": str(path.parent)}},
                            extra_arguments=["--log-level=ERROR"],  # not the kernel's TCP warning
                            on_cell_execute=lambda cell, cell_index: current.update(index=cell_index))
    try:
        client.execute()
    except CellExecutionError as exc:
        raise NotebookFailure(_failure_report(path, nb, current["index"], exc.ename, exc.evalue)) from None
    except CellTimeoutError:
        raise NotebookFailure(_failure_report(path, nb, current["index"], "timeout",
                                              f"the cell ran longer than {timeout} s")) from None
    except DeadKernelError as exc:
        raise NotebookFailure(_failure_report(path, nb, current["index"], "the kernel died", str(exc))) from None
    except Exception as exc:  # the kernel did not start, or nbclient failed: one line all the same
        raise NotebookFailure(_failure_report(path, nb, current["index"], type(exc).__name__, str(exc))) from None
    _keep_static_views(nb)
    nb.metadata[STAMP_KEY] = {"cells_sha256": cells_digest(nb), "package_sha256": package}
    text = nbformat.writes(nb)
    nb.metadata[STAMP_KEY]["notebook_sha256"] = notebook_digest(nbformat.reads(text, as_version=4))
    _write_atomically(path, nbformat.writes(nb) + "\n")


# --- command line ------------------------------------------------------------------------------------------

_INSTALL = "`cd {root} && python -m pip install -r environment.txt`, as the README says"


def _check_setup(root: Path = ROOT) -> None:
    """Raise :class:`SetupError` unless this is a checkout whose package the interpreter imports."""
    package, notebooks = root / "mrac_lesson", root / "notebooks"
    if not package.is_dir() or not notebook_paths(notebooks):
        raise SetupError(
            f"this runner works on a source checkout of mrac-lesson: it expects the package in {package} "
            f"and the notebooks (NN_*.ipynb) in {notebooks}, next to the tools/ folder holding it, but "
            f"{'that folder holds no notebook' if package.is_dir() else 'there is no package'}")
    spec = importlib.util.find_spec("mrac_lesson")  # locates the package, does not import it
    if spec is None or spec.origin is None:
        raise SetupError(f"{sys.executable} cannot import mrac_lesson, which the notebooks import: "
                         f"install the checkout editable ({_INSTALL.format(root=root)})")
    imported = Path(spec.origin).resolve().parent
    if imported != package.resolve():
        raise SetupError(f"{sys.executable} imports mrac_lesson from {imported}, not from this checkout's "
                         f"{package}, so the notebooks would not show this checkout's code: install the "
                         f"checkout editable ({_INSTALL.format(root=root)})")
    for module in ("nbclient", "nbformat", "ipykernel"):
        if importlib.util.find_spec(module) is None:
            raise SetupError(f"{sys.executable} has no {module}: install the suite's requirements "
                             f"({_INSTALL.format(root=root)})")


def main(argv: list[str] | None = None) -> int:
    """Execute the notebooks named in ``argv`` (by default every notebook of the suite).

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments without the program name.

    Returns
    -------
    int
        0 when every notebook executed, 1 when one failed, 2 when the runner could not start.
    """
    parser = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    parser.add_argument("notebooks", nargs="*", type=Path,
                        help=f"notebooks to execute (default: every NN_*.ipynb in {_shown(NOTEBOOK_DIR)}/)")
    parser.add_argument("--timeout", type=int, default=DEFAULT_TIMEOUT,
                        help=f"seconds a cell may run (default {DEFAULT_TIMEOUT})")
    args = parser.parse_args(argv)
    try:
        _check_setup()
        paths = args.notebooks or notebook_paths()
        missing = [str(p) for p in paths if not p.is_file()]
        if missing:
            raise SetupError(f"no such notebook: {', '.join(missing)}")
        package_digest()  # a module that does not tokenize stops the run before any kernel starts
    except SetupError as exc:
        print(f"{COMMAND}: {exc}", file=sys.stderr)
        return 2
    failures = []
    for path in paths:
        print(f"executing {_shown(path)} ...", end=" ", flush=True)
        started = time.perf_counter()
        try:
            execute(path, timeout=args.timeout)
        except (NotebookFailure, SetupError) as exc:  # SetupError: the package stopped tokenizing meanwhile
            print("FAILED", flush=True)
            failures.append(str(exc))
            print(f"  {exc}", file=sys.stderr, flush=True)
        except KeyboardInterrupt:
            print(f"interrupted; {_shown(path)} was left as it was", file=sys.stderr)
            return 130
        else:
            print(f"ok ({time.perf_counter() - started:.1f} s)", flush=True)
    if failures:
        print(f"{len(failures)} of {len(paths)} notebooks failed and were left as they were", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
