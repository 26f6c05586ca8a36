"""drillrig: record, process, simulate and compare towed hoe-drill test runs.

Each stage's CLI module exposes ``register(subparsers)``, which adds its sub-command and
sets ``func(args) -> int``; the same work is available from that stage's Python API.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import sys

from drillrig import __version__
from drillrig.errors import DrillrigError

# sub-command → module that registers it
COMMANDS = {
    "process": "drillrig.processing.cli",
    "simulate": "drillrig.simulation.cli",
    "acquire": "drillrig.acquisition.cli",
    "simdaq": "drillrig.acquisition.cli_simdaq",
    "compare": "drillrig.comparison.cli",
    "calibrate": "drillrig.comparison.cli_calibrate",
    "diagnose": "drillrig.comparison.cli_diagnose",
    "demo": "drillrig.demo",
    "sweep": "drillrig.studies.cli",
    "report": "drillrig.studies.cli",
    "init": "drillrig.resources",
    "export": "drillrig.interop.cli",
    "import": "drillrig.interop.cli",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drillrig", description=__doc__.split("\n")[0],
                                     epilog="`drillrig COMMAND --help` describes each command.")
    parser.add_argument("--version", action="version", version=f"drillrig {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in COMMANDS.values():
        importlib.import_module(module).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except DrillrigError as e:
        print(f"drillrig {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"drillrig {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
