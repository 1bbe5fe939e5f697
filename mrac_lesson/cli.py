"""Command line: ``python -m mrac_lesson`` runs the lesson's example (sections 7-9).

With no arguments it prints the final tracking-error norm and parameter
estimate, writes the CSV in the common schema and the two figures. Exit
status: 0 success, 1 the run diverged (the CSV of the samples up to the
divergence is still written), 2 bad input or an unwritable output.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import MRACInputError
from .references import REFERENCE_KINDS
from .simulation import SOLVERS, simulate

__all__ = ["main", "build_parser"]

EXIT_OK, EXIT_DIVERGED, EXIT_BAD_INPUT = 0, 1, 2
PROG = "mrac_lesson"


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, with no usage dump."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{PROG}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Simulate sign-corrected MRAC (defaults: the lesson's second-order example).",
                argument_default=argparse.SUPPRESS)
    out = p.add_argument_group("output")
    out.add_argument("--csv", metavar="PATH", default="mrac_lesson.csv", help="CSV file (default: %(default)s)")
    out.add_argument("--plots", metavar="DIR", default=".", help="folder for the two PNG figures (default: .)")
    out.add_argument("--no-plots", action="store_true", default=False, help="do not write the figures")
    sys_ = p.add_argument_group("plant, model and controller")
    sys_.add_argument("--plant-a", dest="plant_a", nargs="+", type=float, metavar="A",
                      help="plant coefficients a1 ... an, last row of A_p = [-a1 ... -an] (default: 1 1.2)")
    sys_.add_argument("--model-a", dest="model_a", nargs="+", type=float, metavar="A",
                      help="reference-model coefficients (default: 4 4)")
    sys_.add_argument("--bm", type=float, help="reference-model gain b_m (default: 4)")
    sys_.add_argument("--bp", type=float, help="plant gain b_p, nonzero (default: 2)")
    sys_.add_argument("--sign", help="implemented sign s_hat, +1 or -1 (default: +1)")
    sys_.add_argument("--gamma", nargs="+", type=float, metavar="G",
                      help="diagonal of Gamma, n+1 positive values (default: 8 8 5)")
    sys_.add_argument("--x0", nargs="+", type=float, metavar="X", help="plant initial state (default: 0.7 -0.4)")
    run = p.add_argument_group("run")
    run.add_argument("--t-final", dest="t_final", type=float, help="horizon in s (default: 20)")
    run.add_argument("--dt", type=float, help="RK4 step in s (default: 0.002)")
    run.add_argument("--solver", choices=SOLVERS, help="rk4 (fixed step) or rk45 (adaptive) (default: rk4)")
    run.add_argument("--reference", choices=REFERENCE_KINDS, help="command r(t) (default: step)")
    run.add_argument("--ref-amplitude", dest="ref_amplitude", type=float, help="amplitude of r (default: 1)")
    run.add_argument("--ref-frequency", dest="ref_frequency", type=float, help="frequency of r in Hz (default: 0.2)")
    return p


def _fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def main(argv=None) -> int:
    args = vars(build_parser().parse_args(argv))
    csv_path = Path(args.pop("csv"))
    plots_dir = Path(args.pop("plots"))
    no_plots = args.pop("no_plots")
    try:
        result = simulate(**args)
    except MRACInputError as exc:
        return _fail(str(exc))

    print(result.summary())
    try:
        result.to_csv(csv_path)
    except OSError as exc:
        return _fail(f"cannot write the CSV to '{csv_path}': {exc.strerror or exc}")
    print(f"CSV: {csv_path.resolve()}")
    if not no_plots:
        from .plotting import lesson_figures

        try:
            plots_dir.mkdir(parents=True, exist_ok=True)
            for fig, name in zip(lesson_figures(result, dpi=180), ("tracking", "parameters")):
                path = plots_dir / f"mrac_lesson_{name}.png"
                fig.savefig(path)
                print(f"Figure: {path.resolve()}")
        except OSError as exc:
            return _fail(f"cannot write the figures to '{plots_dir}': {exc.strerror or exc}")
    return EXIT_OK if result.success else EXIT_DIVERGED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
