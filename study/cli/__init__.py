"""The ``saa`` command line. Each sub-command lives in its own module in this package;
this is the only layer that imports ``reports``."""

from __future__ import annotations

import signal
import sys


def _interrupted_early(signum, frame) -> None:
    """Ctrl-C before ``main`` has its handlers in place (while the modules import): exit 130, no traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.stderr.write("saa: interrupted\n")
    raise SystemExit(130)


# First, before any other import, when this is the program (``saa``, or ``python -m study.cli`` while the package
# is located): an interrupt during start-up is an exit code, not a KeyboardInterrupt traceback. A process that only
# imports the package (a test) keeps its own handler.
_PROGRAM = bool(sys.argv) and (sys.argv[0] == "-m" or sys.argv[0].rsplit("/", 1)[-1] == "saa")
if _PROGRAM and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
    signal.signal(signal.SIGINT, _interrupted_early)

import argparse  # noqa: E402 (after the handler: an interrupt while importing is handled)
import importlib  # noqa: E402

from study.checks import one_line  # noqa: E402,F401 (the one-line form of an error, for every sub-command)

# Modules under study.cli, one per sub-command (``encounter_set`` registers ``saa encounter-set``); each defines
# ``register(subparsers)`` which adds its parser and sets ``func`` (called with the parsed namespace, returns an
# exit code).
COMMANDS = ("demo", "fly", "run", "mc", "encounter_set", "variant_eval", "report", "export", "sensor")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="saa", description="Vision-only sense-and-avoid with a 2-D dynamic safety envelope, flown in JSBSim."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"study.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one sub-command. A deliberate error of the study (bad input, unusable output, store refused) or of the
    file system ends in one line on stderr and exit code 2; Ctrl-C in exit code 130 (``saa mc`` prints how to
    resume)."""
    command, before = "saa", signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # from here on a KeyboardInterrupt, caught below
        import sqlite3

        from study.errors import SAAStudyError
        from study.mc.store import StoreError

        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 0
        command = f"saa {args.command}"
        try:
            return int(args.func(args) or 0)
        except (SAAStudyError, StoreError, OSError, sqlite3.Error) as exc:
            print(f"{command}: {one_line(exc)}", file=sys.stderr)
            return 2
    except KeyboardInterrupt:
        print(f"{command}: interrupted; nothing more was written", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGINT, before)  # the program's shutdown: exit 130 again; a caller's own handler


if __name__ == "__main__":
    sys.exit(main())
