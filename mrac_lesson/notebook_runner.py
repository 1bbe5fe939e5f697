"""Re-execute the notebook suite and check that the committed notebooks are fresh.

``python -m mrac_lesson.notebook_runner`` executes every notebook in
``notebooks/`` top to bottom, in place, and stamps it with a hash of its own
cells and of the package's source. A notebook is *fresh* when its stamp
matches both, every code cell ran in order and no output is an error; the
test suite fails on a stale one, so the figures a reader sees on GitHub are
those of the current code.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import nbformat

__all__ = ["NOTEBOOK_DIR", "notebook_paths", "inputs_digest", "freshness_problems", "execute"]

PACKAGE_DIR = Path(__file__).resolve().parent
NOTEBOOK_DIR = PACKAGE_DIR.parent / "notebooks"
STAMP_KEY = "mrac_lesson"


def notebook_paths(folder: Path = NOTEBOOK_DIR) -> list[Path]:
    """The suite's notebooks in reading order."""
    return sorted(Path(folder).glob("[0-9][0-9]_*.ipynb"))


def inputs_digest(nb) -> str:
    """SHA-256 of the notebook's cell sources and of every ``mrac_lesson/*.py`` file."""
    h = hashlib.sha256()
    for cell in nb.cells:
        h.update(cell.cell_type.encode() + b"\0" + cell.source.encode() + b"\0")
    for path in sorted(PACKAGE_DIR.glob("*.py")):
        source = path.read_bytes().replace(b"\r\n", b"\n")  # the same digest on a Windows checkout
        h.update(path.name.encode() + b"\0" + source + b"\0")
    return h.hexdigest()


def freshness_problems(path: Path) -> list[str]:
    """Why the committed notebook at ``path`` is stale (an empty list when it is fresh)."""
    nb = nbformat.read(path, as_version=4)
    problems = []
    if nb.metadata.get(STAMP_KEY, {}).get("inputs_sha256") != inputs_digest(nb):
        problems.append("its cells or the package changed since it was executed")
    counts = [c.execution_count for c in nb.cells if c.cell_type == "code"]
    if counts != list(range(1, len(counts) + 1)):
        problems.append(f"its code cells were not run once each in order (execution counts {counts})")
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                problems.append(f"cell {i} holds an error output ({out.get('ename')})")
    return problems


def execute(path: Path, timeout: int = 300) -> None:
    """Run ``path`` top to bottom in its own folder and save it, stamped."""
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    nb.metadata[STAMP_KEY] = {"inputs_sha256": inputs_digest(nb)}
    nbformat.write(nb, path)


def main(argv=None) -> int:
    paths = [Path(p) for p in (argv if argv else [])] or notebook_paths()
    for path in paths:
        print(f"executing {path.name} ...", flush=True)
        execute(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
