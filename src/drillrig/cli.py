"""drillrig: record, process, simulate and compare towed hoe-drill test runs.

Each stage's CLI module exposes ``register(subparsers)``, which adds its sub-command and
sets ``func(args) -> int``; the same work is available from that stage's Python API.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import sys
import warnings

import drillrig
from drillrig.utils.errors import DrillrigError, os_error_text
from drillrig.utils.validate import did_you_mean

# sub-command → (module that registers it, its one-line help).  ``drillrig --help`` lists the
# commands from here without importing any of them; ``drillrig CMD …`` imports only CMD's module
# (tests/test_cli.py checks that each module registers the help given here).
COMMANDS = {
    "process": ("drillrig.processing.cli", "calibrate, decimate, correct, trim and analyse run files"),
    "simulate": ("drillrig.simulation.cli", "simulate a run of the 2-D plot-drill model"),
    "acquire": ("drillrig.acquisition.cli", "record a run from the cDAQ (or a simulated one) to a run file"),
    "simdaq": ("drillrig.acquisition.cli_simdaq", "a simulated cDAQ-9174 that nidaqmx talks to over gRPC"),
    "compare": ("drillrig.comparison.cli", "compare a measured run with simulations of it"),
    "calibrate": ("drillrig.comparison.cli_calibrate", "fit the baseline's uncertain parameters to measured runs"),
    "diagnose": ("drillrig.diagnosis.cli", "rank the effects the model lacks, from runs at several speeds"),
    "demo": ("drillrig.demo", "run the whole story on one acquired dataset (about 6 minutes)"),
    "sweep": ("drillrig.studies.cli", "run a study of simulations on Dask (resumable)"),
    "report": ("drillrig.studies.cli_report", "thesis-style figures (Figs. 4.5-4.12) for a set of runs"),
    "init": ("drillrig.utils.resources",
             "copy the packaged configs, calibrations, parameter sets and references into DIR for editing"),
    "export": ("drillrig.interop.cli", "write a run as CSV, netCDF, MATLAB or TDMS for other tools"),
    "import": ("drillrig.interop.cli", "turn a TDMS recording (LabVIEW, FlexLogger, …) into a raw run file"),
    "recover": ("drillrig.runfile.cli", "repair run files a killed writer left open for write (keeps every sample)"),
}


STARTED = drillrig._IMPORTED_AT_S      # a command's end-to-end time counts from the package's import
DEBUG_ENV = "DRILLRIG_DEBUG"
EXIT_USER_ERROR, EXIT_ENVIRONMENT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_BROKEN_PIPE = 2, 1, 70, 130, 141


class _Version(argparse.Action):
    """``--version``, reading the installed version only when asked (importlib.metadata is slow to load)."""

    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, help="show the version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from drillrig import __version__

        print(f"drillrig {__version__}")
        parser.exit()


def _command_in(argv: list[str]) -> str | None:
    """The sub-command named in ``argv`` (the first word that is not an option), if any."""
    return next((a for a in argv if not a.startswith("-")), None)


class _Parser(argparse.ArgumentParser):
    """argparse, with the closest spelling offered for a mistyped option or command, and an unknown
    option reported by the command it was given to (its usage, not the top level's)."""

    def parse_args(self, args=None, namespace=None):
        ns, extra = self.parse_known_args(args, namespace)
        if extra:
            command = self._commands.choices.get(getattr(ns, "command", None)) if hasattr(self, "_commands") else None
            target = command or self
            known = [o for a in target._actions for o in a.option_strings]
            said = [f"{x}{did_you_mean([x.partition('=')[0]], known)}" if x.startswith("-") else x for x in extra]
            target.error(f"unrecognized argument{'s' if len(extra) > 1 else ''}: {' '.join(said)}")
        return ns

    def error(self, message):
        m = re.match(r"argument (\S+): invalid choice: '([^']*)'", message)
        if m and hasattr(self, "_commands"):
            message += did_you_mean([m.group(2)], COMMANDS)
        super().error(message)


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; with ``argv`` naming a command, only that command's module is imported and registered."""
    parser = _Parser(prog="drillrig", description=(__doc__ or "").partition("\n")[0],
                     epilog="`drillrig COMMAND --help` describes each command.")
    parser.add_argument("--version", action=_Version)
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    parser.add_argument("--debug", action="store_true",
                        help=f"show the traceback of an unexpected error (or set {DEBUG_ENV}=1)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    parser._commands = sub
    command = _command_in(argv) if argv is not None else None
    if command in COMMANDS:
        importlib.import_module(COMMANDS[command][0]).register(sub)
    elif argv is not None:       # help, a typo or nothing: list the commands without importing them
        for name, (_, text) in COMMANDS.items():
            sub.add_parser(name, help=text, add_help=False)
    else:
        for module in dict.fromkeys(m for m, _ in COMMANDS.values()):
            importlib.import_module(module).register(sub)
    for p in sub.choices.values():   # the commands' descriptions are their module docstrings
        p.description = plain_text(p.description)
    return parser


def plain_text(text: str | None) -> str | None:
    """reST markup of a docstring as a terminal shows it: ``x`` and :role:`x` as x."""
    return None if text is None else re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", text).replace("``", "")


def _show_warnings_as_lines(command: str) -> None:
    """A warning is one line naming the command, not a source line from inside drillrig."""
    def show(message, category, filename, lineno, file=None, line=None):
        print(f"drillrig {command}: warning: {message}", file=file or sys.stderr)

    warnings.showwarning = show


_NEGATIVE_SPAN = re.compile(r"^-\d*\.?\d+:")     # "-5:3": a span (T0:T1) that starts before zero


def _attach_negative_spans(argv: list[str]) -> list[str]:
    """``--window -5:3`` as ``--window=-5:3``: argparse reads a value that starts with "-" and is not a
    plain number as the next option ("expected one argument"); joined, the value reaches the option's
    own check, which says what is wrong with it."""
    out: list[str] = []
    for token in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_SPAN.match(token):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def main(argv: list[str] | None = None) -> int:
    """Run one command.  A user's mistake (a :class:`DrillrigError`) is one line and exit code 2,
    never a traceback; an unexpected exception is a one-line "internal error" (exit code 70)
    whose traceback ``--debug`` or ``DRILLRIG_DEBUG=1`` shows."""
    # the command line writes figures to files: a headless backend unless the user chose one (the library
    # modules never choose: they draw on matplotlib.figure.Figure, so notebooks keep their own backend)
    os.environ.setdefault("MPLBACKEND", "Agg")
    argv = _attach_negative_spans(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    debug = args.debug or os.environ.get(DEBUG_ENV, "") not in ("", "0")
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    _show_warnings_as_lines(args.command)
    name = f"drillrig {args.command}"
    try:
        return int(args.func(args) or 0)
    except DrillrigError as e:
        print(f"{name}: error: {e}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of our output went away (`drillrig process x.h5 | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except Exception as e:  # noqa: BLE001 - the last line of defence: one line, the traceback on request
        if debug:
            raise
        if isinstance(e, OSError) and e.strerror:   # the machine said no: a file, a permission, a device
            print(f"{name}: error: {os_error_text(e)}", file=sys.stderr)
            return EXIT_ENVIRONMENT
        print(f"{name}: internal error: {type(e).__name__}: {e}\n"
              f"  This is a bug in drillrig, not in your input. Run again with --debug (or {DEBUG_ENV}=1) "
              f"for the traceback and report it.", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
