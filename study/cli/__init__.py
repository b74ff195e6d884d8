"""The ``saa`` command line. Each sub-command lives in its own module in this package;
this is the only layer that imports ``reports``."""

from __future__ import annotations

import argparse
import importlib
import sqlite3
import sys

from study.errors import SAAStudyError
from study.mc.store import StoreError

# Sub-command name -> module under study.cli; each module defines ``register(subparsers)`` which adds its
# parser and sets ``func`` (called with the parsed namespace, returns an exit code).
COMMANDS = ("demo", "fly", "run", "mc", "report", "export", "sensor")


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
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"saa {args.command}: interrupted; nothing more was written", file=sys.stderr)
        return 130
    except (SAAStudyError, StoreError, OSError, sqlite3.Error) as exc:
        print(f"saa {args.command}: {one_line(exc)}", file=sys.stderr)
        return 2


def one_line(exc: BaseException) -> str:
    """An exception as one line: its message's first line (OS errors: the error and the file)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror}"
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
