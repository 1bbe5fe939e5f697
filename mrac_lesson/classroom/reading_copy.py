"""The reading copy: every notebook executed, its figures in place, as static HTML (``mrac-lesson reading-copy``).

The notebooks are kept without outputs, so that a student meets each figure after a prediction and each
answer after trying. Lecturers preparing a class, students who cannot install, and readers who want the
figures without a kernel read the reading copy instead: each notebook executed top to bottom with every
prediction prompt's run shown (:data:`mrac_lesson.flags.READING_COPY`), converted to HTML by nbconvert,
links between notebooks pointing at the HTML pages, the images beside them. Worked solutions stay
collapsed (and their code is not run: it is shown only by ``ml.exercises.solution``).

Execution is nbclient's, with its asynchronous kernel manager: a cell that runs longer than ``timeout``
seconds, or a kernel that dies, stops that notebook with one line naming the cell; Ctrl-C (or SIGTERM)
stops the whole build, the kernel is shut down, and nothing half-written is left (every page is written
whole or not at all, :mod:`mrac_lesson.files`).

Imports no numeric code (the notebooks' kernels do); nbclient and nbconvert are imported when a build
starts.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .. import flags
from ..files import write_atomically

__all__ = ["NotebookFailure", "execute_notebook", "build_reading_copy", "DEFAULT_TIMEOUT"]

#: Seconds a cell may run before its notebook is stopped.
DEFAULT_TIMEOUT = 600
#: Seconds a kernel may take to start.
STARTUP_TIMEOUT = 120
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
_NOTEBOOK_LINK = re.compile(r'href="((?:\./)?\d\d_[\w-]+)\.ipynb(#[^"]*)?"')


class NotebookFailure(Exception):
    """A notebook did not execute: a cell raised or timed out, or the kernel died or did not start.

    ``str()`` is one line naming the notebook, the cell and what went wrong.
    """


def _one_line(text: str, limit: int = 300) -> str:
    text = " ".join(_ANSI.sub("", str(text)).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _where(path: Path, nb, index) -> str:
    if index is None:
        return path.name
    lines = [ln.strip() for ln in nb.cells[index].source.splitlines() if ln.strip()]
    return f"{path.name}, cell {index} (`{_one_line(lines[0] if lines else '', 80)}`)"


def _client_class():
    """nbclient's client, noting an interrupt: nbclient answers Ctrl-C or SIGTERM by stopping the kernel and
    then reports a dead kernel; this client records that it was interrupted, so the caller can say so."""
    from nbclient import NotebookClient

    class InterruptibleClient(NotebookClient):
        interrupted = False

        @contextlib.asynccontextmanager
        async def async_setup_kernel(self, **kwargs):
            async with super().async_setup_kernel(**kwargs):
                loop = asyncio.get_running_loop()
                with contextlib.suppress(RuntimeError, NotImplementedError, ValueError):  # not the main thread
                    for sig in (signal.SIGINT, signal.SIGTERM):
                        loop.add_signal_handler(sig, self._stop)
                yield

        def _stop(self):
            self.interrupted = True
            asyncio.ensure_future(self.km.shutdown_kernel(now=True))

    return InterruptibleClient


def execute_notebook(path, timeout: int = DEFAULT_TIMEOUT, *, reveal: bool = False, cwd=None):
    """Execute the notebook at ``path`` top to bottom in a fresh kernel of this interpreter; return it.

    Parameters
    ----------
    path : str or Path
        The notebook (not changed on disk).
    timeout : int
        Seconds a cell may run.
    reveal : bool
        Run it as the reading copy does: every prediction prompt shows its run.
    cwd : str or Path, optional
        The kernel's working folder (default: the notebook's own).

    Returns
    -------
    nbformat.NotebookNode
        The executed notebook, with its outputs.

    Raises
    ------
    NotebookFailure
        One line: the notebook, the cell and the error (a cell raised or ran over ``timeout``, the kernel
        died or did not start).
    """
    import nbformat
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    path = Path(path)
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as exc:
        raise NotebookFailure(f"{path.name}: cannot be read as a notebook ({_one_line(exc)})") from None
    env = dict(os.environ)
    env.pop(flags.READING_COPY, None)
    if reveal:
        env[flags.READING_COPY] = "1"
    current = {"index": None}
    # The kernel is this interpreter, whatever kernel specs are installed: with no kernel folders,
    # "python3" is ipykernel's own spec for sys.executable.
    km = AsyncKernelManager(kernel_name="python3", kernel_spec_manager=KernelSpecManager(kernel_dirs=[]))
    client = _client_class()(nb, km=km, timeout=timeout, startup_timeout=STARTUP_TIMEOUT, kernel_name="python3",
                            record_timing=False, store_widget_state=False, interrupt_on_timeout=False,
                            resources={"metadata": {"path": str(cwd or path.parent)}},
                            extra_arguments=["--log-level=ERROR"],
                            on_cell_execute=lambda cell, cell_index: current.update(index=cell_index))
    try:
        try:  # the kernel's own log lines (a traceback when it is stopped) are not the reader's business
            client.execute(env=env, stderr=subprocess.DEVNULL)
        except Exception:
            if client.interrupted:
                raise KeyboardInterrupt from None
            raise
    except CellTimeoutError:
        raise NotebookFailure(f"{_where(path, nb, current['index'])}: ran longer than {timeout} s") from None
    except DeadKernelError as exc:
        raise NotebookFailure(f"{_where(path, nb, current['index'])}: the kernel died ({_one_line(exc)})") from None
    except CellExecutionError as exc:
        raise NotebookFailure(f"{_where(path, nb, current['index'])}: {exc.ename}: "
                              f"{_one_line(exc.evalue) or '(no message)'}") from None
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # the kernel did not start, or nbclient failed: one line all the same
        raise NotebookFailure(f"{_where(path, nb, current['index'])}: {type(exc).__name__}: "
                              f"{_one_line(exc)}") from None
    return nb


def _html(nb) -> str:
    from nbconvert import HTMLExporter

    body, _ = HTMLExporter(template_name="lab").from_notebook_node(nb)
    return _NOTEBOOK_LINK.sub(lambda m: f'href="{m.group(1)}.html{m.group(2) or ""}"', body)


def build_reading_copy(dest, notebooks=None, *, source=None, timeout: int = DEFAULT_TIMEOUT, progress=None):
    """Execute the notebooks and write them as HTML pages into ``dest``; return the pages written.

    Parameters
    ----------
    dest : str or Path
        The folder of the reading copy (made if missing); ``NN_name.html`` per notebook and the images.
    notebooks : list of str, optional
        Notebook names (``"05_second_order_example"`` or with ``.ipynb``); default all of them.
    source : Path, optional
        The folder of the notebooks (default: the installed suite, as ``mrac-lesson notebooks`` copies it).
    timeout : int
        Seconds a cell may run.
    progress : callable, optional
        Called with one line of progress per notebook.

    Raises
    ------
    NotebookFailure
        A notebook failed; the pages written before it stay.
    """
    from .notebook_copies import notebook_source

    source = notebook_source() if source is None else Path(source)
    dest = Path(dest).expanduser()
    available = sorted(source.glob("[0-9][0-9]_*.ipynb"))
    if notebooks:
        wanted = [Path(name).stem for name in notebooks]
        unknown = [name for name in wanted if not (source / f"{name}.ipynb").is_file()]
        if unknown:
            raise NotebookFailure(f"no notebook called {', '.join(unknown)} (the suite has "
                                  f"{', '.join(p.stem for p in available)})")
        chosen = [source / f"{name}.ipynb" for name in wanted]
    else:
        chosen = available
    dest.mkdir(parents=True, exist_ok=True)
    pages = []
    with tempfile.TemporaryDirectory(prefix="mrac-lesson-reading-") as scratch:
        work = Path(scratch)
        for item in source.iterdir():  # the kernels run in a scratch copy: the notebooks may write files
            if item.is_dir():
                shutil.copytree(item, work / item.name)
            else:
                shutil.copy2(item, work / item.name)
        for path in chosen:
            started = time.perf_counter()
            nb = execute_notebook(work / path.name, timeout, reveal=True)
            page = dest / f"{path.stem}.html"
            write_atomically(page, _html(nb))
            pages.append(page)
            if progress:
                progress(f"{path.stem}: {time.perf_counter() - started:.0f} s -> {page}")
        images = source / "images"
        if images.is_dir():
            (dest / "images").mkdir(exist_ok=True)
            for image in images.iterdir():
                if image.is_file():
                    write_atomically(dest / "images" / image.name, image.read_bytes())
    return pages


def main(argv=None, prog: str = "mrac-lesson reading-copy") -> int:
    """``mrac-lesson reading-copy DEST [NOTEBOOK ...] [--timeout S]``; returns the exit status."""
    import argparse

    parser = argparse.ArgumentParser(prog=prog, description="Execute the notebooks (every prediction's run shown, "
                                     "solutions still collapsed) and write them as HTML pages into DEST.",
                                     epilog="Exit status: 0 written; 1 a notebook failed; 2 bad input; "
                                            "130 interrupted.")
    parser.add_argument("dest", metavar="DEST", help="the folder of the reading copy, for instance ~/mrac-reading")
    parser.add_argument("notebooks", metavar="NOTEBOOK", nargs="*", help="only these notebooks (default: all)")
    parser.add_argument("--timeout", type=int, default=DEFAULT_TIMEOUT, metavar="S",
                        help=f"seconds a cell may run (default {DEFAULT_TIMEOUT})")
    args = parser.parse_args(argv)
    if not str(args.dest).strip():
        print(f"{prog}: error: DEST is empty; name a folder, for instance ~/mrac-reading", file=sys.stderr)
        return 2
    if args.timeout <= 0:
        print(f"{prog}: error: --timeout must be a positive number of seconds, not {args.timeout}", file=sys.stderr)
        return 2
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)  # SIGTERM stops it as Ctrl-C does
    try:
        pages = build_reading_copy(args.dest, args.notebooks, timeout=args.timeout,
                                   progress=lambda line: print(line, flush=True))
    except NotebookFailure as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"{prog}: error: cannot write {exc.filename or args.dest}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; the pages written so far are complete", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"Reading copy: {len(pages)} pages in {Path(args.dest).expanduser().resolve()}")
    return 0
