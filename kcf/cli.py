"""The ``kcf`` command: a thin shell over the library.

Each area registers its subcommands from its own module in :mod:`kcf.commands` (``oitm``: ``agents``,
``resolve``, ``query``; ``sim``: ``simulate``, ``bench``; ``experiment``: ``run``, ``report``, ``reproduce``;
``validate``: ``validate``; ``protege``: ``roundtrip``). A handler returns an
:class:`~kcf.errors.ExitStatus`; a :class:`~kcf.errors.KcfError` is printed in one or two lines (no
traceback) and exits 2.

>>> main(["--version"])
kcf 0.1.0
0
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from kcf import __version__
from kcf.errors import ExitStatus, KcfError

COMMAND_MODULES = ("oitm", "sim", "experiment", "validate", "protege")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available command module's subcommands registered."""
    parser = argparse.ArgumentParser(prog="kcf", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"kcf.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name == f"kcf.commands.{name}":
                continue
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (the console script exits with it)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed the usage error
        return int(exc.code or 0) and int(ExitStatus.ERROR)
    if args.version:
        print(f"kcf {__version__}")
        return int(ExitStatus.OK)
    if not getattr(args, "handler", None):
        parser.print_help()
        return int(ExitStatus.ERROR)
    try:
        return int(args.handler(args))
    except KcfError as err:
        print(f"kcf {args.command}: error: {err}", file=sys.stderr)
        if err.hint:
            print(f"  hint: {err.hint}", file=sys.stderr)
        return int(ExitStatus.ERROR)
    except KeyboardInterrupt:
        print(f"kcf {args.command}: interrupted", file=sys.stderr)
        return 130


def run() -> None:  # pragma: no cover - console-script shim
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    run()
