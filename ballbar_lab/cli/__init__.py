"""The ``ballbar-lab`` command: simulate, import, analyse, demo, calibrate, design, report, acquire, replay, program,
corrections.

One module per subcommand; each registers its parser with ``register(subparsers)`` and imports
what it needs only when it runs. Numbers printed are rounded so that the output is stable and
readable. Errors read ``ballbar-lab COMMAND: message``; exit 2 bad input, 3 device fault, 130
Ctrl-C (cli/_common.py).
"""

from __future__ import annotations

import argparse
import sys

from . import (acquire, analyse, calibrate, corrections, demo, design, import_file, notebooks, program, report,
               simulate)
from ._common import EXIT_INTERRUPTED, Parser, run_guarded

COMMANDS = (simulate, import_file, analyse, demo, calibrate, design, notebooks, report, acquire, program, corrections)

DESCRIPTION = ("Measure and correct the accuracy of a robot with a ball-bar link, on the virtual robot "
               "or a real gauge.")
EPILOG = """examples:
  ballbar-lab simulate out/c1 --u-datum-deg 0.25     a simulated circle run
  ballbar-lab analyse out/c1.csv                     its circle analysis
  ballbar-lab COMMAND --help                         the options of one command, with defaults"""


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="ballbar-lab", description=DESCRIPTION, epilog=EPILOG,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.register(sub)
    return parser


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("ballbar-lab: interrupted (Ctrl-C)", file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.command in ("acquire", "replay"):
        return acquire.run_command(args)
    return run_guarded(args.command, args.func, args)
