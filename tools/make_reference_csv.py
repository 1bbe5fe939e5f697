"""Write the reference CSV of the lesson's example, computed by the suite's plain numpy loop.

Run from a source checkout::

    python tools/make_reference_csv.py                       # tests/data/lesson_example_reference.csv
    python tools/make_reference_csv.py --output other.csv

The file is the lesson's common schema (``t, x1, x2, xm1, xm2, e1, e2, theta_x1, theta_x2, theta_r, u``;
``mrac_lesson.core.export``), one row per sample of the 20 s run at ``dt = 0.002 s``, numbers with 17
significant digits. The trajectory comes from :func:`mrac_lesson.environments.plain_loop.plain_mrac_rk4`, the transparent
reference implementation, not from the compiled core (through :func:`mrac_lesson.environments.cross_check.write_plain_script_csv`,
which notebook 09 uses too), so that ``tests/test_reference_csv.py`` can check a fresh run of the command line
(``python -m mrac_lesson --csv PATH --no-plots``) against it column by column, as the lesson's cross-language
regression test would (``09_five_environments``).

The file is written atomically (a temporary file in the target's folder, then one rename): an interrupted or
failed run leaves any previous file untouched. Exit status: 0 written, 2 the file could not be written (one
line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUTPUT = ROOT / "tests" / "data" / "lesson_example_reference.csv"


def write_reference(path: Path) -> Path:
    """Compute the example with the plain script and write it to ``path`` atomically; returns ``path``."""
    from mrac_lesson import LESSON_EXAMPLE
    from mrac_lesson.environments.cross_check import write_plain_script_csv

    return write_plain_script_csv(path, LESSON_EXAMPLE)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python tools/make_reference_csv.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT,
                        help=f"where to write the CSV (default: {DEFAULT_OUTPUT.relative_to(ROOT)})")
    args = parser.parse_args(argv)
    try:
        path = write_reference(args.output)
    except OSError as exc:
        print(f"make_reference_csv: cannot write {args.output}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
