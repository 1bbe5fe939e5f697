"""Build configuration that pyproject.toml cannot express: the wheel carries the notebook suite.

Everything else (name, version, dependencies, the ``mrac-lesson`` command) is in
``pyproject.toml``. The repository keeps the notebooks at ``notebooks/`` (the README,
the tests and the notebook runner use that path); the wheel installs them inside the
package as ``mrac_lesson/_notebooks``, so that ``mrac-lesson notebooks DEST`` can copy
them out of a shared, read-only install (``mrac_lesson/classroom/notebook_copies.py``). Which
files ship is ``SHIPPED_PATTERNS`` in that module, read here without importing the
package (its dependencies need not be installed at build time). An editable install
does not need the mapping: the command then copies from the checkout's ``notebooks/``.
"""

import ast
from pathlib import Path

from setuptools import find_packages, setup

HERE = Path(__file__).resolve().parent


def shipped_patterns():
    """``mrac_lesson.classroom.notebook_copies.SHIPPED_PATTERNS``, read from the source."""
    source = HERE / "mrac_lesson" / "classroom" / "notebook_copies.py"
    for node in ast.parse(source.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "SHIPPED_PATTERNS" for t in node.targets):
            return list(ast.literal_eval(node.value))
    raise RuntimeError(f"no SHIPPED_PATTERNS = (...) in {source}")


setup(
    # mrac_lesson and its subpackages (mrac_lesson.exercises, ...), plus the notebooks as package data
    packages=find_packages(include=["mrac_lesson", "mrac_lesson.*"]) + ["mrac_lesson._notebooks"],
    package_dir={"mrac_lesson._notebooks": "notebooks"},
    package_data={"mrac_lesson._notebooks": shipped_patterns()},
)
