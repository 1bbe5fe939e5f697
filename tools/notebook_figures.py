"""The notebooks' reading figures: words, cells, asserts a reader meets inline, and what Run All shows.

    python tools/notebook_figures.py                 # the committed notebooks (static counts)
    python tools/notebook_figures.py --run           # also execute each one as Run All would, and count
    python tools/notebook_figures.py --git REV       # the notebooks as they were at a commit (static counts)

Counts, per notebook: markdown words; cells; asserts in cells a reader sees (not collapsed); asserts in
collapsed check cells; exercises; prediction prompts. With ``--run`` (executed by
:func:`mrac_lesson.classroom.reading_copy.execute_notebook`, as a student's Run All, not as the reading
copy): the outputs shown under exercise cells that are more than the "not attempted yet" verdict, and the
prediction prompts whose run shows a figure or a result before the prediction is written.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PREDICT = re.compile(r"(^|\n)\s*(>\s*)?\*\*Predict", re.IGNORECASE)


def _source(cell) -> str:
    src = cell["source"]
    return "".join(src) if isinstance(src, list) else src


def _asserts(source: str) -> int:
    code = "\n".join(line for line in source.splitlines() if not line.lstrip().startswith(("%", "!")))
    try:
        return sum(isinstance(node, ast.Assert) for node in ast.walk(ast.parse(code)))
    except SyntaxError:
        return 0


def static_figures(nb: dict) -> dict:
    cells = nb["cells"]
    hidden = [c for c in cells if c["cell_type"] == "code" and c.get("metadata", {}).get("jupyter", {}).get(
        "source_hidden")]
    shown = [c for c in cells if c["cell_type"] == "code" and c not in hidden]
    return {
        "words": sum(len(_source(c).split()) for c in cells if c["cell_type"] == "markdown"),
        "cells": len(cells),
        "inline asserts": sum(_asserts(_source(c)) for c in shown),
        "folded asserts": sum(_asserts(_source(c)) for c in hidden),
        "exercises": sum("exercise" in c.get("metadata", {}).get("tags", []) for c in cells),
        "predictions": sum(bool(PREDICT.search(_source(c))) for c in cells if c["cell_type"] == "markdown"),
    }


def _texts(output) -> list[str]:
    if output.get("output_type") == "stream":
        return [output.get("text", "")]
    data = output.get("data", {})
    return [data[k] for k in ("text/plain", "text/html", "text/markdown") if k in data]


def run_figures(path: Path) -> dict:
    """Execute ``path`` as Run All would and count what gives an answer away."""
    from mrac_lesson.classroom.reading_copy import execute_notebook

    nb = execute_notebook(path, timeout=600)
    spoiled_exercises = spoiled_predictions = 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        outputs = cell.get("outputs", [])
        texts = [t for out in outputs for t in _texts(out) if t.strip()]
        pictures = any("image/png" in out.get("data", {}) for out in outputs)
        tags = cell.metadata.get("tags", [])
        if "exercise" in tags or "solution" in tags:
            spoiled_exercises += pictures or any("Not attempted yet" not in t for t in texts)
        if "reveal(prediction" in cell.source:
            spoiled_predictions += pictures or any("Prediction first" not in t for t in texts)
    return {"Run All: answers shown under exercises": spoiled_exercises,
            "Run All: predictions answered before asked": spoiled_predictions}


def _notebooks_at(rev: str | None) -> dict[str, dict]:
    if rev is None:
        return {p.name: json.loads(p.read_text(encoding="utf-8"))
                for p in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))}
    names = subprocess.run(["git", "ls-tree", "--name-only", rev, "notebooks/"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    return {Path(n).name: json.loads(subprocess.run(["git", "show", f"{rev}:{n}"], cwd=ROOT, check=True,
                                                    capture_output=True, text=True).stdout)
            for n in sorted(names) if re.match(r"notebooks/\d\d_.*\.ipynb$", n)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--git", metavar="REV", help="count the notebooks of this commit instead")
    parser.add_argument("--run", action="store_true", help="also execute each notebook as Run All would")
    args = parser.parse_args(argv)
    rows = {}
    for name, nb in _notebooks_at(args.git).items():
        rows[name] = static_figures(nb)
        if args.run and not args.git:
            print(f"running {name} ...", file=sys.stderr, flush=True)
            rows[name].update(run_figures(ROOT / "notebooks" / name))
    columns = list(next(iter(rows.values())))
    print("| notebook | " + " | ".join(columns) + " |")
    print("|---|" + "---|" * len(columns))
    for name, row in rows.items():
        print(f"| {name.removesuffix('.ipynb')} | " + " | ".join(str(row[c]) for c in columns) + " |")
    core = [row for name, row in rows.items() if re.match(r"0[0-6]_", name)]
    total = {c: sum(row[c] for row in rows.values()) for c in columns}
    print(f"| all | " + " | ".join(str(total[c]) for c in columns) + " |")
    print(f"\ncore path 00-06: {sum(r['words'] for r in core)} words of markdown, {sum(r['cells'] for r in core)} cells")
    return 0


if __name__ == "__main__":
    sys.exit(main())
