"""The ``saa`` command line. Each sub-command lives in its own module in this package;
this is the only layer that imports ``reports``."""

from __future__ import annotations

import argparse
import importlib
import sys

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
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
