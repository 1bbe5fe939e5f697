"""Command line: ``python -m mrac_lesson`` runs the lesson's example (``05_second_order_example``).

With no arguments it prints the final tracking-error norm and parameter
estimate, writes the CSV in the common schema and the two figures. Every
option is a setting of :class:`~mrac_lesson.spec.LoopSpec` under the same name
(``--b-p`` is ``b_p``, ``--Gamma`` is ``Gamma``), with the example's value as
its default. Exit status: 0 success; 1 the run diverged (the CSV of the
samples up to the divergence is still written); 2 bad input or an unwritable
output; 3 a result the integrator cannot vouch for (step too large, adaptive
solver failed or out of steps); 130 interrupted. Files are replaced only once
they are complete. A closed stdout (``| head -1``) drops the rest of the
printed lines, never the files or the exit status.

``mrac-lesson notebooks DEST [--force] [--list]`` copies the notebook suite
into a folder of the student's (a shared classroom install,
:mod:`mrac_lesson.notebook_copies`). Exit status: 0 copied (or up to date); 1
refused, because files in ``DEST`` were changed by the student (one line each,
nothing written; ``--force`` replaces them); 2 bad input (``DEST`` missing, a
file, or not writable); 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

# The numeric modules are imported by the simulation command only: `notebooks` needs none of them.

__all__ = ["main", "build_parser", "build_notebooks_parser", "EXIT_OK", "EXIT_DIVERGED", "EXIT_BAD_INPUT", "EXIT_UNTRUSTED"]

EXIT_OK, EXIT_DIVERGED, EXIT_BAD_INPUT, EXIT_UNTRUSTED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
#: ``notebooks DEST``: refused because the student changed files in DEST (nothing written).
EXIT_REFUSED = 1
PROG = "mrac_lesson"

#: What an option of LoopSpec is, by its kind (spec.OPTIONS), for --help.
KIND_TEXT = {"violation": "beyond the theorem", "law": "a modification of the law"}
#: A negative number in any float spelling (-4e-1, -2E0, -.5, -inf), so that it is read as a value, not an option.
NEGATIVE_NUMBER = re.compile(r"^-((\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, with no usage dump, and that reads -4e-1 as a number."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _default_text(name) -> str:
    import numpy as np

    from .core.spec import LESSON_EXAMPLE, OPTIONS

    value = getattr(LESSON_EXAMPLE, name)
    if name == "Gamma" and value is None:
        return "diagonal " + " ".join(f"{v:g}" for v in np.diag(LESSON_EXAMPLE.Gamma_matrix))
    if name == "Q" and value is None:
        return "identity"
    if name == "x0" and value is None:
        return " ".join(f"{v:g}" for v in LESSON_EXAMPLE.initial_state()[:LESSON_EXAMPLE.order])
    if value is None and name in OPTIONS:
        return "off"
    if value is None:
        return "zero"
    if isinstance(value, tuple):
        return " ".join(f"{v:g}" for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def build_parser() -> argparse.ArgumentParser:
    """The parser: output options, then one option per :class:`LoopSpec` setting.

    Each setting's flag, help text and kind of value come from its field (``spec.FIELD_INFO``): a number by
    default, several numbers for ``vector`` fields, a name among ``choices``. The options (``spec.OPTIONS``)
    say what they are beyond the lesson's loop.
    """
    from .core.spec import FIELD_INFO, FIELDS

    p = _Parser(prog=PROG, description="Simulate sign-corrected MRAC (defaults: the lesson's second-order example).",
                argument_default=argparse.SUPPRESS, allow_abbrev=False,
                epilog=f"To copy the notebook suite into a folder of your own: {PROG} notebooks DEST "
                       f"(see {PROG} notebooks --help).")
    out = p.add_argument_group("output")
    out.add_argument("--csv", metavar="PATH", default="mrac_lesson.csv",
                     help="CSV file, or - for standard output (the other lines then go to stderr; default: %(default)s)")
    out.add_argument("--plots", metavar="DIR", default=".", help="folder for the two PNG figures (default: .)")
    out.add_argument("--no-plots", action="store_true", default=False, help="do not write the figures")
    settings = p.add_argument_group("settings (the names of LoopSpec; defaults: the lesson's example)")
    for name in FIELDS:
        info = FIELD_INFO[name]
        kind = f" ({KIND_TEXT[info['kind']]})" if "kind" in info else ""
        kwargs = dict(dest=name, help=f"{info['help']}{kind} (default: {_default_text(name)})")
        if info.get("vector"):
            kwargs.update(nargs="+", type=float, metavar="V")
        elif "choices" in info:
            kwargs.update(choices=info["choices"])
        elif "metavar" in info:
            kwargs.update(metavar=info["metavar"])  # read by the setting's own rule (sign_b: "+1" or "-1")
        else:
            kwargs.update(type=float, metavar="X")
        settings.add_argument("--" + name.replace("_", "-"), **kwargs)
    return p


def _square_if_flat(values, n):
    """One number stays a number (g I), a flat list of n*n numbers (n > 1) becomes an n x n matrix."""
    if len(values) == 1:
        return values[0]
    if len(values) == n * n and n > 1:
        return [list(values[i * n:(i + 1) * n]) for i in range(n)]
    return values


def _fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _say(text: str, stream=None) -> None:
    """Print a line on stdout (or ``stream``), at once. When the reader has closed the pipe (``| head -1``), the
    rest of the output is dropped and the command goes on to its end and its own exit status (:func:`_drop_stdout`)."""
    try:
        print(text, flush=True, file=stream)
    except BrokenPipeError:
        if stream is None:
            _drop_stdout()


def _drop_stdout() -> None:
    """Send what is left for stdout to the null device: its reader is gone, and without this Python would
    report the broken pipe again (a traceback, exit 120) when it flushes stdout at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, sys.stdout.fileno())
        finally:
            os.close(devnull)
    except (OSError, ValueError, AttributeError):  # a stdout without a file descriptor
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - stdout for the rest of the process


def _flush_stdout() -> None:
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _drop_stdout()
    except (OSError, ValueError):  # stdout closed or gone: nothing more can be said there
        pass


def main(argv=None) -> int:
    """Run the command line; returns the exit status.

    A reader that closes stdout early (``mrac_lesson | head -1``) ends nothing but the output: the command
    completes and exits with its own status, with no traceback.
    """
    try:
        status = _main(argv)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted (no file was left half-written)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit:  # argparse's --help and usage errors
        _flush_stdout()
        raise
    except BrokenPipeError:  # a line written by a subcommand of another module: that command ends here
        _drop_stdout()
        return EXIT_OK
    _flush_stdout()
    return status


def _command_prog(command: str) -> str:
    """``mrac-lesson COMMAND`` when run as the installed command, else ``mrac_lesson COMMAND``."""
    return ("mrac-lesson" if Path(sys.argv[0]).name == "mrac-lesson" else PROG) + " " + command


def _notebooks_prog() -> str:
    return _command_prog("notebooks")


def build_notebooks_parser() -> argparse.ArgumentParser:
    """The parser of ``notebooks DEST [--force] [--list]``."""
    p = _Parser(prog=_notebooks_prog(), allow_abbrev=False,
                description="Copy the notebook suite (with its outputs, the images, the instructor's guide and the "
                            "app view's voila.json) into DEST, a folder of your own. Copying again updates the files "
                            "you have not changed and refuses, naming them, the files you changed.",
                epilog="Exit status: 0 copied or already up to date; 1 refused (files you changed; nothing was "
                       "written); 2 bad input (no DEST, DEST is a file or not writable).")
    p.add_argument("dest", metavar="DEST", nargs="?", help="the folder to copy into (made if missing), "
                                                           "for instance ~/mrac-lesson")
    p.add_argument("--force", action="store_true", help="also replace the files you changed since they were "
                                                        "copied (your changes to them are lost)")
    p.add_argument("--list", action="store_true", help="write nothing: list the files that ship and, with DEST, "
                                                       "what a copy would do to each")
    return p


_STATE_TEXT = {"new": "new", "update": "would be updated", "current": "up to date",
               "changed": "changed by you (kept; --force replaces it)"}


def _notebooks_main(argv) -> int:
    from .classroom.notebook_copies import CopyRefused, copy_notebooks, notebook_source, plan_copy, shipped_files

    args = build_notebooks_parser().parse_args(argv)
    prog = _notebooks_prog()
    try:
        if args.list:
            if args.dest is None:
                source = notebook_source()
                _say(f"The suite ships {len(shipped_files(source))} files (from {source}):")
                for rel in shipped_files(source):
                    _say(f"  {rel}")
                return EXIT_OK
            plan = plan_copy(args.dest)
            _say(f"A copy into {plan.dest.resolve()} would do:")
            for rel in sorted(plan.hashes):
                _say(f"  {rel}: {_STATE_TEXT[plan.state(rel)]}")
            return EXIT_OK
        if args.dest is None:
            print(f"{prog}: error: name the folder to copy into, for instance: {prog} ~/mrac-lesson", file=sys.stderr)
            return EXIT_BAD_INPUT
        plan = copy_notebooks(args.dest, force=args.force)
    except CopyRefused as exc:
        for line in exc.problems:
            print(f"{prog}: {line}", file=sys.stderr)
        return EXIT_REFUSED if exc.students_changes else EXIT_BAD_INPUT
    dest = plan.dest.resolve()
    replaced = f", {len(plan.replaced)} changed by you replaced (--force)" if plan.replaced else ""
    _say(f"Notebooks in {dest}: {len(plan.new)} new, {len(plan.update)} updated{replaced}, "
          f"{len(plan.current)} already up to date.")
    names = sorted(plan.hashes)
    if "00_index.ipynb" in names:
        _say(f"Start with:   jupyter lab {dest / '00_index.ipynb'}")
    explorer = next((rel for rel in names if rel.endswith(".ipynb") and "explorer" in rel), None)
    if explorer:
        _say(f"The app view: cd {dest} && voila {explorer}")
    return EXIT_OK


def _main(argv) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "notebooks":
        return _notebooks_main(argv[1:])
    if argv and argv[0] in _CLASSROOM_COMMANDS:
        import importlib

        command = importlib.import_module(f".classroom.{_CLASSROOM_COMMANDS[argv[0]]}", __package__)
        return command.main(argv[1:], prog=_command_prog(argv[0]))
    return _simulate_main(argv)


#: The classroom's commands (``mrac-lesson COMMAND ...``), each the ``main`` of a module of mrac_lesson.classroom.
_CLASSROOM_COMMANDS = {"reading-copy": "reading_copy", "course": "course", "warm-cache": "warm_cache",
                       "hub-config": "hub_config"}


def _simulate_main(argv) -> int:
    from .core.errors import MRACInputError
    from .core.simulation import STATUS_DIVERGED, STATUS_SUCCESS, simulate
    from .core.spec import LESSON_EXAMPLE
    from .files import atomic_output

    args = vars(build_parser().parse_args(argv))
    csv_path = Path(args.pop("csv"))
    plots_dir = Path(args.pop("plots"))
    no_plots = args.pop("no_plots")
    n = len(args.get("a_p", LESSON_EXAMPLE.a_p))
    if "Gamma" in args:
        args["Gamma"] = _square_if_flat(args["Gamma"], n + 1)
    if "Q" in args:
        args["Q"] = _square_if_flat(args["Q"], n)
    try:
        result = simulate(**args)
    except MRACInputError as exc:
        return _fail(str(exc))

    # the CSV on standard output (--csv -): the other lines go to stderr, so that stdout is the CSV alone
    to_stdout = str(csv_path) in ("-", "/dev/stdout")
    say = (lambda text: _say(text, sys.stderr)) if to_stdout else _say
    say(result.summary())
    try:
        result.to_csv(csv_path)
    except OSError as exc:
        return _fail(f"cannot write the CSV to '{'standard output' if to_stdout else csv_path}': "
                     f"{exc.strerror or exc}")
    say(f"CSV: {'standard output' if to_stdout else csv_path.resolve()}")
    if not no_plots:
        from .widgets.plotting import lesson_figures

        try:
            plots_dir.mkdir(parents=True, exist_ok=True)
            for fig, name in zip(lesson_figures(result, dpi=180), ("tracking", "parameters")):
                path = plots_dir / f"mrac_lesson_{name}.png"
                with atomic_output(path, "wb") as fh:
                    fig.savefig(fh, format="png")
                say(f"Figure: {path.resolve()}")
        except OSError as exc:
            return _fail(f"cannot write the figures to '{plots_dir}': {exc.strerror or exc}")
        except (ValueError, OverflowError) as exc:  # values matplotlib cannot place on an axis
            return _fail(f"cannot draw the figures of this run ({exc}); use --no-plots")
    if result.status == STATUS_SUCCESS:
        return EXIT_OK
    return EXIT_DIVERGED if result.status == STATUS_DIVERGED else EXIT_UNTRUSTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
