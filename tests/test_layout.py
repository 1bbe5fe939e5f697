"""The package's layout as the README states it: its module table names every module, and only files that exist;
the short names (``ml.sweeps``, ``import mrac_lesson.nussbaum``) reach the modules of core, environments,
topics and widgets."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

import mrac_lesson as ml

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "mrac_lesson"
SHORT_NAMED = ("core", "environments", "topics", "widgets")


def _modules(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*.py") if p.name not in ("__init__.py", "__main__.py"))


def _readme_table_paths() -> set[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("| idea (notebook) | module |")
    table = text[start:text.index("\n\n", start)]
    return set(re.findall(r"`(mrac_lesson/[\w/]+(?:\.py)?/?)`", table))


def test_the_readme_module_table_names_every_module_and_only_files_that_exist():
    named = _readme_table_paths()
    missing = [p for p in sorted(named) if not (ROOT / p).exists()]
    assert not missing, f"the README's module table names files that do not exist: {missing}"
    folders = [p for p in named if p.endswith("/")]
    unnamed = [str(p.relative_to(ROOT)) for p in _modules(PACKAGE)
               if str(p.relative_to(ROOT)) not in named and not any(str(p.relative_to(ROOT)).startswith(f)
                                                                    for f in folders)]
    assert not unnamed, f"modules the README's table does not name: {unnamed}"


@pytest.mark.parametrize("subpackage", SHORT_NAMED)
def test_every_module_of_the_subpackages_has_its_short_name(subpackage):
    for path in _modules(PACKAGE / subpackage):
        short, full = path.stem, f"mrac_lesson.{subpackage}.{path.stem}"
        module = getattr(ml, short)
        assert module is importlib.import_module(full), f"ml.{short} should be {full}"
        assert importlib.import_module(f"mrac_lesson.{short}") is module, f"import mrac_lesson.{short}"
        assert short in dir(ml), f"dir(mrac_lesson) should list {short}"
